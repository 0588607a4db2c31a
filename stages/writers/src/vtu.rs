//! ParaView output: one `.vtu` (VTK XML unstructured grid, written with `vtkio`) per frame and
//! a `.pvd` collection indexing them by simulated time; and the same frames as CSV.

use crate::points::{Column, PointFrame, PointLayout};
use crate::{write_atomic, OutputSink, WriteError};
use foxglove::bytes::BytesMut;
use foxglove::messages::PointCloud;
use runup_state::{Kind, Snapshot};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataSet, UnstructuredGridPiece, Version,
    VertexNumbers, Vtk,
};

/// Writes `frame` as a VTK XML unstructured grid: every point a `VTK_VERTEX` cell, positions
/// as Float32, each column as a point-data array of its name (Float32, UInt8 or UInt32),
/// base64-encoded inline. Written to a temporary file and renamed.
pub fn write_vtu(frame: &PointFrame, path: &Path) -> Result<(), WriteError> {
    let n = frame.len() as u64;
    let points: Vec<f32> = frame.points.iter().flatten().copied().collect();
    let point_data = frame
        .columns
        .iter()
        .map(|(name, col)| {
            let a = Attribute::scalars(name.as_str(), 1);
            match col {
                Column::F32(v) => a.with_data(v.clone()),
                Column::U8(v) => a.with_data(v.clone()),
                Column::U32(v) => a.with_data(v.clone()),
            }
        })
        .collect();
    let vtk = Vtk {
        version: Version::new((1, 0)),
        title: format!("runup frame at t = {} s", frame.time),
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data: DataSet::inline(UnstructuredGridPiece {
            points: points.into(),
            cells: Cells {
                cell_verts: VertexNumbers::XML {
                    connectivity: (0..n).collect(),
                    offsets: (1..=n).collect(),
                },
                types: vec![CellType::Vertex; n as usize],
            },
            data: Attributes {
                point: point_data,
                cell: Vec::new(),
            },
        }),
    };
    let mut bytes = Vec::new();
    vtk.write_xml(&mut bytes).map_err(|e| WriteError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    })?;
    write_atomic(path, &bytes)
}

/// Writes `frame` as CSV: a header `x,y,z,<columns>` then one line per point, floats printed
/// as the shortest text that parses back to the same f32.
pub fn write_csv(frame: &PointFrame, path: &Path) -> Result<(), WriteError> {
    let mut s = String::from("x,y,z");
    for (name, _) in &frame.columns {
        s.push(',');
        s.push_str(name);
    }
    s.push('\n');
    for (i, p) in frame.points.iter().enumerate() {
        let _ = write!(s, "{},{},{}", p[0], p[1], p[2]);
        for (_, col) in &frame.columns {
            let _ = match col {
                Column::F32(v) => write!(s, ",{}", v[i]),
                Column::U8(v) => write!(s, ",{}", v[i]),
                Column::U32(v) => write!(s, ",{}", v[i]),
            };
        }
        s.push('\n');
    }
    write_atomic(path, s.as_bytes())
}

/// A ParaView `.pvd` collection: `(time, file)` entries, rewritten atomically on every
/// [`add`](Self::add) so the index on disk always names complete files.
#[derive(Debug)]
pub struct PvdIndex {
    path: PathBuf,
    entries: Vec<(f64, String)>,
}

impl PvdIndex {
    /// An empty index to be written at `path`.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self {
            path: path.into(),
            entries: Vec::new(),
        }
    }

    /// Adds `file` (relative to the index's folder) at simulated time `time` and rewrites the
    /// index.
    pub fn add(&mut self, time: f64, file: &str) -> Result<(), WriteError> {
        self.entries.push((time, file.to_string()));
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" \
             byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for (t, f) in &self.entries {
            let _ = writeln!(
                s,
                "    <DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{}\"/>",
                xml_escape(f)
            );
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        write_atomic(&self.path, s.as_bytes())
    }

    /// Entries so far.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether no entry was added.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// File name of the `index`-th VTU frame.
pub fn vtu_name(index: usize) -> String {
    format!("particles_{index:06}.vtu")
}

/// Live ParaView output: the fluid and piston particles of every `every`-th frame as
/// `particles_NNNNNN.vtu` in `dir`, indexed by `particles.pvd`, and the fixed boundary
/// particles of the first frame as `boundary.vtu`. Fields as in the MCAP's point clouds (the
/// frames are packed with the same [`PointLayout`] and read back, so a VTU holds the values
/// the MCAP holds).
#[derive(Debug)]
pub struct VtuSeries {
    dir: PathBuf,
    layout: PointLayout,
    every: u64,
    seen: u64,
    pvd: PvdIndex,
}

impl VtuSeries {
    /// Creates `dir` and a series that writes every `every`-th frame (≥ 1).
    pub fn create(
        dir: impl Into<PathBuf>,
        layout: PointLayout,
        every: u64,
    ) -> Result<Self, WriteError> {
        let dir = dir.into();
        std::fs::create_dir_all(&dir).map_err(|e| WriteError::io(&dir, e))?;
        Ok(Self {
            pvd: PvdIndex::new(dir.join("particles.pvd")),
            dir,
            layout,
            every: every.max(1),
            seen: 0,
        })
    }

    fn frame_of(&self, snap: &Snapshot, keep: impl Fn(Kind) -> bool) -> PointFrame {
        let mut buf = BytesMut::new();
        self.layout.pack(snap, keep, &mut buf);
        let cloud = PointCloud {
            point_stride: self.layout.stride(),
            fields: self.layout.packed_fields(),
            data: buf.freeze(),
            ..Default::default()
        };
        // The time the MCAP log stores (whole ns), so `runup export` writes the same files.
        let time = crate::sim_time_nanos(snap.time) as f64 * 1e-9;
        PointFrame::from_cloud(&cloud, time).expect("our own layout reads back")
    }
}

impl OutputSink for VtuSeries {
    fn frame(&mut self, snap: &Snapshot) -> Result<(), WriteError> {
        if self.seen == 0 {
            let b = self.frame_of(snap, |k| k == Kind::Boundary);
            write_vtu(&b, &self.dir.join("boundary.vtu"))?;
        }
        if self.seen.is_multiple_of(self.every) {
            let f = self.frame_of(snap, |k| k != Kind::Boundary);
            let name = vtu_name(self.pvd.len());
            write_vtu(&f, &self.dir.join(&name))?;
            self.pvd.add(snap.time, &name)?;
        }
        self.seen += 1;
        Ok(())
    }

    fn finish(&mut self) -> Result<(), WriteError> {
        Ok(())
    }
}
