#![no_main]
//! Fuzz target `mcap_info`: see [`runup_fuzz::Target::McapInfo`].
libfuzzer_sys::fuzz_target!(|data: &[u8]| runup_fuzz::run(runup_fuzz::Target::McapInfo, data));
