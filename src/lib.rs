//! runup: a 3D SPH simulator of tsunamis running up real coastlines.
//!
//! This crate is the wiring: scene loading and validation ([`scene`]) and the threaded
//! pipeline that joins the stages with bounded channels ([`pipeline`]), and the benchmark
//! ([`bench`]), and scenario ensembles ([`sweep`]). The physics lives in the `stages/` crates.
//! [`logs`] holds `runup info`, `runup export` and the log size estimate; [`study`] runs
//! `runup study` (error against cost over a grid of settings) and the calibration of
//! `runup check --calibrate`.

pub mod bench;
pub mod census;
pub mod logs;
#[cfg(feature = "mpi")]
pub mod mpi_comm;
pub mod pipeline;
pub mod preview;
pub mod ranks;
pub mod scene;
pub mod study;
pub mod sweep;
