//! The scene's `[dem]` section and how it changes the elevations read.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::{read_esri_ascii, Dem, DemError};

/// Scene section `[dem]`: which terrain to load and how to read its values.
///
/// ```toml
/// [dem]
/// path = "coast_default.asc"   # required
/// vertical_offset = 0.0        # default 0
/// elevation = "up"             # "up" (default) or "depth"
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemConfig {
    /// ESRI ASCII grid (`.asc`) to load. Required; a relative path is resolved by the scene
    /// loader.
    pub path: PathBuf,
    /// Added to every elevation after the sign is applied \[m\], e.g. to move the datum to the
    /// still-water level of the run. Default 0.
    #[serde(default)]
    pub vertical_offset: f64,
    /// What the file's values mean. Default `"up"`.
    #[serde(default)]
    pub elevation: Elevation,
}

/// Sign convention of the values in a DEM file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Elevation {
    /// Elevations, positive up (the default).
    #[default]
    Up,
    /// Depths, positive down (bathymetry): values are negated.
    Depth,
}

impl DemConfig {
    /// Checks the values serde cannot; the message names the key, e.g.
    /// `"dem.vertical_offset: must be finite"`.
    pub fn validate(&self) -> Result<(), String> {
        if self.path.as_os_str().is_empty() {
            return Err("dem.path: must not be empty".into());
        }
        if !self.vertical_offset.is_finite() {
            return Err(format!(
                "dem.vertical_offset: must be finite, got {}",
                self.vertical_offset
            ));
        }
        Ok(())
    }
}

/// Applies `cfg`'s sign convention and vertical offset to every elevation (NaN stays NaN).
pub fn apply(mut dem: Dem, cfg: &DemConfig) -> Dem {
    let sign = match cfg.elevation {
        Elevation::Up => 1.0,
        Elevation::Depth => -1.0,
    };
    for z in &mut dem.z {
        *z = sign * *z + cfg.vertical_offset;
    }
    dem
}

/// Reads the DEM at `cfg.path` and [`apply`]s `cfg` to it.
pub fn load(cfg: &DemConfig) -> Result<Dem, DemError> {
    Ok(apply(read_esri_ascii(&cfg.path)?, cfg))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(text: &str) -> Result<DemConfig, toml::de::Error> {
        toml::from_str(text)
    }

    #[test]
    fn defaults_are_up_and_no_offset() {
        let c = cfg(r#"path = "a.asc""#).unwrap();
        assert_eq!(c.path, PathBuf::from("a.asc"));
        assert_eq!(c.vertical_offset, 0.0);
        assert_eq!(c.elevation, Elevation::Up);
        assert_eq!(c.validate(), Ok(()));
    }

    #[test]
    fn unknown_keys_and_values_are_rejected_by_name() {
        let err = cfg("path = \"a.asc\"\nvertical_ofset = 1.0").unwrap_err();
        assert!(err.to_string().contains("vertical_ofset"), "{err}");
        let err = cfg("path = \"a.asc\"\nelevation = \"down\"").unwrap_err();
        assert!(err.to_string().contains("down"), "{err}");
        assert!(cfg("vertical_offset = 1.0").is_err()); // path is required
    }

    #[test]
    fn validate_names_the_key() {
        let mut c = cfg("path = \"a.asc\"\nvertical_offset = nan").unwrap();
        assert!(c
            .validate()
            .unwrap_err()
            .starts_with("dem.vertical_offset: must be finite"));
        c.vertical_offset = 0.0;
        c.path = PathBuf::new();
        assert!(c.validate().unwrap_err().starts_with("dem.path:"));
    }

    #[test]
    fn serializes_back_to_the_same_config() {
        let c = cfg("path = \"b.asc\"\nvertical_offset = -1.5\nelevation = \"depth\"").unwrap();
        assert_eq!(cfg(&toml::to_string(&c).unwrap()).unwrap(), c);
    }

    #[test]
    fn apply_negates_depths_then_offsets() {
        let mut dem = Dem::from_fn(2, 1, 1.0, |x, _| x * 10.0); // 5, 15
        dem.z[1] = f64::NAN;
        let depth = cfg("path = \"d.asc\"\nvertical_offset = 2.0\nelevation = \"depth\"").unwrap();
        let out = apply(dem.clone(), &depth);
        assert_eq!(out.z[0], -3.0);
        assert!(out.z[1].is_nan());
        let up = cfg("path = \"d.asc\"\nvertical_offset = 2.0").unwrap();
        assert_eq!(apply(dem, &up).z[0], 7.0);
    }
}
