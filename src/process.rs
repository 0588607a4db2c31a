//! What the process itself provides the runs: rayon pools capped at the machine's cores, and
//! the process's CPU time.

use anyhow::Result;

/// Process CPU time (user + system, all threads) \[s\].
pub fn cpu_time() -> f64 {
    // SAFETY: getrusage writes into the struct we pass; RUSAGE_SELF is always valid.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return 0.0;
    }
    let t = |tv: libc::timeval| tv.tv_sec as f64 + tv.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

/// A rayon pool of `threads` threads (0: all cores) named `name-N`, and its size. More
/// threads than cores are capped at the cores, with a warning: they would only wait on each
/// other (3,000 threads on 2 cores took minutes for a 0.5 s run).
pub fn thread_pool(threads: usize, name: &'static str) -> Result<(rayon::ThreadPool, usize)> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = match threads {
        0 => cores,
        t if t > cores => {
            tracing::warn!(
                "{t} threads asked for, but this machine has {cores} cores: using {cores} \
                 (more would only wait on each other)"
            );
            cores
        }
        t => t,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(move |i| format!("{name}-{i}"))
        .build()?;
    Ok((pool, threads))
}
