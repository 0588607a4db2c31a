//! Rasters written in a DEM's own coordinate system, read back by GDAL (`gdalinfo -json`,
//! `gdallocationinfo`, Debian package gdal-bin), an independent reader: the coordinate system
//! (EPSG code), the georeference, NODATA and the value at known cells. Ignored when
//! `gdal_translate` did not run at build time (`cfg(runup_gdal)`, see `build.rs`); CI installs
//! gdal-bin, so there they run.

use std::path::Path;
use std::process::Command;

use runup_dem::{
    prepare, read_grid, write_ascii_raster, write_geotiff, Crs, Dem, DemConfig, MapRaster,
    US_SURVEY_FOOT,
};

fn run(tool: &str, args: &[&str]) -> String {
    let out = Command::new(tool)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("{tool} not found ({e}): apt-get install gdal-bin"));
    assert!(
        out.status.success(),
        "{tool} {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn gdalinfo(path: &Path) -> serde_json::Value {
    serde_json::from_str(&run("gdalinfo", &["-json", path.to_str().unwrap()])).unwrap()
}

/// The value GDAL reads at map `(x, y)` of `path`.
fn value_at(path: &Path, x: f64, y: f64) -> f64 {
    let (x, y) = (format!("{x}"), format!("{y}"));
    let out = run(
        "gdallocationinfo",
        &["-valonly", "-geoloc", path.to_str().unwrap(), &x, &y],
    );
    out.trim()
        .parse()
        .unwrap_or_else(|_| panic!("gdallocationinfo gave {out:?}"))
}

fn cfg(path: &Path) -> DemConfig {
    toml::from_str(&format!("path = {:?}", path.display().to_string())).unwrap()
}

/// Writes `raster` as `STEM.asc`, `STEM.prj` (if any) and `STEM.tif` as the writers do.
fn write_all(dir: &Path, stem: &str, raster: &MapRaster, dem: &Dem) -> (String, String) {
    let asc = dir.join(format!("{stem}.asc"));
    let mut text = Vec::new();
    write_ascii_raster(raster, &mut text).unwrap();
    std::fs::write(&asc, text).unwrap();
    if let Some(prj) = dem.crs.prj_text() {
        std::fs::write(dir.join(format!("{stem}.prj")), prj).unwrap();
    }
    let tif = dir.join(format!("{stem}.tif"));
    let mut bytes = std::io::Cursor::new(Vec::new());
    write_geotiff(raster, &dem.crs, &mut bytes).unwrap();
    std::fs::write(&tif, bytes.into_inner()).unwrap();
    (asc.display().to_string(), tif.display().to_string())
}

fn geo_transform(info: &serde_json::Value) -> Vec<f64> {
    info["geoTransform"]
        .as_array()
        .expect("a geoTransform")
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

/// A projected DEM in US survey feet (a GeoTIFF gdal_translate writes with EPSG:2227, NAD83
/// California zone 3 ftUS): read in metres, written back in feet on the same cells, with the
/// same EPSG code; GDAL finds the values at the same places.
#[test]
#[cfg_attr(
    not(runup_gdal),
    ignore = "needs gdal_translate at build time (apt-get install gdal-bin)"
)]
fn projected_dem_in_us_feet_round_trips_through_gdal() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("feet.asc");
    std::fs::write(
        &src,
        "ncols 4\nnrows 3\nxllcorner 6000000\nyllcorner 2100000\ncellsize 10\n\
         NODATA_value -9999\n1 2 3 4\n5 -9999 7 8\n9 10 11 12.5\n",
    )
    .unwrap();
    let tif_in = dir.path().join("feet.tif");
    run(
        "gdal_translate",
        &[
            "-q",
            "-a_srs",
            "EPSG:2227",
            "-ot",
            "Float32",
            src.to_str().unwrap(),
            tif_in.to_str().unwrap(),
        ],
    );
    let grid = read_grid(&tif_in, None, None).unwrap();
    assert_eq!((grid.crs, grid.epsg), (Some(Crs::Projected), Some(2227)));
    assert!((grid.units.linear - US_SURVEY_FOOT).abs() < 1e-15);
    // Node (0, 0) is the south-west cell's centre, 5 ft in from the corner, in metres.
    assert!(
        (grid.west - 6_000_005.0 * US_SURVEY_FOOT).abs() < 1e-6,
        "{}",
        grid.west
    );
    assert!((grid.dx - 10.0 * US_SURVEY_FOOT).abs() < 1e-9);
    let dem = prepare(grid, &cfg(&tif_in)).unwrap();
    let raster = dem.georef().map_raster(&dem.grid, &dem.z);
    let (_, tif) = write_all(dir.path(), "out", &raster, &dem);
    let tif = Path::new(&tif);
    let info = gdalinfo(tif);
    assert_eq!(
        info["stac"]["proj:epsg"], 2227,
        "{}",
        info["coordinateSystem"]
    );
    assert_eq!(info["bands"][0]["noDataValue"], -9999.0);
    assert_eq!(info["bands"][0]["type"], "Float32");
    let gt = geo_transform(&info);
    // Back in feet to 1 µft: west edge, cell, north edge.
    for (got, want) in gt
        .iter()
        .zip([6_000_000.0, 10.0, 0.0, 2_100_030.0, 0.0, -10.0])
    {
        assert!((got - want).abs() < 1e-6, "{gt:?}");
    }
    // Cell centres in feet: (6000005, 2100025) is the north-west cell (1), (6000035, 2100005)
    // the south-east one (12.5), the NODATA cell reads -9999.
    assert_eq!(value_at(tif, 6_000_005.0, 2_100_025.0), 1.0);
    assert_eq!(value_at(tif, 6_000_035.0, 2_100_005.0), 12.5);
    assert_eq!(value_at(tif, 6_000_015.0, 2_100_015.0), -9999.0);
}

/// A projected DEM with a WKT `.prj` naming EPSG:32756 (WGS 84 / UTM zone 56S): the `.prj` is
/// copied beside the ASCII grid, which GDAL then places in that system; the GeoTIFF carries
/// the code in its GeoKeys.
#[test]
#[cfg_attr(
    not(runup_gdal),
    ignore = "needs gdal_translate at build time (apt-get install gdal-bin)"
)]
fn projected_dem_with_a_prj_is_written_in_its_crs() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("utm.asc");
    std::fs::write(
        &src,
        "ncols 3\nnrows 2\nxllcorner 382000\nyllcorner 6354000\ncellsize 2\n\
         NODATA_value -9999\n1.25 2 3\n4 5 6\n",
    )
    .unwrap();
    let wkt = run("gdalsrsinfo", &["-o", "wkt1", "EPSG:32756"]);
    std::fs::write(dir.path().join("utm.prj"), wkt.trim()).unwrap();
    let dem = prepare(read_grid(&src, None, None).unwrap(), &cfg(&src)).unwrap();
    assert_eq!(dem.crs.epsg, Some(32756));
    let raster = dem.georef().map_raster(&dem.grid, &dem.z);
    let (asc, tif) = write_all(dir.path(), "depth", &raster, &dem);
    for path in [&asc, &tif] {
        let path = Path::new(path);
        let info = gdalinfo(path);
        assert_eq!(info["stac"]["proj:epsg"], 32756, "{path:?}");
        assert_eq!(info["bands"][0]["noDataValue"], -9999.0, "{path:?}");
        let gt = geo_transform(&info);
        assert_eq!(
            gt,
            [382_000.0, 2.0, 0.0, 6_354_004.0, 0.0, -2.0],
            "{path:?}"
        );
        assert_eq!(value_at(path, 382_001.0, 6_354_003.0), 1.25, "{path:?}");
        assert_eq!(value_at(path, 382_005.0, 6_354_001.0), 6.0, "{path:?}");
    }
}

/// A lon/lat DEM (no `.prj`: runup takes it as WGS84) is projected to the local frame and
/// resampled; a raster of the local frame is written back on the file's own lon/lat lattice,
/// EPSG:4326, and GDAL reads at each file node the terrain there, to within what the nearest
/// local cell allows: |∇z| · cell/√2 (the plane's slope is under 0.025 m/m, the cell ~20 m:
/// 0.4 m).
#[test]
#[cfg_attr(
    not(runup_gdal),
    ignore = "needs gdal_translate at build time (apt-get install gdal-bin)"
)]
fn lonlat_dem_is_written_back_on_its_own_lattice() {
    let dir = tempfile::tempdir().unwrap();
    let (nc, nr, step) = (40, 30, 0.000_25);
    let (west, south) = (139.41, 42.08);
    let plane = |lon: f64, lat: f64| 2000.0 * (lon - west) - 1000.0 * (lat - south) + 10.0;
    let mut text = format!(
        "ncols {nc}\nnrows {nr}\nxllcenter {west}\nyllcenter {south}\ncellsize {step}\n\
         NODATA_value -9999\n"
    );
    for r in (0..nr).rev() {
        let row: Vec<String> = (0..nc)
            .map(|c| format!("{}", plane(west + c as f64 * step, south + r as f64 * step)))
            .collect();
        text.push_str(&row.join(" "));
        text.push('\n');
    }
    let src = dir.path().join("lonlat.asc");
    std::fs::write(&src, text).unwrap();
    let dem = prepare(read_grid(&src, None, None).unwrap(), &cfg(&src)).unwrap();
    assert!(dem.projection.is_some());
    let raster = dem.georef().map_raster(&dem.grid, &dem.z);
    // On the file's lattice: cells of the file's step, centres on its nodes.
    assert!((raster.cell - step).abs() < 1e-15);
    for (corner, first) in [(raster.corner.0, west), (raster.corner.1, south)] {
        let k = (corner + step / 2.0 - first) / step;
        assert!((k - k.round()).abs() < 1e-6, "{k}");
    }
    let (asc, tif) = write_all(dir.path(), "arrival", &raster, &dem);
    let slope = 2000.0 / 82_000.0_f64.min(111_000.0) + 1000.0 / 111_000.0;
    let tol = slope * dem.grid.cell / 2f64.sqrt() + 1e-3;
    assert!(tol < 0.5, "{tol}");
    for path in [&asc, &tif] {
        let path = Path::new(path);
        let info = gdalinfo(path);
        assert_eq!(info["stac"]["proj:epsg"], 4326, "{path:?}");
        assert_eq!(info["bands"][0]["noDataValue"], -9999.0);
        let gt = geo_transform(&info);
        assert!(
            (gt[1] - step).abs() < 1e-12 && (gt[5] + step).abs() < 1e-12,
            "{gt:?}"
        );
        // File nodes well inside the projected DEM hold the terrain there.
        for (c, r) in [(5, 5), (20, 15), (33, 24), (12, 22)] {
            let (lon, lat) = (west + c as f64 * step, south + r as f64 * step);
            let v = value_at(path, lon, lat);
            assert!(
                (v - plane(lon, lat)).abs() <= tol,
                "{path:?} node ({c}, {r}): {v} vs {}",
                plane(lon, lat)
            );
        }
        // Lattice nodes outside the local grid (the inscribed rectangle of the projected
        // outline leaves out corners of the lon/lat box) are NODATA.
        let k = raster
            .values
            .iter()
            .position(|v| v.is_nan())
            .expect("a NODATA cell");
        let (c, r) = (k % raster.ncols, k / raster.ncols);
        let (lon, lat) = (
            raster.corner.0 + (c as f64 + 0.5) * step,
            raster.corner.1 + (r as f64 + 0.5) * step,
        );
        assert_eq!(
            value_at(path, lon, lat),
            -9999.0,
            "{path:?} cell ({c}, {r})"
        );
    }
}

/// A DEM whose `.prj` is ESRI WKT without an EPSG code (NAD83 California zone 3 in US feet,
/// as `gdalsrsinfo -o wkt_esri` writes it): coordinates read in feet are scaled to metres;
/// the output `.prj` is that text and the GeoTIFF carries it as GDAL's `ESRI PE String`
/// citation, so GDAL finds the same system (its name and US-foot unit) in both, and the cells
/// are back in feet.
#[test]
#[cfg_attr(
    not(runup_gdal),
    ignore = "needs gdal_translate at build time (apt-get install gdal-bin)"
)]
fn esri_wkt_without_epsg_is_carried_into_the_geotiff() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("esri.asc");
    std::fs::write(
        &src,
        "ncols 2\nnrows 2\nxllcorner 6000000\nyllcorner 2100000\ncellsize 100\n\
         NODATA_value -9999\n1 2\n3 4\n",
    )
    .unwrap();
    let wkt = run("gdalsrsinfo", &["-o", "wkt_esri", "EPSG:2227"]);
    assert!(!wkt.contains("AUTHORITY"), "{wkt}");
    std::fs::write(dir.path().join("esri.prj"), wkt.trim()).unwrap();
    let grid = read_grid(&src, None, None).unwrap();
    assert_eq!((grid.epsg, grid.crs), (None, Some(Crs::Projected)));
    assert!(
        (grid.dx - 100.0 * US_SURVEY_FOOT).abs() < 1e-9,
        "{}",
        grid.dx
    );
    let dem = prepare(grid, &cfg(&src)).unwrap();
    let raster = dem.georef().map_raster(&dem.grid, &dem.z);
    let (asc, tif) = write_all(dir.path(), "speed", &raster, &dem);
    for path in [&asc, &tif] {
        let path = Path::new(path);
        let info = gdalinfo(path);
        let crs = info["coordinateSystem"]["wkt"].as_str().unwrap_or("");
        assert!(
            crs.contains("California") && crs.contains("US survey foot"),
            "{path:?}: {crs}"
        );
        let gt = geo_transform(&info);
        assert!(
            (gt[0] - 6_000_000.0).abs() < 1e-6 && (gt[1] - 100.0).abs() < 1e-9,
            "{gt:?}"
        );
        assert_eq!(value_at(path, 6_000_150.0, 2_100_050.0), 4.0, "{path:?}");
    }
}
