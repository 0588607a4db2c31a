//! Constants derived from a scene (h, V, c_s, D, μ) and the effects in force, as `runup check` prints them.

use crate::config::SolverConfig;
use crate::effects::EffectName;
use crate::effects::{BoundaryModel, DiffusionModel, PairPrecision};
use runup_sph::Tait;
use runup_state::Generated;

/// Constants derived from the scene that the run reports (what `runup check` prints).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derived {
    /// Smoothing length h \[m\].
    pub h: f64,
    /// Characteristic velocity V [m/s].
    pub velocity: f64,
    /// Speed of sound c_s [m/s].
    pub sound_speed: f64,
    /// Boundary repulsion strength D [m²/s²].
    pub strength: f64,
    /// Boundary repulsion radius r0 \[m\].
    pub r0: f64,
    /// Dynamic viscosity μ in force [Pa·s].
    pub mu: f64,
}

/// Characteristic velocity V of eq. (6): the scene's value, or the larger of the wave-maker's
/// peak speed (the piston's v_max for eq. 7) and the free-fall speed sqrt(2 g H) of the water
/// depth H.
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
    let h = cfg.smoothing_length(gen.fluid_spacing);
    let v_piston = gen
        .wavemaker
        .as_ref()
        .map_or(0.0, |w| w.motion.peak_speed());
    let velocity = characteristic_velocity(cfg, gen.water_depth, v_piston);
    let sound_speed = cfg.sound_speed_factor * velocity;
    Derived {
        h,
        velocity,
        sound_speed,
        strength: cfg.boundary.strength.unwrap_or(velocity * velocity),
        r0: gen.repulsion_radius,
        mu: cfg.viscosity.alpha.map_or(cfg.viscosity.mu, |a| {
            // ν = α h c_s / (2(d+2)) (Monaghan 2005): /10 in 3D, /8 in 2D.
            let d = f64::from(gen.dimensions);
            gen.rho0 * a * h * sound_speed / (2.0 * (d + 2.0))
        }),
    }
}

/// The effects in force for a scene, in words (what `runup check` prints).
pub fn effects_in_force(cfg: &SolverConfig, dimensions: u8, has_wavemaker: bool) -> Vec<String> {
    let mut v = vec![
        format!("{dimensions}D"),
        format!("kernel {}", cfg.kernel.name()),
        format!("viscosity {}", cfg.viscosity.model.name()),
        format!("boundary {}", cfg.boundary.model.name()),
        format!("integrator {}", cfg.integrator.name()),
    ];
    let dd = &cfg.density_diffusion;
    if dd.model != DiffusionModel::None {
        v.push(format!(
            "density diffusion {} (δ = {})",
            dd.model.name(),
            dd.delta.unwrap_or(0.1)
        ));
    }
    if let Some(x) = &cfg.xsph {
        v.push(format!("xsph (ε = {})", x.epsilon));
    }
    if let Some(sh) = &cfg.shifting {
        v.push(format!(
            "shifting {} (A = {})",
            sh.form.name(),
            sh.coefficient()
        ));
    }
    if let Some(t) = &cfg.tensile_control {
        v.push(format!(
            "tensile control (∇·r ≥ {})",
            t.threshold(dimensions)
        ));
    }
    if cfg.pair_precision == PairPrecision::F32 {
        v.push("pair arithmetic in f32".into());
    } else if let Some(why) = [
        ("XSPH has no f32 form", cfg.xsph.is_some()),
        ("shifting has no f32 form", cfg.shifting.is_some()),
        (
            "the tensile control has no f32 form",
            cfg.tensile_control.is_some(),
        ),
        (
            "the f32 passes blow up against repulsive-only walls under a violent paddle",
            cfg.boundary.model == BoundaryModel::Repulsive,
        ),
    ]
    .into_iter()
    .find_map(|(why, on)| on.then_some(why))
    {
        // The default preset's fallback (Preset::f64_fallback), or the scene's own f64.
        v.push(format!(
            "pair arithmetic in f64 ({why}: the f32 passes are 1.1-2.1x faster in half the \
             memory, docs/performance.md)"
        ));
    }
    if let Some(st) = &cfg.settle {
        v.push(format!(
            "settling before t = 0 ({} s, κ = {:.4} 1/s)",
            st.time,
            st.rate()
        ));
    }
    if has_wavemaker {
        v.push("wave-maker".into());
    }
    v
}

/// The copy of the pair passes a solver of `cfg` runs on this CPU (`solver.simd`), in words,
/// as `runup check` prints it; or why the setting is refused here (`"avx512"` on a CPU
/// without AVX-512).
pub fn pair_copy(cfg: &SolverConfig) -> Result<&'static str, String> {
    Ok(crate::cpu::Isa::resolve(cfg.simd)?.name(cfg.pair_precision))
}

/// Density at a depth below the free surface for which the Tait pressure is hydrostatic.
pub fn hydrostatic_density(cfg: &SolverConfig, rho0: f64, sound_speed: f64, depth: f64) -> f64 {
    let eos = Tait::new(rho0, cfg.gamma, sound_speed);
    eos.density(rho0 * cfg.gravity * depth.max(0.0))
}
