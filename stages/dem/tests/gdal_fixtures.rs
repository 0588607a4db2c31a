//! GeoTIFF and SRTM readers on files written by GDAL (`gdal_translate`, Debian package
//! gdal-bin), an independent writer: each fixture is made at test time from an ESRI ASCII grid
//! and must read back to the grid the ESRI reader gives. Ignored when `gdal_translate` did not
//! run at build time (`cfg(runup_gdal)`, see `build.rs`); CI installs it.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use runup_dem::{parse_esri_ascii, read_grid, Crs, MapGrid};

/// Fails unless `gdal_translate` runs (the tests are ignored where it did not at build time).
fn need_gdal() {
    let ok = Command::new("gdal_translate")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(ok, "gdal_translate not found (apt-get install gdal-bin)");
}

use common::translate;

/// The grid of an ESRI ASCII file, as the ESRI reader sees it (map coordinates).
fn asc_grid(path: &Path) -> MapGrid {
    read_grid(path, None, None).unwrap_or_else(|e| panic!("{e}"))
}

/// `b` has `a`'s shape, georeference and values (after `round` for integer samples).
fn same(a: &MapGrid, b: &MapGrid, round: fn(f64) -> f64, tol: f64) {
    assert_eq!((a.ncols, a.nrows), (b.ncols, b.nrows));
    assert!((a.dx - b.dx).abs() < 1e-9 * a.dx && (a.dy - b.dy).abs() < 1e-9 * a.dy);
    assert!(
        (a.west - b.west).abs() < 1e-6 * a.dx,
        "{} {}",
        a.west,
        b.west
    );
    assert!(
        (a.south - b.south).abs() < 1e-6 * a.dy,
        "{} {}",
        a.south,
        b.south
    );
    for (k, (&u, &v)) in a.z.iter().zip(&b.z).enumerate() {
        assert!(
            u.is_nan() && v.is_nan() || (round(u) - v).abs() <= tol,
            "node {k}: {u} vs {v}"
        );
    }
}

const SMALL: &str = "ncols 3\nnrows 2\nxllcorner 139.0\nyllcorner 42.0\ncellsize 0.5\n\
                     NODATA_value -9999\n1.5 -9999 3.25\n4 5 -6.5\n";

#[test]
#[cfg_attr(
    not(runup_gdal),
    ignore = "needs gdal_translate at build time (apt-get install gdal-bin)"
)]
fn geotiff_of_every_sample_type_reads_back() {
    need_gdal();
    let dir = tempfile::tempdir().unwrap();
    let asc = dir.path().join("small.asc");
    std::fs::write(&asc, SMALL).unwrap();
    let want = asc_grid(&asc);
    let geo = ["-a_srs", "EPSG:4326", "-a_nodata", "-9999"];
    for (ot, round) in [
        ("Int16", f64::round as fn(f64) -> f64),
        ("Int32", f64::round),
        ("Float32", |v| v),
        ("Float64", |v| v),
    ] {
        let tif = dir.path().join(format!("small_{ot}.tif"));
        translate(&[&["-ot", ot][..], &geo[..]].concat(), &asc, &tif);
        let got = read_grid(&tif, None, None).unwrap_or_else(|e| panic!("{ot}: {e}"));
        same(&want, &got, round, 0.0);
        assert_eq!(got.crs, Some(Crs::Geographic), "{ot}");
        assert!(got.z[4].is_nan(), "{ot}: GDAL_NODATA -9999 is NaN");
    }
    // Pixel-is-point files put the tiepoint on the node itself.
    let tif = dir.path().join("point.tif");
    translate(
        &[
            "-ot",
            "Float32",
            "-mo",
            "AREA_OR_POINT=Point",
            "-a_srs",
            "EPSG:4326",
        ],
        &asc,
        &tif,
    );
    same(&want, &read_grid(&tif, None, None).unwrap(), |v| v, 0.0);

    // All samples NODATA.
    let flat = dir.path().join("flat.asc");
    std::fs::write(
        &flat,
        SMALL.replace("1.5 -9999 3.25\n4 5 -6.5", "5 5 5\n5 5 5"),
    )
    .unwrap();
    let tif = dir.path().join("flat.tif");
    translate(&["-ot", "Int16", "-a_nodata", "5"], &flat, &tif);
    let m = read_grid(&tif, None, None).unwrap_err().to_string();
    assert!(m.contains("no elevation data"), "{m}");

    // Broken files: truncated, and not a TIFF at all.
    let bytes = std::fs::read(dir.path().join("small_Float32.tif")).unwrap();
    let cut = dir.path().join("cut.tif");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let m = read_grid(&cut, None, None).unwrap_err().to_string();
    assert!(m.starts_with(&cut.display().to_string()), "{m}");
    let m = runup_dem::parse_geotiff(b"II*\0garbage", "junk.tif")
        .unwrap_err()
        .to_string();
    assert!(m.starts_with("junk.tif: not a readable TIFF"), "{m}");
}

#[test]
#[cfg_attr(
    not(all(runup_reference_data, runup_gdal)),
    ignore = "reads ../shared/data with gdal_translate: build and run with RUNUP_REFERENCE_DATA \
              set and gdal-bin installed"
)]
fn geotiff_of_the_merewether_lidar_reads_back() {
    let Some(root) = std::env::var_os("RUNUP_REFERENCE_DATA") else {
        panic!("RUNUP_REFERENCE_DATA not set: this test reads ../shared/data");
    };
    need_gdal();
    let asc = PathBuf::from(root).join("dem/merewether/merewether_1m.asc");
    let want = asc_grid(&asc);
    let dir = tempfile::tempdir().unwrap();
    let tif = dir.path().join("merewether.tif");
    translate(&["-ot", "Float32"], &asc, &tif);
    let got = read_grid(&tif, None, None).unwrap();
    assert_eq!(got.crs, Some(Crs::Projected)); // from the .prj, via GDAL's GeoKeys
                                               // Float32 keeps 24 bits: 6e-6 m at 50 m.
    same(&want, &got, |v| v, 1e-5);
}

#[test]
#[cfg_attr(
    not(runup_gdal),
    ignore = "needs gdal_translate at build time (apt-get install gdal-bin)"
)]
fn srtm_tile_written_by_gdal_reads_back() {
    need_gdal();
    // A 3″ tile: 1201 × 1201 nodes on whole-degree corners, so the grid's lower-left corner is
    // half a cell south-west of 42° N 139° E.
    let n = 1201;
    let cell = 1.0 / 1200.0;
    let mut text = format!(
        "ncols {n}\nnrows {n}\nxllcorner {}\nyllcorner {}\ncellsize {cell}\nNODATA_value -32768\n",
        139.0 - cell / 2.0,
        42.0 - cell / 2.0
    );
    for r in 0..n {
        let row: Vec<String> = (0..n)
            .map(|c| match (r, c) {
                (5, 7) => "-32768".to_string(),
                _ => ((r * 7 + c * 3) % 900).to_string(),
            })
            .collect();
        text.push_str(&row.join(" "));
        text.push('\n');
    }
    let dir = tempfile::tempdir().unwrap();
    let asc = dir.path().join("tile.asc");
    std::fs::write(&asc, &text).unwrap();
    let hgt = dir.path().join("N42E139.hgt");
    translate(
        &["-of", "SRTMHGT", "-ot", "Int16", "-a_srs", "EPSG:4326"],
        &asc,
        &hgt,
    );
    let got = read_grid(&hgt, None, None).unwrap_or_else(|e| panic!("{e}"));
    let want = runup_dem::MapGrid {
        crs: Some(Crs::Geographic),
        ..asc_grid(&asc)
    };
    same(&want, &got, |v| v, 0.0);
    assert_eq!((got.west, got.south), (139.0, 42.0));
    assert!(got.node(7, n - 1 - 5).is_nan());
    // And the ESRI text the tile came from parses to the same numbers by the other reader.
    let dem = parse_esri_ascii(&text, "tile.asc").unwrap();
    assert_eq!(dem.node(8, 0), got.node(8, 0));
}
