//! The scene's `[diagnostics]` section: wave gauges, point probes and the inundation grid.

use serde::{Deserialize, Serialize};

/// Scene section `[diagnostics]`.
///
/// ```toml
/// [diagnostics]
/// gauge_interval = 0.5                        # default run.diagnostics_interval
/// loads_interval = 0.01                       # solids' loads; default gauge_interval
/// gauges = [ { name = "bay", xy = [1500.0, 3100.0] },
///            { name = "harbour", xy = [381000.0, 6354000.0], frame = "map" } ]
///
/// [diagnostics.inundation]                    # over the DEM (or a tank's floor)
/// enabled = true
/// cell = 20.0                                 # default: the DEM's cell size
/// interval = 0.5                              # default run.diagnostics_interval
/// wet_depth = 16.0                            # default dp/2
///
/// [[diagnostics.probes]]                      # pressure at a point (also "velocity")
/// name = "floor"
/// quantity = "pressure"
/// point = [0.2, 0.05, 0.0]
/// interval = 0.01                             # default gauge_interval
///
/// [[diagnostics.probes]]                      # free-surface elevation along a line
/// name = "transect"
/// quantity = "surface"
/// start = [0.1, 0.05]
/// end = [0.9, 0.05]
/// count = 9
/// ```
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiagnosticsConfig {
    /// Interval between gauge samples \[s\]. Default: the diagnostics interval.
    #[serde(default)]
    pub gauge_interval: Option<f64>,
    /// Interval between samples of the pressure loads on the tank's solids
    /// (`loads_NAME.csv`, MCAP `/loads/NAME`; see [`crate::loads`]) \[s\]. Default:
    /// `gauge_interval`, else the diagnostics interval.
    #[serde(default)]
    pub loads_interval: Option<f64>,
    /// Wave gauges.
    #[serde(default)]
    pub gauges: Vec<GaugeConfig>,
    /// Point probes (`[[diagnostics.probes]]`).
    #[serde(default)]
    pub probes: Vec<ProbeConfig>,
    /// The inundation grid (`[diagnostics.inundation]`).
    #[serde(default)]
    pub inundation: InundationConfig,
    /// A CSV file of reference values (`time,<diagnostics.csv column>,…`) drawn over
    /// `energy.png`/`wave_speed.png` and compared in `report.md` and `summary.json`; relative
    /// to the scene file (`builtin:NAME` for one built into the binary). Default none.
    #[serde(default)]
    pub reference: Option<std::path::PathBuf>,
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

/// What a probe measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProbeQuantity {
    /// Pressure \[Pa\] at `point`, SPH-interpolated over the fluid (see [`crate::probes`]).
    Pressure,
    /// Velocity [m/s] at `point`, SPH-interpolated over the fluid.
    Velocity,
    /// Free-surface elevation \[m\] at `count` points from `start` to `end` (the gauges'
    /// algorithm).
    Surface,
}

impl ProbeQuantity {
    /// The name in scene files.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Pressure => "pressure",
            Self::Velocity => "velocity",
            Self::Surface => "surface",
        }
    }
}

/// One point probe, `[[diagnostics.probes]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeConfig {
    /// Name (file `probe_NAME.csv`, topic `/probes/NAME`): letters, digits, `_` and `-`;
    /// unique among probes and gauges.
    pub name: String,
    /// What it measures.
    pub quantity: ProbeQuantity,
    /// The point [x, y, z] \[m\] (pressure, velocity). In 2D scenes y is ignored.
    #[serde(default)]
    pub point: Option<[f64; 3]>,
    /// First point [x, y] \[m\] of a surface line.
    #[serde(default)]
    pub start: Option<[f64; 2]>,
    /// Last point [x, y] \[m\] of a surface line.
    #[serde(default)]
    pub end: Option<[f64; 2]>,
    /// Points along a surface line, evenly from `start` to `end` (≥ 2).
    #[serde(default)]
    pub count: Option<usize>,
    /// Interval between samples \[s\]. Default: `diagnostics.gauge_interval`, else the
    /// diagnostics interval.
    #[serde(default)]
    pub interval: Option<f64>,
    /// Frame of `point`, `start`, `end` (x and y; z is always local). Default `"local"`.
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
        positive("diagnostics.loads_interval", self.loads_interval)?;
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
        let mut probes = std::collections::BTreeSet::new();
        for (i, p) in self.probes.iter().enumerate() {
            validate_probe(&format!("diagnostics.probes[{i}]"), p, has_dem)?;
            if seen.contains(p.name.as_str()) {
                return Err(format!(
                    "diagnostics.probes[{i}].name = {:?}: a gauge has this name; give the probe \
                     another one",
                    p.name
                ));
            }
            if !probes.insert(p.name.as_str()) {
                return Err(format!(
                    "diagnostics.probes[{i}].name = {:?}: another probe has this name; names \
                     must be unique",
                    p.name
                ));
            }
        }
        Ok(())
    }
}

/// Checks one probe's keys (`key`: `diagnostics.probes[i]`).
fn validate_probe(key: &str, p: &ProbeConfig, has_dem: bool) -> Result<(), String> {
    let ok_name = !p.name.is_empty()
        && p.name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if !ok_name {
        return Err(format!(
            "{key}.name = {:?}: use letters, digits, '_' and '-' only (it names a file and an \
             MCAP topic)",
            p.name
        ));
    }
    positive(&format!("{key}.interval"), p.interval)?;
    let q = p.quantity.as_str();
    let refuse = |field: &str, present: bool, use_: &str| -> Result<(), String> {
        if present {
            Err(format!(
                "{key}.{field}: not a key of a quantity = \"{q}\" probe; {use_}"
            ))
        } else {
            Ok(())
        }
    };
    match p.quantity {
        ProbeQuantity::Pressure | ProbeQuantity::Velocity => {
            let Some(pt) = p.point else {
                return Err(format!(
                    "{key}.point: missing; a quantity = \"{q}\" probe needs point = [x, y, z] \
                     (metres)"
                ));
            };
            if !pt.iter().all(|v| v.is_finite()) {
                return Err(format!("{key}.point = {pt:?}: must be finite"));
            }
            let use_ = "give point = [x, y, z] only (start, end and count are for quantity = \
                        \"surface\")";
            refuse("start", p.start.is_some(), use_)?;
            refuse("end", p.end.is_some(), use_)?;
            refuse("count", p.count.is_some(), use_)?;
        }
        ProbeQuantity::Surface => {
            refuse(
                "point",
                p.point.is_some(),
                "a surface line takes start = [x, y], end = [x, y] and count",
            )?;
            for (field, v) in [("start", p.start), ("end", p.end)] {
                match v {
                    None => {
                        return Err(format!(
                            "{key}.{field}: missing; a quantity = \"surface\" probe needs \
                             start = [x, y], end = [x, y] and count (points along the line)"
                        ))
                    }
                    Some(xy) if !xy.iter().all(|c| c.is_finite()) => {
                        return Err(format!("{key}.{field} = {xy:?}: must be finite"))
                    }
                    Some(_) => {}
                }
            }
            match p.count {
                None => {
                    return Err(format!(
                        "{key}.count: missing; give the number of points (≥ 2) from start to end"
                    ))
                }
                Some(n) if n < 2 => {
                    return Err(format!(
                        "{key}.count = {n}: must be at least 2 (the line's two ends); for one \
                         point use a gauge"
                    ))
                }
                Some(n) if n > 100_000 => {
                    return Err(format!("{key}.count = {n}: at most 100000 points"))
                }
                Some(_) => {}
            }
        }
    }
    if p.frame == Frame::Map && !has_dem {
        return Err(format!(
            "{key}.frame = \"map\": map coordinates need a [dem] (its origin); give local \
             coordinates instead"
        ));
    }
    Ok(())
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

    /// `loads_interval`: absent is the default (None); zero, negative, infinite or NaN are
    /// refused naming the key; a string is refused by serde naming the key.
    #[test]
    fn loads_interval_is_checked() {
        assert_eq!(parse("").unwrap().loads_interval, None);
        assert_eq!(
            parse("loads_interval = 0.02").unwrap().loads_interval,
            Some(0.02)
        );
        for bad in ["0.0", "-0.1", "inf", "nan"] {
            let e = parse(&format!("loads_interval = {bad}")).unwrap_err();
            assert!(
                e.contains("diagnostics.loads_interval") && e.contains("positive"),
                "{bad}: {e}"
            );
        }
        let e = parse("loads_interval = \"fast\"").unwrap_err();
        assert!(e.contains("loads_interval"), "{e}");
        let e = parse("load_interval = 0.1").unwrap_err();
        assert!(e.contains("load_interval"), "{e}");
    }

    #[test]
    fn probes_are_checked_key_by_key() {
        let ok = "[[probes]]\nname = \"p\"\nquantity = \"pressure\"\npoint = [1.0, 0.0, 0.5]\n\
                  [[probes]]\nname = \"s\"\nquantity = \"surface\"\nstart = [0.0, 0.0]\n\
                  end = [1.0, 0.0]\ncount = 3\ninterval = 0.1\n";
        let c = parse(ok).unwrap();
        assert_eq!(c.probes.len(), 2);
        assert_eq!(c.probes[1].quantity, ProbeQuantity::Surface);
        assert_eq!(c.probes[0].frame, Frame::Local);
        let bad = |text: &str, needles: &[&str]| {
            let e = parse(text).unwrap_err();
            for n in needles {
                assert!(e.contains(n), "{n:?} not in {e}");
            }
        };
        let p = "[[probes]]\nname = \"p\"\nquantity = \"pressure\"\n";
        bad(p, &["diagnostics.probes[0].point", "missing"]);
        bad(
            &format!("{p}point = [0.0, 0.0, 0.0]\ncount = 3\n"),
            &["probes[0].count"],
        );
        bad(
            &format!("{p}point = [0.0, 0.0, 0.0]\ninterval = 0.0\n"),
            &["probes[0].interval"],
        );
        bad(
            &format!("{p}point = [0.0, 0.0, 0.0]\nframe = \"map\"\n"),
            &["probes[0].frame", "[dem]"],
        );
        bad(
            "[[probes]]\nname = \"a b\"\nquantity = \"velocity\"\npoint = [0.0, 0.0, 0.0]\n",
            &["probes[0].name"],
        );
        bad(
            "[[probes]]\nname = \"p\"\nquantity = \"density\"\n",
            &["density"],
        );
        bad(
            "[[probes]]\nname = \"p\"\nquantity = \"velocity\"\npiont = [0.0, 0.0, 0.0]\n",
            &["piont"],
        );
        let s = "[[probes]]\nname = \"s\"\nquantity = \"surface\"\nstart = [0.0, 0.0]\n";
        bad(s, &["probes[0].end", "missing"]);
        bad(
            &format!("{s}end = [1.0, 0.0]\n"),
            &["probes[0].count", "missing"],
        );
        bad(
            &format!("{s}end = [1.0, 0.0]\ncount = 1\n"),
            &["probes[0].count = 1", "at least 2"],
        );
        bad(
            &format!("{s}end = [1.0, 0.0]\ncount = 2\npoint = [0.0, 0.0, 0.0]\n"),
            &["probes[0].point"],
        );
        bad(
            &format!(
                "{ok}[[probes]]\nname = \"p\"\nquantity = \"velocity\"\npoint = [0.0, 0.0, 0.0]\n"
            ),
            &["probes[2].name", "another probe"],
        );
        bad(
            &format!("gauges = [ {{ name = \"p\", xy = [0.0, 0.0] }} ]\n{ok}"),
            &["probes[0].name", "a gauge"],
        );
    }
}
