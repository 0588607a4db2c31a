//! Reading a run's MCAP log back: what it holds (`runup info`) and its point-cloud frames
//! (`runup export`), of one file or of a run's files read as one log (`parts`). Both read a
//! log cut short (e.g. by `kill -9`) up to its last complete record and skip a damaged chunk
//! (CRC mismatch), saying where and what was lost.

mod parts;
mod scan;

pub use parts::{read_run_log, run_log_parts, PartInfo, RunLogInfo};
pub use scan::LogMessage;

use crate::points::PointFrame;
use foxglove::messages::PointCloud;
use foxglove::Decode;
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

/// Why a log could not be read at all.
#[derive(Debug, thiserror::Error)]
#[error("{}: {what}", path.display())]
pub struct ReadError {
    /// The log.
    pub path: PathBuf,
    /// What is wrong, and what to do.
    pub what: String,
}

/// One topic of a log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    /// Topic name.
    pub topic: String,
    /// Schema name (empty without a schema).
    pub schema: String,
    /// Message encoding.
    pub encoding: String,
    /// Messages read.
    pub messages: u64,
    /// Bytes of message data (uncompressed).
    pub bytes: u64,
    /// Log time of the first and last message \[ns\].
    pub time_range: (u64, u64),
}

/// A record of a log that could not be read and was skipped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Damage {
    /// Byte offset of the record in the file.
    pub offset: u64,
    /// Which chunk (0-based, in file order) for a chunk.
    pub chunk: Option<u64>,
    /// What is wrong (e.g. the chunk's CRC mismatch).
    pub what: String,
    /// Messages lost with it, as the message indexes after it count them (none after a chunk
    /// whose indexes are gone too).
    pub messages: Option<u64>,
    /// Log times \[ns\] of the first and last of them, from the same indexes.
    pub times: Option<(u64, u64)>,
}

impl std::fmt::Display for Damage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.chunk {
            Some(n) => write!(f, "chunk {n} at byte {}: {}", self.offset, self.what)?,
            None => write!(f, "record at byte {}: {}", self.offset, self.what)?,
        }
        match (self.messages, self.times) {
            (Some(n), Some((a, b))) => write!(
                f,
                "; {n} messages lost, t = {:.3} s to {:.3} s",
                a as f64 * 1e-9,
                b as f64 * 1e-9
            ),
            (Some(n), None) => write!(f, "; {n} messages lost"),
            (None, _) => write!(f, "; its messages are lost (no index says how many)"),
        }
    }
}

/// What a log holds, as read from start to end.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogInfo {
    /// Size of the file \[bytes\].
    pub file_bytes: u64,
    /// Topics, by name.
    pub topics: Vec<TopicInfo>,
    /// Chunks read whole (CRC checked).
    pub chunks: u64,
    /// Compressed and uncompressed bytes of those chunks.
    pub chunk_bytes: (u64, u64),
    /// Compression of the chunks (e.g. "zstd"; several joined by ",").
    pub compression: String,
    /// Log time of the first and last message \[ns\] (0, 0 without messages).
    pub time_range: (u64, u64),
    /// Whether the log ends properly (summary and footer present).
    pub complete: bool,
    /// Where reading stopped early, for a log cut short.
    pub stopped: Option<String>,
    /// Records that could not be read (a chunk whose CRC does not match, …) and were skipped;
    /// reading went on after each.
    pub damage: Vec<Damage>,
    /// The `runup` metadata record (scene, code version, log format).
    pub metadata: BTreeMap<String, String>,
}

impl LogInfo {
    /// Messages read, all topics.
    pub fn messages(&self) -> u64 {
        self.topics.iter().map(|t| t.messages).sum()
    }

    /// The topic named `topic`.
    pub fn topic(&self, topic: &str) -> Option<&TopicInfo> {
        self.topics.iter().find(|t| t.topic == topic)
    }

    /// Whether every record was read: complete and undamaged.
    pub fn whole(&self) -> bool {
        self.complete && self.damage.is_empty()
    }

    /// Messages lost in damaged records, as far as their indexes tell.
    pub fn messages_lost(&self) -> u64 {
        self.damage.iter().filter_map(|d| d.messages).sum()
    }
}

/// Per-topic counts of messages, as they are visited.
#[derive(Debug, Default)]
struct Topics(BTreeMap<String, TopicInfo>);

impl Topics {
    fn add(&mut self, m: &LogMessage) {
        if let Some(t) = self.0.get_mut(m.topic) {
            t.messages += 1;
            t.bytes += m.data.len() as u64;
            t.time_range.0 = t.time_range.0.min(m.log_time);
            t.time_range.1 = t.time_range.1.max(m.log_time);
            return;
        }
        self.0.insert(
            m.topic.to_string(),
            TopicInfo {
                topic: m.topic.to_string(),
                schema: m.schema.to_string(),
                encoding: m.encoding.to_string(),
                messages: 1,
                bytes: m.data.len() as u64,
                time_range: (m.log_time, m.log_time),
            },
        );
    }

    /// The topics by name, and the time range over all of them ((0, 0) without messages).
    fn done(self) -> (Vec<TopicInfo>, (u64, u64)) {
        let topics: Vec<TopicInfo> = self.0.into_values().collect();
        let range = (
            topics.iter().map(|t| t.time_range.0).min().unwrap_or(0),
            topics.iter().map(|t| t.time_range.1).max().unwrap_or(0),
        );
        (topics, range)
    }
}

fn start(bytes: &[u8], path: &Path) -> Result<(), ReadError> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(ReadError {
            path: path.to_path_buf(),
            what: "not an MCAP file (no MCAP magic at the start)".into(),
        });
    }
    Ok(())
}

/// Reads what the log in `bytes` (read from `path`) holds, validating chunk CRCs. A log cut
/// short is read up to its last complete record ([`LogInfo::stopped`] says where it ends); a
/// damaged chunk is skipped and listed in [`LogInfo::damage`].
pub fn log_info(bytes: &[u8], path: &Path) -> Result<LogInfo, ReadError> {
    scan_info(bytes, path, |_| ControlFlow::Continue(()))
}

/// [`log_info`], also handing every message read to `visit` (which may stop the scan).
pub(crate) fn scan_info(
    bytes: &[u8],
    path: &Path,
    mut visit: impl FnMut(&LogMessage) -> ControlFlow<()>,
) -> Result<LogInfo, ReadError> {
    let mut topics = Topics::default();
    let s = scan::scan(bytes, path, |m| {
        topics.add(m);
        visit(m)
    })?;
    let (topics, time_range) = topics.done();
    Ok(LogInfo {
        file_bytes: bytes.len() as u64,
        topics,
        chunks: s.chunks,
        chunk_bytes: s.chunk_bytes,
        compression: s.compressions.join(","),
        time_range,
        complete: s.complete,
        stopped: if s.stopped_by_visitor {
            None
        } else {
            s.stopped
        },
        damage: s.damage,
        metadata: s.metadata,
    })
}

/// What was wrong with a log, in a line (None for a whole one).
pub(crate) fn trouble(info: &LogInfo) -> Option<String> {
    let mut what: Vec<String> = info.damage.iter().map(|d| d.to_string()).collect();
    if let Some(s) = &info.stopped {
        what.push(s.clone());
    }
    (!what.is_empty()).then(|| what.join("; "))
}

impl LogMessage<'_> {
    /// Decodes a `foxglove.PointCloud` message as a [`PointFrame`] at its log time; the error
    /// names the topic and the message's sequence number.
    pub fn point_frame(&self) -> Result<PointFrame, String> {
        let topic = self.topic;
        if self.schema != "foxglove.PointCloud" {
            return Err(format!(
                "topic {topic} has schema {:?}, not foxglove.PointCloud",
                self.schema
            ));
        }
        let cloud = PointCloud::decode(self.data)
            .map_err(|e| format!("{topic} message {} does not decode: {e}", self.sequence))?;
        PointFrame::from_cloud(&cloud, self.log_time as f64 * 1e-9)
            .map_err(|e| format!("{topic} message {}: {e}", self.sequence))
    }
}

/// Calls `f` with every `foxglove.PointCloud` message on `topic`, in file order, as a
/// [`PointFrame`] at its log time. Returns `Ok(None)` after a whole log, `Ok(Some(why))` when
/// the log was cut short or damaged (every readable chunk was read), and an error for a
/// message that is not a readable point cloud or when `f` fails.
pub fn read_frames<E: std::fmt::Display>(
    bytes: &[u8],
    path: &Path,
    topic: &str,
    mut f: impl FnMut(PointFrame) -> Result<(), E>,
) -> Result<Option<String>, ReadError> {
    let mut failed = None;
    let info = scan_info(bytes, path, |m| {
        if m.topic != topic {
            return ControlFlow::Continue(());
        }
        let r = m
            .point_frame()
            .and_then(|frame| f(frame).map_err(|e| e.to_string()))
            .map_err(|what| ReadError {
                path: path.to_path_buf(),
                what,
            });
        match r {
            Ok(()) => ControlFlow::Continue(()),
            Err(e) => {
                failed = Some(e);
                ControlFlow::Break(())
            }
        }
    })?;
    match failed {
        Some(e) => Err(e),
        None => Ok(trouble(&info)),
    }
}
