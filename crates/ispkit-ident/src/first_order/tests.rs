use super::*;

/// Noise-free data from a split model driven by Eq. (20) plus a small
/// second tone, so that both directions are excited.
fn synthetic(ap: f64, bp: f64, an: f64, bn: f64, noise: f64) -> FirstOrderData {
    let n = 6000;
    let u: Vec<f64> = (0..n)
        .map(|k| crate::signal::eq20(k as f64 * 1e-3) + 0.3 * (k as f64 * 0.37).sin())
        .collect();
    synthetic_from(u, ap, bp, an, bn, noise)
}

fn synthetic_from(u: Vec<f64>, ap: f64, bp: f64, an: f64, bn: f64, noise: f64) -> FirstOrderData {
    let n = u.len();
    let mut w = vec![0.0; n];
    let mut rng = ispkit_data::seed::rng(3);
    use rand::RngExt as _;
    for k in 1..n {
        let (a, b) = if w[k - 1] >= 0.0 { (ap, bp) } else { (an, bn) };
        let e: f64 = rng.sample(rand_distr::StandardNormal);
        w[k] = a * w[k - 1] + b * u[k - 1] + noise * e;
    }
    FirstOrderData::new(w, u, None).unwrap()
}

/// Asserts that a class's fitted `a` and `b` are within `tolerance` of the
/// given values, printing the class on failure.
#[track_caller]
fn assert_class_near(c: &ClassFit, a: f64, b: f64, tolerance: f64) {
    assert!(
        (c.a - a).abs() < tolerance && (c.b - b).abs() < tolerance,
        "{c:?}"
    );
}

/// `n` samples at 1 kHz of Eq. (20) plus a unit PRBS of band `band_hz`.
fn eq20_with_prbs(band_hz: f64, seed: u64, n: usize) -> Vec<f64> {
    let prbs = crate::signal::Excitation::Prbs {
        amplitude: 1.0,
        band_hz,
        seed,
    }
    .samples(1e-3, n)
    .unwrap();
    prbs.iter()
        .enumerate()
        .map(|(k, p)| crate::signal::eq20(k as f64 * 1e-3) + p)
        .collect()
}

#[test]
fn eq19_least_squares_recovers_a_split_model_exactly() {
    let d = synthetic(0.3, 0.69, 0.25, 0.74, 0.0);
    let f = fit_least_squares(&d, Split::Direction).unwrap();
    let p = f.class(Class::Pos).unwrap();
    let m = f.class(Class::Neg).unwrap();
    assert_class_near(p, 0.3, 0.69, 1e-12);
    assert_class_near(m, 0.25, 0.74, 1e-12);
    assert!(f.rmse < 1e-12);
    // b0 = sqrt(b+ b-), s0 = sqrt(a+ a-) (Eqs. (5)-(6) as in Section IV.C).
    assert!((f.b0 - (0.69f64 * 0.74).sqrt()).abs() < 1e-12);
    assert!((f.s0 - (0.3f64 * 0.25).sqrt()).abs() < 1e-12);
    assert_eq!(
        (f.b0_from, f.s0_from),
        (Combination::GeometricMean, Combination::GeometricMean)
    );
    assert_eq!(f.report.parameter("a_pos"), Some(p.a));
    assert_eq!(f.report.model, "first-order-pm");
}

#[test]
fn eq19_closed_form_matches_the_normal_equations_by_hand() {
    let d = synthetic(0.6, 0.4, 0.5, 0.45, 0.05);
    let f = fit_least_squares(&d, Split::Direction).unwrap();
    // 2x2 normal equations of the positive class, solved by Cramer's rule.
    let mut normal = ispkit_core::math::NormalEquations2::new();
    for k in 1..d.len() {
        if d.w2[k - 1] >= 0.0 {
            normal.add(d.w2[k - 1], d.u[k - 1], d.w2[k]);
        }
    }
    let (a, b) = normal.solve();
    let p = f.class(Class::Pos).unwrap();
    assert!(
        (p.a - a).abs() < 1e-10 && (p.b - b).abs() < 1e-10,
        "{p:?} vs {a} {b}"
    );
    // Noise 0.05: the fit's intervals contain the truth.
    let ci = f.report.interval("a_pos").unwrap();
    assert!(ci[0] < 0.6 && 0.6 < ci[1], "{ci:?}");
}

#[test]
fn opposite_signs_fall_back_to_the_pooled_fit() {
    // a+ > 0, a- < 0: no geometric mean; s0 is the pooled a.
    let d = synthetic(0.5, 0.5, -0.3, 0.6, 0.0);
    let f = fit_least_squares(&d, Split::Direction).unwrap();
    assert_eq!(f.s0_from, Combination::PooledFallback);
    assert!((f.s0 - f.pooled.a).abs() < 1e-15);
    assert_eq!(f.b0_from, Combination::GeometricMean);
    assert!(
        f.report.warnings.iter().any(|w| w.contains("a+ a- < 0")),
        "{:?}",
        f.report.warnings
    );
    // Both negative: the mean keeps the sign.
    assert_eq!(geometric_mean(&[-0.04, -0.09], false), Some(-0.06));
    assert_eq!(geometric_mean(&[0.5, -0.5], true), None);
    assert_eq!(geometric_mean(&[0.0, 0.5], true), None);
    assert_eq!(geometric_mean(&[0.0, 0.5], false), Some(0.0));
}

#[test]
fn unidentifiable_data_names_the_problem() {
    // Positive motion only.
    let u: Vec<f64> = (0..200).map(|k| 1.0 + 0.1 * (k as f64).sin()).collect();
    let w: Vec<f64> = (0..200).map(|k| 0.5 + 0.01 * k as f64).collect();
    let d = FirstOrderData::new(w, u, None).unwrap();
    let e = fit_least_squares(&d, Split::Direction).unwrap_err();
    assert!(matches!(e, IdentError::Unidentifiable { .. }), "{e}");
    assert!(e.to_string().contains("negative direction"), "{e}");
    // The pooled model is fine.
    assert!(fit_least_squares(&d, Split::None).is_ok());
    // Too few samples in one direction.
    let mut w: Vec<f64> = (0..200).map(|k| 0.5 + 0.01 * k as f64).collect();
    for v in w.iter_mut().take(5) {
        *v = -0.1;
    }
    let u: Vec<f64> = (0..200).map(|k| (k as f64 * 0.3).sin()).collect();
    let e =
        fit_least_squares(&FirstOrderData::new(w, u, None).unwrap(), Split::Direction).unwrap_err();
    assert!(
        matches!(e, IdentError::TooFewSamples { found: 5, .. }),
        "{e}"
    );
    // NaN row, and the half-plane split without an angle.
    let e = FirstOrderData::new(vec![0.0, f64::NAN, 1.0], vec![0.0; 3], None).unwrap_err();
    assert!(e.to_string().contains("`w2`, sample 1"), "{e}");
    let d = synthetic(0.3, 0.7, 0.3, 0.7, 0.0);
    assert!(fit_least_squares(&d, Split::DirectionAndHalfPlane).is_err());
}

#[test]
fn half_plane_split_gives_four_classes() {
    let base = synthetic(0.3, 0.7, 0.2, 0.8, 0.0);
    // Angle: the integral of w2, so both half-planes are visited.
    let mut theta = vec![0.0; base.len()];
    for k in 1..base.len() {
        theta[k] = theta[k - 1] + base.w2[k - 1] * 1e-3 - 1e-3;
    }
    let d = FirstOrderData::new(base.w2.clone(), base.u.clone(), Some(theta)).unwrap();
    let f = fit_least_squares(&d, Split::DirectionAndHalfPlane).unwrap();
    assert_eq!(f.classes.len(), 4);
    for c in &f.classes {
        let (a, b) = if c.class == Class::PosLeft || c.class == Class::PosRight {
            (0.3, 0.7)
        } else {
            (0.2, 0.8)
        };
        assert!((c.a - a).abs() < 1e-10 && (c.b - b).abs() < 1e-10, "{c:?}");
    }
    let want = (0.7f64 * 0.7 * 0.8 * 0.8).powf(0.25);
    assert!((f.b0 - want).abs() < 1e-12);
}

#[test]
fn the_papers_ga_agrees_with_least_squares() {
    // A PRBS on top of Eq. (20) keeps w2(k-1) and u(k-1) apart, so that
    // a and b are separately well determined (with Eq. (20) alone at
    // 1 kHz they are nearly collinear and only a + b is sharp).
    let u = eq20_with_prbs(200.0, 5, 3000);
    let d = synthetic_from(u, 0.3, 0.69, 0.25, 0.74, 0.02);
    let ls = fit_least_squares(&d, Split::Direction).unwrap();
    let ga = GeneticAlgorithm {
        seed: 1,
        population: 40,
        stall_generations: 0,
        ..GeneticAlgorithm::default()
    };
    let g = fit_ga(
        &d,
        Split::Direction,
        (-1.0, 1.0),
        (0.0, 2.0),
        &ga,
        Budget::iterations(150),
    )
    .unwrap();
    for (x, y) in g.classes.iter().zip(&ls.classes) {
        assert!(
            (x.a - y.a).abs() < 5e-3 && (x.b - y.b).abs() < 5e-3,
            "{x:?} vs {y:?}"
        );
    }
    // Least squares is the minimum of the same RMSE.
    assert!(g.rmse >= ls.rmse - 1e-12);
    assert!(g.rmse < ls.rmse * 1.01);
    assert_eq!(g.report.stages[0].solver, "ga");
}

#[test]
fn eq19_simulated_output_error_fit_recovers_a_split_model() {
    // A PRBS on Eq. (20) excites the pole; noise-free, the output error
    // is zero at the truth, so the GA + polish must land on it.
    let u = eq20_with_prbs(100.0, 9, 4000);
    let d = synthetic_from(u, 0.6, 0.41, 0.5, 0.48, 0.0);
    let f = fit_ga_simulation(&d, Split::Direction, &SimulationFitSettings::default()).unwrap();
    let (p, m) = (f.class(Class::Pos).unwrap(), f.class(Class::Neg).unwrap());
    assert_class_near(p, 0.6, 0.41, 1e-3);
    assert_class_near(m, 0.5, 0.48, 1e-3);
    assert!(f.rmse < 1e-3, "{}", f.rmse);
    assert_eq!(f.report.objective, "simulation");
    // b0 = sqrt(b+ b-), s0(0) = sqrt(a+ a-) (Section IV.C).
    assert!((f.b0 - (p.b * m.b).sqrt()).abs() < 1e-12);
    assert!((f.s0 - (p.a * m.a).sqrt()).abs() < 1e-12);
}

#[test]
fn eq19_simulation_replays_the_recursion_by_hand() {
    // Three steps by hand: w(0) = 1 (positive), u = [2, -10, 0, 0].
    let d =
        FirstOrderData::new(vec![1.0, 0.0, 0.0, 0.0], vec![2.0, -10.0, 0.0, 0.0], None).unwrap();
    let x = [0.5, 0.25, 0.8, 0.1]; // (a+, b+), (a-, b-)
    let w = simulate(&d, Split::Direction, &x);
    // w1 = 0.5*1 + 0.25*2 = 1; w2 = 0.5*1 + 0.25*(-10) = -2 (now negative);
    // w3 = 0.8*(-2) + 0.1*0 = -1.6.
    assert_eq!(w, vec![1.0, 1.0, -2.0, -1.6]);
}

#[test]
fn eq19_output_error_on_a_slow_record_flags_the_bound_and_keeps_the_static_gain() {
    // The situation of Table I: a loop with a pole of 0.9 per period and
    // unit static gain, driven by Eq. (20) alone, with measurement noise.
    // The output error only sees the static gain b / (1 - a): whatever
    // pole it picks, the gain is kept, and a pole that ends on its lower
    // bound is named.
    let n = 12_000;
    let u: Vec<f64> = (0..n)
        .map(|k| crate::signal::eq20(k as f64 * 1e-3))
        .collect();
    let d = synthetic_from(u, 0.9, 0.1, 0.9, 0.1, 0.05);
    let f = fit_ga_simulation(&d, Split::Direction, &SimulationFitSettings::default()).unwrap();
    for c in &f.classes {
        let gain = c.b / (1.0 - c.a);
        assert!((gain - 1.0).abs() < 0.02, "{c:?}: static gain {gain}");
    }
    for (name, v) in &f.report.parameters {
        let ci = f.report.interval(name).unwrap();
        assert!(ci[0] <= *v && *v <= ci[1], "{name}: {v} outside {ci:?}");
    }
    let on_bound = f.classes.iter().any(|c| c.a <= 1e-6);
    assert_eq!(
        on_bound,
        f.report.warnings.iter().any(|w| w.contains("on its bound")),
        "{:?}",
        f.report.warnings
    );
}
