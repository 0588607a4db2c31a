//! CPU feature detection and the copy of the pair passes a solver runs.
//!
//! What the CPU has is detected once per process; which copy a solver takes is its scene's
//! `solver.simd` ([`Simd`]), resolved at construction into an [`Isa`] that the solver keeps
//! and hands to every pass, so two solvers with different settings can run in one process.

use crate::config::Simd;

/// Whether this CPU runs x86-64-v3 code (AVX2, FMA, BMI1/2, LZCNT): the pair passes then run
/// a copy compiled for it (about 14% faster on the benchmark). Both copies do the same IEEE
/// operations in the same order (no fused multiply–add is introduced: Rust never contracts
/// a·b + c), so results are bitwise identical whichever runs.
#[cfg(target_arch = "x86_64")]
fn detected_v3() -> bool {
    use std::sync::OnceLock;
    static V3: OnceLock<bool> = OnceLock::new();
    *V3.get_or_init(|| {
        is_x86_feature_detected!("avx2")
            && is_x86_feature_detected!("fma")
            && is_x86_feature_detected!("bmi1")
            && is_x86_feature_detected!("bmi2")
            && is_x86_feature_detected!("lzcnt")
            && is_x86_feature_detected!("popcnt")
            && is_x86_feature_detected!("sse4.2")
    })
}

/// Whether this CPU runs the f32 lanes' AVX-512 copy (x86-64-v3 and AVX-512 F, VL, BW, DQ).
/// Its results are bitwise those of the other copies (the same operations on the same
/// 16-lane blocks).
#[cfg(target_arch = "x86_64")]
fn detected_v4() -> bool {
    use std::sync::OnceLock;
    static V4: OnceLock<bool> = OnceLock::new();
    *V4.get_or_init(|| {
        detected_v3()
            && is_x86_feature_detected!("avx512f")
            && is_x86_feature_detected!("avx512vl")
            && is_x86_feature_detected!("avx512bw")
            && is_x86_feature_detected!("avx512dq")
    })
}

#[cfg(not(target_arch = "x86_64"))]
fn detected_v3() -> bool {
    false
}

#[cfg(not(target_arch = "x86_64"))]
fn detected_v4() -> bool {
    false
}

/// The widest copy of the pair passes a solver runs, from its `solver.simd` and this CPU
/// ([`Isa::resolve`]). The dispatch asks [`Isa::v4`] and [`Isa::v3`], which also check the
/// CPU's features, so a value that claims more than the CPU has never runs code it lacks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Isa {
    /// The baseline copies (plain x86-64, or any other target).
    Portable,
    /// The x86-64-v3 copies (AVX2, FMA): the f64 passes and the f32 lanes' AVX2 copy.
    V3,
    /// As `V3`, with the f32 lanes' AVX-512 copy (the f64 passes have none).
    V4,
}

impl Isa {
    /// The widest copy this CPU runs.
    fn best() -> Self {
        if detected_v4() {
            Isa::V4
        } else if detected_v3() {
            Isa::V3
        } else {
            Isa::Portable
        }
    }

    /// The copy `simd` asks for on this CPU: `auto` the widest it runs, `avx2` at most the
    /// x86-64-v3 copies (the portable ones on a CPU without AVX2), `portable` the baseline
    /// copies. `avx512` on a CPU without AVX-512 F, VL, BW and DQ is refused, naming the key.
    pub(crate) fn resolve(simd: Simd) -> Result<Self, String> {
        let best = Self::best();
        match simd {
            Simd::Auto => Ok(best),
            Simd::Avx512 if best == Isa::V4 => Ok(Isa::V4),
            Simd::Avx512 => Err(format!(
                "solver.simd = \"avx512\": this CPU has no AVX-512 (F, VL, BW and DQ are \
                 needed); the widest copy it runs is the {} one: use \"auto\" (the widest the \
                 CPU runs; every copy gives the same bits)",
                best.name(crate::effects::PairPrecision::F32)
            )),
            Simd::Avx2 => Ok(best.min(Isa::V3)),
            Simd::Portable => Ok(Isa::Portable),
        }
    }

    /// Whether the x86-64-v3 copies run: asked for, and the CPU has them.
    #[inline]
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub(crate) fn v3(self) -> bool {
        self >= Isa::V3 && detected_v3()
    }

    /// Whether the f32 lanes' AVX-512 copy runs: asked for, and the CPU has it.
    #[inline]
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub(crate) fn v4(self) -> bool {
        self >= Isa::V4 && detected_v4()
    }

    /// The copy the pair passes of `precision` run, in words (the f64 passes have no
    /// AVX-512 copy: they run the AVX2 one there).
    pub(crate) fn name(self, precision: crate::effects::PairPrecision) -> &'static str {
        use crate::effects::PairPrecision;
        match self {
            Isa::V4 if precision == PairPrecision::F32 => "AVX-512 (x86-64-v4)",
            Isa::V4 | Isa::V3 => "AVX2 (x86-64-v3)",
            Isa::Portable => "portable (baseline)",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `portable` always resolves to the baseline copies, `avx2` never above x86-64-v3,
    /// `auto` to the widest the CPU runs; `avx512` either runs it or is refused by key.
    #[test]
    fn each_setting_resolves_within_what_the_cpu_runs() {
        let best = Isa::best();
        assert_eq!(Isa::resolve(Simd::Portable), Ok(Isa::Portable));
        assert!(!Isa::Portable.v3() && !Isa::Portable.v4());
        assert_eq!(Isa::resolve(Simd::Auto), Ok(best));
        let avx2 = Isa::resolve(Simd::Avx2).unwrap();
        assert!(avx2 <= Isa::V3 && !avx2.v4());
        assert_eq!(avx2.v3(), detected_v3());
        match Isa::resolve(Simd::Avx512) {
            Ok(isa) => assert!(isa.v4() && detected_v4()),
            Err(e) => assert!(!detected_v4() && e.contains("solver.simd"), "{e}"),
        }
        // A value claiming more than the CPU has still runs only what it has.
        assert_eq!(Isa::V4.v4(), detected_v4());
        assert_eq!(Isa::V4.v3(), detected_v3());
    }
}
