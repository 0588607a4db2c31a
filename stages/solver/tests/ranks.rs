//! Domain decomposition: R ranks (threads joined by channels, the same code MPI ranks run)
//! step the same particles as one process, bit for bit, with no particle lost or duplicated.
//!
//! The solver keeps each rank's slots in the one-process order and uses the whole domain's
//! cell grid, so every neighbour sum is the one-process sum (see `runup_solver::subdomain`):
//! the particle states are compared bitwise. The energy ledger (paddle work, viscous
//! dissipation) is summed per rank and then over ranks, so it is compared to 1e-12 relative
//! (a different order of the same terms).

use runup_testkit as common;

use runup_solver::{Comm, PairPrecision, SingleRank, SlotRates, Solver, SolverConfig, ThreadComm};
use runup_state::{Generated, Kind, Losses, Particles, Vec3};

/// What a run ended with: the whole run's particles and rates, the time, dt, losses,
/// the energy ledger, and every rank's exchange counters.
struct End {
    p: Particles,
    rates: SlotRates,
    time: f64,
    dt: f64,
    losses: Losses,
    paddle_work: f64,
    dissipation: f64,
    migrated: u64,
    rebalances: u64,
    halo: u64,
    /// After every step: ids seen once each (owned) across ranks.
    census_ok: bool,
}

/// The scene's solver settings with the f64 pair passes, unless its text names
/// `pair_precision`: the default preset's f32 passes agree across ranks to f32 rounding only
/// (the f32 test below), and the bitwise checks are of the f64 ones.
fn bitwise_pairs(text: &str, cfg: &SolverConfig) -> SolverConfig {
    let mut cfg = cfg.clone();
    if !text.contains("pair_precision") {
        cfg.pair_precision = PairPrecision::F64;
    }
    cfg
}

/// Runs `steps` steps of the prepared scene on `ranks` threads (1 rayon thread each), with
/// a rebalance whenever a rank owns more than `rebalance` × the mean; checks after every step
/// that the owned ids across ranks are each fluid/boundary particle exactly once.
fn run(text: &str, ranks: usize, steps: usize, rebalance: f64) -> End {
    run_with(text, |_| {}, ranks, steps, rebalance)
}

/// As [`run`], with the generated particles changed by `tweak` first.
fn run_with(
    text: &str,
    tweak: impl Fn(&mut Generated),
    ranks: usize,
    steps: usize,
    rebalance: f64,
) -> End {
    let prepared = common::scene(text);
    let cfg = bitwise_pairs(text, &prepared.scene.solver);
    let mut gen = prepared.generated;
    tweak(&mut gen);
    let comms: Vec<Box<dyn Comm>> = if ranks == 1 {
        vec![Box::new(SingleRank)]
    } else {
        ThreadComm::group(ranks)
            .into_iter()
            .map(|c| Box::new(c) as Box<dyn Comm>)
            .collect()
    };
    let handles: Vec<_> = comms
        .into_iter()
        .map(|comm| {
            let (cfg, gen) = (cfg.clone(), gen.clone());
            std::thread::spawn(move || {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(1)
                    .build()
                    .unwrap();
                pool.install(|| {
                    let mut s = Solver::new_on(&cfg, gen, comm).expect("set up");
                    s.set_rebalance_threshold(rebalance);
                    let mut census_ok = true;
                    // Particles at the start: those gathered and those removed when built.
                    let total = s.gather().map(|(p, _)| p.len() as u64 + s.losses().total());
                    for _ in 0..steps {
                        s.step(f64::INFINITY);
                        // Census: the gathered set has every id once, and with the particles
                        // lost accounts for all.
                        if let Some((n, unique)) = s.census() {
                            census_ok &= unique && n + s.losses().total() == total.unwrap();
                        }
                        if let Some((p, _)) = s.gather() {
                            let mut ids: Vec<(bool, u32)> = (0..p.len())
                                .map(|i| (p.kind[i].is_fluid(), p.id[i]))
                                .collect();
                            let n = ids.len();
                            ids.dedup();
                            census_ok &=
                                ids.len() == n && n as u64 + s.losses().total() == total.unwrap();
                        }
                    }
                    let st = s.state().clone();
                    // Every rank holds the run's losses, the first lost included.
                    assert_eq!(st.losses, s.losses().clone());
                    let x = s.exchange_stats();
                    (s.gather(), st, x, census_ok)
                })
            })
        })
        .collect();
    let results: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    let mut it = results.into_iter();
    let (g, st, x0, ok0) = it.next().unwrap();
    let (mut migrated, mut rebalances, mut halo) = (x0.migrated, x0.rebalances, x0.halo_particles);
    for (g, _, x, _) in it {
        assert!(g.is_none(), "only rank 0 gathers");
        migrated += x.migrated;
        rebalances = rebalances.max(x.rebalances);
        halo += x.halo_particles;
    }
    let (p, rates) = g.expect("rank 0 gathers");
    End {
        p,
        rates,
        time: st.time,
        dt: st.dt,
        losses: st.losses,
        paddle_work: st.energy.paddle_work,
        dissipation: st.energy.viscous_dissipation,
        migrated,
        rebalances,
        halo,
        census_ok: ok0,
    }
}

fn bits(v: &[runup_state::Vec3]) -> Vec<[u64; 3]> {
    v.iter()
        .map(|a| [a.x.to_bits(), a.y.to_bits(), a.z.to_bits()])
        .collect()
}

/// The particle arrays and rates, bit for bit, and the integrator state.
fn assert_same(one: &End, many: &End, what: &str) {
    assert_eq!(one.p.id, many.p.id, "{what}: ids/order");
    assert_eq!(one.p.kind, many.p.kind, "{what}: kinds");
    assert_eq!(bits(&one.p.pos), bits(&many.p.pos), "{what}: positions");
    assert_eq!(bits(&one.p.vel), bits(&many.p.vel), "{what}: velocities");
    let b = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(b(&one.p.rho), b(&many.p.rho), "{what}: densities");
    assert_eq!(b(&one.p.pressure), b(&many.p.pressure), "{what}: pressures");
    assert_eq!(
        bits(&one.rates.acc),
        bits(&many.rates.acc),
        "{what}: accelerations"
    );
    assert_eq!(
        b(&one.rates.drho),
        b(&many.rates.drho),
        "{what}: density rates"
    );
    assert_eq!(
        one.p.state_hash(),
        many.p.state_hash(),
        "{what}: state hash"
    );
    assert_eq!(one.time.to_bits(), many.time.to_bits(), "{what}: time");
    assert_eq!(one.dt.to_bits(), many.dt.to_bits(), "{what}: next dt");
    assert_eq!(one.losses, many.losses, "{what}: losses and the first lost");
    let rel = |a: f64, b: f64| (a - b).abs() / a.abs().max(b.abs()).max(1e-300);
    assert!(
        rel(one.paddle_work, many.paddle_work) < 1e-12 || one.paddle_work == many.paddle_work,
        "{what}: paddle work {} vs {}",
        one.paddle_work,
        many.paddle_work
    );
    assert!(
        rel(one.dissipation, many.dissipation) < 1e-12,
        "{what}: dissipation {} vs {}",
        one.dissipation,
        many.dissipation
    );
    assert!(many.census_ok, "{what}: a particle was lost or duplicated");
}

/// A 3D dam break in a tank (the scene defaults: extrapolated free-slip walls): 2 and 3
/// ranks, and 3 ranks that rebalance at every step (particles then migrate between any
/// ranks).
#[test]
fn dam_break_on_2_and_3_ranks_is_bitwise_one_process() {
    let text = common::tank(
        [0.6, 0.1, 0.3],
        [[0.0, 0.0, 0.0], [0.15, 0.1, 0.2]],
        0.0125,
        1.0,
        "[solver.viscosity]\nalpha = 0.02\n",
    );
    // The scene defaults' walls: extrapolated (each evaluation refreshes the halo twice).
    assert_eq!(
        common::scene(&text).scene.solver.boundary.model,
        runup_solver::BoundaryModel::Adami
    );
    let steps = 300;
    let one = run(&text, 1, steps, 1.2);
    assert!(one.p.count(Kind::Fluid) > 1000);
    common::assert_losses(&one.losses, 0, "3D dam break"); // measured: 0
    for (ranks, rebalance) in [(2, 1.2), (3, 1.2), (3, 0.0)] {
        let many = run(&text, ranks, steps, rebalance);
        let what = format!("{ranks} ranks, rebalance at {rebalance}");
        assert_same(&one, &many, &what);
        common::assert_losses(&many.losses, 0, &what); // measured: 0
        assert!(many.halo > 0, "{what}: no halo was exchanged");
        if rebalance == 0.0 {
            assert!(
                many.rebalances > 10,
                "{what}: {} rebalances",
                many.rebalances
            );
            assert!(many.migrated > 0, "{what}: nothing migrated");
        }
    }
}

/// A 2D flume with the piston wave-maker (moving boundary particles owned wherever they
/// are), Fourtakas density diffusion, XSPH and a settling run (every rank settles in step),
/// on 4 ranks cut along the flume.
#[test]
fn piston_flume_with_effects_on_4_ranks_is_bitwise_one_process() {
    let text = format!(
        "{}\n[solver.density_diffusion]\nmodel = \"fourtakas\"\n[solver.xsph]\nepsilon = 0.5\n\
         [solver.settle]\ntime = 0.02\n",
        common::tank(
            [2.0, 0.1, 0.3],
            [[0.0, 0.0, 0.0], [2.0, 0.1, 0.15]],
            0.01,
            1.0,
            "[wavemaker]\nstart = [0.05, 0.1]\nend = [0.05, 0.0]\nv_max = 0.6\nf = 2.5\n\
             stop_time = 0.4\ntop = 0.3\n",
        )
        .replace("setup = \"tank\"", "setup = \"tank\"\ndimensions = 2")
    );
    let steps = 200;
    let one = run(&text, 1, steps, 1.2);
    let many = run(&text, 4, steps, 0.0);
    assert_same(&one, &many, "2D flume, 4 ranks");
    assert!(one.paddle_work > 0.0, "the paddle did work");
    common::assert_losses(&one.losses, 0, "2D flume"); // measured: 0
}

/// The built-in default coast (DEM terrain, open-water paddle, 39,434 fluid and ~270,000
/// boundary and piston particles) on 2 ranks, with the f64 pair passes (the scene asks for
/// f32, which several ranks reproduce to rounding only: the test below).
#[test]
fn default_coast_on_2_ranks_is_bitwise_one_process() {
    let prepared = runup_scene::prepare(
        &runup_scene::Source::Builtin,
        &["solver.pair_precision=f64".to_string()],
    )
    .unwrap();
    let text = prepared.text.clone();
    let steps = 25;
    let one = run(&text, 1, steps, 1.2);
    let many = run(&text, 2, steps, 1.2);
    assert_same(&one, &many, "default coast, 2 ranks");
    common::assert_losses(&one.losses, 0, "default coast, 25 steps"); // measured: 0
}

/// A checkpoint of a one-process run, restored on 3 ranks, continues as the one-process run
/// does (restart on another number of ranks).
#[test]
fn restart_on_another_number_of_ranks_continues_bitwise() {
    let text = common::tank(
        [0.6, 0.1, 0.3],
        [[0.0, 0.0, 0.0], [0.15, 0.1, 0.2]],
        0.0125,
        1.0,
        "",
    );
    let prepared = common::scene(&text);
    let cfg = bitwise_pairs(&text, &prepared.scene.solver);
    let gen = prepared.generated;
    let mut a = Solver::new(&cfg, gen.clone());
    for _ in 0..20 {
        a.step(f64::INFINITY);
    }
    let (p, rates) = a.gather().unwrap();
    let state = a.state().clone();
    for _ in 0..20 {
        a.step(f64::INFINITY);
    }
    common::assert_losses(&a, 0, "restart, one process"); // measured: 0
    let want = a.particles().state_hash();
    let handles: Vec<_> = ThreadComm::group(3)
        .into_iter()
        .map(|c| {
            let (cfg, gen, p, rates, state) = (
                cfg.clone(),
                gen.clone(),
                p.clone(),
                rates.clone(),
                state.clone(),
            );
            std::thread::spawn(move || {
                let mut s = Solver::restore_on(&cfg, gen, p, rates, state, Box::new(c)).unwrap();
                for _ in 0..20 {
                    s.step(f64::INFINITY);
                }
                s.gather().map(|(p, _)| p.state_hash())
            })
        })
        .collect();
    let got: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    assert_eq!(got[0], Some(want));
}

/// Several ranks refuse what they cannot run, with the reason.
#[test]
fn several_ranks_refuse_the_two_evaluation_integrators() {
    let text = common::tank(
        [0.6, 0.1, 0.3],
        [[0.0, 0.0, 0.0], [0.15, 0.1, 0.2]],
        0.025,
        1.0,
        "[solver]\nintegrator = \"symplectic\"\n",
    );
    let prepared = common::scene(&text);
    let comm = ThreadComm::group(2).into_iter().next().unwrap();
    let e = Solver::new_on(&prepared.scene.solver, prepared.generated, Box::new(comm))
        .err()
        .expect("refused");
    assert!(e.contains("leapfrog"), "{e}");
}

/// The f32 pair passes on several ranks (the lanes packed from each rank's owned and halo
/// particles) agree with one process to within f32 rounding, but need not be bitwise: a row
/// of a particle near a cut holds only the halo's part of its cells, so a hit can land in
/// another lane and the eight lane sums add in another grouping. Measured after 300 steps:
/// 2 ranks bitwise equal; 3 ranks rebalancing every step 5.8e-8 dp (bound 1e-5 dp).
#[test]
fn f32_pairs_on_several_ranks_agree_with_one_process() {
    let dp = 0.0125;
    let text = common::tank(
        [0.6, 0.1, 0.3],
        [[0.0, 0.0, 0.0], [0.15, 0.1, 0.2]],
        dp,
        1.0,
        "[solver]\npair_precision = \"f32\"\n[solver.viscosity]\nalpha = 0.02\n",
    );
    let one = run(&text, 1, 300, 1.2);
    for (ranks, rebalance) in [(2, 1.2), (3, 0.0)] {
        let many = run(&text, ranks, 300, rebalance);
        assert_eq!(one.p.id, many.p.id);
        assert_eq!(one.losses, many.losses);
        common::assert_losses(&many.losses, 0, "f32 pairs, ranks"); // measured: 0
        assert!(many.halo > 0, "no halo was exchanged");
        let worst = one
            .p
            .pos
            .iter()
            .zip(&many.p.pos)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        println!(
            "f32 on {ranks} ranks (rebalance at {rebalance}): largest position difference \
             {:.2e} dp (bitwise: {})",
            worst / dp,
            one.p.state_hash() == many.p.state_hash()
        );
        assert!(
            worst < 1e-5 * dp,
            "{ranks} ranks: positions differ by {worst} m"
        );
    }
}

/// Losses on several ranks are the one process's: counted by reason in the step's
/// all-gather and the first lost recorded in the same order, whatever the ranks. The 3D dam
/// break above with its domain cut 2 cm above the walls, at z = 0.32 m, and the water over
/// x < 0.05 m launched up at 4 m/s (it leaves through the top within 300 steps), one particle starting at 1.5 ρ0 and
/// one with a NaN velocity (both removed when the solver is built, on every rank alike): 1
/// process, 2 ranks, and 3 ranks rebalancing at every step.
#[test]
fn losses_and_the_first_lost_on_several_ranks_are_one_process_s() {
    let text = common::tank(
        [0.6, 0.1, 0.3],
        [[0.0, 0.0, 0.0], [0.15, 0.1, 0.2]],
        0.0125,
        1.0,
        "[solver.viscosity]\nalpha = 0.02\n",
    );
    let tweak = |g: &mut Generated| {
        g.domain.max.z = 0.32;
        let p = &mut g.particles;
        let fluid: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i].is_fluid()).collect();
        for &i in &fluid {
            if p.pos[i].x < 0.05 {
                p.vel[i] = Vec3::new(0.0, 0.0, 4.0);
            }
        }
        p.rho[fluid[10]] = 1500.0;
        p.vel[fluid[20]].y = f64::NAN;
    };
    let steps = 300;
    let one = run_with(&text, tweak, 1, steps, 1.2);
    let l = &one.losses;
    println!(
        "ranks losses: {} ({}); first: {:?}",
        l.total(),
        l.by_reason(),
        l.first
            .iter()
            .map(|p| (p.id, p.reason, p.step))
            .collect::<Vec<_>>()
    );
    assert_eq!((l.non_finite, l.density), (1, 1));
    assert!(l.left_domain > 8, "{} left the domain", l.left_domain);
    assert_eq!(l.first.len(), Losses::FIRST);
    assert_eq!((l.first[0].step, l.first[1].step), (0, 0));
    for (ranks, rebalance) in [(2, 1.2), (3, 0.0)] {
        let many = run_with(&text, tweak, ranks, steps, rebalance);
        assert_same(&one, &many, &format!("losses on {ranks} ranks"));
    }
}
