//! Weakly compressible SPH: the model of Debroux, Prakash & Cleary (2001).
//!
//! Cubic spline kernel (support 2h), continuity equation (3), momentum equation (4) with
//! Cleary's viscosity, Tait equation of state (5) with c_s from (6), gravity, the piston
//! wave-maker (7). Boundary particles are dynamic boundary particles (Crespo et al. 2007)
//! that also exert Monaghan's (1994) repulsive force, the paper's boundary model, at close
//! range. Time integration is kick-drift-kick leapfrog with density advanced with the
//! positions (a continuity pass, then a momentum pass over the same neighbour list) and an
//! adaptive dt from the CFL, force and viscous conditions.
//!
//! The solver is pure compute: no I/O, no logging. Every sum is a gather over one particle's
//! neighbours in a fixed (cell-sorted) order, so results do not depend on the thread count.

mod config;
mod eos;
mod forces;
mod grid;
mod kernel;

pub use config::{BoundaryConfig, SolverConfig, ViscosityConfig};
pub use eos::Tait;
pub use grid::CellGrid;
pub use kernel::CubicSpline;

use forces::{Neighbour, Packed, PairModel, Rates};
use rayon::prelude::*;
use runup_particles::{Domain, Generated, WavemakerConfig};
use runup_state::{DtLimit, EnergyLedger, Kind, Particles, Snapshot, Vec3};

/// Constants derived from the scene that the run reports (what `runup check` prints).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derived {
    /// Smoothing length h [m].
    pub h: f64,
    /// Characteristic velocity V [m/s].
    pub velocity: f64,
    /// Speed of sound c_s [m/s].
    pub sound_speed: f64,
    /// Boundary repulsion strength D [m²/s²].
    pub strength: f64,
    /// Boundary repulsion radius r0 [m].
    pub r0: f64,
    /// Dynamic viscosity μ in force [Pa·s].
    pub mu: f64,
}

/// Characteristic velocity V of eq. (6): the scene's value, or the larger of the piston's
/// v_max and the free-fall speed sqrt(2 g H) of the water depth H.
pub fn characteristic_velocity(cfg: &SolverConfig, water_depth: f64, v_piston: f64) -> f64 {
    let v_fall = (2.0 * cfg.gravity * water_depth).sqrt();
    cfg.characteristic_velocity
        .unwrap_or(v_fall.max(v_piston))
        .max(1e-6)
}

/// Speed of sound c_s = sound_speed_factor · V (eq. 6: c_s² = 100 V² for the default 10).
pub fn sound_speed(cfg: &SolverConfig, water_depth: f64, v_piston: f64) -> f64 {
    cfg.sound_speed_factor * characteristic_velocity(cfg, water_depth, v_piston)
}

/// Derives h, V, c_s and D for a generated scene.
pub fn derive(cfg: &SolverConfig, gen: &Generated) -> Derived {
    let h = cfg.h_over_dp * gen.fluid_spacing;
    let v_piston = gen.wavemaker.as_ref().map_or(0.0, |w| w.config.v_max);
    let velocity = characteristic_velocity(cfg, gen.water_depth, v_piston);
    let sound_speed = cfg.sound_speed_factor * velocity;
    Derived {
        h,
        velocity,
        sound_speed,
        strength: cfg.boundary.strength.unwrap_or(velocity * velocity),
        r0: gen.repulsion_radius,
        mu: cfg
            .viscosity
            .alpha
            .map_or(cfg.viscosity.mu, |a| gen.rho0 * a * h * sound_speed / 10.0),
    }
}

/// Density at a depth below the free surface for which the Tait pressure is hydrostatic.
pub fn hydrostatic_density(cfg: &SolverConfig, rho0: f64, sound_speed: f64, depth: f64) -> f64 {
    let eos = Tait::new(rho0, cfg.gamma, sound_speed);
    eos.density(rho0 * cfg.gravity * depth.max(0.0))
}

/// Wall time spent in each phase of the steps taken so far (for benchmarks; the solver does
/// not log). Reading the clock costs ~50 ns a phase, nothing next to a step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Profile {
    /// Steps profiled.
    pub steps: u64,
    /// Cell lists: binning, counting sort, packing particles in cell order [s].
    pub search: f64,
    /// Pair loops: continuity and momentum passes (neighbour candidates, kernel maths) [s].
    pub interactions: f64,
    /// Everything else in a step: kicks, drift, wave-maker, escape check, dt [s].
    pub integration: f64,
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// The step just taken [s].
    pub dt: f64,
    /// Time after the step [s].
    pub time: f64,
    /// Fluid particles removed during this step (left the domain or became non-finite).
    pub lost: u64,
}

/// State carried from one step to the next besides the particles (what a restart needs).
#[derive(Debug, Clone, PartialEq)]
pub struct IntegratorState {
    /// Simulated time [s].
    pub time: f64,
    /// Steps completed.
    pub step: u64,
    /// The next time step [s].
    pub dt: f64,
    /// Condition that limited it.
    pub dt_limit: DtLimit,
    /// Particles removed so far.
    pub lost: u64,
    /// Paddle work and viscous dissipation integrated so far.
    pub energy: EnergyLedger,
}

/// The SPH stepper. Owns the particles; fluid particles are kept after all boundary and piston
/// particles so that removing escaped fluid never moves a boundary slot.
pub struct Solver {
    cfg: SolverConfig,
    derived: Derived,
    eos: Tait,
    model: PairModel,
    domain: Domain,
    p: Particles,
    acc: Vec<Vec3>,
    wavemaker: Option<(Vec3, WavemakerConfig)>,
    piston_slots: Vec<usize>,
    piston_base: Vec<Vec3>,
    grid: CellGrid,
    packed_fluid: Vec<Packed>,
    packed_solid: Vec<Packed>,
    rates: Vec<Rates>,
    drho_solid: Vec<f64>,
    neighbours: Vec<Vec<Neighbour>>,
    state: IntegratorState,
    neighbours_mean: f64,
    pairs: u64,
    profile: Profile,
}

impl Solver {
    /// Sets up the solver on generated particles and evaluates the initial rates and dt.
    pub fn new(cfg: &SolverConfig, gen: Generated) -> Self {
        let derived = derive(cfg, &gen);
        let eos = Tait::new(gen.rho0, cfg.gamma, derived.sound_speed);
        let kernel = CubicSpline::new(derived.h);
        let model = PairModel {
            kernel,
            visc: cfg.viscosity.xi * 2.0 * derived.mu,
            eta2: cfg.viscosity.eta2 * derived.h * derived.h,
            r0: derived.r0,
            strength: derived.strength,
            p1: cfg.boundary.p1,
            p2: cfg.boundary.p2,
            gravity: cfg.gravity,
        };
        // Boundary and piston first, fluid last (stable within each group).
        let mut p = gen.particles;
        let n = p.len();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&i| p.kind[i].is_fluid());
        let mut sorted = Particles::default();
        for &i in &order {
            sorted.id.push(p.id[i]);
            sorted.kind.push(p.kind[i]);
            sorted.pos.push(p.pos[i]);
            sorted.vel.push(p.vel[i]);
            sorted.rho.push(p.rho[i]);
            sorted.pressure.push(0.0);
            sorted.mass.push(p.mass[i]);
        }
        p = sorted;
        for i in 0..n {
            p.pressure[i] = eos.pressure(p.rho[i]);
        }
        let piston_slots: Vec<usize> = (0..n).filter(|&i| p.kind[i] == Kind::Piston).collect();
        let piston_base = piston_slots.iter().map(|&i| p.pos[i]).collect();
        let cell = kernel.support().max(derived.r0);
        let grid = CellGrid::new(gen.domain.min, gen.domain.max, cell);
        let mut s = Self {
            cfg: cfg.clone(),
            derived,
            eos,
            model,
            domain: gen.domain,
            acc: vec![Vec3::zeros(); n],
            p,
            wavemaker: gen.wavemaker.map(|w| (w.normal, w.config)),
            piston_slots,
            piston_base,
            grid,
            packed_fluid: Vec::new(),
            packed_solid: Vec::new(),
            rates: Vec::new(),
            drho_solid: Vec::new(),
            neighbours: Vec::new(),
            state: IntegratorState {
                time: 0.0,
                step: 0,
                dt: 0.0,
                dt_limit: DtLimit::Cfl,
                lost: 0,
                energy: EnergyLedger::default(),
            },
            neighbours_mean: 0.0,
            pairs: 0,
            profile: Profile::default(),
        };
        s.remove_escaped();
        s.init_boundary_density();
        s.evaluate(0.0, 0.0);
        let (dt, limit) = s.next_dt();
        s.state.dt = dt;
        s.state.dt_limit = limit;
        s
    }

    /// Continues a run from a checkpoint's arrays and integrator state. `gen` must be the
    /// generation of the same scene (it supplies the domain, the wave-maker and the piston's
    /// rest positions); boundary particles must match it slot for slot.
    pub fn restore(
        cfg: &SolverConfig,
        gen: Generated,
        particles: Particles,
        acc: Vec<Vec3>,
        state: IntegratorState,
    ) -> Result<Self, String> {
        let mut s = Self::new(cfg, gen);
        let solid = s.p.kind.iter().take_while(|k| !k.is_fluid()).count();
        if particles.len() < solid
            || acc.len() != particles.len()
            || particles.id[..solid] != s.p.id[..solid]
            || particles.kind[..solid] != s.p.kind[..solid]
            || particles.kind[solid..].iter().any(|k| !k.is_fluid())
        {
            return Err(format!(
                "the checkpoint's particles do not fit this scene ({} particles, {} boundary \
                 expected)",
                particles.len(),
                solid
            ));
        }
        s.p = particles;
        s.acc = acc;
        s.state = state;
        Ok(s)
    }

    /// Accelerations from the last evaluation (what a checkpoint stores besides the particles).
    pub fn accelerations(&self) -> &[Vec3] {
        &self.acc
    }

    /// Derived constants (h, V, c_s, D, r0).
    pub fn derived(&self) -> Derived {
        self.derived
    }

    /// The particles.
    pub fn particles(&self) -> &Particles {
        &self.p
    }

    /// Integrator state (time, step, next dt).
    pub fn state(&self) -> &IntegratorState {
        &self.state
    }

    /// Time spent per phase over the steps taken so far (see [`Profile`]).
    pub fn profile(&self) -> Profile {
        self.profile
    }

    /// Ordered pairs (a fluid particle and a fluid or boundary neighbour within the support)
    /// evaluated by the last right-hand side: the benchmark's "interactions".
    pub fn pairs(&self) -> u64 {
        self.pairs
    }

    /// Mean number of neighbours (fluid and boundary within 2h) per fluid particle, last pass.
    pub fn neighbours_mean(&self) -> f64 {
        self.neighbours_mean
    }

    /// Wave-maker displacement and velocity along its normal at the current time.
    pub fn piston(&self) -> (f64, f64) {
        self.wavemaker.as_ref().map_or((0.0, 0.0), |(_, w)| {
            (w.displacement(self.state.time), w.velocity(self.state.time))
        })
    }

    /// A copy of the state for downstream stages.
    pub fn snapshot(&self) -> Snapshot {
        let (d, v) = self.piston();
        Snapshot {
            step: self.state.step,
            time: self.state.time,
            dt: self.state.dt,
            dt_limit: self.state.dt_limit,
            lost: self.state.lost,
            piston_displacement: d,
            piston_velocity: v,
            energy: self.state.energy,
            particles: self.p.clone(),
        }
    }

    /// Advances one step, not past `t_end` (the last step is shortened to land on it).
    ///
    /// Kick-drift-kick leapfrog in which density is advanced with the positions:
    /// v½ = vⁿ + ½dt·aⁿ; xⁿ⁺¹ = xⁿ + dt·v½; ρⁿ⁺¹ = ρⁿ + dt·Dρ(xⁿ⁺¹, v½);
    /// aⁿ⁺¹ = a(xⁿ⁺¹, ρⁿ⁺¹, v½ + ½dt·aⁿ); vⁿ⁺¹ = v½ + ½dt·aⁿ⁺¹.
    /// The acoustic (ρ ↔ v) coupling is then a leapfrog too, stable up to the CFL limit; a
    /// predictor–corrector on (ρ, v) together amplifies the shortest acoustic modes.
    pub fn step(&mut self, t_end: f64) -> StepInfo {
        let t0 = std::time::Instant::now();
        let (search0, inter0) = (self.profile.search, self.profile.interactions);
        let mut dt = self.state.dt;
        let mut capped = false;
        if self.state.time + dt > t_end {
            dt = (t_end - self.state.time).max(0.0);
            capped = true;
        }
        let half = 0.5 * dt;
        let acc = &self.acc;
        let p = &mut self.p;
        p.vel
            .par_iter_mut()
            .zip(p.pos.par_iter_mut())
            .zip(p.kind.par_iter())
            .enumerate()
            .for_each(|(i, ((v, x), k))| {
                if k.is_fluid() {
                    *v += acc[i] * half;
                    *x += *v * dt;
                }
            });
        self.state.time = if capped { t_end } else { self.state.time + dt };
        self.move_piston();
        let lost = self.remove_escaped();
        self.evaluate(dt, half);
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
        self.state.step += 1;
        let (next, limit) = self.next_dt();
        self.state.dt = next;
        self.state.dt_limit = if capped { DtLimit::Cap } else { limit };
        let pr = &mut self.profile;
        pr.steps += 1;
        pr.integration +=
            t0.elapsed().as_secs_f64() - (pr.search - search0) - (pr.interactions - inter0);
        StepInfo {
            dt,
            time: self.state.time,
            lost,
        }
    }

    fn move_piston(&mut self) {
        if let Some((n, w)) = &self.wavemaker {
            let d = w.displacement(self.state.time);
            let v = *n * w.velocity(self.state.time);
            for (&i, base) in self.piston_slots.iter().zip(&self.piston_base) {
                self.p.pos[i] = base + n * d;
                self.p.vel[i] = v;
            }
        }
    }

    /// Removes fluid particles outside the domain or with non-finite state.
    fn remove_escaped(&mut self) -> u64 {
        let domain = self.domain;
        let p = &self.p;
        let escaped = |i: usize| {
            p.kind[i].is_fluid()
                && !(domain.contains(&p.pos[i])
                    && p.vel[i].iter().all(|c| c.is_finite())
                    && p.rho[i].is_finite())
        };
        // Checked in parallel without allocating; the mask is built only when a particle left.
        if !(0..p.len()).into_par_iter().any(escaped) {
            return 0;
        }
        let keep: Vec<bool> = (0..p.len()).map(|i| !escaped(i)).collect();
        let removed = keep.iter().filter(|&&k| !k).count() as u64;
        {
            self.p.retain(|i| keep[i]);
            let mut j = 0;
            for (i, &k) in keep.iter().enumerate() {
                if k {
                    self.acc[j] = self.acc[i];
                    j += 1;
                }
            }
            self.acc.truncate(j);
            self.state.lost += removed;
        }
        removed
    }

    /// Starts boundary particles at the pressure of the fluid around them, extrapolated
    /// hydrostatically (Adami, Hu & Adams 2012, eq. 27 at rest), so a still scene starts in
    /// equilibrium instead of settling onto walls at ρ0.
    fn init_boundary_density(&mut self) {
        self.pack();
        let (grid, fluid, kernel) = (&self.grid, &self.packed_fluid, self.model.kernel);
        let eos = self.eos;
        let g = self.cfg.gravity;
        let support2 = kernel.support().powi(2);
        let rho: Vec<f64> = self
            .packed_solid
            .par_iter()
            .map(|a| {
                let (mut num, mut den) = (0.0, 0.0);
                grid.for_each_range(&grid.fluid, grid.coords(&a.pos), |lo, hi| {
                    for b in &fluid[lo..hi] {
                        let r2 = (a.pos - b.pos).norm_squared();
                        if r2 < support2 {
                            let w = kernel.w(r2.sqrt());
                            let pb = b.p_over_rho2 * b.rho * b.rho;
                            num += (pb + b.rho * g * (b.pos.z - a.pos.z)) * w;
                            den += w;
                        }
                    }
                });
                if den > 0.0 {
                    eos.density((num / den).max(0.0))
                } else {
                    a.rho
                }
            })
            .collect();
        for (s, &i) in self.grid.solid.order.iter().enumerate() {
            let i = i as usize;
            self.p.rho[i] = rho[s];
            self.p.pressure[i] = eos.pressure(rho[s]);
        }
    }

    /// Builds the cell lists and packs both kinds in cell order.
    fn pack(&mut self) {
        let kind = &self.p.kind;
        self.grid.build(&self.p.pos, |i| kind[i].is_fluid());
        let eos = self.eos;
        forces::pack(
            &self.grid.fluid,
            &self.p,
            move |r| eos.pressure(r),
            &mut self.packed_fluid,
        );
        forces::pack(
            &self.grid.solid,
            &self.p,
            move |r| eos.pressure(r),
            &mut self.packed_solid,
        );
    }

    /// Builds the cell lists, advances density by `dt` with the continuity equation at the
    /// current positions and velocities, then evaluates accelerations with velocities
    /// predicted `half_dt` ahead (for the viscous term).
    fn evaluate(&mut self, dt: f64, half_dt: f64) {
        let t0 = std::time::Instant::now();
        self.pack();
        let t1 = std::time::Instant::now();
        self.profile.search += (t1 - t0).as_secs_f64();
        let eos = self.eos;
        self.rates.resize(self.packed_fluid.len(), Rates::default());
        self.drho_solid.resize(self.packed_solid.len(), 0.0);
        self.neighbours
            .resize_with(self.packed_fluid.len(), Vec::new);
        forces::continuity(
            &self.model,
            &self.grid,
            &self.packed_fluid,
            &self.packed_solid,
            &mut self.rates,
            &mut self.drho_solid,
            &mut self.neighbours,
        );
        // New density (and pressure) and predicted velocity into the packed state. Boundary
        // density never falls below ρ0 (no suction holding fluid to walls).
        let acc = &self.acc;
        let order = &self.grid.fluid.order;
        self.packed_fluid
            .par_iter_mut()
            .zip(self.rates.par_iter())
            .zip(order.par_iter())
            .for_each(|((b, r), &i)| {
                b.rho += dt * r.drho;
                b.vel += acc[i as usize] * half_dt;
                b.p_over_rho2 = eos.pressure(b.rho) / (b.rho * b.rho);
            });
        let rho0 = eos.rho0;
        self.packed_solid
            .par_iter_mut()
            .zip(self.drho_solid.par_iter())
            .for_each(|(b, &d)| {
                if d != 0.0 {
                    b.rho = (b.rho + dt * d).max(rho0);
                    b.p_over_rho2 = eos.pressure(b.rho) / (b.rho * b.rho);
                }
            });
        forces::momentum(
            &self.model,
            &self.packed_fluid,
            &self.packed_solid,
            &self.neighbours,
            &mut self.rates,
        );
        self.profile.interactions += t1.elapsed().as_secs_f64();
        let mut pairs = 0u64;
        let (mut paddle_power, mut visc_power) = (0.0, 0.0);
        for (s, &i) in self.grid.fluid.order.iter().enumerate() {
            let (r, b) = (&self.rates[s], &self.packed_fluid[s]);
            let i = i as usize;
            self.acc[i] = r.acc;
            self.p.rho[i] = b.rho;
            self.p.pressure[i] = eos.pressure(b.rho);
            pairs += u64::from(r.neighbours);
            paddle_power += b.mass * r.boundary_power;
            visc_power += b.mass * r.visc_power;
        }
        // Trapezoidal rule over the step just taken (dt = 0 at the initial evaluation).
        let e = &mut self.state.energy;
        e.paddle_work += 0.5 * dt * (e.paddle_power + paddle_power);
        e.viscous_dissipation += 0.5 * dt * (e.dissipation_rate - visc_power);
        e.paddle_power = paddle_power;
        e.dissipation_rate = -visc_power;
        for (s, &i) in self.grid.solid.order.iter().enumerate() {
            if self.drho_solid[s] != 0.0 {
                let i = i as usize;
                self.p.rho[i] = self.packed_solid[s].rho;
                self.p.pressure[i] = eos.pressure(self.p.rho[i]);
            }
        }
        self.pairs = pairs;
        let fluid = self.grid.fluid.order.len();
        self.neighbours_mean = if fluid > 0 {
            pairs as f64 / fluid as f64
        } else {
            0.0
        };
    }

    /// The next time step and the condition that limits it.
    fn next_dt(&self) -> (f64, DtLimit) {
        let h = self.derived.h;
        let p = &self.p;
        let (vmax2, amax2) = (0..p.len())
            .into_par_iter()
            .with_min_len(1024)
            .map(|i| match p.kind[i] {
                Kind::Fluid => (p.vel[i].norm_squared(), self.acc[i].norm_squared()),
                Kind::Piston => (p.vel[i].norm_squared(), 0.0),
                Kind::Boundary => (0.0, 0.0),
            })
            .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        let mut best = (
            self.cfg.cfl * h / (self.derived.sound_speed + vmax2.sqrt()),
            DtLimit::Cfl,
        );
        if amax2 > 0.0 {
            let dt_f = self.cfg.force_factor * (h / amax2.sqrt()).sqrt();
            if dt_f < best.0 {
                best = (dt_f, DtLimit::Force);
            }
        }
        let nu = self.derived.mu / self.eos.rho0;
        if nu > 0.0 {
            let dt_v = self.cfg.viscous_factor * h * h / nu;
            if dt_v < best.0 {
                best = (dt_v, DtLimit::Viscous);
            }
        }
        if let Some(cap) = self.cfg.max_dt {
            if cap < best.0 {
                best = (cap, DtLimit::Cap);
            }
        }
        best
    }
}
