//! Scenes the solver refuses or warns about before running (issue #7): a sound speed too low
//! for the scene's velocities, or a time step that would need more than 10⁹ steps. (h below
//! the spacing is refused by [`SolverConfig::validate`]: `solver.h_over_dp` ≥ 1.)

use crate::config::SolverConfig;
use crate::derived::derive;
use crate::effects::ViscosityModel;
use runup_state::Generated;

/// Mach number V/c_s above which `runup check` and `runup run` warn: the density varies by
/// more than ~1% (Δρ/ρ0 ≈ M²), the paper's c_s = 10 V.
pub const MACH_WARN: f64 = 0.1;
/// Mach number above which the scene is refused: Δρ/ρ0 ≈ M² ≈ 10% in steady flow and the
/// water-hammer Δρ/ρ0 ≈ M ≈ 30% at an impact, beyond `solver.density_range`'s default.
pub const MACH_ERROR: f64 = 0.3;
/// Most steps a scene may need.
pub const MAX_STEPS: f64 = 1e9;

/// What [`check_limits`] measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// The scene's velocity scale [m/s]: the wave-maker's peak speed or the free-fall speed
    /// sqrt(2 g H) of the water depth, whichever is larger (what eq. 6's V defaults to).
    pub scene_velocity: f64,
    /// Speed of sound in force [m/s].
    pub sound_speed: f64,
    /// scene_velocity / sound_speed.
    pub mach: f64,
    /// Upper bound on every time step \[s\]: the acoustic CFL step at rest, the viscous step and
    /// `solver.max_dt` (the force condition can only make steps shorter).
    pub dt_max: f64,
    /// Fewest steps `end_time` (and the settling run) can take: (end_time + settle) / dt_max.
    pub steps_min: f64,
}

/// Measures the scene against the limits above: `Ok` with the measurements and the warnings
/// (Mach above [`MACH_WARN`]), or `Err` naming the key, what is wrong and how to fix it.
pub fn check_limits(
    cfg: &SolverConfig,
    gen: &Generated,
    end_time: f64,
) -> Result<(Limits, Vec<String>), String> {
    let d = derive(cfg, gen);
    let v_piston = gen
        .wavemaker
        .as_ref()
        .map_or(0.0, |w| w.motion.peak_speed());
    let v_fall = (2.0 * cfg.gravity * gen.water_depth).sqrt();
    let scene_velocity = v_piston.max(v_fall);
    let mach = scene_velocity / d.sound_speed;
    let nu = match cfg.viscosity.model {
        ViscosityModel::Artificial => {
            cfg.viscosity.alpha.unwrap_or(0.0) * d.h * d.sound_speed
                / (2.0 * (f64::from(gen.dimensions) + 2.0))
        }
        _ => d.mu / gen.rho0,
    };
    let settle = cfg.settle.as_ref().map_or(0.0, |s| s.time);
    let mut dt_max = cfg.cfl * d.h / d.sound_speed;
    if nu > 0.0 {
        dt_max = dt_max.min(cfg.viscous_factor * d.h * d.h / nu);
    }
    if let Some(cap) = cfg.max_dt {
        dt_max = dt_max.min(cap);
    }
    let limits = Limits {
        scene_velocity,
        sound_speed: d.sound_speed,
        mach,
        dt_max,
        steps_min: (end_time + settle) / dt_max,
    };
    let what = if v_piston >= v_fall {
        format!("the wave-maker's peak speed {v_piston:.4} m/s")
    } else {
        format!(
            "the free-fall speed sqrt(2 g H) = {v_fall:.4} m/s of the water depth H = {:.4} m",
            gen.water_depth
        )
    };
    let fix = format!(
        "raise solver.sound_speed_factor (now {}) or solver.characteristic_velocity (now {}) so \
         that c_s ≥ 10 × {scene_velocity:.4} m/s",
        cfg.sound_speed_factor,
        cfg.characteristic_velocity
            .map_or("the default".to_string(), |v| format!("{v} m/s"))
    );
    if mach > MACH_ERROR {
        return Err(format!(
            "the speed of sound c_s = {:.4} m/s is too low for {what}: Mach {mach:.3} > \
             {MACH_ERROR} (the water would compress by ~{:.0}% and more at impacts); {fix}",
            d.sound_speed,
            100.0 * mach * mach
        ));
    }
    if limits.steps_min > MAX_STEPS {
        return Err(format!(
            "run.end_time = {end_time} s{} needs at least {:.3e} steps (> {MAX_STEPS:e}): no step \
             can be longer than {dt_max:.3e} s (solver.cfl · h / c_s = {:.3e} s, the viscous \
             condition solver.viscous_factor · h²/ν = {:.3e} s{}); raise \
             particles.fluid_spacing, shorten run.end_time or lower the viscosity \
             (solver.viscosity.alpha or mu)",
            if settle > 0.0 {
                format!(" (and solver.settle.time = {settle} s before it)")
            } else {
                String::new()
            },
            limits.steps_min,
            cfg.cfl * d.h / d.sound_speed,
            if nu > 0.0 {
                cfg.viscous_factor * d.h * d.h / nu
            } else {
                f64::INFINITY
            },
            cfg.max_dt
                .map_or(String::new(), |c| format!(", solver.max_dt = {c} s"))
        ));
    }
    let mut warnings = Vec::new();
    if mach > MACH_WARN {
        warnings.push(format!(
            "the speed of sound c_s = {:.4} m/s is low for {what}: Mach {mach:.3} > \
             {MACH_WARN} (density varies by more than ~1%; refused above {MACH_ERROR}); {fix}",
            d.sound_speed
        ));
    }
    Ok((limits, warnings))
}
