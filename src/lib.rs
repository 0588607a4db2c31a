//! runup: a 3D SPH simulator of tsunamis running up real coastlines.
//!
//! This crate is the wiring: the threaded pipeline that joins the stages with bounded channels
//! ([`pipeline`]) around a scene that `runup-scene` loads and prepares, and the benchmark
//! ([`mod@bench`]), and scenario ensembles ([`sweep`]). The physics lives in the `stages/` crates.
//! [`logs`] holds `runup info`, `runup export` and the log size estimate; [`study`] runs
//! `runup study` (error against cost over a grid of settings) and the calibration of
//! `runup check --calibrate`. [`resume`] builds a run's solver, fresh or from a checkpoint,
//! and decides which checkpoints may be resumed; [`process`] holds the thread pools and CPU time.

pub mod bench;
pub mod census;
pub mod lock;
pub mod logs;
#[cfg(feature = "mpi")]
pub mod mpi_comm;
pub mod outdir;
pub mod pipeline;
pub mod preview;
pub mod process;
pub mod ranks;
pub mod render;
pub mod resume;
pub mod study;
pub mod sweep;

/// This build's version as every run records it (`--version`, the MCAP metadata, checkpoints,
/// `summary.json`): the crate version and, after a `+`, the git revision it was built from
/// (12 hex digits, `-dirty` with uncommitted changes to the code; `unknown` outside git).
pub const VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), "+", env!("RUNUP_GIT_REVISION"));

/// An error and its causes, `: `-joined (as anyhow's `{:#}`), each cause once: a cause whose
/// text the message before it already holds (an error type that prints its source in its
/// own message too) is left out.
pub fn error_text(e: &anyhow::Error) -> String {
    causes_once(e.chain())
}

/// [`error_text`] of a plain error: it and its [`source`](std::error::Error::source)s.
pub fn error_chain(e: &(dyn std::error::Error + 'static)) -> String {
    causes_once(std::iter::successors(Some(e), |c| c.source()))
}

/// The causes `: `-joined, each once.
fn causes_once<'a>(chain: impl Iterator<Item = &'a (dyn std::error::Error + 'static)>) -> String {
    let mut text = String::new();
    for cause in chain {
        let c = cause.to_string();
        if text.is_empty() {
            text = c;
        } else if !c.is_empty() && !text.contains(&c) {
            text.push_str(": ");
            text.push_str(&c);
        }
    }
    text
}

/// The crate version part of a recorded [`VERSION`] (before the `+`): what decides whether a
/// checkpoint resumes without `--force`.
pub fn release_of(version: &str) -> &str {
    version.split('+').next().unwrap_or(version)
}

/// Makes the allocator hand large freed blocks back to the system at once (glibc: a fixed
/// 1 MiB mmap threshold instead of the dynamic one, which after the first large free serves
/// later large blocks from the heap, where freed memory stays resident). The step's arrays
/// are allocated once, so this costs only page faults at set-up and per snapshot copy; it
/// keeps the resident size near the live heap (`runup bench`: 333 → 247 B per particle on
/// `f32_dam_break_h13`). No effect on other C libraries.
pub fn return_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets an allocator parameter; called before any thread starts.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 1 << 20);
    }
}

/// Hands the pages of the heap's free blocks back to the system (glibc's `malloc_trim`):
/// called once the solver is set up, so what the scene's generation freed below the
/// heap's top (which glibc keeps resident) does not stay resident for the whole run. No
/// effect on other C libraries.
pub fn trim_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only releases free pages; it takes the allocator's own locks.
    unsafe {
        libc::malloc_trim(0);
    }
}
