//! `runup info`, `runup export` and the log size estimate of `runup check`: the binary's
//! side of reading and sizing MCAP logs (the formats themselves live in `runup-writers`).
//! Given a run's folder or its `run.mcap`, both read `run.mcap` and its resumed parts
//! `run-from-STEP.mcap` as one log ([`runup_writers::read_run_log`]).

use anyhow::{Context, Result};
use runup_scene::Prepared;
use runup_state::Kind;
use runup_writers::{LogInfo, PartInfo, RunLogInfo};
use std::path::{Path, PathBuf};

/// Compressed / uncompressed size of the default scene's MCAP log, measured on its 100 s run
/// (10.48 MB of chunks from 22.44 MB; docs/outputs.md, "Output cost").
pub const ZSTD_RATIO: f64 = 0.47;

/// Frames a full run writes.
pub fn frame_count(p: &Prepared) -> u64 {
    let (end, dt) = (p.scene.run.end_time, p.scene.run.frame_interval());
    if dt <= 0.0 {
        0
    } else {
        (end / dt + 1e-9).floor() as u64 + 1
    }
}

/// Uncompressed and estimated compressed bytes of a full run's MCAP log.
pub fn log_size_estimate(p: &Prepared) -> (u64, u64) {
    let g = &p.generated.particles;
    let o = crate::pipeline::mcap_options(p);
    let stride = u64::from(o.layout.stride());
    let frames = frame_count(p);
    let moving = (g.len() - g.count(Kind::Boundary)) as u64;
    // Point data plus ~150 B of message, index and header per frame.
    let mut raw = frames * (moving * stride + 150);
    if frames > 0 {
        raw += g.count(Kind::Boundary) as u64 * stride;
        if let Some(m) = &o.terrain {
            // A Point3 and a Color per vertex (29 + 38 B encoded), 4 B per index.
            raw += m.points.len() as u64 * 67 + m.indices.len() as u64 * 4;
        }
        if o.piston.is_some() {
            raw += frames * 250;
        }
    }
    let rows = (p.scene.run.end_time / p.scene.run.diagnostics_interval()).floor() as u64 + 1;
    // A diagnostics message is ~470 B of JSON.
    raw += rows * 470;
    (raw, (raw as f64 * ZSTD_RATIO) as u64)
}

/// The files `runup info`/`export` read for `path`: the run's parts, or `path` alone.
fn parts(path: &Path, alone: bool) -> Result<Vec<PathBuf>> {
    if alone {
        return Ok(vec![path.to_path_buf()]);
    }
    Ok(runup_writers::run_log_parts(path)?)
}

/// Seconds of a log time in ns.
fn secs(ns: u64) -> f64 {
    ns as f64 * 1e-9
}

/// How a log file ends, first thing said of it: damage before completeness.
fn status(i: &LogInfo) -> String {
    let end = if i.complete {
        "summary and footer present"
    } else {
        "INCOMPLETE: no summary/footer (cut short?)"
    };
    if i.damage.is_empty() {
        return if i.complete {
            "complete: summary and footer present".into()
        } else {
            end.into()
        };
    }
    format!(
        "DAMAGED: {} record{} could not be read and {} skipped, {} messages recovered, {} lost; {end}",
        i.damage.len(),
        if i.damage.len() == 1 { "" } else { "s" },
        if i.damage.len() == 1 { "was" } else { "were" },
        i.messages(),
        i.messages_lost(),
    )
}

/// The lines under a file's status: each damaged record, and where a cut log ends.
fn troubles(i: &LogInfo, indent: &str) {
    for d in &i.damage {
        println!("{indent}damaged: {d}");
    }
    if let Some(why) = &i.stopped {
        println!(
            "{indent}read up to the last complete chunk; then: {why} ({} messages recovered)",
            i.messages()
        );
    }
}

/// `runup info LOG|DIR`: one file, or a run's files read as one log (unless `alone`).
pub fn info(file: &Path, alone: bool) -> Result<()> {
    let parts = parts(file, alone)?;
    let run = runup_writers::read_run_log(&parts, |_| Ok(()))?;
    let one = run.parts.len() == 1;
    if one {
        let p = &run.parts[0];
        println!(
            "log: {} ({} bytes, {})",
            p.path.display(),
            p.info.file_bytes,
            status(&p.info)
        );
        troubles(&p.info, "  ");
    } else {
        println!(
            "run: {}, {} log files read as one log (each resumed part from its checkpoint on):",
            file.display(),
            run.parts.len()
        );
        for p in &run.parts {
            part_line(p);
            troubles(&p.info, "    ");
        }
    }
    if let Some(v) = run.parts[0].info.metadata.get("code_version") {
        println!(
            "written by: runup {v}, log format {}",
            run.parts[0]
                .info
                .metadata
                .get("log_format")
                .map_or("?", String::as_str)
        );
    }
    table(&run);
    if run.parts.iter().any(|p| !p.info.whole()) {
        println!("`runup export` recovers the frames read here");
    }
    Ok(())
}

/// One part of a run's log in `runup info`: its status and what was taken from it.
fn part_line(p: &PartInfo) {
    let name = p
        .path
        .file_name()
        .map_or(p.path.display().to_string(), |n| {
            n.to_string_lossy().into_owned()
        });
    let window = match p.window {
        (None, None) => String::new(),
        (Some(a), None) => format!(" after t = {:.3} s", secs(a)),
        (None, Some(b)) => format!(" up to t = {:.3} s", secs(b)),
        (Some(a), Some(b)) => format!(" after t = {:.3} s up to {:.3} s", secs(a), secs(b)),
    };
    println!(
        "  {name} ({} bytes, {}): {} messages, {:.3} s to {:.3} s; {} taken{window}",
        p.info.file_bytes,
        status(&p.info),
        p.info.messages(),
        secs(p.info.time_range.0),
        secs(p.info.time_range.1),
        p.taken,
    );
}

/// The time range, counts and the topic table of the messages taken.
fn table(run: &RunLogInfo) {
    let chunks: u64 = run.parts.iter().map(|p| p.info.chunks).sum();
    let (c, u) = run.parts.iter().fold((0, 0), |(c, u), p| {
        (c + p.info.chunk_bytes.0, u + p.info.chunk_bytes.1)
    });
    let mut compression: Vec<&str> = Vec::new();
    for p in &run.parts {
        for z in p.info.compression.split(',').filter(|z| !z.is_empty()) {
            if !compression.contains(&z) {
                compression.push(z);
            }
        }
    }
    println!(
        "time: {:.3} s to {:.3} s (simulated); {} messages in {} chunks ({}, {} B compressed, \
         {} B uncompressed)",
        secs(run.time_range.0),
        secs(run.time_range.1),
        run.messages(),
        chunks,
        if compression.is_empty() {
            "none".to_string()
        } else {
            compression.join(",")
        },
        c,
        u
    );
    println!(
        "{:<14} {:<22} {:>9} {:>14} {:>10} {:>10}",
        "topic", "schema", "messages", "bytes", "first [s]", "last [s]"
    );
    for t in &run.topics {
        println!(
            "{:<14} {:<22} {:>9} {:>14} {:>10.3} {:>10.3}",
            t.topic,
            t.schema,
            t.messages,
            t.bytes,
            secs(t.time_range.0),
            secs(t.time_range.1)
        );
    }
}

/// `runup export LOG|DIR --vtu DIR --csv DIR`: the frames of one file, or of a run's files
/// read as one log (unless `alone`).
pub fn export(file: &Path, vtu: Option<PathBuf>, csv: Option<PathBuf>, alone: bool) -> Result<()> {
    if vtu.is_none() && csv.is_none() {
        anyhow::bail!(
            "runup export {}: give --vtu DIR and/or --csv DIR",
            file.display()
        );
    }
    let parts = parts(file, alone)?;
    for d in vtu.iter().chain(csv.iter()) {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
    }
    let mut pvd = vtu
        .as_ref()
        .map(|d| runup_writers::PvdIndex::new(d.join("particles.pvd")));
    let write = |frame: &runup_writers::PointFrame, stem: &str| -> Result<()> {
        if let Some(d) = &vtu {
            runup_writers::write_vtu(frame, &d.join(format!("{stem}.vtu")))?;
        }
        if let Some(d) = &csv {
            runup_writers::write_csv(frame, &d.join(format!("{stem}.csv")))?;
        }
        Ok(())
    };
    let (mut boundary, mut frames) = (0usize, 0usize);
    let mut failed: Option<anyhow::Error> = None;
    let mut export_one = |m: &runup_writers::LogMessage| -> Result<()> {
        let particles = m.topic == runup_writers::TOPIC_PARTICLES;
        if !particles && m.topic != runup_writers::TOPIC_BOUNDARY {
            return Ok(());
        }
        let f = m.point_frame().map_err(anyhow::Error::msg)?;
        if !particles {
            boundary += 1;
            return write(&f, "boundary");
        }
        let name = runup_writers::vtu_name(frames);
        write(&f, name.trim_end_matches(".vtu"))?;
        if let Some(p) = pvd.as_mut() {
            p.add(f.time, &name)?;
        }
        frames += 1;
        Ok(())
    };
    let read = runup_writers::read_run_log(&parts, |m| {
        export_one(m).map_err(|e| {
            let what = format!("{e:#}");
            failed = Some(e);
            runup_writers::ReadError {
                path: file.to_path_buf(),
                what,
            }
        })
    });
    if let Some(e) = failed {
        return Err(e);
    }
    let run = read?;
    println!(
        "exported {frames} frames{} from {}{}{}",
        if boundary > 0 {
            " and the boundary"
        } else {
            ""
        },
        file.display(),
        if run.parts.len() > 1 {
            format!(" ({} log files read as one)", run.parts.len())
        } else {
            String::new()
        },
        [
            vtu.as_ref()
                .map(|d| format!(" to {} (VTU, particles.pvd)", d.display())),
            csv.as_ref().map(|d| format!(" to {} (CSV)", d.display()))
        ]
        .into_iter()
        .flatten()
        .collect::<String>()
    );
    for p in &run.parts {
        if !p.info.whole() {
            let why = p.info.stopped.clone().unwrap_or_else(|| {
                let d: Vec<String> = p.info.damage.iter().map(|d| d.to_string()).collect();
                d.join("; ")
            });
            let how = if p.info.damage.is_empty() {
                "cut short"
            } else {
                "damaged"
            };
            eprintln!(
                "warning: {} is {how} ({why}); exported every readable chunk",
                p.path.display()
            );
        }
    }
    Ok(())
}
