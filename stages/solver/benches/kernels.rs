//! criterion benches of the solver's hot paths through its public API: kernel evaluation,
//! the equation of state, the cell grid (build and neighbour query) and one whole step of a
//! small 3D dam break.
//!
//! `cargo bench -p runup-solver` (≈ 1 min); `-- step` for one group. The whole-solver
//! figures with phase fractions and memory are `runup bench`'s.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use runup_particles::{FluidBox, ParticlesConfig, Setup, TankConfig, WallsConfig};
use runup_solver::{
    hydrostatic_density, sound_speed, CellGrid, CubicSpline, Solver, SolverConfig, Tait,
};
use runup_state::Vec3;
use std::hint::black_box;
use std::time::Duration;

const N: usize = 4096;

/// Distances spread over [0, 2h) (a Weyl sequence, so no pattern helps the branch predictor
/// more than real neighbour lists would).
fn distances(h: f64) -> Vec<f64> {
    (0..N)
        .map(|i| (i as f64 * 0.618_033_988_749_895).fract() * 2.0 * h)
        .collect()
}

fn kernel(c: &mut Criterion) {
    let h = 0.013;
    let k = CubicSpline::new(h);
    let r = distances(h);
    let mut g = c.benchmark_group("kernel");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("cubic_spline_w", |b| {
        b.iter(|| r.iter().map(|&x| k.w(black_box(x))).sum::<f64>())
    });
    g.bench_function("cubic_spline_grad_factor", |b| {
        b.iter(|| r.iter().map(|&x| k.grad_factor(black_box(x))).sum::<f64>())
    });
    g.finish();
}

fn eos(c: &mut Criterion) {
    let rho: Vec<f64> = (0..N)
        .map(|i| 990.0 + 20.0 * (i as f64 * 0.618_033_988_749_895).fract())
        .collect();
    let mut g = c.benchmark_group("eos");
    g.throughput(Throughput::Elements(N as u64));
    for gamma in [7.0, 7.5] {
        let t = Tait::new(1000.0, gamma, 40.0);
        g.bench_function(format!("tait_pressure_gamma_{gamma}"), |b| {
            b.iter(|| rho.iter().map(|&x| t.pressure(black_box(x))).sum::<f64>())
        });
    }
    g.finish();
}

/// 20³ points on a jittered lattice of spacing 1 in a 20³ box, cells of side 2.6 (h = 1.3).
fn cloud() -> Vec<Vec3> {
    let mut pts = Vec::new();
    for k in 0..20 {
        for j in 0..20 {
            for i in 0..20 {
                let n = (i + 20 * (j + 20 * k)) as f64;
                let jitter = |a: f64| ((n * a).fract() - 0.5) * 0.2;
                pts.push(Vec3::new(
                    i as f64 + 0.5 + jitter(0.618),
                    j as f64 + 0.5 + jitter(0.414),
                    k as f64 + 0.5 + jitter(0.732),
                ));
            }
        }
    }
    pts
}

fn grid(c: &mut Criterion) {
    let pts = cloud();
    let radius = 2.6;
    let fluid = |i: usize| !i.is_multiple_of(8);
    let mut g = c.benchmark_group("cell_grid");
    g.throughput(Throughput::Elements(pts.len() as u64));
    let mut grid = CellGrid::new(Vec3::zeros(), Vec3::repeat(20.0), radius);
    g.bench_function("build_8000", |b| {
        b.iter(|| grid.build(black_box(&pts), fluid))
    });
    grid.build(&pts, fluid);
    // Every particle's candidates in the 27 cells, kept if within the radius (the search the
    // continuity pass does before any kernel maths).
    g.bench_function("query_8000", |b| {
        b.iter(|| {
            let r2 = radius * radius;
            let mut found = 0usize;
            for p in &pts {
                for list in [&grid.fluid, &grid.solid] {
                    grid.for_each_range(list, grid.coords(p), |lo, hi| {
                        for &q in &list.order[lo..hi] {
                            found += usize::from((pts[q as usize] - p).norm_squared() < r2);
                        }
                    });
                }
            }
            found
        })
    });
    g.finish();
}

/// A small 3D dam break: a 0.1 × 0.1 × 0.2 m column (dp = 1 cm, 2,000 fluid particles) in a
/// 0.4 × 0.1 × 0.3 m tank with its walls, the paper's model, h = 1.3 dp.
fn dam_break() -> (SolverConfig, runup_state::Generated) {
    let cfg = SolverConfig::default();
    let pc = ParticlesConfig {
        fluid_spacing: 0.01,
        boundary_spacing: None,
        rho0: 1000.0,
        repulsion_radius: None,
        headroom: None,
        wall_layers: None,
        setup: Setup::Tank,
        sea_level: 0.0,
        tank: Some(TankConfig {
            size: [0.4, 0.1, 0.3],
            fluid: vec![FluidBox {
                min: [0.0, 0.0, 0.0],
                max: [0.1, 0.1, 0.2],
            }],
            floor: vec![],
            floor_sampling: Default::default(),
        }),
        walls: WallsConfig::default(),
        dimensions: 3,
        ocean_seed: None,
        solids: vec![],
        transect: None,
    };
    let depth = 0.2;
    let c = sound_speed(&cfg, depth, 0.0);
    let hydro = |d: f64| hydrostatic_density(&cfg, pc.rho0, c, d);
    let support = 2.0 * cfg.smoothing_length(pc.fluid_spacing);
    let gen = runup_particles::generate(&pc, None, None, &hydro, support)
        .expect("the bench's dam break is a valid tank");
    (cfg, gen)
}

fn step(c: &mut Criterion) {
    let (cfg, gen) = dam_break();
    let fluid = gen.particles.count(runup_state::Kind::Fluid);
    let mut g = c.benchmark_group("solver");
    g.throughput(Throughput::Elements(10 * fluid as u64))
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    // Throughput in fluid particle-steps. From a fresh solver each batch of 10 steps, so the state measured stays near release.
    g.bench_function("dam_break_2000_10_steps", |b| {
        b.iter_batched_ref(
            || Solver::new(&cfg, gen.clone()),
            |s| {
                for _ in 0..10 {
                    s.step(f64::INFINITY);
                }
            },
            BatchSize::PerIteration,
        )
    });
    g.finish();
}

criterion_group!(benches, kernel, eos, grid, step);
criterion_main!(benches);
