//! The scene's `[diagnostics]` section: wave gauges and the inundation grid.

use serde::{Deserialize, Serialize};

/// Scene section `[diagnostics]`.
///
/// ```toml
/// [diagnostics]
/// gauge_interval = 0.5                        # default run.diagnostics_interval
/// gauges = [ { name = "bay", xy = [1500.0, 3100.0] },
///            { name = "harbour", xy = [381000.0, 6354000.0], frame = "map" } ]
///
/// [diagnostics.inundation]                    # over the DEM (or a tank's floor)
/// enabled = true
/// cell = 20.0                                 # default: the DEM's cell size
/// interval = 0.5                              # default run.diagnostics_interval
/// wet_depth = 16.0                            # default dp/2
/// ```
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiagnosticsConfig {
    /// Interval between gauge samples \[s\]. Default: the diagnostics interval.
    #[serde(default)]
    pub gauge_interval: Option<f64>,
    /// Wave gauges.
    #[serde(default)]
    pub gauges: Vec<GaugeConfig>,
    /// The inundation grid (`[diagnostics.inundation]`).
    #[serde(default)]
    pub inundation: InundationConfig,
}

/// Coordinates a gauge's position is given in.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Frame {
    /// The scene's local metric frame (the DEM's lower-left corner is (0, 0)).
    #[default]
    Local,
    /// The DEM's map coordinates (its `xllcorner`/`yllcorner` frame); needs a DEM.
    Map,
}

/// One wave gauge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaugeConfig {
    /// Name (column in `gauges.csv`, key in MCAP `/gauges`): letters, digits, `_` and `-`.
    pub name: String,
    /// Horizontal position [x, y] \[m\].
    pub xy: [f64; 2],
    /// Frame of `xy`. Default `"local"`.
    #[serde(default)]
    pub frame: Frame,
}

/// Scene section `[diagnostics.inundation]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InundationConfig {
    /// Compute the inundation maps (over the DEM, or a tank's floor). Default true.
    pub enabled: bool,
    /// Grid cell size \[m\]. Default: the DEM's cell size (a tank: dp).
    pub cell: Option<f64>,
    /// Interval between samples \[s\]. Default: the diagnostics interval.
    pub interval: Option<f64>,
    /// A cell is wet when its kernel-interpolated water column is at least this deep \[m\].
    /// Default dp/2 (an isolated spray particle gives about 0.27·dp at h = 1.3·dp).
    pub wet_depth: Option<f64>,
}

impl Default for InundationConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            cell: None,
            interval: None,
            wet_depth: None,
        }
    }
}

fn positive(key: &str, v: Option<f64>) -> Result<(), String> {
    match v {
        Some(x) if !(x.is_finite() && x > 0.0) => {
            Err(format!("{key} = {x}: must be a positive, finite number"))
        }
        _ => Ok(()),
    }
}

impl DiagnosticsConfig {
    /// Checks what serde cannot; messages name the key. `has_dem`: whether the scene has a DEM
    /// (map-frame gauges need one).
    pub fn validate(&self, has_dem: bool) -> Result<(), String> {
        positive("diagnostics.gauge_interval", self.gauge_interval)?;
        positive("diagnostics.inundation.cell", self.inundation.cell)?;
        positive("diagnostics.inundation.interval", self.inundation.interval)?;
        positive(
            "diagnostics.inundation.wet_depth",
            self.inundation.wet_depth,
        )?;
        let mut seen = std::collections::BTreeSet::new();
        for (i, g) in self.gauges.iter().enumerate() {
            let key = format!("diagnostics.gauges[{i}]");
            let ok_name = !g.name.is_empty()
                && g.name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !ok_name {
                return Err(format!(
                    "{key}.name = {:?}: use letters, digits, '_' and '-' only (it names CSV \
                     rows and JSON keys)",
                    g.name
                ));
            }
            if !seen.insert(g.name.as_str()) {
                return Err(format!(
                    "{key}.name = {:?}: another gauge has this name; names must be unique",
                    g.name
                ));
            }
            if !g.xy.iter().all(|v| v.is_finite()) {
                return Err(format!("{key}.xy = {:?}: must be finite", g.xy));
            }
            if g.frame == Frame::Map && !has_dem {
                return Err(format!(
                    "{key}.frame = \"map\": map coordinates need a [dem] (its origin); give \
                     local coordinates instead"
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<DiagnosticsConfig, String> {
        let c: DiagnosticsConfig = toml::from_str(text).map_err(|e| e.to_string())?;
        c.validate(false)?;
        Ok(c)
    }

    #[test]
    fn defaults_and_bad_values_are_named() {
        let c = parse("").unwrap();
        assert!(c.gauges.is_empty() && c.inundation.enabled);
        let c = parse("gauges = [ { name = \"g-1\", xy = [1.0, 2.0] } ]").unwrap();
        assert_eq!(c.gauges[0].frame, Frame::Local);
        let e = parse("gauges = [ { name = \"a b\", xy = [1.0, 2.0] } ]").unwrap_err();
        assert!(e.contains("diagnostics.gauges[0].name"), "{e}");
        let e = parse(
            "gauges = [ { name = \"a\", xy = [1.0, 2.0] }, { name = \"a\", xy = [0.0, 0.0] } ]",
        )
        .unwrap_err();
        assert!(e.contains("gauges[1].name") && e.contains("unique"), "{e}");
        let e =
            parse("gauges = [ { name = \"a\", xy = [1.0, 2.0], frame = \"map\" } ]").unwrap_err();
        assert!(e.contains("[dem]"), "{e}");
        let e = parse("[inundation]\ncell = -1.0").unwrap_err();
        assert!(e.contains("diagnostics.inundation.cell"), "{e}");
        let e = parse("[inundation]\ncel = 1.0").unwrap_err();
        assert!(e.contains("cel"), "{e}");
    }
}
