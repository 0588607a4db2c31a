//! Any raster GDAL reads (`dem.format = "gdal"`), behind the `gdal` cargo feature.
//!
//! Band 1 of the dataset, north-up (or south-up) with its geotransform; GDAL has already put
//! the geotransform on pixel corners (a PixelIsPoint GeoTIFF is shifted half a pixel), so the
//! nodes are the pixel centres. The band's NoData value and its mask mark missing values (NaN);
//! its scale and offset, if set, are applied. The spatial reference says whether the grid is
//! geographic (degrees) or projected; projected coordinates are converted to metres by the
//! CRS's linear unit, and elevations by the band's unit when it names feet. A dataset without a
//! spatial reference leaves [`MapGrid::crs`] unknown, as the other readers do. Without the
//! feature, both entry points refuse with a message saying to rebuild with `--features gdal`.

use std::path::Path;

use crate::{DemError, MapGrid};

/// Most nodes a GDAL raster may hold (8 GiB of f64 elevations); past it, crop or coarsen the
/// file first (`gdal_translate -srcwin`, `gdalwarp -tr`).
#[cfg_attr(not(feature = "gdal"), allow(dead_code))]
const MAX_NODES: usize = 1 << 30;

/// Reads band 1 of the raster at `path` with GDAL.
#[cfg(feature = "gdal")]
pub fn read_gdal(path: &Path) -> Result<MapGrid, DemError> {
    imp::read(path, &path.display().to_string())
}

/// Reads the raster held in `bytes` with GDAL (through an in-memory `/vsimem/` file named
/// after `source`, whose extension helps GDAL pick the driver; sidecar files are not seen).
#[cfg(feature = "gdal")]
pub fn parse_gdal(bytes: &[u8], source: &str) -> Result<MapGrid, DemError> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    let name = Path::new(source)
        .file_name()
        .map_or("dem".into(), |n| n.to_string_lossy().into_owned());
    let mem = format!(
        "/vsimem/runup-dem-{}-{}/{name}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    );
    ::gdal::vsi::create_mem_file(&mem, bytes.to_vec()).map_err(|e| DemError::Invalid {
        file: source.into(),
        what: format!("GDAL could not hold the file in memory ({e})"),
    })?;
    let grid = imp::read(Path::new(&mem), source);
    // The file was created above; failing to unlink it only leaks its memory.
    let _ = ::gdal::vsi::unlink_mem_file(&mem);
    grid
}

/// Without the `gdal` feature: refuses, saying how to build runup with GDAL.
#[cfg(not(feature = "gdal"))]
pub fn read_gdal(path: &Path) -> Result<MapGrid, DemError> {
    Err(refused(&path.display().to_string()))
}

/// Without the `gdal` feature: refuses, saying how to build runup with GDAL.
#[cfg(not(feature = "gdal"))]
pub fn parse_gdal(_bytes: &[u8], source: &str) -> Result<MapGrid, DemError> {
    Err(refused(source))
}

#[cfg(not(feature = "gdal"))]
fn refused(file: &str) -> DemError {
    DemError::Config {
        file: file.into(),
        key: "dem.format",
        what: "\"gdal\" needs a runup built with GDAL: install libgdal-dev (GDAL ≥ 3.4) and \
               build with `cargo build --release --features gdal`, or convert the DEM to a \
               format runup reads natively (e.g. `gdal_translate -of GTiff`)"
            .into(),
    }
}

#[cfg(feature = "gdal")]
mod imp {
    use std::path::Path;

    use ::gdal::errors::GdalError;
    use ::gdal::raster::{GdalDataType, RasterBand};
    use ::gdal::spatial_ref::SpatialRef;
    use ::gdal::{Dataset, DatasetOptions, GdalOpenFlags};

    use super::MAX_NODES;
    use crate::{Crs, DemError, MapGrid};

    /// Opens `path` and reads its band 1; `source` names the file in errors.
    pub(super) fn read(path: &Path, source: &str) -> Result<MapGrid, DemError> {
        let invalid = |what: String| DemError::Invalid {
            file: source.into(),
            what,
        };
        let options = DatasetOptions {
            open_flags: GdalOpenFlags::GDAL_OF_RASTER
                | GdalOpenFlags::GDAL_OF_READONLY
                | GdalOpenFlags::GDAL_OF_VERBOSE_ERROR,
            ..Default::default()
        };
        let ds = Dataset::open_ex(path, options).map_err(|e| {
            let why = match e {
                GdalError::NullPointer { msg, .. } if !msg.is_empty() => msg,
                e => e.to_string(),
            };
            invalid(format!(
                "GDAL cannot open it as a raster ({why}); check the path (`dem.path`) and that \
                 `gdalinfo` reads the file"
            ))
        })?;
        let (w, h) = ds.raster_size();
        if ds.raster_count() == 0 || w == 0 || h == 0 {
            return Err(invalid(format!(
                "GDAL sees no raster band ({} bands of {w} × {h} pixels); runup reads band 1 \
                 as elevations",
                ds.raster_count()
            )));
        }
        let nodes = w.checked_mul(h).filter(|&n| n <= MAX_NODES);
        let Some(nodes) = nodes else {
            return Err(invalid(format!(
                "{w} × {h} pixels is more than the {MAX_NODES} nodes runup reads; crop or \
                 coarsen it first (`gdal_translate -srcwin`, `gdalwarp -tr`)"
            )));
        };
        let gt = ds.geo_transform().map_err(|e| {
            invalid(format!(
                "no geotransform ({e}): the raster is not georeferenced; give it one (e.g. \
                 `gdal_translate -a_ullr` or `-a_srs`) or use a georeferenced export"
            ))
        })?;
        if gt[2] != 0.0 || gt[4] != 0.0 {
            return Err(invalid(format!(
                "the geotransform {gt:?} is rotated or sheared (terms 2 and 4 are not zero); \
                 runup needs a north-up grid: warp it first (`gdalwarp -of GTiff IN OUT`)"
            )));
        }
        if !(gt[1] > 0.0 && gt[5] != 0.0 && gt.iter().all(|v| v.is_finite())) {
            return Err(invalid(format!(
                "the geotransform {gt:?} does not give a positive pixel width and a non-zero \
                 height; re-export the file (`gdalwarp -of GTiff IN OUT` makes it north-up)"
            )));
        }
        let (crs, crs_text, to_metres, epsg) = match ds.spatial_ref() {
            Ok(srs) => {
                let (crs, scale) = crs_of(&srs, source)?;
                let epsg = match srs.auth_name() {
                    Some(a) if a.eq_ignore_ascii_case("EPSG") => {
                        srs.auth_code().ok().and_then(|c| u16::try_from(c).ok())
                    }
                    _ => None,
                };
                (Some(crs), srs.to_wkt().ok(), scale, epsg)
            }
            Err(_) => (None, None, 1.0, None),
        };
        let band = ds
            .rasterband(1)
            .map_err(|e| invalid(format!("band 1: {e}")))?;
        let z = elevations(&band, (w, h), gt[5] < 0.0, source)?;
        debug_assert_eq!(z.len(), nodes);
        let (dx, dy) = (gt[1], gt[5].abs());
        let west = gt[0] + dx / 2.0;
        // North-up (gt[5] < 0): gt[3] is the north edge; south-up: the south edge.
        let south = if gt[5] < 0.0 {
            gt[3] - h as f64 * dy + dy / 2.0
        } else {
            gt[3] + dy / 2.0
        };
        let grid = MapGrid {
            ncols: w,
            nrows: h,
            dx: dx * to_metres,
            dy: dy * to_metres,
            west: west * to_metres,
            south: south * to_metres,
            z,
            crs,
            crs_text,
            epsg,
            // The band's own unit (feet) was converted in `elevations`.
            units: crate::Units {
                linear: to_metres,
                vertical: 1.0,
            },
        };
        grid.require_data(source)?;
        Ok(grid)
    }

    /// What the spatial reference makes the grid, and the factor to metres of projected
    /// coordinates (1 for geographic ones, which stay in degrees).
    fn crs_of(srs: &SpatialRef, source: &str) -> Result<(Crs, f64), DemError> {
        let name = srs.name().unwrap_or_else(|| "unnamed".into());
        let name = match srs.authority() {
            Ok(a) => format!("`{name}` ({a})"),
            Err(_) => format!("`{name}`"),
        };
        let invalid = |what: String| DemError::Invalid {
            file: source.into(),
            what,
        };
        if srs.is_geographic() {
            let deg = srs.angular_units().to_degrees();
            if (deg - 1.0).abs() > 1e-9 {
                return Err(invalid(format!(
                    "the geographic CRS {name} has an angular unit of {deg}° (not degrees); \
                     reproject it to degrees (`gdalwarp -t_srs EPSG:4326`)"
                )));
            }
            Ok((Crs::Geographic, 1.0))
        } else if srs.is_projected() || srs.is_local() {
            let unit = srs.linear_units();
            if !(unit.is_finite() && unit > 0.0) {
                return Err(invalid(format!(
                    "the CRS {name} has no usable linear unit ({unit} m per unit); \
                     reproject it (`gdalwarp -t_srs`) to a CRS in metres"
                )));
            }
            Ok((Crs::Projected, unit))
        } else {
            Err(invalid(format!(
                "the CRS {name} is neither geographic (lon/lat) nor projected (it may be \
                 geocentric or vertical only), so runup cannot place the grid; reproject it \
                 to lon/lat or a projected system (`gdalwarp -t_srs EPSG:4326`, or a UTM zone)"
            )))
        }
    }

    /// Band 1's values south row first, NaN where NoData or masked, with the band's scale,
    /// offset and (for feet) unit applied; `north_up` says the file's first row is the north.
    fn elevations(
        band: &RasterBand<'_>,
        (w, h): (usize, usize),
        north_up: bool,
        source: &str,
    ) -> Result<Vec<f64>, DemError> {
        let invalid = |what: String| DemError::Invalid {
            file: source.into(),
            what,
        };
        let read_err = |e: GdalError| {
            invalid(format!(
                "GDAL cannot read band 1 ({e}); the file may be truncated or damaged: \
                 re-export it"
            ))
        };
        let values = band
            .read_as::<f64>((0, 0), (w, h), (w, h), None)
            .map_err(read_err)?
            .into_shape_and_vec()
            .1;
        // A per-dataset or per-band mask (e.g. alpha or a .msk file) also marks missing pixels;
        // the all-valid and NoData-only masks add nothing to the NoData value below.
        let flags = band.mask_flags().map_err(read_err)?;
        let mask = if flags.is_all_valid() || flags.is_nodata() {
            None
        } else {
            let m = band.open_mask_band().map_err(read_err)?;
            let (_, v) = m
                .read_as::<u8>((0, 0), (w, h), (w, h), None)
                .map_err(read_err)?
                .into_shape_and_vec();
            Some(v)
        };
        let nodata = band.no_data_value();
        // A Float32 band's NoData is compared in f32 (GDAL keeps it as the double it parsed).
        let f32_band = band.band_type() == GdalDataType::Float32;
        let is_nodata =
            |v: f64| nodata.is_some_and(|nd| v == nd || f32_band && (v as f32) == (nd as f32));
        let scale = band.scale().unwrap_or(1.0) * unit_to_metres(&band.unit());
        let offset = band.offset().unwrap_or(0.0) * unit_to_metres(&band.unit());
        let value = |k: usize| {
            let v = values[k];
            let masked = mask.as_ref().is_some_and(|m| m[k] == 0);
            if masked || v.is_nan() || is_nodata(v) {
                f64::NAN
            } else {
                v * scale + offset
            }
        };
        let mut z = Vec::with_capacity(w * h);
        for r in 0..h {
            let row = if north_up { h - 1 - r } else { r };
            z.extend((row * w..(row + 1) * w).map(value));
        }
        Ok(z)
    }

    /// Metres per unit of a band's unit type: feet and US survey feet convert, anything else
    /// (`m`, `metre`, empty) is taken as metres.
    fn unit_to_metres(unit: &str) -> f64 {
        match unit.trim().to_ascii_lowercase().as_str() {
            "ft" | "foot" | "feet" | "international foot" => 0.3048,
            "us-ft" | "ftus" | "us survey foot" | "foot_us" | "us_survey_foot" => 1200.0 / 3937.0,
            _ => 1.0,
        }
    }

    #[cfg(test)]
    mod tests {
        use super::unit_to_metres;

        #[test]
        fn band_units_in_feet_convert() {
            assert_eq!(unit_to_metres("m"), 1.0);
            assert_eq!(unit_to_metres(""), 1.0);
            assert_eq!(unit_to_metres("ft"), 0.3048);
            assert_eq!(unit_to_metres("US survey foot"), 1200.0 / 3937.0);
        }
    }
}
