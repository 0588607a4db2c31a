//! The GDAL reader (`--features gdal`, `dem.format = "gdal"`) on files `gdal_translate` writes
//! from small ESRI ASCII grids: Erdas Imagine (`.img`, which no native reader reads), a deflated
//! GeoTIFF (which must read the same as through the native reader), a CRS in US survey feet,
//! and the files it must refuse. The tests that run `gdal_translate` are ignored when it did
//! not run at build time (`cfg(runup_gdal)`, see `build.rs`). Without the feature, the one test
//! here checks that `format = "gdal"` is refused with how to build it in.

#[cfg(feature = "gdal")]
mod common;

#[cfg(feature = "gdal")]
mod with_gdal {
    use std::path::Path;

    use runup_dem::{load, parse_grid, read_grid, Crs, DemConfig, Format, MapGrid};

    use super::common::translate;

    fn gdal(path: &Path) -> MapGrid {
        read_grid(path, Some(Format::Gdal), None).unwrap_or_else(|e| panic!("{e}"))
    }

    /// 4 × 3 nodes, 10 m cells, one NODATA; the south row is the file's last.
    const UTM: &str = "ncols 4\nnrows 3\nxllcorner 500000\nyllcorner 2300000\ncellsize 10\n\
                       NODATA_value -9999\n1 2 3 4\n5 -9999 7 8\n9 10 11 12.5\n";

    /// 3 × 2 nodes of 0.5° at 139° E 42° N, one NODATA.
    const LONLAT: &str = "ncols 3\nnrows 2\nxllcorner 139.0\nyllcorner 42.0\ncellsize 0.5\n\
                          NODATA_value -9999\n1.5 -9999 3.25\n4 5 -6.5\n";

    /// Grids equal node for node (NaN where the other is NaN) and in georeference.
    fn same_grid(a: &MapGrid, b: &MapGrid) {
        assert_eq!((a.ncols, a.nrows), (b.ncols, b.nrows));
        assert_eq!((a.dx, a.dy, a.west, a.south), (b.dx, b.dy, b.west, b.south));
        for (k, (u, v)) in a.z.iter().zip(&b.z).enumerate() {
            assert!(u == v || u.is_nan() && v.is_nan(), "node {k}: {u} vs {v}");
        }
    }

    #[test]
    #[cfg_attr(
        not(runup_gdal),
        ignore = "needs gdal_translate at build time (apt-get install gdal-bin)"
    )]
    fn erdas_imagine_in_utm_reads_through_gdal() {
        let dir = tempfile::tempdir().unwrap();
        let asc = dir.path().join("utm.asc");
        std::fs::write(&asc, UTM).unwrap();
        let img = dir.path().join("utm.img");
        translate(
            &["-of", "HFA", "-a_srs", "EPSG:32604", "-a_nodata", "-9999"],
            &asc,
            &img,
        );
        let g = gdal(&img);
        assert_eq!((g.ncols, g.nrows), (4, 3));
        assert_eq!((g.dx, g.dy), (10.0, 10.0));
        // Nodes at pixel centres: half a cell in from the lower-left corner.
        assert_eq!((g.west, g.south), (500_005.0, 2_300_005.0));
        assert_eq!(g.node(3, 0), 12.5);
        assert_eq!(g.node(0, 2), 1.0);
        assert!(g.node(1, 1).is_nan(), "NoData -9999 is NaN");
        assert_eq!(g.crs, Some(Crs::Projected));
        let wkt = g.crs_text.as_deref().unwrap();
        assert!(wkt.contains("UTM zone 4N"), "{wkt}");
        // Same values as the ESRI reader gives for the source grid.
        same_grid(&read_grid(&asc, None, None).unwrap(), &g);
        // `.img` names no native format: with the feature, GDAL reads it by default.
        same_grid(&read_grid(&img, None, None).unwrap(), &g);
        // From bytes (through /vsimem/), as the fuzz targets call it.
        let bytes = std::fs::read(&img).unwrap();
        same_grid(
            &parse_grid(&bytes, Format::Gdal, None, "utm.img").unwrap(),
            &g,
        );

        // The whole `[dem]` path: `format = "gdal"` in a scene, into the local frame.
        let toml = format!("path = {:?}\nformat = \"gdal\"\nvertical_offset = 1.0", img);
        let cfg: DemConfig = toml::from_str(&toml).unwrap();
        let dem = load(&cfg).unwrap();
        assert_eq!(
            (dem.grid.ncols, dem.grid.nrows, dem.grid.cell),
            (4, 3, 10.0)
        );
        assert_eq!(dem.node(3, 0), 13.5);
        assert_eq!(dem.grid.origin, (500_000.0, 2_300_000.0));
    }

    #[test]
    #[cfg_attr(
        not(runup_gdal),
        ignore = "needs gdal_translate at build time (apt-get install gdal-bin)"
    )]
    fn deflated_geotiff_reads_the_same_through_gdal_and_natively() {
        let dir = tempfile::tempdir().unwrap();
        let asc = dir.path().join("lonlat.asc");
        std::fs::write(&asc, LONLAT).unwrap();
        for (ot, point) in [("Float32", false), ("Int16", false), ("Float64", true)] {
            let tif = dir.path().join(format!("lonlat_{ot}.tif"));
            let mut args = vec!["-ot", ot, "-a_srs", "EPSG:4326", "-a_nodata", "-9999"];
            args.extend(["-co", "COMPRESS=DEFLATE"]);
            if point {
                args.extend(["-mo", "AREA_OR_POINT=Point"]);
            }
            translate(&args, &asc, &tif);
            let g = gdal(&tif);
            assert_eq!((g.ncols, g.nrows), (3, 2), "{ot}");
            assert_eq!((g.dx, g.dy), (0.5, 0.5), "{ot}");
            assert_eq!((g.west, g.south), (139.25, 42.25), "{ot}");
            assert_eq!(g.crs, Some(Crs::Geographic), "{ot}");
            assert!(g.node(1, 1).is_nan(), "{ot}");
            let want = if ot == "Int16" { -7.0 } else { -6.5 }; // GDAL rounds half away from 0
            assert_eq!(g.node(2, 0), want, "{ot}");
            let native = read_grid(&tif, Some(Format::Tif), None).unwrap();
            assert_eq!(native.crs, g.crs, "{ot}");
            same_grid(&native, &g);
        }
    }

    #[test]
    #[cfg_attr(
        not(runup_gdal),
        ignore = "needs gdal_translate at build time (apt-get install gdal-bin)"
    )]
    fn a_crs_in_us_survey_feet_is_converted_to_metres() {
        let dir = tempfile::tempdir().unwrap();
        let asc = dir.path().join("feet.asc");
        std::fs::write(
            &asc,
            UTM.replace("500000", "6000000")
                .replace("2300000", "2000000"),
        )
        .unwrap();
        // NAD83 / California zone 3 (ftUS).
        let tif = dir.path().join("feet.tif");
        translate(&["-a_srs", "EPSG:2227", "-a_nodata", "-9999"], &asc, &tif);
        let g = gdal(&tif);
        let ft = 1200.0 / 3937.0;
        assert_eq!(g.crs, Some(Crs::Projected));
        assert!((g.dx - 10.0 * ft).abs() < 1e-12 && (g.dy - 10.0 * ft).abs() < 1e-12);
        assert!((g.west - 6_000_005.0 * ft).abs() < 1e-6, "{}", g.west);
        assert!((g.south - 2_000_005.0 * ft).abs() < 1e-6, "{}", g.south);
        assert_eq!(g.node(3, 0), 12.5); // no band unit: elevations are metres
    }

    #[test]
    #[cfg_attr(
        not(runup_gdal),
        ignore = "needs gdal_translate at build time (apt-get install gdal-bin)"
    )]
    fn scale_offset_feet_and_south_up_rows_are_applied() {
        let dir = tempfile::tempdir().unwrap();
        let asc = dir.path().join("g.asc");
        std::fs::write(&asc, LONLAT).unwrap();
        let tif = dir.path().join("g.tif");
        let args = ["-a_srs", "EPSG:4326", "-a_scale", "2", "-a_offset", "100"];
        translate(&args, &asc, &tif);
        // Scale and offset apply to the stored values; NoData is a stored value.
        let g = gdal(&tif);
        assert_eq!(g.node(2, 0), 87.0); // -6.5 · 2 + 100
        assert_eq!(g.node(0, 1), 103.0); // 1.5 · 2 + 100
        assert!(g.node(1, 1).is_nan());

        // The same rows south-up (a positive pixel height: the file's first row is the
        // south), with the band's values in feet.
        let vrt = dir.path().join("south_up.vrt");
        translate(&["-of", "VRT"], &tif, &vrt);
        let text = std::fs::read_to_string(&vrt).unwrap();
        let (a, rest) = text.split_once("<GeoTransform>").unwrap();
        let (_, b) = rest.split_once("</GeoTransform>").unwrap();
        let b = b.replacen("<Offset>", "<UnitType>ft</UnitType><Offset>", 1);
        let text = format!("{a}<GeoTransform>139.0, 0.5, 0, 42.0, 0, 0.5</GeoTransform>{b}");
        std::fs::write(&vrt, text).unwrap();
        let s = gdal(&vrt);
        assert_eq!((s.ncols, s.nrows, s.dx, s.dy), (3, 2, 0.5, 0.5));
        assert_eq!((s.west, s.south), (139.25, 42.25));
        assert!(
            (s.node(0, 0) - 103.0 * 0.3048).abs() < 1e-12,
            "{}",
            s.node(0, 0)
        );
        assert!(
            (s.node(2, 1) - 87.0 * 0.3048).abs() < 1e-12,
            "{}",
            s.node(2, 1)
        );
        assert!(s.node(1, 0).is_nan());
    }

    #[test]
    #[cfg_attr(
        not(runup_gdal),
        ignore = "needs gdal_translate at build time (apt-get install gdal-bin)"
    )]
    fn rotated_unknown_crs_and_unreadable_files_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let asc = dir.path().join("g.asc");
        std::fs::write(&asc, LONLAT).unwrap();
        let tif = dir.path().join("g.tif");
        translate(&["-a_srs", "EPSG:4326"], &asc, &tif);

        // A VRT whose geotransform has a rotation term.
        let vrt = dir.path().join("rotated.vrt");
        translate(&["-of", "VRT"], &tif, &vrt);
        let text = std::fs::read_to_string(&vrt).unwrap();
        let (a, rest) = text.split_once("<GeoTransform>").unwrap();
        let (_, b) = rest.split_once("</GeoTransform>").unwrap();
        let rotated =
            format!("{a}<GeoTransform>139.0, 0.5, 0.1, 43.0, 0.0, -0.5</GeoTransform>{b}");
        std::fs::write(&vrt, rotated).unwrap();
        let m = read_grid(&vrt, Some(Format::Gdal), None)
            .unwrap_err()
            .to_string();
        assert!(m.starts_with(&vrt.display().to_string()), "{m}");
        assert!(m.contains("rotated") && m.contains("gdalwarp"), "{m}");

        // A geocentric CRS is neither geographic nor projected.
        let geocentric = dir.path().join("geocentric.vrt");
        translate(&["-of", "VRT", "-a_srs", "EPSG:4978"], &tif, &geocentric);
        let m = read_grid(&geocentric, Some(Format::Gdal), None)
            .unwrap_err()
            .to_string();
        assert!(m.starts_with(&geocentric.display().to_string()), "{m}");
        assert!(m.contains("neither geographic"), "{m}");

        // No CRS at all: unknown, left to `dem.crs` (or the guess), as the other readers do.
        let bare = dir.path().join("bare.tif");
        translate(&[], &asc, &bare); // the .asc has no .prj
        assert_eq!(gdal(&bare).crs, None);

        // Not a raster GDAL knows.
        let junk = dir.path().join("junk.img");
        std::fs::write(&junk, b"not a raster at all").unwrap();
        let m = read_grid(&junk, None, None).unwrap_err().to_string();
        assert!(m.starts_with(&junk.display().to_string()), "{m}");
        assert!(m.contains("GDAL cannot open it as a raster"), "{m}");
    }
}

#[cfg(not(feature = "gdal"))]
#[test]
fn format_gdal_is_refused_without_the_feature() {
    use runup_dem::{load, DemConfig};
    let cfg: DemConfig = toml::from_str("path = \"terrain.img\"\nformat = \"gdal\"").unwrap();
    assert_eq!(cfg.format, Some(runup_dem::Format::Gdal));
    let m = load(&cfg).unwrap_err().to_string();
    assert!(m.starts_with("terrain.img: dem.format:"), "{m}");
    assert!(m.contains("--features gdal"), "{m}");
    // An unknown extension is still an unknown format, not a GDAL file.
    let cfg: DemConfig = toml::from_str("path = \"terrain.img\"").unwrap();
    let m = load(&cfg).unwrap_err().to_string();
    assert!(m.contains("cannot tell the DEM format"), "{m}");
}
