//! SPH kernels and the Tait equation of state: the f64 maths both the solver and the
//! diagnostics use (the solver's f32 lane twins of the kernels sit beside its other effects).

mod eos;
mod kernel;

pub use eos::Tait;
pub use kernel::{CubicSpline, Kernel, WendlandC2};
