//! A flap hinged on a horizontal line.

use crate::Vec3;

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
