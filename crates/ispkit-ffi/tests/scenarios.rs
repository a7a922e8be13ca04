//! Every shipped scenario's controller, read and built through the C
//! interface (`ispkit_controller_params_from_scenario`,
//! `ispkit_controller_init`, `ispkit_controller_step`), runs bit for bit as
//! the controller `ispkit replay controller` builds from the same file, in
//! the scenario's mode and in MRAC mode (every block then runs). The
//! defaults are those of a scenario's `[controller]` table.

#![allow(clippy::unwrap_used)]

use std::ffi::CString;
use std::path::Path;

use ispkit_core::controller::{ControllerParams, Measurements, Mode};
use ispkit_core::friction::{ImprovedStribeckParams, StribeckParams};
use ispkit_ffi::controller::{
    ISPKIT_CONTROLLER_WORDS, ISPKIT_INPUT_W_OBS, ispkit_controller, ispkit_controller_init,
    ispkit_controller_params_default, ispkit_controller_step, ispkit_inputs, ispkit_outputs,
};
use ispkit_ffi::error::{ISPKIT_ERR_SCENARIO, ISPKIT_OK};
use ispkit_ffi::params::{ISPKIT_MODE_MRAC, ispkit_controller_params};
use ispkit_ffi::scenario::ispkit_controller_params_from_scenario;
use ispkit_sim::scenario::{CompensatorParams, Scenario};

fn storage() -> Box<ispkit_controller> {
    // Zeroed storage, as a C `static` is.
    let words: Box<[u64; ISPKIT_CONTROLLER_WORDS]> = Box::new([0; ISPKIT_CONTROLLER_WORDS]);
    // SAFETY: `ispkit_controller` is a `#[repr(C)]` struct of exactly this array.
    unsafe { Box::from_raw(Box::into_raw(words).cast::<ispkit_controller>()) }
}

/// Steps the C-built controller and the Rust-built one over the same
/// inputs (an observer period, then a given-`w_obs` period, ...).
fn same_run(p: &ispkit_controller_params, rust: &ControllerParams, curve: &ImprovedStribeckParams) {
    let mut c = storage();
    let mut err = [0 as std::ffi::c_char; 256];
    // SAFETY: valid storage, parameters and buffer.
    let rc = unsafe { ispkit_controller_init(&mut *c, p, p.ts_s, err.as_mut_ptr(), err.len()) };
    assert_eq!(rc, ISPKIT_OK);
    let mut r = rust.try_build(p.ts_s, curve.try_build().unwrap()).unwrap();
    for k in 0..1500 {
        let t = k as f64 * p.ts_s;
        let omega = std::f64::consts::PI * (2.0 * std::f64::consts::PI * t / 6.0).sin();
        let w1 = 0.3 * (7.0 * t).sin() + 0.05 * (31.0 * t).cos();
        let i = ispkit_inputs {
            w1,
            w2: w1 - omega,
            theta2: 2.0 * (0.5 * t).sin(),
            theta_e: 10.0 * (0.2 * t).sin(),
            theta_E: -5.0,
            w2a: 0.01 * omega,
            w_obs: omega,
            flags: if k % 2 == 1 { ISPKIT_INPUT_W_OBS } else { 0 },
        };
        let mut o = ispkit_outputs::default();
        // SAFETY: initialized storage, valid input and output.
        unsafe { ispkit_controller_step(&mut *c, &i, &mut o) };
        let m = Measurements {
            w1: i.w1,
            w2: i.w2,
            theta2: i.theta2,
            theta_e: i.theta_e,
            theta_big_e: i.theta_E,
            w2a: i.w2a,
        };
        let e = r.update(&m, (k % 2 == 1).then_some(omega));
        let got = [o.v, o.u, o.ff, o.w_obs, o.s0, o.fallback_weight].map(f64::to_bits);
        let want = [e.v, e.u, e.ff, e.w_obs, e.s0, e.fallback].map(f64::to_bits);
        assert_eq!(got, want, "step {k}");
        assert_eq!(o.status, u32::from(e.status.bits()), "step {k}");
    }
}

#[test]
fn every_shipped_scenario_builds_the_same_controller_through_the_c_interface() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_str().unwrap().to_owned();
        if !name.ends_with(".toml") || name.ends_with("-model.toml") {
            continue;
        }
        let s = Scenario::read(&path).unwrap();
        let c_path = CString::new(path.to_str().unwrap()).unwrap();
        let mut p = ispkit_ffi::controller::default_params();
        let curve = match &s.compensator {
            CompensatorParams::Curve(c) => *c,
            CompensatorParams::File(f) if !dir.join(f).exists() => {
                // A tutorial's model, written by an earlier step: the C
                // call names the missing file.
                let mut err = [0 as std::ffi::c_char; 512];
                // SAFETY: a NUL-terminated path, valid parameters and buffer.
                let rc = unsafe {
                    ispkit_controller_params_from_scenario(
                        c_path.as_ptr(),
                        &mut p,
                        err.as_mut_ptr(),
                        err.len(),
                    )
                };
                assert_eq!(rc, ISPKIT_ERR_SCENARIO, "{name}");
                // SAFETY: the buffer is NUL-terminated by the call.
                let message = unsafe { std::ffi::CStr::from_ptr(err.as_ptr()) };
                let file = f.file_name().unwrap().to_str().unwrap();
                assert!(message.to_str().unwrap().contains(file), "{message:?}");
                continue;
            }
            CompensatorParams::File(f) => {
                ispkit_sim::model::read_compensator(&dir.join(f)).unwrap()
            }
        };
        // SAFETY: a NUL-terminated path, valid parameters, no message buffer.
        let rc = unsafe {
            ispkit_controller_params_from_scenario(c_path.as_ptr(), &mut p, std::ptr::null_mut(), 0)
        };
        assert_eq!(rc, ISPKIT_OK, "{name}");
        assert_eq!(p.ts_s.to_bits(), s.timing.ts.to_bits());
        assert_eq!(
            p,
            ispkit_controller_params::new(&s.controller, &curve, s.timing.ts)
        );
        same_run(&p, &s.controller, &curve);
        let mut mrac = s.controller;
        mrac.mode = Mode::Mrac;
        p.mode = ISPKIT_MODE_MRAC;
        same_run(&p, &mrac, &curve);
        n += 1;
    }
    assert!(n >= 6, "{n} scenarios");
}

#[test]
fn the_defaults_are_a_scenarios_defaults() {
    let mut p = ispkit_ffi::controller::default_params();
    p.u_ref = 1.0;
    // SAFETY: valid parameters.
    let rc = unsafe { ispkit_controller_params_default(&mut p) };
    assert_eq!(rc, ISPKIT_OK);
    let s = Scenario::default();
    let CompensatorParams::Curve(curve) = s.compensator else {
        unreachable!()
    };
    assert_eq!(
        curve,
        ImprovedStribeckParams::uniform(StribeckParams::default())
    );
    assert_eq!(
        p,
        ispkit_controller_params::new(&s.controller, &curve, s.timing.ts)
    );
    same_run(&p, &s.controller, &curve);
}
