//! Reading a piston displacement series file (`wavemaker.series`) into a [`Series`].

use super::WavemakerError;
use runup_state::Series;
use std::path::Path;

/// Reads a series file (see [`parse_series`]).
pub fn read_series(path: &Path) -> Result<Series, WavemakerError> {
    let file = path.display().to_string();
    let text = std::fs::read(path).map_err(|err| WavemakerError::Io {
        file: file.clone(),
        err,
    })?;
    parse_series(&String::from_utf8_lossy(&text), &file)
}

/// Parses two columns, time \[s\] and displacement \[m\], separated by whitespace or a
/// comma; `#` starts a comment; blank lines are skipped. Times must increase strictly,
/// there must be at least two rows and the first displacement must be 0 (the paddle starts
/// where it was generated). Errors name `file` and the line.
pub fn parse_series(text: &str, file: &str) -> Result<Series, WavemakerError> {
    let first = |x: f64| {
        (x != 0.0).then(|| {
            format!(
                "the first displacement is {x} m; the paddle starts where it was generated, \
                 so the series must start at 0 (subtract {x} from every displacement)"
            )
        })
    };
    let rows = crate::record::parse_rows(text, file, "displacement", "series", &first)?;
    Ok(Series {
        t: rows.t,
        x: rows.v,
    })
}
