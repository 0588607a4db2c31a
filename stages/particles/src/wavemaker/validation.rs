//! Checks of a `[wavemaker]` section's motion keys: each motion's keys present and in range,
//! none of another motion's given.

use super::MotionKind;
use crate::WavemakerConfig;
use std::f64::consts::PI;

/// The keys each motion uses; any other motion key given is an error.
const KEYS: [(&str, &[MotionKind]); 9] = [
    ("v_max", &[MotionKind::Sinusoidal]),
    ("f", &[MotionKind::Sinusoidal]),
    ("series", &[MotionKind::Series, MotionKind::Elevation]),
    ("transfer", &[MotionKind::Elevation]),
    ("height", &[MotionKind::Solitary]),
    ("depth", &[MotionKind::Solitary, MotionKind::Elevation]),
    ("hinge_depth", &[MotionKind::Flap]),
    ("amplitude", &[MotionKind::Flap]),
    ("period", &[MotionKind::Flap]),
];

fn positive(key: &str, v: Option<f64>, motion: MotionKind, what: &str) -> Result<f64, String> {
    match v {
        None => Err(format!(
            "wavemaker.{key}: required for motion = \"{}\" ({what})",
            motion.name()
        )),
        Some(v) if v.is_finite() && v > 0.0 => Ok(v),
        Some(v) => Err(format!(
            "wavemaker.{key} = {v}: must be a positive, finite number ({what})"
        )),
    }
}

/// Checks the motion keys of a `[wavemaker]` section: the ones the motion needs are present
/// and in range, and no key of another motion is given. Messages name the key.
pub(crate) fn validate(w: &WavemakerConfig) -> Result<(), String> {
    let given = [
        w.v_max.is_some(),
        w.f.is_some(),
        w.series.is_some(),
        w.transfer.is_some(),
        w.height.is_some(),
        w.depth.is_some(),
        w.hinge_depth.is_some(),
        w.amplitude.is_some(),
        w.period.is_some(),
    ];
    for ((key, motions), given) in KEYS.iter().zip(given) {
        if given && !motions.contains(&w.motion) {
            let names: Vec<String> = motions
                .iter()
                .map(|m| format!("\"{}\"", m.name()))
                .collect();
            return Err(format!(
                "wavemaker.{key} applies to motion = {} only, but wavemaker.motion = \"{}\"; \
                 remove the key or change the motion",
                names.join(" or "),
                w.motion.name()
            ));
        }
    }
    if let Some(s) = w.stop_time {
        if !(s.is_finite() && s >= 0.0) {
            return Err(format!("wavemaker.stop_time = {s}: must be ≥ 0"));
        }
    }
    let m = w.motion;
    match m {
        MotionKind::Sinusoidal => {
            match w.v_max {
                None => {
                    return Err(
                        "wavemaker.v_max: required for motion = \"sinusoidal\" (peak piston \
                         speed of eq. 7 [m/s]; paper 180)"
                            .into(),
                    )
                }
                Some(v) if !(v.is_finite() && v >= 0.0) => {
                    return Err(format!("wavemaker.v_max = {v}: must be ≥ 0"))
                }
                _ => {}
            }
            positive("f", w.f, m, "frequency parameter of eq. 7; paper 0.2")?;
        }
        MotionKind::Series => {
            if w.series.is_none() {
                return Err(
                    "wavemaker.series: required for motion = \"series\" (path of a \
                            file of time [s], displacement [m] rows)"
                        .into(),
                );
            }
        }
        MotionKind::Elevation => {
            if w.series.is_none() {
                return Err(
                    "wavemaker.series: required for motion = \"elevation\" (path of a file of \
                     time [s], elevation [m] rows: η above the still water at the paddle)"
                        .into(),
                );
            }
            if let Some(d) = w.depth {
                positive("depth", Some(d), m, "still-water depth at the paddle [m]")?;
            }
        }
        MotionKind::Solitary => {
            positive("height", w.height, m, "solitary wave height H [m]")?;
            if let Some(d) = w.depth {
                positive("depth", Some(d), m, "still-water depth at the paddle [m]")?;
            }
        }
        MotionKind::Flap => {
            let a = positive("amplitude", w.amplitude, m, "flap angle amplitude [rad]")?;
            if a >= 0.5 * PI {
                return Err(format!(
                    "wavemaker.amplitude = {a}: the flap's angle amplitude must be below π/2 rad"
                ));
            }
            positive("period", w.period, m, "flap period [s]")?;
            if let Some(h) = w.hinge_depth {
                if !(h.is_finite() && h >= 0.0) {
                    return Err(format!(
                        "wavemaker.hinge_depth = {h}: must be ≥ 0 (depth of the hinge below \
                         the still water [m])"
                    ));
                }
            }
        }
    }
    Ok(())
}
