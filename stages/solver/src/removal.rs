//! Removal: fluid particles that left the domain, became non-finite or left the density range.

use crate::Solver;
use rayon::prelude::*;
use runup_state::Domain;
use runup_state::{Particles, Vec3};

impl Solver {
    /// Whether a fluid particle at `x` with velocity `v` and density `rho` is excluded:
    /// outside `domain`, non-finite velocity, or density outside `range` \[kg/m³\].
    #[inline(always)]
    pub(crate) fn excluded(domain: &Domain, range: [f64; 2], x: &Vec3, v: &Vec3, rho: f64) -> bool {
        !(domain.contains(x)
            && v.iter().all(|c| c.is_finite())
            && rho >= range[0]
            && rho <= range[1])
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

    /// Removes fluid particles outside the domain, with non-finite state or with a density
    /// outside `solver.density_range` (DualSPHysics' excluded particles).
    pub(crate) fn remove_escaped(&mut self) -> u64 {
        let (p, domain, range) = (&self.p, &self.domain, self.density_bounds());
        // Checked in parallel without allocating; the mask is built only when a particle left.
        let any = (0..p.len())
            .into_par_iter()
            .any(|i| Self::slot_excluded(p, domain, range, i));
        if any {
            self.remove_marked()
        } else {
            0
        }
    }

    /// Removes the fluid particles [`Solver::excluded`] marks (after a check found one).
    pub(crate) fn remove_marked(&mut self) -> u64 {
        let (p, domain, range) = (&self.p, &self.domain, self.density_bounds());
        let keep: Vec<bool> = (0..p.len())
            .map(|i| !Self::slot_excluded(p, domain, range, i))
            .collect();
        let removed = keep.iter().filter(|&&k| !k).count() as u64;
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
