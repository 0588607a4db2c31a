//! Time integration: one step of the leapfrog or the midpoint (symplectic / predictor–corrector) integrator, the energy ledger and the XSPH/shifting drift.

use crate::config::SolverConfig;
use crate::effects::damping;
use crate::effects::shifting::SunShift;
use crate::effects::{Integrator, ShiftingForm};
use crate::removal::Removed;
use crate::{Solver, StepInfo};
use rayon::prelude::*;
use runup_state::{DtLimit, Particles, Vec3};

/// Whether the scene has XSPH or shifting (an extra drift velocity per particle).
pub(crate) fn drifts(cfg: &SolverConfig) -> bool {
    cfg.xsph.is_some() || cfg.shifting.is_some()
}

/// Slot `i`'s extra drift velocity (zero where the scene has no XSPH or shifting and
/// `drift` is empty).
#[inline(always)]
pub(crate) fn drift_at(drift: &[Vec3], i: usize) -> Vec3 {
    drift.get(i).copied().unwrap_or_else(Vec3::zeros)
}

impl Solver {
    /// Advances one step, not past `t_end` (the last step is shortened to land on it), with
    /// the scene's integrator (see [`Integrator`]).
    pub fn step(&mut self, t_end: f64) -> StepInfo {
        let t0 = std::time::Instant::now();
        let (search0, inter0) = (self.profile.search, self.profile.interactions);
        let mut dt = self.state.dt;
        let mut capped = false;
        if self.state.time + dt > t_end {
            dt = (t_end - self.state.time).max(0.0);
            capped = true;
        }
        let (removed, ledger) = match self.cfg.integrator {
            Integrator::Leapfrog => {
                let (removed, pp, vp) = self.step_leapfrog(dt, capped, t_end);
                (removed, Some((pp, vp)))
            }
            Integrator::Symplectic | Integrator::PredictorCorrector => {
                (self.step_midpoint(dt, capped, t_end), None)
            }
        };
        let mut ke = (0.0, 0.0);
        if !self.cfg.damping.is_empty() {
            // Kinetic energy the zones remove, summed in slot order (deterministic).
            let ke_of = |p: &Particles, own: &[bool]| -> f64 {
                (0..p.len())
                    .filter(|&i| p.kind[i].is_fluid() && own[i])
                    .map(|i| 0.5 * p.mass[i] * p.vel[i].norm_squared())
                    .sum()
            };
            let before = ke_of(&self.p, &self.own);
            damping::apply(
                &self.cfg.damping,
                &self.p.pos,
                &mut self.p.vel,
                |i| self.p.kind[i].is_fluid(),
                dt,
            );
            ke = (before, ke_of(&self.p, &self.own));
        }
        self.state.step += 1;
        let sums = self.local_sums(removed.counts, ledger.unwrap_or((0.0, 0.0)), ke);
        let (g, first) = self.reduce(sums, removed.first);
        self.state.losses.add(g.lost);
        self.state.losses.record(first);
        if ledger.is_some() {
            self.ledger_trapezoid(dt, g.paddle_power, g.visc_power);
        }
        if !self.cfg.damping.is_empty() {
            self.state.energy.damping_loss += g.ke_before - g.ke_after;
        }
        if self.sub.ranks() > 1 {
            self.set_neighbours(&g);
        }
        let (next, limit) = self.dt_from(g.vmax2, g.amax2);
        self.vmax2 = g.vmax2;
        self.state.dt = next;
        self.state.dt_limit = if capped { DtLimit::Cap } else { limit };
        let pr = &mut self.profile;
        pr.steps += 1;
        pr.integration +=
            t0.elapsed().as_secs_f64() - (pr.search - search0) - (pr.interactions - inter0);
        StepInfo {
            dt,
            time: self.state.time,
            lost: g.lost.iter().sum(),
        }
    }

    /// Kick-drift-kick leapfrog in which density is advanced with the positions:
    /// v½ = vⁿ + ½dt·aⁿ; xⁿ⁺¹ = xⁿ + dt·(v½ + δv); ρⁿ⁺¹ = ρⁿ + dt·Dρ(xⁿ⁺¹, v½);
    /// aⁿ⁺¹ = a(xⁿ⁺¹, ρⁿ⁺¹, v½ + ½dt·aⁿ); vⁿ⁺¹ = v½ + ½dt·aⁿ⁺¹ (δv: XSPH and shifting).
    /// The acoustic (ρ ↔ v) coupling is then a leapfrog too, stable up to the CFL limit.
    pub(crate) fn step_leapfrog(
        &mut self,
        dt: f64,
        capped: bool,
        t_end: f64,
    ) -> (Removed, f64, f64) {
        let half = 0.5 * dt;
        self.drop_halo();
        let (acc, drift) = (&self.acc, &self.drift);
        let (domain, range) = (self.domain, self.density_bounds());
        let p = &mut self.p;
        // The kick and drift, and in the same pass over the fluid whether one is now
        // excluded (the check of `remove_escaped`: the piston moves no fluid, and ρ is as is).
        let any_excluded = p
            .vel
            .par_iter_mut()
            .zip(p.pos.par_iter_mut())
            .zip(p.kind.par_iter().zip(p.rho.par_iter()))
            .enumerate()
            .map(|(i, ((v, x), (k, &rho)))| {
                if k.is_fluid() {
                    *v += acc[i] * half;
                    *x += (*v + drift_at(drift, i)) * dt;
                    Self::excluded(&domain, range, x, v, rho)
                } else {
                    false
                }
            })
            .reduce(|| false, |a, b| a || b);
        self.state.time = if capped { t_end } else { self.state.time + dt };
        self.move_piston(self.state.time);
        let removed = if any_excluded {
            self.remove_marked(self.state.step + 1)
        } else {
            Removed::default()
        };
        self.redistribute();
        let (pp, vp) = self.evaluate(dt, half);
        let acc = &self.acc;
        let p = &mut self.p;
        p.vel
            .par_iter_mut()
            .zip(p.kind.par_iter())
            .enumerate()
            .for_each(|(i, (v, k))| {
                if k.is_fluid() {
                    *v += acc[i] * half;
                }
            });
        (removed, pp, vp)
    }

    /// The symplectic and predictor–corrector schemes (two evaluations per step): evaluate at
    /// the start of the step, predict to the half step, x½ = xⁿ + ½dt·vⁿ, v½ = vⁿ + ½dt·aⁿ,
    /// ρ½ = ρⁿ + ½dt·Dρⁿ, evaluate there, then vⁿ⁺¹ = vⁿ + dt·a½,
    /// xⁿ⁺¹ = xⁿ + dt·(vⁿ + vⁿ⁺¹)/2 + dt·δv, and
    /// - symplectic (DualSPHysics' `ComputeSymplecticCorr`): ρⁿ⁺¹ = ρⁿ(2−ε)/(2+ε) with
    ///   ε = −(Dρ½/ρ½)dt;
    /// - predictor–corrector (SPHysics): ρⁿ⁺¹ = ρⁿ + dt·Dρ½.
    ///
    /// Boundary densities follow the same density rule (floored at ρ0).
    pub(crate) fn step_midpoint(&mut self, dt: f64, capped: bool, t_end: f64) -> Removed {
        let half = 0.5 * dt;
        // Rates at the start of the step (a second evaluation per step: reusing the previous
        // midpoint's rates instead makes both schemes unstable to acoustic modes).
        if self.state.step > 0 {
            self.evaluate(0.0, 0.0);
        }
        let saved = self.saved.get_or_insert_with(Particles::default);
        saved.clone_from(&self.p);
        let rho0 = self.eos.rho0;
        let (acc, drho, drift) = (&self.acc, &self.drho, &self.drift);
        let p = &mut self.p;
        p.vel
            .par_iter_mut()
            .zip(p.pos.par_iter_mut())
            .zip(p.rho.par_iter_mut())
            .zip(p.kind.par_iter())
            .enumerate()
            .for_each(|(i, (((v, x), r), k))| {
                if k.is_fluid() {
                    *x += (*v + drift_at(drift, i)) * half;
                    *v += acc[i] * half;
                    *r += drho[i] * half;
                } else if drho[i] != 0.0 {
                    *r = (*r + drho[i] * half).max(rho0);
                }
            });
        let t_half = self.state.time + half;
        self.move_piston(t_half);
        let (pp, vp) = self.evaluate(0.0, 0.0);
        // Midpoint rule for the ledger.
        let e = &mut self.state.energy;
        e.paddle_work += dt * pp;
        e.viscous_dissipation -= dt * vp;
        e.paddle_power = pp;
        e.dissipation_rate = -vp;
        let symplectic = self.cfg.integrator == Integrator::Symplectic;
        let saved = self.saved.as_ref().expect("saved above");
        let (acc, drho, drift) = (&self.acc, &self.drho, &self.drift);
        let eos = self.eos;
        let p = &mut self.p;
        p.vel
            .par_iter_mut()
            .zip(p.pos.par_iter_mut())
            .zip(p.rho.par_iter_mut())
            .zip(p.pressure.par_iter_mut())
            .zip(p.kind.par_iter())
            .enumerate()
            .for_each(|(i, ((((v, x), r), pr), k))| {
                let r_n = saved.rho[i];
                let new_rho = |r_half: f64| {
                    if symplectic {
                        let eps = -drho[i] / r_half * dt;
                        r_n * (2.0 - eps) / (2.0 + eps)
                    } else {
                        r_n + dt * drho[i]
                    }
                };
                if k.is_fluid() {
                    let v_n = saved.vel[i];
                    *v = v_n + acc[i] * dt;
                    *x = saved.pos[i] + (v_n + *v) * half + drift_at(drift, i) * dt;
                    *r = new_rho(*r);
                    *pr = eos.pressure(*r);
                } else if drho[i] != 0.0 {
                    *r = new_rho(*r).max(rho0);
                    *pr = eos.pressure(*r);
                } else if *r != r_n {
                    *r = r_n;
                    *pr = eos.pressure(r_n);
                }
            });
        self.state.time = if capped { t_end } else { self.state.time + dt };
        self.move_piston(self.state.time);
        self.remove_escaped(self.state.step + 1)
    }

    pub(crate) fn ledger_trapezoid(&mut self, dt: f64, paddle_power: f64, visc_power: f64) {
        let e = &mut self.state.energy;
        e.paddle_work += 0.5 * dt * (e.paddle_power + paddle_power);
        e.viscous_dissipation += 0.5 * dt * (e.dissipation_rate - visc_power);
        e.paddle_power = paddle_power;
        e.dissipation_rate = -visc_power;
    }

    /// Extra drift velocity of each fluid particle from XSPH (ε Σ ...) and shifting
    /// ([`ShiftingConfig`]: Skillen's −A h |v| ∇C or δ+-SPH's −A h V ∇C, none on the free
    /// surface where ∇·r is below the threshold).
    pub(crate) fn update_drift(&mut self) {
        if self.cfg.xsph.is_none() && self.cfg.shifting.is_none() {
            return; // only ∇·r was summed, for the tensile control: no drift
        }
        let eps = self.cfg.xsph.as_ref().map_or(0.0, |x| x.epsilon);
        if let Some(sh) = self
            .cfg
            .shifting
            .as_ref()
            .filter(|s| s.form == ShiftingForm::Sun)
        {
            let sun = SunShift {
                speed: sh.coefficient() * self.derived.h * self.derived.velocity,
                surface: sh.surface(self.dimensions),
                region: sh.region(self.dimensions),
                // The acoustic condition keeps every step below cfl·h/c_s, so this bound
                // on δv keeps the shift a step below max_step·h whatever limits the step.
                max_speed: sh.max_step() * self.derived.sound_speed / self.cfg.cfl,
                support2: (2.0 * self.derived.h).powi(2),
            };
            let mut d = std::mem::take(&mut self.sun_drift);
            sun.drift(&self.grid, &self.packed_fluid, &self.aux, &mut d);
            for ((&i, x), d) in self.grid.fluid.order.iter().zip(&self.aux).zip(&d) {
                self.drift[i as usize] = x.xsph * eps + d;
            }
            self.sun_drift = d;
            return;
        }
        let (a_shift, tfs) = self.cfg.shifting.as_ref().map_or((0.0, 0.0), |s| {
            (s.coefficient(), s.surface(self.dimensions))
        });
        let h = self.derived.h;
        let (order, aux, packed) = (&self.grid.fluid.order, &self.aux, &self.packed_fluid);
        let drift = &mut self.drift;
        for (s, &i) in order.iter().enumerate() {
            let x = &aux[s];
            let mut d = x.xsph * eps;
            if a_shift > 0.0 && x.div_r >= tfs {
                d -= x.grad_c * (a_shift * h * packed.state[s].vel.norm());
            }
            drift[i as usize] = d;
        }
    }
}
