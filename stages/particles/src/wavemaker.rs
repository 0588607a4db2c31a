//! Wave-maker motion laws (`wavemaker.motion`): the paper's sinusoidal piston, a piston driven
//! by a displacement time series, Goring's solitary-wave piston, a flap and a piston driven by
//! an elevation record ([`crate::Elevation`]).
//!
//! A [`Motion`] is a pure function of time. [`Motion::pose`] gives, for one instant, the rigid
//! motion that takes each paddle particle from its rest (generated) position to its position
//! and velocity; [`Motion::displacement`] and [`Motion::velocity`] are the scalars along the
//! stroke normal reported in the diagnostics (for a flap: those of the paddle's top).
//! Every law is frozen at its `stop_time` (position held, velocity zero after it).

use crate::record::Elevation;
use crate::WavemakerConfig;
use runup_state::Vec3;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::Path;

/// Scene key `wavemaker.motion`: which law moves the paddle.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionKind {
    /// Eq. (7): a piston with v = v_max·sin(π f t / 2) (keys `v_max`, `f`). The default.
    #[default]
    Sinusoidal,
    /// A piston following a displacement time series from a file (key `series`).
    Series,
    /// Goring's piston for a solitary wave (keys `height`, `depth`).
    Solitary,
    /// A flap rotating about a hinge, θ = θ_max sin(2πt/T) (keys `amplitude`, `period`,
    /// `hinge_depth`).
    Flap,
    /// A piston driven by a record of the free-surface elevation at the paddle (keys `series`,
    /// `transfer`, `depth`).
    Elevation,
}

impl MotionKind {
    /// The scene name of the motion.
    pub fn name(self) -> &'static str {
        match self {
            MotionKind::Sinusoidal => "sinusoidal",
            MotionKind::Series => "series",
            MotionKind::Solitary => "solitary",
            MotionKind::Flap => "flap",
            MotionKind::Elevation => "elevation",
        }
    }
}

/// Errors from building a wave-maker motion: unreadable or malformed series files, and
/// parameters that only the paddle's place can check (the depth).
#[derive(Debug, thiserror::Error)]
pub enum WavemakerError {
    /// The series file cannot be read.
    #[error("{file}: cannot read the wave-maker series: {err}; check `wavemaker.series`")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        err: std::io::Error,
    },
    /// A malformed line or content in the series file.
    #[error("{file}:{line}: {msg}")]
    Series {
        /// The file.
        file: String,
        /// 1-based line number (of the last line for whole-file problems).
        line: usize,
        /// What is wrong and how to fix it.
        msg: String,
    },
    /// A parameter out of range, naming the key.
    #[error("{0}")]
    Parameter(String),
}

/// Where the paddle stands: what the laws need besides their own keys.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Paddle {
    /// A point of the paddle's line (its rest face) at the still-water level \[m\].
    pub origin: Vec3,
    /// Stroke direction: horizontal unit normal of the paddle, into the fluid.
    pub normal: Vec3,
    /// Still-water depth in front of the paddle \[m\].
    pub depth: f64,
}

/// A wave-maker motion law, frozen after `stop_time`.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// The law.
    pub law: Law,
    /// The law is held at its value at this time \[s\] (∞: never).
    pub stop_time: f64,
}

/// The motion laws.
#[derive(Debug, Clone, PartialEq)]
pub enum Law {
    /// Eq. (7) of Debroux et al. (2001): a piston with v = v_max·sin(ωt), ω = π f / 2.
    Sinusoidal {
        /// Peak speed v_max [m/s].
        v_max: f64,
        /// ω = π f / 2 [rad/s].
        omega: f64,
    },
    /// A piston following a displacement time series.
    Series(Series),
    /// Goring's (1978) solitary-wave piston.
    Solitary(Solitary),
    /// A flap hinged on a horizontal line.
    Flap(Flap),
    /// A piston driven by an elevation record.
    Elevation(Elevation),
}

/// The rigid motion of the paddle at one instant: applied to each particle's rest position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pose {
    /// Translation by `d` with velocity `v` (pistons).
    Translate {
        /// Displacement from rest \[m\].
        d: Vec3,
        /// Velocity [m/s].
        v: Vec3,
    },
    /// Rotation by `angle` about the axis through `hinge` along `axis`, at angular rate `rate`.
    Rotate {
        /// A point of the hinge line \[m\].
        hinge: Vec3,
        /// Unit hinge axis (positive angles tip the top along the stroke normal).
        axis: Vec3,
        /// Rotation angle θ \[rad\].
        angle: f64,
        /// dθ/dt [rad/s].
        rate: f64,
    },
}

impl Pose {
    /// Position and velocity of the particle whose rest position is `rest`.
    pub fn place(&self, rest: Vec3) -> (Vec3, Vec3) {
        match *self {
            Pose::Translate { d, v } => (rest + d, v),
            Pose::Rotate {
                hinge,
                axis,
                angle,
                rate,
            } => {
                // Rodrigues' rotation of r = rest − hinge; velocity ω × r' with ω = rate·axis.
                let r = rest - hinge;
                let (s, c) = angle.sin_cos();
                let r1 = r * c + axis.cross(&r) * s + axis * (axis.dot(&r) * (1.0 - c));
                (hinge + r1, axis.cross(&r1) * rate)
            }
        }
    }
}

impl Motion {
    /// Builds the motion of a validated `[wavemaker]` section at `paddle`. `gravity` [m/s²]
    /// sets the solitary wave's celerity. Reads the series file for `motion = "series"`.
    pub fn new(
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
                Law::Series(Series::read(path)?)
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
                Law::Elevation(Elevation::read(path, transfer, depth, gravity)?)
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

    /// The rigid motion at time `t` for a paddle whose stroke normal is `normal`.
    pub fn pose(&self, t: f64, normal: Vec3) -> Pose {
        let (te, moving) = (t.min(self.stop_time), t <= self.stop_time);
        match &self.law {
            Law::Flap(f) => Pose::Rotate {
                hinge: f.hinge,
                axis: f.axis,
                angle: f.angle(te),
                rate: if moving { f.rate(te) } else { 0.0 },
            },
            _ => Pose::Translate {
                d: normal * self.displacement(t),
                v: normal * self.velocity(t),
            },
        }
    }

    /// Position and velocity at time `t` of the paddle particle at rest at `rest`.
    pub fn place(&self, t: f64, normal: Vec3, rest: Vec3) -> (Vec3, Vec3) {
        self.pose(t, normal).place(rest)
    }

    /// Displacement along the stroke normal at time `t` \[m\] (flap: of the paddle's top).
    pub fn displacement(&self, t: f64) -> f64 {
        let t = t.min(self.stop_time);
        match &self.law {
            Law::Sinusoidal { v_max, omega } => v_max / omega * (1.0 - (omega * t).cos()),
            Law::Series(s) => s.displacement(t),
            Law::Solitary(s) => s.displacement(t),
            Law::Flap(f) => f.arm * f.angle(t).sin(),
            Law::Elevation(e) => e.displacement(t),
        }
    }

    /// Velocity along the stroke normal at time `t` [m/s] (flap: of the paddle's top); zero
    /// after `stop_time`.
    pub fn velocity(&self, t: f64) -> f64 {
        if t > self.stop_time {
            return 0.0;
        }
        match &self.law {
            Law::Sinusoidal { v_max, omega } => v_max * (omega * t).sin(),
            Law::Series(s) => s.velocity(t),
            Law::Solitary(s) => s.velocity(t),
            Law::Flap(f) => f.arm * f.rate(t) * f.angle(t).cos(),
            Law::Elevation(e) => e.velocity(t),
        }
    }

    /// The solitary-wave law's parameters and target wave, if this is one (for checks of the
    /// generated wave's height and celerity).
    pub fn solitary(&self) -> Option<&Solitary> {
        match &self.law {
            Law::Solitary(s) => Some(s),
            _ => None,
        }
    }

    /// Largest paddle speed of the law [m/s] (flap: of the top), for the characteristic
    /// velocity V of eq. (6).
    pub fn peak_speed(&self) -> f64 {
        match &self.law {
            Law::Sinusoidal { v_max, .. } => v_max.abs(),
            Law::Series(s) => s.peak_speed(),
            Law::Solitary(s) => s.c * s.height / (s.depth + s.height),
            Law::Flap(f) => f.arm * f.amplitude * f.omega,
            Law::Elevation(e) => e.peak_speed(),
        }
    }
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

/// One line for `runup check`: the law, its parameters and what they imply.
impl std::fmt::Display for Motion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.law {
            Law::Sinusoidal { v_max, omega } => write!(
                f,
                "sinusoidal piston (eq. 7), v_max = {v_max} m/s, f = {:.4}",
                omega * 2.0 / PI
            )?,
            Law::Series(s) => write!(
                f,
                "series piston, {} rows over [{}, {}] s, final displacement {:.4} m, peak {:.4} m/s",
                s.t.len(),
                s.t[0],
                s.t[s.t.len() - 1],
                s.x[s.x.len() - 1],
                s.peak_speed()
            )?,
            Law::Solitary(s) => write!(
                f,
                "solitary piston (Goring 1978), H = {} m in d = {} m: c = {:.4} m/s, stroke \
                 {:.4} m over {:.4} s, crest leaves the paddle at {:.4} s",
                s.height,
                s.depth,
                s.c,
                s.stroke(),
                s.duration(),
                s.crest_time()
            )?,
            Law::Flap(fl) => write!(
                f,
                "flap, θ_max = {} rad, period {:.4} s, hinge at z = {:.4} m, top speed {:.4} m/s",
                fl.amplitude,
                2.0 * PI / fl.omega,
                fl.hinge.z,
                self.peak_speed()
            )?,
            Law::Elevation(e) => write!(f, "{e}")?,
        }
        if self.stop_time.is_finite() {
            write!(f, "; stops at {} s", self.stop_time)?;
        }
        Ok(())
    }
}

/// A piston displacement time series: linear interpolation between rows, velocity = slope of
/// the current segment, held at the first value before the first time and at the last value
/// (at rest) from the last time on.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Times \[s\], strictly increasing.
    pub t: Vec<f64>,
    /// Displacements along the stroke normal \[m\]; the first is 0.
    pub x: Vec<f64>,
}

impl Series {
    /// Reads a series file (see [`Series::parse`]).
    pub fn read(path: &Path) -> Result<Series, WavemakerError> {
        let file = path.display().to_string();
        let text = std::fs::read(path).map_err(|err| WavemakerError::Io {
            file: file.clone(),
            err,
        })?;
        Series::parse(&String::from_utf8_lossy(&text), &file)
    }

    /// Parses two columns, time \[s\] and displacement \[m\], separated by whitespace or a
    /// comma; `#` starts a comment; blank lines are skipped. Times must increase strictly,
    /// there must be at least two rows and the first displacement must be 0 (the paddle starts
    /// where it was generated). Errors name `file` and the line.
    pub fn parse(text: &str, file: &str) -> Result<Series, WavemakerError> {
        let first = |x: f64| {
            (x != 0.0).then(|| {
                format!(
                    "the first displacement is {x} m; the paddle starts where it was generated, \
                     so the series must start at 0 (subtract {x} from every displacement)"
                )
            })
        };
        let rows = crate::record::parse_rows(text, file, "displacement", "series", &first)?;
        Ok(Series {
            t: rows.t,
            x: rows.v,
        })
    }

    /// Index j of the segment [t_j, t_{j+1}) holding `t`, or None outside [t_0, t_last).
    fn segment(&self, t: f64) -> Option<usize> {
        let j = self.t.partition_point(|&ti| ti <= t);
        (j > 0 && j < self.t.len()).then(|| j - 1)
    }

    /// Displacement at `t` \[m\] (linear interpolation).
    pub fn displacement(&self, t: f64) -> f64 {
        match self.segment(t) {
            Some(j) => {
                let a = (t - self.t[j]) / (self.t[j + 1] - self.t[j]);
                self.x[j] + a * (self.x[j + 1] - self.x[j])
            }
            None if t < self.t[0] => self.x[0],
            None => self.x[self.x.len() - 1],
        }
    }

    /// Velocity at `t` [m/s]: the slope of the segment holding `t`; 0 outside the series.
    pub fn velocity(&self, t: f64) -> f64 {
        self.segment(t).map_or(0.0, |j| self.slope(j))
    }

    fn slope(&self, j: usize) -> f64 {
        (self.x[j + 1] - self.x[j]) / (self.t[j + 1] - self.t[j])
    }

    /// Largest |slope| [m/s].
    pub fn peak_speed(&self) -> f64 {
        (0..self.t.len() - 1)
            .map(|j| self.slope(j).abs())
            .fold(0.0, f64::max)
    }
}

/// Goring's (1978) piston for a first-order solitary wave (Goring, D. G., 1978, "Tsunamis —
/// the propagation of long waves onto a shelf", Rep. KH-R-38, Caltech, §2.3; also Dean &
/// Dalrymple, Water Wave Mechanics, §6).
///
/// The target wave is η(x, t) = H sech²(k(ct − x − x0)), k = sqrt(3H/(4d³)),
/// c = sqrt(g(d + H)). The piston moves with the depth-averaged velocity under the wave:
/// dX/dt = c η(X, t)/(d + η(X, t)). With s = k(ct − X − x0), dX/ds = (H/(kd)) sech² s, so
/// X = (H/(kd))(1 + tanh s) (X → 0 as t → −∞): the full stroke is S = 2H/(kd) = sqrt(16Hd/3).
/// At time t, s solves s + (H/d)(1 + tanh s) = kct + φ0 (Newton's method; the left side
/// increases with slope in [1, 1 + H/d]).
///
/// The motion runs over s ∈ [−s_a, s_a] with sech² s_a = 10⁻³ (η at the paddle is 0.1% of H
/// when it starts and when it stops), i.e. over T = 2(s_a + (H/d) tanh s_a)/(kc) (Goring's
/// T = 2(3.8 + H/d)/(kc) uses 3.8 instead of s_a ≈ 4.15). The reported displacement is
/// X(t) − X(0), so the paddle starts where it was generated; its stroke is
/// (2H/(kd)) tanh s_a = S·tanh s_a, held after T.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solitary {
    /// Wave height H \[m\].
    pub height: f64,
    /// Still-water depth d \[m\].
    pub depth: f64,
    /// Wave number k = sqrt(3H/(4d³)) [1/m].
    pub k: f64,
    /// Celerity c = sqrt(g(d + H)) [m/s].
    pub c: f64,
    /// Half-range s_a of the phase s (sech² s_a = [`Solitary::START_FRACTION`]).
    pub s_a: f64,
    /// φ0: the right-hand side at t = 0.
    phi0: f64,
    /// X at t = 0 in Goring's coordinate \[m\].
    x_start: f64,
}

impl Solitary {
    /// η/H at the paddle when the motion starts and ends.
    pub const START_FRACTION: f64 = 1e-3;

    /// Goring's piston for height `height` in depth `depth` under gravity `g`.
    pub fn new(height: f64, depth: f64, g: f64) -> Self {
        let k = (3.0 * height / (4.0 * depth.powi(3))).sqrt();
        let c = (g * (depth + height)).sqrt();
        let s_a = (1.0 / Self::START_FRACTION.sqrt()).acosh();
        let r = height / depth;
        let phi0 = -s_a + r * (1.0 - s_a.tanh());
        let x_start = height / (k * depth) * (1.0 - s_a.tanh());
        Solitary {
            height,
            depth,
            k,
            c,
            s_a,
            phi0,
            x_start,
        }
    }

    /// Duration T of the motion \[s\].
    pub fn duration(&self) -> f64 {
        2.0 * (self.s_a + self.height / self.depth * self.s_a.tanh()) / (self.k * self.c)
    }

    /// Stroke of the motion, (2H/(kd)) tanh s_a \[m\].
    pub fn stroke(&self) -> f64 {
        2.0 * self.height / (self.k * self.depth) * self.s_a.tanh()
    }

    /// Time at which the crest passes the paddle (s = 0) \[s\].
    pub fn crest_time(&self) -> f64 {
        0.5 * self.duration()
    }

    /// The phase s at time `t` (clamped to the motion's [0, T]).
    pub fn phase(&self, t: f64) -> f64 {
        let t = t.clamp(0.0, self.duration());
        let r = self.height / self.depth;
        let rhs = self.k * self.c * t + self.phi0;
        // The root lies in [rhs − 2r, rhs]; Newton from its middle, bisection as a guard.
        let (mut lo, mut hi) = (rhs - 2.0 * r, rhs);
        let mut s = rhs - r;
        for _ in 0..100 {
            let th = s.tanh();
            let f = s + r * (1.0 + th) - rhs;
            if f > 0.0 {
                hi = s;
            } else {
                lo = s;
            }
            let step = f / (1.0 + r * (1.0 - th * th));
            let mut next = s - step;
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            if (next - s).abs() <= 1e-15 * (1.0 + s.abs()) {
                return next;
            }
            s = next;
        }
        s
    }

    /// Goring's X at time `t` (X → 0 as t → −∞) \[m\].
    pub fn position(&self, t: f64) -> f64 {
        self.height / (self.k * self.depth) * (1.0 + self.phase(t).tanh())
    }

    /// Displacement from the start, X(t) − X(0) \[m\].
    pub fn displacement(&self, t: f64) -> f64 {
        let s = self.phase(t);
        // (H/(kd))(tanh s + tanh s_a), written to avoid cancelling 1 + tanh s.
        self.height / (self.k * self.depth) * (s.tanh() + self.s_a.tanh())
    }

    /// Piston velocity c η/(d + η) at the paddle [m/s]; 0 outside [0, T].
    pub fn velocity(&self, t: f64) -> f64 {
        if !(0.0..=self.duration()).contains(&t) {
            return 0.0;
        }
        let eta = self.height / self.phase(t).cosh().powi(2);
        self.c * eta / (self.depth + eta)
    }

    /// Where the target wave's crest is at time `t`: its distance from the paddle's rest
    /// position along the stroke \[m\] (it moves at c, and passes the paddle at `crest_time`).
    pub fn crest_position(&self, t: f64) -> f64 {
        self.c * t + self.phi0 / self.k - self.x_start
    }

    /// The target surface elevation η(x, t) \[m\] at distance `x` from the paddle's mean rest
    /// position along the stroke (the generated paddle sits at x = 0 at t = 0).
    pub fn elevation(&self, x: f64, t: f64) -> f64 {
        // s = k(ct − X − x0) with X measured in Goring's coordinate.
        let s = self.k * self.c * t + self.phi0 - self.k * (x + self.x_start);
        self.height / s.cosh().powi(2)
    }
}

/// A flap hinged on a horizontal line: θ(t) = θ_max sin(ωt).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flap {
    /// A point of the hinge line \[m\].
    pub hinge: Vec3,
    /// Unit hinge axis, z × normal (positive θ tips the top along the stroke normal).
    pub axis: Vec3,
    /// Amplitude θ_max \[rad\].
    pub amplitude: f64,
    /// ω = 2π / period [rad/s].
    pub omega: f64,
    /// Height of the paddle's top above the hinge \[m\] (for the reported displacement).
    pub arm: f64,
}

impl Flap {
    /// θ(t) \[rad\].
    pub fn angle(&self, t: f64) -> f64 {
        self.amplitude * (self.omega * t).sin()
    }

    /// dθ/dt [rad/s].
    pub fn rate(&self, t: f64) -> f64 {
        self.amplitude * self.omega * (self.omega * t).cos()
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(motion: MotionKind) -> WavemakerConfig {
        WavemakerConfig {
            start: Some([0.0, 0.0]),
            end: Some([0.0, -1.0]),
            frame: crate::LineFrame::Local,
            aim: None,
            top: 0.5,
            motion,
            v_max: None,
            f: None,
            stop_time: None,
            series: None,
            transfer: None,
            height: None,
            depth: None,
            hinge_depth: None,
            amplitude: None,
            period: None,
            water_behind: false,
        }
    }

    const PADDLE: Paddle = Paddle {
        origin: Vec3::new(0.0, 0.0, 1.0),
        normal: Vec3::new(1.0, 0.0, 0.0),
        depth: 1.0,
    };

    #[test]
    fn paper_piston() {
        let w = WavemakerConfig {
            v_max: Some(180.0),
            f: Some(0.2),
            ..cfg(MotionKind::Sinusoidal)
        };
        let m = Motion::new(&w, &PADDLE, 9.81).unwrap();
        assert_eq!(m.stop_time, 10.0);
        // Peaks at 5 s (paper: "reaches a maximum of 180 m/s 5 seconds into the simulation").
        assert!((m.velocity(5.0) - 180.0).abs() < 1e-12);
        assert!(m.velocity(10.0).abs() < 1e-10);
        assert_eq!(m.velocity(10.5), 0.0);
        assert_eq!(m.displacement(0.0), 0.0);
        // Stroke = 2 v_max / ω = 1145.9 m.
        let stroke = 2.0 * 180.0 / (0.5 * PI * 0.2);
        assert!((m.displacement(10.0) - stroke).abs() < 1e-9);
        assert_eq!(m.displacement(50.0), m.displacement(10.0));
        assert_eq!(m.peak_speed(), 180.0);
        // Displacement is the integral of velocity (Simpson, 2000 intervals).
        let n = 2000;
        let dt = 7.3 / n as f64;
        let mut s = m.velocity(0.0) + m.velocity(7.3);
        for i in 1..n {
            s += if i % 2 == 1 { 4.0 } else { 2.0 } * m.velocity(i as f64 * dt);
        }
        assert!((s * dt / 3.0 - m.displacement(7.3)).abs() < 1e-8);
        // A piston translates every particle by the same n·d with velocity n·v.
        let rest = Vec3::new(0.3, -0.2, 0.7);
        let (x, v) = m.place(2.0, PADDLE.normal, rest);
        assert_eq!(x, rest + PADDLE.normal * m.displacement(2.0));
        assert_eq!(v, PADDLE.normal * m.velocity(2.0));
    }

    #[test]
    fn series_interpolates_and_holds() {
        let text = "# t [s], x [m]\n0 0\n0.5, 0.1 # ramp\n\n1.5\t0.3\n2.0 0.25\n";
        let s = Series::parse(text, "p.txt").unwrap();
        assert_eq!(s.t, vec![0.0, 0.5, 1.5, 2.0]);
        // Knots exactly, midpoints linearly, velocity = the segment's slope.
        for (t, x) in [(0.0, 0.0), (0.5, 0.1), (1.5, 0.3), (2.0, 0.25)] {
            assert_eq!(s.displacement(t), x);
        }
        assert!((s.displacement(0.25) - 0.05).abs() < 1e-15);
        assert!((s.displacement(1.0) - 0.2).abs() < 1e-15);
        assert!((s.displacement(1.75) - 0.275).abs() < 1e-15);
        assert!((s.velocity(0.2) - 0.2).abs() < 1e-15);
        assert!(
            (s.velocity(0.5) - 0.2).abs() < 1e-15,
            "right-hand slope at a knot"
        );
        assert!((s.velocity(1.9) + 0.1).abs() < 1e-15);
        assert!((s.peak_speed() - 0.2).abs() < 1e-15);
        // Before the first and from the last time: held, at rest.
        assert_eq!((s.displacement(-1.0), s.velocity(-1.0)), (0.0, 0.0));
        assert_eq!((s.displacement(2.0), s.velocity(2.0)), (0.25, 0.0));
        assert_eq!((s.displacement(9.0), s.velocity(9.0)), (0.25, 0.0));
        // stop_time freezes it mid-segment.
        let m = Motion {
            law: Law::Series(s),
            stop_time: 1.0,
        };
        assert!((m.displacement(1.0) - 0.2).abs() < 1e-15);
        assert_eq!(m.displacement(1.7), m.displacement(1.0));
        assert_eq!(m.velocity(1.0 + 1e-12), 0.0);
        assert!((m.velocity(1.0) - 0.2).abs() < 1e-15);
    }

    #[test]
    fn series_errors_name_file_and_line() {
        let msg = |t: &str| Series::parse(t, "paddle.csv").unwrap_err().to_string();
        let e = msg("0 0\n1 abc\n");
        assert!(e.starts_with("paddle.csv:2:") && e.contains("`abc`"), "{e}");
        let e = msg("# head\n0 0\n1 0.1\n1 0.2\n");
        assert!(
            e.starts_with("paddle.csv:4:") && e.contains("increas"),
            "{e}"
        );
        let e = msg("0 0\n1 0.1\n0.5 0.2\n");
        assert!(e.starts_with("paddle.csv:3:"), "{e}");
        let e = msg("# only one\n0 0\n");
        assert!(
            e.starts_with("paddle.csv:2:") && e.contains("at least 2"),
            "{e}"
        );
        let e = msg("0 0 1\n");
        assert!(
            e.starts_with("paddle.csv:1:") && e.contains("2 columns"),
            "{e}"
        );
        let e = msg("0 0.3\n1 0.4\n");
        assert!(
            e.starts_with("paddle.csv:1:") && e.contains("start at 0"),
            "{e}"
        );
        let e = msg("0 0\n1 inf\n");
        assert!(e.starts_with("paddle.csv:2:"), "{e}");
        let e = Series::read(Path::new("/nonexistent/paddle.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("/nonexistent/paddle.csv") && e.contains("wavemaker.series"));
    }

    /// Goring's trajectory: an independent RK4 integration of dX/dt = cη(X,t)/(d + η(X,t)),
    /// with η from its closed form, reproduces the Newton solution; the stroke is the
    /// analytic sqrt(16Hd/3)·tanh s_a; the motion starts with η = 0.1% H at the paddle.
    #[test]
    fn solitary_follows_goring() {
        let (h, d, g) = (0.1, 0.5, 9.81);
        let w = WavemakerConfig {
            height: Some(h),
            ..cfg(MotionKind::Solitary)
        };
        let paddle = Paddle { depth: d, ..PADDLE };
        let m = Motion::new(&w, &paddle, g).unwrap();
        let Law::Solitary(s) = m.law else { panic!() };
        assert_eq!(m.stop_time, f64::INFINITY);
        let k = (3.0 * h / (4.0 * d * d * d)).sqrt();
        let c = (g * (d + h)).sqrt();
        assert!((s.k - k).abs() < 1e-15 && (s.c - c).abs() < 1e-15);
        // Starts at its place with 0.1% of H at the paddle, and (nearly) at rest.
        assert_eq!(m.displacement(0.0), 0.0);
        assert!((s.elevation(0.0, 0.0) / h - 1e-3).abs() < 1e-12);
        assert!(m.velocity(0.0) < 1.01e-3 * c * h / d);
        assert_eq!(m.velocity(-1.0), 0.0);
        // The stroke.
        let stroke = (16.0 * h * d / 3.0).sqrt() * s.s_a.tanh();
        let tt = s.duration();
        assert!((m.displacement(tt) - stroke).abs() <= 1e-6 * stroke);
        assert!((m.displacement(10.0 * tt) - stroke).abs() <= 1e-6 * stroke);
        assert_eq!(m.velocity(1.001 * tt), 0.0);
        assert!((s.stroke() - stroke).abs() <= 1e-12 * stroke);
        // Symmetric about the crest, where the paddle moves fastest: cH/(d + H).
        let tc = s.crest_time();
        assert!((m.displacement(tc) - 0.5 * stroke).abs() < 1e-12 * stroke);
        assert!((m.velocity(tc) - c * h / (d + h)).abs() < 1e-12);
        assert!((m.peak_speed() - c * h / (d + h)).abs() < 1e-15);
        let line = m.to_string();
        assert!(line.starts_with("solitary piston (Goring 1978), H = 0.1 m in d = 0.5 m"));
        assert!(!line.contains("stops at"), "{line}");
        // The target wave: its crest (η = H) is at the paddle at the crest time and moves at c.
        let sol = m.solitary().unwrap();
        assert!((sol.elevation(sol.crest_position(tc), tc) - h).abs() < 1e-15);
        assert!((sol.crest_position(tc) - m.displacement(tc)).abs() < 1e-12);
        assert!((sol.crest_position(tc + 2.0) - sol.crest_position(tc) - 2.0 * c).abs() < 1e-12);
        assert!(
            (sol.elevation(sol.crest_position(3.0) + 1.0 / k, 3.0) / h - 1.0 / 1f64.cosh().powi(2))
                .abs()
                < 1e-12
        );
        // Goring's duration estimate 2(3.8 + H/d)/(kc) is a little shorter (3.8 < s_a).
        assert!(tt > 2.0 * (3.8 + h / d) / (k * c) && s.s_a > 4.14 && s.s_a < 4.15);
        // RK4 on the ODE, η from the closed-form elevation at the paddle's position.
        let rhs = |t: f64, x: f64| {
            let eta = s.elevation(x, t);
            c * eta / (d + eta)
        };
        let n = 20_000;
        let dt = tt / n as f64;
        let (mut x, mut worst) = (0.0f64, 0.0f64);
        for i in 0..n {
            let t = i as f64 * dt;
            let k1 = rhs(t, x);
            let k2 = rhs(t + 0.5 * dt, x + 0.5 * dt * k1);
            let k3 = rhs(t + 0.5 * dt, x + 0.5 * dt * k2);
            let k4 = rhs(t + dt, x + dt * k3);
            x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            let t1 = t + dt;
            worst = worst.max((x - m.displacement(t1)).abs());
            // The law's velocity is the ODE's right-hand side along its own trajectory.
            if i % 97 == 0 {
                let v = rhs(t1, m.displacement(t1));
                assert!((m.velocity(t1) - v).abs() < 1e-12 * c, "t={t1}");
            }
        }
        assert!(worst < 1e-10 * stroke, "RK4 vs Newton: {worst:e} m");
    }

    #[test]
    fn flap_rotates_about_its_hinge() {
        let w = WavemakerConfig {
            amplitude: Some(0.2),
            period: Some(2.0),
            stop_time: Some(2.5),
            ..cfg(MotionKind::Flap)
        };
        let m = Motion::new(&w, &PADDLE, 9.81).unwrap();
        let Law::Flap(f) = m.law else { panic!() };
        // Hinged on the bed (depth 1 below the level z = 1): hinge z = 0, axis z × x = y.
        assert_eq!(f.hinge, Vec3::new(0.0, 0.0, 0.0));
        assert_eq!(f.axis, Vec3::new(0.0, 1.0, 0.0));
        assert_eq!(f.arm, 1.5);
        let omega = PI;
        for t in [0.0, 0.3, 0.5, 1.1, 2.0, 2.5] {
            let th = 0.2 * (omega * t).sin();
            let rate = 0.2 * omega * (omega * t).cos();
            // A particle 0.8 m above the hinge and 0.05 m behind the face, 0.3 m along it.
            let rest = Vec3::new(-0.05, -0.3, 0.8);
            let (x, v) = m.place(t, PADDLE.normal, rest);
            let exact = Vec3::new(-0.05 * th.cos() + 0.8 * th.sin(), -0.3, 0.8 * th.cos())
                + Vec3::new(0.0, 0.0, 0.05 * th.sin());
            assert!((x - exact).norm() < 1e-15, "t={t}: {x} vs {exact}");
            let r = x - f.hinge;
            let vexact = Vec3::new(r.z, 0.0, -r.x) * rate;
            assert!((v - vexact).norm() < 1e-14, "t={t}");
            assert!((m.displacement(t) - 1.5 * th.sin()).abs() < 1e-15);
            assert!((m.velocity(t) - 1.5 * rate * th.cos()).abs() < 1e-14);
        }
        // Starts at rest position, frozen after stop_time.
        let rest = Vec3::new(0.0, 0.0, 0.8);
        assert_eq!(m.place(0.0, PADDLE.normal, rest).0, rest);
        let (x_stop, _) = m.place(2.5, PADDLE.normal, rest);
        let (x_late, v_late) = m.place(7.0, PADDLE.normal, rest);
        assert_eq!((x_late, v_late), (x_stop, Vec3::zeros()));
        assert_eq!(m.velocity(2.6), 0.0);
        assert!((m.peak_speed() - 1.5 * 0.2 * PI).abs() < 1e-15);
    }

    /// Every law starts at its rest position and is continuous across its stop time, after
    /// which it is at rest.
    #[test]
    fn every_law_starts_at_rest_place_and_stops_continuously() {
        let series = "0 0\n0.4 0.02\n1.0 0.05\n2.0 0.06\n";
        let dir = std::env::temp_dir().join(format!("runup-wm-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.txt");
        std::fs::write(&path, series).unwrap();
        let stop = Some(0.7);
        let laws = [
            WavemakerConfig {
                v_max: Some(0.3),
                f: Some(0.9),
                stop_time: stop,
                ..cfg(MotionKind::Sinusoidal)
            },
            WavemakerConfig {
                series: Some(path.clone()),
                stop_time: stop,
                ..cfg(MotionKind::Series)
            },
            WavemakerConfig {
                height: Some(0.2),
                stop_time: stop,
                ..cfg(MotionKind::Solitary)
            },
            WavemakerConfig {
                amplitude: Some(0.1),
                period: Some(1.3),
                stop_time: stop,
                ..cfg(MotionKind::Flap)
            },
        ];
        let rest = Vec3::new(-0.02, -0.4, 0.6);
        for w in &laws {
            let m = Motion::new(w, &PADDLE, 9.81).unwrap();
            let n = PADDLE.normal;
            assert_eq!(m.displacement(0.0), 0.0, "{:?}", w.motion);
            assert!(
                (m.place(0.0, n, rest).0 - rest).norm() < 1e-15,
                "{:?}",
                w.motion
            );
            let (before, after) = (m.place(0.7 - 1e-9, n, rest), m.place(0.7 + 1e-9, n, rest));
            assert!((before.0 - after.0).norm() < 1e-8, "{:?}", w.motion);
            assert_eq!(after.1, Vec3::zeros());
            assert_eq!(m.place(5.0, n, rest), after);
            assert!((m.displacement(0.7 - 1e-9) - m.displacement(5.0)).abs() < 1e-8);
            assert_eq!(m.velocity(0.7 + 1e-9), 0.0);
            assert!(m.velocity(0.35).abs() > 0.0, "{:?} moves", w.motion);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn keys_are_checked_per_motion() {
        let e = |w: WavemakerConfig| validate(&w).unwrap_err();
        assert!(e(cfg(MotionKind::Sinusoidal)).starts_with("wavemaker.v_max: required"));
        let s = WavemakerConfig {
            v_max: Some(1.0),
            ..cfg(MotionKind::Sinusoidal)
        };
        assert!(e(s.clone()).starts_with("wavemaker.f: required"));
        let s = WavemakerConfig {
            f: Some(0.2),
            height: Some(1.0),
            ..s
        };
        assert!(e(s).contains("wavemaker.height applies to motion = \"solitary\" only"));
        assert!(e(cfg(MotionKind::Series)).starts_with("wavemaker.series: required"));
        assert!(e(cfg(MotionKind::Solitary)).starts_with("wavemaker.height: required"));
        let fl = WavemakerConfig {
            amplitude: Some(2.0),
            period: Some(1.0),
            ..cfg(MotionKind::Flap)
        };
        assert!(e(fl.clone()).contains("π/2"));
        let fl = WavemakerConfig {
            amplitude: Some(0.1),
            period: Some(-1.0),
            ..fl
        };
        assert!(e(fl).starts_with("wavemaker.period = -1"));
        // Too high for the depth at the paddle.
        let sol = WavemakerConfig {
            height: Some(0.9),
            ..cfg(MotionKind::Solitary)
        };
        let err = Motion::new(&sol, &PADDLE, 9.81).unwrap_err().to_string();
        assert!(err.starts_with("wavemaker.height = 0.9"), "{err}");
    }
}
