//! The generated scene's types that the solver reads, shared here so that both sides see them:
//! the simulated domain's box.

use crate::Vec3;

/// Axis-aligned box of the simulated domain; fluid particles leaving it are removed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Domain {
    /// Lower corner \[m\].
    pub min: Vec3,
    /// Upper corner \[m\].
    pub max: Vec3,
}

impl Domain {
    /// Whether `p` lies inside the box.
    pub fn contains(&self, p: &Vec3) -> bool {
        (0..3).all(|c| p[c] >= self.min[c] && p[c] <= self.max[c])
    }
}
