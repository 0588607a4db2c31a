//! `runup bench --json`: the report is valid JSON and its figures agree with each other (a
//! check of the arithmetic and of the counters it reads, not a timed test).

use serde_json::Value;
use std::process::Command;

fn bench(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_runup"))
        .arg("bench")
        .args(args)
        .output()
        .expect("runup runs")
}

/// The standard output of a run that must have succeeded (`what` names it in the failure).
fn stdout_of(out: std::process::Output, what: &str) -> String {
    assert!(
        out.status.success(),
        "{what} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8")
}

fn num(v: &Value, key: &str) -> f64 {
    let mut x = v;
    for k in key.split('.') {
        x = &x[k];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number in {v}"))
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

/// One still-water run of 2 blocks of 3 steps at ~2,000 fluid particles on 2 threads. Asserts:
/// - the size: 3 measured steps, 2 threads, fluid within 10% of the 2,000 asked for, and the
///   particle counts add up; 2 blocks timed and wall_s is the fastest;
/// - particle_steps_per_s = fluid · steps / wall_s, per core = that / threads (1e-9: the same
///   numbers, no particle is lost in still water);
/// - neighbours per particle within 3% of the count the lattice geometry gives (not a value
///   derived from the same pair counter), and interactions_per_s = interactions per step ·
///   steps / wall_s;
/// - each phase fraction is in [0, 1] and together they cover 90–100% of the measured wall
///   time (the profile brackets everything a step does; the loop around it adds ~µs);
/// - CPU time is positive, RSS figures are ordered (baseline ≤ RSS ≤ peak) and bytes per
///   particle is (RSS − baseline) / total particles; a revision and a machine are named.
#[test]
fn bench_json_is_self_consistent() {
    let out = bench(&[
        "--json",
        "--steps",
        "3",
        "--case",
        "still_water",
        "--particles",
        "2000",
        "--threads",
        "2",
        "--repeat",
        "2",
    ]);
    let text = stdout_of(out, "runup bench");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1, "one run, one JSON line: {text}");
    let r: Value = serde_json::from_str(lines[0]).expect("valid JSON");
    println!("{r:#}");

    assert_eq!(r["case"], "still_water");
    let steps = num(&r, "steps");
    let threads = num(&r, "threads");
    assert_eq!(steps, 3.0);
    assert_eq!(threads, 2.0);
    let fluid = num(&r, "particles.fluid");
    let total = num(&r, "particles.total");
    assert!(
        (fluid - 2000.0).abs() <= 200.0,
        "fluid {fluid} for 2000 asked"
    );
    assert_eq!(
        num(&r, "particles.boundary") + num(&r, "particles.piston") + fluid,
        total
    );
    assert_eq!(num(&r, "lost"), 0.0);

    let wall = num(&r, "wall_s");
    assert!(wall > 0.0);
    assert_eq!(num(&r, "repeat"), 2.0);
    let blocks: Vec<f64> = r["block_wall_s"]
        .as_array()
        .expect("block_wall_s is an array")
        .iter()
        .map(|v| v.as_f64().expect("a number"))
        .collect();
    assert_eq!(blocks.len(), 2);
    assert_eq!(wall, blocks.iter().copied().fold(f64::INFINITY, f64::min));
    assert!(close(
        num(&r, "particle_steps_per_s"),
        fluid * steps / wall,
        1e-9
    ));
    assert!(close(
        num(&r, "particle_steps_per_s_per_core"),
        num(&r, "particle_steps_per_s") / threads,
        1e-9
    ));
    assert!(close(num(&r, "time_per_step_s"), wall / steps, 1e-9));

    let neighbours = num(&r, "neighbours_per_particle");
    let per_step = num(&r, "interactions_per_step");
    let boundary = num(&r, "boundary_interactions_per_step");
    assert!(
        boundary > 0.0 && boundary < per_step,
        "boundary pairs {boundary}"
    );
    // The neighbour mean against the geometry, not against the counter it is derived from:
    // the case's fluid is a lattice block nz layers deep and 2nz × 2nz wide (fluid = 4 nz³),
    // whose walls and floor continue the lattice, and 2h = 2.6 dp holds 80 other lattice
    // points (|i|² ≤ 6); a particle in the top layer misses the 21 + 9 above it, one in the
    // second layer the 9 two layers up: the mean is (50 + 71 + 80 (nz − 2)) / nz (75.125 for
    // nz = 8; measured 75.33: the walls are not quite on the lattice).
    let nz = (fluid / 4.0).cbrt().round();
    assert_eq!(
        4.0 * nz.powi(3),
        fluid,
        "fluid {fluid} is not a 2nz × 2nz × nz block"
    );
    let lattice = (50.0 + 71.0 + 80.0 * (nz - 2.0)) / nz;
    assert!(
        close(neighbours, lattice, 0.03),
        "neighbours {neighbours} vs {lattice} on the lattice"
    );
    assert!(
        per_step - boundary > 0.9 * lattice * fluid,
        "fluid rows' interactions per step {}",
        per_step - boundary
    );
    assert!(close(
        num(&r, "interactions_per_s"),
        per_step * steps / wall,
        1e-9
    ));
    assert!(close(
        num(&r, "interactions_per_s_per_core"),
        num(&r, "interactions_per_s") / threads,
        1e-9
    ));

    let mut sum = 0.0;
    for phase in ["search", "interactions", "integration"] {
        let f = num(&r, &format!("fractions.{phase}"));
        assert!((0.0..=1.0).contains(&f), "{phase} fraction {f}");
        assert!(close(f, num(&r, &format!("phase_s.{phase}")) / wall, 1e-9));
        sum += f;
    }
    assert!((0.9..=1.0 + 1e-9).contains(&sum), "fractions sum to {sum}");

    let cpu = num(&r, "cpu_s");
    assert!(cpu > 0.0);
    assert!(close(
        num(&r, "cpu_utilisation"),
        cpu / wall / threads,
        1e-9
    ));
    assert!(num(&r, "sim_time_s") > 0.0);
    assert!(num(&r, "snapshot_s") > 0.0);

    let (base, rss, peak) = (
        num(&r, "baseline_rss_bytes"),
        num(&r, "rss_bytes"),
        num(&r, "peak_rss_bytes"),
    );
    if rss > 0.0 {
        assert!(base <= rss && rss <= peak, "RSS {base} ≤ {rss} ≤ {peak}");
        assert!(close(
            num(&r, "bytes_per_particle"),
            (rss - base) / total,
            1e-9
        ));
    }
    assert!(!r["git_revision"].as_str().unwrap_or("").is_empty());
    assert!(num(&r, "machine.cores") >= 1.0);
    assert!(!r["machine"]["cpu_model"].as_str().unwrap_or("").is_empty());
}

/// `--scaling` runs each size in its own process and reports one line per size, growing in N
/// as asked (within 10%).
#[test]
fn scaling_reports_one_run_per_size() {
    let out = bench(&[
        "--json",
        "--scaling",
        "--case",
        "still_water",
        "--sizes",
        "1000,4e3",
        "--steps",
        "1",
        "--warmup",
        "0",
        "--threads",
        "1",
    ]);
    let text = stdout_of(out, "runup bench --scaling");
    let runs: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).expect("valid JSON line"))
        .collect();
    assert_eq!(runs.len(), 2, "{text}");
    for (r, n) in runs.iter().zip([1000.0, 4000.0]) {
        let fluid = num(r, "particles.fluid");
        assert!((fluid - n).abs() <= 0.1 * n, "fluid {fluid} for {n} asked");
        assert_eq!(num(r, "steps"), 1.0);
        assert_eq!(num(r, "warmup_steps"), 0.0);
    }
}

/// An unknown case is refused with the names of the real ones.
#[test]
fn unknown_case_names_the_cases() {
    let out = bench(&["--case", "nope", "--steps", "1"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--case nope") && err.contains("still_water") && err.contains("dam_break_h13"),
        "{err}"
    );
}

/// `--speedup` on ~2,000 still-water particles, 3 pairs of 1-step blocks: 3 times a side,
/// each pair's speed-up is its 1-thread time over its 2-thread time (1e-12), the median is
/// the middle one, the fastest-block figure is min over min, and the 2-thread pool's
/// utilisation is a fraction. `--threads 1` is refused with the way out.
#[test]
fn speedup_reports_each_pair_and_their_median() {
    let out = bench(&[
        "--json",
        "--speedup",
        "--case",
        "still_water",
        "--particles",
        "2000",
        "--threads",
        "2",
        "--steps",
        "1",
        "--repeat",
        "3",
        "--warmup",
        "1",
    ]);
    let text = stdout_of(out, "runup bench --speedup");
    let r: Value = serde_json::from_str(text.trim()).expect("one JSON object");
    let list = |k: &str| -> Vec<f64> {
        r[k].as_array()
            .unwrap_or_else(|| panic!("`{k}` is not a list in {r}"))
            .iter()
            .map(|x| x.as_f64().expect("a number"))
            .collect()
    };
    let (t1, t2, s) = (
        list("one_thread_s_per_step"),
        list("threads_s_per_step"),
        list("pair_speedups"),
    );
    assert_eq!((t1.len(), t2.len(), s.len()), (3, 3, 3), "{r}");
    assert_eq!(num(&r, "threads"), 2.0);
    assert_eq!(num(&r, "pairs"), 3.0);
    let fluid = num(&r, "particles.fluid");
    assert!((fluid - 2000.0).abs() <= 200.0, "fluid {fluid}");
    for k in 0..3 {
        assert!(t1[k] > 0.0 && t2[k] > 0.0, "{r}");
        assert!(close(s[k], t1[k] / t2[k], 1e-12), "pair {k}: {r}");
    }
    let mut sorted = s.clone();
    sorted.sort_by(f64::total_cmp);
    assert!(close(num(&r, "median_speedup"), sorted[1], 1e-12), "{r}");
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(close(
        num(&r, "best_block_speedup"),
        min(&t1) / min(&t2),
        1e-12
    ));
    let busy = num(&r, "cpu_utilisation");
    assert!(busy > 0.0 && busy <= 1.05, "utilisation {busy}");

    let out = bench(&["--speedup", "--case", "still_water", "--threads", "1"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--threads 2"), "{err}");
}
