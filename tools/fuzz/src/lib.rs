//! The bodies of runup's fuzz targets: each hands arbitrary bytes to one of the readers a user
//! can point at a file (the scene parser, every DEM reader, the checkpoint reader, the MCAP
//! reader behind `runup info` and `runup export`). Errors are the expected answer; a panic, an
//! abort or a runaway allocation is a bug.
//!
//! The targets in `fuzz_targets/` are one line each, calling [`run`] with their [`Target`];
//! the same functions replay the seed corpora and every input that once crashed
//! (`regressions/`) in this crate's `cargo test`, on stable, without libFuzzer.

use std::path::Path;

use runup_dem::{CrsChoice, DemConfig, Elevation, Format};

/// The fuzz targets, one per reader (the names of the binaries in `fuzz_targets/`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// `runup_scene::parse` on TOML text; after a NUL byte, `--set` overrides, one a line.
    Scene,
    /// The ESRI ASCII reader, then the `[dem]` preparation; the text also as a `.prj`.
    DemAsc,
    /// The XYZ (and GeoClaw topotype 1) reader, then the preparation.
    DemXyz,
    /// The GeoClaw topotype 2/3 reader, then the preparation.
    DemGeoclaw,
    /// The SRTM `.hgt` reader: the bytes as a tile named `N42E139.hgt`, and the text as a
    /// tile's name. (A tile of the right size is a fixed array in which every 2-byte value is
    /// an elevation or the void: only its size and its name can be wrong, so the fuzzer does
    /// not spend 3 MB a run on whole tiles; the crate's tests read one.)
    DemHgt,
    /// The GeoTIFF reader, then the preparation.
    DemGeotiff,
    /// `runup_writers::decode_checkpoint` on a whole file (magic, version, checksum, body).
    Checkpoint,
    /// The checkpoint body decoder: the bytes are a body, framed here as a valid file (header,
    /// checksum, zstd), so mutations reach the layout past the checksum.
    CheckpointBody,
    /// `runup_writers::log_info` (`runup info`).
    McapInfo,
    /// `runup_writers::read_frames` on both point-cloud topics (`runup export`).
    McapFrames,
}

impl Target {
    /// Every target, in the order `.ci/run` runs them.
    pub const ALL: [Target; 10] = [
        Target::Scene,
        Target::DemAsc,
        Target::DemXyz,
        Target::DemGeoclaw,
        Target::DemHgt,
        Target::DemGeotiff,
        Target::Checkpoint,
        Target::CheckpointBody,
        Target::McapInfo,
        Target::McapFrames,
    ];

    /// The target's name: its binary and its folders under `seeds/` and `regressions/`.
    pub fn name(self) -> &'static str {
        match self {
            Target::Scene => "scene",
            Target::DemAsc => "dem_asc",
            Target::DemXyz => "dem_xyz",
            Target::DemGeoclaw => "dem_geoclaw",
            Target::DemHgt => "dem_hgt",
            Target::DemGeotiff => "dem_geotiff",
            Target::Checkpoint => "checkpoint",
            Target::CheckpointBody => "checkpoint_body",
            Target::McapInfo => "mcap_info",
            Target::McapFrames => "mcap_frames",
        }
    }
}

/// Runs `target`'s reader on `data`. Returns normally whatever the reader answers; panics only
/// where the reader does.
pub fn run(target: Target, data: &[u8]) {
    match target {
        Target::Scene => scene(data),
        Target::DemAsc => {
            dem(data, Format::Asc);
            let _ = runup_dem::crs_of_prj(&String::from_utf8_lossy(data));
        }
        Target::DemXyz => dem(data, Format::Xyz),
        Target::DemGeoclaw => dem(data, Format::Tt3),
        Target::DemHgt => hgt(data),
        Target::DemGeotiff => dem(data, Format::Tif),
        Target::Checkpoint => {
            let _ = runup_writers::decode_checkpoint(data, Path::new("fuzz.runup"));
        }
        Target::CheckpointBody => {
            let file = checkpoint_file(data);
            let _ = runup_writers::decode_checkpoint(&file, Path::new("fuzz.runup"));
        }
        Target::McapInfo => {
            let _ = runup_writers::log_info(data, Path::new("fuzz.mcap"));
        }
        Target::McapFrames => {
            for topic in [
                runup_writers::TOPIC_BOUNDARY,
                runup_writers::TOPIC_PARTICLES,
            ] {
                let mut points = 0usize;
                let _ = runup_writers::read_frames(data, Path::new("fuzz.mcap"), topic, |f| {
                    points += f.points.len();
                    Ok::<(), String>(())
                });
            }
        }
    }
}

/// The scene parser with its `--set` overrides. Relative paths are anchored at no folder
/// (the built-in DEM), so nothing is read from disk.
fn scene(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let (scene, sets) = text.split_once('\0').unwrap_or((&text, ""));
    let sets: Vec<String> = sets.lines().map(str::to_string).collect();
    if let Ok((_, canonical)) = runup_scene::parse(scene, "fuzz.toml", &sets, None) {
        let _ = runup_scene::scene_hash(&canonical);
    }
}

/// A DEM reader on the bytes, then what a scene's `[dem]` does with the grid under each
/// choice of `dem.crs` (into the local frame, resampling).
fn dem(data: &[u8], format: Format) {
    let Ok(grid) = runup_dem::parse_grid(data, format, Some(-9999.0), "fuzz") else {
        return;
    };
    for crs in [CrsChoice::Auto, CrsChoice::Projected, CrsChoice::Geographic] {
        let _ = runup_dem::prepare(grid.clone(), &dem_config(crs));
    }
}

/// The `[dem]` section with every default but `crs`.
fn dem_config(crs: CrsChoice) -> DemConfig {
    DemConfig {
        path: "fuzz".into(),
        vertical_offset: 0.0,
        elevation: Elevation::Up,
        format: None,
        crs,
        nodata: None,
        spacing: None,
        crop: None,
        projection_centre: None,
    }
}

fn hgt(data: &[u8]) {
    let _ = runup_dem::parse_hgt(data, "N42E139.hgt");
    let name: String = String::from_utf8_lossy(data).chars().take(64).collect();
    let _ = runup_dem::parse_hgt(&[0, 0], &name);
}

/// A checkpoint file holding `body`: magic, format version (4), length, CRC-32 and the zstd
/// frame (level 1), as `runup_writers::encode_checkpoint` lays it out.
pub fn checkpoint_file(body: &[u8]) -> Vec<u8> {
    let mut out = runup_writers::MAGIC.to_vec();
    out.extend_from_slice(&runup_writers::FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(body).to_le_bytes());
    out.extend_from_slice(&zstd::bulk::compress(body, 1).expect("zstd compresses any bytes"));
    out
}

/// The body of a checkpoint file written by `runup_writers::encode_checkpoint` (the seeds of
/// [`Target::CheckpointBody`]); version 3 files (an 8-byte checksum) too.
pub fn checkpoint_body(file: &[u8]) -> Vec<u8> {
    let version = u32::from_le_bytes(file[8..12].try_into().expect("4 bytes"));
    let header = if version == 3 { 28 } else { 24 };
    let len = u64::from_le_bytes(file[12..20].try_into().expect("8 bytes"));
    zstd::bulk::decompress(&file[header..], len as usize).expect("a valid checkpoint")
}
