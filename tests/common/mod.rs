//! Helpers shared by the end-to-end tests.
#![allow(dead_code)]

pub mod vtu;

// The scene helpers the solver's tests share, for the tests here (each test file uses some).
#[allow(unused_imports)]
pub use runup_testkit::{assert_losses, paper_scene, scene, summary_losses, tank, MARTIN_MOYCE};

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
    // Every scene run here loses nothing (measured: 0).
    assert_losses(
        &summary_losses(out),
        0,
        &format!("{} on {cpu:?}", scene.display()),
    );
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

/// A tank with a moving piston: a frame every 0.01 s, a diagnostics row every 0.004 s, a
/// checkpoint every 0.04 s (10 kept), to 0.2 s; 2,112 fluid particles. A frame is ~55 kB, so
/// the default 1 MiB chunks hold ~18 of them; a checkpoint is ~190 kB, the log ~600 kB.
pub fn checkpointed_piston_tank() -> String {
    tank(
        [0.6, 0.05, 0.3],
        [[0.05, 0.0, 0.0], [0.6, 0.05, 0.15]],
        0.0125,
        0.2,
        "[solver.viscosity]\nalpha = 0.02\n\n[checkpoint]\ninterval = 0.04\nkeep = 10\n\n\
         [wavemaker]\nstart = [0.03, 0.05]\nend = [0.03, 0.0]\nv_max = 0.5\nf = 3.0\n\
         stop_time = 0.15\ntop = 0.1\n",
    )
    .replace("frame_interval = 0.0", "frame_interval = 0.01")
}
