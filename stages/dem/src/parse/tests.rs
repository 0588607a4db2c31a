use super::*;

/// A 4 × 3 grid, north row first, one NODATA node in the middle row.
const TINY: &str = "\
ncols 4
nrows 3
xllcorner 1000
yllcorner 2000
cellsize 10
NODATA_value -9999
9 10 11 12
5 6 -9999 8
1 2 3 4
";

fn err(text: &str) -> String {
    match parse_esri_ascii(text, "bad.asc") {
        Ok(_) => panic!("parsed:\n{text}"),
        Err(e) => e.to_string(),
    }
}

/// Asserts that the message for `text` names the file, `line`, and contains `needle`.
fn check(text: &str, line: usize, needle: &str) {
    let msg = err(text);
    assert!(msg.starts_with(&format!("bad.asc:{line}:")), "{msg}");
    assert!(msg.contains(needle), "{msg}");
}

#[test]
fn tiny_grid_has_the_right_shape_and_orientation() {
    let dem = parse_esri_ascii(TINY, "tiny.asc").unwrap();
    assert_eq!(
        (dem.grid.ncols, dem.grid.nrows, dem.grid.cell),
        (4, 3, 10.0)
    );
    assert_eq!(dem.grid.origin, (1000.0, 2000.0));
    // Row 0 is the south row: the file's last line.
    assert_eq!(dem.node(0, 0), 1.0);
    assert_eq!(dem.node(3, 0), 4.0);
    assert_eq!(dem.node(0, 2), 9.0);
    assert_eq!(dem.node(3, 2), 12.0);
    assert!(dem.node(2, 1).is_nan());
    assert_eq!(dem.extent(), (5.0, 35.0, 5.0, 25.0));
    assert_eq!(dem.z_range(), (1.0, 12.0));
}

#[test]
fn centre_registration_puts_the_sw_node_on_the_given_point() {
    let centre = TINY
        .replace("xllcorner 1000", "XLLCENTER 1005")
        .replace("yllcorner 2000", "yllCenter 2005");
    let a = parse_esri_ascii(TINY, "corner.asc").unwrap();
    let b = parse_esri_ascii(&centre, "centre.asc").unwrap();
    assert_eq!(b.grid.origin, a.grid.origin);
    assert_eq!((b.grid.x0, b.grid.y0), (5.0, 5.0));
    // Map position of the SW node = origin + local position.
    assert_eq!(b.grid.origin.0 + b.node_xy(0, 0).0, 1005.0);
}

#[test]
fn header_in_any_order_and_values_wrapped_across_lines() {
    let text = "\r\nNODATA_value -1\r\nCellSize 2\r\nyllcorner 0\r\nNROWS 2\r\n\
                xllcorner 0\r\nncols 3\r\n1 2\r\n3 -1 5\r\n\r\n6\r\n";
    let dem = parse_esri_ascii(text, "wrapped.asc").unwrap();
    assert_eq!((dem.grid.ncols, dem.grid.nrows, dem.grid.cell), (3, 2, 2.0));
    assert!(dem.node(0, 0).is_nan());
    assert_eq!((dem.node(1, 0), dem.node(2, 0)), (5.0, 6.0));
    assert_eq!(
        (dem.node(0, 1), dem.node(1, 1), dem.node(2, 1)),
        (1.0, 2.0, 3.0)
    );
}

#[test]
fn dx_dy_are_accepted_when_equal() {
    let text = TINY.replace("cellsize 10", "dx 10\ndy 10.0");
    assert_eq!(parse_esri_ascii(&text, "dxdy.asc").unwrap().grid.cell, 10.0);
    check(
        &TINY.replace("cellsize 10", "dx 10\ndy 12"),
        6,
        "square cells",
    );
    check(&TINY.replace("cellsize 10", "dx 10"), 7, "`dy`");
    check(
        &TINY.replace("cellsize 10", "cellsize 10\ndx 10"),
        6,
        "duplicate",
    );
}

#[test]
fn nodata_defaults_to_minus_9999_and_may_be_nan() {
    let text = TINY.replace("NODATA_value -9999\n", "");
    assert!(parse_esri_ascii(&text, "d.asc")
        .unwrap()
        .node(2, 1)
        .is_nan());
    let text = TINY.replace("-9999", "NaN");
    assert!(parse_esri_ascii(&text, "nan.asc")
        .unwrap()
        .node(2, 1)
        .is_nan());
}

#[test]
fn missing_header_key() {
    check(
        &TINY.replace("nrows 3\n", ""),
        6,
        "missing header key `nrows`",
    );
    check(&TINY.replace("cellsize 10\n", ""), 6, "`cellsize`");
    check(&TINY.replace("yllcorner 2000\n", ""), 6, "`yllcorner`");
    check("", 1, "`ncols`");
}

#[test]
fn duplicate_header_key() {
    check(
        &TINY.replace("cellsize 10", "cellsize 10\nCELLSIZE 10"),
        6,
        "already given at line 5",
    );
    check(
        &TINY.replace("xllcorner 1000", "xllcorner 1000\nxllcenter 1005"),
        4,
        "duplicate header key `xllcenter`",
    );
}

#[test]
fn non_numeric_or_malformed_header() {
    check(
        &TINY.replace("cellsize 10", "cellsize ten"),
        5,
        "`ten` is not a number",
    );
    check(
        &TINY.replace("ncols 4", "ncols 4.5"),
        1,
        "positive whole number",
    );
    check(
        &TINY.replace("xllcorner 1000", "xllcorner inf"),
        3,
        "finite",
    );
    check(&TINY.replace("ncols 4", "ncols"), 1, "found 0");
    check(&TINY.replace("ncols 4", "ncols 4 5"), 1, "found 2");
    check(
        &TINY.replace("ncols 4", "ncolumns 4"),
        1,
        "unknown header key `ncolumns`",
    );
}

#[test]
fn non_positive_header_values() {
    check(
        &TINY.replace("ncols 4", "ncols 0"),
        1,
        "`ncols` is `0`, but must be positive",
    );
    check(&TINY.replace("nrows 3", "nrows -3"), 2, "must be positive");
    check(
        &TINY.replace("cellsize 10", "cellsize -1"),
        5,
        "must be positive",
    );
    check(
        &TINY.replace("cellsize 10", "cellsize 0"),
        5,
        "must be positive",
    );
}

#[test]
fn short_row_is_pointed_at() {
    let text = TINY.replace("5 6 -9999 8", "5 6 -9999");
    check(&text, 8, "row 2 (counted from the north) has 3 values");
    assert!(err(&text).contains("11 values in all, expected 12"));
}

#[test]
fn truncated_file_says_found_vs_expected() {
    let text = TINY.replace("1 2 3 4\n", "");
    check(&text, 8, "after 8 elevation values, expected 12");
    check(
        &TINY.replace("1 2 3 4\n", "1 2\n3\n"),
        10,
        "11 elevation values",
    );
}

#[test]
fn too_many_values() {
    check(&format!("{TINY}13\n"), 10, "unexpected value `13`");
    check(&TINY.replace("1 2 3 4", "1 2 3 4 99"), 9, "`99`");
}

#[test]
fn non_numeric_value() {
    check(&TINY.replace("5 6", "5 six"), 8, "`six` is not a number");
    check(&TINY.replace("1 2", "1,2"), 9, "`1,2`");
}

#[test]
fn non_finite_value() {
    check(&TINY.replace("5 6", "5 inf"), 8, "`inf` is not finite");
    check(&TINY.replace("1 2", "1 1e999"), 9, "`1e999`");
    check(&TINY.replace("1 2", "1 NaN"), 9, "`NaN`");
}

#[test]
fn all_nodata() {
    let text = format!(
        "{}-9999 -9999 -9999 -9999\n-9999 -9999 -9999 -9999\n-9999 -9999 -9999 -9999\n",
        &TINY[..TINY.find("9 10").unwrap()]
    );
    check(&text, 7, "no elevation data");
    assert!(err(&text).contains("lines 7-9"));
}

#[test]
fn io_error_names_the_file() {
    let path = Path::new("/nonexistent/runup/dem.asc");
    let msg = read_esri_ascii(path).unwrap_err().to_string();
    assert!(
        msg.starts_with("/nonexistent/runup/dem.asc: cannot read"),
        "{msg}"
    );
}

#[test]
fn read_esri_ascii_reads_a_file() {
    let path = std::env::temp_dir().join(format!("runup-dem-test-{}.asc", std::process::id()));
    std::fs::write(&path, TINY).unwrap();
    let dem = read_esri_ascii(&path);
    std::fs::remove_file(&path).unwrap();
    assert_eq!(dem.unwrap().node(3, 2), 12.0);
}

#[test]
fn garbage_never_panics() {
    let garbage = [
        "",
        "\n\n\n",
        "\u{feff}",
        "ncols",
        "ncols 99999999999999999999999",
        "ncols 4000000000\nnrows 4000000000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2",
        "ncols 18446744073709551615\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1",
        "ncols 1\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1e-320\n1",
        "ncols 1\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize nan\n1",
        "1 2 3\n4 5 6",
        "\0\0\0\u{1}ncols\tnrows",
        "ncols 1\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n\u{fffd}",
        "ncols 1 nrows 1 xllcorner 0 yllcorner 0 cellsize 1 5",
        "ncols 1\rnrows 1\rxllcorner 0\ryllcorner 0\rcellsize 1\r5",
        "ncols -0\nnrows +2",
        "é 1\n",
    ];
    for text in garbage {
        let _ = parse_esri_ascii(text, "garbage.asc");
    }
    // And every prefix of a valid file.
    for end in 0..TINY.len() {
        let _ = parse_esri_ascii(&TINY[..end], "prefix.asc");
    }
}
