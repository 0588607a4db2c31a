//! SRTM `.hgt` tiles: a square of big-endian signed 16-bit elevations \[m\], north row first.
//!
//! The tile's size tells its resolution (1201² samples: 3″; 3601²: 1″), its name the south-west
//! corner (`N42E139.hgt`: 42° N, 139° E). Rows and columns run from the corner nodes on whole
//! degrees, so node spacing is 1°/(n − 1). Voids (-32768) become NaN. WGS84, geographic.

use crate::{Crs, DemError, MapGrid};

/// The void value of SRTM tiles.
const VOID: i16 = -32768;

/// Parses the bytes of a tile; `name` is its file name (it gives the position).
pub fn parse_hgt(bytes: &[u8], name: &str) -> Result<MapGrid, DemError> {
    let invalid = |what: String| DemError::Invalid {
        file: name.into(),
        what,
    };
    let (lon, lat) = corner_of_name(name).ok_or_else(|| {
        invalid(
            "an SRTM tile's name must give its south-west corner, e.g. N42E139.hgt or \
             S08W035.hgt; rename the file"
                .into(),
        )
    })?;
    let n = match bytes.len() {
        2_884_802 => 1201,
        25_934_402 => 3601,
        len => {
            return Err(invalid(format!(
                "{len} bytes, but an SRTM tile holds 1201² (3″) or 3601² (1″) 2-byte samples: \
                 2 884 802 or 25 934 402 bytes; the file is truncated or not an SRTM tile"
            )))
        }
    };
    let step = 1.0 / (n - 1) as f64;
    let mut z = vec![f64::NAN; n * n];
    for (k, pair) in bytes.chunks_exact(2).enumerate() {
        let v = i16::from_be_bytes([pair[0], pair[1]]);
        let (file_row, col) = (k / n, k % n);
        if v != VOID {
            z[(n - 1 - file_row) * n + col] = f64::from(v);
        }
    }
    let grid = MapGrid {
        ncols: n,
        nrows: n,
        dx: step,
        dy: step,
        west: lon,
        south: lat,
        z,
        crs: Some(Crs::Geographic),
        crs_text: Some("SRTM (WGS84 geographic)".into()),
        epsg: Some(4326),
        units: crate::Units::METRES,
    };
    grid.require_data(name)?;
    Ok(grid)
}

/// `(lon, lat)` of the south-west corner from a name like `N42E139.hgt` (any folder, any case).
fn corner_of_name(name: &str) -> Option<(f64, f64)> {
    let stem = std::path::Path::new(name)
        .file_stem()?
        .to_str()?
        .to_ascii_uppercase();
    let b = stem.as_bytes();
    if b.len() < 7 {
        return None;
    }
    let lat: f64 = stem.get(1..3)?.parse().ok()?;
    let lon: f64 = stem.get(4..7)?.parse().ok()?;
    let lat = match b[0] {
        b'N' => lat,
        b'S' => -lat,
        _ => return None,
    };
    let lon = match b[3] {
        b'E' => lon,
        b'W' => -lon,
        _ => return None,
    };
    Some((lon, lat))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_give_the_corner() {
        assert_eq!(corner_of_name("a/N42E139.hgt"), Some((139.0, 42.0)));
        assert_eq!(corner_of_name("s08w035.hgt"), Some((-35.0, -8.0)));
        assert_eq!(corner_of_name("tile.hgt"), None);
    }

    #[test]
    fn a_3_arcsecond_tile_is_north_row_first_with_voids() {
        let n = 1201;
        let mut bytes = vec![0u8; n * n * 2];
        let mut put = |row: usize, col: usize, v: i16| {
            let k = 2 * (row * n + col);
            bytes[k..k + 2].copy_from_slice(&v.to_be_bytes());
        };
        put(0, 0, 1234); // north-west node
        put(n - 1, n - 1, -5); // south-east node
        put(1, 1, VOID);
        let g = parse_hgt(&bytes, "N42E139.hgt").unwrap();
        assert_eq!((g.ncols, g.nrows, g.west, g.south), (n, n, 139.0, 42.0));
        assert_eq!(g.dx, 1.0 / 1200.0);
        assert_eq!(g.node(0, n - 1), 1234.0);
        assert_eq!(g.node(n - 1, 0), -5.0);
        assert!(g.node(1, n - 2).is_nan());
        assert_eq!(g.extent(), (139.0, 140.0, 42.0, 43.0));
        let m = parse_hgt(&bytes[..1000], "N42E139.hgt")
            .unwrap_err()
            .to_string();
        assert!(
            m.starts_with("N42E139.hgt: 1000 bytes") && m.contains("truncated"),
            "{m}"
        );
        let voids: Vec<u8> = VOID.to_be_bytes().repeat(n * n);
        let m = parse_hgt(&voids, "N42E139.hgt").unwrap_err().to_string();
        assert!(m.contains("no elevation data"), "{m}");
    }
}
