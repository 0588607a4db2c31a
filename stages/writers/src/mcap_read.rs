//! Reading a run's MCAP log back: what it holds (`runup info`) and its point-cloud frames
//! (`runup export`). Both read a log cut short (e.g. by `kill -9`) up to its last complete
//! chunk and say where it ends.

mod records;

use crate::points::PointFrame;
use foxglove::messages::PointCloud;
use foxglove::Decode;
use mcap::records::{op, Record};
use records::{for_each_message, walk};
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
    let records = walk(bytes, true, |opcode, body| {
        if ![op::CHUNK, op::METADATA, op::FOOTER].contains(&opcode) {
            return Ok(true);
        }
        match mcap::parse_record(opcode, body).map_err(|e| e.to_string())? {
            Record::Chunk { header, .. } => {
                info.chunks += 1;
                // The sizes are as the chunks claim them: a damaged one must not overflow.
                info.chunk_bytes.0 = info.chunk_bytes.0.saturating_add(header.compressed_size);
                info.chunk_bytes.1 = info.chunk_bytes.1.saturating_add(header.uncompressed_size);
                if !compressions.contains(&header.compression) {
                    compressions.push(header.compression);
                }
            }
            Record::Metadata(m) if m.name == crate::METADATA_NAME => info.metadata = m.metadata,
            Record::Footer(_) => info.complete = bytes.ends_with(mcap::MAGIC),
            _ => {}
        }
        Ok(true)
    });
    if let Err(e) = records {
        info.stopped = Some(format!("records end early: {e}"));
    }
    info.compression = compressions.join(",");

    let mut topics: BTreeMap<String, TopicInfo> = BTreeMap::new();
    let messages = for_each_message(bytes, |m| {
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
        true
    });
    if let Some(e) = messages {
        info.stopped
            .get_or_insert(format!("messages end early: {e}"));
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
    let mut failed = None;
    let end = for_each_message(bytes, |m| {
        if m.channel.topic != topic {
            return true;
        }
        let frame = frame_of(&m, topic).map_err(&err);
        match frame.and_then(|frame| f(frame).map_err(|e| err(e.to_string()))) {
            Ok(()) => true,
            Err(e) => {
                failed = Some(e);
                false
            }
        }
    });
    match failed {
        Some(e) => Err(e),
        None => Ok(end),
    }
}

/// The point cloud a message on `topic` holds, as a [`PointFrame`] at its log time.
fn frame_of(m: &mcap::Message<'_>, topic: &str) -> Result<PointFrame, String> {
    let schema = m.channel.schema.as_ref().map(|s| s.name.as_str());
    if schema != Some("foxglove.PointCloud") {
        return Err(format!(
            "topic {topic} has schema {schema:?}, not foxglove.PointCloud"
        ));
    }
    let cloud = PointCloud::decode(&*m.data)
        .map_err(|e| format!("{topic} message {} does not decode: {e}", m.sequence))?;
    PointFrame::from_cloud(&cloud, m.log_time as f64 * 1e-9)
        .map_err(|e| format!("{topic} message {}: {e}", m.sequence))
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

    /// Found by fuzzing: chunks whose claimed uncompressed sizes sum past 2⁶⁴ overflowed
    /// `runup info`'s total (a panic with overflow checks, a wrapped total without); the
    /// totals saturate.
    #[test]
    fn claimed_chunk_sizes_do_not_overflow_the_totals() {
        let mut file = mcap::MAGIC.to_vec();
        file.push(op::HEADER);
        file.extend_from_slice(&8u64.to_le_bytes());
        file.extend_from_slice(&[0; 8]);
        for _ in 0..2 {
            // Start and end time, uncompressed size, no CRC, no compression, no records.
            let mut chunk = vec![0; 16];
            chunk.extend_from_slice(&(u64::MAX - 1).to_le_bytes());
            chunk.extend_from_slice(&[0; 16]);
            file.push(op::CHUNK);
            file.extend_from_slice(&(chunk.len() as u64).to_le_bytes());
            file.extend_from_slice(&chunk);
        }
        let info = log_info(&file, Path::new("sizes.mcap")).unwrap();
        assert_eq!(
            (info.chunks, info.chunk_bytes),
            (2, (0, u64::MAX)),
            "{info:?}"
        );
    }
}
