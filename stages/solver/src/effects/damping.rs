//! Damping zones (`[[solver.damping]]`): regions where fluid velocities are relaxed towards
//! zero, to absorb waves at the far end of a flume or the open side of a coast.
//!
//! After each step, every fluid particle's velocity is divided by 1 + dt·Σ κ_j s_j(x)², summed
//! over the zones j in scene order, where κ_j is the zone's `strength` [1/s] and s_j ∈ [0, 1]
//! is the particle's fractional depth into the zone: 0 at its inner edge, 1 at its outer edge,
//! growing linearly between, so the factor κ s² rises smoothly (with zero slope) from the inner
//! edge and a wave meets no abrupt change. Outside the zone s = 0. The implicit form
//! v ← v/(1 + dt κ s²) is the backward-Euler step of dv/dt = −κ s² v: it never reverses a
//! velocity, whatever dt. This follows the damping zones of DualSPHysics (Altomare et al.
//! 2017, Coastal Eng. 127; `JSphDamping`), which use the explicit factor 1 − dt κ s² with the
//! same quadratic ramp.

use rayon::prelude::*;
use runup_state::Vec3;
use serde::{Deserialize, Serialize};

/// One `[[solver.damping]]` entry as written in the scene: either a box (`min`, `max`,
/// `direction`) or a strip beside a horizontal line (`start`, `end`, `width`), and a
/// `strength`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DampingConfig {
    /// Box: lower corner, local [x, y, z] \[m\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<[f64; 3]>,
    /// Box: upper corner, local [x, y, z] \[m\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<[f64; 3]>,
    /// Box: the direction in which damping grows, `"+x"`, `"-x"`, `"+y"`, `"-y"`, `"+z"` or
    /// `"-z"`: the inner edge is the box face opposite it, the outer edge the face it points to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<String>,
    /// Strip: first end of its inner edge, local [x, y] \[m\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<[f64; 2]>,
    /// Strip: second end of its inner edge, local [x, y] \[m\]. The zone lies on the left of
    /// start → end (the side a wave-maker on that line would push to), at every height.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end: Option<[f64; 2]>,
    /// Strip: its width from the inner to the outer edge \[m\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// κ [1/s]: the relaxation rate at the outer edge (DualSPHysics' `redumax`, ~10 in its
    /// examples): a velocity held for a time T at depth s into the zone decays by exp(−κ s² T).
    pub strength: f64,
}

/// A validated damping zone: the region, its ramp and its strength. Deserialized from (and
/// serialized as) a [`DampingConfig`]; construct one with [`DampingZone::new`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "DampingConfig", into = "DampingConfig")]
pub struct DampingZone {
    config: DampingConfig,
    shape: Shape,
    strength: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    /// Axis-aligned box; the ramp runs along `axis`, increasing with the coordinate if
    /// `sign` > 0.
    Box {
        min: Vec3,
        max: Vec3,
        axis: usize,
        sign: f64,
    },
    /// Strip on the left of a horizontal line: `origin` + a·`along` (0 ≤ a ≤ `length`) +
    /// d·`normal` (0 ≤ d ≤ `width`), any z.
    Strip {
        origin: Vec3,
        along: Vec3,
        normal: Vec3,
        length: f64,
        width: f64,
    },
}

impl TryFrom<DampingConfig> for DampingZone {
    type Error = String;
    fn try_from(c: DampingConfig) -> Result<Self, String> {
        DampingZone::new(c)
    }
}

impl From<DampingZone> for DampingConfig {
    fn from(z: DampingZone) -> Self {
        z.config
    }
}

fn finite(key: &str, v: &[f64]) -> Result<(), String> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(format!("damping zone: `{key}` must be finite"))
    }
}

impl DampingZone {
    /// Validates a zone; the message names the key, what is wrong and how to fix it.
    pub fn new(c: DampingConfig) -> Result<Self, String> {
        if !(c.strength.is_finite() && c.strength >= 0.0) {
            return Err(format!(
                "damping zone: strength = {}: must be ≥ 0 (relaxation rate κ [1/s], typically \
                 1–20)",
                c.strength
            ));
        }
        let boxed = [c.min.is_some(), c.max.is_some(), c.direction.is_some()];
        let strip = [c.start.is_some(), c.end.is_some(), c.width.is_some()];
        let shape = match (boxed, strip) {
            ([true, true, true], [false, false, false]) => {
                let (min, max) = (c.min.unwrap_or_default(), c.max.unwrap_or_default());
                finite("min", &min)?;
                finite("max", &max)?;
                for k in 0..3 {
                    if min[k] >= max[k] {
                        return Err(format!(
                            "damping zone: min[{k}] = {} must be below max[{k}] = {}",
                            min[k], max[k]
                        ));
                    }
                }
                let dir = c.direction.as_deref().unwrap_or("");
                let (sign, axis) = match dir.as_bytes() {
                    [s @ (b'+' | b'-'), a @ (b'x' | b'y' | b'z')] => {
                        (if *s == b'+' { 1.0 } else { -1.0 }, usize::from(a - b'x'))
                    }
                    _ => {
                        return Err(format!(
                            "damping zone: direction = {dir:?}: expected one of \"+x\", \"-x\", \
                             \"+y\", \"-y\", \"+z\", \"-z\" (the way damping grows)"
                        ))
                    }
                };
                Shape::Box {
                    min: Vec3::from(min),
                    max: Vec3::from(max),
                    axis,
                    sign,
                }
            }
            ([false, false, false], [true, true, true]) => {
                let (a, b) = (c.start.unwrap_or_default(), c.end.unwrap_or_default());
                let width = c.width.unwrap_or_default();
                finite("start", &a)?;
                finite("end", &b)?;
                if !(width.is_finite() && width > 0.0) {
                    return Err(format!(
                        "damping zone: width = {width}: must be positive [m]"
                    ));
                }
                let d = Vec3::new(b[0] - a[0], b[1] - a[1], 0.0);
                let length = d.norm();
                if length <= 0.0 {
                    return Err("damping zone: start and end must differ (they define the \
                                zone's inner edge)"
                        .into());
                }
                let along = d / length;
                Shape::Strip {
                    origin: Vec3::new(a[0], a[1], 0.0),
                    along,
                    normal: Vec3::new(-along.y, along.x, 0.0),
                    length,
                    width,
                }
            }
            _ => {
                return Err(
                    "damping zone: give either a box (`min`, `max`, `direction`) or a strip \
                     (`start`, `end`, `width`), all three keys of one and none of the other"
                        .into(),
                )
            }
        };
        Ok(DampingZone {
            strength: c.strength,
            config: c,
            shape,
        })
    }

    /// The scene entry this zone was built from.
    pub fn config(&self) -> &DampingConfig {
        &self.config
    }

    /// Fractional depth s ∈ [0, 1] of `x` into the zone (0 outside it and at its inner edge).
    pub fn ramp(&self, x: &Vec3) -> f64 {
        match self.shape {
            Shape::Box {
                min,
                max,
                axis,
                sign,
            } => {
                if (0..3).any(|k| x[k] < min[k] || x[k] > max[k]) {
                    return 0.0;
                }
                let width = max[axis] - min[axis];
                let d = if sign > 0.0 {
                    x[axis] - min[axis]
                } else {
                    max[axis] - x[axis]
                };
                d / width
            }
            Shape::Strip {
                origin,
                along,
                normal,
                length,
                width,
            } => {
                let r = Vec3::new(x.x - origin.x, x.y - origin.y, 0.0);
                let (a, d) = (r.dot(&along), r.dot(&normal));
                if (0.0..=length).contains(&a) && (0.0..=width).contains(&d) {
                    d / width
                } else {
                    0.0
                }
            }
        }
    }

    /// The relaxation rate κ s(x)² at `x` [1/s].
    pub fn rate(&self, x: &Vec3) -> f64 {
        let s = self.ramp(x);
        self.strength * s * s
    }
}

/// Relaxes the velocities of the particles `i` with `is_fluid(i)` inside the zones after a
/// step of `dt`: v ← v/(1 + dt·Σ κ s(x)²), the zones summed in order. Each particle is
/// independent, so the result does not depend on the thread count. No zones: no work.
pub fn apply(
    zones: &[DampingZone],
    pos: &[Vec3],
    vel: &mut [Vec3],
    is_fluid: impl Fn(usize) -> bool + Sync,
    dt: f64,
) {
    if zones.is_empty() || dt <= 0.0 {
        return;
    }
    vel.par_iter_mut()
        .with_min_len(1024)
        .enumerate()
        .for_each(|(i, v)| {
            if !is_fluid(i) {
                return;
            }
            let rate: f64 = zones.iter().map(|z| z.rate(&pos[i])).sum();
            if rate > 0.0 {
                *v /= 1.0 + dt * rate;
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxed(dir: &str) -> DampingConfig {
        DampingConfig {
            min: Some([1.0, 0.0, -1.0]),
            max: Some([3.0, 1.0, 1.0]),
            direction: Some(dir.into()),
            start: None,
            end: None,
            width: None,
            strength: 10.0,
        }
    }

    #[test]
    fn box_ramp_and_factor() {
        let z = DampingZone::new(boxed("+x")).unwrap();
        let p = |x: f64| Vec3::new(x, 0.5, 0.0);
        assert_eq!(z.ramp(&p(0.999)), 0.0);
        assert_eq!(z.ramp(&p(1.0)), 0.0);
        assert_eq!(z.ramp(&p(1.5)), 0.25);
        assert_eq!(z.ramp(&p(3.0)), 1.0);
        assert_eq!(z.ramp(&p(3.001)), 0.0);
        assert_eq!(z.ramp(&Vec3::new(2.0, 1.5, 0.0)), 0.0, "outside laterally");
        assert_eq!(z.rate(&p(2.0)), 10.0 * 0.25);
        let z = DampingZone::new(boxed("-x")).unwrap();
        assert_eq!(z.ramp(&p(1.5)), 0.75);
        let z = DampingZone::new(boxed("+z")).unwrap();
        assert_eq!(z.ramp(&Vec3::new(2.0, 0.5, 0.5)), 0.75);
        // One step: exactly v/(1 + dt κ s²); boundary particles and outsiders untouched.
        let zones = [DampingZone::new(boxed("+x")).unwrap()];
        let pos = [p(2.0), p(2.0), p(0.5), p(3.0)];
        let v0 = Vec3::new(1.0, -2.0, 0.5);
        let mut vel = [v0; 4];
        apply(&zones, &pos, &mut vel, |i| i != 1, 0.01);
        assert_eq!(vel[0], v0 / (1.0 + 0.01 * 10.0 * 0.25));
        assert_eq!(vel[1], v0);
        assert_eq!(vel[2], v0);
        assert_eq!(vel[3], v0 / (1.0 + 0.01 * 10.0));
    }

    #[test]
    fn strip_beside_a_line() {
        // Inner edge from (5, 1) to (5, 0): heading south, so the zone lies to the east.
        let z = DampingZone::new(DampingConfig {
            min: None,
            max: None,
            direction: None,
            start: Some([5.0, 1.0]),
            end: Some([5.0, 0.0]),
            width: Some(2.0),
            strength: 4.0,
        })
        .unwrap();
        assert_eq!(z.ramp(&Vec3::new(6.0, 0.5, 123.0)), 0.5);
        assert_eq!(z.ramp(&Vec3::new(7.0, 0.0, -9.0)), 1.0);
        assert_eq!(z.ramp(&Vec3::new(4.9, 0.5, 0.0)), 0.0, "west of the line");
        assert_eq!(
            z.ramp(&Vec3::new(7.1, 0.5, 0.0)),
            0.0,
            "beyond the outer edge"
        );
        assert_eq!(z.ramp(&Vec3::new(6.0, 1.1, 0.0)), 0.0, "past an end");
        assert!((z.rate(&Vec3::new(6.5, 0.2, 0.0)) - 4.0 * 0.5625).abs() < 1e-15);
    }

    /// Repeated steps follow the backward-Euler solution (1 + dt κ s²)^(−n) to round-off, and
    /// so exp(−κ s² t) within its first-order error t·dt·(κ s²)²/2; many threads give the same
    /// bits as one.
    #[test]
    fn decay_and_determinism() {
        let zones = [DampingZone::new(boxed("+x")).unwrap()];
        let (n, steps, dt) = (2000usize, 2000i32, 5e-4);
        let pos: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(1.0 + 2.0 * i as f64 / n as f64, 0.5, 0.0))
            .collect();
        let mut vel = vec![Vec3::new(1.0, 0.0, 0.0); n];
        for _ in 0..steps {
            apply(&zones, &pos, &mut vel, |_| true, dt);
        }
        let t = steps as f64 * dt;
        for i in (0..n).step_by(97) {
            let s: f64 = (pos[i].x - 1.0) / 2.0;
            let lambda = 10.0 * s * s;
            let euler = (1.0 + dt * lambda).powi(steps).recip();
            assert!((vel[i].x - euler).abs() < 1e-12 * euler + 1e-300, "i={i}");
            let exact = (-lambda * t).exp();
            let bound = 0.5 * t * dt * lambda * lambda * 1.05 + 1e-12;
            assert!((vel[i].x - exact).abs() <= bound * exact, "i={i}");
            assert!(vel[i].y == 0.0 && vel[i].x > 0.0);
        }
        let serial = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let mut a = vec![Vec3::new(0.3, 0.1, -0.2); n];
        let mut b = a.clone();
        apply(&zones, &pos, &mut a, |i| i % 3 != 0, 0.01);
        serial.install(|| apply(&zones, &pos, &mut b, |i| i % 3 != 0, 0.01));
        assert_eq!(a, b);
    }

    #[test]
    fn bad_zones_are_refused() {
        let e = |c: DampingConfig| DampingZone::new(c).unwrap_err();
        assert!(e(boxed("x")).contains("direction = \"x\""));
        assert!(e(DampingConfig {
            strength: -1.0,
            ..boxed("+x")
        })
        .contains("strength = -1"));
        assert!(e(DampingConfig {
            width: Some(1.0),
            ..boxed("+x")
        })
        .contains("either a box"));
        assert!(e(DampingConfig {
            max: Some([0.5, 1.0, 1.0]),
            ..boxed("+x")
        })
        .contains("min[0] = 1 must be below max[0] = 0.5"));
        assert!(e(DampingConfig {
            min: None,
            max: None,
            direction: None,
            start: Some([0.0, 0.0]),
            end: Some([0.0, 0.0]),
            width: Some(1.0),
            strength: 1.0,
        })
        .contains("start and end must differ"));
    }
}
