//! Replays every seed and every input that once crashed a reader (`regressions/<target>/`)
//! through the fuzz targets' bodies, on stable and without libFuzzer: `cargo test` here.

use std::path::Path;

use runup_fuzz::{run, Target};

/// The files of `dir/<target>/`, sorted (none if the folder is missing).
fn inputs(dir: &str, target: Target) -> Vec<(String, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(dir)
        .join(target.name());
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Vec::new();
    };
    let mut files: Vec<_> = entries
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| (p.display().to_string(), std::fs::read(&p).unwrap()))
        .collect();
    files.sort();
    files
}

#[test]
fn every_seed_and_regression_runs_without_a_panic() {
    for target in Target::ALL {
        let seeds = inputs("seeds", target);
        assert!(!seeds.is_empty(), "no seeds for {}", target.name());
        for (name, data) in seeds.iter().chain(&inputs("regressions", target)) {
            eprintln!("{name}");
            run(target, data);
        }
    }
}

/// The seeds are files the readers take: a corpus of refused inputs would teach the fuzzer
/// little past the first checks.
#[test]
fn the_seeds_are_valid_files() {
    for (name, data) in inputs("seeds", Target::Checkpoint)
        .iter()
        .filter(|(n, _)| n.ends_with("tiny.runup"))
    {
        runup_writers::decode_checkpoint(data, Path::new(name)).unwrap();
    }
    for (name, data) in inputs("seeds", Target::CheckpointBody) {
        let file = runup_fuzz::checkpoint_file(&data);
        runup_writers::decode_checkpoint(&file, Path::new(&name)).unwrap();
    }
    for (target, format) in [
        (Target::DemAsc, runup_dem::Format::Asc),
        (Target::DemXyz, runup_dem::Format::Xyz),
        (Target::DemGeoclaw, runup_dem::Format::Tt3),
        (Target::DemGeotiff, runup_dem::Format::Tif),
    ] {
        for (name, data) in inputs("seeds", target)
            .iter()
            .filter(|(n, _)| !n.ends_with(".prj"))
        {
            runup_dem::parse_grid(data, format, Some(-9999.0), name).unwrap();
        }
    }
    for target in [Target::McapInfo, Target::McapFrames] {
        for (name, data) in inputs("seeds", target) {
            let info = runup_writers::log_info(&data, Path::new(&name)).unwrap();
            assert!(info.messages() >= 2, "{name}: {info:?}");
            if !name.contains("cut") {
                assert!(info.complete && info.stopped.is_none(), "{name}: {info:?}");
            }
        }
    }
    for (name, data) in inputs("seeds", Target::Scene) {
        let text = String::from_utf8(data).unwrap();
        let (scene, sets) = text.split_once('\0').unwrap_or((&text, ""));
        let sets: Vec<String> = sets.lines().map(str::to_string).collect();
        runup_scene::parse(scene, &name, &sets, None).unwrap();
    }
}
