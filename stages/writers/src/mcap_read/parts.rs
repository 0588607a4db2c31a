//! A run's log files read as one log: `run.mcap` and the resumed parts `run-from-STEP.mcap`
//! that `runup resume` writes beside it, each from its checkpoint on.
//!
//! Part k+1 continues the checkpoint at simulated time t (its `runup` metadata record holds
//! the step and t, [`METADATA_RESUME_TIME`](crate::METADATA_RESUME_TIME)); every message it
//! holds is later than t. So part k is read up to t (what it holds after t, written before
//! it was killed, is a copy the later part holds again, or frames it skipped) and part k+1
//! after t: no instant twice, none missing. The topics written once (`/boundary`, `/terrain`)
//! are taken from the first part that holds them, `/inundation` (written at a run's end)
//! from the last part only. A part without the metadata (older logs) is cut at the first
//! message of the part after it.

use super::{scan_info, LogInfo, LogMessage, ReadError, TopicInfo, Topics};
use crate::{METADATA_RESUME_TIME, TOPIC_BOUNDARY, TOPIC_INUNDATION, TOPIC_TERRAIN};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

/// One file of a run's log as read into the whole.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PartInfo {
    /// The file.
    pub path: PathBuf,
    /// What the file holds, all of it.
    pub info: LogInfo,
    /// The log times \[ns\] of the messages taken from it: after the first, up to the second
    /// (None: no bound).
    pub window: (Option<u64>, Option<u64>),
    /// Messages taken from it.
    pub taken: u64,
}

/// A run's log, its files read as one ([`read_run_log`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunLogInfo {
    /// The files, in order.
    pub parts: Vec<PartInfo>,
    /// The topics of the messages taken, by name.
    pub topics: Vec<TopicInfo>,
    /// Log time of the first and last message taken \[ns\] (0, 0 without messages).
    pub time_range: (u64, u64),
}

impl RunLogInfo {
    /// Messages taken, all topics.
    pub fn messages(&self) -> u64 {
        self.topics.iter().map(|t| t.messages).sum()
    }

    /// The topic named `topic`.
    pub fn topic(&self, topic: &str) -> Option<&TopicInfo> {
        self.topics.iter().find(|t| t.topic == topic)
    }
}

/// The step in a resumed part's name, `run-from-STEP.mcap`.
fn resumed_step(name: &str) -> Option<u64> {
    name.strip_prefix("run-from-")?
        .strip_suffix(".mcap")?
        .parse()
        .ok()
}

/// The files of the log at `path`: for a folder or its `run.mcap`, `run.mcap` (if there)
/// and then the folder's `run-from-STEP.mcap` by step; any other file alone.
pub fn run_log_parts(path: &Path) -> Result<Vec<PathBuf>, ReadError> {
    let err = |what: String| ReadError {
        path: path.to_path_buf(),
        what,
    };
    let dir = if path.is_dir() {
        path.to_path_buf()
    } else if path.file_name().is_some_and(|n| n == "run.mcap") {
        path.parent()
            .filter(|d| !d.as_os_str().is_empty())
            .map_or(PathBuf::from("."), Path::to_path_buf)
    } else {
        return Ok(vec![path.to_path_buf()]);
    };
    let entries = std::fs::read_dir(&dir).map_err(|e| err(format!("cannot list: {e}")))?;
    let mut resumed: Vec<(u64, PathBuf)> = entries
        .flatten()
        .filter_map(|e| {
            let name = e.file_name();
            resumed_step(name.to_str()?).map(|s| (s, e.path()))
        })
        .collect();
    resumed.sort();
    let first = dir.join("run.mcap");
    let mut parts: Vec<PathBuf> = first.is_file().then_some(first).into_iter().collect();
    parts.extend(resumed.into_iter().map(|(_, p)| p));
    if parts.is_empty() {
        return Err(err("no run.mcap or run-from-STEP.mcap here".into()));
    }
    Ok(parts)
}

/// The resume time \[ns\] in the `runup` metadata record at the start of the log at `path`,
/// read without reading the rest (None: no such key, or not readable).
fn resume_time(path: &Path) -> Option<u64> {
    use std::io::Read;
    let mut f = std::fs::File::open(path).ok()?;
    let mut head = [0u8; 8 + 9];
    f.read_exact(&mut head).ok()?;
    // The header record, then ours: metadata first.
    let skip = u64::from_le_bytes(head[9..17].try_into().ok()?);
    std::io::copy(&mut (&mut f).take(skip), &mut std::io::sink()).ok()?;
    let mut rec = [0u8; 9];
    f.read_exact(&mut rec).ok()?;
    let len = u64::from_le_bytes(rec[1..9].try_into().ok()?);
    if rec[0] != mcap::records::op::METADATA || len > 1 << 30 {
        return None;
    }
    let mut body = vec![0u8; len as usize];
    f.read_exact(&mut body).ok()?;
    let mcap::records::Record::Metadata(m) =
        mcap::read::parse_record(mcap::records::op::METADATA, &body).ok()?
    else {
        return None;
    };
    let t: f64 = m.metadata.get(METADATA_RESUME_TIME)?.parse().ok()?;
    Some(crate::sim_time_nanos(t))
}

/// The log time \[ns\] of the first message of the log at `path` on a topic written at every
/// instant (not `/boundary`, `/terrain`), for a part without resume metadata.
fn first_instant(path: &Path) -> Result<Option<u64>, ReadError> {
    let bytes = read(path)?;
    let mut first = None;
    scan_info(&bytes, path, |m| {
        if once(m.topic) {
            return ControlFlow::Continue(());
        }
        first = Some(m.log_time);
        ControlFlow::Break(())
    })?;
    Ok(first)
}

/// Topics written once per log, with the first frame.
fn once(topic: &str) -> bool {
    topic == TOPIC_BOUNDARY || topic == TOPIC_TERRAIN
}

fn read(path: &Path) -> Result<Vec<u8>, ReadError> {
    std::fs::read(path).map_err(|e| ReadError {
        path: path.to_path_buf(),
        what: format!("cannot read: {e}"),
    })
}

/// Reads the log files `parts` (in order, as [`run_log_parts`] lists them) as one log,
/// handing every message taken to `visit` in order; see the module's rules. Each file is
/// read as [`log_info`](super::log_info) reads one: cut short or damaged files give what can
/// be read.
pub fn read_run_log(
    parts: &[PathBuf],
    mut visit: impl FnMut(&LogMessage) -> Result<(), ReadError>,
) -> Result<RunLogInfo, ReadError> {
    // Where each part starts: its own resume time, else the first instant it holds.
    let mut starts = Vec::with_capacity(parts.len());
    for (k, p) in parts.iter().enumerate() {
        starts.push(match (k, resume_time(p)) {
            (0, _) => None,
            (_, Some(t)) => Some((t, true)),
            (_, None) => first_instant(p)?.map(|t| (t, false)),
        });
    }
    let mut topics = Topics::default();
    let mut out = Vec::with_capacity(parts.len());
    let mut seen_once: Vec<String> = Vec::new();
    for (k, path) in parts.iter().enumerate() {
        let after = starts[k].filter(|s| s.1).map(|s| s.0);
        // Up to the next part's resume time, or before its first instant.
        let upto =
            starts
                .get(k + 1)
                .copied()
                .flatten()
                .map(|(t, exact)| if exact { t } else { t.saturating_sub(1) });
        let last = k + 1 == parts.len();
        let bytes = read(path)?;
        let mut taken = 0;
        let mut failed = None;
        let mut once_here: Vec<String> = Vec::new();
        let info = scan_info(&bytes, path, |m| {
            let keep = if once(m.topic) {
                !seen_once.iter().any(|t| t == m.topic)
            } else if m.topic == TOPIC_INUNDATION {
                last
            } else {
                after.is_none_or(|a| m.log_time > a) && upto.is_none_or(|u| m.log_time <= u)
            };
            if !keep {
                return ControlFlow::Continue(());
            }
            if once(m.topic) && !once_here.iter().any(|t| t == m.topic) {
                once_here.push(m.topic.to_string());
            }
            topics.add(m);
            taken += 1;
            match visit(m) {
                Ok(()) => ControlFlow::Continue(()),
                Err(e) => {
                    failed = Some(e);
                    ControlFlow::Break(())
                }
            }
        })?;
        if let Some(e) = failed {
            return Err(e);
        }
        seen_once.extend(once_here);
        out.push(PartInfo {
            path: path.clone(),
            info,
            window: (after, upto),
            taken,
        });
    }
    let (topics, time_range) = topics.done();
    Ok(RunLogInfo {
        parts: out,
        topics,
        time_range,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_are_run_mcap_then_the_resumed_ones_by_step() {
        let dir = tempfile::tempdir().unwrap();
        for name in [
            "run-from-1200.mcap",
            "run.mcap",
            "run-from-300.mcap",
            "run-from-x.mcap",
            "other.mcap",
        ] {
            std::fs::write(dir.path().join(name), b"").unwrap();
        }
        let names = |p: &Path| -> Vec<String> {
            run_log_parts(p)
                .unwrap()
                .iter()
                .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
                .collect()
        };
        let want = ["run.mcap", "run-from-300.mcap", "run-from-1200.mcap"];
        assert_eq!(names(dir.path()), want);
        assert_eq!(names(&dir.path().join("run.mcap")), want);
        assert_eq!(names(&dir.path().join("other.mcap")), ["other.mcap"]);
        assert_eq!(
            names(&dir.path().join("run-from-300.mcap")),
            ["run-from-300.mcap"]
        );
        let empty = tempfile::tempdir().unwrap();
        let err = run_log_parts(empty.path()).unwrap_err().to_string();
        assert!(err.contains("no run.mcap"), "{err}");
    }
}
