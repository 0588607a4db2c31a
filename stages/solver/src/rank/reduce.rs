//! A step's per-rank maxima and sums combined over ranks.

use crate::Solver;
use runup_state::LostParticle;

/// A step's per-rank maxima and sums, combined over ranks (see [`Solver::reduce`]).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct StepSums {
    pub(crate) vmax2: f64,
    pub(crate) amax2: f64,
    /// Fluid particles removed, by reason (the order of `LossReason::ALL`).
    pub(crate) lost: [u64; 3],
    pub(crate) paddle_power: f64,
    pub(crate) visc_power: f64,
    pub(crate) ke_before: f64,
    pub(crate) ke_after: f64,
    pub(crate) pairs: u64,
    pub(crate) fluid: u64,
    pub(crate) solid: u64,
}

impl Solver {
    /// This rank's maxima and sums of a step.
    pub(crate) fn local_sums(
        &self,
        lost: [u64; 3],
        ledger: (f64, f64),
        ke: (f64, f64),
    ) -> StepSums {
        let (vmax2, amax2) = self.local_maxima();
        StepSums {
            vmax2,
            amax2,
            lost,
            paddle_power: ledger.0,
            visc_power: ledger.1,
            ke_before: ke.0,
            ke_after: ke.1,
            pairs: self.fluid_pairs_owned.0,
            fluid: self.fluid_pairs_owned.1,
            solid: if self.sub.ranks() > 1 {
                (0..self.p.len())
                    .filter(|&i| self.own[i] && !self.p.kind[i].is_fluid())
                    .count() as u64
            } else {
                0
            },
        }
    }

    /// Combines the ranks' step sums in rank order (maxima exactly; floating sums agree with
    /// one process to rounding), and the particles each rank removed and recorded (`first`,
    /// in its slot order) into the run's, by id: the one-process slot order, so every rank
    /// and any number of ranks record the same first losses. One rank: the sums and records
    /// as they are. Also decides, on every rank alike, whether the rectangles are rebalanced
    /// at the next redistribution.
    pub(crate) fn reduce(
        &mut self,
        s: StepSums,
        first: Vec<LostParticle>,
    ) -> (StepSums, Vec<LostParticle>) {
        if self.sub.ranks() == 1 {
            return (s, first);
        }
        let v = [
            s.vmax2,
            s.amax2,
            s.lost[0] as f64,
            s.lost[1] as f64,
            s.lost[2] as f64,
            s.paddle_power,
            s.visc_power,
            s.ke_before,
            s.ke_after,
            s.pairs as f64,
            s.fluid as f64,
            s.solid as f64,
        ];
        let (all, mut first) = self.sub.gather_sums(&v, &first);
        // Fluid ids are unique: the order is total.
        first.sort_unstable_by_key(|p| p.id);
        let mut g = StepSums {
            vmax2: all[0][0],
            amax2: all[0][1],
            lost: [all[0][2] as u64, all[0][3] as u64, all[0][4] as u64],
            paddle_power: all[0][5],
            visc_power: all[0][6],
            ke_before: all[0][7],
            ke_after: all[0][8],
            pairs: all[0][9] as u64,
            fluid: all[0][10] as u64,
            solid: all[0][11] as u64,
        };
        for r in &all[1..] {
            g.vmax2 = g.vmax2.max(r[0]);
            g.amax2 = g.amax2.max(r[1]);
            for (l, x) in g.lost.iter_mut().zip(&r[2..5]) {
                *l += *x as u64;
            }
            g.paddle_power += r[5];
            g.visc_power += r[6];
            g.ke_before += r[7];
            g.ke_after += r[8];
            g.pairs += r[9] as u64;
            g.fluid += r[10] as u64;
            g.solid += r[11] as u64;
        }
        let w = self.sub.solid_weight;
        let counts: Vec<f64> = all.iter().map(|r| r[10] + w * r[11]).collect();
        let mean = counts.iter().sum::<f64>() / counts.len() as f64;
        let max = counts.iter().copied().fold(0.0, f64::max);
        self.sub.rebalance_due =
            mean > 0.0 && (max > self.sub.rebalance_at * mean || self.sub.rebalance_at < 1.0);
        self.sub.stats.steps += 1;
        (self.sub.stats.owned_fluid, self.sub.stats.owned_solid) = (s.fluid, s.solid);
        (g, first)
    }

    /// Mean neighbours per fluid particle over all ranks.
    pub(crate) fn set_neighbours(&mut self, g: &StepSums) {
        self.neighbours_mean = if g.fluid > 0 {
            g.pairs as f64 / g.fluid as f64
        } else {
            0.0
        };
    }
}
