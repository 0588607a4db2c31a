//! What the subcommands share: the scene source, the `--until` parser and the MPI ranks.

use anyhow::Result;
use runup_scene::Source;
use runup_solver::Comm;
use std::path::PathBuf;

/// The scene file, or the built-in default scene.
pub fn source(scene: Option<PathBuf>) -> Source {
    scene.map_or(Source::Builtin, Source::File)
}

/// A guard that keeps MPI up to the end of the command, and this rank's communicator.
pub type Ranks<G> = (G, Option<Box<dyn Comm>>);

/// `--until`: a simulated time, finite and not negative.
pub fn finite_time(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(t) if t.is_finite() && t >= 0.0 => Ok(t),
        Ok(t) => Err(format!(
            "{t} is not a time to stop at: give a finite time ≥ 0 in seconds"
        )),
        Err(e) => Err(format!(
            "{s:?}: {e}: give a time in seconds, e.g. --until 2.5"
        )),
    }
}

/// MPI guard (kept alive to the end of the command) and this rank's communicator, when the
/// binary has the `mpi` feature and an MPI launcher started it on several ranks.
#[cfg(feature = "mpi")]
pub fn ranks() -> Result<Ranks<Option<runup::mpi_comm::Mpi>>> {
    Ok(match runup::mpi_comm::init()? {
        Some((guard, comm)) => (Some(guard), Some(Box::new(comm))),
        None => (None, None),
    })
}

/// Without the `mpi` feature: one process (refused when an MPI launcher started several).
#[cfg(not(feature = "mpi"))]
pub fn ranks() -> Result<Ranks<()>> {
    let size = ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE"]
        .iter()
        .find_map(|v| std::env::var(v).ok())
        .and_then(|s| s.parse::<usize>().ok())
        .unwrap_or(1);
    if size > 1 {
        anyhow::bail!(
            "started by an MPI launcher on {size} ranks, but this runup was built without MPI: \
             rebuild with `cargo build --release --features mpi` (needs libopenmpi-dev)"
        );
    }
    Ok(((), None))
}
