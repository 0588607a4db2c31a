//! The GeoTIFF GeoKey directory (tag 34735) and what runup takes from it: the model type, the
//! raster type, the EPSG code of the coordinate system and the linear, angular and vertical
//! units, refusing the systems it cannot use with the key's name.

use crate::units::epsg_length_unit;
use crate::{Crs, Units};

/// GTModelTypeGeoKey.
pub(crate) const MODEL_TYPE: u16 = 1024;
/// GTRasterTypeGeoKey.
pub(crate) const RASTER_TYPE: u16 = 1025;
/// GeographicTypeGeoKey.
pub(crate) const GEOGRAPHIC_TYPE: u16 = 2048;
/// GeogAngularUnitsGeoKey.
const GEOG_ANGULAR_UNITS: u16 = 2054;
/// ProjectedCSTypeGeoKey.
pub(crate) const PROJECTED_CS_TYPE: u16 = 3072;
/// ProjLinearUnitsGeoKey.
const PROJ_LINEAR_UNITS: u16 = 3076;
/// ProjLinearUnitSizeGeoKey (a double, with user-defined linear units).
const PROJ_LINEAR_UNIT_SIZE: u16 = 3077;
/// VerticalUnitsGeoKey.
const VERTICAL_UNITS: u16 = 4099;
/// "User-defined" in any GeoKey.
const USER_DEFINED: u16 = 32767;

/// What the GeoKeys say about a GeoTIFF's coordinates.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct GeoInfo {
    /// Geographic (GTModelType 2) or projected (1); `None` when not stated or user-defined.
    pub crs: Option<Crs>,
    /// Tiepoints name pixel centres (GTRasterType 2, PixelIsPoint).
    pub pixel_is_point: bool,
    /// GeographicType or ProjectedCSType, when an EPSG code.
    pub epsg: Option<u16>,
    /// Linear units of projected coordinates and vertical units of the values.
    pub units: Units,
}

/// Reads the GeoKey directory `keys` (with the GeoDoubleParams tag's `doubles`, for a
/// user-defined unit size). `Err` names the key that runup cannot honour and how to fix the
/// file.
pub(crate) fn geo_info(keys: &[u16], doubles: &[f64]) -> Result<GeoInfo, String> {
    // Header: version, revision, minor revision, number of keys; then 4 shorts a key.
    let entries = keys.get(4..).unwrap_or(&[]);
    let count = keys.get(3).map_or(0, |&n| n as usize);
    let entries: Vec<&[u16]> = entries.chunks_exact(4).take(count).collect();
    let short = |id: u16| {
        entries
            .iter()
            .find(|k| k[0] == id && k[1] == 0)
            .map(|k| k[3])
    };
    let double = |id: u16| {
        entries
            .iter()
            .find(|k| k[0] == id && k[1] == 34736)
            .and_then(|k| doubles.get(k[3] as usize).copied())
    };
    let warp = "reproject the DEM (e.g. `gdalwarp -t_srs EPSG:4326`, or to the UTM zone's EPSG \
                code in metres)";
    let mut info = GeoInfo {
        pixel_is_point: short(RASTER_TYPE) == Some(2),
        ..GeoInfo::default()
    };
    info.crs = match short(MODEL_TYPE) {
        None | Some(USER_DEFINED) => None,
        Some(1) => Some(Crs::Projected),
        Some(2) => Some(Crs::Geographic),
        Some(3) => {
            return Err(format!(
                "GTModelTypeGeoKey (1024) = 3: geocentric (x, y, z) coordinates; {warp}"
            ))
        }
        Some(v) => {
            return Err(format!(
                "GTModelTypeGeoKey (1024) = {v} is not a model type (1 projected, 2 \
                 geographic); {warp}"
            ))
        }
    };
    let code = |id: u16| short(id).filter(|&c| (1..USER_DEFINED).contains(&c));
    match info.crs {
        Some(Crs::Geographic) => {
            info.epsg = code(GEOGRAPHIC_TYPE);
            match short(GEOG_ANGULAR_UNITS) {
                None | Some(9102) | Some(9122) => {}
                Some(v) => {
                    return Err(format!(
                        "GeogAngularUnitsGeoKey (2054) = {v}: longitude/latitude not in degrees \
                         (9102); {warp}"
                    ))
                }
            }
        }
        _ => {
            info.epsg = code(PROJECTED_CS_TYPE);
            info.units.linear = match short(PROJ_LINEAR_UNITS) {
                None => 1.0,
                Some(USER_DEFINED) => match double(PROJ_LINEAR_UNIT_SIZE) {
                    Some(f) if f.is_finite() && f > 0.0 => f,
                    _ => {
                        return Err(format!(
                            "ProjLinearUnitsGeoKey (3076) = 32767 (user-defined) without a \
                             positive ProjLinearUnitSizeGeoKey (3077); {warp}"
                        ))
                    }
                },
                Some(v) => epsg_length_unit(v).ok_or_else(|| {
                    format!(
                        "ProjLinearUnitsGeoKey (3076) = {v} is not a length unit runup knows \
                         (9001 metre, 9002 foot, 9003 US survey foot, …); {warp}"
                    )
                })?,
            };
        }
    }
    if let Some(v) = short(VERTICAL_UNITS) {
        info.units.vertical = epsg_length_unit(v).ok_or_else(|| {
            format!(
                "VerticalUnitsGeoKey (4099) = {v} is not a length unit runup knows (9001 metre, \
                 9002 foot, 9003 US survey foot, …); convert the elevations to metres (e.g. \
                 `gdal_calc.py --calc \"A*0.3048\"`) and drop the key"
            )
        })?;
    }
    Ok(info)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::{FOOT, US_SURVEY_FOOT};

    fn dir(keys: &[[u16; 4]]) -> Vec<u16> {
        let mut v = vec![1, 1, 0, keys.len() as u16];
        v.extend(keys.iter().flatten());
        v
    }

    #[test]
    fn units_and_codes_are_read() {
        let i = geo_info(
            &dir(&[
                [1024, 0, 1, 1],
                [1025, 0, 1, 2],
                [3072, 0, 1, 2227],
                [3076, 0, 1, 9003],
                [4099, 0, 1, 9002],
            ]),
            &[],
        )
        .unwrap();
        assert_eq!(i.crs, Some(Crs::Projected));
        assert!(i.pixel_is_point);
        assert_eq!(i.epsg, Some(2227));
        assert_eq!(
            i.units,
            Units {
                linear: US_SURVEY_FOOT,
                vertical: FOOT
            }
        );
        let i = geo_info(
            &dir(&[[1024, 0, 1, 1], [3076, 0, 1, 32767], [3077, 34736, 1, 1]]),
            &[0.0, 0.201_168],
        )
        .unwrap();
        assert_eq!(i.units.linear, 0.201_168);
        let i = geo_info(&dir(&[[1024, 0, 1, 2], [2048, 0, 1, 4326]]), &[]).unwrap();
        assert_eq!((i.crs, i.epsg), (Some(Crs::Geographic), Some(4326)));
        assert_eq!(geo_info(&[], &[]).unwrap(), GeoInfo::default());
    }

    #[test]
    fn unsupported_keys_are_refused_by_name() {
        for (keys, want) in [
            (
                vec![[1024, 0, 1, 3]],
                "GTModelTypeGeoKey (1024) = 3: geocentric",
            ),
            (
                vec![[1024, 0, 1, 2], [2054, 0, 1, 9101]],
                "GeogAngularUnitsGeoKey (2054) = 9101",
            ),
            (
                vec![[1024, 0, 1, 1], [3076, 0, 1, 9999]],
                "ProjLinearUnitsGeoKey (3076) = 9999",
            ),
            (
                vec![[1024, 0, 1, 1], [3076, 0, 1, 32767]],
                "ProjLinearUnitSizeGeoKey (3077)",
            ),
            (
                vec![[4099, 0, 1, 9101]],
                "VerticalUnitsGeoKey (4099) = 9101",
            ),
        ] {
            let e = geo_info(&dir(&keys), &[]).unwrap_err();
            assert!(e.contains(want) && e.contains("gdal"), "{e}");
        }
    }
}
