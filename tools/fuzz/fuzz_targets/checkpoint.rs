#![no_main]
//! Fuzz target `checkpoint`: see [`runup_fuzz::Target::Checkpoint`].
libfuzzer_sys::fuzz_target!(|data: &[u8]| runup_fuzz::run(runup_fuzz::Target::Checkpoint, data));
