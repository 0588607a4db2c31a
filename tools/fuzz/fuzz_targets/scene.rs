#![no_main]
//! Fuzz target `scene`: see [`runup_fuzz::Target::Scene`].
libfuzzer_sys::fuzz_target!(|data: &[u8]| runup_fuzz::run(runup_fuzz::Target::Scene, data));
