//! A coast's profile as a 2D flume (`particles.dimensions = 2` with `[particles.transect]`):
//! the DEM sampled along the transect becomes the floor profile of a 2D tank, whose x is the
//! distance from `transect.start` and whose z = 0 is the lowest bed along the transect.

use crate::lattice::nodes;
use crate::{FluidBox, GenerateError, ParticlesConfig, Setup, TankConfig};
use runup_dem::Dem;
use serde::{Deserialize, Serialize};

/// Scene section `[particles.transect]`: the line of a 2D coast, in the DEM's local frame
/// (metres from its lower-left corner, as `wavemaker.start`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransectConfig {
    /// First end, local `[x, y]` \[m\]: the flume's x = 0 (put it in the sea).
    pub start: [f64; 2],
    /// Second end, local `[x, y]` \[m\]: the flume's x = its length.
    pub end: [f64; 2],
}

impl TransectConfig {
    /// Checks what serde cannot; the message names the key.
    pub fn validate(&self) -> Result<(), String> {
        if self.start.iter().chain(&self.end).any(|v| !v.is_finite()) {
            return Err("particles.transect.start/end: coordinates must be finite".into());
        }
        if self.start == self.end {
            return Err(
                "particles.transect: start and end must differ (they give the line)".into(),
            );
        }
        Ok(())
    }

    /// Length of the transect \[m\].
    pub fn length(&self) -> f64 {
        (self.end[0] - self.start[0]).hypot(self.end[1] - self.start[1])
    }
}

/// The 2D tank a coast `cfg` with `dimensions = 2` runs as, or `None` for any other scene.
///
/// The bed is the DEM sampled along the transect every min(DEM cell, boundary spacing),
/// shifted by the lowest sample (the tank's z = 0), so `sea_level` becomes sea − that
/// lowest bed. The water is the wet stretch around the seed (`ocean_seed` projected onto the
/// transect, default the deepest sample): below sea level, between the shorelines on either
/// side of it (a basin behind a ridge stays dry), from the bed up. The tank rises to
/// sea level + `walls.height` (or a spacing over the highest bed); its walls stand at both ends,
/// as a tank's, a kernel support deep. The tank keeps `transect` (the mark of a coast's flume:
/// its paddle may stand on the raised bed, and its water box is not cut to whole layers but
/// anchored, as a coast's, at the lowest bed). The boundary spacing is the key's, else dp (a
/// tank's default, so the bed's lattice continues the fluid's).
pub fn flume(
    cfg: &ParticlesConfig,
    dem: Option<&Dem>,
) -> Result<Option<ParticlesConfig>, GenerateError> {
    if cfg.setup != Setup::Coast || cfg.dimensions != 2 {
        return Ok(None);
    }
    let err = |m: String| GenerateError::Placement(m);
    let t = cfg.transect.as_ref().ok_or_else(|| {
        err(
            "particles.dimensions = 2 on a coast needs a [particles.transect] section \
             (start = [x, y], end = [x, y], local metres): the 2D flume is the DEM's profile \
             along it"
                .into(),
        )
    })?;
    let dem = dem.ok_or(GenerateError::MissingDem)?;
    let len = t.length();
    let bs = cfg.boundary_spacing.unwrap_or(cfg.fluid_spacing);
    let at = |s: f64| {
        let f = s / len;
        (
            t.start[0] + f * (t.end[0] - t.start[0]),
            t.start[1] + f * (t.end[1] - t.start[1]),
        )
    };
    let mut bed = Vec::new();
    for s in nodes(0.0, len, dem.grid.cell.min(bs)) {
        let (x, y) = at(s);
        let (x0, x1, y0, y1) = dem.extent();
        let z = dem.height_at(x, y).ok_or_else(|| {
            err(format!(
                "particles.transect: the transect leaves the DEM or crosses NODATA at {s:.3} m \
                 from its start (local [{x:.3}, {y:.3}]); keep start and end inside the DEM's \
                 extent [{x0}, {x1}] × [{y0}, {y1}] and off NODATA"
            ))
        })?;
        bed.push([s, z]);
    }
    let low = bed.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
    let high = bed.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max);
    let sea = cfg.sea_level;
    if sea <= low {
        return Err(err(format!(
            "particles.transect: the bed along it lies above particles.sea_level = {sea} m \
             everywhere (lowest {low} m): no water; move the transect into the sea"
        )));
    }
    // The wet stretch around the seed.
    let seed = match cfg.ocean_seed {
        Some(p) => {
            let (dx, dy) = (t.end[0] - t.start[0], t.end[1] - t.start[1]);
            let s = ((p[0] - t.start[0]) * dx + (p[1] - t.start[1]) * dy) / len;
            (0..bed.len())
                .min_by(|&a, &b| (bed[a][0] - s).abs().total_cmp(&(bed[b][0] - s).abs()))
                .unwrap_or(0)
        }
        None => (0..bed.len())
            .min_by(|&a, &b| bed[a][1].total_cmp(&bed[b][1]))
            .unwrap_or(0),
    };
    if bed[seed][1] >= sea {
        return Err(err(format!(
            "particles.ocean_seed: its point on the transect ({:.3} m from start) is not in the \
             sea (bed {:.3} m, sea_level {sea} m); give a point where the bed is below sea level",
            bed[seed][0], bed[seed][1]
        )));
    }
    let wet = |k: usize| bed[k][1] < sea;
    let mut a = seed;
    while a > 0 && wet(a - 1) {
        a -= 1;
    }
    let mut b = seed;
    while b + 1 < bed.len() && wet(b + 1) {
        b += 1;
    }
    // Out to the shorelines between the last wet and first dry samples.
    let cross = |w: usize, d: usize| {
        let (p, q) = (bed[w], bed[d]);
        p[0] + (q[0] - p[0]) * (sea - p[1]) / (q[1] - p[1])
    };
    let x0 = if a == 0 { 0.0 } else { cross(a, a - 1) };
    let x1 = if b + 1 == bed.len() {
        len
    } else {
        cross(b, b + 1)
    };
    // On the fluid lattice's cells from the tank's corner (only nodes above the bed fill).
    let dp = cfg.fluid_spacing;
    let (x0, x1) = ((x0 / dp).floor() * dp, ((x1 / dp).ceil() * dp).min(len));
    let top = (sea + cfg.walls.height).max(high + bs) - low;
    let floor: Vec<[f64; 2]> = bed.iter().map(|p| [p[0], p[1] - low]).collect();
    Ok(Some(ParticlesConfig {
        setup: Setup::Tank,
        boundary_spacing: Some(bs),
        sea_level: sea - low,
        ocean_seed: None,
        tank: Some(TankConfig {
            size: [len, cfg.fluid_spacing, top],
            fluid: vec![FluidBox {
                min: [x0, 0.0, 0.0],
                max: [x1, cfg.fluid_spacing, sea - low],
            }],
            floor,
            floor_sampling: Default::default(),
        }),
        ..cfg.clone()
    }))
}
