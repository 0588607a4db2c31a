//! The arguments of `runup bench`.

use clap::Args;

/// Arguments of `runup bench`.
#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Print one JSON object per measured run (one per line) instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Case to run (see --list); all of them if omitted.
    #[arg(long)]
    pub case: Option<String>,
    /// Rescale the case's spacings to reach about this many fluid particles (e.g. 3e5).
    #[arg(long, value_parser = parse_count)]
    pub particles: Option<usize>,
    /// Threads of the solver's pool (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Measured steps.
    #[arg(long, default_value_t = 10)]
    pub steps: u64,
    /// Warm-up steps before measuring.
    #[arg(long, default_value_t = 2)]
    pub warmup: u64,
    /// Time this many blocks of --steps steps one after the other and report the fastest
    /// (on a shared machine the fastest block is the one least disturbed by other programs).
    #[arg(long, default_value_t = 1)]
    pub repeat: u64,
    /// Time per step against N: run the case (default dam_break_h13) at each of --sizes.
    #[arg(long)]
    pub scaling: bool,
    /// Fluid particle counts for --scaling, comma-separated (1e6 takes ~2 GB and minutes).
    #[arg(long, value_delimiter = ',', value_parser = parse_count, default_value = "1e4,3e4,1e5")]
    pub sizes: Vec<usize>,
    /// Two-thread speed-up measured in one process: one solver (default case f32_paper)
    /// steps its blocks alternately in a 1-thread pool and a pool of --threads threads (0: all
    /// cores), --repeat pairs of adjacent blocks (ABBA order), and the speed-up of each pair
    /// is reported. Adjacent blocks share the machine's load, so the ratio is steadier than
    /// that of two separate runs on a shared machine.
    #[arg(long, conflicts_with = "scaling")]
    pub speedup: bool,
    /// Override a scene key of the case (repeatable), after the case's own overrides, e.g.
    /// --set solver.simd=avx2 (under valgrind, which has no AVX-512).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// List the cases and exit.
    #[arg(long)]
    pub list: bool,
}

fn parse_count(s: &str) -> Result<usize, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number of particles (e.g. 1e5 or 100000)"))?;
    if !(v.is_finite() && v >= 1.0) {
        return Err(format!("`{s}`: give at least 1 particle"));
    }
    Ok(v.round() as usize)
}
