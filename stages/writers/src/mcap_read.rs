//! Reading a run's MCAP log back: what it holds (`runup info`) and its point-cloud frames
//! (`runup export`). Both read a log cut short (e.g. by `kill -9`) up to its last complete
//! chunk and say where it ends.

use crate::points::PointFrame;
use foxglove::messages::PointCloud;
use foxglove::Decode;
use mcap::read::Options;
use mcap::records::Record;
use mcap::sans_io::{LinearReaderOptions, MessageReadEvent, MessageReader};
use std::collections::BTreeMap;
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

/// What a log holds, as read from start to end.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogInfo {
    /// Size of the file \[bytes\].
    pub file_bytes: u64,
    /// Topics, by name.
    pub topics: Vec<TopicInfo>,
    /// Chunks read whole.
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
}

/// The longest record a chunk of a log of `file_len` bytes may unpack to: 64 times the file
/// (runup's chunks compress about 2×), at least 64 MiB. A record's length is read before its
/// bytes, so a damaged length must not decide an allocation.
fn record_limit(file_len: usize) -> usize {
    file_len.max(1 << 20).saturating_mul(64)
}

/// The messages of a log in file order, with their channels and schemas, as
/// `mcap::MessageStream` with `IgnoreEndMagic | ValidateChunkCrcs` reads them, with two
/// guards against damage that reader (mcap 0.26) does not survive, both found by fuzzing:
/// record lengths inside chunks are bounded ([`record_limit`]; a length of 2⁵⁷ bytes aborted
/// `runup info` on an allocation), and reading stops before an uncompressed chunk whose
/// records overrun it ([`overrun_chunk`]; the reader's count of the chunk's bytes underflows,
/// and it takes the bytes after the chunk for its records). Errors are said as text.
struct Messages<'a> {
    reader: MessageReader,
    rest: &'a [u8],
    /// Why the bytes were cut before an overrun chunk, said once the reader has read the rest.
    cut: Option<String>,
}

impl<'a> Messages<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        let (rest, cut) = match overrun_chunk(bytes) {
            Some((at, why)) => (&bytes[..at], Some(why)),
            None => (bytes, None),
        };
        let options = LinearReaderOptions::default()
            .with_skip_end_magic(true)
            .with_validate_chunk_crcs(true)
            .with_record_length_limit(record_limit(bytes.len()));
        Self {
            reader: MessageReader::new_with_options(options),
            rest,
            cut,
        }
    }
}

impl Iterator for Messages<'_> {
    type Item = Result<mcap::Message<'static>, String>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            let Some(event) = self.reader.next_event() else {
                return self.cut.take().map(Err);
            };
            match event {
                Ok(MessageReadEvent::ReadRequest(want)) => {
                    let n = want.min(self.rest.len());
                    self.reader.insert(n).copy_from_slice(&self.rest[..n]);
                    self.reader.notify_read(n);
                    self.rest = &self.rest[n..];
                }
                Ok(MessageReadEvent::Message(m)) => return Some(Ok(m)),
                Err(e) => return Some(Err(self.cut.take().unwrap_or_else(|| e.to_string()))),
            }
        }
    }
}

/// The little-endian u64 at `at` in `b`, if `b` holds it.
fn u64_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(
        b.get(at..at.checked_add(8)?)?.try_into().ok()?,
    ))
}

/// The first uncompressed chunk whose records do not tile it exactly (one's length runs past
/// the chunk's end): its offset in the file and what is wrong. Scans the file's records (an
/// opcode byte and a u64 length each) and stops, finding none, where they are cut short.
fn overrun_chunk(bytes: &[u8]) -> Option<(usize, String)> {
    let mut at = mcap::MAGIC.len();
    while at < bytes.len() {
        let len = usize::try_from(u64_at(bytes, at + 1)?).ok()?;
        let end = (at + 9).checked_add(len)?;
        if bytes[at] == mcap::records::op::CHUNK {
            // Start and end time, uncompressed size (u64 each), CRC (u32), compression (u32
            // length + name), then the records (u64 length + bytes).
            let body = &bytes[at + 9..end.min(bytes.len())];
            let name_len = u32::from_le_bytes(body.get(28..32)?.try_into().ok()?) as usize;
            let records_at = 32usize.checked_add(name_len)?;
            let records_len = usize::try_from(u64_at(body, records_at)?).ok()?;
            let records = body.get(records_at + 8..).unwrap_or_default();
            if name_len == 0 && !tiles(records, records_len) {
                return Some((
                    at,
                    format!(
                        "the uncompressed chunk at byte {at} is damaged: a record in it runs \
                         past its {records_len} bytes"
                    ),
                ));
            }
        }
        at = end;
    }
    None
}

/// Whether the records at the start of `records` (as much of the chunk as the file holds)
/// end exactly at `len` bytes; a record cut short by the end of the file counts as fitting
/// (the reader reports the file's end).
fn tiles(records: &[u8], len: usize) -> bool {
    let mut at = 0;
    while at < len {
        if at + 9 > len {
            return false;
        }
        let Some(record) = u64_at(records, at + 1) else {
            return true;
        };
        match usize::try_from(record)
            .ok()
            .and_then(|r| (at + 9).checked_add(r))
        {
            Some(end) if end <= len => at = end,
            _ => return false,
        }
    }
    true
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
/// short is read up to its last complete chunk; [`LogInfo::stopped`] says why reading ended.
pub fn log_info(bytes: &[u8], path: &Path) -> Result<LogInfo, ReadError> {
    start(bytes, path)?;
    let mut info = LogInfo {
        file_bytes: bytes.len() as u64,
        topics: Vec::new(),
        chunks: 0,
        chunk_bytes: (0, 0),
        compression: String::new(),
        time_range: (0, 0),
        complete: false,
        stopped: None,
        metadata: BTreeMap::new(),
    };
    let mut compressions: Vec<String> = Vec::new();
    let linear = mcap::read::LinearReader::new_with_options(bytes, Options::IgnoreEndMagic.into())
        .map_err(|e| ReadError {
            path: path.to_path_buf(),
            what: e.to_string(),
        })?;
    for r in linear {
        match r {
            Ok(Record::Chunk { header, .. }) => {
                info.chunks += 1;
                info.chunk_bytes.0 += header.compressed_size;
                info.chunk_bytes.1 += header.uncompressed_size;
                if !compressions.contains(&header.compression) {
                    compressions.push(header.compression.clone());
                }
            }
            Ok(Record::Metadata(m)) if m.name == crate::METADATA_NAME => info.metadata = m.metadata,
            Ok(Record::Footer(_)) => info.complete = bytes.ends_with(mcap::MAGIC),
            Ok(_) => {}
            Err(e) => {
                info.stopped = Some(format!("records end early: {e}"));
                break;
            }
        }
    }
    info.compression = compressions.join(",");

    let mut topics: BTreeMap<String, TopicInfo> = BTreeMap::new();
    for m in Messages::new(bytes) {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                if info.stopped.is_none() {
                    info.stopped = Some(format!("messages end early: {e}"));
                }
                break;
            }
        };
        let t = topics
            .entry(m.channel.topic.clone())
            .or_insert_with(|| TopicInfo {
                topic: m.channel.topic.clone(),
                schema: m
                    .channel
                    .schema
                    .as_ref()
                    .map_or(String::new(), |s| s.name.clone()),
                encoding: m.channel.message_encoding.clone(),
                messages: 0,
                bytes: 0,
                time_range: (m.log_time, m.log_time),
            });
        t.messages += 1;
        t.bytes += m.data.len() as u64;
        t.time_range.0 = t.time_range.0.min(m.log_time);
        t.time_range.1 = t.time_range.1.max(m.log_time);
    }
    info.topics = topics.into_values().collect();
    if !info.topics.is_empty() {
        info.time_range = (
            info.topics
                .iter()
                .map(|t| t.time_range.0)
                .min()
                .unwrap_or(0),
            info.topics
                .iter()
                .map(|t| t.time_range.1)
                .max()
                .unwrap_or(0),
        );
    }
    Ok(info)
}

/// Calls `f` with every `foxglove.PointCloud` message on `topic`, in file order, as a
/// [`PointFrame`] at its log time. Returns `Ok(None)` after a complete log, `Ok(Some(why))`
/// when the log was cut short (every complete chunk was read), and an error for a message
/// that is not a readable point cloud or when `f` fails.
pub fn read_frames<E: std::fmt::Display>(
    bytes: &[u8],
    path: &Path,
    topic: &str,
    mut f: impl FnMut(PointFrame) -> Result<(), E>,
) -> Result<Option<String>, ReadError> {
    start(bytes, path)?;
    let err = |what: String| ReadError {
        path: path.to_path_buf(),
        what,
    };
    for m in Messages::new(bytes) {
        let m = match m {
            Ok(m) => m,
            Err(e) => return Ok(Some(e)),
        };
        if m.channel.topic != topic {
            continue;
        }
        let schema = m.channel.schema.as_ref().map(|s| s.name.as_str());
        if schema != Some("foxglove.PointCloud") {
            return Err(err(format!(
                "topic {topic} has schema {schema:?}, not foxglove.PointCloud"
            )));
        }
        let cloud = PointCloud::decode(&*m.data).map_err(|e| {
            err(format!(
                "{topic} message {} does not decode: {e}",
                m.sequence
            ))
        })?;
        let frame = PointFrame::from_cloud(&cloud, m.log_time as f64 * 1e-9)
            .map_err(|e| err(format!("{topic} message {}: {e}", m.sequence)))?;
        f(frame).map_err(|e| err(e.to_string()))?;
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{McapLog, McapOptions, TOPIC_BOUNDARY, TOPIC_PARTICLES};
    use runup_state::{DtLimit, Kind, Particles, Snapshot, Vec3};

    fn snapshot(time: f64) -> Snapshot {
        let mut particles = Particles::default();
        for i in 0..30 {
            let kind = [Kind::Fluid, Kind::Boundary, Kind::Piston][i % 3];
            let v = Vec3::new(i as f64, 0.5, 0.0);
            particles.push(kind, v, Vec3::zeros(), 1000.0, 1.0);
        }
        Snapshot {
            step: 0,
            time,
            dt: 1e-3,
            dt_limit: DtLimit::Cap,
            lost: 0,
            piston_displacement: 0.0,
            piston_velocity: 0.0,
            energy: Default::default(),
            particles,
        }
    }

    /// A log's messages are all read back, and one cut short is read up to where it ends.
    #[test]
    fn whole_and_cut_logs_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.mcap");
        let opts = McapOptions {
            chunk_size: Some(1024),
            ..McapOptions::default()
        };
        let mut log = McapLog::create(&path, &opts).unwrap();
        log.write_boundary(&snapshot(0.0)).unwrap();
        for t in 0..5 {
            log.write_frame(&snapshot(f64::from(t))).unwrap();
        }
        log.finish().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let info = log_info(&bytes, &path).unwrap();
        assert!(info.complete && info.stopped.is_none(), "{info:?}");
        assert_eq!(info.topic(TOPIC_PARTICLES).unwrap().messages, 5);
        assert_eq!(info.topic(TOPIC_BOUNDARY).unwrap().messages, 1);
        let mut frames = 0;
        let end = read_frames(&bytes, &path, TOPIC_PARTICLES, |f| {
            assert_eq!(f.len(), 20);
            frames += 1;
            Ok::<(), String>(())
        });
        assert_eq!((end.unwrap(), frames), (None, 5));
        // Cut anywhere: what is read is a prefix of the messages, growing with the cut.
        let read: Vec<u64> = (0..bytes.len())
            .step_by(41)
            .map(|n| log_info(&bytes[..n], &path).map_or(0, |i| i.messages()))
            .collect();
        assert!(read.windows(2).all(|w| w[0] <= w[1]), "{read:?}");
        assert!(read.iter().any(|&n| n > 0 && n < 6), "{read:?}");
    }

    /// Found by fuzzing: a record inside a zstd chunk whose length field claims 2⁵⁷ bytes made
    /// the mcap crate's stream reader allocate that much (an abort of `runup info` and `runup
    /// export`, not an error). Now it is refused (over the limit), and reading stops there.
    #[test]
    fn a_huge_record_length_inside_a_chunk_is_refused() {
        let mut records = vec![mcap::records::op::MESSAGE];
        records.extend_from_slice(&(1u64 << 57).to_le_bytes());
        records.extend_from_slice(&[0; 22]);
        let compressed = zstd::bulk::compress(&records, 3).unwrap();
        let mut chunk = Vec::new();
        chunk.extend_from_slice(&0u64.to_le_bytes()); // message start time
        chunk.extend_from_slice(&0u64.to_le_bytes()); // message end time
        chunk.extend_from_slice(&(records.len() as u64).to_le_bytes());
        chunk.extend_from_slice(&0u32.to_le_bytes()); // no CRC
        chunk.extend_from_slice(&4u32.to_le_bytes());
        chunk.extend_from_slice(b"zstd");
        chunk.extend_from_slice(&(compressed.len() as u64).to_le_bytes());
        chunk.extend_from_slice(&compressed);
        let mut file = mcap::MAGIC.to_vec();
        file.push(mcap::records::op::HEADER);
        file.extend_from_slice(&8u64.to_le_bytes());
        file.extend_from_slice(&[0; 8]); // empty profile and library
        file.push(mcap::records::op::CHUNK);
        file.extend_from_slice(&(chunk.len() as u64).to_le_bytes());
        file.extend_from_slice(&chunk);
        let path = Path::new("huge.mcap");
        let info = log_info(&file, path).unwrap();
        let why = info.stopped.unwrap();
        assert!(
            why.starts_with("messages end early") && why.contains("exceeds limit"),
            "{why}"
        );
        let end = read_frames(&file, path, TOPIC_PARTICLES, |_| Ok::<(), String>(()));
        assert!(end.unwrap().unwrap().contains("exceeds limit"));
    }

    /// Found by fuzzing: in an uncompressed chunk, a record whose length runs past the chunk
    /// made mcap 0.26's reader underflow its count of the chunk's bytes (a panic with overflow
    /// checks; without, the count wraps and the bytes after the chunk are taken for its
    /// records). Reading now
    /// stops before that chunk, with the messages of the chunks before it and a clear reason.
    #[test]
    fn a_record_overrunning_an_uncompressed_chunk_stops_the_read_there() {
        let mut out = std::io::Cursor::new(Vec::new());
        let mut w = mcap::WriteOptions::new()
            .compression(None)
            .chunk_size(Some(1))
            .calculate_chunk_crcs(false)
            .create(&mut out)
            .unwrap();
        let channel = w.add_channel(0, "/raw", "raw", &BTreeMap::new()).unwrap();
        for (i, data) in [b"first-payload", b"other-payload"].into_iter().enumerate() {
            let header = mcap::records::MessageHeader {
                channel_id: channel,
                sequence: i as u32,
                log_time: i as u64,
                publish_time: i as u64,
            };
            w.write_to_known_channel(&header, data).unwrap();
        }
        w.finish().unwrap();
        drop(w);
        let mut file = out.into_inner();
        let path = Path::new("overrun.mcap");
        assert_eq!(log_info(&file, path).unwrap().messages(), 2);
        // The second message's record: opcode, length, channel, sequence, two times, data.
        let data = file
            .windows(13)
            .position(|w| w == b"other-payload")
            .unwrap();
        let record = data - (2 + 4 + 8 + 8) - 9;
        assert_eq!(file[record], mcap::records::op::MESSAGE);
        file[record + 1] = file[record + 1].wrapping_add(100);
        let info = log_info(&file, path).unwrap();
        assert_eq!(info.messages(), 1, "{info:?}");
        let why = info.stopped.unwrap();
        assert!(
            why.contains("uncompressed chunk at byte")
                && why.contains("damaged: a record in it runs past its"),
            "{why}"
        );
    }
}
