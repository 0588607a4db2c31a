//! The point clouds (`/particles`, `/boundary`) and scene updates (`/terrain`, `/wavemaker`),
//! and the foxglove message pieces they are built of.

use super::channel::Channel;
use super::*;
use crate::WriteError;
use foxglove::bytes::Bytes;
use foxglove::messages::{
    Color, CubePrimitive, KeyValuePair, Point3, PointCloud, Pose, Quaternion, SceneEntity,
    SceneUpdate, Timestamp, TriangleListPrimitive, Vector3,
};
use foxglove::Encode;
use runup_state::{Kind, Snapshot};

impl McapLog {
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

    /// Packs the particles whose kind passes `keep` into a point cloud at the snapshot's time and
    /// writes it to `channel`.
    fn write_cloud(
        &mut self,
        channel: &mut Channel,
        snap: &Snapshot,
        keep: impl Fn(Kind) -> bool,
    ) -> Result<(), WriteError> {
        let ns = sim_time_nanos(snap.time);
        self.cloud.timestamp = Some(timestamp(ns));
        encode_cloud(&self.cloud, &self.layout, snap, keep, &mut self.encoded).map_err(
            |source| WriteError::Protobuf {
                path: self.path.clone(),
                source,
            },
        )?;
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
}

/// Encodes `cloud` (its `data` empty) into `out` (cleared first) with the points of `snap`
/// whose kind passes `keep`, packed by `layout`, as its data: every other field first, then
/// the points as field 6, the last (prost writes fields in tag order, so the bytes are those of
/// encoding the whole message), packed straight into the message: no second copy of a frame,
/// nor of the walls' cloud, however large. Returns the number of points.
pub(super) fn encode_cloud(
    cloud: &PointCloud,
    layout: &PointLayout,
    snap: &Snapshot,
    keep: impl Fn(Kind) -> bool,
    out: &mut Vec<u8>,
) -> Result<usize, <PointCloud as Encode>::Error> {
    debug_assert!(cloud.data.is_empty());
    out.clear();
    cloud.encode(out)?;
    let p = &snap.particles;
    let n = (0..p.len()).filter(|&i| keep(p.kind[i])).count();
    let len = n * layout.stride() as usize;
    if len > 0 {
        out.reserve(len + 11);
        out.push(CLOUD_DATA_KEY);
        push_varint(out, len as u64);
        layout.pack(snap, keep, out);
    }
    Ok(n)
}

/// The key of `foxglove.PointCloud.data`: field 6, wire type 2 (length-delimited).
const CLOUD_DATA_KEY: u8 = (6 << 3) | 2;

/// Appends `v` as a protobuf varint.
fn push_varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// A timestamp of `ns` nanoseconds after time zero (saturating past year 2106).
pub(super) fn timestamp(ns: u64) -> Timestamp {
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
pub(super) fn cloud_template(layout: &PointLayout) -> PointCloud {
    PointCloud {
        timestamp: None,
        frame_id: FRAME_ID.to_string(),
        pose: Some(identity_pose()),
        point_stride: layout.stride(),
        fields: layout.packed_fields(),
        data: Bytes::new(),
    }
}
