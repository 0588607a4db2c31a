//! Building the [`Motion`] of a scene's `[wavemaker]` section: the law's parameters from its
//! keys and where the paddle stands, the series and record files read.

use super::series::read_series;
use super::validation::validate;
use super::{MotionKind, Paddle, WavemakerError};
use crate::record::read_elevation;
use crate::WavemakerConfig;
use runup_state::{Flap, Law, Motion, Solitary, Vec3};
use std::f64::consts::PI;
use std::path::Path;

/// Builds the motion of a validated `[wavemaker]` section at `paddle`. `gravity` [m/s²]
/// sets the solitary wave's celerity. Reads the series file for `motion = "series"`.
pub fn build_motion(
    cfg: &WavemakerConfig,
    paddle: &Paddle,
    gravity: f64,
) -> Result<Motion, WavemakerError> {
    validate(cfg).map_err(WavemakerError::Parameter)?;
    let law = match cfg.motion {
        MotionKind::Sinusoidal => Law::Sinusoidal {
            v_max: cfg.v_max.unwrap_or(0.0),
            omega: 0.5 * PI * cfg.f.unwrap_or(1.0),
        },
        MotionKind::Series => {
            let path = cfg.series.as_deref().unwrap_or(Path::new(""));
            Law::Series(read_series(path)?)
        }
        MotionKind::Solitary => {
            let depth = depth_and_gravity(cfg, paddle, gravity)?;
            let h = cfg.height.unwrap_or(0.0);
            if h > 0.78 * depth {
                return Err(WavemakerError::Parameter(format!(
                    "wavemaker.height = {h}: a solitary wave higher than 0.78 × depth \
                     ({:.4} m) breaks; lower the height",
                    0.78 * depth
                )));
            }
            Law::Solitary(Solitary::new(h, depth, gravity))
        }
        MotionKind::Elevation => {
            let depth = depth_and_gravity(cfg, paddle, gravity)?;
            let path = cfg.series.as_deref().unwrap_or(Path::new(""));
            let transfer = cfg.transfer.unwrap_or_default();
            Law::Elevation(read_elevation(path, transfer, depth, gravity)?)
        }
        MotionKind::Flap => {
            let hinge_depth = cfg.hinge_depth.unwrap_or(paddle.depth);
            let amplitude = cfg.amplitude.unwrap_or(0.0);
            let period = cfg.period.unwrap_or(1.0);
            Law::Flap(Flap {
                hinge: paddle.origin - Vec3::new(0.0, 0.0, hinge_depth),
                axis: Vec3::z().cross(&paddle.normal),
                amplitude,
                omega: 2.0 * PI / period,
                arm: cfg.top + hinge_depth,
            })
        }
    };
    Ok(Motion {
        law,
        stop_time: cfg.stop_time(),
    })
}

/// The still-water depth at the paddle (`wavemaker.depth`, else where it stands), checked
/// positive, and gravity checked positive: what the solitary and elevation laws need.
fn depth_and_gravity(
    cfg: &WavemakerConfig,
    paddle: &Paddle,
    gravity: f64,
) -> Result<f64, WavemakerError> {
    let depth = cfg.depth.unwrap_or(paddle.depth);
    if !(depth.is_finite() && depth > 0.0) {
        return Err(WavemakerError::Parameter(format!(
            "wavemaker.depth = {depth}: the still-water depth at the paddle must be positive; \
             give `wavemaker.depth` or move the paddle into the water"
        )));
    }
    if !(gravity.is_finite() && gravity > 0.0) {
        return Err(WavemakerError::Parameter(format!(
            "wavemaker.motion = \"{}\" needs gravity > 0 (solver.gravity = {gravity})",
            cfg.motion.name()
        )));
    }
    Ok(depth)
}
