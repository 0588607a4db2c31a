#![no_main]
//! Fuzz target `dem_xyz`: see [`runup_fuzz::Target::DemXyz`].
libfuzzer_sys::fuzz_target!(|data: &[u8]| runup_fuzz::run(runup_fuzz::Target::DemXyz, data));
