//! The walk over a log's records that `runup info` and `runup export` share: every chunk is
//! decompressed and its CRC checked on its own, so a damaged chunk is skipped (and reported
//! with the messages its index says it held) and reading goes on with the next; a log cut
//! short is read up to its last complete record.

use super::{start, Damage, ReadError};
use mcap::read::parse_record;
use mcap::records::{op, Record};
use std::collections::{BTreeMap, HashMap};
use std::ops::ControlFlow;
use std::path::Path;

/// One message as a scan hands it over.
#[derive(Debug, Clone, Copy)]
pub struct LogMessage<'a> {
    /// Topic of its channel.
    pub topic: &'a str,
    /// Schema name of its channel (empty without a schema).
    pub schema: &'a str,
    /// Message encoding of its channel.
    pub encoding: &'a str,
    /// Sequence number.
    pub sequence: u32,
    /// Log time \[ns\] (runup: the simulated time).
    pub log_time: u64,
    /// The message's bytes.
    pub data: &'a [u8],
}

/// What a scan found besides the messages.
#[derive(Debug, Default)]
pub(super) struct Scan {
    /// Chunks read whole (CRC checked).
    pub chunks: u64,
    /// Compressed and uncompressed bytes of those chunks.
    pub chunk_bytes: (u64, u64),
    /// Compressions of those chunks, in order of first appearance.
    pub compressions: Vec<String>,
    /// Data end, summary and footer present, and the end magic after them.
    pub complete: bool,
    /// Where and why reading ended before the footer (a log cut short).
    pub stopped: Option<String>,
    /// The records that could not be read and were skipped.
    pub damage: Vec<Damage>,
    /// The `runup` metadata record.
    pub metadata: BTreeMap<String, String>,
    /// Whether the visitor asked to stop.
    pub stopped_by_visitor: bool,
}

/// A channel as messages need it.
struct Chan {
    topic: String,
    schema: String,
    encoding: String,
}

/// Where schemas and channels are collected as they are read.
#[derive(Default)]
struct Channels {
    schemas: HashMap<u16, String>,
    channels: HashMap<u16, Chan>,
}

impl Channels {
    /// Starts from the summary's schemas and channels when the log has a readable one, so
    /// messages after a damaged first chunk (where ours define their channels) still resolve.
    fn from_summary(bytes: &[u8]) -> Self {
        let mut c = Self::default();
        if !summary_is_plain(bytes) {
            return c;
        }
        if let Ok(Some(s)) = mcap::Summary::read(bytes) {
            for (id, ch) in s.channels {
                c.channels.insert(
                    id,
                    Chan {
                        topic: ch.topic.to_string(),
                        schema: ch
                            .schema
                            .as_ref()
                            .map_or(String::new(), |s| s.name.to_string()),
                        encoding: ch.message_encoding.to_string(),
                    },
                );
            }
        }
        c
    }

    fn add(&mut self, r: &Record) {
        match r {
            Record::Schema { header, .. } => {
                self.schemas.insert(header.id, header.name.clone());
            }
            Record::Channel(ch) => {
                let schema = self.schemas.get(&ch.schema_id).cloned().unwrap_or_default();
                self.channels.insert(
                    ch.id,
                    Chan {
                        topic: ch.topic.clone(),
                        schema,
                        encoding: ch.message_encoding.clone(),
                    },
                );
            }
            _ => {}
        }
    }
}

/// Whether the summary section the footer points at holds only summary records (schemas,
/// channels, indexes, statistics, offsets), each inside the file, up to the footer: only then
/// is it handed to `mcap::Summary::read`, which reads whatever the footer points at and panics
/// on an attachment whose body ends before its CRC, or decompresses the chunks of a data
/// section it was pointed into (found by fuzzing).
fn summary_is_plain(bytes: &[u8]) -> bool {
    let magic = mcap::MAGIC.len();
    // The footer: opcode, length, summary start, summary offset start, CRC; then the magic.
    let footer_len = 1 + 8 + 20;
    let Some(footer_at) = bytes.len().checked_sub(footer_len + magic) else {
        return false;
    };
    if footer_at < magic || bytes[footer_at] != op::FOOTER || !bytes.ends_with(mcap::MAGIC) {
        return false;
    }
    let start = u64::from_le_bytes(bytes[footer_at + 9..footer_at + 17].try_into().expect("8"));
    let Ok(mut pos) = usize::try_from(start) else {
        return false;
    };
    if pos < magic || pos > footer_at {
        return false;
    }
    while pos < footer_at {
        if footer_at - pos < 9 {
            return false;
        }
        let opcode = bytes[pos];
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().expect("8 bytes"));
        let summary_record = matches!(
            opcode,
            op::SCHEMA
                | op::CHANNEL
                | op::CHUNK_INDEX
                | op::ATTACHMENT_INDEX
                | op::METADATA_INDEX
                | op::STATISTICS
                | op::SUMMARY_OFFSET
        );
        if !summary_record || len > (footer_at - pos - 9) as u64 {
            return false;
        }
        pos += 9 + len as usize;
    }
    pos == footer_at
}

/// The most bytes a chunk of a log of `file_len` bytes may claim uncompressed: 64 times the
/// file (runup's chunks compress about 2×), at least 64 MiB. The claim is read before the
/// bytes, so a damaged one must not decide an allocation (found by fuzzing: 2⁵⁷ bytes aborted
/// `runup info`).
fn chunk_limit(file_len: usize) -> u64 {
    (file_len.max(1 << 20) as u64).saturating_mul(64)
}

/// The records the scan reads; any other (attachments, summary records) is skipped unparsed:
/// `mcap::parse_record` panics on an attachment whose body ends before its CRC (found by
/// fuzzing).
const READ: [u8; 7] = [
    op::SCHEMA,
    op::CHANNEL,
    op::MESSAGE,
    op::CHUNK,
    op::MESSAGE_INDEX,
    op::METADATA,
    op::FOOTER,
];

/// A record's name, for messages.
fn record_name(opcode: u8) -> &'static str {
    match opcode {
        op::HEADER => "header",
        op::FOOTER => "footer",
        op::SCHEMA => "schema",
        op::CHANNEL => "channel",
        op::MESSAGE => "message",
        op::CHUNK => "chunk",
        op::MESSAGE_INDEX => "message index",
        op::CHUNK_INDEX => "chunk index",
        op::ATTACHMENT => "attachment",
        op::METADATA => "metadata",
        op::DATA_END => "data end",
        _ => "summary",
    }
}

/// Walks the log in `bytes` from its start, calling `visit` with every message it can read,
/// in file order, until the footer, the end of the file or `visit` breaks.
pub(super) fn scan(
    bytes: &[u8],
    path: &Path,
    mut visit: impl FnMut(&LogMessage) -> ControlFlow<()>,
) -> Result<Scan, ReadError> {
    start(bytes, path)?;
    let mut s = Scan::default();
    let mut ch = Channels::from_summary(bytes);
    let magic = mcap::MAGIC.len();
    let mut pos = magic;
    // The damage entry the message indexes that follow a damaged chunk count into.
    let mut counting: Option<usize> = None;
    // Chunks seen, read or not (their index in damage reports).
    let mut chunk_no = 0u64;
    let file_has_end = bytes.len() >= 2 * magic && bytes.ends_with(mcap::MAGIC);
    loop {
        let left = bytes.len() - pos;
        if left == 0 {
            s.stopped = Some(format!("the file ends at byte {pos} without a footer"));
            break;
        }
        if left < 9 {
            s.stopped = Some(format!("cut short at byte {pos}, inside a record header"));
            break;
        }
        let opcode = bytes[pos];
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().expect("8 bytes"));
        if len > (left - 9) as u64 {
            s.stopped = Some(if opcode == op::CHUNK && len == u64::MAX {
                // The mcap writer fills in a chunk's length when it closes the chunk.
                format!("cut short in chunk {chunk_no} at byte {pos}, the one being written")
            } else if file_has_end {
                format!(
                    "{} record at byte {pos} claims {len} bytes, {} remain: damaged",
                    record_name(opcode),
                    left - 9
                )
            } else {
                format!(
                    "cut short in a {} record at byte {pos} ({len} bytes, {} there)",
                    record_name(opcode),
                    left - 9
                )
            });
            break;
        }
        let at = pos as u64;
        let body = &bytes[pos + 9..pos + 9 + len as usize];
        pos += 9 + len as usize;
        if opcode != op::MESSAGE_INDEX {
            counting = None;
        }
        if !READ.contains(&opcode) {
            continue;
        }
        let record = match parse_record(opcode, body) {
            Ok(r) => r,
            Err(e) => {
                let chunk = (opcode == op::CHUNK).then_some(chunk_no);
                chunk_no += u64::from(opcode == op::CHUNK);
                s.damage.push(Damage {
                    offset: at,
                    chunk,
                    what: format!("{} record: {e}", record_name(opcode)),
                    messages: None,
                    times: None,
                });
                counting = chunk.map(|_| s.damage.len() - 1);
                continue;
            }
        };
        match record {
            Record::Chunk { header, data } => {
                let n = chunk_no;
                chunk_no += 1;
                let read: Result<Vec<Record>, String> =
                    if header.uncompressed_size > chunk_limit(bytes.len()) {
                        Err(format!(
                            "claims {} bytes uncompressed, more than a log of {} bytes can hold",
                            header.uncompressed_size,
                            bytes.len()
                        ))
                    } else {
                        chunk_records(&header, &data)
                    };
                let records = match read {
                    Ok(r) => r,
                    Err(e) => {
                        s.damage.push(Damage {
                            offset: at,
                            chunk: Some(n),
                            what: e,
                            messages: None,
                            times: None,
                        });
                        counting = Some(s.damage.len() - 1);
                        continue;
                    }
                };
                s.chunks += 1;
                // As the chunks claim them: damaged claims must not overflow the totals.
                s.chunk_bytes.0 = s.chunk_bytes.0.saturating_add(header.compressed_size);
                s.chunk_bytes.1 = s.chunk_bytes.1.saturating_add(header.uncompressed_size);
                if !s.compressions.contains(&header.compression) {
                    s.compressions.push(header.compression.clone());
                }
                let mut orphans = 0;
                for r in &records {
                    match deliver(&mut ch, r, &mut visit) {
                        Delivered::Yes => {}
                        Delivered::Orphan => orphans += 1,
                        Delivered::Stop => {
                            s.stopped_by_visitor = true;
                            return Ok(s);
                        }
                    }
                }
                if orphans > 0 {
                    s.damage.push(Damage {
                        offset: at,
                        chunk: Some(n),
                        what: "messages on channels defined in a record that could not be read"
                            .into(),
                        messages: Some(orphans),
                        times: None,
                    });
                }
            }
            Record::MessageIndex(ix) => {
                if let Some(d) = counting.and_then(|i| s.damage.get_mut(i)) {
                    *d.messages.get_or_insert(0) += ix.records.len() as u64;
                    for e in &ix.records {
                        let t = d.times.get_or_insert((e.log_time, e.log_time));
                        *t = (t.0.min(e.log_time), t.1.max(e.log_time));
                    }
                }
            }
            Record::Metadata(m) if m.name == crate::METADATA_NAME => s.metadata = m.metadata,
            Record::Footer(_) => {
                s.complete = &bytes[pos..] == mcap::MAGIC;
                if !s.complete {
                    s.stopped = Some(format!(
                        "{} bytes after the footer at byte {at} instead of the end magic",
                        bytes.len() - pos
                    ));
                }
                break;
            }
            r => match deliver(&mut ch, &r, &mut visit) {
                Delivered::Stop => {
                    s.stopped_by_visitor = true;
                    return Ok(s);
                }
                Delivered::Yes | Delivered::Orphan => {}
            },
        }
    }
    Ok(s)
}

/// The records of a chunk (those the scan reads, [`READ`]), its bytes unpacked (no compression
/// or zstd; the size its header claims, checked before by [`chunk_limit`]) and their CRC
/// checked. The mcap crate's chunk reader is not used: it trusts a record's length inside a
/// chunk for an allocation (found by fuzzing: 2⁵⁷ bytes aborted `runup info`).
fn chunk_records<'a>(
    header: &mcap::records::ChunkHeader,
    data: &[u8],
) -> Result<Vec<Record<'a>>, String> {
    let size = usize::try_from(header.uncompressed_size).map_err(|e| e.to_string())?;
    let unpacked = match header.compression.as_str() {
        "" => data.to_vec(),
        "zstd" => zstd::bulk::decompress(data, size).map_err(|e| format!("zstd: {e}"))?,
        other => return Err(format!("compression {other:?}: runup reads none or zstd")),
    };
    if unpacked.len() != size {
        return Err(format!(
            "{} bytes unpacked, its header claims {size}",
            unpacked.len()
        ));
    }
    if header.uncompressed_crc != 0 && crc32fast::hash(&unpacked) != header.uncompressed_crc {
        return Err("its CRC does not match its bytes".into());
    }
    let mut records = Vec::new();
    let mut at = 0;
    while at < unpacked.len() {
        let left = unpacked.len() - at;
        if left < 9 {
            return Err(format!(
                "a record header cut short at byte {at} of the chunk"
            ));
        }
        let opcode = unpacked[at];
        let len = u64::from_le_bytes(unpacked[at + 1..at + 9].try_into().expect("8 bytes"));
        if len > (left - 9) as u64 {
            return Err(format!(
                "a {} record at byte {at} of the chunk claims {len} bytes, {} remain",
                record_name(opcode),
                left - 9
            ));
        }
        let body = &unpacked[at + 9..at + 9 + len as usize];
        at += 9 + len as usize;
        if READ.contains(&opcode) {
            let r = parse_record(opcode, body).map_err(|e| e.to_string())?;
            records.push(r.into_owned());
        }
    }
    Ok(records)
}

/// What became of a record handed to [`deliver`].
enum Delivered {
    /// Taken: a message visited, or a schema or channel noted, or a record of no interest.
    Yes,
    /// A message on a channel not seen.
    Orphan,
    /// The visitor asked to stop.
    Stop,
}

/// Notes a schema or channel record, or hands a message to `visit`.
fn deliver(
    ch: &mut Channels,
    r: &Record,
    visit: &mut impl FnMut(&LogMessage) -> ControlFlow<()>,
) -> Delivered {
    let Record::Message { header, data } = r else {
        ch.add(r);
        return Delivered::Yes;
    };
    let Some(c) = ch.channels.get(&header.channel_id) else {
        return Delivered::Orphan;
    };
    let m = LogMessage {
        topic: &c.topic,
        schema: &c.schema,
        encoding: &c.encoding,
        sequence: header.sequence,
        log_time: header.log_time,
        data,
    };
    match visit(&m) {
        ControlFlow::Continue(()) => Delivered::Yes,
        ControlFlow::Break(()) => Delivered::Stop,
    }
}
