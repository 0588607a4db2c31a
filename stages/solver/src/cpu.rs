//! CPU feature detection: which compiled copy of the pair passes this machine runs.
//!
//! The environment knobs `RUNUP_BASELINE_CPU=1` (the portable copies everywhere) and
//! `RUNUP_NO_AVX512=1` (no AVX-512 copy, e.g. under valgrind) are read here, once.

/// Whether this CPU runs x86-64-v3 code (AVX2, FMA, BMI1/2, LZCNT): the pair passes then run
/// a copy compiled for it (about 14% faster on the benchmark; `RUNUP_BASELINE_CPU=1` forces
/// the baseline copy). Both copies do the same IEEE operations in the same order (no
/// fused multiply–add is introduced: Rust never contracts a·b + c), so results are bitwise
/// identical whichever runs.
#[cfg(target_arch = "x86_64")]
pub(crate) fn x86_v3() -> bool {
    use std::sync::OnceLock;
    static V3: OnceLock<bool> = OnceLock::new();
    *V3.get_or_init(|| {
        std::env::var_os("RUNUP_BASELINE_CPU").is_none()
            && is_x86_feature_detected!("avx2")
            && is_x86_feature_detected!("fma")
            && is_x86_feature_detected!("bmi1")
            && is_x86_feature_detected!("bmi2")
            && is_x86_feature_detected!("lzcnt")
            && is_x86_feature_detected!("popcnt")
            && is_x86_feature_detected!("sse4.2")
    })
}

/// Whether this CPU runs the f32 lanes' AVX-512 copy (x86-64-v3 and AVX-512 F, VL, BW, DQ):
/// `RUNUP_NO_AVX512=1` (for valgrind, which has no AVX-512) or `RUNUP_BASELINE_CPU=1` turn it
/// off. Its results are bitwise those of the other copies (the same operations on the same
/// 16-lane blocks).
#[cfg(target_arch = "x86_64")]
pub(crate) fn x86_v4() -> bool {
    use std::sync::OnceLock;
    static V4: OnceLock<bool> = OnceLock::new();
    *V4.get_or_init(|| {
        x86_v3()
            && std::env::var_os("RUNUP_NO_AVX512").is_none()
            && is_x86_feature_detected!("avx512f")
            && is_x86_feature_detected!("avx512vl")
            && is_x86_feature_detected!("avx512bw")
            && is_x86_feature_detected!("avx512dq")
    })
}
