//! Tests of the MCAP log's buffers, timestamps and diagnostics schema.

use super::scene::{cloud_template, encode_cloud, timestamp};
use super::schemas::diagnostics_json_schema;
use super::*;
use crate::columns::{ColumnType, COLUMNS};
use crate::points::{PointField, PointLayout};
use foxglove::Encode;
use runup_state::{DtLimit, Kind, Particles, Snapshot, Vec3};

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
        particles: particles.into(),
    }
}

#[test]
fn frames_reuse_the_message_buffer() {
    let dir = tempfile::tempdir().unwrap();
    let mut log = McapLog::create(dir.path().join("r.mcap"), &McapOptions::default()).unwrap();
    // Times 1..=5 s encode to the same message length (a timestamp of 0 s would be 2 bytes
    // shorter, and the message buffer would then grow once).
    log.write_frame(&snapshot(3000, 1.0)).unwrap();
    let encoded = (log.encoded.as_ptr(), log.encoded.capacity());
    for i in 2..=5 {
        log.write_frame(&snapshot(3000, f64::from(i))).unwrap();
        assert_eq!((log.encoded.as_ptr(), log.encoded.capacity()), encoded);
    }
    // A smaller frame fits in the same buffer too.
    log.write_frame(&snapshot(30, 6.0)).unwrap();
    assert_eq!(log.encoded.as_ptr(), encoded.0);
    assert_eq!(log.finish().unwrap().frames, 6);
}

/// The points packed into the message give the bytes of encoding the whole message, for no
/// point, one, and enough (1000) that the length takes a varint of three bytes.
#[test]
fn encoded_cloud_is_the_whole_messages_encoding() {
    let layout = PointLayout::new(&PointField::ALL);
    for (n, fluid) in [(0, 0), (1, 1), (3000, 1000)] {
        let snap = snapshot(n, 1.25);
        let mut cloud = cloud_template(&layout);
        cloud.timestamp = Some(timestamp(sim_time_nanos(snap.time)));
        let mut ours = vec![7u8; 3]; // cleared first
        let keep = |k: Kind| k == Kind::Fluid;
        assert_eq!(
            encode_cloud(&cloud, &layout, &snap, keep, &mut ours).unwrap(),
            fluid
        );
        let mut data = Vec::new();
        layout.pack(&snap, keep, &mut data);
        cloud.data = data.into();
        let mut whole = Vec::new();
        cloud.encode(&mut whole).unwrap();
        assert_eq!(ours, whole, "{n} particles");
    }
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
