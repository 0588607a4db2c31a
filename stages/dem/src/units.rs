//! Length units of DEM files: what the coordinates and elevations a file gives are measured in.

/// The international foot \[m\] (EPSG unit 9002).
pub const FOOT: f64 = 0.3048;
/// The US survey foot, 1200/3937 m (EPSG unit 9003; "Foot_US" in ESRI WKT).
pub const US_SURVEY_FOOT: f64 = 1200.0 / 3937.0;

/// Metres per unit of a file's coordinates and elevations, as the file (its GeoKeys or `.prj`)
/// states them: 1 where it says metres or says nothing.
///
/// A [`crate::MapGrid`] read from such a file is already in metres (its coordinates and values
/// were multiplied by these factors); they are kept to write results back in the file's units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Units {
    /// Metres per unit of projected map coordinates (easting, northing); 1 for geographic files.
    pub linear: f64,
    /// Metres per unit of the elevations.
    pub vertical: f64,
}

impl Units {
    /// Metres in both.
    pub const METRES: Units = Units {
        linear: 1.0,
        vertical: 1.0,
    };
}

impl Default for Units {
    fn default() -> Self {
        Units::METRES
    }
}

/// Metres per unit of the EPSG linear unit `code` (GeoTIFF's `ProjLinearUnitsGeoKey` and
/// `VerticalUnitsGeoKey` values): metre, foot, US survey foot, kilometre, and the few other
/// feet and links GeoTIFF 1.0 lists; `None` for a code that is not a length unit runup knows.
pub fn epsg_length_unit(code: u16) -> Option<f64> {
    Some(match code {
        9001 => 1.0,
        9002 => FOOT,
        9003 => US_SURVEY_FOOT,
        9005 => 0.304_797_265_4,       // Clarke's foot
        9014 => 1.8288,                // fathom
        9030 => 1852.0,                // international nautical mile
        9036 => 1000.0,                // kilometre
        9040 => 0.914_398_414_616_029, // British yard (Sears 1922)
        9093 => 1609.344,              // statute mile
        9094 => 0.304_799_471_538_98,  // Gold Coast foot
        _ => return None,
    })
}

/// A unit factor for messages: `0.3048 m (foot)`.
pub(crate) fn describe(f: f64) -> String {
    let name = if f == 1.0 {
        "metre"
    } else if f == FOOT {
        "foot"
    } else if (f / US_SURVEY_FOOT - 1.0).abs() < 1e-9 {
        "US survey foot"
    } else {
        "unit"
    };
    format!("{f} m ({name})")
}
