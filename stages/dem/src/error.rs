//! What can go wrong reading a DEM, said so that the user can fix it.

/// An error reading or parsing a DEM, or applying the scene's `[dem]` section to it.
///
/// Every message starts with `FILE:LINE:` (or `FILE:` where no single line is at fault; lines are
/// 1-based), quotes the offending token where there is one, and says how to fix the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DemError {
    /// The file could not be read.
    #[error("{file}: cannot read the DEM: {err}; check the path (`dem.path` in the scene)")]
    Io {
        /// File name.
        file: String,
        /// The underlying error (in the message already, so not also a `source`: a chain
        /// printer would say it twice).
        err: std::io::Error,
    },

    /// A required header key is absent.
    #[error(
        "{file}:{line}: missing header key `{key}` (the header ends here); \
         add a line `{key} <value>` before the elevation values"
    )]
    MissingKey {
        /// File name.
        file: String,
        /// First line after the header.
        line: usize,
        /// The missing key (`ncols`, `nrows`, `xllcorner`, `yllcorner`, `cellsize`).
        key: &'static str,
    },

    /// A header key appears twice (or in two spellings, e.g. `xllcorner` and `xllcenter`).
    #[error(
        "{file}:{line}: duplicate header key `{key}` (already given at line {first_line}); \
         keep only one"
    )]
    DuplicateKey {
        /// File name.
        file: String,
        /// Line of the second occurrence.
        line: usize,
        /// Line of the first occurrence.
        first_line: usize,
        /// The key as written at `line`.
        key: String,
    },

    /// A header line starts with a word that is not a known key.
    #[error(
        "{file}:{line}: unknown header key `{key}`; expected one of ncols, nrows, xllcorner, \
         xllcenter, yllcorner, yllcenter, cellsize, dx, dy, NODATA_value (or, if this line is \
         meant to hold elevations, `{key}` is not a number)"
    )]
    UnknownKey {
        /// File name.
        file: String,
        /// Line of the key.
        line: usize,
        /// The key as written.
        key: String,
    },

    /// A header line is not exactly `key value`.
    #[error(
        "{file}:{line}: header key `{key}` must be followed by exactly one value, found {found}; \
         write `{key} <value>` on one line"
    )]
    HeaderArity {
        /// File name.
        file: String,
        /// Line of the key.
        line: usize,
        /// The key as written.
        key: String,
        /// Number of values found after the key.
        found: usize,
    },

    /// A header value does not parse as what its key needs.
    #[error("{file}:{line}: header key `{key}`: `{token}` is not {expected}; fix the value")]
    BadHeaderValue {
        /// File name.
        file: String,
        /// Line of the key.
        line: usize,
        /// The key as written.
        key: String,
        /// The value as written.
        token: String,
        /// What was expected, e.g. "a whole number".
        expected: &'static str,
    },

    /// `ncols`, `nrows` or `cellsize` is zero or negative.
    #[error("{file}:{line}: header key `{key}` is `{token}`, but must be positive")]
    NonPositive {
        /// File name.
        file: String,
        /// Line of the key.
        line: usize,
        /// The key as written.
        key: String,
        /// The value as written.
        token: String,
    },

    /// `dx` and `dy` differ: runup needs square cells.
    #[error(
        "{file}:{line}: dx = {dx} and dy = {dy} differ, but runup needs square cells; \
         resample the grid to square cells (e.g. `gdalwarp -tr D D`)"
    )]
    NonSquareCells {
        /// File name.
        file: String,
        /// Line of the later of the two keys.
        line: usize,
        /// Cell width [map units].
        dx: f64,
        /// Cell height [map units].
        dy: f64,
    },

    /// `ncols × nrows` does not fit in memory addresses.
    #[error(
        "{file}:{line}: a grid of {ncols} × {nrows} nodes is too large; check ncols and nrows"
    )]
    GridTooLarge {
        /// File name.
        file: String,
        /// Line of the later of `ncols`/`nrows`.
        line: usize,
        /// Columns declared.
        ncols: usize,
        /// Rows declared.
        nrows: usize,
    },

    /// One row (one line, in a file with one row per line) has too few values.
    #[error(
        "{file}:{line}: row {row} (counted from the north) has {in_row} values, expected \
         ncols = {ncols}; the file holds {found} values in all, expected {expected} \
         (ncols × nrows); fill in the missing values (NODATA_value where unknown)"
    )]
    ShortRow {
        /// File name.
        file: String,
        /// Line of the short row.
        line: usize,
        /// 1-based row number from the north (the order of the file).
        row: usize,
        /// Values on that line.
        in_row: usize,
        /// Declared columns.
        ncols: usize,
        /// Values in the whole file.
        found: usize,
        /// `ncols × nrows`.
        expected: usize,
    },

    /// The file ends before `ncols × nrows` values.
    #[error(
        "{file}:{line}: the file ends after {found} elevation values, expected {expected} \
         (ncols × nrows); the file looks truncated: re-export it, or fix ncols/nrows"
    )]
    Truncated {
        /// File name.
        file: String,
        /// Last line of the file.
        line: usize,
        /// Values found.
        found: usize,
        /// `ncols × nrows`.
        expected: usize,
    },

    /// More than `ncols × nrows` values.
    #[error(
        "{file}:{line}: unexpected value `{token}`: the grid is already complete with \
         {expected} values (ncols × nrows); fix ncols/nrows or remove the extra values"
    )]
    TooManyValues {
        /// File name.
        file: String,
        /// Line of the first extra value.
        line: usize,
        /// The first extra value as written.
        token: String,
        /// `ncols × nrows`.
        expected: usize,
    },

    /// An elevation token is not a number.
    #[error(
        "{file}:{line}: `{token}` is not a number; elevations must be decimal numbers \
         (NODATA_value where unknown)"
    )]
    NonNumeric {
        /// File name.
        file: String,
        /// Line of the token.
        line: usize,
        /// The token as written.
        token: String,
    },

    /// An elevation is infinite or NaN (and NaN is not the file's NODATA_value).
    #[error(
        "{file}:{line}: elevation `{token}` is not finite; use the NODATA_value for unknown \
         elevations"
    )]
    NonFinite {
        /// File name.
        file: String,
        /// Line of the token.
        line: usize,
        /// The token as written.
        token: String,
    },

    /// Every value equals the NODATA_value.
    #[error(
        "{file}:{first_line}: no elevation data: all {count} values (lines \
         {first_line}-{last_line}) equal NODATA_value {nodata}; check the export (or the \
         NODATA_value line)"
    )]
    NoData {
        /// File name.
        file: String,
        /// First line of the values.
        first_line: usize,
        /// Last line of the values.
        last_line: usize,
        /// Number of values.
        count: usize,
        /// The NODATA_value as written.
        nodata: String,
    },

    /// A line of a text DEM (XYZ, GeoClaw) is malformed or does not fit the grid.
    #[error("{file}:{line}: {what}")]
    Malformed {
        /// File name.
        file: String,
        /// Line at fault (1-based).
        line: usize,
        /// What is wrong and how to fix it.
        what: String,
    },

    /// A DEM file without lines (GeoTIFF, SRTM) is malformed, or a file holds no data.
    #[error("{file}: {what}")]
    Invalid {
        /// File name.
        file: String,
        /// What is wrong and how to fix it.
        what: String,
    },

    /// The format cannot be told from the file name.
    #[error(
        "{file}: cannot tell the DEM format from the file name; set `dem.format` to one of \
         asc, xyz, tt1, tt2, tt3, hgt, tif (or gdal, in a runup built with `--features gdal`)"
    )]
    UnknownFormat {
        /// File name.
        file: String,
    },

    /// A `[dem]` scene key cannot be applied to this DEM.
    #[error("{file}: {key}: {what}")]
    Config {
        /// File name.
        file: String,
        /// The scene key, e.g. `dem.crop`.
        key: &'static str,
        /// What is wrong and how to fix it.
        what: String,
    },
}
