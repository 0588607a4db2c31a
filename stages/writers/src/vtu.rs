//! ParaView output: one `.vtu` per frame and a `.pvd` collection indexing them by simulated
//! time; and the same frames as CSV.
//!
//! The VTU files are VTK XML `UnstructuredGrid` files written here (the layout of VTK's "VTK
//! File Formats", XML section, version 1.0): one `Piece`; the points' positions as a Float32
//! `Points` array; every point a `VTK_VERTEX` cell (`connectivity` 0..n and `offsets` 1..=n as
//! UInt64, `types` all 1 as UInt8); each column of the frame a one-component `PointData`
//! array of its name (Float32, UInt8 or UInt32), the first named the active scalars.
//!
//! **Encoding: base64 inline** (`format="binary"`, `header_type="UInt64"`): each array's text
//! is the base64 (RFC 4648, padded) of its byte count as a little-endian u64 followed by its
//! values, little-endian. Chosen over raw appended data because the file stays well-formed
//! XML, readable by any XML parser (raw bytes after `<AppendedData encoding="raw">` are not
//! XML), and because it is the encoding `vtkio` 0.6, which wrote these files before, used:
//! the same arrays, types, names and base64 text, so old and new files read the same and
//! `docs/outputs.md`'s 56 B/point holds. Raw appended data would take 42 B/point; VTU output
//! is opt-in (`output.vtu_every`) and the MCAP log is the compact record, so the 4/3 is kept.
//!
//! The output is a function of the frame alone (no time stamps, no map order): identical
//! frames give identical bytes. Names are escaped for XML attributes (`xml_escape`).

use crate::points::{Column, PointFrame, PointLayout};
use crate::{write_atomic, OutputSink, WriteError};
use foxglove::messages::PointCloud;
use runup_state::{Kind, Snapshot};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// `VTK_VERTEX`, the cell type of every point.
const VTK_VERTEX: u8 = 1;

/// Writes `frame` as a VTK XML unstructured grid (see the module doc for the layout and the
/// encoding). Written to a temporary file and renamed.
pub fn write_vtu(frame: &PointFrame, path: &Path) -> Result<(), WriteError> {
    write_atomic(path, &vtu_bytes(frame))
}

/// The VTU document of `frame`.
fn vtu_bytes(frame: &PointFrame) -> Vec<u8> {
    let n = frame.len();
    // Points (12 B), connectivity and offsets (8 B each), types (1 B), 4 B per column, as
    // base64, plus the markup.
    let raw_len = n * (29 + 4 * frame.columns.len());
    let mut out = Vec::with_capacity(1024 + 128 * frame.columns.len() + raw_len / 3 * 4);
    let mut s = String::new();
    let _ = write!(
        s,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" \
         byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n    \
         <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">\n"
    );
    match frame.columns.first() {
        Some((name, _)) => {
            let _ = writeln!(s, "      <PointData Scalars=\"{}\">", xml_escape(name));
        }
        None => s.push_str("      <PointData>\n"),
    }
    out.extend_from_slice(s.as_bytes());
    let mut raw = Vec::new();
    for (name, col) in &frame.columns {
        let ty = match col {
            Column::F32(v) => {
                le_bytes(&mut raw, v.iter().map(|x| x.to_le_bytes()));
                "Float32"
            }
            Column::U8(v) => {
                le_bytes(&mut raw, v.iter().map(|x| [*x]));
                "UInt8"
            }
            Column::U32(v) => {
                le_bytes(&mut raw, v.iter().map(|x| x.to_le_bytes()));
                "UInt32"
            }
        };
        let attrs = format!(
            "type=\"{ty}\" Name=\"{}\" format=\"binary\" NumberOfComponents=\"1\"",
            xml_escape(name)
        );
        data_array(&mut out, "        ", &attrs, &raw);
    }
    out.extend_from_slice(b"      </PointData>\n      <CellData/>\n      <Points>\n");
    le_bytes(
        &mut raw,
        frame.points.iter().flatten().map(|x| x.to_le_bytes()),
    );
    data_array(
        &mut out,
        "        ",
        "type=\"Float32\" format=\"binary\" NumberOfComponents=\"3\"",
        &raw,
    );
    out.extend_from_slice(b"      </Points>\n      <Cells>\n");
    let cells = [("connectivity", 0u64), ("offsets", 1u64)];
    for (name, first) in cells {
        le_bytes(&mut raw, (first..first + n as u64).map(u64::to_le_bytes));
        let attrs =
            format!("type=\"UInt64\" Name=\"{name}\" format=\"binary\" NumberOfComponents=\"1\"");
        data_array(&mut out, "        ", &attrs, &raw);
    }
    le_bytes(&mut raw, std::iter::repeat_n([VTK_VERTEX], n));
    data_array(
        &mut out,
        "        ",
        "type=\"UInt8\" Name=\"types\" format=\"binary\" NumberOfComponents=\"1\"",
        &raw,
    );
    out.extend_from_slice(b"      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    out
}

/// Fills `raw` with the 8-byte little-endian byte count of `values` followed by the values.
fn le_bytes<const N: usize>(raw: &mut Vec<u8>, values: impl Iterator<Item = [u8; N]>) {
    raw.clear();
    raw.extend_from_slice(&[0; 8]);
    for v in values {
        raw.extend_from_slice(&v);
    }
    let len = (raw.len() - 8) as u64;
    raw[..8].copy_from_slice(&len.to_le_bytes());
}

/// One `<DataArray attrs>` element on its own line, its text the base64 of `raw`.
fn data_array(out: &mut Vec<u8>, indent: &str, attrs: &str, raw: &[u8]) {
    out.extend_from_slice(indent.as_bytes());
    out.extend_from_slice(b"<DataArray ");
    out.extend_from_slice(attrs.as_bytes());
    out.push(b'>');
    base64_into(out, raw);
    out.extend_from_slice(b"</DataArray>\n");
}

/// Appends the standard base64 (RFC 4648 section 4, `=` padded) of `bytes` to `out`.
fn base64_into(out: &mut Vec<u8>, bytes: &[u8]) {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let sym = |v: u32, shift: u32| ALPHABET[((v >> shift) & 63) as usize];
    out.reserve(bytes.len().div_ceil(3) * 4);
    let mut chunks = bytes.chunks_exact(3);
    for c in &mut chunks {
        let v = (u32::from(c[0]) << 16) | (u32::from(c[1]) << 8) | u32::from(c[2]);
        out.extend_from_slice(&[sym(v, 18), sym(v, 12), sym(v, 6), sym(v, 0)]);
    }
    match *chunks.remainder() {
        [a] => {
            let v = u32::from(a) << 16;
            out.extend_from_slice(&[sym(v, 18), sym(v, 12), b'=', b'=']);
        }
        [a, b] => {
            let v = (u32::from(a) << 16) | (u32::from(b) << 8);
            out.extend_from_slice(&[sym(v, 18), sym(v, 12), sym(v, 6), b'=']);
        }
        _ => {}
    }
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

/// `s` as the text of a double- or single-quoted XML attribute value: `&`, `<`, `>`, `"` and
/// `'` as entities; tab, line feed and carriage return as character references (a parser
/// would turn them into spaces); the characters XML 1.0 cannot hold at all (the other C0
/// controls, U+FFFE, U+FFFF) as U+FFFD.
fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' => out.push_str("&#9;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\u{0}'..='\u{1f}' | '\u{fffe}' | '\u{ffff}' => out.push('\u{fffd}'),
            c => out.push(c),
        }
    }
    out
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
        let mut buf = Vec::new();
        self.layout.pack(snap, keep, &mut buf);
        let cloud = PointCloud {
            point_stride: self.layout.stride(),
            fields: self.layout.packed_fields(),
            data: buf.into(),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Three points with a column of each type; the values' base64 below is what `vtkio` 0.6.3
    /// wrote for this frame (captured before it was replaced).
    fn sample() -> PointFrame {
        PointFrame {
            time: 0.25,
            points: vec![
                [0.0, 1.5, -2.25],
                [3.0, 4.0, 5.0],
                [1e-3, 2e7, f32::MIN_POSITIVE],
            ],
            columns: vec![
                ("speed".into(), Column::F32(vec![1.0, 2.0, 3.0])),
                ("kind".into(), Column::U8(vec![0, 2, 0])),
                ("id".into(), Column::U32(vec![7, 8, 4_000_000_000])),
            ],
        }
    }

    #[test]
    fn base64_matches_the_rfc_4648_test_vectors() {
        for (raw, want) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            let mut out = Vec::new();
            base64_into(&mut out, raw.as_bytes());
            assert_eq!(String::from_utf8(out).unwrap(), want, "{raw:?}");
        }
        let mut out = Vec::new();
        base64_into(&mut out, &[0xfb, 0xff, 0xbf]);
        assert_eq!(out, b"+/+/");
    }

    #[test]
    fn a_frame_is_the_documented_document_with_vtkios_array_bytes() {
        let want = "\
<?xml version=\"1.0\"?>
<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">
  <UnstructuredGrid>
    <Piece NumberOfPoints=\"3\" NumberOfCells=\"3\">
      <PointData Scalars=\"speed\">
        <DataArray type=\"Float32\" Name=\"speed\" format=\"binary\" NumberOfComponents=\"1\">DAAAAAAAAAAAAIA/AAAAQAAAQEA=</DataArray>
        <DataArray type=\"UInt8\" Name=\"kind\" format=\"binary\" NumberOfComponents=\"1\">AwAAAAAAAAAAAgA=</DataArray>
        <DataArray type=\"UInt32\" Name=\"id\" format=\"binary\" NumberOfComponents=\"1\">DAAAAAAAAAAHAAAACAAAAAAoa+4=</DataArray>
      </PointData>
      <CellData/>
      <Points>
        <DataArray type=\"Float32\" format=\"binary\" NumberOfComponents=\"3\">JAAAAAAAAAAAAAAAAADAPwAAEMAAAEBAAACAQAAAoEBvEoM6gJaYSwAAgAA=</DataArray>
      </Points>
      <Cells>
        <DataArray type=\"UInt64\" Name=\"connectivity\" format=\"binary\" NumberOfComponents=\"1\">GAAAAAAAAAAAAAAAAAAAAAEAAAAAAAAAAgAAAAAAAAA=</DataArray>
        <DataArray type=\"UInt64\" Name=\"offsets\" format=\"binary\" NumberOfComponents=\"1\">GAAAAAAAAAABAAAAAAAAAAIAAAAAAAAAAwAAAAAAAAA=</DataArray>
        <DataArray type=\"UInt8\" Name=\"types\" format=\"binary\" NumberOfComponents=\"1\">AwAAAAAAAAABAQE=</DataArray>
      </Cells>
    </Piece>
  </UnstructuredGrid>
</VTKFile>
";
        assert_eq!(String::from_utf8(vtu_bytes(&sample())).unwrap(), want);
    }

    #[test]
    fn an_empty_frame_has_empty_arrays_and_zero_cells() {
        let frame = PointFrame {
            time: 0.0,
            points: Vec::new(),
            columns: vec![("speed".into(), Column::F32(Vec::new()))],
        };
        let text = String::from_utf8(vtu_bytes(&frame)).unwrap();
        assert!(text.contains("<Piece NumberOfPoints=\"0\" NumberOfCells=\"0\">"));
        // Five arrays (speed, points, connectivity, offsets, types), each a zero byte count.
        assert_eq!(
            text.matches(">AAAAAAAAAAA=</DataArray>").count(),
            5,
            "{text}"
        );
        assert_eq!(text.matches("<DataArray ").count(), 5, "{text}");
    }

    #[test]
    fn a_frame_without_columns_has_no_active_scalars() {
        let frame = PointFrame {
            time: 0.0,
            points: vec![[1.0, 2.0, 3.0]],
            columns: Vec::new(),
        };
        let text = String::from_utf8(vtu_bytes(&frame)).unwrap();
        assert!(text.contains("<PointData>\n      </PointData>"), "{text}");
        assert!(!text.contains("Scalars"), "{text}");
    }

    #[test]
    fn names_are_escaped_for_xml_attributes() {
        assert_eq!(
            xml_escape("a&b<\"c\">'d\te\nf\rg\u{1}h\u{ffff}é"),
            "a&amp;b&lt;&quot;c&quot;&gt;&apos;d&#9;e&#10;f&#13;g\u{fffd}h\u{fffd}é"
        );
        let mut frame = sample();
        frame.columns[0].0 = "p<&>\"".into();
        let text = String::from_utf8(vtu_bytes(&frame)).unwrap();
        assert!(
            text.contains("<PointData Scalars=\"p&lt;&amp;&gt;&quot;\">"),
            "{text}"
        );
        assert!(text.contains(" Name=\"p&lt;&amp;&gt;&quot;\" "), "{text}");
    }

    #[test]
    fn the_pvd_lists_every_frame_by_time_with_escaped_names() {
        let dir = tempfile::tempdir().unwrap();
        let mut pvd = PvdIndex::new(dir.path().join("x.pvd"));
        assert!(pvd.is_empty());
        pvd.add(0.0, "a.vtu").unwrap();
        pvd.add(0.125, "b&c.vtu").unwrap();
        assert_eq!(pvd.len(), 2);
        assert_eq!(
            std::fs::read_to_string(dir.path().join("x.pvd")).unwrap(),
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" \
             byte_order=\"LittleEndian\">\n  <Collection>\n    \
             <DataSet timestep=\"0\" group=\"\" part=\"0\" file=\"a.vtu\"/>\n    \
             <DataSet timestep=\"0.125\" group=\"\" part=\"0\" file=\"b&amp;c.vtu\"/>\n  \
             </Collection>\n</VTKFile>\n"
        );
    }

    #[test]
    fn write_vtu_writes_the_document() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.vtu");
        write_vtu(&sample(), &path).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), vtu_bytes(&sample()));
        assert!(!dir.path().join("f.tmp").exists());
    }
}
