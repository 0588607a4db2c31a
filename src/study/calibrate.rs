//! `runup check --calibrate [N]`: the projected wall time of a scene, from timing N steps of
//! the actual generated scene.

use anyhow::Result;
use runup_scene::Prepared;
use runup_solver::Solver;
use std::time::Instant;

/// A calibration run's timing and the projection made from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// Solver threads.
    pub threads: usize,
    /// Building the solver (cell lists, first neighbour search, first dt) \[s\].
    pub setup_s: f64,
    /// Steps timed (after one untimed warm-up step).
    pub steps: u64,
    /// Mean wall time per timed step \[s\].
    pub s_per_step: f64,
    /// Mean CPU time of the process per timed step \[s\].
    pub cpu_s_per_step: f64,
    /// Mean dt over the timed steps \[s\].
    pub mean_dt: f64,
    /// Steps to the scene's end time at that mean dt.
    pub projected_steps: f64,
    /// projected_steps × s_per_step \[s\].
    pub projected_wall_s: f64,
    /// Steps to the end time once the fluid moves: the acoustic dt bound cfl·h/(c_s + |v|max)
    /// with |v|max = 2 V instead of the timed steps' (a fluid at rest), V the scene's
    /// characteristic velocity. The paper scene's flow reaches 1.6–2.1 V (docs/paper.md).
    pub projected_steps_flowing: f64,
    /// projected_steps_flowing × s_per_step \[s\].
    pub projected_wall_flowing_s: f64,
    /// projected_steps × cpu_s_per_step / threads \[s\]: the wall time if the threads had
    /// their cores to themselves.
    pub projected_idle_s: f64,
}

/// Times `steps` steps of the prepared scene (after one warm-up step) in a pool of `threads`
/// threads (0: all cores) and projects the wall time to `run.end_time`.
pub fn calibrate(p: &Prepared, steps: u64, threads: usize) -> Result<Calibration> {
    let (pool, threads) = crate::process::thread_pool(threads, "runup-calibrate")?;
    let steps = steps.max(1);
    let end = p.scene.run.end_time;
    let cfg = p.scene.solver.clone();
    let (c_s, v) = (p.derived.sound_speed, p.derived.velocity);
    let gen = p.generated.clone();
    Ok(pool.install(|| {
        let t0 = Instant::now();
        let mut s = Solver::new(&cfg, gen);
        let setup_s = t0.elapsed().as_secs_f64();
        s.step(end);
        let (time0, t1, c1) = (s.state().time, Instant::now(), crate::process::cpu_time());
        for _ in 0..steps {
            s.step(end);
        }
        let wall = t1.elapsed().as_secs_f64();
        let cpu = crate::process::cpu_time() - c1;
        let mean_dt = (s.state().time - time0) / steps as f64;
        let s_per_step = wall / steps as f64;
        let projected_steps = if mean_dt > 0.0 {
            (end / mean_dt).ceil()
        } else {
            f64::NAN
        };
        // The timed steps' fluid is (nearly) at rest: once it moves at 2 V the acoustic bound
        // is c_s / (c_s + 2 V) of theirs (where the force or viscous bound does not rule).
        let flowing = (projected_steps * (c_s + 2.0 * v) / c_s).ceil();
        Calibration {
            threads,
            setup_s,
            steps,
            s_per_step,
            cpu_s_per_step: cpu / steps as f64,
            mean_dt,
            projected_steps,
            projected_wall_s: projected_steps * s_per_step,
            projected_steps_flowing: flowing,
            projected_wall_flowing_s: flowing * s_per_step,
            projected_idle_s: projected_steps * cpu / steps as f64 / threads as f64,
        }
    }))
}

/// A duration in s, min or h, whichever reads best.
pub fn human(seconds: f64) -> String {
    if !seconds.is_finite() {
        "unknown".into()
    } else if seconds < 120.0 {
        format!("{seconds:.1} s")
    } else if seconds < 7200.0 {
        format!("{:.1} min", seconds / 60.0)
    } else {
        format!("{:.1} h", seconds / 3600.0)
    }
}
