//! The run's MCAP log: particles as `foxglove.PointCloud`, terrain and wave-maker as
//! `foxglove.SceneUpdate`, diagnostics as JSON; to a file or to a non-seekable stream.

use crate::columns::{ColumnType, COLUMNS, DT_LIMITS};
use crate::points::PointLayout;
use crate::scenery::{PistonBox, TerrainMesh};
use crate::{OutputSink, WriteError};
use foxglove::bytes::{BufMut, Bytes, BytesMut};
use foxglove::messages::packed_element_field::NumericType;
use foxglove::messages::{
    Color, CubePrimitive, Grid, KeyValuePair, PackedElementField, Point3, PointCloud, Pose,
    Quaternion, SceneEntity, SceneUpdate, Timestamp, TriangleListPrimitive, Vector2, Vector3,
};
use foxglove::Encode;
use mcap::records::{MessageHeader, Metadata};
use mcap::write::NoSeek;
use runup_state::{
    DiagnosticsRecord, GaugeSample, InundationMaps, Kind, LoadSample, ProbeSample, Snapshot,
};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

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

/// Which per-name channels a sample goes to.
#[derive(Clone, Copy)]
enum Named {
    /// `/probes/NAME`.
    Probe,
    /// `/loads/NAME`.
    Load,
}

/// A channel id and the sequence number of its next message.
#[derive(Debug, Clone, Copy)]
struct Channel {
    id: u16,
    next_sequence: u32,
}

impl Channel {
    /// Registers a channel without channel metadata.
    fn add(
        writer: &mut mcap::Writer<Out>,
        schema_id: u16,
        topic: &str,
        message_encoding: &str,
    ) -> mcap::McapResult<Self> {
        let id = writer.add_channel(schema_id, topic, message_encoding, &BTreeMap::new())?;
        Ok(Self {
            id,
            next_sequence: 0,
        })
    }

    /// Header of the next message at `time`: log time = publish time = simulated time in ns.
    /// Sequence numbers count from 0 per channel.
    fn next_header(&mut self, time: f64) -> MessageHeader {
        let ns = sim_time_nanos(time);
        let sequence = self.next_sequence;
        self.next_sequence = self.next_sequence.wrapping_add(1);
        MessageHeader {
            channel_id: self.id,
            sequence,
            log_time: ns,
            publish_time: ns,
        }
    }
}

/// Where the log goes: a file (seekable) or a stream such as stdout (never seeked).
enum Out {
    File(BufWriter<File>),
    Stream(NoSeek<BufWriter<Box<dyn Write + Send>>>),
}

impl Write for Out {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self {
            Out::File(f) => f.write(buf),
            Out::Stream(s) => s.write(buf),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match self {
            Out::File(f) => f.flush(),
            Out::Stream(s) => s.flush(),
        }
    }
}

impl Seek for Out {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        match self {
            Out::File(f) => f.seek(pos),
            Out::Stream(s) => s.seek(pos),
        }
    }
}

/// The channels of one log.
#[derive(Debug, Clone, Copy)]
struct Channels {
    particles: Channel,
    boundary: Channel,
    diagnostics: Channel,
    terrain: Option<Channel>,
    wavemaker: Option<Channel>,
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
/// [`flush`](Self::flush) closes the current chunk early. A stream log
/// ([`McapLog::stream`]) closes a chunk after every frame, so a reader sees each frame as soon
/// as it is made.
pub struct McapLog {
    path: PathBuf,
    /// `None` once finished through [`OutputSink::finish`].
    writer: Option<mcap::Writer<Out>>,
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
    /// Message template: fields, frame and pose set once; timestamp and data per frame.
    cloud: PointCloud,
    /// Packed points, reused across frames (its allocation is reclaimed once `cloud.data`, the
    /// frozen view of it, is dropped).
    points: BytesMut,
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

impl McapLog {
    /// Creates (or truncates) the log at `path`, registers its schemas and channels and writes
    /// the `runup` metadata record.
    pub fn create(path: impl AsRef<Path>, opts: &McapOptions) -> Result<Self, WriteError> {
        let path = path.as_ref().to_path_buf();
        let file = File::create(&path).map_err(|e| WriteError::io(&path, e))?;
        Self::open(path, Out::File(BufWriter::new(file)), false, opts)
    }

    /// Writes the log to a stream that cannot seek (stdout, a pipe, a socket): the same
    /// records as a file log, with a chunk closed and flushed after every frame. `name` names
    /// the stream in errors (e.g. `<stdout>`).
    pub fn stream(
        out: Box<dyn Write + Send>,
        name: &str,
        opts: &McapOptions,
    ) -> Result<Self, WriteError> {
        let out = Out::Stream(NoSeek::new(BufWriter::with_capacity(1 << 16, out)));
        Self::open(PathBuf::from(name), out, true, opts)
    }

    fn open(path: PathBuf, out: Out, stream: bool, opts: &McapOptions) -> Result<Self, WriteError> {
        let mcap_err = |source| WriteError::Mcap {
            path: path.clone(),
            source,
        };
        let mut write_options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_threads(opts.compression_threads)
            .disable_seeking(stream)
            .library(format!("runup {}", opts.code_version))
            .chunk_size(Some(
                opts.chunk_size
                    .unwrap_or(mcap::WriteOptions::DEFAULT_CHUNK_SIZE),
            ));
        if opts.level > 0 {
            write_options = write_options.compression_level(opts.level);
        }
        let mut writer = write_options.create(out).map_err(mcap_err)?;
        // Metadata first: a metadata record ends the open chunk, and schemas and channels go
        // into chunks, so written later it would leave a chunk without messages.
        writer
            .write_metadata(&Metadata {
                name: METADATA_NAME.to_string(),
                metadata: BTreeMap::from([
                    ("scene".to_string(), opts.scene_text.clone()),
                    ("code_version".to_string(), opts.code_version.clone()),
                    ("log_format".to_string(), LOG_FORMAT_VERSION.to_string()),
                ]),
            })
            .map_err(mcap_err)?;

        let cloud_schema =
            PointCloud::get_schema().expect("foxglove.PointCloud has a protobuf schema");
        let cloud_schema_id = writer
            .add_schema(
                &cloud_schema.name,
                &cloud_schema.encoding,
                &cloud_schema.data,
            )
            .map_err(mcap_err)?;
        let encoding = PointCloud::get_message_encoding();
        let particles = Channel::add(&mut writer, cloud_schema_id, TOPIC_PARTICLES, &encoding)
            .map_err(mcap_err)?;
        let boundary = Channel::add(&mut writer, cloud_schema_id, TOPIC_BOUNDARY, &encoding)
            .map_err(mcap_err)?;
        let (terrain, wavemaker) = if opts.terrain.is_some() || opts.piston.is_some() {
            let s = SceneUpdate::get_schema().expect("foxglove.SceneUpdate has a schema");
            let id = writer
                .add_schema(&s.name, &s.encoding, &s.data)
                .map_err(mcap_err)?;
            let enc = SceneUpdate::get_message_encoding();
            let mut add = |on: bool, topic| {
                on.then(|| Channel::add(&mut writer, id, topic, &enc))
                    .transpose()
            };
            (
                add(opts.terrain.is_some(), TOPIC_TERRAIN).map_err(mcap_err)?,
                add(opts.piston.is_some(), TOPIC_WAVEMAKER).map_err(mcap_err)?,
            )
        } else {
            (None, None)
        };
        let schema = diagnostics_json_schema().to_string();
        let diagnostics_schema_id = writer
            .add_schema(DIAGNOSTICS_SCHEMA_NAME, "jsonschema", schema.as_bytes())
            .map_err(mcap_err)?;
        let diagnostics = Channel::add(
            &mut writer,
            diagnostics_schema_id,
            TOPIC_DIAGNOSTICS,
            "json",
        )
        .map_err(mcap_err)?;

        Ok(Self {
            path,
            writer: Some(writer),
            ch: Channels {
                particles,
                boundary,
                diagnostics,
                terrain,
                wavemaker,
            },
            cloud: cloud_template(&opts.layout),
            layout: opts.layout.clone(),
            terrain: opts.terrain.clone(),
            piston: opts.piston,
            first_frame_written: false,
            flush_frames: stream,
            gauges: None,
            probes: BTreeMap::new(),
            loads: BTreeMap::new(),
            inundation: None,
            points: BytesMut::new(),
            encoded: Vec::new(),
            stats: McapStats::default(),
        })
    }

    /// Writes the snapshot's [`Kind::Boundary`] particles (static terrain and walls) to
    /// [`TOPIC_BOUNDARY`], at the snapshot's time. Meant to be called once, before the first
    /// frame; [`OutputSink::frame`] does so itself.
    pub fn write_boundary(&mut self, snap: &Snapshot) -> Result<(), WriteError> {
        let mut channel = self.ch.boundary;
        self.write_cloud(&mut channel, snap, |k| k == Kind::Boundary)?;
        self.ch.boundary = channel;
        Ok(())
    }

    /// Writes the terrain mesh to [`TOPIC_TERRAIN`] at `time` (nothing without a mesh).
    pub fn write_terrain(&mut self, time: f64) -> Result<(), WriteError> {
        let (Some(mesh), Some(mut channel)) = (&self.terrain, self.ch.terrain) else {
            return Ok(());
        };
        let tri = TriangleListPrimitive {
            pose: Some(identity_pose()),
            points: mesh
                .points
                .iter()
                .map(|p| Point3 {
                    x: p[0],
                    y: p[1],
                    z: p[2],
                })
                .collect(),
            color: None,
            colors: mesh
                .colors
                .iter()
                .map(|c| Color {
                    r: c[0],
                    g: c[1],
                    b: c[2],
                    a: c[3],
                })
                .collect(),
            indices: mesh.indices.clone(),
        };
        let mut entity = entity("terrain", time);
        entity.metadata.push(KeyValuePair {
            key: "dem_step".into(),
            value: mesh.step.to_string(),
        });
        entity.triangles.push(tri);
        self.encode_scene(entity)?;
        let header = channel.next_header(time);
        self.write_message(&header)?;
        self.ch.terrain = Some(channel);
        Ok(())
    }

    /// Writes the wave-maker box at the snapshot's piston displacement to [`TOPIC_WAVEMAKER`]
    /// (nothing without a wave-maker).
    pub fn write_wavemaker(&mut self, snap: &Snapshot) -> Result<(), WriteError> {
        let (Some(b), Some(mut channel)) = (self.piston, self.ch.wavemaker) else {
            return Ok(());
        };
        let c = b.centre_at(snap.piston_displacement);
        let (s, w) = (0.5 * b.yaw()).sin_cos();
        let mut e = entity("wavemaker", snap.time);
        e.metadata = vec![
            KeyValuePair {
                key: "displacement_m".into(),
                value: format!("{}", snap.piston_displacement),
            },
            KeyValuePair {
                key: "velocity_m_s".into(),
                value: format!("{}", snap.piston_velocity),
            },
        ];
        e.cubes.push(CubePrimitive {
            pose: Some(Pose {
                position: Some(Vector3 {
                    x: c[0],
                    y: c[1],
                    z: c[2],
                }),
                orientation: Some(Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: s,
                    w,
                }),
            }),
            size: Some(Vector3 {
                x: b.size[0],
                y: b.size[1],
                z: b.size[2],
            }),
            color: Some(Color {
                r: 1.0,
                g: 0.55,
                b: 0.1,
                a: 0.8,
            }),
        });
        self.encode_scene(e)?;
        let header = channel.next_header(snap.time);
        self.write_message(&header)?;
        self.ch.wavemaker = Some(channel);
        Ok(())
    }

    /// Writes the snapshot's fluid and piston particles to [`TOPIC_PARTICLES`].
    pub fn write_frame(&mut self, snap: &Snapshot) -> Result<(), WriteError> {
        let mut channel = self.ch.particles;
        self.write_cloud(&mut channel, snap, |k| k != Kind::Boundary)?;
        self.ch.particles = channel;
        self.stats.frames += 1;
        Ok(())
    }

    /// Writes one diagnostics record to [`TOPIC_DIAGNOSTICS`] as JSON, at its `sim_time`.
    pub fn write_diagnostics(&mut self, rec: &DiagnosticsRecord) -> Result<(), WriteError> {
        self.encoded.clear();
        serde_json::to_writer(&mut self.encoded, rec).map_err(|source| WriteError::Json {
            path: self.path.clone(),
            source,
        })?;
        let header = self.ch.diagnostics.next_header(rec.sim_time);
        self.write_message(&header)?;
        self.stats.diagnostics += 1;
        Ok(())
    }

    /// Writes one gauge sample to [`TOPIC_GAUGES`] as JSON, at its `sim_time`; the channel and
    /// its JSON schema (one object per gauge name) are registered with the first sample.
    /// A dry gauge's `eta` is written as `null`.
    pub fn write_gauges(&mut self, g: &GaugeSample) -> Result<(), WriteError> {
        let path = self.path.clone();
        let mcap_err = |source| WriteError::Mcap {
            path: path.clone(),
            source,
        };
        if self.gauges.is_none() {
            let schema = gauges_json_schema(g).to_string();
            let writer = self
                .writer
                .as_mut()
                .ok_or_else(|| WriteError::Finished { path: path.clone() })?;
            let id = writer
                .add_schema(GAUGES_SCHEMA_NAME, "jsonschema", schema.as_bytes())
                .map_err(mcap_err)?;
            self.gauges = Some(Channel::add(writer, id, TOPIC_GAUGES, "json").map_err(mcap_err)?);
        }
        let mut obj = serde_json::Map::new();
        obj.insert("sim_time".into(), g.sim_time.into());
        for r in &g.readings {
            obj.insert(
                r.name.clone(),
                serde_json::json!({ "eta": r.eta, "depth": r.depth, "u": r.u, "v": r.v }),
            );
        }
        self.encoded.clear();
        serde_json::to_writer(&mut self.encoded, &obj).map_err(|source| WriteError::Json {
            path: self.path.clone(),
            source,
        })?;
        let mut channel = self.gauges.expect("registered above");
        let header = channel.next_header(g.sim_time);
        self.gauges = Some(channel);
        self.write_message(&header)
    }

    /// Writes one probe sample to `/probes/NAME` ([`TOPIC_PROBES`]) as JSON at its `sim_time`:
    /// `sim_time` and one number per column, `null` where dry. The channel and its JSON schema
    /// (`runup.Probe.NAME`, naming the columns) are registered with the probe's first sample.
    pub fn write_probe(&mut self, s: &ProbeSample) -> Result<(), WriteError> {
        let values = s
            .columns
            .iter()
            .map(String::as_str)
            .zip(s.values.iter().copied());
        self.write_named(
            Named::Probe,
            &s.name,
            s.sim_time,
            || probe_json_schema(s).to_string(),
            values,
        )
    }

    /// Writes one load sample to `/loads/NAME` ([`TOPIC_LOADS`]) as JSON at its `sim_time`:
    /// `sim_time`, `fx`, `fy`, `fz`, `mx`, `my`, `mz` (a non-finite value, which a healthy run
    /// never has, is `null`). The channel and its JSON schema (`runup.Load.NAME`, whose
    /// description names the reference point) are registered with the solid's first sample.
    pub fn write_load(&mut self, s: &LoadSample) -> Result<(), WriteError> {
        let values = LOAD_COLUMNS
            .iter()
            .copied()
            .zip(s.force.iter().chain(&s.moment).copied());
        self.write_named(
            Named::Load,
            &s.name,
            s.sim_time,
            || load_json_schema(s).to_string(),
            values,
        )
    }

    /// Writes `{sim_time, column: value, ...}` (non-finite values as `null`) to the channel of
    /// `name` among the probes' or the loads', registering it and its JSON schema (`schema()`)
    /// with the first sample.
    fn write_named<'a>(
        &mut self,
        kind: Named,
        name: &str,
        sim_time: f64,
        schema: impl FnOnce() -> String,
        values: impl Iterator<Item = (&'a str, f64)>,
    ) -> Result<(), WriteError> {
        let path = self.path.clone();
        let mcap_err = |source| WriteError::Mcap {
            path: path.clone(),
            source,
        };
        let (channels, schema_prefix, topic_prefix) = match kind {
            Named::Probe => (&mut self.probes, PROBE_SCHEMA_PREFIX, TOPIC_PROBES),
            Named::Load => (&mut self.loads, LOAD_SCHEMA_PREFIX, TOPIC_LOADS),
        };
        if !channels.contains_key(name) {
            let writer = self
                .writer
                .as_mut()
                .ok_or_else(|| WriteError::Finished { path: path.clone() })?;
            let id = writer
                .add_schema(
                    &format!("{schema_prefix}{name}"),
                    "jsonschema",
                    schema().as_bytes(),
                )
                .map_err(mcap_err)?;
            let topic = format!("{topic_prefix}{name}");
            let channel = Channel::add(writer, id, &topic, "json").map_err(mcap_err)?;
            channels.insert(name.to_string(), channel);
        }
        let header = channels
            .get_mut(name)
            .expect("registered above")
            .next_header(sim_time);
        let mut obj = serde_json::Map::new();
        obj.insert("sim_time".into(), sim_time.into());
        for (c, v) in values {
            let v = if v.is_finite() {
                serde_json::Value::from(v)
            } else {
                serde_json::Value::Null
            };
            obj.insert(c.into(), v);
        }
        self.encoded.clear();
        serde_json::to_writer(&mut self.encoded, &obj).map_err(|source| WriteError::Json {
            path: self.path.clone(),
            source,
        })?;
        self.write_message(&header)
    }

    /// Writes the inundation maps to [`TOPIC_INUNDATION`] as a `foxglove.Grid` (float32
    /// layers [`INUNDATION_FIELDS`], NaN where not land or never wet) in the local frame, its
    /// corner at the grid's lower-left corner, at the maps' `sim_time`.
    pub fn write_inundation(&mut self, m: &InundationMaps) -> Result<(), WriteError> {
        let path = self.path.clone();
        let mcap_err = |source| WriteError::Mcap {
            path: path.clone(),
            source,
        };
        if self.inundation.is_none() {
            let schema = Grid::get_schema().expect("foxglove.Grid has a protobuf schema");
            let writer = self
                .writer
                .as_mut()
                .ok_or_else(|| WriteError::Finished { path: path.clone() })?;
            let id = writer
                .add_schema(&schema.name, &schema.encoding, &schema.data)
                .map_err(mcap_err)?;
            let encoding = Grid::get_message_encoding();
            self.inundation =
                Some(Channel::add(writer, id, TOPIC_INUNDATION, &encoding).map_err(mcap_err)?);
        }
        let n = m.ncols * m.nrows;
        let stride = 4 * INUNDATION_FIELDS.len();
        let mut data = BytesMut::with_capacity(n * stride);
        for k in 0..n {
            for v in [
                m.max_depth[k],
                m.max_speed[k],
                m.arrival[k],
                m.time_wet[k],
                m.ground[k],
            ] {
                data.put_f32_le(v as f32);
            }
        }
        let grid = Grid {
            timestamp: Some(timestamp(sim_time_nanos(m.sim_time))),
            frame_id: FRAME_ID.to_string(),
            pose: Some(Pose {
                position: Some(Vector3 {
                    x: m.x0 - m.cell / 2.0,
                    y: m.y0 - m.cell / 2.0,
                    z: 0.0,
                }),
                orientation: Some(Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                    w: 1.0,
                }),
            }),
            column_count: m.ncols as u32,
            cell_size: Some(Vector2 {
                x: m.cell,
                y: m.cell,
            }),
            row_stride: (stride * m.ncols) as u32,
            cell_stride: stride as u32,
            fields: INUNDATION_FIELDS
                .iter()
                .enumerate()
                .map(|(i, name)| PackedElementField {
                    name: name.to_string(),
                    offset: (4 * i) as u32,
                    r#type: NumericType::Float32 as i32,
                })
                .collect(),
            data: data.freeze(),
        };
        self.encoded.clear();
        grid.encode(&mut self.encoded)
            .map_err(|source| WriteError::Protobuf {
                path: self.path.clone(),
                source,
            })?;
        let mut channel = self.inundation.expect("registered above");
        let header = channel.next_header(m.sim_time);
        self.inundation = Some(channel);
        self.write_message(&header)
    }

    /// Ends the current chunk and flushes it to the OS, so that a crash after this loses
    /// nothing written before it. Chunks end on their own at the chunk size; call this only
    /// where that matters (e.g. at a checkpoint), as small chunks compress worse.
    pub fn flush(&mut self) -> Result<(), WriteError> {
        let path = &self.path;
        let writer = self
            .writer
            .as_mut()
            .ok_or_else(|| WriteError::Finished { path: path.clone() })?;
        writer.flush().map_err(|source| WriteError::Mcap {
            path: path.clone(),
            source,
        })
    }

    /// Writes the summary section and footer, flushes (and for files fsyncs) the output, and
    /// returns what was written.
    pub fn finish(mut self) -> Result<McapStats, WriteError> {
        self.finish_in_place()?;
        Ok(self.stats)
    }

    /// What was written so far; `bytes` is set once finished.
    pub fn stats(&self) -> McapStats {
        self.stats
    }

    /// The file being written (or the stream's name).
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn finish_in_place(&mut self) -> Result<(), WriteError> {
        let Some(mut writer) = self.writer.take() else {
            return Ok(());
        };
        let path = &self.path;
        writer.finish().map_err(|source| WriteError::Mcap {
            path: path.clone(),
            source,
        })?;
        match writer.into_inner() {
            Out::File(f) => {
                let file = f
                    .into_inner()
                    .map_err(|e| WriteError::io(path, e.into_error()))?;
                file.sync_all().map_err(|e| WriteError::io(path, e))?;
                self.stats.bytes = file.metadata().map_err(|e| WriteError::io(path, e))?.len();
            }
            Out::Stream(mut s) => {
                s.flush().map_err(|e| WriteError::io(path, e))?;
                self.stats.bytes = s.stream_position().map_err(|e| WriteError::io(path, e))?;
            }
        }
        Ok(())
    }

    /// Packs the particles whose kind passes `keep` into a point cloud at the snapshot's time and
    /// writes it to `channel`.
    fn write_cloud(
        &mut self,
        channel: &mut Channel,
        snap: &Snapshot,
        keep: impl Fn(Kind) -> bool,
    ) -> Result<(), WriteError> {
        // Reclaims the previous frame's allocation (its `Bytes` view was dropped below).
        let n = self.layout.pack(snap, keep, &mut self.points);
        debug_assert_eq!(self.points.len(), n * self.layout.stride() as usize);

        let ns = sim_time_nanos(snap.time);
        self.cloud.timestamp = Some(timestamp(ns));
        self.cloud.data = self.points.split().freeze();
        self.encoded.clear();
        let encoded = self.cloud.encode(&mut self.encoded);
        // Drop the view so the next `reserve` can take the buffer back.
        self.cloud.data = Bytes::new();
        encoded.map_err(|source| WriteError::Protobuf {
            path: self.path.clone(),
            source,
        })?;
        let header = channel.next_header(snap.time);
        self.write_message(&header)
    }

    /// Encodes a scene update with one entity into `self.encoded`.
    fn encode_scene(&mut self, entity: SceneEntity) -> Result<(), WriteError> {
        let update = SceneUpdate {
            deletions: Vec::new(),
            entities: vec![entity],
        };
        self.encoded.clear();
        update
            .encode(&mut self.encoded)
            .map_err(|source| WriteError::Protobuf {
                path: self.path.clone(),
                source,
            })
    }

    /// Writes `self.encoded` as one message.
    fn write_message(&mut self, header: &MessageHeader) -> Result<(), WriteError> {
        let path = &self.path;
        let writer = self
            .writer
            .as_mut()
            .ok_or_else(|| WriteError::Finished { path: path.clone() })?;
        writer
            .write_to_known_channel(header, &self.encoded)
            .map_err(|source| WriteError::Mcap {
                path: path.clone(),
                source,
            })
    }
}

/// `frame` writes `/boundary` and `/terrain` with the first snapshot, then every snapshot to
/// `/particles` and `/wavemaker`; `record` writes `/diagnostics`. `finish` is idempotent and
/// leaves the counts in [`McapLog::stats`].
impl OutputSink for McapLog {
    fn frame(&mut self, snap: &Snapshot) -> Result<(), WriteError> {
        if !self.first_frame_written {
            self.write_terrain(snap.time)?;
            self.write_boundary(snap)?;
            self.first_frame_written = true;
        }
        self.write_frame(snap)?;
        self.write_wavemaker(snap)?;
        if self.flush_frames {
            self.flush()?;
        }
        Ok(())
    }

    fn record(&mut self, rec: &DiagnosticsRecord) -> Result<(), WriteError> {
        self.write_diagnostics(rec)
    }

    fn gauges(&mut self, g: &GaugeSample) -> Result<(), WriteError> {
        self.write_gauges(g)
    }

    fn probe(&mut self, s: &ProbeSample) -> Result<(), WriteError> {
        self.write_probe(s)
    }

    fn load(&mut self, s: &LoadSample) -> Result<(), WriteError> {
        self.write_load(s)
    }

    fn inundation(&mut self, m: &InundationMaps) -> Result<(), WriteError> {
        self.write_inundation(m)
    }

    fn finish(&mut self) -> Result<(), WriteError> {
        self.finish_in_place()
    }
}

/// A timestamp of `ns` nanoseconds after time zero (saturating past year 2106).
fn timestamp(ns: u64) -> Timestamp {
    const NS: u64 = 1_000_000_000;
    let sec = u32::try_from(ns / NS).unwrap_or(u32::MAX);
    // The remainder is below 1e9, so it fits and needs no normalising.
    Timestamp::new(sec, (ns % NS) as u32)
}

fn identity_pose() -> Pose {
    Pose {
        position: Some(Vector3 {
            x: 0.0,
            y: 0.0,
            z: 0.0,
        }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    }
}

/// An empty scene entity `id` in [`FRAME_ID`] at `time`, shown until replaced (no lifetime).
fn entity(id: &str, time: f64) -> SceneEntity {
    SceneEntity {
        timestamp: Some(timestamp(sim_time_nanos(time))),
        frame_id: FRAME_ID.to_string(),
        id: id.to_string(),
        lifetime: None,
        frame_locked: false,
        ..Default::default()
    }
}

/// The point cloud message with everything but timestamp and data filled in.
fn cloud_template(layout: &PointLayout) -> PointCloud {
    PointCloud {
        timestamp: None,
        frame_id: FRAME_ID.to_string(),
        pose: Some(identity_pose()),
        point_stride: layout.stride(),
        fields: layout.packed_fields(),
        data: Bytes::new(),
    }
}

/// JSON Schema (draft 2020-12) of a serialized [`DiagnosticsRecord`]: an object with every
/// field required and typed.
///
/// serde_json writes non-finite floats as `null`; such a record does not match the schema (kept
/// `number` so that plotting tools accept it).
fn diagnostics_json_schema() -> serde_json::Value {
    let properties: serde_json::Map<String, serde_json::Value> = COLUMNS
        .iter()
        .map(|c| {
            let ty = match c.ty {
                ColumnType::Number => serde_json::json!({ "type": "number" }),
                ColumnType::Integer => serde_json::json!({ "type": "integer", "minimum": 0 }),
                ColumnType::DtLimit => serde_json::json!({
                    "type": "string",
                    "enum": DT_LIMITS.map(|l| l.as_str()),
                }),
            };
            let mut ty = ty;
            ty["description"] = c.description.into();
            (c.name.to_string(), ty)
        })
        .collect();
    serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": DIAGNOSTICS_SCHEMA_NAME,
        "description": "Scalar diagnostics of a runup run at one instant",
        "type": "object",
        "properties": properties,
        "required": COLUMNS.map(|c| c.name),
        "additionalProperties": false,
    })
}

/// JSON Schema of a `/gauges` message of these gauges: `sim_time` and one object per gauge.
fn gauges_json_schema(g: &GaugeSample) -> serde_json::Value {
    let reading = serde_json::json!({
        "type": "object",
        "properties": {
            "eta": { "type": ["number", "null"], "description": "Free-surface elevation [m]; null when dry" },
            "depth": { "type": "number", "description": "Water depth above the bed [m]" },
            "u": { "type": "number", "description": "Depth-averaged velocity, east [m/s]" },
            "v": { "type": "number", "description": "Depth-averaged velocity, north [m/s]" },
        },
        "required": ["eta", "depth", "u", "v"],
        "additionalProperties": false,
    });
    let mut properties = serde_json::Map::new();
    properties.insert(
        "sim_time".into(),
        serde_json::json!({ "type": "number", "description": "Simulated time [s]" }),
    );
    let mut required = vec![serde_json::Value::from("sim_time")];
    for r in &g.readings {
        properties.insert(r.name.clone(), reading.clone());
        required.push(r.name.clone().into());
    }
    serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": GAUGES_SCHEMA_NAME,
        "description": "Wave gauges of a runup run at one instant",
        "type": "object",
        "properties": properties,
        "required": required,
        "additionalProperties": false,
    })
}

/// JSON Schema of a probe's `/probes/NAME` messages: `sim_time` and its columns, each a number
/// or null (dry).
fn probe_json_schema(s: &ProbeSample) -> serde_json::Value {
    let mut properties = serde_json::Map::new();
    properties.insert(
        "sim_time".into(),
        serde_json::json!({ "type": "number", "description": "Simulated time [s]" }),
    );
    let mut required = vec![serde_json::Value::from("sim_time")];
    for c in s.columns.iter() {
        let unit = match c.as_str() {
            "p" => "Pressure [Pa]",
            "vx" | "vy" | "vz" => "Velocity component [m/s]",
            _ => "Free-surface elevation [m] at the line's point of this index",
        };
        properties.insert(
            c.clone(),
            serde_json::json!({ "type": ["number", "null"], "description": format!("{unit}; null when dry") }),
        );
        required.push(c.clone().into());
    }
    serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": format!("{PROBE_SCHEMA_PREFIX}{}", s.name),
        "description": "A point probe of a runup run at one instant",
        "type": "object",
        "properties": properties,
        "required": required,
        "additionalProperties": false,
    })
}

/// The loads' columns after `sim_time`, in the order of `force` then `moment`.
const LOAD_COLUMNS: [&str; 6] = ["fx", "fy", "fz", "mx", "my", "mz"];

/// JSON Schema of a solid's `/loads/NAME` messages: `sim_time` and the six components; the
/// description names the reference point of the moments.
fn load_json_schema(s: &LoadSample) -> serde_json::Value {
    let mut properties = serde_json::Map::new();
    properties.insert(
        "sim_time".into(),
        serde_json::json!({ "type": "number", "description": "Simulated time [s]" }),
    );
    let mut required = vec![serde_json::Value::from("sim_time")];
    for c in LOAD_COLUMNS {
        let axis = &c[1..];
        let what = if c.starts_with('f') {
            format!("Pressure force on the solid along {axis} [N; 2D scenes: N/m]")
        } else {
            format!(
                "Moment of the pressure force about {axis} through the reference point                  [N m; 2D scenes: N m/m]"
            )
        };
        properties.insert(
            c.into(),
            serde_json::json!({ "type": ["number", "null"], "description": what }),
        );
        required.push(c.into());
    }
    let r = s.reference;
    serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": format!("{LOAD_SCHEMA_PREFIX}{}", s.name),
        "description": format!(
            "The water's pressure force and moment on the fixed solid {} at one instant              (pressure only, no viscous shear); moments about its reference point, the              area-weighted centroid of its faces, ({}, {}, {}) m (also in loads_{}_ref.csv)",
            s.name, r[0], r[1], r[2], s.name
        ),
        "type": "object",
        "properties": properties,
        "required": required,
        "additionalProperties": false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use runup_state::{DtLimit, Particles, Vec3};

    fn snapshot(n: usize, time: f64) -> Snapshot {
        let mut particles = Particles::default();
        for i in 0..n {
            let kind = [Kind::Fluid, Kind::Boundary, Kind::Piston][i % 3];
            let x = i as f64;
            particles.push(kind, Vec3::new(x, 0.0, 0.0), Vec3::zeros(), 1000.0, 1.0);
        }
        Snapshot {
            step: 0,
            time,
            dt: 1e-3,
            dt_limit: DtLimit::Cap,
            lost: 0,
            piston_displacement: 0.0,
            piston_velocity: 0.0,
            energy: Default::default(),
            particles,
        }
    }

    #[test]
    fn frames_reuse_the_point_and_message_buffers() {
        let dir = tempfile::tempdir().unwrap();
        let mut log = McapLog::create(dir.path().join("r.mcap"), &McapOptions::default()).unwrap();
        // Times 1..=5 s encode to the same message length (a timestamp of 0 s would be 2 bytes
        // shorter, and the message buffer would then grow once).
        log.write_frame(&snapshot(3000, 1.0)).unwrap();
        let points = log.points.as_ptr();
        let encoded = (log.encoded.as_ptr(), log.encoded.capacity());
        for i in 2..=5 {
            log.write_frame(&snapshot(3000, f64::from(i))).unwrap();
            assert_eq!(log.points.as_ptr(), points, "point buffer reallocated");
            assert_eq!((log.encoded.as_ptr(), log.encoded.capacity()), encoded);
        }
        // A smaller frame fits in the same buffer too.
        log.write_frame(&snapshot(30, 6.0)).unwrap();
        assert_eq!(log.encoded.as_ptr(), encoded.0);
        assert_eq!(log.finish().unwrap().frames, 6);
    }

    #[test]
    fn nanoseconds_round_and_saturate() {
        assert_eq!(sim_time_nanos(0.0), 0);
        assert_eq!(sim_time_nanos(1.5), 1_500_000_000);
        assert_eq!(sim_time_nanos(1e-9 * 0.6), 1);
        assert_eq!(sim_time_nanos(-1.0), 0);
        assert_eq!(sim_time_nanos(f64::NAN), 0);
        assert_eq!(sim_time_nanos(f64::INFINITY), u64::MAX);
        let t = timestamp(sim_time_nanos(12.345_678_901));
        assert_eq!((t.sec(), t.nsec()), (12, 345_678_901));
        assert_eq!(timestamp(u64::MAX).sec(), u32::MAX);
    }

    #[test]
    fn schema_lists_every_column_as_required() {
        let schema = diagnostics_json_schema();
        let required = schema["required"].as_array().unwrap();
        assert_eq!(required.len(), COLUMNS.len());
        for c in &COLUMNS {
            assert!(required.contains(&c.name.into()));
            let p = &schema["properties"][c.name];
            assert!(p["description"].is_string());
            let expected = match c.ty {
                ColumnType::Number => "number",
                ColumnType::Integer => "integer",
                ColumnType::DtLimit => "string",
            };
            assert_eq!(p["type"], expected, "{}", c.name);
        }
    }
}
