//! The sweep's summary table, gathered from each scenario's `out/summary.json` (and
//! `status.json` where the sweep ran it): `DIR/summary.csv` and `DIR/summary.md`.

use super::scenario::Scenario;
use super::status::{RunSummary, Status};
use anyhow::Result;
use std::fmt::Write as _;
use std::path::Path;

/// The CSV's header. Empty cells: not known (no run, or no inundation maps).
pub const HEADER: &str = "scenario,status,exit_code,exit_reason,sim_time_s,max_runup_m,\
runup_x_m,runup_y_m,first_arrival_s,inundated_area_m2,wet_cells,particles_lost,fluid_initial,\
wall_s,runs,resumes,reference_error,settings";

/// One scenario's row.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Row {
    /// Scenario (folder) name.
    pub scenario: String,
    /// "done" (finished, with this scene), "failed", "interrupted", "running" (a sweep was
    /// stopped while it ran), "stale" (a summary of another scene) or "pending" (never run).
    pub status: String,
    /// Exit code of its last `runup` process (sweep-run scenarios).
    pub exit_code: Option<i32>,
    /// `summary.json`'s exit reason.
    pub exit_reason: Option<String>,
    /// Simulated time reached \[s\].
    pub sim_time: Option<f64>,
    /// Max runup above still water \[m\].
    pub max_runup: Option<f64>,
    /// Where (local x, y) \[m\].
    pub runup_at: Option<[f64; 2]>,
    /// First arrival on land \[s\].
    pub first_arrival: Option<f64>,
    /// Inundated (wet land) area \[m²\].
    pub area: Option<f64>,
    /// Wet land cells.
    pub wet_cells: Option<usize>,
    /// Particles lost.
    pub lost: Option<u64>,
    /// Fluid particles at the start.
    pub fluid: Option<u64>,
    /// Wall time \[s\]: of all its child processes when the sweep ran it, else the run's own
    /// stepping wall time from `summary.json` (e.g. a Slurm task).
    pub wall: Option<f64>,
    /// Processes started for it by the sweep, and how many of them resumed.
    pub runs: (u32, u32),
    /// RMS relative difference from the scene's reference values (`[diagnostics] reference`).
    pub reference_error: Option<f64>,
    /// The scenario's settings.
    pub settings: String,
}

/// Gathers one scenario's row from its folder.
pub fn row(s: &Scenario) -> Row {
    let status = Status::read(s.dir());
    let summary = RunSummary::read(&s.out());
    let hash = format!("{:016x}", s.hash);
    let mut r = Row {
        scenario: s.name.clone(),
        settings: s.settings_text(),
        ..Row::default()
    };
    if let Some(st) = &status {
        r.exit_code = st.exit_code;
        r.wall = Some(st.wall_s);
        r.runs = (st.runs, st.resumes);
    }
    r.status = match (&summary, &status) {
        (Some(x), _) if x.scene_hash != hash => "stale".into(),
        (Some(x), Some(st)) if x.exit_reason == "completed" && st.state != "done" => {
            st.state.clone()
        }
        (Some(x), _) if x.exit_reason == "completed" => "done".into(),
        (_, Some(st)) => st.state.clone(),
        (Some(x), None) => x.exit_reason.clone(),
        (None, None) => "pending".into(),
    };
    if let Some(x) = summary.filter(|x| x.scene_hash == hash) {
        r.exit_reason = Some(x.exit_reason.clone());
        r.sim_time = Some(x.sim_time);
        r.lost = Some(x.particles_lost);
        r.fluid = Some(x.particles.fluid);
        r.reference_error = x.reference_rms_relative;
        if status.is_none() {
            r.wall = Some(x.wall_s);
        }
        if let Some(i) = x.inundation {
            r.max_runup = i.max_runup_m;
            r.runup_at = i.runup_at;
            r.first_arrival = i.first_arrival_s;
            r.area = Some(i.wet_area_m2);
            r.wet_cells = Some(i.wet_cells);
        }
    }
    r
}

fn opt<T: std::fmt::Display>(v: &Option<T>) -> String {
    v.as_ref().map_or(String::new(), |x| x.to_string())
}

/// A CSV field, quoted when it holds a comma, quote or newline.
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The rows as CSV (floats printed so that they parse back bit for bit).
pub fn csv(rows: &[Row]) -> String {
    let mut out = format!("{HEADER}\n");
    for r in rows {
        let cells = [
            field(&r.scenario),
            field(&r.status),
            opt(&r.exit_code),
            // "error: MESSAGE" may hold commas.
            field(&opt(&r.exit_reason)),
            opt(&r.sim_time),
            opt(&r.max_runup),
            opt(&r.runup_at.map(|a| a[0])),
            opt(&r.runup_at.map(|a| a[1])),
            opt(&r.first_arrival),
            opt(&r.area),
            opt(&r.wet_cells),
            opt(&r.lost),
            opt(&r.fluid),
            opt(&r.wall),
            r.runs.0.to_string(),
            r.runs.1.to_string(),
            opt(&r.reference_error),
            field(&r.settings),
        ];
        let _ = writeln!(out, "{}", cells.join(","));
    }
    out
}

/// `x` to 4 significant digits (plain notation).
fn sig4(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let d = (3 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.d$}")
}

/// The rows as a Markdown table, rounded for reading.
pub fn markdown(rows: &[Row], title: &str) -> String {
    let f = |v: Option<f64>, d: usize| v.map_or("—".to_string(), |x| format!("{x:.d$}"));
    let mut out = format!(
        "# Sweep {title}\n\n| scenario | status | exit | t [s] | max runup [m] | at (x, y) [m] | \
         first arrival [s] | inundated area [m²] | lost | wall [s] | vs reference | settings |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n"
    );
    for r in rows {
        let lost = match (r.lost, r.fluid) {
            (Some(l), Some(n)) => format!("{l} of {n}"),
            _ => "—".into(),
        };
        let at = r
            .runup_at
            .map_or("—".into(), |a| format!("({:.1}, {:.1})", a[0], a[1]));
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {at} | {} | {} | {lost} | {} | {} | {} |",
            r.scenario,
            r.status.replace('|', "\\|"),
            r.exit_code.map_or("—".into(), |c| c.to_string()),
            f(r.sim_time, 2),
            f(r.max_runup, 2),
            f(r.first_arrival, 2),
            r.area.map_or("—".into(), sig4),
            f(r.wall, 1),
            r.reference_error
                .map_or("—".into(), |e| format!("{:.0}%", 100.0 * e)),
            r.settings.replace('|', "\\|"),
        );
    }
    out
}

/// Gathers every scenario's row and writes `dir/summary.csv` and `dir/summary.md` (titled
/// with the sweep's name); returns their paths.
pub fn write(scenarios: &[Scenario], dir: &Path, title: &str) -> Result<Vec<String>> {
    let rows: Vec<Row> = scenarios.iter().map(row).collect();
    let mut paths = Vec::new();
    for (name, text) in [
        ("summary.csv", csv(&rows)),
        ("summary.md", markdown(&rows, title)),
    ] {
        let p = dir.join(name);
        runup_writers::write_atomic(&p, text.as_bytes())?;
        paths.push(p.display().to_string());
    }
    Ok(paths)
}
