//! The output sinks of a run (diagnostics CSV, MCAP log, `--frames` stream, VTU, gauge, probe
//! and load CSVs, inundation files, extras), the MCAP log's options, and the detachable stream.

use super::options::RunOptions;
use anyhow::Result;
use runup_diagnostics::{ProbeQuantity, Stage};
use runup_scene::Prepared;
use runup_state::{Checkpoint, DiagnosticsRecord, Snapshot};
use runup_writers::{
    DiagnosticsCsv, GaugesCsv, InundationFiles, LoadsCsv, LoadsReference, McapLog, McapOptions,
    OutputSink, PistonBox, ProbeCsv, TerrainMesh, VtuSeries, WriteError,
};
use std::path::{Path, PathBuf};

/// Opens the run's sinks in `out` (continuing the CSVs of `resume`), the `--frames` stream and
/// extra sinks taken from `opts` last; returns them with the MCAP log's path.
pub(super) fn open(
    prepared: &Prepared,
    out: &Path,
    resume: &Option<Checkpoint>,
    stage: &Stage,
    has_gauges: bool,
    opts: &mut RunOptions,
) -> Result<(Vec<Box<dyn OutputSink>>, PathBuf)> {
    let scene = &prepared.scene;
    let (csv, mcap_name, vtu_name) = match resume {
        Some(c) => (
            DiagnosticsCsv::resume(out.join("diagnostics.csv"), c.time)?,
            format!("run-from-{:012}.mcap", c.step),
            format!("vtu-from-{:012}", c.step),
        ),
        None => (
            DiagnosticsCsv::create(out.join("diagnostics.csv"))?,
            "run.mcap".to_string(),
            "vtu".to_string(),
        ),
    };
    let mut mcap_opts = mcap_options(prepared);
    mcap_opts.resumed_from = resume.as_ref().map(|c| (c.step, c.time));
    let mcap_path = out.join(mcap_name);
    let mut sinks: Vec<Box<dyn OutputSink>> = vec![
        Box::new(csv),
        Box::new(McapLog::create(&mcap_path, &mcap_opts)?),
    ];
    if let Some((w, name)) = opts.frames_stream.take() {
        let log = McapLog::stream(w, &name, &mcap_opts)?;
        sinks.push(Box::new(Detachable {
            sink: Some(Box::new(log)),
            name,
        }));
    }
    if scene.output.vtu_every > 0 {
        sinks.push(Box::new(VtuSeries::create(
            out.join(vtu_name),
            mcap_opts.layout.clone(),
            scene.output.vtu_every,
        )?));
    }
    if has_gauges {
        let path = out.join("gauges.csv");
        sinks.push(Box::new(match resume {
            Some(c) => GaugesCsv::resume(path, c.time)?,
            None => GaugesCsv::create(path)?,
        }));
    }
    for p in stage.probes().probes() {
        let points: Vec<[f64; 3]> = p.points.iter().map(|x| [x.x, x.y, x.z]).collect();
        let points = (p.quantity == ProbeQuantity::Surface).then_some(&points[..]);
        sinks.push(Box::new(match resume {
            Some(c) => ProbeCsv::resume(out, &p.name, p.columns(), points, c.time)?,
            None => ProbeCsv::create(out, &p.name, p.columns(), points)?,
        }));
    }
    for s in stage.loads().solids() {
        let r = LoadsReference {
            point: [s.reference.x, s.reference.y, s.reference.z],
            faces: s.faces.len(),
            area: s.area,
        };
        sinks.push(Box::new(match resume {
            Some(c) => LoadsCsv::resume(out, &s.name, &r, c.time)?,
            None => LoadsCsv::create(out, &s.name, &r)?,
        }));
    }
    let georef = prepared.dem.as_ref().map(|d| d.georef());
    sinks.push(Box::new(InundationFiles::new(out).with_georef(georef)));
    sinks.append(&mut opts.extra_sinks);
    Ok((sinks, mcap_path))
}

/// The MCAP log's options for a prepared scene: `[output]`'s fields and compression, the
/// terrain mesh from the DEM (coasts), the wave-maker's box from its particles.
pub fn mcap_options(prepared: &Prepared) -> McapOptions {
    let o = &prepared.scene.output;
    let g = &prepared.generated;
    let terrain = match (&prepared.dem, o.terrain_triangles) {
        (Some(dem), n) if n > 0 => {
            TerrainMesh::from_dem(dem, n, prepared.scene.particles.sea_level)
        }
        _ => None,
    };
    let piston = g
        .wavemaker
        .as_ref()
        .and_then(|w| PistonBox::from_particles(&g.particles, w.normal));
    McapOptions {
        scene_text: prepared.text.clone(),
        code_version: crate::VERSION.to_string(),
        chunk_size: Some(o.chunk_size),
        level: o.level,
        compression_threads: o.compression_threads,
        layout: o.layout(),
        terrain,
        piston,
        resumed_from: None,
    }
}

/// A sink that detaches itself when its reader goes away: a broken pipe ends it with a
/// warning instead of ending the run. Other errors pass through.
struct Detachable {
    sink: Option<Box<dyn OutputSink>>,
    name: String,
}

impl Detachable {
    fn guard(&mut self, r: Result<(), WriteError>) -> Result<(), WriteError> {
        match r {
            Err(e) if broken_pipe(&e) => {
                tracing::warn!(
                    "{}: the reader went away; no more frames go there",
                    self.name
                );
                // Dropping the sink would try to write its summary into the closed pipe.
                std::mem::forget(self.sink.take());
                Ok(())
            }
            r => r,
        }
    }
}

/// Whether `e` was caused by a broken pipe.
fn broken_pipe(e: &WriteError) -> bool {
    let mut cause: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(c) = cause {
        if let Some(io) = c.downcast_ref::<std::io::Error>() {
            if io.kind() == std::io::ErrorKind::BrokenPipe {
                return true;
            }
        }
        cause = c.source();
    }
    false
}

impl OutputSink for Detachable {
    fn frame(&mut self, snap: &Snapshot) -> Result<(), WriteError> {
        let r = self.sink.as_mut().map_or(Ok(()), |s| s.frame(snap));
        self.guard(r)
    }
    fn record(&mut self, rec: &DiagnosticsRecord) -> Result<(), WriteError> {
        let r = self.sink.as_mut().map_or(Ok(()), |s| s.record(rec));
        self.guard(r)
    }
    fn finish(&mut self) -> Result<(), WriteError> {
        let r = self.sink.as_mut().map_or(Ok(()), |s| s.finish());
        self.guard(r)
    }
}
