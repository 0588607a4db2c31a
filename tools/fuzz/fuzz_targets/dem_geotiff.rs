#![no_main]
//! Fuzz target `dem_geotiff`: see [`runup_fuzz::Target::DemGeotiff`].
libfuzzer_sys::fuzz_target!(|data: &[u8]| runup_fuzz::run(runup_fuzz::Target::DemGeotiff, data));
