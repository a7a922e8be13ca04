use super::*;
use crate::rigid_body::testing::{offset_record, synthetic, truth};

/// `fit_linear` with the default settings and no bounds.
fn fit_default(data: &RigidBodyData, form: ModelForm) -> Result<LinearFitResult, IdentError> {
    fit_linear(data, form, &LinearSettings::default(), None)
}

/// Asserts `|estimate / truth - 1| < tolerance`, printing the fitted
/// parameters on failure.
#[track_caller]
fn assert_ratio_near_one(estimate: f64, truth: f64, tolerance: f64, params: &RigidBodyParams) {
    assert!((estimate / truth - 1.0).abs() < tolerance, "{params:?}");
}

#[test]
fn coulomb_viscous_is_recovered_by_least_squares_from_noise_free_data() {
    let p = truth();
    let data = synthetic(&p, 4000, 1e-3);
    let r = fit_default(&data, ModelForm::new(Friction::Coulomb)).unwrap();
    let est = r.params;
    assert_ratio_near_one(est.inertia, p.inertia, 0.01, &est);
    assert_ratio_near_one(est.coulomb_pos, p.coulomb_pos, 0.01, &est);
    assert_ratio_near_one(est.viscous_pos, p.viscous_pos, 0.05, &est);
    assert_eq!(r.report.termination, Termination::ClosedForm);
    assert_eq!(r.report.parameters.len(), 3);
}

#[test]
fn asymmetric_coulomb_and_symmetric_offset_are_recovered() {
    let p = RigidBodyParams {
        coulomb_pos: 0.05,
        static_pos: 0.05,
        coulomb_neg: 0.03,
        static_neg: 0.03,
        viscous_neg: 0.03,
        ..truth()
    };
    let data = synthetic(&p, 6000, 1e-3);
    let r = fit_default(&data, ModelForm::new(Friction::AsymmetricCoulomb)).unwrap();
    let e = r.params;
    assert!((e.coulomb_pos - 0.05).abs() < 1e-3, "{e:?}");
    assert!((e.coulomb_neg - 0.03).abs() < 1e-3, "{e:?}");
    assert!((e.viscous_neg - 0.03).abs() < 3e-3, "{e:?}");
    assert_ratio_near_one(e.inertia, 0.05, 0.02, &e);
    // Offset with asymmetric levels: refused, with the reason.
    let both = ModelForm {
        friction: Friction::AsymmetricCoulomb,
        offset: true,
    };
    let err = fit_default(&data, both).unwrap_err();
    assert!(matches!(err, IdentError::Unidentifiable { .. }), "{err}");
    // Symmetric levels plus an offset: identifiable.
    let (_, data) = offset_record();
    let form = ModelForm {
        friction: Friction::Coulomb,
        offset: true,
    };
    let r = fit_default(&data, form).unwrap();
    assert!((r.params.offset - 0.004).abs() < 3e-4, "{:?}", r.params);
    assert!((r.params.coulomb_pos - 0.04).abs() < 1e-3, "{:?}", r.params);
    assert_eq!(
        r.report.parameters.last().map(|p| p.0.as_str()),
        Some("offset")
    );
}

#[test]
fn fit_linear_refuses_one_direction_and_standing_still() {
    // One direction only: an asymmetric model is unidentifiable.
    let data = RigidBodyData::new(
        (0..200).map(|k| 0.1 + 1e-3 * k as f64).collect(),
        (0..200).map(|k| 0.5 + 1e-2 * k as f64).collect(),
        1e-3,
    )
    .unwrap();
    let e = fit_default(&data, ModelForm::new(Friction::AsymmetricCoulomb)).unwrap_err();
    assert!(e.to_string().contains("negative direction"), "{e}");
    // Standing still: nothing to fit.
    let data = RigidBodyData::new(vec![0.01; 100], vec![0.0; 100], 1e-3).unwrap();
    let e = fit_default(&data, ModelForm::new(Friction::Coulomb)).unwrap_err();
    assert!(matches!(e, IdentError::TooFewSamples { .. }), "{e}");
}

#[test]
fn a_stribeck_body_with_an_offset_is_recovered() {
    let p = RigidBodyParams {
        static_pos: 0.06,
        static_neg: 0.06,
        stribeck_velocity: 0.01,
        offset: 0.004,
        ..truth()
    };
    let data = synthetic(&p, 6000, 1e-3);
    let form = ModelForm {
        friction: Friction::Stribeck,
        offset: true,
    };
    let r = fit_default(&data, form).unwrap();
    assert_eq!(r.report.parameters.len(), 7);
    assert!((r.params.offset - 0.004).abs() < 3e-4, "{:?}", r.params);
    assert_ratio_near_one(r.params.coulomb_pos, 0.04, 0.02, &r.params);
    assert_ratio_near_one(r.params.viscous_pos, 0.02, 0.02, &r.params);
    // The static level trades off against ws and δ, which come from the
    // grid (here δ on its bound 3): 6.6 % low, as the start of a
    // simulation-error fit.
    assert_ratio_near_one(r.params.static_pos, 0.06, 0.1, &r.params);
    assert_ratio_near_one(r.params.inertia, 0.05, 0.02, &r.params);
}
