//! Every reader on the real reference files (when `RUNUP_REFERENCE_DATA` is set; ignored
//! otherwise), and the projection of a geographic DEM checked against geodesic distances.
//!
//! Independent values: read with a few lines of plain Python 3 (no numpy) from the same files:
//! XYZ: `pts = [tuple(map(float, l.split())) for l in open(f)]`, unique sorted x and y give the
//! grid lines, `{(x, y): z}` the values; topotype 2: the 6 header lines, then the values in
//! file order, node (col, row from the south) = `vals[(nrows-1-row)*ncols + col]`.

use std::path::PathBuf;

use runup_dem::{load, read_grid, Crs, DemConfig, MapGrid};

fn data(rel: &str) -> Option<PathBuf> {
    let Some(root) = std::env::var_os("RUNUP_REFERENCE_DATA") else {
        panic!("RUNUP_REFERENCE_DATA not set: this test reads ../shared/data");
    };
    Some(PathBuf::from(root).join(rel))
}

fn read(path: &std::path::Path) -> MapGrid {
    read_grid(path, None, None).unwrap_or_else(|e| panic!("{e}"))
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
#[cfg_attr(
    not(runup_reference_data),
    ignore = "reads ../shared/data: build and run with RUNUP_REFERENCE_DATA set"
)]
fn okushiri_monai_xyz_has_the_right_grid_and_values() {
    let Some(path) = data("dem/okushiri/monai_coast_MO01.xyz") else {
        return;
    };
    let g = read(&path);
    assert_eq!((g.ncols, g.nrows), (90, 276));
    let (x0, x1, y0, y1) = g.extent();
    // Python: min/max of the unique x and y.
    assert!(
        close(x0, 139.411_234_6, 1e-9) && close(x1, 139.433_209_9, 1e-9),
        "{x0} {x1}"
    );
    assert!(
        close(y0, 42.077_901_2, 1e-9) && close(y1, 42.145_802_5, 1e-9),
        "{y0} {y1}"
    );
    assert!(close(g.dx, 0.000_246_913_5, 1e-9) && close(g.dy, 0.000_246_913_8, 1e-9));
    // Python: d[(xs[c], ys[r])] for (col, row from the south).
    assert_eq!(g.node(0, 0), -32.06);
    assert_eq!(g.node(89, 0), 49.75);
    assert_eq!(g.node(0, 275), -3.05);
    assert_eq!(g.node(89, 275), 50.0);
    assert_eq!(g.node(45, 138), -6.59);
    assert_eq!(g.node(10, 200), -21.94);
    let zmin = g.z.iter().copied().fold(f64::INFINITY, f64::min);
    let zmax = g.z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert_eq!((zmin, zmax), (-34.47, 50.0));
    assert_eq!(g.crs, None); // the file does not say ...
    assert_eq!(g.guess_crs(), Crs::Geographic); // ... but the numbers are lon/lat
}

#[test]
#[cfg_attr(
    not(runup_reference_data),
    ignore = "reads ../shared/data: build and run with RUNUP_REFERENCE_DATA set"
)]
fn okushiri_aonae_xyz_has_non_square_cells() {
    let Some(path) = data("dem/okushiri/aonae_AO15.xyz") else {
        return;
    };
    let g = read(&path);
    assert_eq!((g.ncols, g.nrows), (267, 280));
    // Python: (max - min)/(n - 1) of the unique coordinates.
    assert!(close(g.dx, 0.000_246_913_5, 1e-9) && close(g.dy, 0.000_148_148_0, 1e-9));
    assert_eq!((g.west, g.south), (139.434_197_5, 42.031_185_2));
    assert_eq!(g.node(0, 0), -18.7);
    assert_eq!(g.node(266, 0), -92.14);
    assert_eq!(g.node(0, 279), 50.0);
    assert_eq!(g.node(266, 279), 47.8);
    assert_eq!(g.node(133, 140), -9.17);
    assert_eq!(g.node(10, 200), 49.75);
}

#[test]
#[cfg_attr(
    not(runup_reference_data),
    ignore = "reads ../shared/data: build and run with RUNUP_REFERENCE_DATA set"
)]
fn kahului_topotype_2_has_the_right_grid_and_values() {
    let Some(path) = data("dem/kahului/kahului_1arcsec.tt2") else {
        return;
    };
    let g = read(&path);
    assert_eq!((g.ncols, g.nrows), (65, 46));
    assert_eq!((g.dx, g.dy), (2.803_377_563_23e-4, 2.803_377_563_23e-4));
    // xlower/ylower name the south-west node.
    assert_eq!(
        (g.west, g.south),
        (203.519_043_184_559_3, 20.890_087_455_877_43)
    );
    // Python: vals[(nrows-1-row)*ncols + col].
    assert_eq!(g.node(0, 0), 11.339);
    assert_eq!(g.node(64, 0), 1.339);
    assert_eq!(g.node(0, 45), 3.339);
    assert_eq!(g.node(64, 45), -2.886_275);
    assert_eq!(g.node(32, 23), -11.792_81);
    assert_eq!(g.z.iter().filter(|z| z.is_nan()).count(), 0);
    let zmin = g.z.iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(zmin, -16.682_24);
    assert_eq!(g.guess_crs(), Crs::Geographic);
}

#[test]
#[cfg_attr(
    not(runup_reference_data),
    ignore = "reads ../shared/data: build and run with RUNUP_REFERENCE_DATA set"
)]
fn etopo_topotype_with_rows_on_lines_reads_too() {
    let Some(path) = data("dem/etopo/etopo1_10min_tiny.tt2") else {
        return;
    };
    let g = read(&path);
    assert_eq!((g.ncols, g.nrows, g.west, g.south), (7, 4, -125.0, 48.0));
    // Python, as above.
    assert_eq!(g.node(0, 0), -110.0);
    assert_eq!(g.node(6, 0), 636.0);
    assert_eq!(g.node(0, 3), -89.0);
    assert_eq!(g.node(6, 3), 507.0);
    assert_eq!(g.node(3, 2), 48.0);
}

#[test]
#[cfg_attr(
    not(runup_reference_data),
    ignore = "reads ../shared/data: build and run with RUNUP_REFERENCE_DATA set"
)]
fn merewether_prj_says_projected() {
    let Some(path) = data("dem/merewether/merewether_1m.asc") else {
        return;
    };
    let g = read(&path);
    assert_eq!(g.crs, Some(Crs::Projected));
    assert!(g.crs_text.as_deref().unwrap_or("").contains("UTM"));
    // The grid as the ESRI reader gives it (tests/merewether.rs checks those values).
    assert_eq!((g.ncols, g.nrows), (321, 416));
    assert_eq!(g.node(160, 208), 19.3469);
    let cfg: DemConfig =
        toml::from_str(&format!("path = {:?}", path.display().to_string())).unwrap();
    let dem = load(&cfg).unwrap();
    assert!(dem.projection.is_none());
    assert_eq!(dem.node(160, 208), 19.3469); // used node for node, no resampling
}

/// Local-frame distances between nodes of the Monai DEM against the WGS84 geodesic
/// (Karney's algorithm: geographiclib 2.1 for Python, `Geodesic.WGS84.Inverse(lat1, lon1,
/// lat2, lon2)['s12']`), and heights at the same places in both frames.
#[test]
#[cfg_attr(
    not(runup_reference_data),
    ignore = "reads ../shared/data: build and run with RUNUP_REFERENCE_DATA set"
)]
fn okushiri_local_frame_keeps_geodesic_distances() {
    let Some(path) = data("dem/okushiri/monai_coast_MO01.xyz") else {
        return;
    };
    let cfg: DemConfig =
        toml::from_str(&format!("path = {:?}", path.display().to_string())).unwrap();
    let dem = load(&cfg).unwrap_or_else(|e| panic!("{e}"));
    assert!(dem.projection.is_some());
    let sw = (139.411_234_6, 42.077_901_2);
    let se = (139.433_209_9, 42.077_901_2);
    let nw = (139.411_234_6, 42.145_802_5);
    let ne = (139.433_209_9, 42.145_802_5);
    let c = (139.422_345_7, 42.111_975_3);
    let pairs = [
        (sw, ne, 7758.0618),
        (se, nw, 7758.0618),
        (sw, se, 1818.4480),
        (sw, nw, 7542.1679),
        (c, ne, 3863.2691),
    ];
    for (a, b, geodesic) in pairs {
        let pa = dem.map_to_local(a.0, a.1);
        let pb = dem.map_to_local(b.0, b.1);
        let d = ((pa.0 - pb.0).powi(2) + (pa.1 - pb.1).powi(2)).sqrt();
        let rel = (d / geodesic - 1.0).abs();
        // The issue asks for 0.1 %; a TM about the DEM's centre does ~1e-6 here.
        assert!(
            rel < 1e-3,
            "{a:?}-{b:?}: {d} m vs geodesic {geodesic} m ({rel:e})"
        );
        assert!(
            rel < 1e-5,
            "{a:?}-{b:?}: {d} m vs geodesic {geodesic} m ({rel:e})"
        );
    }
    // Resampled spacing: the smaller node spacing in metres (dx·cos φ ≈ 20.4 m).
    assert!(close(dem.grid.cell, 20.43, 0.02), "{}", dem.grid.cell);
    // The terrain at a node's position in the local frame is that node's elevation, to within
    // what bilinear resampling of a ~20 m grid moves it.
    let g = read(&path);
    let (x, y) = dem.map_to_local(g.node_xy(45, 138).0, g.node_xy(45, 138).1);
    let z = dem.height_at(x, y).unwrap();
    assert!(close(z, -6.59, 0.5), "{z}");
    // And map_to_local / local_to_map are inverse (1e-8 degrees: about 1 mm).
    let (lon, lat) = dem.local_to_map(x, y);
    assert!(close(lon, g.node_xy(45, 138).0, 1e-8) && close(lat, g.node_xy(45, 138).1, 1e-8));
}

/// `dem.format` overrides the extension; an unknown extension without it is an error naming
/// the key.
#[test]
#[cfg_attr(
    not(runup_reference_data),
    ignore = "reads ../shared/data: build and run with RUNUP_REFERENCE_DATA set"
)]
fn format_key_overrides_the_extension() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("grid.dat");
    std::fs::write(
        &path,
        "3 ncols\n2 nrows\n0 xlower\n0 ylower\n10 cellsize\n-9999 nodata_value\n1 2 3\n4 5 6\n",
    )
    .unwrap();
    let m = read_grid(&path, None, None).unwrap_err().to_string();
    assert!(m.contains("dem.format"), "{m}");
    let text = format!("path = {:?}\nformat = \"tt3\"", path.display().to_string());
    let cfg: DemConfig = toml::from_str(&text).unwrap();
    let dem = load(&cfg).unwrap();
    // Node-registered: the south-west node at map (0, 0), so the corner is half a cell out.
    assert_eq!(
        (dem.grid.ncols, dem.grid.nrows, dem.grid.cell),
        (3, 2, 10.0)
    );
    assert_eq!(dem.grid.origin, (-5.0, -5.0));
    assert_eq!(dem.node(0, 0), 4.0);
}
