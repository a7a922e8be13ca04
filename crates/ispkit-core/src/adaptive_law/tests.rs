//! Tests of the adaptive laws: each equation by hand-computed steps, the
//! limits and the invariants the safeguards promise.

use super::*;
use proptest::prelude::*;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs()
}

/// A deterministic generator for test data (xorshift64*), uniform in `[-1, 1)`.
pub(crate) struct Rng(pub(crate) u64);
impl Rng {
    pub(crate) fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let r = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        (r >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

pub(crate) fn pa(params: ProjectionParams) -> Projection {
    Projection::new(params.try_build().unwrap())
}

pub(crate) fn rls(params: RlsParams) -> Rls {
    Rls::new(params.try_build().unwrap())
}

/// CB-1's two laws written out as the benchmark states them, with its
/// settings: the PA of Eqs. (10)-(11) (`lambda = 0.99`, `rho(0) = 1`) and
/// the RLS of Eq. (13) (`lambda = 0.95`, `P(0) = 1000`), both from `s0 = 0`.
pub(crate) struct Cb1Literal {
    pub(crate) rho: f64,
    pub(crate) s_pa: f64,
    pub(crate) p: f64,
    pub(crate) s_rls: f64,
}

impl Cb1Literal {
    const LAMBDA_PA: f64 = 0.99;
    const LAMBDA_RLS: f64 = 0.95;

    pub(crate) fn new() -> Self {
        Cb1Literal {
            rho: 1.0,
            s_pa: 0.0,
            p: 1000.0,
            s_rls: 0.0,
        }
    }

    /// One PA step on the measurement `w2m` after `w2_prev` and `u_prev`.
    pub(crate) fn pa_step(&mut self, w2m: f64, b0: f64, u_prev: f64, w2_prev: f64) {
        let err = w2m - b0 * u_prev - w2_prev * self.s_pa;
        self.rho = Self::LAMBDA_PA * self.rho + w2_prev * w2_prev;
        self.s_pa += (w2_prev / self.rho) * err;
    }

    /// One RLS step on the measurement `w2m` after `w2_prev` and `u_prev`.
    pub(crate) fn rls_step(&mut self, w2m: f64, b0: f64, u_prev: f64, w2_prev: f64) {
        let lamr = Self::LAMBDA_RLS;
        let p = self.p;
        let err = w2m - b0 * u_prev - w2_prev * self.s_rls;
        let den = lamr + p * (w2_prev * w2_prev);
        self.s_rls += p * w2_prev / den * err;
        self.p = (p - (p * p) * (w2_prev * w2_prev) / den) / lamr;
    }
}

/// Safe P form, nothing else on.
fn safe_form_only() -> Safeguards {
    Safeguards {
        pure: false,
        s0_bounds: None,
        p_max: None,
        rho_min: None,
        dead_zone: 0.0,
    }
}

const STEPS: [(f64, f64); 3] = [(2.0, 1.0), (1.0, 0.5), (-1.5, -0.25)];

#[test]
fn eq10_eq11_projection_hand_computed_steps() {
    // Exact rationals: rho = 499/100, 59401/10000, 8130699/1000000;
    // s0 = 200/499, 24800/59401, 943400/2710233.
    let expected = [
        (4.99, 200.0 / 499.0, 1.0),
        (5.9401, 24800.0 / 59401.0, 0.099_198_396_793_587_18),
        (8.130699, 943400.0 / 2710233.0, 0.376_252_083_298_261),
    ];
    for guards in [Safeguards::pure(), safe_form_only()] {
        let mut law = pa(ProjectionParams {
            safeguards: guards,
            ..ProjectionParams::cb1()
        });
        for (&(x, y), &(rho, s0, e)) in STEPS.iter().zip(&expected) {
            let out = law.update(x, y);
            assert!(close(law.prediction_error(), e, 1e-14));
            assert!(close(law.gain(), rho, 1e-15));
            assert!(close(out, s0, 1e-15));
            assert_eq!(out.to_bits(), law.s0().to_bits());
            assert!(law.status().is_ok());
        }
    }
}

#[test]
fn eq13_rls_hand_computed_steps() {
    // Exact rationals: s0 = 40000/80019, 960000/1920361, 21240000/54486859;
    // P = 20000/80019, 400000/1920361, 8000000/54486859.
    let expected = [
        (20000.0 / 80019.0, 40000.0 / 80019.0),
        (400000.0 / 1920361.0, 960000.0 / 1920361.0),
        (8000000.0 / 54486859.0, 21240000.0 / 54486859.0),
    ];
    for guards in [Safeguards::pure(), safe_form_only(), Safeguards::default()] {
        let mut law = rls(RlsParams {
            safeguards: guards,
            ..RlsParams::cb1()
        });
        for (&(x, y), &(p, s0)) in STEPS.iter().zip(&expected) {
            let out = law.update(x, y);
            // The paper's form loses log10(P x^2 / lambda) ~ 3.6 digits at step 1.
            let tol = if guards.pure { 1e-12 } else { 1e-15 };
            assert!(close(law.gain(), p, tol), "{} {p}", law.gain());
            assert!(close(out, s0, 1e-14), "{out} {s0}");
        }
    }
}

#[test]
fn eq9_unimproved_projection_is_the_limit_of_small_lambda() {
    // With lambda rho << x^2, rho(k) = x^2 and Eq. (11) becomes Eq. (9):
    // s0(k) = s0(k-1) + (1 / x) e, i.e. the exact one-step fit y / x.
    let mut law = pa(ProjectionParams {
        lambda: 1e-12,
        ..ProjectionParams::cb1()
    });
    let mut rng = Rng(7);
    for _ in 0..50 {
        let x = 0.5 + rng.next().abs();
        let y = 0.3 * x + 0.1 * rng.next();
        let s_prev = law.s0();
        let eq9 = s_prev + (1.0 / x) * (y - x * s_prev);
        assert!(close(law.update(x, y), eq9, 1e-11));
    }
}

#[test]
fn eq11_eq13_pure_mode_is_the_literal_cb1_recursion_bit_for_bit() {
    let mut rng = Rng(0x1234_5678);
    let mut pa_law = pa(ProjectionParams::cb1());
    let mut rls_law = rls(RlsParams::cb1());
    let mut cb1 = Cb1Literal::new();
    let b0 = 1.0;
    let mut w2_prev = 0.0;
    let mut u_prev = 0.0;
    for k in 0..5000 {
        let w2m = 3.0 * rng.next() + if k % 500 < 50 { 0.0 } else { 1.0 };
        let u = 2.0 * rng.next();
        if k > 0 {
            cb1.pa_step(w2m, b0, u_prev, w2_prev);
            cb1.rls_step(w2m, b0, u_prev, w2_prev);

            let y = w2m - b0 * u_prev;
            assert_eq!(pa_law.update(w2_prev, y).to_bits(), cb1.s_pa.to_bits());
            assert_eq!(pa_law.gain().to_bits(), cb1.rho.to_bits());
            assert_eq!(rls_law.update(w2_prev, y).to_bits(), cb1.s_rls.to_bits());
            assert_eq!(rls_law.gain().to_bits(), cb1.p.to_bits());
        }
        w2_prev = w2m;
        u_prev = u;
    }
}

/// CB-1's RLS with the paper's form of the `P` update, and with the
/// cancellation-free `P / den` form and no other safeguard.
fn cb1_rls_both_forms() -> (Rls, Rls) {
    let paper = rls(RlsParams::cb1());
    let safe = rls(RlsParams {
        safeguards: safe_form_only(),
        ..RlsParams::cb1()
    });
    (paper, safe)
}

#[test]
fn eq13_both_covariance_forms_agree_under_excitation() {
    let (mut paper, mut safe) = cb1_rls_both_forms();
    let mut rng = Rng(99);
    let mut worst = 0.0f64;
    for _ in 0..10_000 {
        let x = 1.0 + rng.next();
        let y = 0.4 * x + 0.01 * rng.next();
        paper.update(x, y);
        safe.update(x, y);
        worst = worst.max((paper.gain() - safe.gain()).abs() / safe.gain());
        assert!(close(paper.s0(), safe.s0(), 1e-12));
    }
    assert!(worst < 1e-12, "worst relative difference {worst}");
}

#[test]
fn eq13_covariance_windup_destroys_the_papers_form_not_the_safe_one() {
    let (mut paper, mut safe) = cb1_rls_both_forms();
    let mut bounded = rls(RlsParams {
        lambda: 0.95,
        ..RlsParams::default()
    });
    // 1500 quiet steps (x = 0, y = 0): P grows by 1/lambda per step.
    for _ in 0..1500 {
        paper.update(0.0, 0.0);
        safe.update(0.0, 0.0);
        bounded.update(0.0, 0.0);
    }
    let wound_up = 1000.0 / crate::math::powf(0.95, 1500.0);
    assert!(close(paper.gain(), wound_up, 1e-10) && wound_up > 2.5e36);
    assert!(close(safe.gain(), wound_up, 1e-10));
    assert_eq!(bounded.gain().to_bits(), 1e4f64.to_bits());
    assert!(bounded.status().contains(Status::GAIN_BOUNDED));

    // Excitation returns: y = 0.3 x for 20 steps, then the plant changes
    // to y = -0.2 x (1000 steps: the old data's weight decays as 0.95^n).
    // `paper_one` sees x = 1 first, `paper` the same sequence as the others.
    let mut paper_one = paper;
    let mut rng = Rng(5);
    let mut inv_exact = 1.0 / wound_up;
    for i in 0..1020 {
        let x = 0.5 + rng.next().abs();
        let s_true = if i < 20 { 0.3 } else { -0.2 };
        paper.update(x, s_true * x);
        safe.update(x, s_true * x);
        bounded.update(x, s_true * x);
        let x_one = if i == 0 { 1.0 } else { x };
        paper_one.update(x_one, s_true * x_one);
        // Exact covariance, by the inverse form 1/P(k) = lambda/P(k-1) + x^2
        // (a sum of positive terms: no cancellation).
        inv_exact = 0.95 * inv_exact + x * x;
        let exact = 1.0 / inv_exact;
        // The safe form is accurate to a few roundings at every step.
        assert!(close(safe.gain(), exact, 1e-13), "{} {exact}", safe.gain());
        assert!(bounded.gain() > 0.0 && bounded.gain() <= 1e4);
        // With x = 1, P - P^2 x^2 / den cancels to exactly 0, and P stays
        // 0: the gain is gone for good.
        assert_eq!(paper_one.gain().to_bits(), 0.0f64.to_bits());
        match i {
            // Otherwise the difference is an ulp of P (~1e20) of either
            // sign: here a negative covariance, 20 orders of magnitude off
            // (exact: about 1.04), still negative at the next step.
            0 => assert!(paper.gain() < -1e20 && close(exact, 1.035, 1e-3)),
            1 => assert!(paper.gain() < 0.0),
            _ => {}
        }
        if i == 0 {
            // The first excited step fits s0 = y / x (gain P x / den = 1 / x).
            assert!(close(paper.s0(), 0.3, 1e-14));
            assert!(close(paper_one.s0(), 0.3, 1e-14));
        }
    }
    // The paper's RLS that met x = 1 cannot follow the change; the safe ones do.
    assert!(close(paper_one.s0(), 0.3, 1e-14));
    assert!(close(safe.s0(), -0.2, 1e-12), "{}", safe.s0());
    assert!(close(bounded.s0(), -0.2, 1e-12), "{}", bounded.s0());
}

#[test]
fn eq13_pure_mode_holds_a_finite_covariance_when_p_squared_overflows() {
    // In the paper's form P^2 overflows once P > 1.3e154 (after ~6800
    // quiet steps at 0.95), and inf * 0 = NaN: the step is discarded.
    let mut paper = rls(RlsParams::cb1());
    let mut held_from = None;
    for k in 0..20_000 {
        paper.update(0.0, 1.0);
        assert!(paper.gain().is_finite() && paper.s0().is_finite());
        if held_from.is_none() && paper.status().contains(Status::NON_FINITE_RESULT) {
            held_from = Some(k);
        }
    }
    let k = held_from.unwrap();
    assert!((6000..7500).contains(&k), "held from step {k}");
    assert!(paper.gain() > 1e154 && paper.gain() < 1.4e154);
    // The safe form without a bound overflows P / lambda itself, later.
    let mut safe = rls(RlsParams {
        safeguards: safe_form_only(),
        ..RlsParams::cb1()
    });
    let mut held_from = None;
    for k in 0..20_000 {
        safe.update(0.0, 1.0);
        if held_from.is_none() && safe.status().contains(Status::NON_FINITE_RESULT) {
            held_from = Some(k);
        }
    }
    let k = held_from.unwrap();
    assert!((13_000..14_500).contains(&k), "held from step {k}");
    assert!(safe.gain().is_finite());
}

#[test]
fn eq10_rho_decay_restores_the_eq9_tremble_unless_floored() {
    let mut paper = pa(ProjectionParams::cb1());
    let mut floored = pa(ProjectionParams {
        safeguards: Safeguards {
            s0_bounds: None,
            ..Safeguards::default()
        },
        ..ProjectionParams::default()
    });
    for _ in 0..1000 {
        paper.update(0.0, 0.0);
        floored.update(0.0, 0.0);
    }
    assert!(paper.gain() < 1e-4);
    assert_eq!(floored.gain().to_bits(), 1.0f64.to_bits());
    assert!(floored.status().contains(Status::GAIN_BOUNDED));
    // A slow crossing (x = 0.01 deg/s) with 0.01 deg/s of noise on y:
    // the decayed rho turns the noise into a jump of s0.
    let jump_paper = paper.update(0.01, 0.01);
    let jump_floored = floored.update(0.01, 0.01);
    assert!(jump_paper > 0.5, "{jump_paper}");
    assert!(jump_floored < 1.1e-4, "{jump_floored}");
}

#[test]
fn projection_dead_zone_and_non_finite_handling() {
    let mut law = rls(RlsParams {
        safeguards: Safeguards {
            s0_bounds: Some([-0.5, 0.5]),
            ..Safeguards::default()
        },
        ..RlsParams::default()
    });
    assert!(close(law.update(1.0, 3.0), 0.5, 0.0));
    assert!(law.status().contains(Status::PARAMETER_AT_BOUND));
    let p = law.gain();
    assert_eq!(law.update(f64::NAN, 1.0).to_bits(), 0.5f64.to_bits());
    assert_eq!(law.status(), Status::NON_FINITE_INPUT);
    assert_eq!(law.gain().to_bits(), p.to_bits());
    law.update(1.0, f64::INFINITY);
    assert_eq!(law.status(), Status::NON_FINITE_INPUT);
    // Huge finite inputs: x^2 overflows, the step is discarded.
    law.update(1e200, 1e200);
    assert_eq!(law.status(), Status::NON_FINITE_RESULT);
    assert_eq!(law.s0().to_bits(), 0.5f64.to_bits());

    let mut law = pa(ProjectionParams {
        safeguards: Safeguards {
            dead_zone: 0.1,
            ..Safeguards::default()
        },
        ..ProjectionParams::default()
    });
    law.update(1.0, 0.05);
    assert_eq!(law.status(), Status::DEAD_ZONE);
    assert_eq!(law.s0().to_bits(), 0.0f64.to_bits());
    assert_eq!(law.gain().to_bits(), 1.0f64.to_bits());
    assert!(close(law.prediction_error(), 0.05, 0.0));
    law.update(1.0, 0.5);
    assert!(law.status().is_ok() && law.s0() > 0.0);
    law.set_s0(7.0);
    assert_eq!(law.s0().to_bits(), 1.0f64.to_bits());
    law.set_s0(f64::NAN);
    assert_eq!(law.s0().to_bits(), 1.0f64.to_bits());
    law.reset();
    assert_eq!(law.state(), &law.config().initial_state());
}

#[test]
fn both_laws_converge_under_persistent_excitation_and_noise() {
    let s_true = -0.35;
    let mut laws = [
        Law::Projection(pa(ProjectionParams::default())),
        Law::Projection(pa(ProjectionParams::cb1())),
        Law::Rls(rls(RlsParams::default())),
        Law::Rls(rls(RlsParams::cb1())),
    ];
    let mut rng = Rng(42);
    for k in 0..20_000 {
        let x = 2.0 * crate::math::sin(k as f64 * 0.01) + 0.5 * rng.next();
        let y = s_true * x + 1e-3 * rng.next();
        for law in &mut laws {
            law.update(x, y);
        }
    }
    for law in &laws {
        assert!((law.s0() - s_true).abs() < 1e-3, "{}", law.s0());
    }
}

/// `base` with one `change`, built.
fn pa_changed(
    base: ProjectionParams,
    change: impl FnOnce(&mut ProjectionParams),
) -> Result<ProjectionConfig, Error> {
    let mut p = base;
    change(&mut p);
    p.try_build()
}

/// `base` with one `change`, built.
fn rls_changed(base: RlsParams, change: impl FnOnce(&mut RlsParams)) -> Result<RlsConfig, Error> {
    let mut p = base;
    change(&mut p);
    p.try_build()
}

#[test]
fn try_build_names_the_field() {
    use crate::error::{assert_inconsistent, assert_out_of_range};
    let pa_default = ProjectionParams::default();
    let rls_default = RlsParams::default();
    assert_out_of_range(pa_changed(pa_default, |p| p.lambda = 0.0), "lambda");
    assert_out_of_range(rls_changed(rls_default, |p| p.lambda = 1.01), "lambda");
    assert!(rls_changed(rls_default, |p| p.lambda = 1.0).is_ok());
    assert_inconsistent(rls_changed(rls_default, |p| p.p0 = 1e5), "p0");
    assert!(rls_changed(RlsParams::cb1(), |p| p.p0 = 1e5).is_ok());
    assert_inconsistent(pa_changed(pa_default, |p| p.rho0 = 0.5), "rho0");
    assert_out_of_range(pa_changed(pa_default, |p| p.s0_init = 2.0), "s0_init");
    assert_inconsistent(
        pa_changed(pa_default, |p| {
            p.safeguards.s0_bounds = Some([1.0, -1.0]);
        }),
        "safeguards.s0_bounds",
    );
    assert_out_of_range(
        rls_changed(rls_default, |p| p.safeguards.dead_zone = -1.0),
        "safeguards.dead_zone",
    );
    assert!(
        rls_changed(rls_default, |p| {
            p.safeguards.p_max = Some(f64::INFINITY);
            p.safeguards.s0_bounds = Some([f64::NEG_INFINITY, 1.0]);
        })
        .is_ok()
    );
    let law = LawParams::Rls(RlsParams::cb1()).try_build().unwrap();
    assert!(matches!(law, Law::Rls(_)));
}

fn any_input() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -10.0..10.0f64,
        1 => Just(0.0),
        1 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => -1e160..1e160f64,
    ]
}

proptest! {
    #[test]
    fn safeguards_hold_for_any_input(
        inputs in proptest::collection::vec((any_input(), any_input()), 1..300),
        dead_zone in prop_oneof![Just(0.0), 0.0..1.0f64],
    ) {
        let guards = Safeguards { dead_zone, ..Safeguards::default() };
        let mut p = pa(ProjectionParams { safeguards: guards, ..ProjectionParams::default() });
        let mut r = rls(RlsParams { safeguards: guards, ..RlsParams::default() });
        for (x, y) in inputs {
            let s = p.update(x, y);
            prop_assert!(s.is_finite() && (-1.0..=1.0).contains(&s));
            prop_assert!(p.gain().is_finite() && p.gain() >= 1.0);
            prop_assert!(p.prediction_error().is_finite());
            let s = r.update(x, y);
            prop_assert!(s.is_finite() && (-1.0..=1.0).contains(&s));
            prop_assert!(r.gain().is_finite() && r.gain() > 0.0 && r.gain() <= 1e4);
            prop_assert!(r.prediction_error().is_finite());
        }
    }

    #[test]
    fn pure_mode_outputs_stay_finite_for_any_input(
        inputs in proptest::collection::vec((any_input(), any_input()), 1..300),
    ) {
        let mut p = pa(ProjectionParams::cb1());
        let mut r = rls(RlsParams::cb1());
        for (x, y) in inputs {
            prop_assert!(p.update(x, y).is_finite());
            prop_assert!(p.gain().is_finite() && p.gain() >= 0.0);
            prop_assert!(r.update(x, y).is_finite());
            prop_assert!(r.gain().is_finite());
        }
    }
}
