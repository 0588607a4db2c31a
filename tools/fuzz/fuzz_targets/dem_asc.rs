#![no_main]
//! Fuzz target `dem_asc`: see [`runup_fuzz::Target::DemAsc`].
libfuzzer_sys::fuzz_target!(|data: &[u8]| runup_fuzz::run(runup_fuzz::Target::DemAsc, data));
