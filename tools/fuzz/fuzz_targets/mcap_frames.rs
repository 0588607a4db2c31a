#![no_main]
//! Fuzz target `mcap_frames`: see [`runup_fuzz::Target::McapFrames`].
libfuzzer_sys::fuzz_target!(|data: &[u8]| runup_fuzz::run(runup_fuzz::Target::McapFrames, data));
