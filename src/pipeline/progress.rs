//! Progress shared between the solver thread and the main thread, and its display.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Progress shared between the solver thread and the main thread.
#[derive(Default)]
pub(super) struct Progress {
    pub time_us: AtomicU64,
    pub steps: AtomicU64,
    pub done: AtomicBool,
}

/// Shows progress until the solver is done: a bar on a terminal, else a log line every 10 s.
pub(super) fn report_progress(p: &Progress, end: f64, fluid: usize, bar: bool) {
    let pb = bar.then(|| {
        let pb = indicatif::ProgressBar::new((end * 1000.0).ceil() as u64);
        pb.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {msg} ETA {eta}")
                .expect("valid template"),
        );
        pb
    });
    let mut last_log = Instant::now();
    // The rate counts the steps taken since the first look (a resumed run starts at its
    // checkpoint's step count).
    let mut first: Option<(u64, Instant)> = None;
    while !p.done.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(200));
        let t = p.time_us.load(Ordering::Relaxed) as f64 * 1e-6;
        let steps = p.steps.load(Ordering::Relaxed);
        let (s0, t1) = *first.get_or_insert((steps, Instant::now()));
        let rate = steps.saturating_sub(s0) as f64 / t1.elapsed().as_secs_f64().max(1e-9);
        if let Some(pb) = &pb {
            pb.set_position((t * 1000.0) as u64);
            pb.set_message(format!(
                "t = {t:.2}/{end} s, {steps} steps, {rate:.0} steps/s"
            ));
        } else if last_log.elapsed() > Duration::from_secs(10) {
            last_log = Instant::now();
            tracing::info!(
                "t = {t:.3}/{end} s, {steps} steps, {rate:.1} steps/s, {:.3e} particle-steps/s",
                rate * fluid as f64
            );
        }
    }
    if let Some(pb) = pb {
        pb.finish_and_clear();
    }
}
