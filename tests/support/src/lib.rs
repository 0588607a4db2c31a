//! Helpers shared by runup's tests (the binary's in `tests/`, the solver's in
//! `stages/solver/tests/`): scene texts, the published figures they are checked against, and
//! the loss budget every test that runs the solver asserts ([`assert_losses`]).

use runup_scene::{prepare, Prepared, Source};
use runup_solver::{IntegratorState, Solver};
use runup_state::{Kind, Losses};
use std::path::Path;

/// A run whose losses a test bounds: a solver, its state, a run's [`Losses`] (e.g. the
/// pipeline's `Summary::losses`, or [`summary_losses`] of a folder).
pub trait Lossy {
    /// The losses so far.
    fn losses(&self) -> &Losses;
    /// Fluid particles still in the run with a non-finite position, velocity or density (a
    /// step's last kick may make one, removed by the next step).
    fn non_finite_fluid(&self) -> usize {
        0
    }
}

impl Lossy for Losses {
    fn losses(&self) -> &Losses {
        self
    }
}

impl Lossy for IntegratorState {
    fn losses(&self) -> &Losses {
        &self.losses
    }
}

impl Lossy for Solver {
    fn losses(&self) -> &Losses {
        Solver::losses(self)
    }
    fn non_finite_fluid(&self) -> usize {
        let p = self.particles();
        (0..p.len())
            .filter(|&i| {
                p.kind[i] == Kind::Fluid
                    && !(p.pos[i]
                        .iter()
                        .chain(p.vel[i].iter())
                        .all(|c| c.is_finite())
                        && p.rho[i].is_finite())
            })
            .count()
    }
}

/// Asserts a test's loss budget: no fluid particle non-finite (neither removed as such nor
/// still in the run) and at most `budget` fluid particles lost for any reason (left the
/// domain or the density range). A test states its budget, 0 unless the scene is meant to
/// lose water, with the measured value beside it; this prints the measured losses (see them
/// with `--nocapture`). Returns the total lost.
#[track_caller]
pub fn assert_losses(run: &impl Lossy, budget: u64, what: &str) -> u64 {
    let l = run.losses();
    let first: Vec<String> = l.first.iter().map(|p| format!("\n  {p}")).collect();
    println!(
        "{what}: {} lost of a budget of {budget} ({})",
        l.total(),
        l.by_reason()
    );
    let left = run.non_finite_fluid();
    assert!(
        l.non_finite == 0 && left == 0,
        "{what}: the run blew up: {} particles removed as non-finite, {left} non-finite still in \
         it; first lost:{}",
        l.non_finite,
        first.concat()
    );
    assert!(
        l.total() <= budget,
        "{what}: {} particles lost ({}), over the test's budget of {budget}; first lost:{}",
        l.total(),
        l.by_reason(),
        first.concat()
    );
    l.total()
}

/// The losses a run wrote into `summary.json` in the folder `out`.
pub fn summary_losses(out: &Path) -> Losses {
    let path = out.join("summary.json");
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let v: serde_json::Value = serde_json::from_str(&text).expect("summary.json is JSON");
    serde_json::from_value(v["losses"].clone()).expect("summary.json has its losses")
}

/// Prepares a scene from TOML text.
pub fn scene(text: &str) -> Prepared {
    prepare(
        &Source::Text {
            text: text.to_string(),
            name: "test scene".into(),
        },
        &[],
    )
    .expect("test scene is valid")
}

/// Prepares a scene from TOML text with the paper's model (`solver.preset = "debroux2001"`:
/// no density diffusion or viscosity added), for tests that measure an effect against it.
pub fn paper_scene(text: &str) -> Prepared {
    prepare(
        &Source::Text {
            text: text.to_string(),
            name: "test scene".into(),
        },
        &["solver.preset=debroux2001".to_string()],
    )
    .expect("test scene is valid")
}

/// A rectangular tank with one water block.
pub fn tank(size: [f64; 3], water: [[f64; 3]; 2], dp: f64, end_time: f64, extra: &str) -> String {
    format!(
        r#"
[run]
end_time = {end_time}
diagnostics_interval = {di}
frame_interval = 0.0

[particles]
setup = "tank"
fluid_spacing = {dp}

[particles.tank]
size = [{}, {}, {}]
fluid = [ {{ min = [{}, {}, {}], max = [{}, {}, {}] }} ]

{extra}
"#,
        size[0],
        size[1],
        size[2],
        water[0][0],
        water[0][1],
        water[0][2],
        water[1][0],
        water[1][1],
        water[1][2],
        di = end_time / 50.0
    )
}

/// Martin & Moyce (1952), Fig. 3, n² = 2 (column height 2a), a = 2.25 in: surge front
/// (T = t·sqrt(2g/a), Z = x/a), digitised by the PySPH authors (pypr/pysph,
/// `pysph/examples/db_exp_data.py`, BSD-3), as in
/// `../shared/data/dam_break/martin_moyce_1952_a225in.txt`; the points before the front
/// reaches x = 5a.
pub const MARTIN_MOYCE: [(f64, f64); 6] = [
    (0.832, 1.217),
    (1.219, 1.474),
    (1.997, 2.292),
    (2.547, 2.995),
    (3.345, 4.134),
    (4.034, 4.944),
];
