//! Construction: setting up a solver on generated particles or a checkpoint, and the settling run.

use crate::config::SolverConfig;
use crate::cpu::Isa;
use crate::derived::derive;
use crate::effects::diffusion::{Fourtakas, Molteni};
use crate::effects::viscosity::{Artificial, Cleary, Laminar};
use crate::effects::{DiffusionModel, Integrator, KernelChoice, PairPrecision, ViscosityModel};
use crate::evaluate::{DiffusionImpl, KernelImpl, ViscosityImpl};
use crate::forces::{PackedSet, PairModel};
use crate::grid::CellGrid;
use crate::integrate::drifts;
use crate::lanes;
use crate::rank::subdomain::{Comm, SingleRank, Sub};
use crate::slots::{packed_state, SlotAcc, SlotRates};
use crate::{IntegratorState, Profile, Settled, Solver};
use rayon::prelude::*;
use runup_sph::Tait;
use runup_sph::{CubicSpline, WendlandC2};
use runup_state::{DtLimit, EnergyLedger, Generated, Kind, Losses, Particles, Vec3};

/// Cells per support radius of the neighbour grid for the f64 passes: cells of half the
/// support, so a particle's candidates fill 58% of the volume that support-sized cells scan
/// (measured on `runup bench --case dam_break_h13`, see docs/performance.md, History).
const GRID_REACH: usize = 2;

/// The same for the f32 lanes on one rank (the symmetric passes): support-sized cells.
/// Their rows of three cells fill the lanes' blocks better than rows of five half-size
/// cells (about 11 particles) do, and the grid has an eighth of the cells: with eight-lane
/// blocks, 17% fewer instructions per fluid particle-step on `f32_dam_break_h13` and
/// `f32_paper`.
const LANES_REACH: usize = 1;

impl Solver {
    /// Sets up the solver on generated particles and evaluates the initial rates and dt.
    ///
    /// # Panics
    ///
    /// On a configuration [`SolverConfig::validate`] refuses for this CPU:
    /// `solver.simd = "avx512"` where the CPU has no AVX-512 (one rank sets up otherwise).
    pub fn new(cfg: &SolverConfig, gen: Generated) -> Self {
        Self::new_on(cfg, gen, Box::new(SingleRank)).unwrap_or_else(|e| panic!("{e}"))
    }

    /// As [`Solver::new`], as one rank of `comm` (collective: every rank calls it with the same
    /// scene). Each rank keeps the particles of its rectangle (see [`crate::subdomain`]). Refused
    /// with several ranks: the two-evaluation integrators (symplectic, predictor–corrector)
    /// and more ranks than fluid particles; and `solver.simd = "avx512"` on a CPU without it.
    pub fn new_on(cfg: &SolverConfig, gen: Generated, comm: Box<dyn Comm>) -> Result<Self, String> {
        let mut s = Self::build(cfg, gen, comm)?;
        // Every rank holds the whole scene here: each removes and records the same particles.
        let removed = s.remove_escaped(0);
        s.state.losses.add(removed.counts);
        s.state.losses.record(removed.first);
        if s.sub.ranks() > 1 {
            s.localise()?;
        }
        if s.sph_solid() {
            s.init_boundary_density();
            // The halo copies take their owners' starting densities.
            s.drop_halo();
            s.redistribute();
        }
        let (pp, vp) = s.evaluate(0.0, 0.0);
        let sums = s.local_sums([0; 3], (pp, vp), (0.0, 0.0));
        let (g, _) = s.reduce(sums, Vec::new());
        s.state.energy.paddle_power = g.paddle_power;
        s.state.energy.dissipation_rate = -g.visc_power;
        s.set_neighbours(&g);
        let (dt, limit) = s.dt_from(g.vmax2, g.amax2);
        s.vmax2 = g.vmax2;
        s.state.dt = dt;
        s.state.dt_limit = limit;
        if let Some(st) = s.cfg.settle.clone() {
            s.settle(st.time, st.rate());
        }
        Ok(s)
    }

    /// The damped settling run of `[solver.settle]` (collective: every rank takes the same
    /// steps): steps to `time` with the wave-maker held and each fluid velocity divided by
    /// 1 + dt·`rate` after each step, then starts the clock, the step count and the energy
    /// ledger from zero. Particles lost while settling stay counted as lost.
    pub(crate) fn settle(&mut self, time: f64, rate: f64) {
        self.settling = true;
        // The paddle is at rest, so the reduced largest speed is the fluid's.
        let mut peak = self.vmax2.sqrt();
        let mut last = peak;
        while self.state.time < time {
            let info = self.step(time);
            let f = 1.0 / (1.0 + info.dt * rate);
            let p = &mut self.p;
            p.vel
                .par_iter_mut()
                .zip(p.kind.par_iter())
                .for_each(|(v, k)| {
                    if k.is_fluid() {
                        *v *= f;
                    }
                });
            peak = peak.max(self.vmax2.sqrt());
            last = f * self.vmax2.sqrt();
        }
        self.settling = false;
        self.settled = Some(Settled {
            steps: self.state.step,
            time,
            rate,
            peak_speed: peak,
            final_speed: last,
            lost: self.state.losses.total(),
        });
        let e = &mut self.state.energy;
        e.paddle_work = 0.0;
        e.viscous_dissipation = 0.0;
        e.damping_loss = 0.0;
        self.state.time = 0.0;
        self.state.step = 0;
        self.profile = Profile::default();
    }

    /// What the settling run of `[solver.settle]` did (`None` without one, or after a
    /// restart, whose checkpoint holds the settled state).
    pub fn settled(&self) -> Option<Settled> {
        self.settled
    }

    /// The solver's arrays in single-process slot order, before any rate is evaluated.
    pub(crate) fn build(
        cfg: &SolverConfig,
        gen: Generated,
        comm: Box<dyn Comm>,
    ) -> Result<Self, String> {
        if comm.size() > 1 && cfg.integrator != Integrator::Leapfrog {
            return Err(format!(
                "solver.integrator = {:?} runs on one rank only (it evaluates twice a step; \
                 the subdomain exchange is built for the leapfrog): use \"leapfrog\" or one rank",
                cfg.integrator
            ));
        }
        let isa = Isa::resolve(cfg.simd)?;
        let derived = derive(cfg, &gen);
        let dim = gen.dimensions;
        let eos = Tait::new(gen.rho0, cfg.gamma, derived.sound_speed);
        let h = derived.h;
        let kernel = match cfg.kernel {
            KernelChoice::CubicSpline => KernelImpl::Cubic(CubicSpline::with_dimensions(h, dim)),
            KernelChoice::WendlandC2 => KernelImpl::Wendland(WendlandC2::with_dimensions(h, dim)),
        };
        let eta2 = cfg.viscosity.eta2 * h * h;
        let delta = cfg.density_diffusion.delta.unwrap_or(0.1);
        let coef = 2.0 * delta * h * derived.sound_speed;
        let diffusion = match cfg.density_diffusion.model {
            DiffusionModel::None => DiffusionImpl::None,
            DiffusionModel::Molteni => DiffusionImpl::Molteni(Molteni { coef, eta2 }),
            DiffusionModel::Fourtakas => DiffusionImpl::Fourtakas(Fourtakas {
                coef,
                eta2,
                hydro: gen.rho0 * cfg.gravity / (derived.sound_speed * derived.sound_speed),
            }),
        };
        let viscosity = match cfg.viscosity.model {
            ViscosityModel::Cleary => ViscosityImpl::Cleary(Cleary {
                k: cfg.viscosity.xi(dim) * 2.0 * derived.mu,
                eta2,
            }),
            ViscosityModel::Artificial => ViscosityImpl::Artificial(Artificial {
                ach: cfg.viscosity.alpha.unwrap_or(0.0) * derived.sound_speed * h,
                eta2,
            }),
            ViscosityModel::Laminar => ViscosityImpl::Laminar(Laminar {
                four_nu: 4.0 * derived.mu / gen.rho0,
                eta2,
            }),
        };
        let model = PairModel {
            r0: derived.r0,
            strength: derived.strength,
            p1: cfg.boundary.p1,
            p2: cfg.boundary.p2,
            gravity: cfg.gravity,
            wall_viscosity: cfg.viscosity.boundary_factor,
        };
        // Boundary and piston first, fluid last (stable within each group).
        let mut p = gen.particles;
        let n = p.len();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&i| p.kind[i].is_fluid());
        // Collected from the order (exact capacities: pushing would leave up to 2× each), one
        // array at a time, so that the particles are held once and one array twice.
        fn reorder<T: Copy>(v: &mut Vec<T>, order: &[usize]) {
            *v = order.iter().map(|&i| v[i]).collect();
        }
        reorder(&mut p.id, &order);
        reorder(&mut p.kind, &order);
        reorder(&mut p.pos, &order);
        reorder(&mut p.vel, &order);
        reorder(&mut p.rho, &order);
        reorder(&mut p.mass, &order);
        p.pressure = Vec::new();
        p.pressure = vec![0.0; n];
        for i in 0..n {
            p.pressure[i] = eos.pressure(p.rho[i]);
        }
        let piston_slots: Vec<usize> = (0..n).filter(|&i| p.kind[i] == Kind::Piston).collect();
        let piston_base = piston_slots.iter().map(|&i| p.pos[i]).collect();
        let radius = (2.0 * h).max(derived.r0);
        // Support-sized cells for the symmetric passes only (f32 on one rank): the gather
        // passes (f64, or f32 on several ranks) keep what they were measured with.
        let reach = match cfg.pair_precision {
            PairPrecision::F32 if comm.size() == 1 => LANES_REACH,
            _ => GRID_REACH,
        };
        let grid = CellGrid::with_reach(gen.domain.min, gen.domain.max, radius, reach);
        let mut sub = Sub::new(comm, radius);
        if sub.ranks() > 1 {
            // Ranks order their slots by (kind, id): that must be the order of one process.
            let sorted =
                p.id.windows(2)
                    .zip(p.kind.windows(2))
                    .all(|(i, k)| (k[0].is_fluid(), i[0]) < (k[1].is_fluid(), i[1]));
            if !sorted {
                return Err(
                    "particle ids are not increasing within each kind (the generator's \
                            order): several ranks cannot reproduce the one-process order"
                        .into(),
                );
            }
            sub.piston_rest = piston_slots
                .iter()
                .zip(&piston_base)
                .map(|(&i, &b)| (p.id[i], b))
                .collect();
        }
        let own = vec![true; n];
        let s = Self {
            cfg: cfg.clone(),
            derived,
            eos,
            model,
            kernel,
            diffusion,
            viscosity,
            dimensions: dim,
            domain: gen.domain,
            acc: SlotAcc::zeros(&p.kind),
            drho: vec![0.0; n],
            // Only XSPH and shifting drift particles: without them the array stays empty.
            drift: if drifts(cfg) {
                vec![Vec3::zeros(); n]
            } else {
                Vec::new()
            },
            p,
            wavemaker: gen.wavemaker.map(|w| (w.normal, w.motion)),
            settling: false,
            settled: None,
            vmax2: 0.0,
            piston_slots,
            piston_base,
            piston_time: 0.0,
            grid,
            packed_fluid: PackedSet::default(),
            packed_solid: PackedSet::default(),
            solid_packed_at: None,
            sun_drift: Vec::new(),
            rates: Vec::new(),
            powers: Vec::new(),
            wall_power: 0.0,
            recv: lanes::Recv::default(),
            aux: Vec::new(),
            drho_solid: Vec::new(),
            lists: Vec::new(),
            lanes: (cfg.pair_precision == PairPrecision::F32).then(Box::default),
            isa,
            saved: None,
            state: IntegratorState {
                time: 0.0,
                step: 0,
                dt: 0.0,
                dt_limit: DtLimit::Cfl,
                losses: Losses::default(),
                energy: EnergyLedger::default(),
            },
            neighbours_mean: 0.0,
            pairs: 0,
            solid_pairs: 0,
            profile: Profile::default(),
            sub,
            own,
            has_halo: false,
            fluid_pairs_owned: (0, 0),
        };
        Ok(s)
    }

    /// Continues a run from a checkpoint's arrays and integrator state. `gen` must be the
    /// generation of the same scene (it supplies the domain, the wave-maker and the piston's
    /// rest positions); boundary particles must match it slot for slot. `rates` holds the
    /// last evaluation's accelerations, density rates and extra drift velocities per slot.
    pub fn restore(
        cfg: &SolverConfig,
        gen: Generated,
        particles: Particles,
        rates: SlotRates,
        state: IntegratorState,
    ) -> Result<Self, String> {
        Self::restore_on(cfg, gen, particles, rates, state, Box::new(SingleRank))
    }

    /// As [`Solver::restore`], as one rank of `comm` (collective). The checkpoint holds the
    /// whole run's particles; each rank keeps those of its rectangle, cut afresh, so a run may
    /// restart on another number of ranks.
    pub fn restore_on(
        cfg: &SolverConfig,
        gen: Generated,
        particles: Particles,
        rates: SlotRates,
        state: IntegratorState,
        comm: Box<dyn Comm>,
    ) -> Result<Self, String> {
        let mut s = Self::build(cfg, gen, comm)?;
        // The generation's fluid goes (the checkpoint's replaces it); only the boundary stays.
        s.remove_escaped(0);
        let solid = s.p.kind.iter().take_while(|k| !k.is_fluid()).count();
        let n = particles.len();
        if n < solid
            || rates.acc.len() > n
            || rates.acc.len() < n - solid
            || rates.drho.len() != n
            || (rates.drift.len() != n && !rates.drift.is_empty())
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
        s.own = vec![true; particles.len()];
        s.p = particles;
        s.acc = SlotAcc::from_vec(rates.acc, &s.p.kind);
        s.drho = rates.drho;
        if s.drifts() {
            s.drift = if rates.drift.is_empty() {
                vec![Vec3::zeros(); n]
            } else {
                rates.drift
            };
        }
        s.state = state;
        s.piston_time = s.state.time;
        if s.sub.ranks() > 1 {
            s.localise()?;
        }
        Ok(s)
    }

    /// Starts boundary particles at the pressure of the fluid around them, extrapolated
    /// hydrostatically (Adami, Hu & Adams 2012, eq. 27 at rest), so a still scene starts in
    /// equilibrium instead of settling onto walls at ρ0.
    pub(crate) fn init_boundary_density(&mut self) {
        self.pack_f64();
        let f = &self.packed_fluid;
        let rho = self.wall_densities(|k| packed_state(f, k), false);
        // The packed boundary set now lags the slots' densities: the next pack is whole.
        self.solid_packed_at = None;
        let eos = self.eos;
        for (s, &i) in self.grid.solid.order.iter().enumerate() {
            let i = i as usize;
            self.p.rho[i] = rho[s];
            self.p.pressure[i] = eos.pressure(rho[s]);
        }
        if self.lanes_direct() {
            // The f32 passes pack from the particle arrays from now on.
            self.packed_fluid = PackedSet::default();
            self.packed_solid = PackedSet::default();
        }
    }
}
