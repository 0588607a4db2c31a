#![no_main]
//! Fuzz target `dem_geoclaw`: see [`runup_fuzz::Target::DemGeoclaw`].
libfuzzer_sys::fuzz_target!(|data: &[u8]| runup_fuzz::run(runup_fuzz::Target::DemGeoclaw, data));
