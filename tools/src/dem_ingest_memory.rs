//! Peak memory of DEM ingest against the grid's own size: a benchmark, not a test.
//!
//! ```sh
//! cargo run --release -p runup-tools --bin dem-ingest-memory -- [N ...]   # default 1000 2000 4000
//! ```
//!
//! For each N it writes an N × N ESRI ASCII grid and an XYZ point file (as a projected DEM) to a
//! temporary folder, then loads each in a fresh child process through `runup_dem::load` (the
//! scene's path) and reads the child's peak resident set (`VmHWM` in `/proc/self/status`,
//! Linux). It prints the peak, the peak minus the process's resident set before loading, and
//! that increase as a multiple of the grid's own size (N² × 8 bytes of `f64`).

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context, Result};

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--child") {
        return child(Path::new(&args[1]));
    }
    let sizes: Vec<usize> = if args.is_empty() {
        vec![1000, 2000, 4000]
    } else {
        args.iter()
            .map(|a| {
                a.parse()
                    .with_context(|| format!("`{a}` is not a grid size"))
            })
            .collect::<Result<_>>()?
    };
    let dir = std::env::temp_dir().join(format!("runup-dem-memory-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    println!("format  N     file MiB  grid MiB  peak RSS MiB  peak - base MiB  (peak - base)/grid");
    for &n in &sizes {
        for format in ["asc", "xyz"] {
            let path = dir.join(format!("grid_{n}.{format}"));
            write_grid(&path, n, format)?;
            let file_mib = std::fs::metadata(&path)?.len() as f64 / 1048576.0;
            let out = Command::new(std::env::current_exe()?)
                .arg("--child")
                .arg(&path)
                .output()?;
            if !out.status.success() {
                bail!("child failed: {}", String::from_utf8_lossy(&out.stderr));
            }
            let text = String::from_utf8(out.stdout)?;
            let v: Vec<f64> = text
                .split_whitespace()
                .map(|t| t.parse().unwrap_or(f64::NAN))
                .collect();
            let (base, peak) = (v[0], v[1]);
            let grid = (n * n * 8) as f64 / 1048576.0;
            println!(
                "{format:6}  {n:<5} {file_mib:9.1} {grid:9.1} {:13.1} {:16.1} {:19.2}",
                peak,
                peak - base,
                (peak - base) / grid
            );
            std::fs::remove_file(&path)?;
        }
    }
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}

/// Loads the DEM at `path` and prints the resident set before and the peak after, in MiB.
fn child(path: &Path) -> Result<()> {
    let base = status_kib("VmRSS")?;
    let cfg: runup_dem::DemConfig = runup_dem::DemConfig {
        path: PathBuf::from(path),
        vertical_offset: 0.0,
        elevation: runup_dem::Elevation::Up,
        format: None,
        crs: runup_dem::CrsChoice::Projected,
        nodata: None,
        spacing: None,
        crop: None,
        projection_centre: None,
    };
    let dem = runup_dem::load(&cfg)?;
    let peak = status_kib("VmHWM")?;
    // Keep the DEM alive until the peak is read.
    assert_eq!(dem.z.len(), dem.grid.len());
    println!("{} {}", base / 1024.0, peak / 1024.0);
    Ok(())
}

fn status_kib(key: &str) -> Result<f64> {
    let s = std::fs::read_to_string("/proc/self/status").context("needs Linux /proc")?;
    let line = s
        .lines()
        .find(|l| l.starts_with(key))
        .with_context(|| format!("no {key} in /proc/self/status"))?;
    Ok(line.split_whitespace().nth(1).unwrap_or("0").parse()?)
}

/// An N × N synthetic terrain (a smooth bump) as ESRI ASCII or XYZ points, 10 m cells.
fn write_grid(path: &Path, n: usize, format: &str) -> Result<()> {
    let mut out = BufWriter::new(std::fs::File::create(path)?);
    let z = |c: usize, r: usize| {
        let (x, y) = (c as f64 / n as f64 - 0.5, r as f64 / n as f64 - 0.5);
        100.0 * (-(x * x + y * y) * 8.0).exp() - 30.0
    };
    if format == "asc" {
        writeln!(
            out,
            "ncols {n}\nnrows {n}\nxllcorner 500000\nyllcorner 4000000\ncellsize 10"
        )?;
        for r in 0..n {
            let row: Vec<String> = (0..n).map(|c| format!("{:.2}", z(c, r))).collect();
            writeln!(out, "{}", row.join(" "))?;
        }
    } else {
        for r in 0..n {
            for c in 0..n {
                writeln!(
                    out,
                    "{} {} {:.2}",
                    500000 + 10 * c,
                    4000000 + 10 * (n - 1 - r),
                    z(c, r)
                )?;
            }
        }
    }
    out.flush()?;
    Ok(())
}
