//! Units and coordinate systems of DEM files: feet and US survey feet are converted to metres
//! (from a `.prj` or the GeoKeys), rotated grids and systems runup cannot use are refused
//! naming the file and the key, and rasters written by runup read back through runup's own
//! reader. (GDAL reading what runup writes: `georaster.rs`.)

use std::io::Cursor;
use std::path::Path;

use runup_dem::{
    parse_geotiff, read_grid, write_geotiff, Crs, MapCrs, MapRaster, Units, FOOT, US_SURVEY_FOOT,
};
use tiff::encoder::{colortype::Gray32Float, TiffEncoder};
use tiff::tags::Tag;

const ASC: &str = "ncols 2\nnrows 2\nxllcorner 1000\nyllcorner 2000\ncellsize 10\n\
                   NODATA_value -9999\n1 2\n3 4\n";

fn asc_with_prj(dir: &Path, prj: &str) -> std::path::PathBuf {
    let asc = dir.join("t.asc");
    std::fs::write(&asc, ASC).unwrap();
    std::fs::write(dir.join("t.prj"), prj).unwrap();
    asc
}

/// A 2 × 2 float32 GeoTIFF with the given extra tags, as another writer might make it.
fn tiff_with(
    tags: impl FnOnce(
        &mut tiff::encoder::DirectoryEncoder<
            '_,
            &mut Cursor<Vec<u8>>,
            tiff::encoder::TiffKindStandard,
        >,
    ),
) -> Vec<u8> {
    let mut buf = Cursor::new(Vec::new());
    {
        let mut enc = TiffEncoder::new(&mut buf).unwrap();
        let mut img = enc.new_image::<Gray32Float>(2, 2).unwrap();
        tags(img.encoder());
        img.write_data(&[1.0, 2.0, 3.0, 4.0]).unwrap();
    }
    buf.into_inner()
}

#[test]
fn prj_in_us_survey_feet_and_vertical_feet_are_scaled_to_metres() {
    let dir = tempfile::tempdir().unwrap();
    let prj = r#"COMPD_CS["x",PROJCS["NAD83 / California zone 3 (ftUS)",GEOGCS["NAD83",UNIT["degree",0.0174532925199433]],PROJECTION["Lambert_Conformal_Conic_2SP"],UNIT["US survey foot",0.3048006096012192],AUTHORITY["EPSG","2227"]],VERT_CS["NAVD88 height (ft)",VERT_DATUM["North American Vertical Datum 1988",2005],UNIT["foot",0.3048]]]"#;
    let g = read_grid(&asc_with_prj(dir.path(), prj), None, None).unwrap();
    assert_eq!((g.crs, g.epsg), (Some(Crs::Projected), Some(2227)));
    let f = US_SURVEY_FOOT;
    // Node (0, 0): the corner plus half a 10 ft cell, in metres (to 1 nm).
    assert!((g.west - 1005.0 * f).abs() < 1e-9 && (g.south - 2005.0 * f).abs() < 1e-9);
    assert!((g.dx - 10.0 * f).abs() < 1e-12 && (g.dy - 10.0 * f).abs() < 1e-12);
    // Values: 3 ft at the south-west node, in metres (exact products).
    assert_eq!(g.node(0, 0), 3.0 * FOOT);
    assert_eq!(g.node(1, 1), 2.0 * FOOT);
    assert_eq!(
        g.units,
        Units {
            linear: 0.3048006096012192,
            vertical: FOOT
        }
    );
    // `runup check`'s line says so.
    let cfg: runup_dem::DemConfig = toml::from_str("path = \"t.asc\"").unwrap();
    let line = runup_dem::prepare(g, &cfg).unwrap().describe();
    assert!(
        line.contains("coordinates in 0.3048006096012192 m (US survey foot), elevations in 0.3048 m (foot), converted to metres"),
        "{line}"
    );
    // The key-value form says US survey feet with `Units FEET`.
    let g = read_grid(
        &asc_with_prj(
            dir.path(),
            "Projection STATEPLANE\nUnits FEET\nZunits METERS\n",
        ),
        None,
        None,
    )
    .unwrap();
    assert_eq!(g.units.linear, US_SURVEY_FOOT);
    assert_eq!(g.node(0, 0), 3.0);
}

#[test]
fn unusable_prj_is_refused_naming_the_prj_and_the_keyword() {
    let dir = tempfile::tempdir().unwrap();
    for (prj, want) in [
        (
            r#"GEOCCS["WGS 84",DATUM["WGS_1984"]]"#,
            "GEOCCS is a geocentric",
        ),
        (
            r#"GEOGCRS["rotated",BASEGEOGCRS["WGS 84"],DERIVINGCONVERSION["Pole rotation"]]"#,
            "rotated-pole",
        ),
        ("Projection UTM\nUnits CHAINS\n", "`Units CHAINS`"),
    ] {
        let e = read_grid(&asc_with_prj(dir.path(), prj), None, None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("t.prj:") && e.contains(want) && e.contains("gdalwarp"),
            "{e}"
        );
    }
}

#[test]
fn geotiff_units_are_honoured_and_rotations_refused() {
    // 2 × 2 pixels of 3 ft from corner (100 ft, 206 ft), ProjLinearUnits foot, vertical US ft.
    let bytes = tiff_with(|d| {
        d.write_tag(Tag::ModelPixelScaleTag, &[3.0, 3.0, 0.0][..])
            .unwrap();
        d.write_tag(
            Tag::ModelTiepointTag,
            &[0.0, 0.0, 0.0, 100.0, 206.0, 0.0][..],
        )
        .unwrap();
        let keys: [u16; 20] = [
            1, 1, 0, 4, 1024, 0, 1, 1, 3072, 0, 1, 2228, 3076, 0, 1, 9002, 4099, 0, 1, 9003,
        ];
        d.write_tag(Tag::GeoKeyDirectoryTag, &keys[..]).unwrap();
    });
    let g = parse_geotiff(&bytes, "ft.tif").unwrap();
    assert_eq!((g.crs, g.epsg), (Some(Crs::Projected), Some(2228)));
    assert!((g.west - 101.5 * FOOT).abs() < 1e-12 && (g.dx - 3.0 * FOOT).abs() < 1e-15);
    assert!((g.south - 201.5 * FOOT).abs() < 1e-12);
    // North row first in the file: 1 2 / 3 4, so the south-west node is 3 US ft.
    assert_eq!(g.node(0, 0), 3.0 * US_SURVEY_FOOT);
    // A ModelTransformation with rotation terms is refused by name; one without is used.
    let rotated = tiff_with(|d| {
        let m = [
            0.5, 0.2, 0.0, 100.0, 0.2, -0.5, 0.0, 200.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        ];
        d.write_tag(Tag::ModelTransformationTag, &m[..]).unwrap();
    });
    let e = parse_geotiff(&rotated, "rot.tif").unwrap_err().to_string();
    assert!(
        e.starts_with("rot.tif: ")
            && e.contains("ModelTransformation (tag 34264)")
            && e.contains("rotates")
            && e.contains("gdalwarp"),
        "{e}"
    );
    let plain = tiff_with(|d| {
        let m = [
            2.0, 0.0, 0.0, 100.0, 0.0, -2.0, 0.0, 200.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        ];
        d.write_tag(Tag::ModelTransformationTag, &m[..]).unwrap();
    });
    let g = parse_geotiff(&plain, "plain.tif").unwrap();
    assert_eq!((g.west, g.south, g.dx, g.dy), (101.0, 197.0, 2.0, 2.0));
    // Geocentric and unknown vertical units are refused naming the key.
    for (keys, want) in [
        (
            [1u16, 1, 0, 1, 1024, 0, 1, 3],
            "GTModelTypeGeoKey (1024) = 3",
        ),
        (
            [1, 1, 0, 1, 4099, 0, 1, 9122],
            "VerticalUnitsGeoKey (4099) = 9122",
        ),
    ] {
        let bytes = tiff_with(|d| {
            d.write_tag(Tag::ModelPixelScaleTag, &[1.0, 1.0, 0.0][..])
                .unwrap();
            d.write_tag(Tag::ModelTiepointTag, &[0.0; 6][..]).unwrap();
            d.write_tag(Tag::GeoKeyDirectoryTag, &keys[..]).unwrap();
        });
        let e = parse_geotiff(&bytes, "k.tif").unwrap_err().to_string();
        assert!(e.starts_with("k.tif: ") && e.contains(want), "{e}");
    }
}

/// What runup writes, its own reader reads back: georeference, values (float32: exact for
/// these), NaN for NODATA, the EPSG code and the feet.
#[test]
fn written_geotiffs_read_back_through_the_reader() {
    let raster = MapRaster {
        ncols: 3,
        nrows: 2,
        cell: 10.0,
        corner: (6_000_000.0, 2_100_000.0),
        values: vec![1.5, f64::NAN, 3.25, 4.0, 5.0, -6.5],
    };
    let crs = MapCrs {
        kind: Some(Crs::Projected),
        epsg: Some(2227),
        units: Units {
            linear: US_SURVEY_FOOT,
            vertical: 1.0,
        },
        ..MapCrs::default()
    };
    let mut out = Cursor::new(Vec::new());
    write_geotiff(&raster, &crs, &mut out).unwrap();
    let g = parse_geotiff(out.get_ref(), "w.tif").unwrap();
    assert_eq!(
        (g.ncols, g.nrows, g.epsg, g.crs),
        (3, 2, Some(2227), Some(Crs::Projected))
    );
    assert!((g.dx - 10.0 * US_SURVEY_FOOT).abs() < 1e-12);
    assert!((g.west - 6_000_005.0 * US_SURVEY_FOOT).abs() < 1e-6);
    assert_eq!(g.node(0, 0), 1.5);
    assert!(g.node(1, 0).is_nan());
    assert_eq!(g.node(2, 1), -6.5);
    // A lon/lat raster: EPSG 4326 by default, degrees untouched.
    let crs = MapCrs {
        kind: Some(Crs::Geographic),
        ..MapCrs::default()
    };
    let raster = MapRaster {
        corner: (139.41, 42.08),
        cell: 0.000_25,
        ..raster
    };
    let mut out = Cursor::new(Vec::new());
    write_geotiff(&raster, &crs, &mut out).unwrap();
    let g = parse_geotiff(out.get_ref(), "ll.tif").unwrap();
    assert_eq!((g.epsg, g.crs), (Some(4326), Some(Crs::Geographic)));
    assert!((g.west - 139.410_125).abs() < 1e-12 && (g.dy - 0.000_25).abs() < 1e-15);
}
