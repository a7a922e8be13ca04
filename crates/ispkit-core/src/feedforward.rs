//! NFFCS, the nonlinear friction feed-forward compensation (Section II.B, Fig. 1).
//!
//! At each control period `k`, from the estimated relative rate `w2_hat`
//! (deg/s) and position `theta2_hat` (deg) of the gimbal:
//!
//! ```text
//! x(k)    = gamma Tf_hat(w2_hat(k) D2R, theta2_hat(k) D2R) / Ke      (V)
//! v_ff(k) = v_ff(k-1) + alpha (x(k) - v_ff(k-1)),   v_ff(0) = 0
//! ```
//!
//! `Tf_hat` is the identified friction model (never the plant's truth), `Ke`
//! (N m/V) converts its torque to control voltage, the attenuation `gamma` in
//! `(0, 1]` keeps the loop slightly under-compensated (over-compensation gives
//! limit cycles, the paper's ref. 24) and the first-order smoothing keeps the
//! switching between the model's sub-movements from exciting the structure. `v_ff` is added to
//! the PI output before the bound (see [`crate::pi`]). With `gamma = 0.9`,
//! `alpha = 0.2`, `Ke = 0.6` and CB-1's Stribeck curve this is exactly CB-1's
//! feed-forward `ff += alpha (gamma Tf(w2m D2R)/Ke - ff)`.

use crate::error::{Error, Range};
use crate::filter::{SmoothingConfig, SmoothingParams};
use crate::friction::FrictionModel;
use crate::math::deg_to_rad;
use crate::status::Status;
use macro_rules_attribute::apply;

/// Settings of the NFFCS.
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", serde(default))]
pub struct NffcsParams {
    /// Attenuation factor `gamma`, in `(0, 1]` (the paper's simulation of
    /// Section III.D halves the compensation: 0.5).
    pub gamma: f64,
    /// Torque constant of motor and amplifier `Ke`, N m/V; `> 0`.
    pub ke: f64,
    /// Smoothing of the compensation voltage.
    pub smoothing: SmoothingParams,
}

impl Default for NffcsParams {
    /// CB-1's feed-forward: `gamma = 0.9`, `Ke = 0.6 N m/V`, `alpha = 0.2`.
    fn default() -> Self {
        NffcsParams {
            gamma: 0.9,
            ke: 0.6,
            smoothing: SmoothingParams::Alpha(0.2),
        }
    }
}

/// Accepted attenuation `gamma`.
pub const GAMMA_RANGE: Range = Range::UNIT;
/// Accepted torque-to-voltage gain `ke`.
pub const KE_RANGE: Range = Range::POSITIVE;

impl NffcsParams {
    /// Validates the settings for sample time `ts` (s).
    pub fn try_build(&self, ts: f64) -> Result<NffcsConfig, Error> {
        let smoothing = self.smoothing.try_build(ts)?;
        Ok(NffcsConfig {
            gamma: GAMMA_RANGE.check("gamma", self.gamma)?,
            ke: KE_RANGE.check("ke", self.ke)?,
            smoothing,
        })
    }
}

/// Validated NFFCS coefficients; see the [module docs](self).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NffcsConfig {
    gamma: f64,
    ke: f64,
    smoothing: SmoothingConfig,
}

impl NffcsConfig {
    /// Attenuation factor `gamma`.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// Torque constant `Ke`, N m/V.
    pub fn ke(&self) -> f64 {
        self.ke
    }

    /// The smoothing filter.
    pub fn smoothing(&self) -> &SmoothingConfig {
        &self.smoothing
    }

    /// One control period; `state` is the last compensation voltage (V).
    ///
    /// A non-finite `w2_hat_deg_s` or `theta2_hat_deg` holds the state and
    /// returns it with [`Status::NON_FINITE_INPUT`]; a compensation that would
    /// not be finite does the same with [`Status::NON_FINITE_RESULT`].
    #[inline]
    pub fn update<M: FrictionModel + ?Sized>(
        &self,
        state: &mut f64,
        model: &M,
        w2_hat_deg_s: f64,
        theta2_hat_deg: f64,
    ) -> (f64, Status) {
        if !(w2_hat_deg_s.is_finite() && theta2_hat_deg.is_finite()) {
            return (*state, Status::NON_FINITE_INPUT);
        }
        let tf = model.torque(deg_to_rad(w2_hat_deg_s), deg_to_rad(theta2_hat_deg));
        // CB-1's order of operations: (gamma Tf) / Ke.
        let x = self.gamma * tf / self.ke;
        if !x.is_finite() {
            return (*state, Status::NON_FINITE_RESULT);
        }
        self.smoothing.update(state, x)
    }
}

/// The NFFCS with its friction model and state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nffcs<M: FrictionModel> {
    config: NffcsConfig,
    model: M,
    state: f64,
    status: Status,
}

impl<M: FrictionModel> Nffcs<M> {
    /// A compensator at rest (output 0) using the identified friction `model`.
    pub fn new(config: NffcsConfig, model: M) -> Self {
        Nffcs {
            config,
            model,
            state: 0.0,
            status: Status::OK,
        }
    }

    /// Compensation voltage (V) from the estimated relative rate (deg/s) and
    /// position (deg); see [`NffcsConfig::update`].
    #[inline]
    pub fn update(&mut self, w2_hat_deg_s: f64, theta2_hat_deg: f64) -> f64 {
        let (v, status) =
            self.config
                .update(&mut self.state, &self.model, w2_hat_deg_s, theta2_hat_deg);
        self.status = status;
        v
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.state = 0.0;
        self.status = Status::OK;
    }

    /// The last compensation voltage, V.
    pub fn output(&self) -> f64 {
        self.state
    }

    /// Replaces the settings mid-run (e.g. another `gamma`); the output carries on
    /// from where it is.
    pub fn set_config(&mut self, config: NffcsConfig) {
        self.config = config;
    }

    /// The configuration.
    pub fn config(&self) -> &NffcsConfig {
        &self.config
    }

    /// The friction model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// Flags of the last update.
    pub fn status(&self) -> Status {
        self.status
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::friction::{ImprovedStribeckParams, StribeckConfig, StribeckParams};
    use proptest::prelude::*;

    const TS: f64 = 1e-3;

    fn cb1() -> Nffcs<StribeckConfig> {
        Nffcs::new(
            NffcsParams::default().try_build(TS).unwrap(),
            StribeckParams::default().try_build().unwrap(),
        )
    }

    #[test]
    fn cb1_feed_forward_hand_computed_two_steps() {
        // w2m = 1 deg/s: Tf(0.017453292519943295) = 0.041299874996362056,
        // ff1 = 0.2 (0.9 Tf / 0.6) = 0.01238996249890862.
        // w2m = -0.3 deg/s: Tf = -0.05530899410798148,
        // ff2 = ff1 + 0.2 (0.9 Tf / 0.6 - ff1) = -0.0066807282332675515.
        let mut n = cb1();
        let ff1 = n.update(1.0, 0.0);
        assert!((ff1 - 0.01238996249890862).abs() < 1e-17, "{ff1}");
        let ff2 = n.update(-0.3, 0.0);
        assert!((ff2 - -0.0066807282332675515).abs() < 1e-17, "{ff2}");
        assert_eq!(n.output().to_bits(), ff2.to_bits());
        assert!(n.status().is_ok());
        // The same rule written out as CB-1 states it.
        let tf = |w: f64| {
            let s = crate::math::signum0(w);
            (0.04 + 0.02 * (-(w.abs() / 0.01).powi(2)).exp()) * s + 0.02 * w
        };
        let d2r = core::f64::consts::PI / 180.0;
        let mut ff = 0.0;
        let mut n = cb1();
        for w2m in [1.0, -0.3, 0.0, 0.05, 2.5, -7.0] {
            ff += 0.2 * (0.9 * tf(w2m * d2r) / 0.6 - ff);
            assert!((n.update(w2m, 0.0) - ff).abs() < 1e-17);
        }
        n.reset();
        assert!(n.output() == 0.0);
    }

    #[test]
    fn uses_position_through_the_model() {
        let p = ImprovedStribeckParams {
            bias_left: 0.006,
            bias_right: -0.006,
            ..ImprovedStribeckParams::default()
        };
        let cfg = NffcsParams {
            smoothing: SmoothingParams::Alpha(1.0),
            ..NffcsParams::default()
        }
        .try_build(TS)
        .unwrap();
        let mut n = Nffcs::new(cfg, p.try_build().unwrap());
        assert!((n.update(0.0, -2.0) - 0.9 * 0.006 / 0.6).abs() < 1e-16);
        assert!((n.update(0.0, 2.0) + 0.9 * 0.006 / 0.6).abs() < 1e-16);
    }

    #[test]
    fn non_finite_input_holds_and_flags() {
        let mut n = cb1();
        let ff = n.update(1.0, 0.0);
        for (w, th) in [(f64::NAN, 0.0), (f64::INFINITY, 0.0), (0.5, f64::NAN)] {
            assert_eq!(n.update(w, th).to_bits(), ff.to_bits());
            assert!(n.status().contains(Status::NON_FINITE_INPUT));
        }
        n.update(1.0, 0.0);
        assert!(n.status().is_ok());
    }

    #[test]
    fn gamma_is_validated() {
        for gamma in [0.0, 1.5, -0.1, f64::NAN] {
            let p = NffcsParams {
                gamma,
                ..NffcsParams::default()
            };
            let e = p.try_build(TS).unwrap_err();
            assert!(
                matches!(
                    e,
                    Error::OutOfRange { field: "gamma", .. } | Error::NonFinite("gamma")
                ),
                "{e:?}"
            );
        }
        let p = NffcsParams {
            gamma: 1.0,
            ..NffcsParams::default()
        };
        assert!(p.try_build(TS).is_ok());
        let p = NffcsParams {
            ke: 0.0,
            ..NffcsParams::default()
        };
        crate::error::assert_out_of_range(p.try_build(TS), "ke");
        assert!(NffcsParams::default().try_build(0.0).is_err());
    }

    #[test]
    fn gamma_scales_and_set_config_carries_on() {
        let mut n = cb1();
        let ff = n.update(1.0, 0.0);
        let half = NffcsParams {
            gamma: 0.45,
            ..NffcsParams::default()
        }
        .try_build(TS)
        .unwrap();
        n.set_config(half);
        assert_eq!(n.output().to_bits(), ff.to_bits());
        let mut h = Nffcs::new(half, *cb1().model());
        assert!((h.update(1.0, 0.0) - ff / 2.0).abs() < 1e-17);
    }

    proptest! {
        #[test]
        fn output_is_finite_and_bounded(
            inputs in proptest::collection::vec(
                (crate::demo::any_rate(), prop_oneof![any::<f64>(), -5.0..5.0f64]), 1..200),
            gamma in 0.01..1.0f64, alpha in 0.01..1.0f64,
        ) {
            let cfg = NffcsParams { gamma, ke: 0.6, smoothing: SmoothingParams::Alpha(alpha) }
                .try_build(TS).unwrap();
            let model = StribeckParams::default().try_build().unwrap();
            let mut n = Nffcs::new(cfg, &model);
            // The output is a convex combination of the compensations asked
            // so far: bounded by the largest |gamma Tf / Ke| among them.
            let mut bound: f64 = 0.0;
            for (w, th) in inputs {
                let v = n.update(w, th);
                prop_assert!(v.is_finite());
                if w.is_finite() && th.is_finite() {
                    let tf_max = 0.06 + 0.02 * (w * core::f64::consts::PI / 180.0).abs();
                    bound = bound.max(gamma * tf_max / 0.6 * (1.0 + 1e-12));
                }
                prop_assert!(v.abs() <= bound, "{} > {}", v, bound);
            }
        }
    }
}
