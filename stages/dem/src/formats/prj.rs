//! `.prj` files next to a grid: the coordinate system, as WKT or in the older ESRI
//! `Projection UTM` / `Zone 56` key-value form.

use super::wkt::{self, Node};
use crate::units::US_SURVEY_FOOT;
use crate::{Crs, Units};

/// What a `.prj` text says about the coordinates: `None` if it names neither a geographic nor
/// a projected system.
///
/// WKT: `GEOGCS[`, `GEOGCRS[`, `GEODCRS[` are geographic; `PROJCS[`, `PROJCRS[` projected;
/// a compound system is judged by its horizontal part. Key-value: `Projection GEOGRAPHIC` is
/// geographic, any other `Projection` projected.
pub fn crs_of_prj(text: &str) -> Option<Crs> {
    let t = text.trim_start_matches('\u{feff}').trim();
    let upper = t.to_ascii_uppercase();
    let upper = upper
        .strip_prefix("COMPD_CS[")
        .or_else(|| upper.strip_prefix("COMPOUNDCRS["))
        .and_then(|rest| {
            rest.find(',')
                .map(|i| rest[i + 1..].trim_start().to_string())
        })
        .unwrap_or(upper);
    for (head, crs) in [
        ("GEOGCS[", Crs::Geographic),
        ("GEOGCRS[", Crs::Geographic),
        ("GEODCRS[", Crs::Geographic),
        ("PROJCS[", Crs::Projected),
        ("PROJCRS[", Crs::Projected),
    ] {
        if upper.starts_with(head) {
            return Some(crs);
        }
    }
    upper.lines().find_map(|l| {
        let mut w = l.split_whitespace();
        (w.next() == Some("PROJECTION")).then(|| match w.next() {
            Some("GEOGRAPHIC") => Some(Crs::Geographic),
            Some(_) => Some(Crs::Projected),
            None => None,
        })?
    })
}

/// What a `.prj` says about a grid: its kind, EPSG code and units ([`prj_info`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PrjInfo {
    /// Geographic or projected; `None` for a local (engineering) frame or a text that says
    /// neither.
    pub crs: Option<Crs>,
    /// EPSG code of the horizontal system (WKT `AUTHORITY["EPSG",…]` / `ID["EPSG",…]` of
    /// the horizontal CRS itself; WGS84 geographic or UTM in the key-value form).
    pub epsg: Option<u16>,
    /// Metres per unit of the coordinates (projected systems) and of the elevations (a
    /// vertical system's unit, or `Zunits`).
    pub units: Units,
}

/// Reads a `.prj` text: its kind (as [`crs_of_prj`]), EPSG code and units.
///
/// Honoured: a projected system's linear unit (WKT1 `UNIT` of `PROJCS` / `LOCAL_CS`, WKT2
/// `LENGTHUNIT`, key-value `Units METERS` / `FEET`, which GDAL and ESRI take as US survey
/// feet), a vertical system's unit (`VERT_CS` / `VERTCRS` of a compound system, key-value
/// `Zunits`). Refused, with a message naming the keyword and how to fix it: geocentric systems
/// (`GEOCCS`, a `GEODCRS` with a Cartesian `CS`), rotated-pole grids (`DERIVINGCONVERSION`,
/// `+proj=ob_tran`), lon/lat in angular units other than degrees, unit factors that are not
/// positive numbers, and WKT keywords runup does not know. A text that is neither WKT nor the
/// key-value form says nothing (`Ok` with `crs = None`), as before.
pub fn prj_info(text: &str) -> Result<PrjInfo, String> {
    match wkt::parse(text) {
        Some(root) => wkt_info(&root),
        None => key_value_info(text),
    }
}

const GEOGRAPHIC: [&str; 5] = [
    "GEOGCS",
    "GEOGCRS",
    "GEOGRAPHICCRS",
    "GEODCRS",
    "GEODETICCRS",
];
const PROJECTED: [&str; 3] = ["PROJCS", "PROJCRS", "PROJECTEDCRS"];
const LOCAL: [&str; 3] = ["LOCAL_CS", "ENGCRS", "ENGINEERINGCRS"];
const VERTICAL: [&str; 3] = ["VERT_CS", "VERTCRS", "VERTICALCRS"];
const REPROJECT: &str = "reproject the DEM to lon/lat degrees or metres (e.g. `gdalwarp -t_srs \
                         EPSG:4326`, or the UTM zone's EPSG code)";

/// The unit factor of `node`: its own `UNIT`/`LENGTHUNIT`/`ANGLEUNIT` child, else one in its
/// `CS` or `AXIS` children (WKT2 may put it on each axis).
fn unit_of(node: &Node, names: &[&str]) -> Result<Option<(String, f64)>, String> {
    let unit = node
        .child(names)
        .or_else(|| node.children(&["AXIS", "CS"]).find_map(|a| a.child(names)));
    let Some(u) = unit else { return Ok(None) };
    let name = u.text(0).unwrap_or("").to_string();
    match u.num(1) {
        Some(f) if f.is_finite() && f > 0.0 => Ok(Some((name, f))),
        _ => Err(format!(
            "{}[\"{name}\", …] of {} has no positive conversion factor to metres (or radians); \
             fix the .prj (e.g. write it with `gdalsrsinfo -o wkt1`)",
            u.name, node.name
        )),
    }
}

fn epsg_of(node: &Node) -> Option<u16> {
    let id = node.child(&["AUTHORITY", "ID"])?;
    let code = id.num(1)?;
    (id.text(0)?.eq_ignore_ascii_case("EPSG") && (1.0..32767.0).contains(&code))
        .then_some(code as u16)
}

fn wkt_info(root: &Node) -> Result<PrjInfo, String> {
    let mut node = root;
    if node.name == "BOUNDCRS" {
        node = node
            .child(&["SOURCECRS"])
            .and_then(|s| {
                s.args.iter().find_map(|a| match a {
                    wkt::Arg::Node(n) => Some(n),
                    _ => None,
                })
            })
            .ok_or("BOUNDCRS without a SOURCECRS; fix the .prj")?;
    }
    let (horizontal, vertical) = if node.name == "COMPD_CS" || node.name == "COMPOUNDCRS" {
        let all: Vec<&str> = GEOGRAPHIC
            .iter()
            .chain(&PROJECTED)
            .chain(&LOCAL)
            .copied()
            .collect();
        let h = node.child(&all).ok_or(format!(
            "{} holds no horizontal system runup knows (GEOGCS, PROJCS, …); {REPROJECT}",
            node.name
        ))?;
        (h, node.child(&VERTICAL))
    } else {
        (node, None)
    };
    let h = horizontal;
    let mut info = PrjInfo {
        epsg: epsg_of(h),
        ..PrjInfo::default()
    };
    let name = h.name.as_str();
    if h.contains(&["DERIVINGCONVERSION"]) || h.all_text().contains("OB_TRAN") {
        return Err(format!(
            "{name} is a rotated-pole (derived) system (DERIVINGCONVERSION or +proj=ob_tran); \
             runup does not read rotated grids: {REPROJECT}"
        ));
    }
    if GEOGRAPHIC.contains(&name) {
        let cartesian = h
            .child(&["CS"])
            .and_then(|cs| cs.text(0))
            .is_some_and(|t| t.eq_ignore_ascii_case("cartesian"));
        if cartesian {
            return Err(format!(
                "{name} with CS[Cartesian] is a geocentric (x, y, z) system; {REPROJECT}"
            ));
        }
        if let Some((unit, f)) = unit_of(h, &["UNIT", "ANGLEUNIT"])? {
            if (f / 1f64.to_radians() - 1.0).abs() > 1e-6 {
                return Err(format!(
                    "{name} gives longitude/latitude in UNIT \"{unit}\" ({f} rad), not degrees; \
                     {REPROJECT}"
                ));
            }
        }
        info.crs = Some(Crs::Geographic);
    } else if PROJECTED.contains(&name) || LOCAL.contains(&name) {
        if let Some((_, f)) = unit_of(h, &["UNIT", "LENGTHUNIT"])? {
            info.units.linear = f;
        }
        info.crs = PROJECTED.contains(&name).then_some(Crs::Projected);
    } else if name == "GEOCCS" {
        return Err(format!(
            "GEOCCS is a geocentric (x, y, z) system; {REPROJECT}"
        ));
    } else {
        return Err(format!(
            "`{name}[` is not a coordinate system runup reads (it knows GEOGCS/GEOGCRS, \
             PROJCS/PROJCRS, LOCAL_CS/ENGCRS, COMPD_CS/COMPOUNDCRS, BOUNDCRS); {REPROJECT}"
        ));
    }
    if let Some(v) = vertical {
        if let Some((_, f)) = unit_of(v, &["UNIT", "LENGTHUNIT"])? {
            info.units.vertical = f;
        }
    }
    Ok(info)
}

/// Metres per unit of a key-value `Units` / `Zunits` value; `Err` names what is not known.
fn key_value_unit(key: &str, value: &str) -> Result<Option<f64>, String> {
    Ok(match value {
        "METERS" | "METER" | "METRES" | "METRE" | "M" => Some(1.0),
        // As GDAL (`gdalsrsinfo`) and ESRI read the key-value form: US survey feet.
        "FEET" | "FOOT" | "FT" => Some(US_SURVEY_FOOT),
        "NO" | "" => None,
        other => {
            return Err(format!(
                "`{key} {other}` is not a unit runup knows (METERS, FEET, NO); fix the .prj or \
                 {REPROJECT}"
            ))
        }
    })
}

fn key_value_info(text: &str) -> Result<PrjInfo, String> {
    let upper = text.trim_start_matches('\u{feff}').to_ascii_uppercase();
    let get = |key: &str| {
        upper.lines().find_map(|l| {
            let mut w = l.split_whitespace();
            (w.next() == Some(key)).then(|| w.next().unwrap_or("").to_string())
        })
    };
    let mut info = PrjInfo::default();
    let Some(projection) = get("PROJECTION") else {
        return Ok(info);
    };
    let wgs84 = get("DATUM").as_deref() == Some("WGS84");
    let units = get("UNITS").unwrap_or_default();
    if projection == "GEOGRAPHIC" {
        info.crs = Some(Crs::Geographic);
        if !matches!(units.as_str(), "" | "DD") {
            return Err(format!(
                "`Projection GEOGRAPHIC` with `Units {units}`: runup reads longitude/latitude \
                 in decimal degrees (`Units DD`); {REPROJECT}"
            ));
        }
        info.epsg = wgs84.then_some(4326);
    } else {
        info.crs = Some(Crs::Projected);
        if let Some(f) = key_value_unit("Units", &units)? {
            info.units.linear = f;
        }
        let zone: Option<i32> = get("ZONE").and_then(|z| z.parse().ok());
        if let (true, "UTM", Some(z)) = (wgs84, projection.as_str(), zone) {
            let south = z < 0 || get("YSHIFT").is_some_and(|y| y.parse() == Ok(10_000_000.0));
            if (1..=60).contains(&z.abs()) {
                info.epsg = Some(if south { 32700 } else { 32600 } + z.unsigned_abs() as u16);
            }
        }
    }
    if let Some(f) = key_value_unit("Zunits", &get("ZUNITS").unwrap_or_default())? {
        info.units.vertical = f;
    }
    Ok(info)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wkt_and_key_value_forms() {
        let geo = r#"GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563]]]"#;
        assert_eq!(crs_of_prj(geo), Some(Crs::Geographic));
        let utm =
            r#"PROJCS["WGS 84 / UTM zone 56S",GEOGCS["WGS 84"],PROJECTION["Transverse_Mercator"]]"#;
        assert_eq!(crs_of_prj(utm), Some(Crs::Projected));
        let compd = r#"COMPD_CS["x",GEOGCS["WGS 84"],VERT_CS["EGM96"]]"#;
        assert_eq!(crs_of_prj(compd), Some(Crs::Geographic));
        assert_eq!(
            crs_of_prj("Projection    UTM\nZone 56\n"),
            Some(Crs::Projected)
        );
        assert_eq!(crs_of_prj("Projection GEOGRAPHIC\n"), Some(Crs::Geographic));
        assert_eq!(crs_of_prj("LOCAL_CS[\"lab\"]"), None);
    }

    #[test]
    fn units_and_epsg_of_wkt1_wkt2_and_key_value() {
        let ft = r#"PROJCS["NAD83 / California zone 3 (ftUS)",GEOGCS["NAD83",DATUM["North_American_Datum_1983",SPHEROID["GRS 1980",6378137,298.257222101]],UNIT["degree",0.0174532925199433]],PROJECTION["Lambert_Conformal_Conic_2SP"],UNIT["US survey foot",0.304800609601219,AUTHORITY["EPSG","9003"]],AUTHORITY["EPSG","2227"]]"#;
        let i = prj_info(ft).unwrap();
        assert_eq!((i.crs, i.epsg), (Some(Crs::Projected), Some(2227)));
        assert!((i.units.linear - US_SURVEY_FOOT).abs() < 1e-12);
        assert_eq!(i.units.vertical, 1.0);
        let geo = r#"GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563]],UNIT["degree",0.0174532925199433],AUTHORITY["EPSG","4326"]]"#;
        let i = prj_info(geo).unwrap();
        assert_eq!(
            (i.crs, i.epsg, i.units),
            (Some(Crs::Geographic), Some(4326), Units::METRES)
        );
        let wkt2 = r#"COMPOUNDCRS["x",PROJCRS["WGS 84 / UTM zone 56S",BASEGEOGCRS["WGS 84",ANGLEUNIT["degree",0.0174532925199433]],CONVERSION["UTM zone 56S",METHOD["Transverse Mercator"]],CS[Cartesian,2],AXIS["easting",east,LENGTHUNIT["metre",1]],AXIS["northing",north,LENGTHUNIT["metre",1]],ID["EPSG",32756]],VERTCRS["NAVD88 height (ftUS)",VDATUM["NAVD88"],CS[vertical,1],AXIS["gravity-related height",up,LENGTHUNIT["US survey foot",0.304800609601219]]]]"#;
        let i = prj_info(wkt2).unwrap();
        assert_eq!(
            (i.crs, i.epsg, i.units.linear),
            (Some(Crs::Projected), Some(32756), 1.0)
        );
        assert!((i.units.vertical - US_SURVEY_FOOT).abs() < 1e-12);
        let kv = "Projection    UTM\nZone          56\nDatum         WGS84\nZunits        NO\n\
                  Units         METERS\nSpheroid      WGS84\nXshift        500000\n\
                  Yshift        10000000\nParameters\n";
        let i = prj_info(kv).unwrap();
        assert_eq!(
            (i.crs, i.epsg, i.units),
            (Some(Crs::Projected), Some(32756), Units::METRES)
        );
        let i = prj_info("Projection STATEPLANE\nUnits FEET\nZunits FEET\n").unwrap();
        assert_eq!(i.units.linear, US_SURVEY_FOOT);
        assert_eq!(i.units.vertical, US_SURVEY_FOOT);
        assert_eq!(prj_info("nothing here").unwrap(), PrjInfo::default());
    }

    #[test]
    fn rotated_geocentric_and_unknown_systems_are_refused_by_name() {
        let cases = [
            (
                r#"GEOCCS["WGS 84",DATUM["WGS_1984"]]"#,
                "GEOCCS is a geocentric",
            ),
            (
                r#"GEODCRS["WGS 84",DATUM["WGS_1984"],CS[Cartesian,3]]"#,
                "CS[Cartesian]",
            ),
            (
                r#"GEOGCRS["rot",BASEGEOGCRS["WGS 84"],DERIVINGCONVERSION["Pole rotation"]]"#,
                "rotated-pole",
            ),
            (
                r#"PROJCS["unnamed",GEOGCS["WGS 84"],EXTENSION["PROJ4","+proj=ob_tran +o_proj=longlat"]]"#,
                "rotated-pole",
            ),
            (
                r#"GEOGCS["x",UNIT["grad",0.015707963267949]]"#,
                "UNIT \"grad\"",
            ),
            (
                r#"PROJCS["x",UNIT["metre",0]]"#,
                "no positive conversion factor",
            ),
            (r#"FOOCRS["x"]"#, "`FOOCRS[` is not a coordinate system"),
            ("Projection UTM\nUnits CHAINS\n", "`Units CHAINS`"),
            ("Projection GEOGRAPHIC\nUnits RADIANS\n", "`Units RADIANS`"),
        ];
        for (text, want) in cases {
            let e = prj_info(text).unwrap_err();
            assert!(e.contains(want) && e.contains("gdal"), "{text}: {e}");
        }
    }
}
