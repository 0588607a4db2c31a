//! The run's MCAP log: particles as `foxglove.PointCloud`, terrain and wave-maker as
//! `foxglove.SceneUpdate`, diagnostics as JSON; to a file or to a non-seekable stream.
//!
//! The log is split by concept: `channel` the channels and the output, `writer` opening,
//! flushing and finishing the log (and [`OutputSink`]), `scene` the point clouds and scene
//! updates, `samples` the JSON samples, `inundation` the inundation grid and `schemas` the JSON
//! schemas of the JSON topics.

mod channel;
mod inundation;
mod samples;
mod scene;
mod schemas;
mod writer;

#[cfg(test)]
mod tests;

use crate::points::PointLayout;
use crate::scenery::{PistonBox, TerrainMesh};
#[cfg(doc)]
use crate::OutputSink;
use channel::{Channel, Channels, Out};
use foxglove::messages::PointCloud;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Topic of the moving particles (fluid and piston), one `foxglove.PointCloud` per frame.
pub const TOPIC_PARTICLES: &str = "/particles";
/// Topic of the static boundary particles (terrain, walls), one `foxglove.PointCloud`, sent
/// once with the first frame (they never move).
pub const TOPIC_BOUNDARY: &str = "/boundary";
/// Topic of the terrain mesh, one `foxglove.SceneUpdate` sent with the first frame.
pub const TOPIC_TERRAIN: &str = "/terrain";
/// Topic of the wave-maker, a `foxglove.SceneUpdate` with one box per frame.
pub const TOPIC_WAVEMAKER: &str = "/wavemaker";
/// Topic of the diagnostics records, JSON.
pub const TOPIC_DIAGNOSTICS: &str = "/diagnostics";
/// Name of the JSON schema of the `/diagnostics` messages.
pub const DIAGNOSTICS_SCHEMA_NAME: &str = "runup.Diagnostics";
/// Topic of the wave gauges, JSON: `{"sim_time": t, "NAME": {"eta", "depth", "u", "v"}, ...}`.
pub const TOPIC_GAUGES: &str = "/gauges";
/// Name of the JSON schema of the `/gauges` messages.
pub const GAUGES_SCHEMA_NAME: &str = "runup.Gauges";
/// Prefix of the point probes' topics, `/probes/NAME`, JSON: `{"sim_time": t, COLUMN: value
/// or null (dry), ...}` with the probe's columns (`p`; `vx`, `vy`, `vz`; `eta_0`, …).
pub const TOPIC_PROBES: &str = "/probes/";
/// Prefix of the JSON schema names of the probes' messages: `runup.Probe.NAME`.
pub const PROBE_SCHEMA_PREFIX: &str = "runup.Probe.";
/// Prefix of the fixed solids' loads topics, `/loads/NAME`, JSON: `{"sim_time": t, "fx", "fy",
/// "fz" [N], "mx", "my", "mz" [N m]}` (pressure only; in 2D per metre of width; moments about
/// the reference point named in the schema's description and in `loads_NAME_ref.csv`).
pub const TOPIC_LOADS: &str = "/loads/";
/// Prefix of the JSON schema names of the loads' messages: `runup.Load.NAME`.
pub const LOAD_SCHEMA_PREFIX: &str = "runup.Load.";
/// Topic of the inundation maps, one `foxglove.Grid` at the end of the run.
pub const TOPIC_INUNDATION: &str = "/inundation";
/// Float32 layers of the `/inundation` grid, in byte order within a cell.
pub const INUNDATION_FIELDS: [&str; 5] =
    ["max_depth", "max_speed", "arrival", "time_wet", "ground"];
/// Frame of reference of every message (the scene's local metric frame).
pub const FRAME_ID: &str = "world";
/// Name of the metadata record holding the scene, the code version and the log format.
pub const METADATA_NAME: &str = "runup";
/// Key of the `runup` metadata record holding, in a resumed run's log (`run-from-STEP.mcap`),
/// the step of the checkpoint it continues; the log holds only messages after that step.
pub const METADATA_RESUME_STEP: &str = "resume_step";
/// Key of the `runup` metadata record holding, in a resumed run's log, the simulated time of
/// the checkpoint it continues \[s\] (shortest text that parses back to the same `f64`).
pub const METADATA_RESUME_TIME: &str = "resume_time";
/// Version of runup's log layout (topics, schemas, point fields), in the metadata record under
/// `log_format`. The frame stream (`runup run --frames -`) is the same layout.
pub const LOG_FORMAT_VERSION: &str = "1";

/// Bytes per point with the default fields ([`PointLayout::default`]), unpadded:
///
/// | offset | field      | type    | meaning                            |
/// |-------:|------------|---------|------------------------------------|
/// |      0 | `x`        | FLOAT32 | position (m) in the local frame    |
/// |      4 | `y`        | FLOAT32 |                                    |
/// |      8 | `z`        | FLOAT32 |                                    |
/// |     12 | `speed`    | FLOAT32 | \|v\| (m/s)                        |
/// |     16 | `pressure` | FLOAT32 | pressure (Pa)                      |
/// |     20 | `density`  | FLOAT32 | density (kg/m³)                    |
/// |     24 | `kind`     | UINT8   | 0 fluid, 1 boundary, 2 piston      |
///
/// All little-endian. The stride is 25, not padded to 28: readers decode fields by byte offset
/// and need no alignment, and the files are 11 % smaller. `output.fields` chooses others.
pub const POINT_STRIDE: u32 = 25;

/// Simulated time in seconds as MCAP nanoseconds: `round(time · 1e9)`. Negative times and NaN
/// give 0; times beyond ~584 years saturate.
pub fn sim_time_nanos(time: f64) -> u64 {
    // `as` saturates and maps NaN to 0, which is what we want here.
    (time * 1e9).round() as u64
}

/// How to open an [`McapLog`].
#[derive(Debug, Clone, Default)]
pub struct McapOptions {
    /// The scene file's TOML text, stored in the `runup` metadata record under `scene`.
    pub scene_text: String,
    /// The program's version (e.g. crate version and git revision), stored under `code_version`.
    pub code_version: String,
    /// Target uncompressed chunk size in bytes; `None` uses the mcap crate's default (1 MiB).
    pub chunk_size: Option<u64>,
    /// zstd level; 0 is zstd's default (3).
    pub level: u32,
    /// zstd worker threads; 0 compresses on the caller's thread.
    pub compression_threads: u32,
    /// Per-point fields of `/particles` and `/boundary`.
    pub layout: PointLayout,
    /// The terrain mesh for `/terrain` (none: no such topic).
    pub terrain: Option<TerrainMesh>,
    /// The wave-maker's box for `/wavemaker` (none: no such topic).
    pub piston: Option<PistonBox>,
    /// For a resumed run: the step and simulated time \[s\] of the checkpoint it continues,
    /// stored under [`METADATA_RESUME_STEP`] and [`METADATA_RESUME_TIME`].
    pub resumed_from: Option<(u64, f64)>,
}

/// Counts of what an [`McapLog`] wrote.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct McapStats {
    /// `/particles` messages written.
    pub frames: u64,
    /// `/diagnostics` messages written.
    pub diagnostics: u64,
    /// Bytes of the finished log (0 until finished).
    pub bytes: u64,
}

/// The run's MCAP log, written as the run goes.
///
/// Chunked, zstd-compressed, with message, chunk and metadata indexes and statistics in the
/// summary (the mcap crate's defaults). Topics:
/// - [`TOPIC_PARTICLES`]: `foxglove.PointCloud` (protobuf) of the fluid and piston particles,
///   every frame; fields x, y, z and those of [`McapOptions::layout`].
/// - [`TOPIC_BOUNDARY`]: the same for the fixed boundary particles, once (they never move).
/// - [`TOPIC_TERRAIN`]: `foxglove.SceneUpdate` with the terrain as one
///   `TriangleListPrimitive`, once, if [`McapOptions::terrain`] is set.
/// - [`TOPIC_WAVEMAKER`]: `foxglove.SceneUpdate` with the piston as a `CubePrimitive` at its
///   displacement, every frame, if [`McapOptions::piston`] is set.
/// - [`TOPIC_DIAGNOSTICS`]: JSON with a JSON schema named [`DIAGNOSTICS_SCHEMA_NAME`].
///
/// Every message is in frame [`FRAME_ID`] with log time = publish time = [`sim_time_nanos`] of
/// its simulated time and a sequence number counted per channel from 0. A metadata record
/// named [`METADATA_NAME`] holds the scene text, code version and [`LOG_FORMAT_VERSION`].
///
/// Chunks are compressed as they are written, on the caller's thread unless
/// [`McapOptions::compression_threads`] says otherwise, and streamed out: memory use is one
/// chunk plus one frame, not the log.
///
/// Call [`finish`](Self::finish) (or [`OutputSink::finish`]) to write the summary and footer
/// and see errors. If the log is dropped unfinished, the mcap writer still writes the summary
/// and footer on drop, ignoring errors; if the process dies instead, the file holds every chunk
/// completed before the death, which `runup info` and `runup export` read.
/// [`flush`](Self::flush) closes the current chunk early, and [`OutputSink::sync`] also syncs
/// the file to disk (the pipeline does so at every checkpoint). A stream log
/// ([`McapLog::stream`]) closes a chunk after every frame, so a reader sees each frame as soon
/// as it is made.
pub struct McapLog {
    path: PathBuf,
    /// `None` once finished through [`OutputSink::finish`].
    writer: Option<mcap::Writer<Out>>,
    /// The file again (a second handle), to sync it while the writer owns the first; `None`
    /// for a stream.
    sync_file: Option<std::fs::File>,
    ch: Channels,
    layout: PointLayout,
    terrain: Option<TerrainMesh>,
    piston: Option<PistonBox>,
    first_frame_written: bool,
    /// End a chunk after every frame (streams).
    flush_frames: bool,
    /// Registered with the first gauge sample (its schema names the gauges).
    gauges: Option<Channel>,
    /// Registered with the inundation maps.
    inundation: Option<Channel>,
    /// The probes' channels by name, each registered with its first sample.
    probes: BTreeMap<String, Channel>,
    /// The solids' loads channels by name, each registered with its first sample.
    loads: BTreeMap<String, Channel>,
    /// Message template: fields, frame and pose set once, the timestamp per frame; its `data`
    /// stays empty (the points are packed straight into `encoded`).
    cloud: PointCloud,
    /// Encoded message, reused across messages.
    encoded: Vec<u8>,
    stats: McapStats,
}

impl std::fmt::Debug for McapLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapLog")
            .field("path", &self.path)
            .field("finished", &self.writer.is_none())
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}
