//! Which per-point fields go out, how they are packed into a `foxglove.PointCloud`, and how a
//! packed cloud is read back into columns (for VTU, CSV and `runup export`).

use foxglove::bytes::BufMut;
use foxglove::messages::packed_element_field::NumericType;
use foxglove::messages::{PackedElementField, PointCloud};
use runup_state::{Kind, Snapshot};
use serde::{Deserialize, Serialize};

/// An optional per-point field of the particle frames (x, y, z always go out).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PointField {
    /// `speed`: |v| [m/s], FLOAT32.
    Speed,
    /// `vx`, `vy`, `vz`: velocity [m/s], FLOAT32 each.
    Velocity,
    /// `pressure` \[Pa\], FLOAT32.
    Pressure,
    /// `density` [kg/m³], FLOAT32.
    Density,
    /// `kind`: 0 fluid, 1 boundary, 2 piston, UINT8.
    Kind,
    /// `id`: the particle's stable identity, UINT32 (to follow particles across frames).
    Id,
}

impl PointField {
    /// Every field, in the order they are packed.
    pub const ALL: [PointField; 6] = [
        PointField::Speed,
        PointField::Velocity,
        PointField::Pressure,
        PointField::Density,
        PointField::Kind,
        PointField::Id,
    ];

    /// The scene-file name of the field.
    pub fn as_str(self) -> &'static str {
        match self {
            PointField::Speed => "speed",
            PointField::Velocity => "velocity",
            PointField::Pressure => "pressure",
            PointField::Density => "density",
            PointField::Kind => "kind",
            PointField::Id => "id",
        }
    }
}

/// The byte layout of one point: x, y, z (FLOAT32) then the chosen fields in
/// [`PointField::ALL`] order, little-endian, unpadded.
#[derive(Debug, Clone, PartialEq)]
pub struct PointLayout {
    fields: Vec<PointField>,
    columns: Vec<(&'static str, u32, NumericType)>,
    stride: u32,
}

impl Default for PointLayout {
    /// x, y, z, speed, pressure, density, kind: 25 bytes per point.
    fn default() -> Self {
        Self::new(&[
            PointField::Speed,
            PointField::Pressure,
            PointField::Density,
            PointField::Kind,
        ])
    }
}

impl PointLayout {
    /// The layout with x, y, z and `fields` (order and repeats in `fields` do not matter).
    pub fn new(fields: &[PointField]) -> Self {
        let chosen: Vec<PointField> = PointField::ALL
            .into_iter()
            .filter(|f| fields.contains(f))
            .collect();
        let mut columns = Vec::new();
        let mut offset = 0u32;
        let mut add = |name: &'static str, ty: NumericType, size: u32| {
            columns.push((name, offset, ty));
            offset += size;
        };
        for name in ["x", "y", "z"] {
            add(name, NumericType::Float32, 4);
        }
        for f in &chosen {
            match f {
                PointField::Speed => add("speed", NumericType::Float32, 4),
                PointField::Velocity => {
                    for name in ["vx", "vy", "vz"] {
                        add(name, NumericType::Float32, 4);
                    }
                }
                PointField::Pressure => add("pressure", NumericType::Float32, 4),
                PointField::Density => add("density", NumericType::Float32, 4),
                PointField::Kind => add("kind", NumericType::Uint8, 1),
                PointField::Id => add("id", NumericType::Uint32, 4),
            }
        }
        Self {
            fields: chosen,
            columns,
            stride: offset,
        }
    }

    /// Bytes per point.
    pub fn stride(&self) -> u32 {
        self.stride
    }

    /// The optional fields in packing order.
    pub fn fields(&self) -> &[PointField] {
        &self.fields
    }

    /// `(name, byte offset, type)` of every packed column, x, y, z first.
    pub fn columns(&self) -> &[(&'static str, u32, NumericType)] {
        &self.columns
    }

    /// The `PackedElementField`s of a `foxglove.PointCloud` with this layout.
    pub fn packed_fields(&self) -> Vec<PackedElementField> {
        self.columns
            .iter()
            .map(|&(name, offset, ty)| PackedElementField {
                name: name.to_string(),
                offset,
                r#type: ty as i32,
            })
            .collect()
    }

    /// Appends the particles of `snap` whose kind passes `keep` to `out`; returns how many.
    pub fn pack(&self, snap: &Snapshot, keep: impl Fn(Kind) -> bool, out: &mut Vec<u8>) -> usize {
        let p = &snap.particles;
        let n = p.kind.iter().filter(|&&k| keep(k)).count();
        out.reserve(n * self.stride as usize);
        for i in (0..p.len()).filter(|&i| keep(p.kind[i])) {
            let (pos, vel) = (&p.pos[i], &p.vel[i]);
            out.put_f32_le(pos.x as f32);
            out.put_f32_le(pos.y as f32);
            out.put_f32_le(pos.z as f32);
            for f in &self.fields {
                match f {
                    PointField::Speed => out.put_f32_le(vel.norm() as f32),
                    PointField::Velocity => {
                        out.put_f32_le(vel.x as f32);
                        out.put_f32_le(vel.y as f32);
                        out.put_f32_le(vel.z as f32);
                    }
                    PointField::Pressure => out.put_f32_le(p.pressure[i] as f32),
                    PointField::Density => out.put_f32_le(p.rho[i] as f32),
                    PointField::Kind => out.put_u8(p.kind[i] as u8),
                    PointField::Id => out.put_u32_le(p.id[i]),
                }
            }
        }
        n
    }
}

/// The values of one column of a [`PointFrame`].
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// FLOAT32 (and FLOAT64, narrowed) values.
    F32(Vec<f32>),
    /// UINT8 values.
    U8(Vec<u8>),
    /// UINT32 values (and the other integer types, widened or cast).
    U32(Vec<u32>),
}

impl Column {
    /// Value `i` as f64.
    pub fn get(&self, i: usize) -> f64 {
        match self {
            Column::F32(v) => f64::from(v[i]),
            Column::U8(v) => f64::from(v[i]),
            Column::U32(v) => f64::from(v[i]),
        }
    }
}

/// One point cloud as columns: positions plus every other packed field by name.
#[derive(Debug, Clone, PartialEq)]
pub struct PointFrame {
    /// Simulated time \[s\].
    pub time: f64,
    /// Positions (f32, as packed).
    pub points: Vec<[f32; 3]>,
    /// The other fields, in packing order.
    pub columns: Vec<(String, Column)>,
}

impl PointFrame {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the frame has no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The column named `name`.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|(n, _)| n == name).map(|(_, c)| c)
    }

    /// Reads a packed `foxglove.PointCloud` (any field layout of numeric fields with x, y, z
    /// present) at simulated time `time`. Errors say what is wrong with the message.
    pub fn from_cloud(cloud: &PointCloud, time: f64) -> Result<Self, String> {
        let stride = cloud.point_stride as usize;
        if stride == 0 {
            return Err("point_stride is 0".into());
        }
        let data = &cloud.data[..];
        if !data.len().is_multiple_of(stride) {
            return Err(format!(
                "{} data bytes are not a whole number of {stride}-byte points",
                data.len()
            ));
        }
        let n = data.len() / stride;
        let mut xyz: [Option<(usize, NumericType)>; 3] = [None; 3];
        let mut columns = Vec::new();
        for f in &cloud.fields {
            let ty = NumericType::try_from(f.r#type)
                .map_err(|_| format!("field {}: unknown type {}", f.name, f.r#type))?;
            let size = match ty {
                NumericType::Uint8 | NumericType::Int8 => 1,
                NumericType::Uint16 | NumericType::Int16 => 2,
                NumericType::Uint32 | NumericType::Int32 | NumericType::Float32 => 4,
                NumericType::Float64 => 8,
                NumericType::Unknown => return Err(format!("field {}: type UNKNOWN", f.name)),
            };
            let off = f.offset as usize;
            if off + size > stride {
                return Err(format!(
                    "field {} at offset {off} ({size} bytes) overruns the {stride}-byte stride",
                    f.name
                ));
            }
            let at = |i: usize| &data[i * stride + off..i * stride + off + size];
            let float = |b: &[u8]| match ty {
                NumericType::Float64 => f64::from_le_bytes(b.try_into().expect("8 bytes")) as f32,
                NumericType::Float32 => f32::from_le_bytes(b.try_into().expect("4 bytes")),
                _ => int(ty, b) as f32,
            };
            match f.name.as_str() {
                "x" | "y" | "z" => {
                    let c = (f.name.as_bytes()[0] - b'x') as usize;
                    xyz[c] = Some((off, ty));
                }
                _ => {
                    let col = match ty {
                        NumericType::Float32 | NumericType::Float64 => {
                            Column::F32((0..n).map(|i| float(at(i))).collect())
                        }
                        NumericType::Uint8 => Column::U8((0..n).map(|i| at(i)[0]).collect()),
                        _ => Column::U32((0..n).map(|i| int(ty, at(i)) as u32).collect()),
                    };
                    columns.push((f.name.clone(), col));
                }
            }
        }
        let mut points = vec![[0f32; 3]; n];
        for (c, slot) in xyz.iter().enumerate() {
            let (off, ty) = slot.ok_or_else(|| format!("field {} missing", ["x", "y", "z"][c]))?;
            if !matches!(ty, NumericType::Float32 | NumericType::Float64) {
                return Err(format!("field {} is not a float", ["x", "y", "z"][c]));
            }
            let size = if ty == NumericType::Float64 { 8 } else { 4 };
            if off + size > stride {
                return Err(format!("field {} overruns the stride", ["x", "y", "z"][c]));
            }
            for (i, p) in points.iter_mut().enumerate() {
                let b = &data[i * stride + off..i * stride + off + size];
                p[c] = if size == 8 {
                    f64::from_le_bytes(b.try_into().expect("8 bytes")) as f32
                } else {
                    f32::from_le_bytes(b.try_into().expect("4 bytes"))
                };
            }
        }
        Ok(Self {
            time,
            points,
            columns,
        })
    }
}

/// An integer field's value (little-endian) as i64.
fn int(ty: NumericType, b: &[u8]) -> i64 {
    match ty {
        NumericType::Uint8 => i64::from(b[0]),
        NumericType::Int8 => i64::from(b[0] as i8),
        NumericType::Uint16 => i64::from(u16::from_le_bytes([b[0], b[1]])),
        NumericType::Int16 => i64::from(i16::from_le_bytes([b[0], b[1]])),
        NumericType::Uint32 => i64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        NumericType::Int32 => i64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        _ => 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use runup_state::{DtLimit, Particles, Vec3};

    #[test]
    fn layouts_have_the_documented_offsets() {
        let d = PointLayout::default();
        assert_eq!(d.stride(), 25);
        let names: Vec<_> = d.columns().iter().map(|c| (c.0, c.1)).collect();
        assert_eq!(
            names,
            [
                ("x", 0),
                ("y", 4),
                ("z", 8),
                ("speed", 12),
                ("pressure", 16),
                ("density", 20),
                ("kind", 24)
            ]
        );
        let all = PointLayout::new(&PointField::ALL);
        assert_eq!(all.stride(), 12 + 4 + 12 + 4 + 4 + 1 + 4);
        assert_eq!(PointLayout::new(&[]).stride(), 12);
    }

    #[test]
    fn packed_frames_read_back_exactly() {
        let mut particles = Particles::default();
        for i in 0..5 {
            let kind = [Kind::Fluid, Kind::Boundary, Kind::Piston][i % 3];
            particles.push(
                kind,
                Vec3::new(0.5 * i as f64, -1.25, 3.0),
                Vec3::new(3.0, 4.0, -(i as f64)),
                1000.0 + i as f64,
                1.0,
            );
            particles.pressure[i] = 10.0 * i as f64;
        }
        let snap = Snapshot {
            step: 1,
            time: 0.5,
            dt: 1e-3,
            dt_limit: DtLimit::Cfl,
            lost: 0,
            piston_displacement: 0.0,
            piston_velocity: 0.0,
            energy: Default::default(),
            particles: particles.into(),
        };
        let layout = PointLayout::new(&PointField::ALL);
        let mut buf = Vec::new();
        let n = layout.pack(&snap, |k| k != Kind::Boundary, &mut buf);
        assert_eq!(n, 3);
        let cloud = PointCloud {
            point_stride: layout.stride(),
            fields: layout.packed_fields(),
            data: buf.into(),
            ..Default::default()
        };
        let f = PointFrame::from_cloud(&cloud, 0.5).unwrap();
        // Slots 0, 2, 3 are fluid or piston.
        assert_eq!(
            f.points,
            [[0.0, -1.25, 3.0], [1.0, -1.25, 3.0], [1.5, -1.25, 3.0]]
        );
        assert_eq!(f.column("kind"), Some(&Column::U8(vec![0, 2, 0])));
        assert_eq!(f.column("id"), Some(&Column::U32(vec![0, 2, 3])));
        assert_eq!(
            f.column("density"),
            Some(&Column::F32(vec![1000.0, 1002.0, 1003.0]))
        );
        assert_eq!(f.column("vz"), Some(&Column::F32(vec![0.0, -2.0, -3.0])));
        assert_eq!(f.column("speed").unwrap().get(0), 5.0);
        let mut bad = cloud.clone();
        bad.point_stride = 7;
        assert!(PointFrame::from_cloud(&bad, 0.0).is_err());
    }
}
