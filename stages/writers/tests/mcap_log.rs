//! Writes MCAP logs with the public API and reads them back with the mcap crate's readers.

use foxglove::messages::packed_element_field::NumericType;
use foxglove::messages::PointCloud;
use foxglove::Encode;
use prost::Message as _;
use runup_state::{DiagnosticsRecord, DtLimit, Kind, Particles, Snapshot, Vec3};
use runup_writers::{sim_time_nanos, McapLog, McapOptions, OutputSink, WriteError, POINT_STRIDE};
use std::collections::BTreeMap;
use std::path::Path;

const SCENE: &str = "[domain]\nsize = [100.0, 20.0, 10.0]\n# a comment, \"quoted\"\n";
const FRAME_TIMES: [f64; 3] = [0.0, 0.25, 0.1 + 0.2];

/// Kinds interleaved on purpose; every value is exactly representable in f32.
fn snapshot(frame: usize) -> Snapshot {
    let kinds = [
        Kind::Boundary,
        Kind::Fluid,
        Kind::Piston,
        Kind::Fluid,
        Kind::Boundary,
        Kind::Fluid,
        Kind::Piston,
    ];
    let mut particles = Particles::default();
    for (i, &kind) in kinds.iter().enumerate() {
        let x = 1000.5 + i as f64 + frame as f64;
        particles.push(
            kind,
            Vec3::new(x, -20.25, 3.125 * i as f64),
            Vec3::new(3.0, 4.0, 0.0), // |v| = 5
            1000.0 + i as f64,
            0.5,
        );
        particles.pressure[i] = if kind == Kind::Boundary {
            0.0
        } else {
            100.0 * (i + 1) as f64
        };
    }
    Snapshot {
        step: 10 * frame as u64,
        time: FRAME_TIMES[frame],
        dt: 1e-4,
        dt_limit: DtLimit::Cfl,
        lost: 0,
        piston_displacement: 0.0,
        piston_velocity: 0.0,
        energy: Default::default(),
        particles: particles.into(),
    }
}

fn record(i: u64) -> DiagnosticsRecord {
    DiagnosticsRecord {
        sim_time: 0.1 * i as f64,
        step: i,
        dt: 1e-4 / 3.0,
        dt_limit: [DtLimit::Cfl, DtLimit::Force, DtLimit::Viscous, DtLimit::Cap][i as usize % 4],
        kinetic_energy: 1.5 * i as f64,
        potential_energy: 1e9 + i as f64,
        total_energy: 1e9 + 2.5 * i as f64,
        wave_speed: 0.3,
        max_speed: 2.5,
        density_dev_max: 0.01,
        density_dev_mean: 0.001,
        fluid_particles: 3,
        boundary_particles: 4,
        lost_particles: 0,
        piston_displacement: 0.01 * i as f64,
        piston_velocity: 0.2,
        internal_energy: 1.0,
        paddle_work: 2.0 * i as f64,
        dissipated: 0.5 * i as f64,
        dissipation_rate: 0.25,
        budget_residual: 1e-3,
        fluctuating_kinetic_energy: 0.1,
    }
}

fn options(chunk_size: Option<u64>) -> McapOptions {
    McapOptions {
        scene_text: SCENE.to_string(),
        code_version: "runup 0.1.0 (test)".to_string(),
        chunk_size,
        ..Default::default()
    }
}

/// Writes 3 frames (the first also writes /boundary) and 5 records through the sink interface.
fn write_log(path: &Path) -> McapLog {
    let mut log = McapLog::create(path, &options(None)).unwrap();
    let sink: &mut dyn OutputSink = &mut log;
    for i in 0..5 {
        sink.record(&record(i)).unwrap();
        if let Some(frame) = (i < 3).then_some(i as usize) {
            sink.frame(&snapshot(frame)).unwrap();
        }
    }
    log
}

fn by_topic(bytes: &[u8]) -> BTreeMap<String, Vec<mcap::Message<'static>>> {
    let mut topics: BTreeMap<String, Vec<_>> = BTreeMap::new();
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        topics.entry(m.channel.topic.clone()).or_default().push(m);
    }
    topics
}

fn f32_at(data: &[u8], at: usize) -> f32 {
    f32::from_le_bytes(data[at..at + 4].try_into().unwrap())
}

#[test]
fn finished_log_has_channels_schemas_counts_and_metadata() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let stats = write_log(&path).finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!((stats.frames, stats.diagnostics), (3, 5));
    assert_eq!(stats.bytes, bytes.len() as u64);

    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    let channels: BTreeMap<&str, _> = summary
        .channels
        .values()
        .map(|c| (c.topic.as_str(), c.clone()))
        .collect();
    assert_eq!(
        channels.keys().copied().collect::<Vec<_>>(),
        ["/boundary", "/diagnostics", "/particles"]
    );
    let cloud_schema = PointCloud::get_schema().unwrap();
    for topic in ["/particles", "/boundary"] {
        let c = &channels[topic];
        assert_eq!(c.message_encoding, "protobuf");
        let s = c.schema.as_ref().unwrap();
        assert_eq!(
            (s.name.as_str(), s.encoding.as_str()),
            ("foxglove.PointCloud", "protobuf")
        );
        assert_eq!(&*s.data, &*cloud_schema.data);
    }
    let diag = &channels["/diagnostics"];
    assert_eq!(diag.message_encoding, "json");
    let s = diag.schema.as_ref().unwrap();
    assert_eq!(
        (s.name.as_str(), s.encoding.as_str()),
        ("runup.Diagnostics", "jsonschema")
    );

    let stats = summary.stats.as_ref().unwrap();
    let count = |topic: &str| stats.channel_message_counts[&channels[topic].id];
    assert_eq!(
        (
            count("/particles"),
            count("/boundary"),
            count("/diagnostics")
        ),
        (3, 1, 5)
    );
    assert_eq!(stats.message_start_time, 0);
    assert_eq!(stats.message_end_time, sim_time_nanos(0.4));
    assert!(!summary.chunk_indexes.is_empty());
    assert!(summary
        .chunk_indexes
        .iter()
        .all(|c| c.compression == "zstd"));

    assert_eq!(summary.metadata_indexes.len(), 1);
    let meta = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
    assert_eq!(meta.name, "runup");
    assert_eq!(meta.metadata["scene"], SCENE);
    assert_eq!(meta.metadata["code_version"], "runup 0.1.0 (test)");
    assert_eq!(meta.metadata["log_format"], "1");
    assert_eq!(meta.metadata.len(), 3);
}

#[test]
fn log_times_and_sequences_follow_sim_time() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    write_log(&path).finish().unwrap();
    let topics = by_topic(&std::fs::read(&path).unwrap());
    let times = |topic: &str| -> Vec<(u64, u64, u32)> {
        topics[topic]
            .iter()
            .map(|m| (m.log_time, m.publish_time, m.sequence))
            .collect()
    };
    let expect = |ts: &[f64]| -> Vec<(u64, u64, u32)> {
        ts.iter()
            .enumerate()
            .map(|(i, &t)| (sim_time_nanos(t), sim_time_nanos(t), i as u32))
            .collect()
    };
    assert_eq!(times("/particles"), expect(&FRAME_TIMES));
    assert_eq!(times("/boundary"), expect(&[0.0]));
    let diag_times: Vec<f64> = (0..5).map(|i| record(i).sim_time).collect();
    assert_eq!(times("/diagnostics"), expect(&diag_times));
    // 0.1 + 0.2 = 0.30000000000000004 s rounds to 300 ms exactly.
    assert_eq!(sim_time_nanos(0.1 + 0.2), 300_000_000);
    assert_eq!(topics["/particles"][2].log_time, 300_000_000);
}

#[test]
fn particles_decode_as_point_clouds_with_the_documented_layout() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    write_log(&path).finish().unwrap();
    let topics = by_topic(&std::fs::read(&path).unwrap());

    let cloud = PointCloud::decode(&*topics["/particles"][1].data).unwrap();
    assert_eq!(cloud.frame_id, "world");
    assert_eq!(cloud.point_stride, 25);
    assert_eq!(POINT_STRIDE, 25);
    let ts = cloud.timestamp.unwrap();
    assert_eq!((ts.sec(), ts.nsec()), (0, 250_000_000));
    let pose = cloud.pose.unwrap();
    assert_eq!(pose.orientation.unwrap().w, 1.0);
    let fields: Vec<(&str, u32, i32)> = cloud
        .fields
        .iter()
        .map(|f| (f.name.as_str(), f.offset, f.r#type))
        .collect();
    let f32t = NumericType::Float32 as i32;
    assert_eq!(
        fields,
        [
            ("x", 0, f32t),
            ("y", 4, f32t),
            ("z", 8, f32t),
            ("speed", 12, f32t),
            ("pressure", 16, f32t),
            ("density", 20, f32t),
            ("kind", 24, NumericType::Uint8 as i32),
        ]
    );

    // Frame 1: fluid and piston particles are slots 1, 2, 3, 5, 6, in slot order.
    let snap = snapshot(1);
    let stride = cloud.point_stride as usize;
    let n = snap.particles.count(Kind::Fluid) + snap.particles.count(Kind::Piston);
    assert_eq!(n, 5);
    assert_eq!(cloud.data.len(), n * stride);
    let d = &cloud.data;
    assert_eq!(
        [f32_at(d, 0), f32_at(d, 4), f32_at(d, 8)],
        [1002.5, -20.25, 3.125]
    );
    assert_eq!(f32_at(d, 12), 5.0);
    assert_eq!(f32_at(d, 16), 200.0);
    assert_eq!(f32_at(d, 20), 1001.0);
    let kinds: Vec<u8> = d.chunks(stride).map(|p| p[24]).collect();
    assert_eq!(kinds, [0, 2, 0, 0, 2]);
    let last = &d[4 * stride..];
    assert_eq!(f32_at(last, 0) as f64, snap.particles.pos[6].x);
    assert_eq!(f32_at(last, 16), 700.0);

    let boundary = PointCloud::decode(&*topics["/boundary"][0].data).unwrap();
    assert_eq!(boundary.point_stride, 25);
    assert_eq!(boundary.data.len(), 2 * stride);
    assert!(boundary
        .data
        .chunks(stride)
        .all(|p| p[24] == Kind::Boundary as u8));
    // Boundary slots 0 and 4 of frame 0.
    assert_eq!(f32_at(&boundary.data, 0), 1000.5);
    assert_eq!(f32_at(&boundary.data, stride + 8), 12.5);
}

#[test]
fn diagnostics_are_json_matching_their_schema() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    write_log(&path).finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let topics = by_topic(&bytes);
    let schema_data = &topics["/diagnostics"][0]
        .channel
        .schema
        .as_ref()
        .unwrap()
        .data;
    let schema: serde_json::Value = serde_json::from_slice(schema_data).unwrap();
    assert_eq!(schema["type"], "object");
    assert!(schema["$schema"]
        .as_str()
        .unwrap()
        .contains("json-schema.org"));
    let properties = schema["properties"].as_object().unwrap();
    let required: Vec<&str> = schema["required"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();

    for (i, m) in topics["/diagnostics"].iter().enumerate() {
        let value: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        let obj = value.as_object().unwrap();
        assert_eq!(obj.len(), 22);
        let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
        let mut props: Vec<&str> = properties.keys().map(String::as_str).collect();
        let mut req = required.clone();
        keys.sort_unstable();
        props.sort_unstable();
        req.sort_unstable();
        assert_eq!(keys, props);
        assert_eq!(keys, req);
        // A small validator for the keywords the schema uses.
        for (key, v) in obj {
            let p = &properties[key];
            match p["type"].as_str().unwrap() {
                "number" => assert!(v.is_number(), "{key}"),
                "integer" => assert!(v.is_u64(), "{key}"),
                "string" => assert!(p["enum"].as_array().unwrap().contains(v), "{key}"),
                other => panic!("unexpected type {other}"),
            }
        }
        let back: DiagnosticsRecord = serde_json::from_value(value).unwrap();
        assert_eq!(back, record(i as u64));
    }
    assert_eq!(
        properties["dt_limit"]["enum"],
        serde_json::json!(["cfl", "force", "viscous", "cap"])
    );
}

#[test]
fn sink_finish_is_idempotent_and_later_writes_fail() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let mut log = write_log(&path);
    OutputSink::finish(&mut log).unwrap();
    OutputSink::finish(&mut log).unwrap();
    let stats = log.stats();
    assert_eq!((stats.frames, stats.diagnostics), (3, 5));
    assert_eq!(stats.bytes, std::fs::metadata(&path).unwrap().len());
    let err = log.frame(&snapshot(0)).unwrap_err();
    assert!(matches!(err, WriteError::Finished { .. }), "{err:?}");
    assert!(log.record(&record(0)).is_err());
    assert!(log.flush().is_err());
    // Finishing the consumed way after the sink way still reports the stats.
    assert_eq!(log.finish().unwrap(), stats);
    assert!(mcap::Summary::read(&std::fs::read(&path).unwrap())
        .unwrap()
        .is_some());
}

#[test]
fn create_error_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("missing/run.mcap");
    let err = McapLog::create(&path, &options(None)).unwrap_err();
    assert!(matches!(err, WriteError::Io { .. }));
    assert_eq!(err.path(), path);
    assert!(err.to_string().contains("missing/run.mcap"), "{err}");
}

/// Writes 10 frames into tiny chunks (about one message each), flushing after frame `flush_at`.
fn unfinished_log(path: &Path, flush_at: usize) -> McapLog {
    let mut log = McapLog::create(path, &options(Some(64))).unwrap();
    for i in 0..10 {
        let mut snap = snapshot(i % 3);
        snap.time = i as f64;
        log.frame(&snap).unwrap();
        if i == flush_at {
            log.flush().unwrap();
        }
    }
    log
}

#[test]
fn dropped_log_is_finished_by_the_mcap_writer() {
    // Observed with mcap 0.26: `mcap::Writer`'s Drop calls `finish()`, so a log dropped without
    // finishing (e.g. when the pipeline unwinds on an error) still gets its summary and footer.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("dropped.mcap");
    drop(unfinished_log(&path, usize::MAX));
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("summary written on drop");
    assert!(
        summary.chunk_indexes.len() >= 10,
        "{}",
        summary.chunk_indexes.len()
    );
    let topics = by_topic(&bytes);
    assert_eq!(topics["/particles"].len(), 10);
    assert_eq!(topics["/boundary"].len(), 1);
}

#[test]
fn crashed_log_is_readable_up_to_its_last_complete_chunk() {
    // A crash is simulated by forgetting the log: neither the mcap writer's Drop nor the
    // BufWriter's runs, so the file holds exactly what had reached the OS.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("crashed.mcap");
    std::mem::forget(unfinished_log(&path, 5));
    let bytes = std::fs::read(&path).unwrap();
    assert!(!bytes.ends_with(b"\x89MCAP0\r\n"), "no footer magic");
    assert!(mcap::Summary::read(&bytes).is_err(), "no summary");

    // The in-memory streaming reader yields the messages of the complete chunks, in order,
    // then an error for the truncated tail (and nothing after it).
    let mut read = Vec::new();
    let mut errors = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        match m {
            Ok(m) => {
                assert_eq!(errors, 0, "a message after an error");
                read.push(m);
            }
            Err(e) => {
                eprintln!("crashed log: stream ends with: {e}");
                errors += 1
            }
        }
    }
    assert_eq!(errors, 1);
    let particles: Vec<u64> = read
        .iter()
        .filter(|m| m.channel.topic == "/particles")
        .map(|m| m.log_time)
        .collect();
    // Everything up to the flush after frame 5 is guaranteed to be there. Observed: only the
    // chunk still open at the crash (frame 9) is lost, as each completed chunk reaches the OS
    // when the writer seeks back to fill in its header.
    assert_eq!(particles.len(), 9, "{particles:?}");
    let expect: Vec<u64> = (0..particles.len() as u64)
        .map(|i| i * 1_000_000_000)
        .collect();
    assert_eq!(particles, expect);
    for m in &read {
        if m.channel.topic == "/particles" {
            PointCloud::decode(&*m.data).unwrap();
        }
    }

    // So does the file-streaming reader.
    let file = std::io::BufReader::new(std::fs::File::open(&path).unwrap());
    let streamed: Vec<_> = mcap::io::MessageReader::new(file)
        .take_while(Result::is_ok)
        .map(Result::unwrap)
        .collect();
    assert_eq!(streamed.len(), read.len());
    eprintln!(
        "crashed log: {} bytes, {} of 10 frames readable",
        bytes.len(),
        particles.len()
    );
}

/// `sync` (what the pipeline calls at a checkpoint) puts every message written so far in a
/// closed chunk on disk, with the default 1 MiB chunks that would otherwise hold them all in
/// memory; a resumed log's metadata names the checkpoint it continues.
#[test]
fn sync_puts_everything_written_on_disk() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run-from-30.mcap");
    let mut opts = options(None);
    opts.resumed_from = Some((30, 0.1 + 0.2));
    let mut log = McapLog::create(&path, &opts).unwrap();
    let sink: &mut dyn OutputSink = &mut log;
    sink.frame(&snapshot(0)).unwrap();
    sink.record(&record(1)).unwrap();
    let info = |path: &Path| runup_writers::log_info(&std::fs::read(path).unwrap(), path).unwrap();
    assert_eq!(
        info(&path).messages(),
        0,
        "before the sync: all in the open chunk"
    );
    sink.sync().unwrap();
    let synced = info(&path);
    assert_eq!(synced.messages(), 3, "{synced:?}"); // boundary, particles, diagnostics
    assert!(!synced.complete && synced.damage.is_empty());
    assert_eq!(synced.metadata["resume_step"], "30");
    assert_eq!(
        synced.metadata["resume_time"].parse::<f64>().unwrap(),
        0.1 + 0.2
    );
    sink.frame(&snapshot(1)).unwrap();
    std::mem::forget(log); // a crash: what the sync put on disk stays
    assert_eq!(info(&path).messages(), 3);
}

/// `/gauges` is JSON matching its schema (one object per gauge, dry as null); `/inundation` is
/// a `foxglove.Grid` whose cells decode back to the maps' values.
#[test]
fn gauges_and_inundation_topics_decode() {
    use foxglove::messages::Grid;
    use runup_state::{GaugeReading, GaugeSample, InundationMaps, Raster};
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.mcap");
    let mut log = McapLog::create(&path, &options(None)).unwrap();
    for i in 0..3 {
        let t = 0.5 * i as f64;
        log.gauges(&GaugeSample {
            sim_time: t,
            readings: vec![
                GaugeReading {
                    name: "bay".into(),
                    eta: 0.25 * i as f64,
                    depth: 10.0,
                    u: 1.0,
                    v: -1.0,
                },
                GaugeReading {
                    name: "hill".into(),
                    eta: f64::NAN,
                    depth: 0.0,
                    u: 0.0,
                    v: 0.0,
                },
            ],
        })
        .unwrap();
    }
    let (ncols, nrows) = (3, 2);
    let cells: Vec<f64> = (0..6).map(|k| k as f64 * 0.5).collect();
    let mut arrival = cells.clone();
    arrival[0] = f64::NAN;
    let maps = InundationMaps {
        sim_time: 2.0,
        grid: Raster {
            ncols,
            nrows,
            cell: 10.0,
            x0: 5.0,
            y0: 5.0,
            origin: (1000.0, 2000.0),
        },
        ground: cells.clone(),
        land: vec![true; 6],
        max_depth: cells.clone(),
        max_speed: cells.iter().map(|c| 2.0 * c).collect(),
        arrival,
        time_wet: cells.clone(),
        runup: None,
        penetration: None,
    };
    log.inundation(&maps).unwrap();
    log.finish().unwrap();
    let topics = by_topic(&std::fs::read(&path).unwrap());
    let g = &topics["/gauges"];
    assert_eq!(g.len(), 3);
    assert_eq!(g[2].log_time, sim_time_nanos(1.0));
    let schema: serde_json::Value =
        serde_json::from_slice(&g[0].channel.schema.as_ref().unwrap().data).unwrap();
    assert_eq!(
        schema["required"],
        serde_json::json!(["sim_time", "bay", "hill"])
    );
    let v: serde_json::Value = serde_json::from_slice(&g[2].data).unwrap();
    assert_eq!(v["bay"]["eta"], 0.5);
    assert!(v["hill"]["eta"].is_null());
    let m = &topics["/inundation"];
    assert_eq!(m.len(), 1);
    assert_eq!(m[0].channel.schema.as_ref().unwrap().name, "foxglove.Grid");
    let grid = Grid::decode(&*m[0].data).unwrap();
    assert_eq!(grid.column_count, 3);
    assert_eq!((grid.cell_stride, grid.row_stride), (20, 60));
    let pos = grid.pose.unwrap().position.unwrap();
    assert_eq!((pos.x, pos.y), (0.0, 0.0));
    let names: Vec<&str> = grid.fields.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, runup_writers::INUNDATION_FIELDS);
    // Cell (1, 1) = index 4: max_speed at offset 4.
    assert_eq!(f32_at(&grid.data, 4 * 20 + 4), 4.0);
    assert!(f32_at(&grid.data, 8).is_nan(), "arrival NaN at cell 0");
}
