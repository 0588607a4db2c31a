//! The diagnostics stage a scene calls for: the energy budget, gauges and probes (on a tank's
//! bed where there is no DEM), inundation maps over the ground, and the fixed solids' pressure
//! loads.

use crate::Prepared;
use anyhow::{anyhow, Result};
use runup_diagnostics::{
    Diagnostics, Gauges, Inundation, LoadFace, LoadSolid, Loads, Probes, Stage,
};

/// The diagnostics stage of `prepared`, with the initial potential energy and whether it has
/// gauges. `initial_potential` continues a run (the checkpoint's reference energy); `None`
/// measures it on the generated particles.
pub fn diagnostics_stage(
    prepared: &Prepared,
    initial_potential: Option<f64>,
) -> Result<(Stage, f64, bool)> {
    let scene = &prepared.scene;
    let p0 = &prepared.generated.particles;
    let (g, rho0) = (scene.solver.gravity, prepared.generated.rho0);
    let eos = runup_solver::Tait::new(rho0, scene.solver.gamma, prepared.derived.sound_speed);
    let h = prepared.derived.h;
    let diagnostics = match initial_potential {
        Some(e0) => Diagnostics::with_initial_potential(g, eos, h, e0),
        None => Diagnostics::new(p0, g, eos, h),
    }
    .walls_hold_energy(scene.solver.boundary.model != runup_solver::BoundaryModel::Adami);
    let initial_potential = diagnostics.initial_potential();
    let intervals = scene.intervals();
    let dp = prepared.generated.fluid_spacing;
    let dims = prepared.generated.dimensions;
    // A tank's bed: its floor profile (z = 0 unless `particles.tank.floor` raises it).
    let bed = runup_particles::Floor::new(
        scene
            .particles
            .tank
            .as_ref()
            .map_or(&[][..], |t| t.floor.as_slice()),
    );
    let on_bed = |x: f64, _: f64| bed.at(x);
    let gauges = Gauges::new(&scene.diagnostics.gauges, prepared.dem.as_ref(), h, dp)
        .map_err(|e| anyhow!("{}: {e}", prepared.name))?
        .with_dimensions(dims);
    let gauges = if prepared.dem.is_none() {
        gauges.with_bed(&on_bed)
    } else {
        gauges
    };
    let probes = Probes::new(
        &scene.diagnostics.probes,
        intervals.gauges,
        prepared.dem.as_ref(),
        h,
        dp,
        g,
        dims,
    )
    .map_err(|e| anyhow!("{}: {e}", prepared.name))?;
    let probes = if prepared.dem.is_none() {
        probes.with_bed(&on_bed)
    } else {
        probes
    };
    let inundation = inundation(prepared, &bed, dp, h, dims);
    // The tank's fixed solids: pressure loads over the faces the fluid sees.
    let solids: Vec<LoadSolid> = prepared
        .generated
        .report
        .solids
        .iter()
        .map(|s| {
            let faces = s.faces.iter().map(|f| LoadFace {
                pos: f.pos,
                normal: f.normal,
                area: f.area,
            });
            LoadSolid::new(s.name.clone(), faces.collect())
        })
        .collect();
    let loads_dt = scene.diagnostics.loads_interval.unwrap_or(intervals.gauges);
    let loads = Loads::new(solids, loads_dt, h, g, dims);
    let has_gauges = !gauges.is_empty();
    let stage = Stage::new(diagnostics, gauges, inundation, intervals)
        .with_probes(probes)
        .with_loads(loads);
    Ok((stage, initial_potential, has_gauges))
}

/// The inundation accumulator of `prepared`, if `[diagnostics.inundation]` asks for one and
/// there is ground to cover.
fn inundation(
    prepared: &Prepared,
    bed: &runup_particles::Floor,
    dp: f64,
    h: f64,
    dims: u8,
) -> Option<Inundation> {
    let scene = &prepared.scene;
    let inu_cfg = &scene.diagnostics.inundation;
    // The ground the maps cover: the DEM (land above sea level), or a tank's floor (its
    // profile, all of it counted as land, cells of dp by default).
    let floor = scene.particles.tank.as_ref().map(|t| {
        let cell = inu_cfg.cell.unwrap_or(dp);
        let n = |l: f64| ((l / cell + 1e-9).floor() as usize).max(1);
        runup_dem::Dem::from_fn(n(t.size[0]), n(t.size[1]), cell, |x, _| bed.at(x))
    });
    let ground = match (&prepared.dem, &floor) {
        (Some(dem), _) => Some((dem, scene.particles.sea_level)),
        // A coast's flume (particles.transect): land is the bed above its sea level.
        (None, Some(f)) if scene.particles.transect.is_some() => {
            Some((f, scene.particles.sea_level))
        }
        (None, Some(f)) => Some((f, f64::NEG_INFINITY)),
        (None, None) => None,
    };
    ground.filter(|_| inu_cfg.enabled).map(|(dem, sea)| {
        Inundation::new(
            dem,
            sea,
            inu_cfg.cell.unwrap_or(dem.grid.cell),
            h,
            inu_cfg.wet_depth.unwrap_or(0.5 * dp),
        )
        .with_dimensions(dims)
    })
}
