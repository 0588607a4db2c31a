//! Where the piston stands: a line given by two points (local or map coordinates), or aimed
//! at the coast by an angle to its mean shoreline normal ([`crate::AimConfig`]).

use runup_dem::Dem;

use crate::{GenerateError, LineFrame, WavemakerConfig};
use runup_state::PistonLine;

/// The coast's shoreline: mean position of the shoreline nodes and their mean seaward unit
/// normal (local frame), or `None` if no node below `sea` has a neighbour at or above it.
///
/// Shoreline nodes are DEM nodes below sea level with a 4-neighbour at or above it; the
/// seaward normal at each is its unit downhill gradient (central differences), and the mean
/// is normalised again.
pub fn mean_shoreline(dem: &Dem, sea: f64) -> Option<([f64; 2], [f64; 2])> {
    let (nc, nr) = (dem.grid.ncols, dem.grid.nrows);
    let z = |i: usize, j: usize| dem.z[dem.grid.index(i, j)];
    let (mut pos, mut dir, mut n) = ([0.0; 2], [0.0; 2], 0usize);
    for j in 0..nr {
        for i in 0..nc {
            let v = z(i, j);
            if v.is_nan() || v >= sea {
                continue;
            }
            let nb = [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)]
                .iter()
                .filter_map(|&(di, dj)| {
                    let (a, b) = (i as i64 + di, j as i64 + dj);
                    (a >= 0 && b >= 0 && (a as usize) < nc && (b as usize) < nr)
                        .then(|| z(a as usize, b as usize))
                })
                .any(|w| w >= sea);
            if !nb {
                continue;
            }
            let (il, ir) = (i.saturating_sub(1), (i + 1).min(nc - 1));
            let (jd, ju) = (j.saturating_sub(1), (j + 1).min(nr - 1));
            let gx = (z(ir, j) - z(il, j)) / ((ir - il) as f64 * dem.grid.cell);
            let gy = (z(i, ju) - z(i, jd)) / ((ju - jd) as f64 * dem.grid.cell);
            let g = (gx * gx + gy * gy).sqrt();
            if g.is_nan() || g <= 0.0 {
                continue; // NaN neighbours or flat
            }
            let (x, y) = dem.node_xy(i, j);
            pos[0] += x;
            pos[1] += y;
            dir[0] -= gx / g;
            dir[1] -= gy / g;
            n += 1;
        }
    }
    let norm = (dir[0] * dir[0] + dir[1] * dir[1]).sqrt();
    (n > 0 && norm > 0.0).then(|| {
        (
            [pos[0] / n as f64, pos[1] / n as f64],
            [dir[0] / norm, dir[1] / norm],
        )
    })
}

/// The piston line of `w` in the local frame of `dem` (coasts) or of the tank (`dem` None).
pub(crate) fn piston_line(
    w: &WavemakerConfig,
    dem: Option<&Dem>,
    sea: f64,
) -> Result<PistonLine, GenerateError> {
    let err = |m: String| GenerateError::Placement(m);
    if let Some(aim) = &w.aim {
        let dem = dem.ok_or_else(|| {
            err(
                "wavemaker.aim needs a coast (a DEM) to aim at; give start and end in a tank"
                    .into(),
            )
        })?;
        let (centre, seaward) = mean_shoreline(dem, sea).ok_or_else(|| {
            err(format!(
                "wavemaker.aim: the DEM has no shoreline at particles.sea_level = {sea} m; \
                 give start and end instead"
            ))
        })?;
        let target = aim.target.unwrap_or(centre);
        // Travel direction: onshore (against the seaward normal), turned by `angle`.
        let (s, c) = aim.angle.to_radians().sin_cos();
        let on = [-seaward[0], -seaward[1]];
        let d = [c * on[0] - s * on[1], s * on[0] + c * on[1]];
        let mid = [
            target[0] - d[0] * aim.distance,
            target[1] - d[1] * aim.distance,
        ];
        // start → end runs so that its left-hand normal is d.
        let e = [d[1], -d[0]];
        let h = aim.length / 2.0;
        return Ok(PistonLine {
            start: [mid[0] - e[0] * h, mid[1] - e[1] * h],
            end: [mid[0] + e[0] * h, mid[1] + e[1] * h],
        });
    }
    let (Some(a), Some(b)) = (w.start, w.end) else {
        return Err(err(
            "wavemaker: give both start and end, or a [wavemaker.aim] section".into(),
        ));
    };
    match (w.frame, dem) {
        (LineFrame::Local, _) => Ok(PistonLine { start: a, end: b }),
        (LineFrame::Map, Some(dem)) => {
            let (sa, sb) = (dem.map_to_local(a[0], a[1]), dem.map_to_local(b[0], b[1]));
            Ok(PistonLine {
                start: [sa.0, sa.1],
                end: [sb.0, sb.1],
            })
        }
        (LineFrame::Map, None) => Err(err(
            "wavemaker.frame = \"map\" needs a DEM; a tank's piston is in local coordinates".into(),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::AimConfig;

    /// A straight coast: sea in the south-west, shoreline along x + y = 1000.
    fn diagonal(x: f64, y: f64) -> f64 {
        0.05 * (x + y - 1000.0)
    }

    fn wavemaker(aim: Option<AimConfig>) -> WavemakerConfig {
        toml::from_str::<WavemakerConfig>(
            "start = [0.0, 0.0]\nend = [1.0, 0.0]\nv_max = 1.0\nf = 0.2",
        )
        .map(|w| WavemakerConfig {
            start: aim.is_none().then_some([100.0, 200.0]),
            end: aim.is_none().then_some([300.0, 200.0]),
            aim,
            ..w
        })
        .unwrap()
    }

    #[test]
    fn mean_shoreline_of_a_straight_coast() {
        let dem = Dem::from_fn(100, 100, 10.0, diagonal);
        let (c, n) = mean_shoreline(&dem, 0.0).unwrap();
        let r = std::f64::consts::FRAC_1_SQRT_2;
        // Seaward is south-west; the centre lies just seaward of x + y = 1000.
        assert!((n[0] + r).abs() < 1e-9 && (n[1] + r).abs() < 1e-9, "{n:?}");
        assert!(
            (c[0] + c[1] - 1000.0).abs() < 15.0 && (c[0] - c[1]).abs() < 1.0,
            "{c:?}"
        );
    }

    #[test]
    fn aim_turns_the_line_about_the_target() {
        let dem = Dem::from_fn(100, 100, 10.0, diagonal);
        let aim = |angle: f64| AimConfig {
            angle,
            distance: 300.0,
            length: 400.0,
            target: Some([500.0, 500.0]),
        };
        let line = piston_line(&wavemaker(Some(aim(0.0))), Some(&dem), 0.0).unwrap();
        let n = crate::stroke_normal(&line).unwrap();
        let r = std::f64::consts::FRAC_1_SQRT_2;
        // Straight onshore: towards north-east, the line's middle 300 m offshore of the target.
        assert!((n.x - r).abs() < 1e-9 && (n.y - r).abs() < 1e-9, "{n:?}");
        let mid = [
            (line.start[0] + line.end[0]) / 2.0,
            (line.start[1] + line.end[1]) / 2.0,
        ];
        assert!((mid[0] - (500.0 - 300.0 * r)).abs() < 1e-6, "{mid:?}");
        let len =
            ((line.end[0] - line.start[0]).powi(2) + (line.end[1] - line.start[1]).powi(2)).sqrt();
        assert!((len - 400.0).abs() < 1e-9);
        // Turned 45° counter-clockwise: the wave travels north.
        let line = piston_line(&wavemaker(Some(aim(45.0))), Some(&dem), 0.0).unwrap();
        let n = crate::stroke_normal(&line).unwrap();
        assert!(n.x.abs() < 1e-9 && (n.y - 1.0).abs() < 1e-9, "{n:?}");
    }

    #[test]
    fn map_coordinates_go_through_the_dem_frame() {
        let mut dem = Dem::from_fn(10, 10, 10.0, diagonal);
        dem.grid.origin = (5000.0, 7000.0);
        let mut w = wavemaker(None);
        w.frame = LineFrame::Map;
        w.start = Some([5100.0, 7200.0]);
        let line = piston_line(&w, Some(&dem), 0.0).unwrap();
        assert_eq!(line.start, [100.0, 200.0]);
        assert!(piston_line(&w, None, 0.0).is_err());
    }
}
