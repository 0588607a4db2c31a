//! A kill loses no frame a checkpoint covers: a run killed with SIGKILL right after a
//! checkpoint appears holds every frame and diagnostics row up to it (read by our reader and,
//! where `RUNUP_PYTHON` was set at build time, by Python's `mcap`); a run killed twice and
//! resumed reads as one log equal to the uninterrupted run's (`runup info` and `runup export`
//! on the folder); `runup info` reports a damaged chunk first.

mod common;

use runup_writers::{newest_checkpoint, read_checkpoint, read_run_log, sim_time_nanos};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The scene file and an uninterrupted run of it (`ref/`), made once for the tests here.
fn reference() -> &'static (tempfile::TempDir, PathBuf) {
    static REF: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    REF.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let scene = dir.path().join("scene.toml");
        std::fs::write(&scene, common::checkpointed_piston_tank()).unwrap();
        let out = runup(&[
            "run",
            scene.to_str().unwrap(),
            "--out",
            &s(&dir.path().join("ref")),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        (dir, scene)
    })
}

fn s(p: &Path) -> String {
    p.to_str().unwrap().to_string()
}

fn runup(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_runup"))
        .args(args)
        .output()
        .unwrap()
}

/// Starts `runup ARGS` and kills it (SIGKILL) as soon as `out` holds a checkpoint newer than
/// `after`; returns that checkpoint.
fn kill_after_checkpoint(args: &[&str], out: &Path, after: Option<&Path>) -> PathBuf {
    let mut child = Command::new(env!("CARGO_BIN_EXE_runup"))
        .args(args)
        .args(["--threads", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let newer = || newest_checkpoint(out).filter(|c| Some(c.as_path()) != after);
    while newer().is_none() && t0.elapsed() < Duration::from_secs(120) {
        assert!(child.try_wait().unwrap().is_none(), "the run ended before");
        std::thread::sleep(Duration::from_millis(1));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    newer().expect("no checkpoint appeared")
}

/// Every message of a log (a run folder: its parts as one), as (log time, topic), sorted.
fn instants(path: &Path, alone: bool) -> Vec<(u64, String)> {
    let parts = if alone {
        vec![path.to_path_buf()]
    } else {
        runup_writers::run_log_parts(path).unwrap()
    };
    let mut all = Vec::new();
    read_run_log(&parts, |m| {
        all.push((m.log_time, m.topic.to_string()));
        Ok(())
    })
    .unwrap();
    all.sort();
    all
}

fn csv_rows(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("diagnostics.csv"))
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

#[test]
fn a_kill_right_after_a_checkpoint_loses_nothing_it_covers() {
    let (dir, scene) = reference();
    let want_all = instants(&dir.path().join("ref"), false);
    let killed = dir.path().join("killed");
    let ck = kill_after_checkpoint(&["run", &s(scene), "--out", &s(&killed)], &killed, None);
    let c = read_checkpoint(&ck).unwrap();
    let t = sim_time_nanos(c.time);
    let want: Vec<_> = want_all
        .iter()
        .filter(|(time, topic)| *time <= t && topic != "/inundation")
        .cloned()
        .collect();
    let frames = want.iter().filter(|m| m.1 == "/particles").count();
    let rows = want.iter().filter(|m| m.1 == "/diagnostics").count();
    assert!(frames >= 4 && rows >= 10, "{frames} frames, {rows} rows");
    let log = killed.join("run.mcap");
    let got: Vec<_> = instants(&log, true)
        .into_iter()
        .filter(|m| m.0 <= t)
        .collect();
    assert_eq!(
        got, want,
        "the log up to the checkpoint at t = {} s",
        c.time
    );
    // The CSV too: its rows up to the checkpoint are the reference's.
    let rows_ref = csv_rows(&dir.path().join("ref"));
    let rows_killed = csv_rows(&killed);
    assert_eq!(rows_killed[..=rows], rows_ref[..=rows]);

    // Python's mcap reader, CRCs checked, finds the same messages before the cut.
    if cfg!(runup_python) {
        let py = std::env::var("RUNUP_PYTHON").expect("RUNUP_PYTHON was set at build time");
        let script = "import sys\nfrom mcap.reader import NonSeekingReader\n\
            with open(sys.argv[1], 'rb') as f:\n    try:\n        for _, ch, m in \
            NonSeekingReader(f, validate_crcs=True).iter_messages(log_time_order=False):\n\
            \x20           print(m.log_time, ch.topic)\n    except Exception as e:\n\
            \x20       print('end:', repr(e), file=sys.stderr)\n";
        let out = Command::new(py)
            .args(["-c", script, &s(&log)])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let mut theirs: Vec<(u64, String)> = String::from_utf8_lossy(&out.stdout)
            .lines()
            .map(|l| {
                let (a, b) = l.split_once(' ').unwrap();
                (a.parse().unwrap(), b.to_string())
            })
            .filter(|m: &(u64, String)| m.0 <= t)
            .collect();
        theirs.sort();
        assert_eq!(theirs, want, "Python's mcap");
    }
}

/// The topic table of `runup info` (topic, schema, messages, bytes, first, last).
fn table(info: &str) -> Vec<String> {
    info.lines()
        .skip_while(|l| !l.starts_with("topic "))
        .filter(|l| l.starts_with('/'))
        .map(String::from)
        .collect()
}

#[test]
fn a_run_killed_twice_and_resumed_reads_as_one_log() {
    let (dir, scene) = reference();
    let out = dir.path().join("twice");
    let first = kill_after_checkpoint(&["run", &s(scene), "--out", &s(&out)], &out, None);
    let second = kill_after_checkpoint(&["resume", &s(&first)], &out, Some(&first));
    let done = runup(&["resume", &s(&second), "--threads", "2"]);
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let steps = |p: &Path| read_checkpoint(p).unwrap().step;
    let parts = runup_writers::run_log_parts(&out).unwrap();
    let names: Vec<String> = parts
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "run.mcap".to_string(),
            format!("run-from-{:012}.mcap", steps(&first)),
            format!("run-from-{:012}.mcap", steps(&second)),
        ]
    );
    let reference = dir.path().join("ref");
    assert_eq!(instants(&out, false), instants(&reference, false));

    let info = |p: &Path| {
        let o = runup(&["info", &s(p)]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let (ours, theirs) = (info(&out), info(&reference.join("run.mcap")));
    assert!(ours.contains("3 log files read as one log"), "{ours}");
    assert_eq!(table(&ours), table(&theirs), "{ours}\n{theirs}");
    // Given the run.mcap, the same; alone, only the first part.
    assert_eq!(table(&info(&out.join("run.mcap"))), table(&theirs));
    let o = runup(&["info", &s(&out.join("run.mcap")), "--alone"]);
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("log: "));

    let export = |p: &Path, to: &Path| {
        let o = runup(&["export", &s(p), "--csv", &s(to)]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(to)
            .unwrap()
            .map(|e| {
                let p = e.unwrap().path();
                (
                    p.file_name().unwrap().to_string_lossy().into_owned(),
                    std::fs::read(&p).unwrap(),
                )
            })
            .collect();
        files.sort();
        files
    };
    let ours = export(&out, &dir.path().join("csv-twice"));
    let theirs = export(&reference, &dir.path().join("csv-ref"));
    assert_eq!(ours.len(), 1 + 21, "the boundary and 21 frames");
    assert!(ours == theirs, "the exports differ");
}

/// The byte offsets of a log's chunk records (walking the record framing).
fn chunk_offsets(bytes: &[u8]) -> Vec<(usize, usize)> {
    let (mut pos, mut chunks) = (8, Vec::new());
    while pos + 9 <= bytes.len() {
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        if bytes[pos] == 0x06 {
            chunks.push((pos, len));
        }
        pos += 9 + len;
    }
    chunks
}

#[test]
fn info_reports_a_damaged_chunk_first() {
    let (dir, _) = reference();
    let log = dir.path().join("ref").join("run.mcap");
    let bytes = std::fs::read(&log).unwrap();
    let chunks = chunk_offsets(&bytes);
    assert!(chunks.len() >= 4, "{} chunks", chunks.len());
    let total = instants(&log, true).len();
    let (at, len) = chunks[2];
    let mut flipped = bytes.clone();
    flipped[at + 9 + len / 2] ^= 0x01;
    let bad = dir.path().join("flipped.mcap");
    std::fs::write(&bad, &flipped).unwrap();
    let o = runup(&["info", &s(&bad)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    let mut lines = text.lines();
    let first = lines.next().unwrap();
    let recovered = instants(&bad, true).len();
    let lost = total - recovered;
    assert!(lost > 0 && recovered > lost, "{recovered} of {total}");
    assert!(
        first.contains(&format!(
            "DAMAGED: 1 record could not be read and was skipped, {recovered} messages \
             recovered, {lost} lost; summary and footer present"
        )),
        "{text}"
    );
    let second = lines.next().unwrap();
    assert!(
        second.starts_with(&format!("  damaged: chunk 2 at byte {at}: "))
            && second.contains(&format!("; {lost} messages lost, t = ")),
        "{text}"
    );
    // The chunks after the damaged one are read: the last frame is there.
    assert_eq!(instants(&bad, true).last(), instants(&log, true).last());

    // The first chunk, where the log defines its schemas and channels, damaged: the
    // messages after it still resolve their topics from the summary.
    let (at, len) = chunks[0];
    let mut first_bad = bytes.clone();
    first_bad[at + 9 + len / 2] ^= 0x01;
    let bad = dir.path().join("first.mcap");
    std::fs::write(&bad, &first_bad).unwrap();
    let got = instants(&bad, true);
    let want = instants(&log, true);
    assert!(
        !got.is_empty() && got.len() < want.len(),
        "{} of {}",
        got.len(),
        want.len()
    );
    assert!(
        got.iter().all(|m| want.contains(m)),
        "a message read wrongly"
    );
    assert_eq!(got.last(), want.last());

    // Cut in the middle of its last chunk: said first, with what was recovered.
    let (at, len) = *chunks.last().unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..at + len / 2]).unwrap();
    let o = runup(&["info", &s(&cut)]);
    let text = String::from_utf8_lossy(&o.stdout);
    let recovered = instants(&cut, true).len();
    let mut lines = text.lines();
    assert!(lines.next().unwrap().contains("INCOMPLETE"), "{text}");
    assert_eq!(
        lines.next().unwrap(),
        format!(
            "  read up to the last complete chunk; then: cut short in a chunk record at byte \
             {at} ({} bytes, {} there) ({recovered} messages recovered)",
            len,
            len / 2 - 9
        ),
        "{text}"
    );
}
