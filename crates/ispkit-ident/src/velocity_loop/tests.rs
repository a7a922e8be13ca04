use super::*;

/// A record of a known model in closed loop with a PI controller
/// tracking the Eq. (20) signal, with optional noise on the measured rate.
fn record(model: &VelocityLoopModel, noise: f64) -> VelocityLoopData {
    record_with(model, noise, 0, false, 7)
}

/// A record of `model` (integrated literally, or with stiction) in
/// closed loop with the default PI tracking Eq. (20), whose rate
/// measurement is `lag` periods late and carries uniform noise of
/// width `noise` (a seeded LCG).
fn record_with(
    model: &VelocityLoopModel,
    noise: f64,
    lag: usize,
    stiction: bool,
    seed: u64,
) -> VelocityLoopData {
    let pi = ispkit_core::pi::PiParams::default()
        .try_build(1e-3)
        .unwrap();
    let mut ctl = ispkit_core::pi::Pi::new(pi);
    let (mut w, mut th) = (0.0, 0.5);
    let mut past = vec![0.0; lag];
    let mut data = VelocityLoopData {
        v: vec![],
        w: vec![],
        theta: vec![],
        ke: model.ke(),
        ts: 1e-3,
    };
    let mut s = seed;
    for k in 0..12_000 {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let e = ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * noise;
        past.push(w);
        let measured = past.remove(0) + e;
        let v = ctl.update(crate::signal::eq20(k as f64 * 1e-3) - measured, 0.0);
        data.v.push(v);
        data.w.push(measured);
        data.theta.push(th);
        let next = if stiction {
            model.step_with_stiction(w, v, th)
        } else {
            model.step(w, v, th)
        };
        th += 1e-3 * w;
        w = next;
    }
    data
}

fn truth() -> VelocityLoopModel {
    let f = ImprovedStribeckParams {
        pos_left: curve(0.04, 0.06, 0.02, 2.0, 0.02),
        pos_right: curve(0.04, 0.065, 0.025, 2.0, 0.03),
        neg_left: curve(0.04, 0.055, 0.02, 1.5, 0.02),
        neg_right: curve(0.04, 0.07, 0.03, 2.0, 0.025),
        bias_left: -0.003,
        bias_right: 0.004,
    };
    model_from(1.0, 0.6 * 1e-3 / 0.05 * 57.29577951308232, 0.6, f).unwrap()
}

/// The largest difference of the two models' friction torques, N m,
/// where the record went (rates above 0.2 deg/s).
fn worst_friction_gap(
    model: &VelocityLoopModel,
    truth: &VelocityLoopModel,
    data: &VelocityLoopData,
) -> f64 {
    let mut worst: f64 = 0.0;
    for k in 0..data.w.len() {
        let (w, th) = (data.w[k] * RAD_PER_DEG, data.theta[k] * RAD_PER_DEG);
        if w.abs() > 0.2 * RAD_PER_DEG {
            let d = model.friction().torque(w, th) - truth.friction().torque(w, th);
            worst = worst.max(d.abs());
        }
    }
    worst
}

#[test]
fn section2a_recovers_the_24_parameters_of_a_noise_free_record() {
    let m = truth();
    let data = record(&m, 0.0);
    let fit = fit(&data, &VelocityLoopSettings::default()).unwrap();
    assert_eq!(fit.parameters.len(), 24);
    assert!(fit.one_step_rmse < 1e-3, "{}", fit.one_step_rmse);
    // What a record identifies is the friction curve where the record went:
    // compare the curves, sub-movement by sub-movement, over the rates visited.
    let model = fit.model.as_ref().unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..data.w.len() {
        let (w, th) = (data.w[k] * RAD_PER_DEG, data.theta[k] * RAD_PER_DEG);
        let d = model.friction().torque(w, th) - m.friction().torque(w, th);
        worst = worst.max(d.abs());
    }
    assert!(worst < 0.02 * 0.06, "friction curves differ by {worst} N m");
    let known = known_loop(data.w.len());
    let rmse = closed_loop_rmse(model, &known, &data.w, 1e-3, 0);
    assert!(rmse < 0.05, "closed-loop replay RMSE {rmse}");
    let p: Vec<f64> = fit.parameters.iter().map(|p| p.1).collect();
    assert!(
        (p[1] - m.b()).abs() < 1e-3 * m.b(),
        "b = {} vs {}",
        p[1],
        m.b()
    );
}

/// The loop of [`record`]: the default PI tracking Eq. (20), no notch.
fn known_loop(n: usize) -> KnownLoop {
    KnownLoop {
        pi: ispkit_core::pi::PiParams::default()
            .try_build(1e-3)
            .unwrap(),
        notch: None,
        reference: (0..n)
            .map(|k| crate::signal::eq20(k as f64 * 1e-3))
            .collect(),
        theta0: 0.5,
    }
}

#[test]
fn section2a_closed_loop_fit_of_a_noisy_record_recovers_the_curve_and_the_delay() {
    let m = truth();
    // The loop measures the rate one period late (a sensor lag): the fit
    // must find d = 1.
    let data = record_with(&m, 0.02, 1, true, 11);
    let known = known_loop(data.w.len());
    let settings = SimulationSettings {
        evaluations: 4000,
        max_delay: 2,
        ..Default::default()
    };
    let f = fit_simulation(&data, Some(&known), None, &settings).unwrap();
    assert_eq!(f.delay, 1, "{:?}", f.rmse_by_delay);
    // The record's own noise is uniform of width 0.02: std 0.0058 deg/s.
    assert!(f.rmse < 0.02, "closed-loop replay RMSE {}", f.rmse);
    let model = f.fit.model.as_ref().unwrap();
    let rmse = closed_loop_rmse(model, &known, &data.w, 1e-3, f.delay);
    assert!((rmse - f.rmse).abs() < 1e-12);
    // The friction curve where the record went, within 10 % of its level.
    let worst = worst_friction_gap(model, &m, &data);
    assert!(worst < 0.1 * 0.06, "friction curves differ by {worst} N m");
    for (ci, (name, v)) in f.fit.ci95.iter().zip(&f.fit.parameters) {
        assert!(ci[0] <= *v && *v <= ci[1], "{name}: {v} outside {ci:?}");
    }
}

#[test]
#[allow(clippy::float_cmp)] // the fixed values come back as copies
fn a_closed_loop_fit_with_fixed_exponents_and_viscous_recovers_the_free_parameters() {
    // A known model whose exponents and viscous coefficients are the
    // values the fit holds them at; its Stribeck velocities lie above
    // half the record's largest rate, so the search reaches them only
    // with a wider `stribeck_reach`.
    let f = ImprovedStribeckParams {
        pos_left: curve(0.04, 0.06, 0.02, 2.0, 0.01),
        pos_right: curve(0.04, 0.065, 0.025, 2.0, 0.01),
        neg_left: curve(0.04, 0.055, 0.02, 2.0, 0.01),
        neg_right: curve(0.04, 0.07, 0.03, 2.0, 0.01),
        bias_left: -0.003,
        bias_right: 0.004,
    };
    let m = model_from(1.0, 0.6 * 1e-3 / 0.05 * 57.29577951308232, 0.6, f).unwrap();
    let data = record_with(&m, 0.0, 0, true, 3);
    let known = known_loop(data.w.len());
    let settings = SimulationSettings {
        evaluations: 3000,
        delay: Some(0),
        stribeck_reach: 4.0,
        fixed: FixedCoordinates {
            exponent: Some(2.0),
            viscous: Some(0.01),
            stribeck_velocity: None,
        },
        ..Default::default()
    };
    let fit = fit_simulation(&data, Some(&known), None, &settings).unwrap();
    // The eight fixed coordinates, listed, never at a bound, and back
    // exactly with a degenerate interval.
    assert_eq!(fit.fixed.len(), 8, "{:?}", fit.fixed);
    assert!(fit.fixed.iter().all(|n| !fit.at_bounds.contains(n)));
    for (j, (name, v)) in fit.fit.parameters.iter().enumerate() {
        let want = if name.ends_with(".exponent") {
            Some(2.0)
        } else if name.ends_with(".viscous") {
            Some(0.01)
        } else {
            None
        };
        if let Some(want) = want {
            assert!(fit.fixed.contains(name), "{name}");
            assert_eq!(*v, want, "{name}");
            assert_eq!(fit.fit.ci95[j], [want, want], "{name}");
        }
    }
    assert!(
        fit.ci_method.contains("of the 13 searched coordinates"),
        "{}",
        fit.ci_method
    );
    // The free ones: the noise-free replay is matched, and the gain and
    // the friction curve where the record went come back.
    assert!(fit.rmse < 2e-3, "closed-loop replay RMSE {}", fit.rmse);
    let p: Vec<f64> = fit.fit.parameters.iter().map(|p| p.1).collect();
    assert!(
        (p[1] - m.b()).abs() < 0.01 * m.b(),
        "b = {} vs {}",
        p[1],
        m.b()
    );
    let model = fit.fit.model.as_ref().unwrap();
    let worst = worst_friction_gap(model, &m, &data);
    assert!(worst < 0.03 * 0.06, "friction curves differ by {worst} N m");
    // The record crosses zero in both half-planes at every level: the
    // static levels are placed within 3 % of the truth's.
    for (sub, truth) in [(3, 0.06), (8, 0.065), (13, 0.055), (18, 0.07)] {
        assert!(
            (p[sub] - truth).abs() < 0.03 * truth,
            "{}: {} vs {truth}",
            fit.fit.parameters[sub].0,
            p[sub]
        );
    }
}

#[test]
fn a_fixed_coordinate_must_be_a_physical_value() {
    let m = truth();
    let data = record(&m, 0.0);
    let known = known_loop(data.w.len());
    for fixed in [
        FixedCoordinates {
            exponent: Some(0.0),
            ..Default::default()
        },
        FixedCoordinates {
            viscous: Some(-1e-3),
            ..Default::default()
        },
        FixedCoordinates {
            stribeck_velocity: Some(f64::NAN),
            ..Default::default()
        },
    ] {
        let settings = SimulationSettings {
            fixed,
            ..Default::default()
        };
        let e = fit_simulation(&data, Some(&known), None, &settings)
            .unwrap_err()
            .to_string();
        assert!(e.contains("fixed."), "{e}");
    }
}

#[test]
fn a_record_missing_a_sub_movement_is_unidentifiable() {
    let data = VelocityLoopData {
        v: vec![1.0; 500],
        w: (0..500).map(|k| 1.0 + k as f64).collect(),
        theta: vec![1.0; 500],
        ke: 0.6,
        ts: 1e-3,
    };
    let e = fit(&data, &VelocityLoopSettings::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("sub-movement"), "{e}");
}
