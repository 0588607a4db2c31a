//! The pair passes in f32, [`L`] = 16 candidates at a time (`solver.pair_precision = "f32"`).
//!
//! Positions stay f64 in the particle state. The passes read a copy of each kind's packed
//! particles in f32, structure of arrays ([`LaneSet`]): a position as its cell's x
//! coordinate and its offset from its cell's corner, so a pair's separation
//! r_ab = (cell_a − cell_b)·side + (offset_a − offset_b) keeps about seven significant digits
//! of r whatever the size of the domain (offsets are smaller than a cell); the density as
//! ρ − ρ0 too, so density differences keep theirs. A fluid particle scans each row of its
//! window (one contiguous range of cells along x) sixteen slots at a time: separations, r², the
//! support test, the kernel, the velocity and pressure terms are computed for sixteen
//! candidates at once; candidates outside the support (or past the row, or the particle
//! itself) contribute an exact zero, and a block with no candidate inside stops at the test.
//! Each sum is kept in sixteen lanes and added in f64 in lane order at the end, so a particle's
//! result depends only on its rows' contents: the same for any thread count. (On several
//! ranks a row near a cut holds only the halo's part of its cells, so a hit may land in
//! another lane: the same to within f32 rounding, not always bitwise.)
//!
//! On one rank the lanes are packed straight from the particle arrays ([`LaneSet::pack_from`]),
//! and each pair is evaluated once for both particles ([`continuity_sym`], [`momentum_sym`]):
//! a particle scans the half of its window ahead of it, keeps its own terms in lanes as
//! above and adds the other particle's sixteen at a time into f32 sums by place ([`Recv`]),
//! slab by slab in two colours ([`Slabs`]) so that each sum is taken in one order whatever
//! the thread count; the boundary particles' Dρ/Dt come from the same scans. On several
//! ranks the lanes are packed from the packed f64 sets the halo exchange works on, and each
//! particle sums all its pairs itself ([`continuity`], [`momentum`]).
//!
//! The arithmetic is written once (`passes.rs` and `bodies.rs` here; each effect's lane maths
//! beside its f64 form in `crate::effects`, as a macro `passes.rs` expands) and compiled
//! three times: with AVX-512 intrinsics ([`avx512`], one `zmm` register a block, picked at run
//! time on x86-64-v4 unless `solver.simd = "avx2"`), with AVX2 intrinsics ([`avx`], two `ymm`
//! registers a block, on x86-64-v3) and with plain arrays ([`portable`], any CPU, or
//! `solver.simd = "portable"`); the solver resolves its `solver.simd` at construction and
//! hands it to each pass in [`LaneIn::isa`]. All do the same IEEE operations (add,
//! subtract, multiply, divide, square root, compare; no fused multiply–add, no approximate
//! reciprocal) on the same 16-lane blocks in the same order, so they give the same bits. Sixteen lanes, not eight, because the AVX-512 copy
//! then scans and computes a block in one register: on `f32_paper` a step takes 0.068 s
//! there against 0.094 s for eight-lane AVX2 blocks (1 thread), while the AVX2 copy of the
//! sixteen-lane blocks is as fast as the eight-lane one was.
//!
//! No neighbour lists are kept: the momentum pass scans again, so this path holds no
//! per-pair memory. Supported: both kernels, every density diffusion, viscosity and boundary
//! model; XSPH, shifting and the tensile control need the f64 passes (refused by
//! [`crate::SolverConfig::validate`]).

use crate::cpu::Isa;
use crate::effects::diffusion::{DeltaV, NoDiffV};
use crate::effects::kernel::{CubicV, WendlandV};
use crate::effects::viscosity::{ArtificialV, ClearyV, LaminarV};
use crate::forces::{PackedSet, PairModel};
use crate::forces::{Rates, Scatter};
use crate::grid::{CellGrid, CellList};
use crate::memory::HeapBytes;
use crate::slots::SlotAcc;
use rayon::prelude::*;
use runup_state::{Particles, Vec3};
use std::sync::atomic::{AtomicU32, AtomicU8};

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx;
#[cfg(target_arch = "x86_64")]
pub(crate) mod avx512;
pub(crate) mod portable;

mod dispatch;
mod input;
mod rows;
mod set;
mod sinks;
mod slabs;

pub(crate) use dispatch::*;
pub(crate) use input::*;
use rows::*;
pub(crate) use set::*;
pub(crate) use sinks::*;
pub(crate) use slabs::*;

/// Lanes per block: one AVX-512 register, two AVX2 registers.
pub(crate) const L: usize = 16;

/// A kernel every copy of the passes takes.
#[cfg(target_arch = "x86_64")]
pub(crate) trait GradV: avx512::GradV + avx::GradV + portable::GradV {}
#[cfg(target_arch = "x86_64")]
impl<T: avx512::GradV + avx::GradV + portable::GradV> GradV for T {}
/// A density diffusion every copy of the passes takes.
#[cfg(target_arch = "x86_64")]
pub(crate) trait DiffV: avx512::DiffV + avx::DiffV + portable::DiffV {}
#[cfg(target_arch = "x86_64")]
impl<T: avx512::DiffV + avx::DiffV + portable::DiffV> DiffV for T {}
/// A viscosity every copy of the passes takes.
#[cfg(target_arch = "x86_64")]
pub(crate) trait ViscV: avx512::ViscV + avx::ViscV + portable::ViscV {}
#[cfg(target_arch = "x86_64")]
impl<T: avx512::ViscV + avx::ViscV + portable::ViscV> ViscV for T {}

#[cfg(not(target_arch = "x86_64"))]
pub(crate) use portable::{DiffV, GradV, ViscV};

#[cfg(test)]
mod tests;
