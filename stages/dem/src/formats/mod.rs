//! DEM file formats and picking one by name.

mod gdal;
mod geoclaw;
mod geokeys;
mod geotiff;
mod hgt;
mod prj;
mod wkt;
mod xyz;

pub use self::gdal::{parse_gdal, read_gdal};
pub use geoclaw::parse_geoclaw;
pub use geotiff::parse_geotiff;
pub use hgt::parse_hgt;
pub use prj::{crs_of_prj, prj_info, PrjInfo};
pub use xyz::parse_xyz;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::{parse_esri_ascii, DemError, MapGrid, Units};

/// A DEM file format (scene key `dem.format`; by default told from the file's extension).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// ESRI ASCII grid, `.asc` (+ optional `.prj`).
    Asc,
    /// XYZ point grid, `.xyz` (also `.txt`, `.csv`): `x y z` per line, any row order.
    Xyz,
    /// GeoClaw topotype 1, `.tt1`: an XYZ grid.
    Tt1,
    /// GeoClaw topotype 2, `.tt2`: header, one value per line.
    Tt2,
    /// GeoClaw topotype 3, `.tt3`: header, one row per line.
    Tt3,
    /// SRTM tile, `.hgt`.
    Hgt,
    /// GeoTIFF, `.tif` / `.tiff`.
    #[serde(alias = "tiff", alias = "geotiff")]
    Tif,
    /// Any raster GDAL reads (band 1), through the system's GDAL: needs runup built with
    /// `--features gdal`; without it this value is refused. With the feature, also the format
    /// of a file whose extension names none of the others.
    Gdal,
}

impl Format {
    /// The format a file name's extension names (case-insensitive), if any.
    pub fn of_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "asc" => Format::Asc,
            "xyz" | "txt" | "csv" => Format::Xyz,
            "tt1" => Format::Tt1,
            "tt2" | "topo" => Format::Tt2,
            "tt3" => Format::Tt3,
            "hgt" => Format::Hgt,
            "tif" | "tiff" => Format::Tif,
            _ => return None,
        })
    }
}

/// Reads the grid at `path` in `format` (or the one its extension names) in its own map
/// coordinates. `nodata` overrides the file's NODATA value for text point formats (XYZ, tt1).
///
/// A `.prj` next to the file, if present, sets [`MapGrid::crs`], [`MapGrid::crs_text`] and
/// [`MapGrid::epsg`] (unless the file named one) and, where the file itself stated no units (a
/// GeoTIFF states its own), its units ([`prj_info`]): projected coordinates in feet or US
/// survey feet are converted to metres, elevations in a vertical system's unit too, and
/// [`MapGrid::units`] keeps the factors.
/// A `.prj` runup cannot honour (geocentric, rotated pole, unknown WKT keyword, unknown unit)
/// is refused, naming the `.prj` and the keyword.
/// ([`Format::Gdal`]: GDAL reads the file's sidecars itself, see [`read_gdal`].)
pub fn read_grid(
    path: &Path,
    format: Option<Format>,
    nodata: Option<f64>,
) -> Result<MapGrid, DemError> {
    let file = path.display().to_string();
    let named = format.or_else(|| Format::of_path(path));
    let format = named
        .or(cfg!(feature = "gdal").then_some(Format::Gdal))
        .ok_or_else(|| DemError::UnknownFormat { file: file.clone() })?;
    if format == Format::Gdal {
        // GDAL reads the file's sidecars (.prj, .aux.xml) itself.
        return read_gdal(path).map_err(|e| match (named, e) {
            // Tried only because nothing named a format: say which key would.
            (None, DemError::Invalid { file, what }) => DemError::Invalid {
                file,
                what: format!(
                    "{what}; its extension names no format runup reads: set `dem.format` to \
                     one of asc, xyz, tt1, tt2, tt3, hgt, tif or gdal"
                ),
            },
            (_, e) => e,
        });
    }
    let bytes = std::fs::read(path).map_err(|err| DemError::Io {
        file: file.clone(),
        err,
    })?;
    let mut grid = parse_grid(&bytes, format, nodata, &file)?;
    drop(bytes);
    let prj = path.with_extension("prj");
    if let Ok(text) = std::fs::read_to_string(&prj) {
        let info = prj_info(&text).map_err(|what| DemError::Invalid {
            file: prj.display().to_string(),
            what,
        })?;
        if let Some(crs) = info.crs.or_else(|| crs_of_prj(&text)) {
            grid.crs = Some(crs);
        }
        grid.epsg = grid.epsg.or(info.epsg);
        if grid.units == Units::METRES {
            grid.scale_units(info.units);
        }
        grid.crs_text = Some(text.trim().to_string());
    }
    Ok(grid)
}

/// Parses the bytes of a DEM file in `format` (what [`read_grid`] does once the file is read;
/// the `.prj` aside): text formats are decoded as UTF-8, invalid bytes replaced (and then
/// reported as non-numeric tokens with their line). `source` names the file in errors (for
/// `.hgt`, its name gives the tile's corner); `nodata` as in [`read_grid`].
pub fn parse_grid(
    bytes: &[u8],
    format: Format,
    nodata: Option<f64>,
    source: &str,
) -> Result<MapGrid, DemError> {
    let text = || String::from_utf8_lossy(bytes);
    Ok(match format {
        Format::Asc => MapGrid::from_dem(parse_esri_ascii(&text(), source)?),
        Format::Xyz | Format::Tt1 => parse_xyz(&text(), source, nodata)?,
        Format::Tt2 | Format::Tt3 => parse_geoclaw(&text(), source)?,
        Format::Hgt => parse_hgt(bytes, source)?,
        Format::Tif => parse_geotiff(bytes, source)?,
        Format::Gdal => parse_gdal(bytes, source)?,
    })
}
