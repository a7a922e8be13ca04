//! `ispkit_controller_step` called from C against the Rust step, on the
//! same inputs: the paper platform's PA-MRAC controller over 20 000 periods
//! of a turbulence-like input, median ns per step over repeated passes.
//! The C side (tests/c/bench.c) is built with `cc -O2` against the static
//! library of this bench build (`target/release/deps/libispkit_ffi.a`).
//!
//! `cargo bench -p ispkit-ffi` prints both medians and their ratio.

// Test and bench helpers: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use ispkit_ffi::controller::{ISPKIT_INPUT_W_OBS, ispkit_inputs};
use ispkit_sim::scenario::{CompensatorParams, Scenario};

const CRATE: &str = env!("CARGO_MANIFEST_DIR");
const STEPS: usize = 20_000;
const REPEATS: usize = 101;

fn inputs() -> Vec<ispkit_inputs> {
    (0..STEPS)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let omega = std::f64::consts::PI * (2.0 * std::f64::consts::PI * t / 6.0).sin();
            let w1 = 0.3 * (7.0 * t).sin() + 0.05 * (31.0 * t).cos();
            ispkit_inputs {
                w1,
                w2: w1 - omega,
                theta2: 2.0 * (0.5 * t).sin(),
                theta_e: 0.0,
                theta_E: 0.0,
                w2a: 0.0,
                w_obs: omega,
                flags: if k % 2 == 0 { ISPKIT_INPUT_W_OBS } else { 0 },
            }
        })
        .collect()
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return; // `cargo test --benches` asks for a list of benchmarks
    }
    let root = Path::new(CRATE).join("../../scenarios");
    let scenario_path = root.join("paper-platform.toml");
    let scenario = Scenario::read(&scenario_path).unwrap();
    let curve = match &scenario.compensator {
        CompensatorParams::Curve(c) => *c,
        CompensatorParams::File(f) => ispkit_sim::model::read_compensator(&root.join(f)).unwrap(),
    };
    let mut params = scenario.controller;
    params.mode = ispkit_core::controller::Mode::Mrac;
    let mut c = params
        .try_build(scenario.timing.ts, curve.try_build().unwrap())
        .unwrap();
    let inputs = inputs();

    // Rust: the core's step, as the simulator calls it.
    let mut rust_ns = Vec::with_capacity(REPEATS);
    for _ in 0..REPEATS {
        c.reset();
        let t0 = Instant::now();
        for i in &inputs {
            let m = i.measurements();
            black_box(c.update(black_box(&m), i.given_w_obs()));
        }
        rust_ns.push(t0.elapsed().as_nanos() as f64 / STEPS as f64);
    }
    let rust = median(rust_ns);

    // C: the same inputs through the C ABI.
    let exe = std::env::current_exe().unwrap();
    let profile_dir: PathBuf = exe.parent().and_then(Path::parent).unwrap().to_owned();
    // Beside the bench executable: this build's library.
    let lib = exe.parent().unwrap().join("libispkit_ffi.a");
    let dir = profile_dir.join("ispkit-ffi-bench");
    std::fs::create_dir_all(&dir).unwrap();
    let data = dir.join("inputs.bin");
    let bytes: Vec<u8> = inputs
        .iter()
        .flat_map(|i| {
            [
                i.w1,
                i.w2,
                i.theta2,
                i.theta_e,
                i.theta_E,
                i.w2a,
                i.w_obs,
                f64::from(i.flags),
            ]
        })
        .flat_map(f64::to_ne_bytes)
        .collect();
    std::fs::write(&data, bytes).unwrap();
    let program = dir.join("bench");
    let built = Command::new("cc")
        .args(["-std=c99", "-O2", "-I"])
        .arg(Path::new(CRATE).join("include"))
        .arg(Path::new(CRATE).join("tests/c/bench.c"))
        .arg(&lib)
        .args(["-lm", "-lpthread", "-ldl", "-lrt", "-o"])
        .arg(&program)
        .status()
        .unwrap();
    assert!(built.success(), "cc failed");
    let out = Command::new(&program)
        .arg(&scenario_path)
        .arg(&data)
        .arg(REPEATS.to_string())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let c_ns: f64 = text.split(' ').next().unwrap().parse().unwrap();
    println!(
        "controller step, median of {REPEATS} passes of {STEPS}: Rust {rust:.1} ns, \
         C through the ABI {c_ns:.1} ns, C / Rust = {:.3}",
        c_ns / rust
    );
}
