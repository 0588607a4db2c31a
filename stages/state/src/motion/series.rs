//! A piston driven by a displacement time series (read from a file by `runup-particles`).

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
