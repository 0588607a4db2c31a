//! Reads the real Merewether 1 m DEM from the reference data, when it is available.
//!
//! Set `RUNUP_REFERENCE_DATA` to the reference data folder (the one holding `dem/`), e.g.
//! `RUNUP_REFERENCE_DATA=../shared/data cargo test -p runup-dem`; without it the test is ignored.

use std::path::PathBuf;

use runup_dem::read_esri_ascii;

#[test]
#[cfg_attr(
    not(runup_reference_data),
    ignore = "reads ../shared/data: build and run with RUNUP_REFERENCE_DATA set"
)]
fn merewether_1m_reads_with_the_right_shape_and_values() {
    let Some(root) = std::env::var_os("RUNUP_REFERENCE_DATA") else {
        panic!("RUNUP_REFERENCE_DATA not set: this test reads ../shared/data");
    };
    let path = PathBuf::from(root).join("dem/merewether/merewether_1m.asc");
    let dem = read_esri_ascii(&path).unwrap_or_else(|e| panic!("{e}"));

    // From the file's header.
    assert_eq!((dem.grid.ncols, dem.grid.nrows), (321, 416));
    assert!(
        (dem.grid.cell - 0.999_936_810_000_29).abs() < 1e-12,
        "{}",
        dem.grid.cell
    );
    assert_eq!(dem.grid.origin, (382_249.791_744_63, 6_354_265.432_285_8));
    assert_eq!(
        (dem.grid.x0, dem.grid.y0),
        (dem.grid.cell / 2.0, dem.grid.cell / 2.0)
    );

    // Independent reading with a few lines of plain Python (split the values after the header,
    // file row r is south row nrows-1-r, take vals[(nrows-1-row)*ncols + col]):
    // node (col, row from the south) -> value; 73 NODATA nodes; min 16.4731, max 51.9693.
    assert_eq!(dem.node(0, 0), 24.4364);
    assert_eq!(dem.node(160, 208), 19.3469);
    assert_eq!(dem.node(1, 415), 42.9475);
    assert_eq!(dem.node(300, 10), 50.5589);
    assert!(dem.node(320, 0).is_nan()); // -9999 in the file
    assert!(dem.node(0, 415).is_nan());
    assert_eq!(dem.z.iter().filter(|z| z.is_nan()).count(), 73);
    assert_eq!(dem.z_range(), (16.4731, 51.9693));
}
