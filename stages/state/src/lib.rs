//! Particle state and the messages passed between runup's pipeline stages.
//!
//! Every stage depends on this crate and on nothing downstream of it. Positions and time are
//! `f64` (km-scale domains); SI units; x east, y north, z up.

pub mod codec;
mod hash;
mod losses;
mod messages;
mod motion;
mod particles;
mod raster;
mod scene;

pub use hash::Fnv64;
pub use losses::{LossReason, Losses, LostParticle};
pub use messages::{
    Checkpoint, DiagnosticsRecord, DtLimit, EnergyLedger, GaugeReading, GaugeSample,
    InundationMaps, LoadSample, ProbeSample, Snapshot,
};
pub use particles::{Column, Kind, Particles};
pub use raster::Raster;

/// Three-component `f64` vector used for positions, velocities and accelerations.
pub type Vec3 = nalgebra::Vector3<f64>;

pub use motion::{Elevation, Flap, Law, Motion, Pose, Series, Solitary, Transfer};
pub use scene::{Domain, Face, Generated, PistonLine, Report, SolidReport, Wavemaker};
