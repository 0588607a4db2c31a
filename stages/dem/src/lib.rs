//! DEM ingest for runup: terrain height fields in a local metric frame.
//!
//! The stage reads a DEM file ([`read_grid`]: ESRI ASCII + `.prj`, XYZ point grids, GeoClaw
//! topotypes 1–3, SRTM `.hgt`, GeoTIFF, and with the `gdal` feature any raster GDAL reads; see
//! [`Format`]; [`parse_grid`] from bytes) into a [`MapGrid`] in the file's own coordinates,
//! applies the scene's `[dem]` section ([`DemConfig`], [`load`]: crop, projection of geographic
//! grids to a local metric frame, resampling, sign and offset) and hands the rest of the
//! pipeline a [`Dem`]: elevations on a regular grid of nodes, row-major from the south row, in a
//! local frame whose origin is the grid's lower-left corner. [`write_esri_ascii`] writes a
//! [`Dem`] back in map coordinates.
//!
//! Units and coordinate systems: a `.prj` ([`prj_info`]) or the GeoKeys give the kind, the EPSG
//! code and the units; feet are converted to metres ([`Units`]) and systems runup cannot use
//! (geocentric, rotated) are refused by name. The [`Dem`] keeps its [`MapCrs`]: grids of the
//! local frame go back to the DEM's own system through [`Georef::map_raster`] (lon/lat DEMs
//! are back-projected onto the file's lattice) and are written with [`write_ascii_raster`],
//! [`MapCrs::prj_text`] and [`write_geotiff`].
//!
//! ```
//! use runup_dem::{parse_esri_ascii, Dem};
//!
//! let text = "ncols 2\nnrows 2\nxllcorner 1000\nyllcorner 2000\ncellsize 10\n\
//!             3 4\n1 2\n";
//! let dem: Dem = parse_esri_ascii(text, "tiny.asc")?;
//! assert_eq!(dem.node(0, 0), 1.0); // south-west node: last row of the file
//! assert_eq!(dem.node_xy(0, 0), (5.0, 5.0)); // local frame: lower-left corner at (0, 0)
//! assert_eq!(dem.height_at(10.0, 10.0), Some(2.5));
//! # Ok::<(), runup_dem::DemError>(())
//! ```

#![warn(missing_docs)]

mod axis;
mod config;
mod dem;
mod error;
mod formats;
mod georef;
mod grid;
mod parse;
mod projection;
mod units;
mod write;
mod write_tiff;

pub use config::{
    apply, load, prepare, to_local, CropConfig, CrsChoice, DemConfig, Elevation, Frame,
};
pub use dem::Dem;
pub use error::DemError;
pub use formats::{
    crs_of_prj, parse_gdal, parse_geoclaw, parse_geotiff, parse_grid, parse_hgt, parse_xyz,
    prj_info, read_gdal, read_grid, Format, PrjInfo,
};
pub use georef::{Georef, Lattice, MapCrs, MapRaster, WGS84_WKT};
pub use grid::{Crs, MapGrid};
pub use parse::{parse_esri_ascii, read_esri_ascii};
pub use projection::{TransverseMercator, WGS84_A, WGS84_F};
pub use units::{epsg_length_unit, Units, FOOT, US_SURVEY_FOOT};
pub use write::{write_ascii_raster, write_esri_ascii, NODATA};
pub use write_tiff::write_geotiff;
