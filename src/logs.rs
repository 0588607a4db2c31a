//! `runup info`, `runup export` and the log size estimate of `runup check`: the binary's
//! side of reading and sizing MCAP logs (the formats themselves live in `runup-writers`).

use anyhow::{Context, Result};
use runup_scene::Prepared;
use runup_state::Kind;
use std::path::PathBuf;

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

/// `runup info LOG`.
pub fn info(file: &std::path::Path) -> Result<()> {
    let bytes = std::fs::read(file).with_context(|| format!("cannot read {}", file.display()))?;
    let i = runup_writers::log_info(&bytes, file)?;
    let s = |ns: u64| ns as f64 * 1e-9;
    println!(
        "log: {} ({} bytes, {})",
        file.display(),
        i.file_bytes,
        if i.complete {
            "complete: summary and footer present"
        } else {
            "INCOMPLETE: no summary/footer (cut short?)"
        }
    );
    if let Some(v) = i.metadata.get("code_version") {
        println!(
            "written by: runup {v}, log format {}",
            i.metadata.get("log_format").map_or("?", String::as_str)
        );
    }
    println!(
        "time: {:.3} s to {:.3} s (simulated); {} messages in {} chunks ({}, {} B compressed, \
         {} B uncompressed)",
        s(i.time_range.0),
        s(i.time_range.1),
        i.messages(),
        i.chunks,
        if i.compression.is_empty() {
            "none"
        } else {
            &i.compression
        },
        i.chunk_bytes.0,
        i.chunk_bytes.1
    );
    println!(
        "{:<14} {:<22} {:>9} {:>14} {:>10} {:>10}",
        "topic", "schema", "messages", "bytes", "first [s]", "last [s]"
    );
    for t in &i.topics {
        println!(
            "{:<14} {:<22} {:>9} {:>14} {:>10.3} {:>10.3}",
            t.topic,
            t.schema,
            t.messages,
            t.bytes,
            s(t.time_range.0),
            s(t.time_range.1)
        );
    }
    if let Some(why) = &i.stopped {
        println!(
            "read up to the last complete chunk; then: {why}. `runup export` recovers the frames \
             read here"
        );
    }
    Ok(())
}

/// `runup export LOG --vtu DIR --csv DIR`.
pub fn export(file: &std::path::Path, vtu: Option<PathBuf>, csv: Option<PathBuf>) -> Result<()> {
    if vtu.is_none() && csv.is_none() {
        anyhow::bail!(
            "runup export {}: give --vtu DIR and/or --csv DIR",
            file.display()
        );
    }
    let bytes = std::fs::read(file).with_context(|| format!("cannot read {}", file.display()))?;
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
    let mut boundary = 0;
    let end = runup_writers::read_frames(&bytes, file, runup_writers::TOPIC_BOUNDARY, |f| {
        boundary += 1;
        write(&f, "boundary")
    })?;
    let mut frames = 0usize;
    let end = runup_writers::read_frames(&bytes, file, runup_writers::TOPIC_PARTICLES, |f| {
        let name = runup_writers::vtu_name(frames);
        let stem = name.trim_end_matches(".vtu");
        write(&f, stem)?;
        if let Some(p) = pvd.as_mut() {
            p.add(f.time, &name)?;
        }
        frames += 1;
        anyhow::Ok(())
    })?
    .or(end);
    println!(
        "exported {frames} frames{} from {}{}",
        if boundary > 0 {
            " and the boundary"
        } else {
            ""
        },
        file.display(),
        [
            vtu.as_ref()
                .map(|d| format!(" to {} (VTU, particles.pvd)", d.display())),
            csv.as_ref().map(|d| format!(" to {} (CSV)", d.display()))
        ]
        .into_iter()
        .flatten()
        .collect::<String>()
    );
    if let Some(why) = end {
        eprintln!(
            "warning: {} is cut short ({why}); exported every complete chunk",
            file.display()
        );
    }
    Ok(())
}
