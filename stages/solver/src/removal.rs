//! Removal: fluid particles that became non-finite, left the domain or left the density range,
//! counted by reason, the first few recorded.

use crate::Solver;
use rayon::prelude::*;
use runup_state::{Domain, LossReason, LostParticle};
use runup_state::{Particles, Vec3};

/// What one removal took out: counts by reason (in the order of [`LossReason::ALL`]) and the
/// first of them, as many as the run's record of first losses has room for, in slot order.
/// Allocates only when a particle is recorded.
#[derive(Debug, Default)]
pub(crate) struct Removed {
    pub(crate) counts: [u64; 3],
    pub(crate) first: Vec<LostParticle>,
}

impl Solver {
    /// Whether a fluid particle at `x` with velocity `v` and density `rho` is excluded:
    /// a non-finite position, velocity or density, outside `domain`, or a density outside
    /// `range` \[kg/m³\] (the step's check, run on every fluid particle: see
    /// [`Solver::exclusion`] for the reason). The domain's box is finite, so `contains` is
    /// already false for a non-finite position: the position costs no check of its own.
    #[inline(always)]
    pub(crate) fn excluded(domain: &Domain, range: [f64; 2], x: &Vec3, v: &Vec3, rho: f64) -> bool {
        !(domain.contains(x)
            && v.iter().all(|c| c.is_finite())
            && rho.is_finite()
            && rho >= range[0]
            && rho <= range[1])
    }

    /// Why [`Solver::excluded`] excludes a particle (None: it does not). Non-finite is checked
    /// first, so a particle with a NaN is never counted as having left the domain.
    #[inline]
    pub(crate) fn exclusion(
        domain: &Domain,
        range: [f64; 2],
        x: &Vec3,
        v: &Vec3,
        rho: f64,
    ) -> Option<LossReason> {
        if !(x.iter().chain(v.iter()).all(|c| c.is_finite()) && rho.is_finite()) {
            Some(LossReason::NonFinite)
        } else if !domain.contains(x) {
            Some(LossReason::LeftDomain)
        } else if !(rho >= range[0] && rho <= range[1]) {
            Some(LossReason::Density)
        } else {
            None
        }
    }

    /// Whether slot `i` of `p` holds an excluded fluid particle ([`Solver::excluded`]; `range`
    /// from [`Solver::density_bounds`]).
    pub(crate) fn slot_excluded(p: &Particles, domain: &Domain, range: [f64; 2], i: usize) -> bool {
        p.kind[i].is_fluid() && Self::excluded(domain, range, &p.pos[i], &p.vel[i], p.rho[i])
    }

    /// The density range of `solver.density_range` in kg/m³.
    pub(crate) fn density_bounds(&self) -> [f64; 2] {
        self.cfg.density_range.map(|f| f * self.eos.rho0)
    }

    /// Removes fluid particles with non-finite state, outside the domain or with a density
    /// outside `solver.density_range` (DualSPHysics' excluded particles), as removed by
    /// `step` (0: when the solver is built).
    pub(crate) fn remove_escaped(&mut self, step: u64) -> Removed {
        let (p, domain, range) = (&self.p, &self.domain, self.density_bounds());
        // Checked in parallel without allocating; the mask is built only when a particle left.
        let any = (0..p.len())
            .into_par_iter()
            .any(|i| Self::slot_excluded(p, domain, range, i));
        if any {
            self.remove_marked(step)
        } else {
            Removed::default()
        }
    }

    /// Removes the fluid particles [`Solver::excluded`] marks (after a check found one), as
    /// removed by `step`, counting them by reason and recording the first.
    pub(crate) fn remove_marked(&mut self, step: u64) -> Removed {
        let (p, domain, range) = (&self.p, &self.domain, self.density_bounds());
        let (room, time, settling) = (self.state.losses.room(), self.state.time, self.settling);
        let mut removed = Removed::default();
        let keep: Vec<bool> = (0..p.len())
            .map(|i| {
                if !p.kind[i].is_fluid() {
                    return true;
                }
                let (x, v, rho) = (p.pos[i], p.vel[i], p.rho[i]);
                let Some(reason) = Self::exclusion(domain, range, &x, &v, rho) else {
                    return true;
                };
                removed.counts[reason as usize] += 1;
                if removed.first.len() < room {
                    removed.first.push(LostParticle {
                        id: p.id[i],
                        reason,
                        step,
                        time,
                        settling,
                        position: x.into(),
                        velocity: v.into(),
                        density: rho,
                    });
                }
                false
            })
            .collect();
        self.retain_slots(&keep);
        removed
    }

    /// Keeps the slots marked in `keep` (in order) in every per-slot array.
    pub(crate) fn retain_slots(&mut self, keep: &[bool]) {
        self.p.retain(|i| keep[i]);
        self.acc.retain(keep, &self.p.kind);
        let mut j = 0;
        for (i, &k) in keep.iter().enumerate() {
            if k {
                self.drho[j] = self.drho[i];
                if !self.drift.is_empty() {
                    self.drift[j] = self.drift[i];
                }
                self.own[j] = self.own[i];
                j += 1;
            }
        }
        self.drho.truncate(j);
        if !self.drift.is_empty() {
            self.drift.truncate(j);
        }
        self.own.truncate(j);
    }
}
