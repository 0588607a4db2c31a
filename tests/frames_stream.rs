//! `runup run SCENE --frames -`: the Python consumer of `docs/outputs.md`, fed the binary's
//! stdout, reads the same positions as the run's MCAP log holds, frame for frame.
//!
//! The consumer test needs a Python with the `mcap` and `foxglove-schemas-protobuf` packages:
//! `RUNUP_PYTHON` names it at build time (CI sets it to its venv); without it that test is
//! ignored. Also: `--frames` into a named pipe waits for its reader and stops on SIGTERM.

mod common;

use foxglove::messages::PointCloud;
use foxglove::Decode;
use std::process::{Command, Stdio};

/// The Python snippet between the `frames-consumer` markers of `docs/outputs.md`.
fn consumer_snippet() -> String {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/outputs.md"))
        .expect("docs/outputs.md");
    let start = doc
        .find("<!-- frames-consumer: begin -->")
        .expect("docs/outputs.md has the frames-consumer begin marker");
    let end = doc
        .find("<!-- frames-consumer: end -->")
        .expect("docs/outputs.md has the end marker");
    let block = &doc[start..end];
    let code = block
        .split("```python\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("a ```python block between the markers");
    code.to_string()
}

/// The Python named by `RUNUP_PYTHON` (the test that needs it is ignored unless it was set at
/// build time, `cfg(runup_python)`); a missing one, or one without the packages, fails.
fn python() -> String {
    let py = std::env::var("RUNUP_PYTHON")
        .expect("RUNUP_PYTHON not set: this test runs the Python consumer of docs/outputs.md");
    let ok = Command::new(&py)
        .args(["-c", "import mcap, foxglove_schemas_protobuf"])
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        ok,
        "RUNUP_PYTHON={py} lacks mcap or foxglove-schemas-protobuf"
    );
    py
}

fn tiny_scene(dir: &std::path::Path) -> std::path::PathBuf {
    let scene = dir.join("tank.toml");
    let text = common::tank(
        [0.4, 0.05, 0.25],
        [[0.0, 0.0, 0.0], [0.1, 0.05, 0.2]],
        0.0125,
        0.05,
        "[solver.viscosity]\nalpha = 0.02\n",
    )
    .replace("frame_interval = 0.0", "frame_interval = 0.005");
    std::fs::write(&scene, text).unwrap();
    scene
}

#[test]
fn a_reader_that_quits_early_stops_the_stream_not_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let scene = tiny_scene(dir.path());
    let out = dir.path().join("out");
    let mut runup = Command::new(env!("CARGO_BIN_EXE_runup"))
        .arg("run")
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .args(["--frames", "-", "--threads", "1"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read the start of the stream, then hang up.
    let mut head = [0u8; 8];
    std::io::Read::read_exact(runup.stdout.as_mut().unwrap(), &mut head).unwrap();
    assert_eq!(&head, b"\x89MCAP0\r\n");
    drop(runup.stdout.take());
    let run = runup.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(stderr.contains("the reader went away"), "{stderr}");
    // The run's own log is whole.
    let bytes = std::fs::read(out.join("run.mcap")).unwrap();
    let n = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == "/particles")
        .count();
    assert_eq!(n, 11);
}

#[test]
#[cfg_attr(
    not(runup_python),
    ignore = "runs Python: build and run with RUNUP_PYTHON naming one with mcap and \
              foxglove-schemas-protobuf (.ci/run makes it)"
)]
fn readme_consumer_reads_the_stdout_stream_as_the_mcap_holds_it() {
    let py = python();
    let dir = tempfile::tempdir().unwrap();
    let scene = tiny_scene(dir.path());
    let consumer = dir.path().join("consumer.py");
    std::fs::write(&consumer, consumer_snippet()).unwrap();

    let out = dir.path().join("out");
    let mut runup = Command::new(env!("CARGO_BIN_EXE_runup"))
        .arg("run")
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .args(["--frames", "-", "--threads", "1"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let reader = Command::new(&py)
        .arg(&consumer)
        .stdin(Stdio::from(runup.stdout.take().unwrap()))
        .output()
        .unwrap();
    let run = runup.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(
        stderr.contains("done:"),
        "the summary line goes to stderr: {stderr}"
    );
    assert!(
        reader.status.success(),
        "{}",
        String::from_utf8_lossy(&reader.stderr)
    );

    // One line per frame: log time [ns], point count, then x y z of every point.
    let lines: Vec<Vec<f64>> = String::from_utf8(reader.stdout)
        .unwrap()
        .lines()
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect();
    let bytes = std::fs::read(out.join("run.mcap")).unwrap();
    let frames: Vec<(u64, PointCloud)> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == "/particles")
        .map(|m| (m.log_time, PointCloud::decode(&*m.data).unwrap()))
        .collect();
    // A frame every 5 ms for 50 ms: 11, less those the writer skipped while the reader (a
    // Python process starting up on a loaded machine) fell behind; a skipped frame is skipped
    // in both, and the first and last are always there.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let (written, skipped) = (&summary["frames_written"], &summary["frames_skipped"]);
    assert_eq!(written.as_u64().unwrap() + skipped.as_u64().unwrap(), 11);
    assert_eq!(frames.len() as u64, written.as_u64().unwrap());
    assert!(frames.len() >= 2, "{} frames", frames.len());
    assert_eq!(lines.len(), frames.len());
    for (line, (t, cloud)) in lines.iter().zip(&frames) {
        assert_eq!(line[0], *t as f64);
        let n = cloud.data.len() / cloud.point_stride as usize;
        assert_eq!(line[1], n as f64);
        assert_eq!(line.len(), 2 + 3 * n);
        for (i, p) in cloud.data.chunks(cloud.point_stride as usize).enumerate() {
            for c in 0..3 {
                let v = f32::from_le_bytes(p[4 * c..4 * c + 4].try_into().unwrap());
                // Python prints the f32 widened to f64 exactly; parsing it back is exact.
                assert_eq!(line[2 + 3 * i + c], f64::from(v), "frame {t}, point {i}");
            }
        }
    }
}

/// `--frames` on a named pipe nobody reads: the run waits for a reader without blocking, and
/// SIGTERM (as Ctrl-C) ends the wait at once, saying so (it used to block before the first
/// step, deaf to Ctrl-C). With a reader the same pipe carries the log's frames.
#[test]
fn frames_into_a_pipe_nobody_reads_wait_and_stop_on_sigterm() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("frames.pipe");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: mkfifo on a path in our own temp folder.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/flume_beach.toml");
    let start = |out: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_runup"))
            .args(["run", scene, "--until", "0.05", "--frames"])
            .arg(&fifo)
            .arg("--out")
            .arg(dir.path().join(out))
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (took, out) = common::sigterm_after(start("a"), std::time::Duration::from_millis(1500));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(took.as_secs() < 5, "took {took:?}");
    assert_eq!(out.status.code(), Some(143), "128 + SIGTERM: {err}");
    assert!(
        err.contains("waiting for a reader") && err.contains("interrupted"),
        "{err}"
    );
    let child = start("b");
    let bytes = std::fs::read(&fifo).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(bytes.starts_with(b"\x89MCAP0\r\n"), "{} bytes", bytes.len());
}
