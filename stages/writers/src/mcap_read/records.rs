//! Walking the records of an MCAP log with mcap's sans-io reader, guarded against damage that
//! mcap 0.26 (the newest release) does not survive, each found by fuzzing
//! (docs/robustness.md):
//!
//! - a record length inside a compressed chunk is trusted for an allocation (2⁵⁷ bytes aborted
//!   `runup info`): lengths are bounded by [`record_limit`];
//! - a record running past the end of an uncompressed chunk underflows the reader's count of
//!   the chunk's bytes (then the bytes after the chunk are taken for its records): reading stops
//!   before such a chunk ([`overrun_chunk`]);
//! - `mcap::parse_record` panics on an attachment whose body ends before its CRC: only the
//!   records runup reads (schemas, channels, messages; chunks, metadata, the footer) are parsed.

use std::borrow::Cow;

use mcap::read::ChannelAccumulator;
use mcap::records::{op, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

/// The longest record a log of `file_len` bytes may hold once its chunk is unpacked: 64 times
/// the file (runup's chunks compress about 2×), at least 64 MiB. A record's length is read
/// before its bytes, so a damaged length must not decide an allocation.
fn record_limit(file_len: usize) -> usize {
    file_len.max(1 << 20).saturating_mul(64)
}

/// Calls `f` with the opcode and body of each record of the log in `bytes`, in file order
/// (with `chunks`, each chunk as one record; without, the records inside it, chunk CRCs
/// checked), until `f` answers `Ok(false)` or the records end. Returns why they ended early:
/// the reader's error, or `f`'s. The end magic is not required (a log cut short ends there).
pub(super) fn walk(
    bytes: &[u8],
    chunks: bool,
    mut f: impl FnMut(u8, &[u8]) -> Result<bool, String>,
) -> Result<(), String> {
    let options = LinearReaderOptions::default()
        .with_skip_end_magic(true)
        .with_emit_chunks(chunks)
        .with_validate_chunk_crcs(true)
        .with_record_length_limit(record_limit(bytes.len()));
    let mut reader = LinearReader::new_with_options(options);
    let mut rest = bytes;
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| e.to_string())? {
            LinearReadEvent::ReadRequest(want) => {
                let n = want.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
            }
            LinearReadEvent::Record { opcode, data } => {
                if !f(opcode, data)? {
                    return Ok(());
                }
            }
        }
    }
    Ok(())
}

/// Calls `f` with each message of the log up to its data end record, in file order, linked to
/// its channel and schema and checked as `mcap::MessageStream` checks them (schema ID 0 is
/// invalid, a redefinition must match, a channel's schema and a message's channel must come
/// first), until `f` answers `false`. Returns why the messages ended early, if the log is
/// damaged or cut short.
pub(super) fn for_each_message(
    bytes: &[u8],
    mut f: impl FnMut(mcap::Message<'static>) -> bool,
) -> Option<String> {
    let (readable, cut) = match overrun_chunk(bytes) {
        Some((at, why)) => (&bytes[..at], Some(why)),
        None => (bytes, None),
    };
    let mut channels = ChannelAccumulator::<'static>::default();
    let mut stopped = false;
    let text = |e: mcap::McapError| e.to_string();
    let ended = walk(readable, false, |opcode, body| {
        if opcode == op::DATA_END {
            return Ok(false);
        }
        if ![op::SCHEMA, op::CHANNEL, op::MESSAGE].contains(&opcode) {
            return Ok(true);
        }
        match mcap::parse_record(opcode, body).map_err(text)? {
            Record::Schema { header, data } => {
                channels
                    .add_schema(header, Cow::Owned(data.into_owned()))
                    .map_err(text)?;
            }
            Record::Channel(channel) => channels.add_channel(channel).map_err(text)?,
            Record::Message { header, data } => {
                let channel = channels.get(header.channel_id).ok_or_else(|| {
                    text(mcap::McapError::UnknownChannel(
                        header.sequence,
                        header.channel_id,
                    ))
                })?;
                stopped = !f(mcap::Message {
                    channel,
                    sequence: header.sequence,
                    log_time: header.log_time,
                    publish_time: header.publish_time,
                    data: Cow::Owned(data.into_owned()),
                });
                return Ok(!stopped);
            }
            _ => {}
        }
        Ok(true)
    });
    match ended {
        Err(why) => Some(why),
        Ok(()) if stopped => None,
        Ok(()) => cut,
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

#[cfg(test)]
mod tests {
    use super::super::{log_info, read_frames};
    use super::*;
    use crate::TOPIC_PARTICLES;
    use std::collections::BTreeMap;
    use std::path::Path;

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

    /// A record: opcode, u64 length, body.
    fn record(opcode: u8, body: &[u8]) -> Vec<u8> {
        let mut r = vec![opcode];
        r.extend_from_slice(&(body.len() as u64).to_le_bytes());
        r.extend_from_slice(body);
        r
    }

    /// Found by fuzzing: `mcap::parse_record` panics on an attachment whose body ends before
    /// its CRC (`&body[header_len..body.len() - 4]`, out of range), in release builds too, so
    /// `runup info` panicked on such a file. Attachments are no longer parsed: the log reads,
    /// at the top level and inside an uncompressed chunk.
    #[test]
    fn a_short_attachment_is_skipped_not_parsed() {
        // Log and create time, empty name and media type, data length 0; no CRC.
        let mut attachment = vec![0; 16 + 4 + 4];
        attachment.extend_from_slice(&0u64.to_le_bytes());
        let attachment = record(op::ATTACHMENT, &attachment);
        let mut chunk = vec![0; 24]; // start and end time, uncompressed size
        chunk.extend_from_slice(&[0; 8]); // no CRC, no compression
        chunk.extend_from_slice(&(attachment.len() as u64).to_le_bytes());
        chunk.extend_from_slice(&attachment);
        let mut file = mcap::MAGIC.to_vec();
        file.extend(record(op::HEADER, &[0; 8]));
        file.extend(&attachment);
        file.extend(record(op::CHUNK, &chunk));
        file.extend(record(op::DATA_END, &[0; 4]));
        let path = Path::new("attachment.mcap");
        let info = log_info(&file, path).unwrap();
        assert_eq!((info.chunks, info.messages()), (1, 0), "{info:?}");
        assert_eq!(info.stopped, None);
        let end = read_frames(&file, path, TOPIC_PARTICLES, |_| Ok::<(), String>(()));
        assert_eq!(end.unwrap(), None);
    }
}
