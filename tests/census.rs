//! `runup check SCENE --ranks R`: the per-rank table accounts for every particle once, and the
//! one-rank census has no halo and a projected efficiency of 100%.

use std::process::Command;

const EXE: &str = env!("CARGO_BIN_EXE_runup");

#[test]
fn check_ranks_table_owns_every_particle_once() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("tank.toml");
    std::fs::write(
        &scene,
        "[run]\nend_time = 0.1\n\n[particles]\nsetup = \"tank\"\nfluid_spacing = 0.02\n\n\
         [particles.tank]\nsize = [0.8, 0.2, 0.2]\n\
         fluid = [ { min = [0.0, 0.0, 0.0], max = [0.4, 0.2, 0.1] } ]\n",
    )
    .unwrap();
    let run = |ranks: &str| {
        let o = Command::new(EXE)
            .arg("check")
            .arg(&scene)
            .args(["--ranks", ranks])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let text = run("4");
    // "particles: F fluid, B boundary, P piston (N total)"
    let counts: Vec<usize> = text
        .lines()
        .find(|l| l.starts_with("particles:"))
        .unwrap()
        .split(|c: char| !c.is_ascii_digit())
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    let (fluid, total) = (counts[0], counts[3]);
    let rows: Vec<Vec<&str>> = text
        .lines()
        .filter(|l| {
            l.trim_start()
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_digit())
        })
        .map(|l| l.split('|').map(str::trim).collect())
        .collect();
    assert_eq!(rows.len(), 4, "{text}");
    let col = |i: usize| -> usize { rows.iter().map(|r| r[i].parse::<usize>().unwrap()).sum() };
    assert_eq!(col(3), fluid);
    assert_eq!(col(3) + col(4), total);
    // Fluid balanced: this lattice splits into 4 equal column blocks (20 × 10 columns).
    for r in &rows {
        assert_eq!(r[3].parse::<usize>().unwrap(), fluid / 4, "{r:?}");
    }
    let one = run("1");
    assert!(one.contains("halo fluid 0 (0.00% of fluid)"), "{one}");
    assert!(one.contains("efficiency 100.0%"), "{one}");
    assert!(!one.contains("first dt"), "--ranks skips the solver set-up");
}
