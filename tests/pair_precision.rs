//! `solver.pair_precision = "f32"`: the pair passes in f32, sixteen pairs at a time (issue #9).
//! What the precision costs in accuracy, against the f64 passes and against experiment, and
//! that the path keeps the determinism promises.

mod common;

use common::MARTIN_MOYCE;
use runup_solver::Solver;
use runup_state::Kind;

/// A 3D dam break (column a × a/2 × 2a, a = 0.1 m, dp = a/12) in a tank 4a long, with the
/// scene's solver section extended by `extra`.
fn dam_break_3d(extra: &str) -> runup_scene::Prepared {
    let a = 0.1;
    common::scene(&common::tank(
        [4.0 * a, 0.5 * a, 2.5 * a],
        [[0.0, 0.0, 0.0], [a, 0.5 * a, 2.0 * a]],
        a / 12.0,
        1.0,
        &format!("[solver]\n{extra}\n[solver.viscosity]\nalpha = 0.02\n"),
    ))
}

fn fluid(s: &Solver) -> Vec<usize> {
    let q = s.particles();
    (0..q.len()).filter(|&i| q.kind[i] == Kind::Fluid).collect()
}

/// The rates agree with the f64 passes'. At release (the column at rest) the accelerations
/// differ by parts in 10⁷ of the pressure term's scale g·2a/h (measured 4.9e-7, 16-lane
/// blocks) and the neighbour counts are the same. After 40 steps of collapse (the velocities
/// no longer zero), the density rates differ by parts in 10⁶ of the largest (measured
/// 7.1e-7) and the positions by parts in 10⁸ of dp (measured 3.2e-8).
#[test]
fn f32_rates_match_f64_rates() {
    let p64 = dam_break_3d("");
    let p32 = dam_break_3d("pair_precision = \"f32\"");
    let dp = 0.1 / 12.0;
    let mut s64 = Solver::new(&p64.scene.solver, p64.generated);
    let mut s32 = Solver::new(&p32.scene.solver, p32.generated);
    assert_eq!(s64.neighbours_mean(), s32.neighbours_mean());
    assert_eq!(s64.pairs(), s32.pairs());
    let idx = fluid(&s64);
    // The pressure gradient's scale: a bed particle's pressure term, g · depth / h.
    let scale = 9.81 * 0.2 / (1.3 * dp);
    let (a64, a32) = (s64.accelerations(), s32.accelerations());
    let worst_a = idx
        .iter()
        .map(|&i| (a64[i] - a32[i]).norm())
        .fold(0.0, f64::max);
    for _ in 0..40 {
        s64.step(1.0);
        s32.step(1.0);
    }
    common::assert_losses(&s64, 0, "f64 rates"); // measured: 0
    common::assert_losses(&s32, 0, "f32 rates"); // measured: 0
    let (r64, r32) = (s64.slot_rates(), s32.slot_rates());
    let drho_scale = idx.iter().map(|&i| r64.drho[i].abs()).fold(0.0, f64::max);
    let worst_d = idx
        .iter()
        .map(|&i| (r64.drho[i] - r32.drho[i]).abs())
        .fold(0.0, f64::max);
    let (q64, q32) = (s64.particles(), s32.particles());
    let worst_x = idx
        .iter()
        .map(|&i| (q64.pos[i] - q32.pos[i]).norm())
        .fold(0.0, f64::max);
    println!(
        "at release: largest |Δa| = {worst_a:.3e} m/s² ({:.2e} of g·2a/h); after 40 steps: \
         largest |ΔDρ/Dt| {:.2e} of the largest ({drho_scale:.3e} kg/m³/s), |Δx| {:.2e} dp",
        worst_a / scale,
        worst_d / drho_scale,
        worst_x / dp
    );
    assert!(
        worst_a < 5e-6 * scale,
        "accelerations differ by {worst_a} m/s²"
    );
    assert!(drho_scale > 0.0);
    assert!(
        worst_d < 2e-5 * drho_scale,
        "density rates differ by {worst_d}"
    );
    assert!(worst_x < 1e-6 * dp, "positions differ by {worst_x} m");
}

/// The same 2D dam break as `stages/solver/tests/effects.rs` (a = 0.1 m, dp = a/32) in f32: the front
/// passes the same Martin & Moyce check (each point within 20%, RMS below 15%) and stays
/// within 1% of a (measured 0.0–0.3%) of the f64 run's front at every instant.
#[test]
fn f32_dam_break_front_matches_f64_and_martin_moyce() {
    let a = 0.1;
    let run = |extra: &str| {
        let text = common::tank(
            [6.0 * a, 0.1, 3.0 * a],
            [[0.0, 0.0, 0.0], [a, 0.1, 2.0 * a]],
            a / 32.0,
            10.0,
            &format!("[solver]\n{extra}\n[solver.viscosity]\nalpha = 0.02\n"),
        )
        .replace("setup = \"tank\"", "setup = \"tank\"\ndimensions = 2");
        let p = common::scene(&text);
        let mut s = Solver::new(&p.scene.solver, p.generated);
        let scale = (2.0 * 9.81 / a).sqrt();
        let mut fronts = Vec::new();
        for &(tn, _) in &MARTIN_MOYCE {
            let t = tn / scale;
            while s.state().time < t {
                s.step(t);
            }
            let q = s.particles();
            let x = fluid(&s).iter().map(|&i| q.pos[i].x).fold(0.0, f64::max);
            fronts.push(x / a);
        }
        common::assert_losses(&s, 0, &format!("dam break {extra:?}")); // measured: 0
        fronts
    };
    let f64_front = run("");
    let f32_front = run("pair_precision = \"f32\"");
    let errors: Vec<f64> = f32_front
        .iter()
        .zip(&MARTIN_MOYCE)
        .map(|(z, &(_, zn))| (z - zn) / zn)
        .collect();
    println!(
        "f64 fronts / a {f64_front:.4?}\nf32 fronts / a {f32_front:.4?}\nf32 errors {errors:.3?}"
    );
    assert!(errors.iter().all(|e| e.abs() < 0.20), "{errors:?}");
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    assert!(rms < 0.15, "RMS {rms}");
    for (x32, x64) in f32_front.iter().zip(&f64_front) {
        assert!((x32 - x64).abs() < 0.01, "f32 front {x32} a vs f64 {x64} a");
    }
}

/// Still water 0.2 m deep in 3D with the default dynamic + repulsive walls: the f32 passes
/// hold it as the f64 passes do (the largest kinetic energy after the first 0.1 s below
/// 1e-4 M g H, measured 6e-6 for both; the surface within dp/4 of its start).
#[test]
fn f32_still_water_stays_still() {
    let h = 0.2;
    let dp = h / 10.0;
    for extra in ["", "pair_precision = \"f32\""] {
        let p = common::scene(&common::tank(
            [0.3, 0.2, 0.3],
            [[0.0, 0.0, 0.0], [0.3, 0.2, h]],
            dp,
            1.0,
            &format!("[solver]\n{extra}\n[solver.viscosity]\nalpha = 0.05\n"),
        ));
        let mut s = Solver::new(&p.scene.solver, p.generated);
        let m = fluid(&s).len() as f64;
        let top0 = {
            let q = s.particles();
            fluid(&s).iter().map(|&i| q.pos[i].z).fold(0.0, f64::max)
        };
        let mut worst = 0.0f64;
        while s.state().time < 0.5 {
            s.step(0.5);
            if s.state().time > 0.1 {
                let q = s.particles();
                let ke: f64 = fluid(&s)
                    .iter()
                    .map(|&i| 0.5 * q.vel[i].norm_squared())
                    .sum::<f64>()
                    / (m * 9.81 * h);
                worst = worst.max(ke);
            }
        }
        let q = s.particles();
        let top = fluid(&s).iter().map(|&i| q.pos[i].z).fold(0.0, f64::max);
        println!(
            "{extra:?}: max KE {worst:.2e} M g H, surface moved {:+.3} dp",
            (top - top0) / dp
        );
        assert!(worst < 1e-4, "{extra:?}: KE {worst}");
        common::assert_losses(&s, 0, &format!("still water {extra:?}")); // measured: 0
        assert!(
            (top - top0).abs() < 0.25 * dp,
            "{extra:?}: surface {top} vs {top0}"
        );
    }
}

/// The f32 passes give bitwise the same state on 1 and 2 threads (every sum is a particle's
/// own, its lanes added in lane order).
#[test]
fn f32_is_bitwise_the_same_on_one_and_two_threads() {
    let hashes: Vec<u64> = [1, 2]
        .iter()
        .map(|&n| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap();
            pool.install(|| {
                let p = dam_break_3d("pair_precision = \"f32\"");
                let mut s = Solver::new(&p.scene.solver, p.generated);
                for _ in 0..40 {
                    s.step(1.0);
                }
                common::assert_losses(&s, 0, "f32 threads"); // measured: 0
                s.particles().state_hash()
            })
        })
        .collect();
    assert_eq!(hashes[0], hashes[1]);
}

/// The AVX-512 copy of the f32 passes (picked at run time), the AVX2 copy
/// (`solver.simd = "avx2"`) and the portable copy (`solver.simd = "portable"`) give bitwise
/// the same state: the same IEEE operations on the same 16-lane blocks in the same order. On a
/// CPU without AVX-512 (or AVX2) the runs that would take it take the next copy down, and
/// the test holds. Both with the default walls and with the `adami` walls (whose
/// extrapolated densities the lanes compute too).
#[test]
fn f32_avx512_avx_and_portable_copies_give_the_same_bits() {
    let dir = tempfile::tempdir().unwrap();
    let a = 0.1;
    for (tag, walls) in [
        ("dbc", ""),
        ("adami", "[solver.boundary]\nmodel = \"adami\"\n"),
    ] {
        let scene = dir.path().join(format!("{tag}.toml"));
        let text = common::tank(
            [4.0 * a, 0.5 * a, 2.5 * a],
            [[0.0, 0.0, 0.0], [a, 0.5 * a, 2.0 * a]],
            a / 8.0,
            0.05,
            &format!(
                "[solver]\npair_precision = \"f32\"\n[solver.density_diffusion]\n\
                 model = \"fourtakas\"\n[solver.viscosity]\nalpha = 0.02\n{walls}"
            ),
        );
        std::fs::write(&scene, text).unwrap();
        let mut hashes = Vec::new();
        use common::Cpu;
        for cpu in [Cpu::Best, Cpu::NoAvx512, Cpu::Baseline] {
            let out = dir.path().join(format!("{tag}-{cpu:?}"));
            let (hash, steps) = common::run_on_cpu(&scene, &out, &["--threads", "1"], cpu);
            assert!(steps > 50, "{tag}: {steps} steps");
            hashes.push(hash);
        }
        assert_eq!(hashes[0], hashes[1], "{tag}: AVX-512 and AVX2 copies");
        assert_eq!(hashes[0], hashes[2], "{tag}: AVX-512 and portable copies");
    }
}

/// A run with f32 pairs stopped with `--until` and resumed from its checkpoint ends in the
/// straight run's state, bit for bit, with the piston still moving at the checkpoint.
#[test]
fn f32_resumed_run_equals_the_straight_run() {
    use runup::pipeline::{run, RunOptions};
    let scene = || {
        common::scene(&common::tank(
            [0.6, 0.05, 0.3],
            [[0.05, 0.0, 0.0], [0.6, 0.05, 0.15]],
            0.0125,
            0.2,
            "[solver]\npair_precision = \"f32\"\n[solver.viscosity]\nalpha = 0.02\n\n\
             [checkpoint]\ninterval = 0.05\nkeep = 10\n\n[wavemaker]\nstart = [0.03, 0.05]\n\
             end = [0.03, 0.0]\nv_max = 0.5\nf = 3.0\nstop_time = 0.15\ntop = 0.1\n",
        ))
    };
    let dir = tempfile::tempdir().unwrap();
    let full = run(scene(), RunOptions::new(dir.path().join("a"))).unwrap();
    common::assert_losses(&full.losses, 0, "f32_resumed_run_equals_the_straight_run"); // measured: 0
    let mut o = RunOptions::new(dir.path().join("b"));
    o.until = Some(0.1);
    let half = run(scene(), o).unwrap();
    common::assert_losses(&half.losses, 0, "f32_resumed_run_equals_the_straight_run"); // measured: 0
    assert_eq!(half.exit_reason, "until");
    let ck = runup_writers::read_checkpoint(
        &runup_writers::newest_checkpoint(&dir.path().join("b")).unwrap(),
    )
    .unwrap();
    let mut o = RunOptions::new(dir.path().join("b"));
    o.resume = Some(ck);
    let rest = run(scene(), o).unwrap();
    common::assert_losses(&rest.losses, 0, "f32_resumed_run_equals_the_straight_run"); // measured: 0
    assert_eq!(rest.exit_reason, "completed");
    assert_eq!(rest.final_state_hash, full.final_state_hash);
}

/// Fixed walls keep their packed state (the f32 lanes, the f64 packed set) from step to step
/// while the boundary list keeps its order, and only the piston is packed again: that must
/// give what packing every boundary particle afresh gives. A solver restored from the
/// previous one's arrays before every step packs everything whole; with the piston moving
/// across cells (the boundary list sorted again) and dynamic walls whose densities change,
/// the two runs end bitwise equal, with either pair precision: the state, and the slots'
/// Dρ/Dt (which the f32 path leaves alone where a wall particle's was and stays zero, so a
/// wall the fluid has left must have had its zero written once).
#[test]
fn kept_boundary_packs_equal_packing_afresh_every_step() {
    for precision in ["f32", "f64"] {
        let text = common::tank(
            [0.3, 0.05, 0.2],
            [[0.05, 0.0, 0.0], [0.3, 0.05, 0.1]],
            0.01,
            1.0,
            &format!(
                "[solver]\npair_precision = \"{precision}\"\n[solver.viscosity]\nalpha = 0.02\n\n\
                 [wavemaker]\nstart = [0.03, 0.05]\nend = [0.03, 0.0]\nv_max = 1.0\nf = 3.0\n\
                 stop_time = 1.0\ntop = 0.1\n"
            ),
        );
        let cfg = common::scene(&text).scene.solver;
        let mut straight = Solver::new(&cfg, common::scene(&text).generated);
        let mut afresh = Solver::new(&cfg, common::scene(&text).generated);
        let piston = |s: &Solver| {
            let p = s.particles();
            (0..p.len())
                .find(|&i| p.kind[i] == Kind::Piston)
                .map(|i| p.pos[i].x)
                .unwrap()
        };
        let x0 = piston(&straight);
        for _ in 0..400 {
            straight.step(f64::INFINITY);
            afresh.step(f64::INFINITY);
            afresh = Solver::restore(
                &cfg,
                common::scene(&text).generated,
                afresh.particles().clone(),
                afresh.slot_rates(),
                afresh.state().clone(),
            )
            .unwrap();
        }
        common::assert_losses(&straight, 0, &format!("{precision} restarts")); // measured: 0
                                                                               // The piston crossed at least one cell (h = 1.3 dp) and the walls took up pressure.
        let moved = piston(&straight) - x0;
        assert!(moved > 0.013, "{precision}: the piston moved {moved} m");
        let p = straight.particles();
        let loaded = (0..p.len())
            .filter(|&i| !p.kind[i].is_fluid() && p.rho[i] != 1000.0)
            .count();
        assert!(
            loaded > 100,
            "{precision}: {loaded} boundary densities changed"
        );
        assert_eq!(
            straight.particles().state_hash(),
            afresh.particles().state_hash(),
            "{precision}: kept boundary packs differ from fresh ones"
        );
        let (a, b) = (straight.slot_rates().drho, afresh.slot_rates().drho);
        let differ = a.iter().zip(&b).filter(|(x, y)| x.to_bits() != y.to_bits());
        assert_eq!(differ.count(), 0, "{precision}: the slots' Dρ/Dt differ");
    }
}

/// The f32 path's arrays hold what their layout says and no more (issue #9's memory
/// target): per slot the state (77 B), Dρ/Dt (8), the f32 lanes (44), the cell list's entry
/// and the slot's cell (8), its kind flag and owner flag (2); per fluid slot its
/// acceleration (24); the symmetric passes' second halves in f32, the larger of 3 per fluid
/// slot (the acceleration) and 1 per slot (Dρ/Dt); per cell 2 B in each of the two lists.
/// Within 3% (the lanes' padding, the slabs); measured 146.8 B/particle on this tank,
/// against 146.6.
#[test]
fn f32_arrays_match_their_layout() {
    let p = dam_break_3d("pair_precision = \"f32\"");
    let (min, max) = (p.generated.domain.min, p.generated.domain.max);
    let s = Solver::new(&p.scene.solver, p.generated);
    let n = s.particles().len() as f64;
    let nf = fluid(&s).len() as f64;
    let d = s.derived();
    let radius = (2.0 * d.h).max(d.r0);
    let dims = runup_solver::CellGrid::with_reach(min, max, radius, 1).dims();
    let cells = (dims[0] * dims[1] * dims[2]) as f64;
    let halves = 4.0 * (3.0 * nf).max(n);
    let layout = n * (77.0 + 8.0 + 44.0 + 8.0 + 2.0) + nf * 24.0 + halves + cells * 4.0;
    let got = s.resident_bytes() as f64;
    println!(
        "f32 arrays: {got:.0} B = {:.1} B/particle; layout {:.1} ({n} slots, {nf} fluid, \
         {cells} cells)",
        got / n,
        layout / n
    );
    assert!(
        (got - layout).abs() < 0.03 * layout,
        "{got} B against the layout's {layout}"
    );
}
