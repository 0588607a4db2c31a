//! A piston driven by an elevation record: the paddle trajectory on a uniform grid, as
//! `runup-particles` builds it from the record (its module `record` has the transfers), and
//! the cubic Hermite interpolant that the solver evaluates.

use serde::{Deserialize, Serialize};

/// Scene key `wavemaker.transfer`: how an elevation record becomes a paddle motion.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Transfer {
    /// Goring's nonlinear long-wave piston, dX/dt = c η/(d + η). The default.
    #[default]
    LongWave,
    /// The first-order piston transfer H/S = 2(cosh 2kd − 1)/(sinh 2kd + 2kd) per frequency.
    Linear,
}

impl Transfer {
    /// The scene name of the transfer.
    pub fn name(self) -> &'static str {
        match self {
            Transfer::LongWave => "long_wave",
            Transfer::Linear => "linear",
        }
    }
}

/// A piston driven by an elevation record (the trajectory is built from the record by `runup-particles`): the record's summary
/// and the paddle trajectory on a uniform grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Elevation {
    /// The transfer that made the trajectory.
    pub transfer: Transfer,
    /// Still-water depth d at the paddle \[m\].
    pub depth: f64,
    /// Long wave: the celerity c = sqrt(g(d + η_max)) of the law [m/s] (linear: sqrt(g d)).
    pub celerity: f64,
    /// Number of rows of the record.
    pub rows: usize,
    /// The record's first and last time \[s\].
    pub span: [f64; 2],
    /// Highest and lowest η of the record \[m\].
    pub range: [f64; 2],
    /// First node's time \[s\] (the record's first time).
    pub t0: f64,
    /// Grid step \[s\].
    pub h: f64,
    /// Displacement at the nodes \[m\]; the first is 0.
    pub x: Vec<f64>,
    /// Velocity at the nodes [m/s].
    pub v: Vec<f64>,
}

impl Elevation {
    /// Node j and the fraction s ∈ [0, 1) of the step holding `t`, or None outside the grid.
    fn locate(&self, t: f64) -> Option<(usize, f64)> {
        let u = (t - self.t0) / self.h;
        if u.is_nan() || u < 0.0 || u >= (self.x.len() - 1) as f64 {
            return None;
        }
        let j = (u.floor() as usize).min(self.x.len() - 2);
        Some((j, u - j as f64))
    }

    /// Displacement from the rest position at time `t` \[m\]: 0 before the record, held after
    /// the motion ends.
    pub fn displacement(&self, t: f64) -> f64 {
        match self.locate(t) {
            Some((j, s)) => {
                let (s2, s3) = (s * s, s * s * s);
                (2.0 * s3 - 3.0 * s2 + 1.0) * self.x[j]
                    + (s3 - 2.0 * s2 + s) * self.h * self.v[j]
                    + (3.0 * s2 - 2.0 * s3) * self.x[j + 1]
                    + (s3 - s2) * self.h * self.v[j + 1]
            }
            None if t < self.t0 => 0.0,
            None => self.x[self.x.len() - 1],
        }
    }

    /// Velocity at time `t` [m/s] (the derivative of [`Elevation::displacement`]); 0 outside
    /// the motion.
    pub fn velocity(&self, t: f64) -> f64 {
        match self.locate(t) {
            Some((j, s)) => {
                let s2 = s * s;
                6.0 * (s - s2) * (self.x[j + 1] - self.x[j]) / self.h
                    + (3.0 * s2 - 4.0 * s + 1.0) * self.v[j]
                    + (3.0 * s2 - 2.0 * s) * self.v[j + 1]
            }
            None => 0.0,
        }
    }

    /// Largest paddle speed over the grid's nodes [m/s].
    pub fn peak_speed(&self) -> f64 {
        self.v.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    /// Stroke: the largest minus the smallest displacement over the grid's nodes \[m\].
    pub fn stroke(&self) -> f64 {
        let hi = self.x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let lo = self.x.iter().copied().fold(f64::INFINITY, f64::min);
        hi - lo
    }

    /// Time at which the paddle stops and is held \[s\].
    pub fn end_time(&self) -> f64 {
        self.t0 + self.h * (self.x.len() - 1) as f64
    }

    /// Final displacement, held after [`Elevation::end_time`] \[m\].
    pub fn final_displacement(&self) -> f64 {
        self.x[self.x.len() - 1]
    }
}

/// One line for `runup check`.
impl std::fmt::Display for Elevation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.transfer {
            Transfer::LongWave => write!(
                f,
                "elevation piston (long-wave transfer, Goring 1978, c = {:.4} m/s)",
                self.celerity
            )?,
            Transfer::Linear => write!(f, "elevation piston (linear piston transfer)")?,
        }
        write!(
            f,
            ", {} rows over [{}, {}] s ({:.4} s), peak η = {:.4} m (lowest {:.4} m) in d = {} \
             m: stroke {:.4} m, final displacement {:.4} m at {:.4} s, peak {:.4} m/s",
            self.rows,
            self.span[0],
            self.span[1],
            self.span[1] - self.span[0],
            self.range[0],
            self.range[1],
            self.depth,
            self.stroke(),
            self.final_displacement(),
            self.end_time(),
            self.peak_speed()
        )
    }
}
