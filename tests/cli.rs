//! The command line as other tools see it: `--version` and every record of a run name the
//! git revision, the log written to a file or pipe carries no ANSI colour, an error prints
//! each cause once, and `--help` shows no Markdown escapes. Particle-loss budget of the one
//! run: none.

use std::process::{Command, Output};

const EXE: &str = env!("CARGO_BIN_EXE_runup");

fn runup(args: &[&str]) -> Output {
    Command::new(EXE).args(args).output().unwrap()
}

/// The revision part of a recorded version: `0.1.0+REV` with REV 12 hex digits (and
/// `-dirty` for a build with uncommitted changes) or `unknown` outside git.
fn assert_versioned(v: &str, what: &str) {
    let (release, rev) = v
        .split_once('+')
        .unwrap_or_else(|| panic!("{what}: `{v}` has no +REVISION"));
    assert_eq!(release, env!("CARGO_PKG_VERSION"), "{what}");
    let hex = rev.strip_suffix("-dirty").unwrap_or(rev);
    assert!(
        rev == "unknown" || (hex.len() == 12 && hex.bytes().all(|b| b.is_ascii_hexdigit())),
        "{what}: revision `{rev}`"
    );
}

/// `--version`, `summary.json`, the MCAP metadata and the checkpoint all carry the same
/// version + revision; the log, read from a pipe, has no colour codes.
#[test]
fn every_record_of_a_run_names_the_version_and_revision() {
    let o = runup(&["--version"]);
    let text = String::from_utf8(o.stdout).unwrap();
    let v = text.trim().strip_prefix("runup ").unwrap().to_string();
    assert_versioned(&v, "--version");

    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("tank.toml");
    std::fs::write(
        &scene,
        runup_testkit::tank(
            [0.4, 0.1, 0.2],
            [[0.0, 0.0, 0.0], [0.1, 0.1, 0.1]],
            0.02,
            0.02,
            "",
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = Command::new(EXE)
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .env_remove("NO_COLOR")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("INFO"), "no log on stderr: {err}");
    assert!(
        !err.contains('\x1b'),
        "ANSI escape in a redirected log: {err:?}"
    );

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["code_version"], v.as_str());
    runup_testkit::assert_losses(&runup_testkit::summary_losses(&out), 0, "versioned run");
    let mcap = out.join("run.mcap");
    let log = runup_writers::log_info(&std::fs::read(&mcap).unwrap(), &mcap).unwrap();
    assert_eq!(log.metadata["code_version"], v);
    let ck = runup_writers::newest_checkpoint(&out).unwrap();
    assert_eq!(runup_writers::read_checkpoint(&ck).unwrap().code_version, v);
}

/// A missing file's cause is printed once, not twice ("No such file or directory (os error
/// 2): No such file or directory (os error 2)"), for a checkpoint, a scene and a DEM.
#[test]
fn an_error_prints_each_cause_once() {
    let dir = tempfile::tempdir().unwrap();
    let gone = dir.path().join("checkpoint-000000000001.runup");
    let dem = format!("dem.path=\"{}\"", dir.path().join("missing.asc").display());
    let default = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/default.toml");
    for args in [
        vec!["resume", gone.to_str().unwrap()],
        vec!["check", dir.path().join("nope.toml").to_str().unwrap()],
        vec!["check", default, "--set", &dem],
    ] {
        let o = runup(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        println!("{args:?}: {err}");
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(err.matches("os error 2").count(), 1, "{args:?}: {err}");
        assert_eq!(err.matches("error:").count(), 1, "{args:?}: {err}");
    }
}

/// Every subcommand's `--help` is plain text: no rustdoc escapes such as `\[s\]`.
#[test]
fn help_text_has_no_markdown_escapes() {
    for cmd in [
        "run",
        "info",
        "export",
        "resume",
        "checkpoint",
        "sweep",
        "bench",
        "check",
        "study",
    ] {
        let o = runup(&[cmd, "--help"]);
        assert!(o.status.success(), "{cmd}");
        let text = String::from_utf8(o.stdout).unwrap();
        assert!(text.len() > 100, "{cmd}: {text}");
        assert!(
            !text.contains("\\[") && !text.contains("\\]") && !text.contains("\\_"),
            "runup {cmd} --help:\n{text}"
        );
    }
}
