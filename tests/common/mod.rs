//! Helpers shared by the end-to-end tests.
#![allow(dead_code)]

use runup::scene::{prepare, Prepared, Source};

/// Prepares a scene from TOML text.
pub fn scene(text: &str) -> Prepared {
    prepare(
        &Source::Text {
            text: text.to_string(),
            name: "test scene".into(),
        },
        &[],
    )
    .expect("test scene is valid")
}

/// Prepares a scene from TOML text with the paper's model (`solver.preset = "debroux2001"`:
/// no density diffusion or viscosity added), for tests that measure an effect against it.
pub fn paper_scene(text: &str) -> Prepared {
    prepare(
        &Source::Text {
            text: text.to_string(),
            name: "test scene".into(),
        },
        &["solver.preset=debroux2001".to_string()],
    )
    .expect("test scene is valid")
}

/// A rectangular tank with one water block.
pub fn tank(size: [f64; 3], water: [[f64; 3]; 2], dp: f64, end_time: f64, extra: &str) -> String {
    format!(
        r#"
[run]
end_time = {end_time}
diagnostics_interval = {di}
frame_interval = 0.0

[particles]
setup = "tank"
fluid_spacing = {dp}

[particles.tank]
size = [{}, {}, {}]
fluid = [ {{ min = [{}, {}, {}], max = [{}, {}, {}] }} ]

{extra}
"#,
        size[0],
        size[1],
        size[2],
        water[0][0],
        water[0][1],
        water[0][2],
        water[1][0],
        water[1][1],
        water[1][2],
        di = end_time / 50.0
    )
}

/// Martin & Moyce (1952), Fig. 3, n² = 2 (column height 2a), a = 2.25 in: surge front
/// (T = t·sqrt(2g/a), Z = x/a), digitised by the PySPH authors (pypr/pysph,
/// `pysph/examples/db_exp_data.py`, BSD-3), as in
/// `../shared/data/dam_break/martin_moyce_1952_a225in.txt`; the points before the front
/// reaches x = 5a.
pub const MARTIN_MOYCE: [(f64, f64); 6] = [
    (0.832, 1.217),
    (1.219, 1.474),
    (1.997, 2.292),
    (2.547, 2.995),
    (3.345, 4.134),
    (4.034, 4.944),
];

/// Which copy of the pair passes a run may take (`solver.simd`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(dead_code)]
pub enum Cpu {
    /// The best the CPU has (`solver.simd = "auto"`: the f32 lanes' AVX-512 copy, else the
    /// x86-64-v3 copies).
    Best,
    /// No AVX-512 (`solver.simd = "avx2"`): the x86-64-v3 copies where the CPU has them.
    NoAvx512,
    /// The baseline copies (`solver.simd = "portable"`).
    Baseline,
}

impl Cpu {
    /// The `solver.simd` value that asks for this copy.
    pub fn simd(self) -> &'static str {
        match self {
            Cpu::Best => "auto",
            Cpu::NoAvx512 => "avx2",
            Cpu::Baseline => "portable",
        }
    }
}

/// Runs `runup run SCENE --out OUT ARGS --set solver.simd=…` through the binary with the
/// pair passes' copies `cpu` allows, and returns the summary's final state hash and step
/// count.
pub fn run_on_cpu(
    scene: &std::path::Path,
    out: &std::path::Path,
    args: &[&str],
    cpu: Cpu,
) -> (String, u64) {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_runup"));
    cmd.arg("run").arg(scene).arg("--out").arg(out).args(args);
    cmd.arg("--set").arg(format!("solver.simd={}", cpu.simd()));
    let st = cmd.output().unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (
        v["final_state_hash"].as_str().unwrap().to_string(),
        v["steps"].as_u64().unwrap(),
    )
}

/// Lets `child` run for `after`, sends it SIGTERM (as Ctrl-C's SIGINT) and waits for it:
/// how long it took to end after the signal, and its output.
pub fn sigterm_after(
    child: std::process::Child,
    after: std::time::Duration,
) -> (std::time::Duration, std::process::Output) {
    std::thread::sleep(after);
    let t0 = std::time::Instant::now();
    // SAFETY: signalling our own child.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
    }
    let out = child.wait_with_output().unwrap();
    (t0.elapsed(), out)
}
