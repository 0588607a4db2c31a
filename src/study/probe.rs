//! What a reference case measures in one run: the trait every case's probe implements.

use runup_solver::Solver;
use runup_state::Generated;

/// What one case measures in one run.
pub trait Probe {
    /// Sets the initial state before the solver is built (e.g. a velocity field).
    fn initialise(&self, _gen: &mut Generated) {}
    /// The instants to observe, ascending \[s\].
    fn times(&self) -> Vec<f64>;
    /// Observes the solver, which stands at the instant `times()[k]`.
    fn observe(&mut self, k: usize, s: &Solver);
    /// The metrics, in the order of [`Reference::metric_names`] (NaN where not computable).
    ///
    /// [`Reference::metric_names`]: super::cases::Reference::metric_names
    fn metrics(&self) -> Vec<f64>;
    /// The observed series behind the first metric, (instant, value) in the case's units,
    /// for the self-convergence against the finest run (empty: none).
    fn series(&self) -> Vec<(f64, f64)> {
        Vec::new()
    }
}
