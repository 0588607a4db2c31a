#![no_main]
//! Fuzz target `dem_hgt`: see [`runup_fuzz::Target::DemHgt`].
libfuzzer_sys::fuzz_target!(|data: &[u8]| runup_fuzz::run(runup_fuzz::Target::DemHgt, data));
