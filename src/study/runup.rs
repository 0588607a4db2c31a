//! `case = "runup"`: a solitary wave running up a plane beach, against Synolakis' (1987)
//! non-breaking runup law R/d = 2.831 √(cot β) (H/d)^{5/4}.
//!
//! The scene is a tank flume with a floor profile (level, then the beach) and Goring's solitary
//! piston (`wavemaker.motion = "solitary"`, which gives H and d). The beach is the floor
//! segment that crosses the still-water level z = d; cot β is its run over its rise. At each
//! observed instant the water's edge on the beach is the highest bed point under a fluid
//! particle in touch with the bed (within `contact`·dp above the floor profile) that belongs to
//! the sheet of water connected to the sea (walking up the beach from the toe, the sheet ends at
//! the first gap wider than 2 dp: spray and droplets beyond it are not counted); its elevation above still water is R(t), and the runup R is the
//! largest R(t) of the run.
//!
//! Synolakis, C. E. (1987), "The runup of solitary waves", J. Fluid Mech. 185, 523–545, eq.
//! (4.5): valid for non-breaking waves, H/d < 0.818 (cot β)^{−10/9}, and √(H/d) ≫ 0.288 tan β.

use super::probe::Probe;
use anyhow::{anyhow, bail, Result};
use runup_particles::Floor;
use runup_scene::Prepared;
use runup_solver::Solver;
use runup_state::Kind;
use serde::{Deserialize, Serialize};

/// `case = "runup"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Runup {
    /// Simulated until this time \[s\] (past the runup's maximum).
    pub end: f64,
    /// Observation interval \[s\].
    #[serde(default = "default_interval")]
    pub interval: f64,
    /// A particle touches the bed when it is less than `contact`·dp above the floor profile.
    #[serde(default = "default_contact")]
    pub contact: f64,
}

fn default_interval() -> f64 {
    0.01
}

fn default_contact() -> f64 {
    3.0
}

impl Runup {
    /// Checks the parameters; errors name the key.
    pub fn validate(&self) -> Result<()> {
        if !(self.end > 0.0 && self.end.is_finite()) {
            bail!("reference.end = {}: a positive time [s]", self.end);
        }
        if !(self.interval > 0.0 && self.interval <= self.end) {
            bail!(
                "reference.interval = {}: in (0, end = {}] s",
                self.interval,
                self.end
            );
        }
        if !(self.contact >= 0.5 && self.contact <= 5.0) {
            bail!("reference.contact = {}: in [0.5, 5] (×dp)", self.contact);
        }
        Ok(())
    }

    /// The law's value for the scene, and the probe.
    pub(super) fn probe(&self, p: &Prepared) -> Result<Box<dyn Probe>> {
        Ok(Box::new(RunupProbe::new(p, self)?))
    }
}

/// The x of the water's edge on a beach rising from `toe`: of the fluid particles `(x, z)` in
/// touch with the bed (less than `contact` above `floor`) beyond the toe, walking up the beach
/// while the next lies within 2 `dp` (in x) of the last (one beyond a gap is spray or a
/// detached droplet). `None` when none touches.
pub fn sheet_edge(
    fluid: impl Iterator<Item = (f64, f64)>,
    floor: &Floor,
    toe: f64,
    contact: f64,
    dp: f64,
) -> Option<f64> {
    let mut touching: Vec<f64> = fluid
        .filter(|&(x, z)| x > toe && z - floor.at(x) < contact)
        .map(|(x, _)| x)
        .collect();
    touching.sort_by(f64::total_cmp);
    let mut edge: Option<f64> = None;
    for x in touching {
        if edge.is_some_and(|xe| x - xe > 2.0 * dp) {
            break;
        }
        edge = Some(x);
    }
    edge
}

/// Synolakis' (1987) runup law: R/d for a solitary wave of H/d on a beach of slope 1:cot β.
pub fn synolakis(h_over_d: f64, cot_beta: f64) -> f64 {
    2.831 * cot_beta.sqrt() * h_over_d.powf(1.25)
}

/// The beach of a floor profile: the segment crossing z = `depth`, as (toe x of the beach's
/// rising run, cot β, still-water shoreline x).
pub fn beach(floor: &[[f64; 2]], depth: f64) -> Option<(f64, f64, f64)> {
    let k = floor
        .windows(2)
        .position(|w| w[0][1] <= depth && w[1][1] > depth)?;
    let (a, b) = (floor[k], floor[k + 1]);
    let cot = (b[0] - a[0]) / (b[1] - a[1]);
    let shore = a[0] + (depth - a[1]) * cot;
    // The toe: where the bed first leaves its level before the beach.
    let toe = floor[..=k]
        .iter()
        .rev()
        .find(|q| q[1] <= floor[0][1])
        .map_or(a[0], |q| q[0]);
    Some((toe, cot, shore))
}

struct RunupProbe {
    floor: Floor,
    depth: f64,
    height: f64,
    cot: f64,
    toe: f64,
    dp: f64,
    contact: f64,
    times: Vec<f64>,
    /// (t, R(t)/d).
    edge: Vec<(f64, f64)>,
    /// Largest surface elevation above still water at the toe \[m\].
    toe_peak: f64,
}

impl RunupProbe {
    fn new(p: &Prepared, r: &Runup) -> Result<Self> {
        let tank = p.scene.particles.tank.as_ref().ok_or_else(|| {
            anyhow!("reference case runup needs a tank scene (particles.setup = \"tank\")")
        })?;
        let wave = p
            .generated
            .wavemaker
            .as_ref()
            .and_then(|w| w.motion.solitary())
            .ok_or_else(|| {
                anyhow!(
                    "reference case runup needs Goring's solitary piston (wavemaker.motion = \
                     \"solitary\")"
                )
            })?;
        let (depth, height) = (wave.depth, wave.height);
        let Some((toe, cot, _)) = beach(&tank.floor, depth) else {
            bail!(
                "reference case runup: no segment of particles.tank.floor rises through the \
                 still-water level z = {depth} m; give a beach, e.g. floor = [[x_toe, 0], [x_top, \
                 z_top]] with z_top > {depth}"
            );
        };
        let n = (r.end / r.interval).round().max(1.0) as usize;
        Ok(Self {
            floor: Floor::new(&tank.floor),
            depth,
            height,
            cot,
            toe,
            dp: p.generated.fluid_spacing,
            contact: r.contact,
            times: (1..=n).map(|k| r.end * k as f64 / n as f64).collect(),
            edge: Vec::new(),
            toe_peak: f64::NEG_INFINITY,
        })
    }
}

impl Probe for RunupProbe {
    fn times(&self) -> Vec<f64> {
        self.times.clone()
    }

    fn observe(&mut self, k: usize, s: &Solver) {
        let q = s.particles();
        let dp = self.dp;
        let fluid: Vec<usize> = (0..q.len()).filter(|&i| q.kind[i] == Kind::Fluid).collect();
        let edge = sheet_edge(
            fluid.iter().map(|&i| (q.pos[i].x, q.pos[i].z)),
            &self.floor,
            self.toe,
            self.contact * dp,
            dp,
        );
        let r = edge.map_or(f64::NAN, |x| self.floor.at(x) - self.depth);
        self.edge.push((self.times[k], r / self.depth));
        // The surface at the toe: the top of the column within dp of it, + dp/2.
        let top = fluid
            .iter()
            .filter(|&&i| (q.pos[i].x - self.toe).abs() < dp)
            .map(|&i| q.pos[i].z)
            .fold(f64::NEG_INFINITY, f64::max);
        self.toe_peak = self.toe_peak.max(top + 0.5 * dp - self.depth);
    }

    fn metrics(&self) -> Vec<f64> {
        let law = synolakis(self.height / self.depth, self.cot);
        let r = self
            .edge
            .iter()
            .map(|e| e.1)
            .filter(|v| v.is_finite())
            .fold(f64::NAN, f64::max);
        let law_toe = synolakis(self.toe_peak.max(0.0) / self.depth, self.cot);
        vec![
            (r / law - 1.0).abs(),
            r,
            law,
            self.toe_peak / self.height,
            (r / law_toe - 1.0).abs(),
        ]
    }

    /// The water's edge R(t)/d on the beach at each instant.
    fn series(&self) -> Vec<(f64, f64)> {
        self.edge.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The law against the values of `shared/data/analytic/analytic_reference_values.txt`
    /// (beach 1:19.85: H/d = 0.0185 → R/d = 0.086057, 0.045 → 0.261418).
    #[test]
    fn law_and_beach() {
        assert!((synolakis(0.0185, 19.85) - 0.086057).abs() < 1e-6);
        assert!((synolakis(0.045, 19.85) - 0.261418).abs() < 1e-6);
        let (toe, cot, shore) = beach(&[[2.0, 0.0], [4.0, 0.4]], 0.2).unwrap();
        assert_eq!(toe, 2.0);
        assert!((cot - 5.0).abs() < 1e-12);
        assert!((shore - 3.0).abs() < 1e-12);
        assert!(beach(&[[2.0, 0.0], [4.0, 0.1]], 0.2).is_none());
        let (toe, _, _) = beach(&[[0.0, 0.0], [1.0, 0.0], [3.0, 0.4]], 0.2).unwrap();
        assert_eq!(toe, 1.0);
    }
}
