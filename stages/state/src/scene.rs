//! The generated scene as the particle stage hands it to the solver, shared here so that both
//! sides see it: the particles, the domain's box, the spacings and the wave-maker, and what
//! the generation made of the scene.

use crate::{Motion, Particles, Vec3};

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

/// The generated wave-maker: its particles move by `motion` from their rest positions.
#[derive(Debug, Clone, PartialEq)]
pub struct Wavemaker {
    /// Direction of the piston's stroke, into the fluid (unit, horizontal).
    pub normal: Vec3,
    /// The motion law.
    pub motion: Motion,
    /// The piston's line in the local frame, as placed (`wavemaker.start`/`end`, or aimed at the coast).
    pub line: PistonLine,
}

/// Everything the solver needs to start: particles, the domain, spacings and the wave-maker.
#[derive(Debug, Clone)]
pub struct Generated {
    /// All particles (fluid, boundary, piston).
    pub particles: Particles,
    /// Simulation domain.
    pub domain: Domain,
    /// Fluid lattice spacing dp \[m\].
    pub fluid_spacing: f64,
    /// Boundary particle spacing \[m\].
    pub boundary_spacing: f64,
    /// Distance r0 at which boundary particles start to repel fluid \[m\].
    pub repulsion_radius: f64,
    /// Reference density ρ0 [kg/m³].
    pub rho0: f64,
    /// Height of the water column (largest depth below the initial free surface) \[m\].
    pub water_depth: f64,
    /// Spatial dimensions: 3, or 2 for a flume in the x–z plane (one particle layer at y = 0).
    pub dimensions: u8,
    /// The wave-maker, if the scene has one.
    pub wavemaker: Option<Wavemaker>,
    /// What the generation made of the scene: counts per part, warnings, the solids' faces.
    pub report: Report,
}

/// A face of a solid's surface as the fluid sees it: the side of one lattice cell of the
/// solid that looks onto open space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Face {
    /// Centre of the face \[m\].
    pub pos: Vec3,
    /// Outward unit normal (along a coordinate axis).
    pub normal: Vec3,
    /// Area \[m²\] (in 2D, length \[m\]: per metre of width).
    pub area: f64,
}

/// One solid of a tank as generated.
#[derive(Debug, Clone, PartialEq)]
pub struct SolidReport {
    /// Its name (`particles.solids[i].name`).
    pub name: String,
    /// Boundary particles made for it.
    pub particles: usize,
    /// Its surface faces looking onto open space (for pressure loads).
    pub faces: Vec<Face>,
}

/// Counts and warnings from particle generation, for `runup check` and the run's log.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Report {
    /// Boundary particles of each part of the scene: `("walls", n)`, `("floor", n)`,
    /// `("seabed", n)`, ... in generation order (solids are in `solids`).
    pub parts: Vec<(String, usize)>,
    /// The tank's solids, in scene order.
    pub solids: Vec<SolidReport>,
    /// What the scene may not expect: a fluid box cut to whole layers, fluid dropped beside a
    /// wall, a solid partly outside the tank.
    pub warnings: Vec<String>,
}

/// The piston's line in the local frame \[m\]; the piston moves to the left of start → end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PistonLine {
    /// First end, local [x, y] \[m\].
    pub start: [f64; 2],
    /// Second end, local [x, y] \[m\].
    pub end: [f64; 2],
}
