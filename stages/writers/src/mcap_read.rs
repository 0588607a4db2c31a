//! Reading a run's MCAP log back: what it holds (`runup info`) and its point-cloud frames
//! (`runup export`). Both read a log cut short (e.g. by `kill -9`) up to its last complete
//! chunk and say where it ends.

use crate::points::PointFrame;
use foxglove::messages::PointCloud;
use foxglove::Decode;
use mcap::read::Options;
use mcap::records::Record;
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
    let stream = mcap::MessageStream::new_with_options(
        bytes,
        Options::IgnoreEndMagic | Options::ValidateChunkCrcs,
    )
    .map_err(|e| ReadError {
        path: path.to_path_buf(),
        what: e.to_string(),
    })?;
    for m in stream {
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
    let stream = mcap::MessageStream::new_with_options(
        bytes,
        Options::IgnoreEndMagic | Options::ValidateChunkCrcs,
    )
    .map_err(|e| err(e.to_string()))?;
    for m in stream {
        let m = match m {
            Ok(m) => m,
            Err(e) => return Ok(Some(e.to_string())),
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
