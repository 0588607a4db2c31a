use runup_particles::*;
use runup_solver::*;
use runup_state::Kind;

#[test]
#[ignore]
fn explore_still_water() {
    let mut cfg = SolverConfig::default();
    cfg.viscosity.mu = std::env::var("MU").map(|v| v.parse().unwrap()).unwrap_or(1e-3);
    let pc = ParticlesConfig {
        fluid_spacing: 0.025,
        boundary_spacing: None,
        rho0: 1000.0,
        repulsion_radius: None,
        headroom: None,
        setup: Setup::Tank,
        sea_level: 0.0,
        tank: Some(TankConfig { size: [0.6, 0.3, 0.6], fluid: vec![FluidBox { min: [0.0; 3], max: [0.6, 0.3, 0.4] }] }),
        walls: WallsConfig::default(),
    };
    let c = 10.0 * (2.0 * 9.81 * 0.4f64).sqrt();
    let hyd = |d: f64| hydrostatic_density(&cfg, 1000.0, c, d);
    let gen = generate(&pc, None, None, &hyd, 2.6 * 0.025).unwrap();
    println!("fluid {} total {}", gen.particles.count(Kind::Fluid), gen.particles.len());
    let mut s = Solver::new(&cfg, gen);
    println!("{:?} nb {}", s.derived(), s.neighbours_mean());
    let t0 = std::time::Instant::now();
    for k in 0..3001 {
        s.step(1e9);
        if k % 500 == 0 {
            let p = s.particles();
            let vmax = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).map(|i| p.vel[i].norm()).fold(0.0, f64::max);
            let imax = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).max_by(|&a, &b| p.vel[a].norm().partial_cmp(&p.vel[b].norm()).unwrap()).unwrap();
            let ke: f64 = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).map(|i| 0.5 * p.mass[i] * p.vel[i].norm_squared()).sum();
            println!("  at {:?} ke {ke:.4e} rho {:.2}", p.pos[imax].as_slice(), p.rho[imax]);
            let zmin = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).map(|i| p.pos[i].z).fold(9.0, f64::min);
            println!("step {k} t {:.4} dt {:.2e} {:?} vmax {vmax:.4} zmin {zmin:.4} lost {}", s.state().time, s.state().dt, s.state().dt_limit, s.state().lost);
        }
    }
    println!("wall {:?}", t0.elapsed());
}

#[test]
#[ignore]
fn explore_zero_g_energy() {
    let mut cfg = SolverConfig::default();
    cfg.gravity = 0.0;
    cfg.characteristic_velocity = Some(1.0);
    cfg.viscosity.mu = std::env::var("MU").map(|v| v.parse().unwrap()).unwrap_or(1e-3);
    let dp = 0.05;
    let mut p = runup_state::Particles::default();
    for i in 0..16 { for j in 0..16 { for k in 0..16 {
        let x = runup_state::Vec3::new(i as f64, j as f64, k as f64) * dp;
        let v = runup_state::Vec3::new((x.y * 7.0).sin(), (x.z * 5.0).cos(), (x.x * 3.0).sin()) * 0.1;
        p.push(Kind::Fluid, x, v, 1000.0, 1000.0 * dp * dp * dp);
    }}}
    let gen = Generated { particles: p, domain: Domain { min: runup_state::Vec3::repeat(-5.0), max: runup_state::Vec3::repeat(5.0) },
        fluid_spacing: dp, boundary_spacing: dp, repulsion_radius: dp, rho0: 1000.0, water_depth: 1.0, wavemaker: None };
    let mut s = Solver::new(&cfg, gen);
    let c2 = s.derived().sound_speed.powi(2);
    for k in 0..3001 {
        if k % 300 == 0 {
            let p = s.particles();
            let ke: f64 = (0..p.len()).map(|i| 0.5 * p.mass[i] * p.vel[i].norm_squared()).sum();
            // Tait internal energy per unit mass: ∫ P/ρ² dρ from ρ0.
            let eos = Tait::new(1000.0, 7.0, c2.sqrt());
            let ie: f64 = (0..p.len()).map(|i| { let r = p.rho[i]; let n = 200; let dr = (r - 1000.0) / n as f64;
                (0..n).map(|m| { let rr = 1000.0 + (m as f64 + 0.5) * dr; eos.pressure(rr) / (rr * rr) * dr }).sum::<f64>() * p.mass[i] }).sum();
            println!("step {k} t {:.4} ke {ke:.6e} ie {ie:.6e} tot {:.6e}", s.state().time, ke + ie);
        }
        s.step(1e9);
    }
}
