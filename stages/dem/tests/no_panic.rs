//! Damaged files give errors, never panics: every reader on every prefix of a valid file (a
//! file cut at any byte) and on every single-byte corruption of it.

use runup_dem::{parse_esri_ascii, parse_geoclaw, parse_geotiff, parse_hgt, parse_xyz};

const ASC: &str = "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -9999\n\
                   1 2 3\n4 -9999 6\n";
const XYZ: &str = "10 21 5\n11 21 6\n12 21 7\n10 20 1\n11 20 2\n12 20 3\n";
const TT3: &str = "3 ncols\n2 nrows\n-125.0 xlower\n48.0 ylower\n0.5 cellsize\n\
                   -9999 nodata_value\n1 2 3\n4 -9999 6\n";

/// Runs `parse` on every prefix and every one-byte change (to a digit, a letter, a space, a
/// newline, a minus) of `text`; returns how many inputs were refused.
fn sweep(text: &str, parse: impl Fn(&str) -> bool) -> usize {
    let mut refused = 0;
    for cut in 0..text.len() {
        if text.is_char_boundary(cut) && !parse(&text[..cut]) {
            refused += 1;
        }
    }
    for at in 0..text.len() {
        for b in [b'7', b'x', b' ', b'\n', b'-', b'.'] {
            let mut bytes = text.as_bytes().to_vec();
            bytes[at] = b;
            if let Ok(t) = std::str::from_utf8(&bytes) {
                if !parse(t) {
                    refused += 1;
                }
            }
        }
    }
    refused
}

#[test]
fn text_readers_never_panic_on_damaged_files() {
    // Each error message starts with the file name (and a line where there is one).
    let named = |m: String, file: &str| {
        assert!(m.starts_with(file), "{m}");
        false
    };
    let asc = sweep(ASC, |t| {
        parse_esri_ascii(t, "a.asc").map_or_else(|e| named(e.to_string(), "a.asc:"), |_| true)
    });
    let xyz = sweep(XYZ, |t| {
        parse_xyz(t, "a.xyz", None).map_or_else(|e| named(e.to_string(), "a.xyz:"), |_| true)
    });
    let tt3 = sweep(TT3, |t| {
        parse_geoclaw(t, "a.tt3").map_or_else(|e| named(e.to_string(), "a.tt3:"), |_| true)
    });
    // Most damage is caught (prefixes ending inside the last value, or a changed digit, still
    // parse).
    assert!(asc > 100 && xyz > 100 && tt3 > 100, "{asc} {xyz} {tt3}");
}

#[test]
fn binary_readers_never_panic_on_damaged_files() {
    // A tiny little-endian TIFF: 2 × 1 float32 samples, no georeference.
    let hgt = vec![0u8; 1201 * 1201 * 2];
    for cut in [0, 1, 2, 1000, hgt.len() - 1] {
        assert!(parse_hgt(&hgt[..cut], "N10E010.hgt").is_err());
    }
    let tiny_tiff: Vec<u8> = {
        let mut b = b"II*\0".to_vec();
        b.extend_from_slice(&8u32.to_le_bytes());
        let entries: [(u16, u16, u32, u32); 8] = [
            (256, 3, 1, 2),   // width
            (257, 3, 1, 1),   // height
            (258, 3, 1, 32),  // bits per sample
            (259, 3, 1, 1),   // no compression
            (262, 3, 1, 1),   // black is zero
            (273, 4, 1, 122), // strip offset
            (279, 4, 1, 8),   // strip bytes
            (339, 3, 1, 3),   // float samples
        ];
        b.extend_from_slice(&(entries.len() as u16).to_le_bytes());
        for (tag, ty, n, v) in entries {
            b.extend_from_slice(&tag.to_le_bytes());
            b.extend_from_slice(&ty.to_le_bytes());
            b.extend_from_slice(&n.to_le_bytes());
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.extend_from_slice(&0u32.to_le_bytes());
        assert_eq!(b.len(), 110);
        b.resize(122, 0);
        b.extend_from_slice(&1.5f32.to_le_bytes());
        b.extend_from_slice(&2.5f32.to_le_bytes());
        b
    };
    // Without ModelPixelScale/ModelTiepoint the file is refused by name.
    let m = parse_geotiff(&tiny_tiff, "t.tif").unwrap_err().to_string();
    assert!(
        m.starts_with("t.tif:") && m.contains("georeferenced"),
        "{m}"
    );
    for cut in 0..tiny_tiff.len() {
        assert!(parse_geotiff(&tiny_tiff[..cut], "t.tif").is_err());
    }
    for at in 0..tiny_tiff.len() {
        for v in [0u8, 0xff, 7] {
            let mut b = tiny_tiff.clone();
            b[at] = v;
            let _ = parse_geotiff(&b, "t.tif");
        }
    }
}

/// Every input that once crashed a DEM fuzz target (`tools/fuzz/regressions/dem_*`, see
/// docs/robustness.md) is an error or a grid, never a panic: among them a GeoTIFF whose LZW
/// strip made tiff 0.9's decoder fail an `assert_eq!` (fixed by tiff 0.11), and one whose
/// pixel scale made the resampled grid's node count overflow.
#[test]
fn the_fuzzers_regressions_read_without_a_panic() {
    use runup_dem::{parse_grid, prepare, DemConfig, Format};
    let root =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tools/fuzz/regressions");
    let mut read = 0;
    for (dir, format) in [
        ("dem_asc", Format::Asc),
        ("dem_xyz", Format::Xyz),
        ("dem_geoclaw", Format::Tt3),
        ("dem_geotiff", Format::Tif),
    ] {
        let Ok(entries) = std::fs::read_dir(root.join(dir)) else {
            continue;
        };
        for entry in entries {
            let path = entry.unwrap().path();
            let bytes = std::fs::read(&path).unwrap();
            let name = path.display().to_string();
            if let Ok(grid) = parse_grid(&bytes, format, Some(-9999.0), &name) {
                for crs in ["auto", "projected", "geographic"] {
                    let cfg: DemConfig =
                        toml::from_str(&format!("path = \"x\"\ncrs = \"{crs}\"")).unwrap();
                    let _ = prepare(grid.clone(), &cfg);
                }
            }
            read += 1;
        }
    }
    assert!(
        read >= 2,
        "{read} regressions found under {}",
        root.display()
    );
}
