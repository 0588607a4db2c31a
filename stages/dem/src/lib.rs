//! DEM ingest for runup: terrain height fields in a local metric frame.
//!
//! The stage reads an ESRI ASCII grid ([`read_esri_ascii`], [`parse_esri_ascii`]), applies the
//! scene's `[dem]` section ([`DemConfig`], [`apply`]) and hands the rest of the pipeline a
//! [`Dem`]: elevations on a regular grid of nodes, row-major from the south row, in a local frame
//! whose origin is the grid's lower-left corner. [`write_esri_ascii`] writes a [`Dem`] back in map
//! coordinates.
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

mod config;
mod dem;
mod error;
mod parse;
mod write;

pub use config::{apply, load, DemConfig, Elevation};
pub use dem::Dem;
pub use error::DemError;
pub use parse::{parse_esri_ascii, read_esri_ascii};
pub use write::write_esri_ascii;
