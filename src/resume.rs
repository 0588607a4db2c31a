//! Where a run starts: the solver built from the generated particles, or restored from a
//! checkpoint so that the run continues bit for bit.

use runup_solver::{Comm, IntegratorState, SlotRates, Solver};
use runup_state::Checkpoint;

/// The solver of a run: from the generated particles, or continuing `resume`; as one rank of
/// `comm` (collective). Returns it with the next diagnostics and frame instants.
pub fn build_solver(
    cfg: &runup_solver::SolverConfig,
    generated: runup_particles::Generated,
    resume: Option<Checkpoint>,
    comm: Box<dyn Comm>,
) -> std::result::Result<(Solver, (f64, f64)), String> {
    let built = build(cfg, generated, resume, comm);
    crate::trim_freed_memory();
    built
}

/// [`build_solver`]'s work.
fn build(
    cfg: &runup_solver::SolverConfig,
    generated: runup_particles::Generated,
    resume: Option<Checkpoint>,
    comm: Box<dyn Comm>,
) -> std::result::Result<(Solver, (f64, f64)), String> {
    match resume {
        None => Ok((Solver::new_on(cfg, generated, comm)?, (0.0, 0.0))),
        Some(c) => {
            let state = IntegratorState {
                time: c.time,
                step: c.step,
                dt: c.dt,
                dt_limit: c.dt_limit,
                lost: c.lost,
                energy: c.energy,
            };
            let rates = SlotRates {
                acc: c.acc,
                drho: c.drho,
                drift: c.drift,
            };
            let s = Solver::restore_on(cfg, generated, c.particles, rates, state, comm)
                .map_err(|e| format!("cannot resume: {e}"))?;
            Ok((s, (c.next_diagnostics, c.next_frame)))
        }
    }
}
