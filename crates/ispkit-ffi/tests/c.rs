//! The C tests: a C program (tests/c/ispkit_test.c) written against
//! include/ispkit.h alone, built with the system C compiler against the
//! static library cargo built for these tests, and checked bit for bit
//! against the Rust path.
//!
//! - replay: a paper-platform PA-MRAC log and an RLS-MRAC log (with the
//!   supervisor on) through `ispkit_controller_step`, against the loop of
//!   `ispkit replay controller` (crates/ispkit/src/replay.rs) run here on
//!   the same library calls; with `ISPKIT_CLI=path/to/ispkit` also against
//!   the command's own output;
//! - errors: every invalid field's code and message against the Rust
//!   validation's (NULL pointers are checked inside the C program);
//! - loop: a closed loop through the blocks one by one against the same
//!   loop in Rust.
//!
//! `ISPKIT_FFI_VALGRIND=1` runs the C program under valgrind's memcheck,
//! failing on any error.

// Test and bench helpers: a failure is the test failing.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use ispkit_core::adaptive_law::{LawParams, ProjectionParams, RlsParams, Safeguards};
use ispkit_core::controller::{ControllerParams, Measurements, Mode};
use ispkit_core::feedforward::{Nffcs, NffcsParams};
use ispkit_core::filter::{Notch, NotchParams, SmoothingParams};
use ispkit_core::friction::{ImprovedStribeckParams, StribeckParams};
use ispkit_core::isolation::{IsolationMeter, IsolationParams};
use ispkit_core::mrac::{Mrac, MracParams};
use ispkit_core::observer::{Observer, ObserverInput, ObserverParams};
use ispkit_core::pi::{AntiWindup, Pi, PiParams};
use ispkit_data::table::Table;
use ispkit_sim::SimError;
use ispkit_sim::scenario::{CompensatorParams, Scenario, validate_controller};

const CRATE: &str = env!("CARGO_MANIFEST_DIR");

fn scratch() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ispkit-ffi-c");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The static library built with this test: `target/<profile>/deps/libispkit_ffi.a`,
/// beside the test executable (cargo refreshes the copy one folder up only
/// on `cargo build`, so that one can be stale).
fn static_lib() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let lib = exe.parent().unwrap().join("libispkit_ffi.a");
    assert!(lib.exists(), "{} not built", lib.display());
    lib
}

/// What a Rust static library with `std` needs from the system on Linux.
const SYSTEM_LIBS: [&str; 4] = ["-lm", "-lpthread", "-ldl", "-lrt"];

fn compile(compiler: &str, args: &[&str], source: &Path, out: &Path) {
    let lib = static_lib();
    let status = Command::new(compiler)
        .args(args)
        .args(["-Wall", "-Wextra", "-Werror", "-pedantic", "-g"])
        .arg("-I")
        .arg(Path::new(CRATE).join("include"))
        .arg(source)
        .arg(&lib)
        .args(SYSTEM_LIBS)
        .arg("-o")
        .arg(out)
        .status()
        .unwrap_or_else(|e| panic!("running {compiler}: {e}"));
    assert!(
        status.success(),
        "{compiler} failed on {}",
        source.display()
    );
}

/// The C test program, built once.
fn c_program() -> &'static Path {
    static PROGRAM: OnceLock<PathBuf> = OnceLock::new();
    PROGRAM.get_or_init(|| {
        let out = scratch().join("ispkit_test");
        let source = Path::new(CRATE).join("tests/c/ispkit_test.c");
        compile("cc", &["-std=c99", "-O1"], &source, &out);
        out
    })
}

/// Runs the C program (under memcheck when asked) and checks its exit code.
fn run_c(args: &[&Path]) {
    let valgrind = std::env::var_os("ISPKIT_FFI_VALGRIND").is_some();
    let mut cmd = if valgrind {
        let mut c = Command::new("valgrind");
        c.args([
            "--tool=memcheck",
            "--error-exitcode=99",
            "--leak-check=full",
            "--errors-for-leak-kinds=definite",
            "-q",
        ]);
        c.arg(c_program());
        c
    } else {
        Command::new(c_program())
    };
    let output = cmd.args(args).output().unwrap();
    assert!(
        output.status.success(),
        "C program {:?} failed ({}):\n{}",
        args,
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
}

fn hex(s: &str) -> u64 {
    u64::from_str_radix(s, 16).unwrap()
}

// ---------------------------------------------------------------------------
// replay

/// A paper-platform scenario running the MRAC with `law` (a TOML table),
/// shortened to 2 s (isolation measured after 1 s), with `extra` TOML appended.
fn mrac_scenario(name: &str, law: &str, extra: &str) -> PathBuf {
    let root = Path::new(CRATE).join("../../scenarios");
    let text = std::fs::read_to_string(root.join("paper-platform.toml")).unwrap();
    let model = root
        .join("paper-platform-model.toml")
        .canonicalize()
        .unwrap();
    let replace = |t: String, from: &str, to: &str| {
        assert!(t.contains(from), "paper-platform.toml has no {from:?}");
        t.replacen(from, to, 1)
    };
    let text = replace(text, "mode = \"pi\"", "mode = \"mrac\"");
    let text = replace(text, "duration = 12.0", "duration = 2.0");
    let text = replace(text, "settle = 6.0", "settle = 1.0");
    let text = replace(
        text,
        "file = \"paper-platform-model.toml\"",
        &format!("file = {:?}", model.to_str().unwrap()),
    );
    let text = replace(
        text,
        "[controller.law.projection]\nlambda = 0.99     # Section IV.D\nrho0 = 1.0",
        law,
    );
    let path = scratch().join(format!("{name}.toml"));
    std::fs::write(&path, text + extra).unwrap();
    path
}

/// Runs experiment 0 of the scenario, as `ispkit run --experiments 1 --out`
/// records it, and writes the log.
fn record(scenario: &Path, name: &str) -> PathBuf {
    let s = Scenario::read(scenario).unwrap();
    let experiment =
        ispkit_sim::experiment::Experiment::new(&s, scenario.parent().unwrap()).unwrap();
    let result = experiment.run(0, true);
    let log = scratch().join(format!("{name}.csv"));
    result
        .signals
        .unwrap()
        .table()
        .write_csv_file(&log)
        .unwrap();
    log
}

/// One row of outputs: v, u, ff, w_obs, s0, fallback weight (bits), status.
type Row = ([u64; 6], u32);

/// The loop of `ispkit replay controller` (crates/ispkit/src/replay.rs, fn
/// `controller`) for a run's log, on the same library calls.
fn rust_replay(scenario: &Path, log: &Path) -> Vec<Row> {
    let s = Scenario::read(scenario).unwrap();
    let base = scenario.parent().unwrap();
    let ts = s.timing.ts;
    let curve = match &s.compensator {
        CompensatorParams::Curve(c) => *c,
        CompensatorParams::File(f) => ispkit_sim::model::read_compensator(&base.join(f)).unwrap(),
    };
    let model = curve.try_build().unwrap();
    validate_controller(&s.controller, ts).unwrap();
    let mut c = s.controller.try_build(ts, model).unwrap();
    assert_eq!(s.controller.mode, Mode::Mrac);
    let log = Table::read_csv(log).unwrap();
    let (w1, w2, theta2) = (
        log.column("w1_gyro").unwrap(),
        log.column("w2_hat").unwrap(),
        log.column("theta2").unwrap(),
    );
    let (w2a, w_obs) = (log.column("w2a_hat").unwrap(), log.column("w_obs").unwrap());
    (0..log.rows())
        .map(|k| {
            let m = Measurements {
                w1: w1[k],
                w2: w2[k],
                theta2: theta2[k],
                theta_e: 0.0,
                theta_big_e: 0.0,
                w2a: w2a[k],
            };
            let o = c.update(&m, Some(w_obs[k]));
            (
                [o.v, o.u, o.ff, o.w_obs, o.s0, o.fallback].map(f64::to_bits),
                u32::from(o.status.bits()),
            )
        })
        .collect()
}

fn read_c_rows(path: &Path) -> Vec<(Row, u32)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split(' ').collect();
            assert_eq!(f.len(), 8, "{l}");
            let bits = [0, 1, 2, 3, 4, 5].map(|i| hex(f[i]));
            ((bits, f[7].parse().unwrap()), f[6].parse().unwrap())
        })
        .collect()
}

/// The outputs of the `ispkit` binary named by `ISPKIT_CLI`, if any.
fn cli_replay(scenario: &Path, log: &Path, name: &str) -> Option<Vec<Row>> {
    let cli = std::env::var_os("ISPKIT_CLI")?;
    let out = scratch().join(format!("{name}-cli.csv"));
    let _ = std::fs::remove_file(&out);
    let status = Command::new(cli)
        .args(["replay", "controller"])
        .arg(scenario)
        .arg(log)
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let t = Table::read_csv(&out).unwrap();
    let col = |n| t.column(n).unwrap();
    let cols = ["v", "u", "ff", "w_obs", "s0", "fallback"].map(col);
    let status = col("status");
    Some(
        (0..t.rows())
            .map(|k| (cols.map(|c| c[k].to_bits()), status[k] as u32))
            .collect(),
    )
}

fn check_replay(name: &str, law: &str, extra: &str) -> Vec<Row> {
    let scenario = mrac_scenario(name, law, extra);
    let log = record(&scenario, name);
    let out = scratch().join(format!("{name}-c.txt"));
    run_c(&[Path::new("replay"), &scenario, &log, &out]);
    let c = read_c_rows(&out);
    let rust = rust_replay(&scenario, &log);
    assert_eq!(c.len(), rust.len());
    assert!(rust.len() >= 2000, "{} rows", rust.len());
    for (k, ((row, fallback), expected)) in c.iter().zip(&rust).enumerate() {
        assert_eq!(
            row, expected,
            "{name}: row {k} differs from the Rust replay"
        );
        // The flag is the weight's sign.
        assert_eq!(*fallback, u32::from(f64::from_bits(row.0[5]) > 0.0));
    }
    // Not a trivial run: s0 adapted, the voltage moved.
    let s0: Vec<f64> = rust.iter().map(|r| f64::from_bits(r.0[4])).collect();
    let v: Vec<f64> = rust.iter().map(|r| f64::from_bits(r.0[0])).collect();
    assert!(
        s0.iter().any(|x| (x - s0[0]).abs() > 1e-6),
        "{name}: s0 never moved"
    );
    assert!(v.iter().any(|x| x.abs() > 1e-3), "{name}: v stayed at 0");
    if let Some(cli) = cli_replay(&scenario, &log, name) {
        assert_eq!(cli.len(), c.len());
        for (k, (cli, (row, _))) in cli.iter().zip(&c).enumerate() {
            assert_eq!(
                cli, row,
                "{name}: row {k} differs from `ispkit replay controller`"
            );
        }
    }
    rust
}

#[test]
fn pa_mrac_log_replays_bit_for_bit() {
    let _ = check_replay(
        "pa",
        "[controller.law.projection]\nlambda = 0.99\nrho0 = 1.0",
        "",
    );
}

#[test]
fn rls_mrac_log_with_the_supervisor_replays_bit_for_bit() {
    let rows = check_replay(
        "rls",
        "[controller.law.rls]\nlambda = 0.95\np0 = 1000.0",
        "\n[controller.supervisor]\nenabled = true\nerror_threshold = 0.2\nerror_time = 0.005\n\
         recovery_time = 0.2\nblend_time = 0.02\n",
    );
    // The supervisor's every state was replayed: MRAC, blends, fallback.
    let weights: Vec<f64> = rows.iter().map(|r| f64::from_bits(r.0[5])).collect();
    assert!(weights.iter().any(|&w| w <= 0.0));
    assert!(weights.iter().any(|&w| w > 0.0 && w < 1.0));
    assert!(weights.iter().any(|&w| w >= 1.0));
}

// ---------------------------------------------------------------------------
// errors

const NON_FINITE: i32 = -2;
const OUT_OF_RANGE: i32 = -3;
const INCONSISTENT: i32 = -4;
const INVALID_CHOICE: i32 = -5;

/// The message of the Rust validation in the order of `ispkit replay
/// controller`: the compensator curve, each block under its scenario path,
/// then the controller's own fields.
fn rust_validation(c: &ControllerParams, curve: &ImprovedStribeckParams) -> String {
    let ts = 1e-3;
    let model = match curve.try_build() {
        Ok(m) => m,
        Err(e) => return SimError::core("compensator.curve", e).to_string(),
    };
    if let Err(e) = validate_controller(c, ts) {
        return e.to_string();
    }
    match c.try_build(ts, model) {
        Ok(_) => panic!("the case is valid"),
        Err(e) => SimError::core("controller", e).to_string(),
    }
}

/// A controller case: the defaults changed by `edit`, its expected code.
fn controller_case(
    code: i32,
    edit: impl FnOnce(&mut ControllerParams, &mut ImprovedStribeckParams),
) -> (i32, String) {
    let mut c = ControllerParams::default();
    let mut curve = ImprovedStribeckParams::uniform(StribeckParams::default());
    edit(&mut c, &mut curve);
    (code, rust_validation(&c, &curve))
}

fn law(c: &mut ControllerParams) -> (&mut f64, &mut f64, &mut Safeguards) {
    match &mut c.law {
        LawParams::Projection(p) => (&mut p.lambda, &mut p.rho0, &mut p.safeguards),
        LawParams::Rls(p) => (&mut p.lambda, &mut p.p0, &mut p.safeguards),
    }
}

/// The C defaults switched to the RLS: `lambda` stays, `P(0)` is the RLS's default.
fn rls(c: &mut ControllerParams) {
    let LawParams::Projection(p) = c.law else {
        unreachable!()
    };
    c.law = LawParams::Rls(RlsParams {
        lambda: p.lambda,
        p0: RlsParams::default().p0,
        s0_init: p.s0_init,
        safeguards: p.safeguards,
    });
}

fn expected(case: &str) -> (i32, String) {
    let notch = |c: &mut ControllerParams, center_hz, width_hz, depth_db| {
        c.notch = Some(NotchParams {
            center_hz,
            width_hz,
            depth_db,
        })
    };
    let core = |prefix: &str, e: ispkit_core::Error| SimError::core(prefix, e).to_string();
    let choice = |field: &str, value: u32, accepted: &str| {
        (
            INVALID_CHOICE,
            format!("`{field}` = {value} is not one of {accepted}"),
        )
    };
    const SMOOTHING: &str = "0 (ISPKIT_SMOOTHING_ALPHA), 1 (ISPKIT_SMOOTHING_CUTOFF_HZ), 2 (ISPKIT_SMOOTHING_TIME_CONSTANT)";
    match case {
        "pi_kp" => controller_case(OUT_OF_RANGE, |c, _| c.pi.kp = -1.0),
        "pi_ki" => controller_case(NON_FINITE, |c, _| c.pi.ki = f64::NAN),
        "pi_v_max" => controller_case(INCONSISTENT, |c, _| c.pi.v_max = c.pi.v_min),
        "pi_tracking_time" => controller_case(OUT_OF_RANGE, |c, _| {
            c.pi.anti_windup = AntiWindup::BackCalculation { tracking_time: 0.0 }
        }),
        "pi_anti_windup" => choice(
            "controller.pi.anti_windup",
            5,
            "0 (ISPKIT_ANTI_WINDUP_NONE), 1 (ISPKIT_ANTI_WINDUP_CONDITIONAL), 2 (ISPKIT_ANTI_WINDUP_BACK_CALCULATION)",
        ),
        "notch_center_hz" => controller_case(OUT_OF_RANGE, |c, _| notch(c, 600.0, 60.0, 20.0)),
        "notch_width_hz" => controller_case(OUT_OF_RANGE, |c, _| notch(c, 180.0, 400.0, 20.0)),
        "notch_depth_db" => controller_case(OUT_OF_RANGE, |c, _| notch(c, 180.0, 60.0, 130.0)),
        "nffcs_gamma" => controller_case(OUT_OF_RANGE, |c, _| c.nffcs.gamma = 1.5),
        "nffcs_ke" => controller_case(OUT_OF_RANGE, |c, _| c.nffcs.ke = 0.0),
        "nffcs_alpha" => controller_case(OUT_OF_RANGE, |c, _| {
            c.nffcs.smoothing = SmoothingParams::Alpha(0.0)
        }),
        "nffcs_cutoff_hz" => controller_case(OUT_OF_RANGE, |c, _| {
            c.nffcs.smoothing = SmoothingParams::CutoffHz(-5.0)
        }),
        "nffcs_time_constant" => controller_case(NON_FINITE, |c, _| {
            c.nffcs.smoothing = SmoothingParams::TimeConstant(f64::NAN)
        }),
        "nffcs_smoothing_kind" => choice("controller.nffcs.smoothing.kind", 9, SMOOTHING),
        "mrac_b0" => controller_case(INCONSISTENT, |c, _| c.mrac.b0 = 0.0),
        "mrac_u_bound" => controller_case(OUT_OF_RANGE, |c, _| c.mrac.u_bound = Some(-1.0)),
        "law_kind" => choice(
            "controller.law.kind",
            3,
            "0 (ISPKIT_LAW_PROJECTION), 1 (ISPKIT_LAW_RLS)",
        ),
        "pa_lambda" => controller_case(OUT_OF_RANGE, |c, _| *law(c).0 = 1.5),
        "pa_rho0" => controller_case(OUT_OF_RANGE, |c, _| *law(c).1 = 0.0),
        "pa_rho_min" => controller_case(OUT_OF_RANGE, |c, _| {
            let g = law(c).2;
            g.pure = false;
            g.rho_min = Some(-1.0);
        }),
        "pa_rho0_below_rho_min" => controller_case(INCONSISTENT, |c, _| {
            let g = law(c).2;
            g.pure = false;
            g.rho_min = Some(2.0);
        }),
        "rls_lambda" => controller_case(OUT_OF_RANGE, |c, _| {
            rls(c);
            *law(c).0 = 0.0;
        }),
        "rls_p0" => controller_case(OUT_OF_RANGE, |c, _| {
            rls(c);
            *law(c).1 = -1.0;
        }),
        "rls_p_max" => controller_case(OUT_OF_RANGE, |c, _| {
            rls(c);
            let g = law(c).2;
            g.pure = false;
            g.p_max = Some(-1.0);
        }),
        "rls_p0_above_p_max" => controller_case(INCONSISTENT, |c, _| {
            rls(c);
            let g = law(c).2;
            g.pure = false;
            g.p_max = Some(10.0);
        }),
        "rls_s0_init" => controller_case(OUT_OF_RANGE, |c, _| {
            rls(c);
            let g = law(c).2;
            g.pure = false;
            g.s0_bounds = Some([-1.0, 1.0]);
            let LawParams::Rls(r) = &mut c.law else {
                unreachable!()
            };
            r.s0_init = 2.0;
        }),
        "rls_s0_bounds" => controller_case(INCONSISTENT, |c, _| {
            rls(c);
            law(c).2.s0_bounds = Some([1.0, -1.0]);
        }),
        "rls_dead_zone" => controller_case(OUT_OF_RANGE, |c, _| {
            rls(c);
            law(c).2.dead_zone = -1.0;
        }),
        "observer_w1_alpha" => controller_case(OUT_OF_RANGE, |c, _| {
            c.observer.w1_filter = SmoothingParams::Alpha(2.0)
        }),
        "observer_theta_e_cutoff" => controller_case(OUT_OF_RANGE, |c, _| {
            c.observer.theta_e_filter = SmoothingParams::CutoffHz(0.0)
        }),
        "observer_filter_kind" => {
            choice("controller.observer.theta_big_e_filter.kind", 4, SMOOTHING)
        }
        "observer_min_denominator" => {
            controller_case(OUT_OF_RANGE, |c, _| c.observer.min_denominator = 0.0)
        }
        "observer_output_bound" => {
            controller_case(OUT_OF_RANGE, |c, _| c.observer.output_bound = -1.0)
        }
        "supervisor_error_threshold" => {
            controller_case(OUT_OF_RANGE, |c, _| c.supervisor.error_threshold = 0.0)
        }
        "supervisor_error_time" => {
            controller_case(OUT_OF_RANGE, |c, _| c.supervisor.error_time = -1.0)
        }
        "supervisor_blend_time" => {
            controller_case(NON_FINITE, |c, _| c.supervisor.blend_time = f64::NAN)
        }
        "supervisor_recovery_time" => {
            controller_case(OUT_OF_RANGE, |c, _| c.supervisor.recovery_time = 1e10)
        }
        "u_ref" => controller_case(NON_FINITE, |c, _| c.u_ref = f64::INFINITY),
        "mrac_divider" => controller_case(OUT_OF_RANGE, |c, _| c.mrac_divider = 0),
        "mode" => choice(
            "controller.mode",
            7,
            "0 (ISPKIT_MODE_PI), 1 (ISPKIT_MODE_PI_NFFCS), 2 (ISPKIT_MODE_MRAC)",
        ),
        "compensator_coulomb" => controller_case(OUT_OF_RANGE, |_, m| m.pos_left.coulomb = -1.0),
        "compensator_exponent" => controller_case(OUT_OF_RANGE, |_, m| m.neg_right.exponent = 20.0),
        "compensator_stribeck_velocity" => {
            controller_case(OUT_OF_RANGE, |_, m| m.pos_right.stribeck_velocity = 0.0)
        }
        "compensator_bias_left" => controller_case(NON_FINITE, |_, m| m.bias_left = f64::INFINITY),
        "ts_zero" => (
            OUT_OF_RANGE,
            "`ts_s` = 0 is outside the accepted range (0, inf)".into(),
        ),
        "ts_nan" => (NON_FINITE, "`ts_s` must be a finite number".into()),
        // The blocks one by one: the core's message under the block's name.
        "block_pi_kp" => {
            let p = PiParams {
                kp: -1.0,
                ..PiParams::default()
            };
            (OUT_OF_RANGE, core("pi", p.try_build(1e-3).unwrap_err()))
        }
        "block_pi_anti_windup" => choice(
            "pi.anti_windup",
            9,
            "0 (ISPKIT_ANTI_WINDUP_NONE), 1 (ISPKIT_ANTI_WINDUP_CONDITIONAL), 2 (ISPKIT_ANTI_WINDUP_BACK_CALCULATION)",
        ),
        "block_pi_ts" => (
            OUT_OF_RANGE,
            "`ts_s` = -0.001 is outside the accepted range (0, inf)".into(),
        ),
        "block_notch_depth_db" => {
            let p = NotchParams {
                center_hz: 180.0,
                width_hz: 60.0,
                depth_db: 130.0,
            };
            (OUT_OF_RANGE, core("notch", p.try_build(1e-3).unwrap_err()))
        }
        "block_nffcs_gamma" => {
            let p = NffcsParams {
                gamma: 0.0,
                ..NffcsParams::default()
            };
            (OUT_OF_RANGE, core("nffcs", p.try_build(1e-3).unwrap_err()))
        }
        "block_nffcs_model" => {
            let mut m = ImprovedStribeckParams::uniform(StribeckParams::default());
            m.neg_left.static_friction = f64::NAN;
            (NON_FINITE, core("compensator", m.try_build().unwrap_err()))
        }
        "block_mrac_b0" => {
            let p = MracParams {
                b0: 1e-9,
                u_bound: None,
            };
            (INCONSISTENT, core("mrac", p.try_build().unwrap_err()))
        }
        "block_mrac_rls_p0" => {
            let p = RlsParams {
                p0: 0.0,
                ..RlsParams::default()
            };
            (OUT_OF_RANGE, core("law.rls", p.try_build().unwrap_err()))
        }
        "block_mrac_law_kind" => choice(
            "law.kind",
            2,
            "0 (ISPKIT_LAW_PROJECTION), 1 (ISPKIT_LAW_RLS)",
        ),
        "block_observer_w2a_filter" => {
            let p = ObserverParams {
                w2a_filter: SmoothingParams::TimeConstant(0.0),
                ..ObserverParams::default()
            };
            (
                OUT_OF_RANGE,
                core("observer", p.try_build(1e-3).unwrap_err()),
            )
        }
        "block_isolation_length" => {
            let p = IsolationParams {
                settle: 0,
                length: Some(0),
            };
            (OUT_OF_RANGE, core("isolation", p.try_build().unwrap_err()))
        }
        other => panic!("no expectation for case {other}"),
    }
}

#[test]
fn every_error_path_reports_the_rust_validations_code_and_message() {
    let out = scratch().join("errors.txt");
    run_c(&[Path::new("errors"), &out]);
    let text = std::fs::read_to_string(&out).unwrap();
    let mut n = 0;
    for line in text.lines() {
        let mut f = line.splitn(3, '\t');
        let (name, code, message) = (f.next().unwrap(), f.next().unwrap(), f.next().unwrap());
        let (want_code, want_message) = expected(name);
        assert_eq!(code.parse::<i32>().unwrap(), want_code, "{name}: {message}");
        assert_eq!(message, want_message, "{name}");
        n += 1;
    }
    assert_eq!(n, 57, "cases run");
}

// ---------------------------------------------------------------------------
// loop

/// One step of the loop: v, u, ff, w_obs, s0 (bits) and the flags.
type LoopRow = ([u64; 5], u32);
/// Eq. (1) at the end: phi and the rms ratio (bits), samples measured.
type LoopReport = (u64, u64, u64);

/// The loop of `closed_loop` in ispkit_test.c, on the core's blocks.
fn rust_loop() -> (Vec<LoopRow>, LoopReport) {
    let ts = 1e-3;
    let mut pi = Pi::new(PiParams::default().try_build(ts).unwrap());
    let mut notch = Notch::new(
        NotchParams {
            center_hz: 120.0,
            width_hz: 60.0,
            depth_db: 20.0,
        }
        .try_build(ts)
        .unwrap(),
    );
    let model = ImprovedStribeckParams::uniform(StribeckParams::default())
        .try_build()
        .unwrap();
    let mut nffcs = Nffcs::new(NffcsParams::default().try_build(ts).unwrap(), model);
    let mut mrac = Mrac::new(
        MracParams::default().try_build().unwrap(),
        LawParams::Projection(ProjectionParams::default())
            .try_build()
            .unwrap(),
    );
    let mut observer = Observer::new(
        ObserverParams {
            w1_filter: SmoothingParams::Alpha(0.5),
            ..ObserverParams::default()
        }
        .try_build(ts)
        .unwrap(),
    );
    let mut meter = IsolationMeter::new(
        IsolationParams {
            settle: 1000,
            length: None,
        }
        .try_build()
        .unwrap(),
    );
    let turbulence = |k: i64| {
        let phase = (k % 6000) as f64 / 6000.0;
        let tri = if phase < 0.5 {
            4.0 * phase - 1.0
        } else {
            3.0 - 4.0 * phase
        };
        std::f64::consts::PI * tri
    };
    let (mut w1, mut theta2) = (0.0f64, 0.0f64);
    let mut rows = Vec::new();
    for k in 0..4000 {
        let omega = turbulence(k);
        let w2 = w1 - omega;
        let w_obs = observer.update(&ObserverInput {
            w1,
            w2,
            theta_e: 0.0,
            theta_big_e: 0.0,
            w2a: 0.0,
        });
        let u = mrac.update(w2, 0.0 - w_obs);
        let ff = nffcs.update(w2, theta2);
        let n = notch.update(u - w2);
        let v = pi.update(n, ff);
        meter.update(w1, omega);
        let status =
            observer.status() | mrac.status() | nffcs.status() | notch.status() | pi.status();
        rows.push((
            [v, u, ff, w_obs, mrac.s0()].map(f64::to_bits),
            u32::from(status.bits()),
        ));
        let friction = if w2 > 0.0 {
            0.02
        } else if w2 < 0.0 {
            -0.02
        } else {
            0.0
        };
        w1 = w1 + 0.6875493541569878 * v - 0.01 * w2 - friction;
        theta2 += ts * w2;
    }
    let report = (
        meter.isolation().unwrap().to_bits(),
        meter.rms_ratio().unwrap().to_bits(),
        meter.samples() as u64,
    );
    (rows, report)
}

#[test]
fn a_closed_loop_through_the_blocks_matches_the_rust_loop() {
    let out = scratch().join("loop.txt");
    run_c(&[Path::new("loop"), &out]);
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let (rows, report) = rust_loop();
    assert_eq!(lines.len(), rows.len() + 1);
    for (k, (line, want)) in lines.iter().zip(&rows).enumerate() {
        let f: Vec<&str> = line.split(' ').collect();
        let got = (
            [0, 1, 2, 3, 4].map(|i| hex(f[i])),
            f[5].parse::<u32>().unwrap(),
        );
        assert_eq!(&got, want, "step {k}");
    }
    let f: Vec<&str> = lines[rows.len()].split(' ').collect();
    assert_eq!((hex(f[0]), hex(f[1]), f[2].parse().unwrap()), report);
    assert_eq!(report.2, 3000, "samples after the 1000 settling ones");
    // The loop did its job: s0 adapted and the platform isolated the
    // turbulence (phi < 1).
    let s0_last = f64::from_bits(rows[rows.len() - 1].0[4]);
    assert!(s0_last.abs() > 1e-6, "s0 = {s0_last}");
    let phi = f64::from_bits(report.0);
    assert!(phi > 0.0 && phi < 1.0, "phi = {phi}");
}

// ---------------------------------------------------------------------------
// the header from C++, the README's example

#[test]
fn the_header_compiles_and_links_as_cpp() {
    let out = scratch().join("cxx_check");
    compile(
        "c++",
        &["-std=c++11"],
        &Path::new(CRATE).join("tests/c/cxx_check.cpp"),
        &out,
    );
    assert!(Command::new(&out).status().unwrap().success());
}

#[test]
fn the_readme_firmware_example_compiles_as_c99() {
    let readme = std::fs::read_to_string(Path::new(CRATE).join("README.md")).unwrap();
    let start = readme.find("```c\n").expect("a C example in the README") + 5;
    let len = readme[start..].find("```").unwrap();
    let source = scratch().join("firmware.c");
    std::fs::write(&source, &readme[start..start + len]).unwrap();
    let status = Command::new("cc")
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-c",
            "-o",
        ])
        .arg(scratch().join("firmware.o"))
        .arg("-I")
        .arg(Path::new(CRATE).join("include"))
        .arg(&source)
        .status()
        .unwrap();
    assert!(status.success());
}
