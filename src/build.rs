//! Build script of the `runup` binary: records the source tree's git revision as
//! `RUNUP_GIT_REVISION` (short hash, "-dirty" if tracked files differ from it; "unknown"
//! without git or a repository, e.g. from a source archive), which `runup bench` reports.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    // --no-optional-locks: `status` must not rewrite the index, or this script would re-run
    // on every build.
    let out = Command::new("git")
        .arg("--no-optional-locks")
        .args(args)
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    Some(String::from_utf8(out.stdout).ok()?.trim().to_string())
}

fn main() {
    // Tests that read `../shared/data` are ignored unless RUNUP_REFERENCE_DATA names it at
    // build time (`#[cfg_attr(not(runup_reference_data), ignore = ...)]`): listed as ignored,
    // never "skipped" and passed.
    println!("cargo:rustc-check-cfg=cfg(runup_reference_data)");
    // The same for the test that runs the Python consumer of docs/outputs.md (`cfg(runup_python)`).
    println!("cargo:rustc-check-cfg=cfg(runup_python)");
    println!("cargo:rerun-if-env-changed=RUNUP_PYTHON");
    if std::env::var_os("RUNUP_PYTHON").is_some_and(|d| !d.is_empty()) {
        println!("cargo:rustc-cfg=runup_python");
    }
    println!("cargo:rerun-if-env-changed=RUNUP_REFERENCE_DATA");
    if std::env::var_os("RUNUP_REFERENCE_DATA").is_some_and(|d| !d.is_empty()) {
        println!("cargo:rustc-cfg=runup_reference_data");
    }
    let revision = match git(&["rev-parse", "--short=12", "HEAD"]) {
        Some(rev) => match git(&["status", "--porcelain", "--untracked-files=no"]) {
            Some(s) if !s.is_empty() => format!("{rev}-dirty"),
            _ => rev,
        },
        None => "unknown".to_string(),
    };
    println!("cargo:rustc-env=RUNUP_GIT_REVISION={revision}");
    // Re-run when HEAD moves (checkout, commit) or the code that is measured changes (the dirty
    // flag); edits to tests/ or tools/ alone leave the flag as it was.
    for p in ["HEAD", "index", "packed-refs"] {
        if let Some(path) = git(&["rev-parse", "--git-path", p]) {
            println!("cargo:rerun-if-changed={path}");
        }
    }
    if let Some(r) = git(&["symbolic-ref", "-q", "HEAD"]) {
        if let Some(path) = git(&["rev-parse", "--git-path", &r]) {
            println!("cargo:rerun-if-changed={path}");
        }
    }
    for p in ["Cargo.toml", "Cargo.lock", "src", "stages", "configs"] {
        println!("cargo:rerun-if-changed={p}");
    }
}
