#![no_main]
//! Fuzz target `checkpoint_body`: see [`runup_fuzz::Target::CheckpointBody`].
libfuzzer_sys::fuzz_target!(|data: &[u8]| runup_fuzz::run(
    runup_fuzz::Target::CheckpointBody,
    data
));
