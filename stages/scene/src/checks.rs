//! Checks on a scene that span stages, made after generation: what a 2D coast cannot place,
//! sampling intervals shorter than the scene's steps, and a wave-maker paddle left dry.

use super::config::Scene;
use runup_state::{Generated, Kind};

/// What a 2D coast (the flume along `particles.transect`) cannot place: a wave-maker, gauge or
/// probe in map coordinates or aimed at the shoreline; they are given in the flume's frame (x the
/// distance from `transect.start`, the flume the plane y = 0).
pub(super) fn refuse_off_transect(scene: &Scene) -> Result<(), String> {
    let frame = "a 2D coast is the flume along particles.transect: give local coordinates in its \
                 frame (x the distance from transect.start)";
    if let Some(w) = &scene.wavemaker {
        if w.aim.is_some() {
            return Err(format!(
                "wavemaker.aim: {frame}, the piston line across it, e.g. start = [x, 1.0], end = \
                 [x, -1.0] (moving towards +x)"
            ));
        }
        if w.frame == runup_particles::LineFrame::Map {
            return Err(format!("wavemaker.frame = \"map\": {frame}"));
        }
    }
    let map = runup_diagnostics::Frame::Map;
    let d = &scene.diagnostics;
    if let Some(i) = d.gauges.iter().position(|g| g.frame == map) {
        return Err(format!("diagnostics.gauges[{i}].frame = \"map\": {frame}"));
    }
    if let Some(i) = d.probes.iter().position(|p| p.frame == map) {
        return Err(format!("diagnostics.probes[{i}].frame = \"map\": {frame}"));
    }
    Ok(())
}

/// Refuses a sampling interval shorter than a tenth of the longest step the scene can take
/// (`dt_max`): a row or frame is taken at most once a step, and such an interval only makes the
/// run loop over instants it cannot sample (10⁻¹² s stalled a run at its first steps).
pub(super) fn check_intervals(scene: &Scene, dt_max: f64) -> Result<(), String> {
    let d = &scene.diagnostics;
    let mut named: Vec<(String, f64)> = vec![(
        "run.diagnostics_interval".into(),
        scene.run.diagnostics_interval(),
    )];
    let optional = [
        (
            "run.frame_interval",
            scene.run.frame_interval.filter(|&f| f > 0.0),
        ),
        ("diagnostics.gauge_interval", d.gauge_interval),
        ("diagnostics.loads_interval", d.loads_interval),
        ("diagnostics.inundation.interval", d.inundation.interval),
        ("checkpoint.interval", scene.checkpoint.interval),
    ];
    named.extend(
        optional
            .into_iter()
            .filter_map(|(k, v)| v.map(|v| (k.to_string(), v))),
    );
    for (i, p) in d.probes.iter().enumerate() {
        if let Some(v) = p.interval {
            named.push((format!("diagnostics.probes[{i}].interval"), v));
        }
    }
    let least = 0.1 * dt_max;
    match named.into_iter().find(|(_, v)| *v < least) {
        Some((key, v)) => Err(format!(
            "{key} = {v:e}: shorter than a tenth of a time step (steps here are at most \
             {dt_max:.3e} s, and each is sampled at most once); make it at least {least:.3e} s"
        )),
        None => Ok(()),
    }
}

/// Refuses a wave-maker with no fluid within two kernel supports (4h) plus its largest
/// displacement (sampled over the run) of its particles' bounding box: a paddle off the water
/// (or off the DEM) would move through empty space and make no wave. (A gap of a few spacings
/// between a paddle and its water is a scene's own business.)
pub(super) fn check_paddle_wet(g: &Generated, h: f64, end_time: f64) -> Result<(), String> {
    let Some(w) = &g.wavemaker else {
        return Ok(());
    };
    let stroke = (0..=2000)
        .map(|k| {
            w.motion
                .displacement(end_time * f64::from(k) / 2000.0)
                .abs()
        })
        .fold(0.0, f64::max);
    let p = &g.particles;
    let paddle: Vec<usize> = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Piston)
        .collect();
    if paddle.is_empty() {
        return Ok(());
    }
    let (mut lo, mut hi) = (p.pos[paddle[0]], p.pos[paddle[0]]);
    for &i in &paddle {
        lo = lo.inf(&p.pos[i]);
        hi = hi.sup(&p.pos[i]);
    }
    let reach = 4.0 * h + stroke;
    let near = (0..p.len()).any(|i| {
        p.kind[i] == Kind::Fluid
            && (0..3).all(|c| p.pos[i][c] >= lo[c] - reach && p.pos[i][c] <= hi[c] + reach)
    });
    if near {
        Ok(())
    } else {
        Err(format!(
            "wavemaker: the paddle ({} particles, from ({:.4}, {:.4}, {:.4}) to ({:.4}, {:.4}, \
             {:.4}) m in the local frame) has no water within 4h plus its stroke = {reach:.4} m: \
             it would make no wave; move wavemaker.start and wavemaker.end into the water",
            paddle.len(),
            lo.x,
            lo.y,
            lo.z,
            hi.x,
            hi.y,
            hi.z
        ))
    }
}
