//! What the cases measure on: the scene's tank and its water block, the fluid particles, and
//! the level of a water column.

use anyhow::{anyhow, Result};
use runup_scene::Prepared;
use runup_state::{Kind, Particles};

/// The scene's tank and its first water block: (tank size, block min, block max).
pub(super) fn tank_and_block(p: &Prepared, case: &str) -> Result<([f64; 3], [f64; 3], [f64; 3])> {
    let tank = p.scene.particles.tank.as_ref().ok_or_else(|| {
        anyhow!("reference case {case} needs a tank scene (particles.setup = \"tank\")")
    })?;
    let b = tank
        .fluid
        .first()
        .ok_or_else(|| anyhow!("reference case {case}: particles.tank.fluid is empty"))?;
    Ok((tank.size, b.min, b.max))
}

pub(super) fn fluid(q: &Particles) -> impl Iterator<Item = usize> + '_ {
    (0..q.len()).filter(|&i| q.kind[i] == Kind::Fluid)
}

/// Water level at x over a floor at z = 0: the top of the fluid column connected to the floor
/// (particles within dp of x in x, stacked with gaps under 1.5 dp), plus dp/2; 0 if dry.
pub(super) fn column_level(q: &Particles, x: f64, dp: f64) -> f64 {
    let mut z: Vec<f64> = fluid(q)
        .filter(|&i| (q.pos[i].x - x).abs() < dp)
        .map(|i| q.pos[i].z)
        .collect();
    z.sort_by(f64::total_cmp);
    let mut top = None;
    for &zi in &z {
        let limit = top.map_or(1.5 * dp, |t: f64| t + 1.5 * dp);
        if zi > limit {
            break;
        }
        top = Some(zi);
    }
    top.map_or(0.0, |t| t + 0.5 * dp)
}
