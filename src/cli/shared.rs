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

/// `--max-memory`: bytes, with an optional K, M, G or T suffix (powers of 1024; `GiB`, `GB`
/// and `G` alike), e.g. `8G` or `512MiB`.
pub fn memory_size(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let split = t.find(|c: char| c.is_ascii_alphabetic()).unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let shift = match unit
        .to_ascii_uppercase()
        .trim_end_matches("IB")
        .trim_end_matches('B')
    {
        "" => 0,
        "K" => 10,
        "M" => 20,
        "G" => 30,
        "T" => 40,
        _ => {
            return Err(format!(
                "{s:?}: unknown unit {unit:?}: give e.g. 8G, 512M or bytes"
            ))
        }
    };
    match num.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok((v * (1u64 << shift) as f64) as u64),
        _ => Err(format!(
            "{s:?}: give a size such as 8G, 512M or a number of bytes"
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

#[cfg(test)]
mod tests {
    use super::memory_size;

    #[test]
    fn memory_sizes_parse_with_units() {
        assert_eq!(memory_size("8G"), Ok(8 << 30));
        assert_eq!(memory_size("512MiB"), Ok(512 << 20));
        assert_eq!(memory_size("1.5 GB"), Ok(3 << 29));
        assert_eq!(memory_size("4096"), Ok(4096));
        assert!(memory_size("8X").unwrap_err().contains("unknown unit"));
        assert!(memory_size("-1G").is_err());
        assert!(memory_size("nanG").is_err());
    }
}
