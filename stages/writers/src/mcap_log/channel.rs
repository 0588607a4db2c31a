//! The log's channels (an id and a sequence counter each) and where the log goes (a file or a
//! stream).

use super::sim_time_nanos;
use mcap::records::MessageHeader;
use mcap::write::NoSeek;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};

/// Which per-name channels a sample goes to.
#[derive(Clone, Copy)]
pub(super) enum Named {
    /// `/probes/NAME`.
    Probe,
    /// `/loads/NAME`.
    Load,
}

/// A channel id and the sequence number of its next message.
#[derive(Debug, Clone, Copy)]
pub(super) struct Channel {
    id: u16,
    next_sequence: u32,
}

impl Channel {
    /// Registers a channel without channel metadata.
    pub(super) fn add(
        writer: &mut mcap::Writer<Out>,
        schema_id: u16,
        topic: &str,
        message_encoding: &str,
    ) -> mcap::McapResult<Self> {
        let id = writer.add_channel(schema_id, topic, message_encoding, &BTreeMap::new())?;
        Ok(Self {
            id,
            next_sequence: 0,
        })
    }

    /// Header of the next message at `time`: log time = publish time = simulated time in ns.
    /// Sequence numbers count from 0 per channel.
    pub(super) fn next_header(&mut self, time: f64) -> MessageHeader {
        let ns = sim_time_nanos(time);
        let sequence = self.next_sequence;
        self.next_sequence = self.next_sequence.wrapping_add(1);
        MessageHeader {
            channel_id: self.id,
            sequence,
            log_time: ns,
            publish_time: ns,
        }
    }
}

/// Where the log goes: a file (seekable) or a stream such as stdout (never seeked).
pub(super) enum Out {
    File(BufWriter<File>),
    Stream(NoSeek<BufWriter<Box<dyn Write + Send>>>),
}

impl Write for Out {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self {
            Out::File(f) => f.write(buf),
            Out::Stream(s) => s.write(buf),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match self {
            Out::File(f) => f.flush(),
            Out::Stream(s) => s.flush(),
        }
    }
}

impl Seek for Out {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        match self {
            Out::File(f) => f.seek(pos),
            Out::Stream(s) => s.seek(pos),
        }
    }
}

/// The channels of one log.
#[derive(Debug, Clone, Copy)]
pub(super) struct Channels {
    pub(super) particles: Channel,
    pub(super) boundary: Channel,
    pub(super) diagnostics: Channel,
    pub(super) terrain: Option<Channel>,
    pub(super) wavemaker: Option<Channel>,
}
