//! `.prj` files next to a grid: the coordinate system, as WKT or in the older ESRI
//! `Projection UTM` / `Zone 56` key-value form.

use crate::Crs;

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
}
