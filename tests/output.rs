//! The run's outputs as other tools see them: the wave-maker box against the piston particles,
//! VTU files against the MCAP (read by our own reader, `common::vtu`, and, where `RUNUP_PYTHON`
//! was set at build time, by Python's `meshio`; that test is ignored otherwise), `runup export`
//! against the live VTU output, and `runup info` / `runup export` on a log cut short.

mod common;

use foxglove::messages::{PointCloud, SceneUpdate};
use foxglove::Decode;
use runup::pipeline::{run, RunOptions};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// A tank with a piston on its west side, a frame every 0.01 s for 0.08 s.
fn piston_tank(extra: &str) -> String {
    common::tank(
        [0.6, 0.1, 0.3],
        [[0.1, 0.0, 0.0], [0.6, 0.1, 0.15]],
        0.02,
        0.08,
        &format!(
            "[wavemaker]\nstart = [0.05, 0.1]\nend = [0.05, 0.0]\nv_max = 0.5\nf = 2.5\n\
             stop_time = 0.4\ntop = 0.1\n\n[solver.viscosity]\nalpha = 0.05\n\n{extra}"
        ),
    )
    .replace("frame_interval = 0.0", "frame_interval = 0.01")
}

/// xyz and kind of every point of a default-layout cloud.
fn points(cloud: &PointCloud) -> Vec<([f32; 3], u8)> {
    let s = cloud.point_stride as usize;
    assert_eq!(s, 25);
    cloud
        .data
        .chunks(s)
        .map(|p| {
            let f = |o: usize| f32::from_le_bytes(p[o..o + 4].try_into().unwrap());
            ([f(0), f(4), f(8)], p[24])
        })
        .collect()
}

fn messages(path: &Path) -> BTreeMap<String, Vec<(u64, Vec<u8>)>> {
    let bytes = std::fs::read(path).unwrap();
    let mut m: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    for msg in mcap::MessageStream::new(&bytes).unwrap() {
        let msg = msg.unwrap();
        m.entry(msg.channel.topic.clone())
            .or_default()
            .push((msg.log_time, msg.data.to_vec()));
    }
    m
}

#[test]
fn wavemaker_box_holds_the_piston_particles_in_every_frame() {
    let dir = tempfile::tempdir().unwrap();
    let s = run(common::scene(&piston_tank("")), RunOptions::new(dir.path())).unwrap();
    common::assert_losses(
        &s.losses,
        0,
        "wavemaker_box_holds_the_piston_particles_in_every_frame",
    ); // measured: 0
    assert_eq!(s.frames_skipped, 0);
    let m = messages(&dir.path().join("run.mcap"));
    let (frames, boxes) = (&m["/particles"], &m["/wavemaker"]);
    assert_eq!(frames.len() as u64, s.frames_written);
    assert_eq!(boxes.len(), frames.len());
    let mut moved = 0.0f64;
    let mut x0 = None;
    for ((t, cloud), (tb, update)) in frames.iter().zip(boxes) {
        assert_eq!(t, tb);
        let pts = points(&PointCloud::decode(&cloud[..]).unwrap());
        let update = SceneUpdate::decode(&update[..]).unwrap();
        let cube = &update.entities[0].cubes[0];
        let (pose, size) = (cube.pose.unwrap(), cube.size.unwrap());
        let (c, q) = (pose.position.unwrap(), pose.orientation.unwrap());
        // The line runs south, so the box's x axis (along the line) is −y: yaw −90°.
        assert!((q.z + 0.5f64.sqrt()).abs() < 1e-12 && (q.w - 0.5f64.sqrt()).abs() < 1e-12);
        // In the box's frame the piston particles span exactly its size (f32 positions).
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let piston: Vec<_> = pts.iter().filter(|p| p.1 == 2).collect();
        assert!(piston.len() > 10);
        for (p, _) in &piston {
            let d = [p[0] as f64 - c.x, p[1] as f64 - c.y, p[2] as f64 - c.z];
            let local = [-d[1], d[0], d[2]]; // along the line (−y), stroke (+x), up
            for k in 0..3 {
                lo[k] = lo[k].min(local[k]);
                hi[k] = hi[k].max(local[k]);
            }
        }
        for (k, s) in [size.x, size.y, size.z].iter().enumerate() {
            assert!(
                (lo[k] + 0.5 * s).abs() < 1e-6,
                "frame {t}: axis {k}: {lo:?} {size:?}"
            );
            assert!(
                (hi[k] - 0.5 * s).abs() < 1e-6,
                "frame {t}: axis {k}: {hi:?} {size:?}"
            );
        }
        moved = moved.max(c.x - *x0.get_or_insert(c.x));
    }
    // Over 0.08 s the piston moved by the integral of eq. (7) (≈ 1.2 cm, well above f32 noise).
    assert!(moved > 0.005, "the box did not move: {moved}");
}

#[test]
fn vtu_series_matches_the_mcap_and_the_export() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let text = piston_tank(
        "[output]\nvtu_every = 3\nfields = [\"speed\", \"pressure\", \"density\", \"kind\"]\n",
    );
    let s = run(common::scene(&text), RunOptions::new(&out)).unwrap();
    common::assert_losses(&s.losses, 0, "vtu_series_matches_the_mcap_and_the_export"); // measured: 0
    let frames = &messages(&out.join("run.mcap"))["/particles"];
    assert_eq!(frames.len() as u64, s.frames_written);
    // Every 3rd frame: 0, 3, 6, (9 if present).
    let live: Vec<usize> = (0..frames.len()).step_by(3).collect();
    let pvd = std::fs::read_to_string(out.join("vtu/particles.pvd")).unwrap();
    let collection = common::vtu::parse_xml(&pvd);
    let datasets = &collection.child("Collection").children;
    assert_eq!(datasets.len(), live.len(), "{pvd}");
    for (k, &f) in live.iter().enumerate() {
        let file = format!("particles_{k:06}.vtu");
        assert_eq!(datasets[k].attr("file"), Some(file.as_str()));
        let t: f64 = datasets[k].attr("timestep").unwrap().parse().unwrap();
        assert!(
            (t * 1e9 - frames[f].0 as f64).abs() < 1.0,
            "{t} s, {} ns",
            frames[f].0
        );
        let path = out.join(format!("vtu/particles_{k:06}.vtu"));
        let vtu = common::vtu::read_vtu(&path);
        let pts = vtu.array("Points", "").f32s();
        let cloud = PointCloud::decode(&frames[f].1[..]).unwrap();
        let want = points(&cloud);
        let n = want.len();
        assert_eq!((vtu.points, vtu.cells), (n, n));
        assert_eq!(pts.len(), 3 * n);
        for (i, (p, _)) in want.iter().enumerate() {
            assert_eq!(&pts[3 * i..3 * i + 3], p);
        }
        // The arrays, names and types vtkio wrote: the fields as point data, vertex cells.
        assert_eq!(
            vtu.point_data(),
            [
                ("speed", "Float32"),
                ("pressure", "Float32"),
                ("density", "Float32"),
                ("kind", "UInt8")
            ]
        );
        assert_eq!(vtu.scalars.as_deref(), Some("speed"));
        assert_eq!(vtu.array("Points", "").components, 3);
        let ids: Vec<u64> = (0..n as u64).collect();
        assert_eq!(vtu.array("Cells", "connectivity").u64s(), ids);
        let ends: Vec<u64> = (1..=n as u64).collect();
        assert_eq!(vtu.array("Cells", "offsets").u64s(), ends);
        assert_eq!(vtu.array("Cells", "types").bytes, vec![1u8; n]);
        let density = vtu.array("PointData", "density").f32s();
        let kind = &vtu.array("PointData", "kind").bytes;
        for (i, p) in cloud.data.chunks(25).enumerate() {
            assert_eq!(
                density[i],
                f32::from_le_bytes(p[20..24].try_into().unwrap())
            );
            assert_eq!(kind[i], p[24]);
        }
    }

    // `runup export` writes every frame; the ones the run wrote live are the same bytes.
    let exported = dir.path().join("export");
    let st = Command::new(env!("CARGO_BIN_EXE_runup"))
        .arg("export")
        .arg(out.join("run.mcap"))
        .arg("--vtu")
        .arg(&exported)
        .arg("--csv")
        .arg(&exported)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    for (k, &f) in live.iter().enumerate() {
        let a = std::fs::read(out.join(format!("vtu/particles_{k:06}.vtu"))).unwrap();
        let b = std::fs::read(exported.join(format!("particles_{f:06}.vtu"))).unwrap();
        assert!(a == b, "live VTU {k} differs from exported frame {f}");
    }
    assert_eq!(
        std::fs::read(out.join("vtu/boundary.vtu")).unwrap(),
        std::fs::read(exported.join("boundary.vtu")).unwrap()
    );
    // The CSV of the last frame has a header and one line per point, with the MCAP's values.
    let last = frames.len() - 1;
    let csv = std::fs::read_to_string(exported.join(format!("particles_{last:06}.csv"))).unwrap();
    let want = points(&PointCloud::decode(&frames[last].1[..]).unwrap());
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("x,y,z,speed,pressure,density,kind"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), want.len());
    for (row, (p, kind)) in rows.iter().zip(&want) {
        let v: Vec<f32> = row.split(',').map(|c| c.parse().unwrap()).collect();
        assert_eq!(&v[..3], p);
        assert_eq!(v[6], f32::from(*kind));
    }
}

/// Reads the `.pvd` collections and `.vtu` files named on its command line with `meshio`
/// (each `.pvd` parsed with ElementTree, every file it lists read) and prints, per file, the
/// points' and point data's dtype and bytes (hex) and the cells, as JSON.
const MESHIO_READER: &str = r#"
import json, sys
import xml.etree.ElementTree as ET
from pathlib import Path
import meshio
import numpy as np

out = {}
for arg in sys.argv[1:]:
    p = Path(arg)
    if p.suffix == ".pvd":
        files = [p.parent / d.get("file") for d in ET.parse(p).getroot().iter("DataSet")]
    else:
        files = [p]
    for f in files:
        m = meshio.read(f)
        out[f.name] = {
            "points": [m.points.dtype.str, np.ascontiguousarray(m.points).tobytes().hex()],
            "cells": [[c.type, np.asarray(c.data).reshape(-1).astype(np.int64).tolist()]
                      for c in m.cells],
            "point_data": {k: [v.dtype.str, np.ascontiguousarray(v).tobytes().hex()]
                           for k, v in m.point_data.items()},
        }
json.dump(out, sys.stdout)
"#;

/// The bytes of a hex string.
fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

#[test]
#[cfg_attr(
    not(runup_python),
    ignore = "runs Python: build and run with RUNUP_PYTHON naming one with meshio \
              (.ci/run makes it)"
)]
fn meshio_reads_every_vtu_and_pvd_as_our_reader_does() {
    let py = std::env::var("RUNUP_PYTHON")
        .expect("RUNUP_PYTHON not set: this test reads the VTU files with Python's meshio");
    let has_meshio = Command::new(&py)
        .args(["-c", "import meshio, numpy"])
        .status()
        .is_ok_and(|s| s.success());
    assert!(has_meshio, "RUNUP_PYTHON={py} lacks meshio");

    // A run's series with every field (Float32, UInt8 and UInt32 point data).
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let text = piston_tank(
        "[output]\nvtu_every = 2\nfields = [\"speed\", \"velocity\", \"pressure\", \"density\", \
         \"kind\", \"id\"]\n",
    );
    let s = run(common::scene(&text), RunOptions::new(&out)).unwrap();
    common::assert_losses(
        &s.losses,
        0,
        "meshio_reads_every_vtu_and_pvd_as_our_reader_does",
    ); // measured: 0
       // And a frame whose names need escaping, with a NaN, −0 and extreme integers, listed by a
       // collection whose file name needs escaping too.
    let odd = runup_writers::PointFrame {
        time: 1.5,
        points: vec![[f32::NAN, -0.0, 1e-40], [1.0, 2.0, 3.0]],
        columns: vec![
            (
                "p<&>\"'".into(),
                runup_writers::Column::F32(vec![-1.5, f32::INFINITY]),
            ),
            ("k & k".into(), runup_writers::Column::U8(vec![0, 255])),
            ("id".into(), runup_writers::Column::U32(vec![0, u32::MAX])),
        ],
    };
    let odd_dir = dir.path().join("odd");
    std::fs::create_dir_all(&odd_dir).unwrap();
    runup_writers::write_vtu(&odd, &odd_dir.join("a&b <c>.vtu")).unwrap();
    let mut pvd = runup_writers::PvdIndex::new(odd_dir.join("odd.pvd"));
    pvd.add(odd.time, "a&b <c>.vtu").unwrap();

    let vtu_dir = out.join("vtu");
    let reader = Command::new(&py)
        .arg("-c")
        .arg(MESHIO_READER)
        .arg(vtu_dir.join("particles.pvd"))
        .arg(vtu_dir.join("boundary.vtu"))
        .arg(odd_dir.join("odd.pvd"))
        .output()
        .unwrap();
    assert!(
        reader.status.success(),
        "{}",
        String::from_utf8_lossy(&reader.stderr)
    );
    let seen: serde_json::Value = serde_json::from_slice(&reader.stdout).unwrap();
    let seen = seen.as_object().unwrap();
    let frames = messages(&out.join("run.mcap"))["/particles"].len();
    let live = frames.div_ceil(2);
    assert_eq!(seen.len(), live + 2, "{:?}", seen.keys());

    let mut files: Vec<std::path::PathBuf> = (0..live)
        .map(|k| vtu_dir.join(format!("particles_{k:06}.vtu")))
        .collect();
    files.push(vtu_dir.join("boundary.vtu"));
    files.push(odd_dir.join("a&b <c>.vtu"));
    for path in &files {
        let name = path.file_name().unwrap().to_str().unwrap();
        let m = &seen[name];
        let ours = common::vtu::read_vtu(path);
        assert!(ours.points > 0, "{name}");
        assert_eq!(m["points"][0], "<f4", "{name}");
        assert_eq!(
            unhex(m["points"][1].as_str().unwrap()),
            ours.array("Points", "").bytes,
            "{name}: points"
        );
        let ids: Vec<u64> = (0..ours.points as u64).collect();
        assert_eq!(m["cells"], serde_json::json!([["vertex", ids]]), "{name}");
        let data = m["point_data"].as_object().unwrap();
        let ours_data = ours.point_data();
        assert_eq!(data.len(), ours_data.len(), "{name}: {data:?}");
        for (field, ty) in ours_data {
            let dtype = match ty {
                "Float32" => "<f4",
                "UInt8" => "|u1",
                "UInt32" => "<u4",
                t => panic!("{t}"),
            };
            let d = &data[field];
            assert_eq!(d[0], dtype, "{name}: {field}");
            assert_eq!(
                unhex(d[1].as_str().unwrap()),
                ours.array("PointData", field).bytes,
                "{name}: {field}"
            );
        }
    }
    // Our reader read the odd frame's values back, names unescaped.
    let ours = common::vtu::read_vtu(&odd_dir.join("a&b <c>.vtu"));
    let want_pts: Vec<u32> = odd.points.iter().flatten().map(|x| x.to_bits()).collect();
    let got_pts: Vec<u32> = ours
        .array("Points", "")
        .f32s()
        .iter()
        .map(|x| x.to_bits())
        .collect();
    assert_eq!(got_pts, want_pts);
    assert_eq!(
        ours.point_data(),
        [("p<&>\"'", "Float32"), ("k & k", "UInt8"), ("id", "UInt32")]
    );
    assert_eq!(
        ours.array("PointData", "p<&>\"'").f32s(),
        [-1.5, f32::INFINITY]
    );
    assert_eq!(ours.array("PointData", "k & k").bytes, [0, 255]);
    assert_eq!(
        ours.array("PointData", "id").bytes,
        [0u8, 0, 0, 0, 255, 255, 255, 255]
    );
    assert_eq!(ours.scalars.as_deref(), Some("p<&>\"'"));
}

fn runup(args: &[&std::ffi::OsStr]) -> (bool, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_runup"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Messages of `topic` in `runup info`'s table.
fn info_count(info: &str, topic: &str) -> u64 {
    info.lines()
        .find(|l| l.starts_with(&format!("{topic} ")))
        .and_then(|l| l.split_whitespace().nth(2))
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{topic} not in\n{info}"))
}

#[test]
fn info_and_export_read_a_log_cut_short_up_to_its_last_complete_chunk() {
    let dir = tempfile::tempdir().unwrap();
    // Small chunks, so that a cut leaves several complete ones.
    let text = piston_tank("[output]\nchunk_size = 4096\n");
    let s = run(common::scene(&text), RunOptions::new(dir.path())).unwrap();
    common::assert_losses(
        &s.losses,
        0,
        "info_and_export_read_a_log_cut_short_up_to_its_last_complete_chunk",
    ); // measured: 0
    let full_path = dir.path().join("run.mcap");
    let (ok, full, _) = runup(&["info".as_ref(), full_path.as_os_str()]);
    assert!(ok);
    assert!(
        full.contains("complete: summary and footer present"),
        "{full}"
    );
    assert_eq!(info_count(&full, "/particles"), s.frames_written);
    assert_eq!(info_count(&full, "/diagnostics"), s.diagnostics_rows);
    assert_eq!(info_count(&full, "/boundary"), 1);

    // Cut it as `kill -9` would: mid-way through a chunk, no summary, no footer.
    let bytes = std::fs::read(&full_path).unwrap();
    let cut_path = dir.path().join("cut.mcap");
    std::fs::write(&cut_path, &bytes[..bytes.len() * 6 / 10]).unwrap();
    let (ok, cut, _) = runup(&["info".as_ref(), cut_path.as_os_str()]);
    assert!(ok, "{cut}");
    assert!(cut.contains("INCOMPLETE"), "{cut}");
    assert!(cut.contains("read up to the last complete chunk"), "{cut}");
    let n = info_count(&cut, "/particles");
    assert!(n > 0 && n < s.frames_written, "{n} of {}", s.frames_written);

    // Export recovers exactly those frames, equal to the full log's first n.
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let (ok, _, err) = runup(&[
        "export".as_ref(),
        cut_path.as_os_str(),
        "--csv".as_ref(),
        a.as_os_str(),
    ]);
    assert!(ok, "{err}");
    assert!(err.contains("cut short"), "{err}");
    let (ok, _, _) = runup(&[
        "export".as_ref(),
        full_path.as_os_str(),
        "--csv".as_ref(),
        b.as_os_str(),
    ]);
    assert!(ok);
    let count = |d: &Path| {
        std::fs::read_dir(d)
            .unwrap()
            .filter(|e| {
                let name = e.as_ref().unwrap().file_name();
                name.to_string_lossy().starts_with("particles_")
            })
            .count() as u64
    };
    assert_eq!(count(&a), n);
    assert_eq!(count(&b), s.frames_written);
    for k in 0..n as usize {
        let name = format!("particles_{k:06}.csv");
        assert_eq!(
            std::fs::read(a.join(&name)).unwrap(),
            std::fs::read(b.join(&name)).unwrap()
        );
    }

    // Not an MCAP at all: a clear error naming the file.
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"hello").unwrap();
    let (ok, _, err) = runup(&["info".as_ref(), junk.as_os_str()]);
    assert!(!ok);
    assert!(
        err.contains("junk.mcap") && err.contains("not an MCAP"),
        "{err}"
    );
}
