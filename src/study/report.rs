//! A study's outputs: `study.csv` (read back to resume), `study.md`, `error_vs_wall.png`
//! and `error_vs_dp.png`.

use super::spec::{Row, RunSpec, Study, SPACING_KEY};
use anyhow::{bail, Context, Result};
use runup_diagnostics::metrics;
use runup_writers::plot::{self, Layer, Mark};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

mod convergence;
mod format;

pub use convergence::{convergence, Fit};
pub use format::fmt_metric;

/// Size of the study's PNG figures \[px\].
pub const FIGURE_SIZE: (u32, u32) = (900, 600);

/// The fixed columns of `study.csv` after `id`, `sweep` and the knobs; the case's metrics
/// follow.
const FIXED: [&str; 10] = [
    "dp",
    "dimensions",
    "fluid",
    "particles",
    "steps",
    "sim_time",
    "wall_s",
    "cpu_s",
    "lost",
    "cpu_per_particle_step_us",
];

/// A CSV field, quoted when it holds a comma or a quote.
fn field(s: &str) -> String {
    if s.contains(',') || s.contains('"') {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Splits one CSV line (fields quoted as [`field`] writes them).
fn split(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

fn header(study: &Study) -> Vec<String> {
    let mut h = vec!["id".to_string(), "sweep".to_string()];
    h.extend(study.knobs.iter().cloned());
    h.extend(FIXED.iter().map(|s| s.to_string()));
    h.extend(study.reference.metric_names().iter().map(|s| s.to_string()));
    h
}

/// Writes `study.csv` (to a temporary file, then renamed, so a stopped study never leaves a
/// half-written table).
pub fn write_csv(path: &Path, study: &Study, rows: &[Row]) -> Result<()> {
    let mut s = header(study)
        .iter()
        .map(|h| field(h))
        .collect::<Vec<_>>()
        .join(",");
    s.push('\n');
    for r in rows {
        let mut f: Vec<String> = vec![r.spec.id.clone(), r.spec.sweep.clone()];
        f.extend(study.knobs.iter().map(|k| {
            r.spec
                .knobs
                .get(k)
                .map_or(String::new(), |v| v.trim_matches('"').to_string())
        }));
        f.extend([
            format!("{}", r.dp),
            format!("{}", r.dimensions),
            format!("{}", r.fluid),
            format!("{}", r.particles),
            format!("{}", r.steps),
            format!("{}", r.sim_time),
            format!("{}", r.wall_s),
            format!("{}", r.cpu_s),
            format!("{}", r.lost),
            format!("{}", cpu_per_particle_step(r) * 1e6),
        ]);
        f.extend(r.metrics.iter().map(|m| format!("{m}")));
        s.push_str(&f.iter().map(|x| field(x)).collect::<Vec<_>>().join(","));
        s.push('\n');
    }
    let tmp = path.with_extension("csv.tmp");
    std::fs::write(&tmp, s).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// Writes a run's series to `runs/ID.csv` (instant, value).
pub fn write_series(out: &Path, row: &Row) -> Result<()> {
    if row.series.is_empty() {
        return Ok(());
    }
    let dir = out.join("runs");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut s = String::from("instant,value\n");
    for (t, v) in &row.series {
        let _ = writeln!(s, "{t},{v}");
    }
    let path = dir.join(format!("{}.csv", row.spec.id));
    std::fs::write(&path, s).with_context(|| format!("cannot write {}", path.display()))
}

/// A run's series from `runs/ID.csv` (empty if missing or unreadable: the self-convergence
/// then leaves that run out).
fn read_series(out: &Path, id: &str) -> Vec<(f64, f64)> {
    let Ok(text) = std::fs::read_to_string(out.join("runs").join(format!("{id}.csv"))) else {
        return Vec::new();
    };
    text.lines()
        .skip(1)
        .filter_map(|l| {
            let (a, b) = l.split_once(',')?;
            Some((a.parse().ok()?, b.parse().ok()?))
        })
        .collect()
}

/// CPU seconds per fluid particle-step.
fn cpu_per_particle_step(r: &Row) -> f64 {
    r.cpu_s / (r.fluid as f64 * r.steps.max(1) as f64)
}

/// Reads the rows of an earlier `study.csv` whose id is one of this study's runs (by the
/// column names, so added or removed knobs do not matter). A missing file is no rows; a row
/// that does not parse is an error naming its line.
pub fn read_csv(path: &Path, study: &Study) -> Result<HashMap<String, Row>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(HashMap::new()),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    let mut lines = text.lines();
    let Some(head) = lines.next() else {
        return Ok(HashMap::new());
    };
    let cols = split(head);
    let col = |name: &str| cols.iter().position(|c| c == name);
    let specs: HashMap<&str, &RunSpec> = study.runs.iter().map(|r| (r.id.as_str(), r)).collect();
    let names = study.reference.metric_names();
    let mut out = HashMap::new();
    for (n, line) in lines.enumerate() {
        let f = split(line);
        let lineno = n + 2;
        let get = |name: &str| -> Result<&str> {
            match col(name).and_then(|c| f.get(c)) {
                Some(v) => Ok(v.as_str()),
                None => bail!(
                    "{}:{lineno}: no column `{name}`; delete the file to start the study afresh",
                    path.display()
                ),
            }
        };
        let Some(spec) = specs.get(get("id")?) else {
            continue;
        };
        let num = |name: &str| -> Result<f64> {
            let v = get(name)?;
            v.parse::<f64>().with_context(|| {
                format!(
                    "{}:{lineno}: column `{name}` = {v:?} is not a number; delete the row to \
                     redo the run",
                    path.display()
                )
            })
        };
        // A row from a study with other metrics (another case) is not this run's.
        let Ok(metrics) = names.iter().map(|m| num(m)).collect::<Result<Vec<f64>>>() else {
            continue;
        };
        out.insert(
            spec.id.clone(),
            Row {
                spec: (*spec).clone(),
                dp: num("dp")?,
                dimensions: num("dimensions")? as u8,
                fluid: num("fluid")? as usize,
                particles: num("particles")? as usize,
                steps: num("steps")? as u64,
                sim_time: num("sim_time")?,
                wall_s: num("wall_s")?,
                cpu_s: num("cpu_s")?,
                lost: num("lost")? as u64,
                metrics,
                series: read_series(path.parent().unwrap_or(Path::new(".")), &spec.id),
            },
        );
    }
    Ok(out)
}

/// The UTC date (YYYY-MM-DD) of the system clock.
pub fn utc_date() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    // Civil from days (Howard Hinnant's algorithm).
    let z = secs.div_euclid(86_400) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Writes `study.md`, `error_vs_wall.png` and `error_vs_dp.png`; returns the fits.
pub fn write_report(out: &Path, study: &Study, rows: &[Row]) -> Result<Vec<Fit>> {
    let names = study.reference.metric_names();
    let primary = names[0];
    let cost_err: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.wall_s, r.metrics[0].abs()))
        .collect();
    let front = metrics::pareto_front(&cost_err);
    let fits = convergence(study, rows);
    let machine = crate::bench::machine();
    let mut md = String::new();
    let _ = writeln!(md, "# Study: {}\n", study.name);
    let _ = writeln!(
        md,
        "`runup study {}` — {} on {} ({} cores available), {} solver thread(s) per run, runup {} \
         ({}). Wall times are of one run after another on this machine; on a shared machine \
         they vary with its load (CPU time less so).\n",
        study.path.display(),
        utc_date(),
        machine.cpu_model,
        machine.cores,
        study.threads,
        env!("CARGO_PKG_VERSION"),
        env!("RUNUP_GIT_REVISION"),
    );
    let _ = writeln!(md, "Metrics: {}.\n", study.reference.about());
    let mut head = vec!["sweep".to_string()];
    head.extend(study.knobs.iter().cloned());
    head.extend(
        [
            "dims",
            "fluid",
            "steps",
            "wall [s]",
            "CPU [s]",
            "CPU µs / particle-step",
            "lost",
        ]
        .map(String::from),
    );
    head.extend(names.iter().map(|s| s.to_string()));
    head.push("Pareto".into());
    let _ = writeln!(md, "| {} |", head.join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(head.len()));
    for (i, r) in rows.iter().enumerate() {
        let mut c = vec![r.spec.sweep.clone()];
        c.extend(study.knobs.iter().map(|k| {
            r.spec
                .knobs
                .get(k)
                .map_or(String::new(), |v| v.trim_matches('"').to_string())
        }));
        c.extend([
            r.dimensions.to_string(),
            r.fluid.to_string(),
            r.steps.to_string(),
            format!("{:.2}", r.wall_s),
            format!("{:.2}", r.cpu_s),
            format!("{:.2}", cpu_per_particle_step(r) * 1e6),
            r.lost.to_string(),
        ]);
        c.extend(r.metrics.iter().map(|&m| fmt_metric(m)));
        c.push(if front.contains(&i) {
            "★".into()
        } else {
            String::new()
        });
        let _ = writeln!(md, "| {} |", c.join(" | "));
    }
    let _ = writeln!(
        md,
        "\n★: on the Pareto front of wall time against {primary} (no other run is both faster \
         and more accurate).\n"
    );
    if !fits.is_empty() {
        let _ = writeln!(
            md,
            "## Convergence with the spacing\n\nRuns that differ only in `{SPACING_KEY}`; \
             err ≈ C·dpᵖ and wall ≈ C·dp^(−q) (and the same for CPU time) fitted by least \
             squares in log–log (3 or more spacings). Per halving of dp: time ×2^q, error \
             ×2^(−p).\n"
        );
        let _ = writeln!(
            md,
            "| group | metric | dp: error (wall s) | order p | r² | cost q (wall) | ×wall per halving | ×CPU per halving | ×error per halving |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
        for f in &fits {
            let pts = f
                .points
                .iter()
                .zip(&f.wall)
                .map(|((d, e), (_, w))| format!("{}: {} ({w:.1})", fmt_metric(*d), fmt_metric(*e)))
                .collect::<Vec<_>>()
                .join("; ");
            let (p, r2, halve_e) = match f.order {
                Some(o) => (
                    format!("{:.2}", o.order),
                    format!("{:.2}", o.r2),
                    format!("{:.2}", 2f64.powf(-o.order)),
                ),
                None => ("–".into(), "–".into(), "–".into()),
            };
            let (q, halve_t) = match f.cost {
                Some(c) => (
                    format!("{:.2}", -c.order),
                    format!("{:.1}", 2f64.powf(-c.order)),
                ),
                None => ("–".into(), "–".into()),
            };
            let halve_c = f
                .cpu_cost
                .map_or("–".into(), |c| format!("{:.1}", 2f64.powf(-c.order)));
            let _ = writeln!(
                md,
                "| {} | {} | {pts} | {p} | {r2} | {q} | {halve_t} | {halve_c} | {halve_e} |",
                f.label, f.metric
            );
        }
    }
    let _ = writeln!(
        md,
        "\n![error vs wall time](error_vs_wall.png)\n\n![error vs dp](error_vs_dp.png)"
    );
    let md_path = out.join("study.md");
    std::fs::write(&md_path, md).with_context(|| format!("cannot write {}", md_path.display()))?;

    // Error against wall time: one colour per sweep, the Pareto front ringed and joined.
    let mut sweeps: Vec<&str> = Vec::new();
    for r in rows {
        if !sweeps.contains(&r.spec.sweep.as_str()) {
            sweeps.push(&r.spec.sweep);
        }
    }
    let mut layers: Vec<Layer> = sweeps
        .iter()
        .enumerate()
        .map(|(k, s)| Layer {
            label: format!("sweep: {s}"),
            points: rows
                .iter()
                .filter(|r| r.spec.sweep == *s)
                .map(|r| (r.wall_s, r.metrics[0].abs()))
                .collect(),
            mark: Mark::Dots,
            colour: k,
        })
        .collect();
    let front_pts: Vec<(f64, f64)> = front.iter().map(|&i| cost_err[i]).collect();
    layers.push(Layer {
        label: "Pareto front".into(),
        points: front_pts.clone(),
        mark: Mark::Rings,
        colour: sweeps.len(),
    });
    layers.push(Layer {
        label: String::new(),
        points: front_pts,
        mark: Mark::ThinLine,
        colour: sweeps.len(),
    });
    plot::log_log_chart(
        &out.join("error_vs_wall.png"),
        FIGURE_SIZE,
        &format!("{}: {primary} vs wall time", short(&study.name)),
        "wall time per run [s]",
        primary,
        &layers,
    )?;

    // Error against dp with the fitted order, per group.
    let mut layers = Vec::new();
    // The groups with a fit (3 or more spacings); all groups if none has one.
    let candidates: Vec<&Fit> = fits
        .iter()
        .filter(|f| f.metric == primary || f.metric.starts_with(&format!("{primary} series")))
        .collect();
    let any_fit = candidates.iter().any(|f| f.order.is_some());
    let plotted = candidates
        .into_iter()
        .filter(|f| !any_fit || f.order.is_some());
    for (k, f) in plotted.enumerate() {
        let what = if f.metric == primary {
            f.label.clone()
        } else {
            format!("{}, vs finest run", f.label)
        };
        let label = match f.order {
            Some(o) => format!("{what}: p = {:.2}", o.order),
            None => format!("{what} (2 spacings)"),
        };
        layers.push(Layer {
            label,
            points: f.points.clone(),
            mark: Mark::Dots,
            colour: k,
        });
        let line = match f.order {
            Some(o) => f
                .points
                .iter()
                .map(|&(d, _)| (d, o.constant * d.powf(o.order)))
                .collect(),
            None => f.points.clone(),
        };
        layers.push(Layer {
            label: String::new(),
            points: line,
            mark: Mark::ThinLine,
            colour: k,
        });
    }
    plot::log_log_chart(
        &out.join("error_vs_dp.png"),
        FIGURE_SIZE,
        &format!("{}: {primary} vs dp (fit err = C dp^p)", short(&study.name)),
        "particle spacing dp [m]",
        &format!("{primary} (relative)"),
        &layers,
    )?;
    Ok(fits)
}

/// The study's name up to its first colon (for figure titles).
fn short(name: &str) -> &str {
    name.split(':').next().unwrap_or(name).trim()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_round_trip() {
        let fields = ["a", "[1.0, 2.0]", "say \"hi\"", ""];
        let line = fields
            .iter()
            .map(|f| field(f))
            .collect::<Vec<_>>()
            .join(",");
        assert_eq!(split(&line), fields);
    }

    #[test]
    fn metric_format() {
        assert_eq!(fmt_metric(0.12345), "0.123");
        assert_eq!(fmt_metric(0.0123), "0.0123");
        assert_eq!(fmt_metric(1.5), "1.50");
        assert_eq!(fmt_metric(f64::NAN), "n/a");
        assert_eq!(fmt_metric(1.0e-5), "1.00e-5");
    }
}
