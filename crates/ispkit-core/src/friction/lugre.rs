//! The LuGre dynamic friction model, which gives the simulated plant a
//! well-posed friction near zero velocity (DESIGN.md §2a).

use super::{HalfPlane, ImprovedStribeckConfig, StribeckConfig, SubMovement, positive_direction};
use crate::error::{Error, Range};
use crate::math::{exp, signum0};
use crate::status::Status;
use macro_rules_attribute::apply;

/// A steady-state friction curve as [`LuGre`] needs it: at rate `w` (rad/s)
/// and position `theta` (rad), the Stribeck curve in force and an additive
/// torque bias (N m).
pub trait StribeckCurve {
    /// The curve in force and the bias at `(w, theta)`.
    fn select(&self, w: f64, theta: f64) -> (&StribeckConfig, f64);
}

impl StribeckCurve for StribeckConfig {
    #[inline]
    fn select(&self, _w: f64, _theta: f64) -> (&StribeckConfig, f64) {
        (self, 0.0)
    }
}

impl StribeckCurve for ImprovedStribeckConfig {
    #[inline]
    fn select(&self, w: f64, theta: f64) -> (&StribeckConfig, f64) {
        let half = HalfPlane::of(theta);
        (
            self.stribeck(SubMovement::new(positive_direction(w), half)),
            self.bias(half),
        )
    }
}

/// Settings of the LuGre dynamic friction model (Canudas de Wit et al. 1995;
/// Astrom & Canudas de Wit 2008), with bristle deflection `z` (rad):
///
/// ```text
/// dz/dt = w - sigma0 |w| z / g(w)
/// T     = sigma0 z + sigma1 dz/dt + sigma2 w
/// ```
///
/// `g` and `sigma2` come from a Stribeck curve (its [`magnitude`](StribeckConfig::magnitude)
/// and [`viscous`](StribeckConfig::viscous) coefficient), so in steady sliding,
/// `z = g(w) sgn(w) / sigma0`, the torque equals the Stribeck curve exactly.
///
/// `g / sigma0` is the presliding displacement: the elastic travel before
/// breakaway, typically 1e-5 to 1e-4 rad (DESIGN.md §2a), so choose
/// `sigma0 ≈ Ts / (1e-5..1e-4 rad)`. The bristle state is stiff (time constant
/// `g / (sigma0 |w|)`); [`LuGreConfig::z_step`] is exact for `w` held and
/// stable at any step size.
///
/// Passivity caveat: the map from `w` to `T` is dissipative only if the
/// micro-damping `sigma1` is small enough against `sigma2` and the Stribeck
/// drop `Ts - Tc` (Barabanov & Ortega 2000; Astrom & Canudas de Wit 2008);
/// a large `sigma1` can make the model generate energy and cause spurious
/// oscillations. `sigma1 = 0` is always safe.
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", serde(default))]
pub struct LuGreParams {
    /// Bristle stiffness `sigma0`, N m/rad; `> 0`.
    pub stiffness: f64,
    /// Bristle (micro-)damping `sigma1`, N m s/rad; `>= 0`.
    pub damping: f64,
}

impl Default for LuGreParams {
    /// `sigma0 = 1000 N m/rad` (presliding 4e-5 to 6e-5 rad with CB-1's
    /// friction), `sigma1 = 0`.
    fn default() -> Self {
        LuGreParams {
            stiffness: 1000.0,
            damping: 0.0,
        }
    }
}

/// Accepted bristle `stiffness`.
pub const STIFFNESS_RANGE: Range = Range::POSITIVE;
/// Accepted bristle `damping`.
pub const DAMPING_RANGE: Range = Range::NON_NEGATIVE;

impl LuGreParams {
    /// Validates the settings.
    pub fn try_build(&self) -> Result<LuGreConfig, Error> {
        // An open 0 refuses subnormals too: 1/sigma0 would overflow.
        let sigma0 = STIFFNESS_RANGE.check("stiffness", self.stiffness)?;
        Ok(LuGreConfig {
            sigma0,
            sigma1: DAMPING_RANGE.check("damping", self.damping)?,
            inv_sigma0: 1.0 / sigma0,
        })
    }
}

/// Validated LuGre coefficients and the primitives a simulator needs, generic
/// over the curve `g`; see [`LuGreParams`].
///
/// Guard: a `g` that is not strictly positive and finite (for example
/// `Tc = Ts = 0`) means bristles that carry no load: [`z_rate`](Self::z_rate)
/// is 0, [`z_step`](Self::z_step) returns `z = 0` and
/// [`torque`](Self::torque) is the viscous part `sigma2 w` alone, the limit
/// `g -> 0+` of steady sliding. No division by zero happens.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LuGreConfig {
    sigma0: f64,
    sigma1: f64,
    inv_sigma0: f64,
}

/// Whether `g` is a usable bristle strength.
#[inline]
fn load_bearing(g: f64) -> bool {
    g > 0.0 && g <= f64::MAX
}

impl LuGreConfig {
    /// Bristle stiffness `sigma0`, N m/rad.
    pub fn stiffness(&self) -> f64 {
        self.sigma0
    }

    /// Bristle damping `sigma1`, N m s/rad.
    pub fn damping(&self) -> f64 {
        self.sigma1
    }

    /// Presliding displacement `g / sigma0`, rad.
    pub fn presliding(&self, g: f64) -> f64 {
        g * self.inv_sigma0
    }

    /// Steady-state deflection `z_ss = g sgn(w) / sigma0`, rad (0 at `w = 0`).
    #[inline]
    pub fn steady_state(&self, g: f64, w: f64) -> f64 {
        if load_bearing(g) {
            signum0(w) * g * self.inv_sigma0
        } else {
            0.0
        }
    }

    /// `dz/dt = w - sigma0 |w| z / g`, rad/s, for curve value `g` (N m),
    /// deflection `z` (rad) and rate `w` (rad/s).
    #[inline]
    pub fn z_rate(&self, g: f64, z: f64, w: f64) -> f64 {
        if !load_bearing(g) {
            return 0.0;
        }
        // sigma0 z / g is O(1) on the reachable set: no overflow for large w.
        w - w.abs() * (self.sigma0 * z / g)
    }

    /// `T = sigma0 z + sigma1 dz/dt + viscous w`, N m.
    #[inline]
    pub fn torque(&self, g: f64, viscous: f64, z: f64, w: f64) -> f64 {
        if !load_bearing(g) {
            return viscous * w;
        }
        self.sigma0 * z + self.sigma1 * self.z_rate(g, z, w) + viscous * w
    }

    /// Deflection after `h` seconds at constant rate `w`, exactly:
    ///
    /// ```text
    /// z(h) = z_ss + (z - z_ss) exp(-sigma0 |w| h / g),   z_ss = g sgn(w) / sigma0
    /// ```
    ///
    /// Stable at any `h`: the result lies between `z` and `z_ss`, so `|z|`
    /// never grows beyond `max(|z|, g / sigma0)`. At `w = 0`, for a non-finite
    /// `w` and for `h <= 0` (or NaN) `z` stays; a non-finite `z` is taken as 0.
    #[inline]
    pub fn z_step(&self, g: f64, z: f64, w: f64, h: f64) -> f64 {
        if !load_bearing(g) {
            return 0.0;
        }
        let z = if z.is_finite() { z } else { 0.0 };
        if h.is_nan() || h <= 0.0 || !w.is_finite() || w == 0.0 {
            return z;
        }
        let z_ss = signum0(w) * g * self.inv_sigma0;
        z_ss + (z - z_ss) * exp(-(self.sigma0 * w.abs() * h / g))
    }
}

/// LuGre friction with its bristle state, over a curve `C` (a
/// [`StribeckConfig`], or an [`ImprovedStribeckConfig`] that uses the
/// position): `update(w, theta, h)` advances `z` exactly over `h` seconds at
/// rate `w` and returns the torque `T + bias(theta)` at the end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LuGre<C: StribeckCurve = StribeckConfig> {
    config: LuGreConfig,
    curve: C,
    z: f64,
    torque: f64,
    status: Status,
}

impl<C: StribeckCurve> LuGre<C> {
    /// Bristles at rest (`z = 0`).
    pub fn new(config: LuGreConfig, curve: C) -> Self {
        LuGre {
            config,
            curve,
            z: 0.0,
            torque: 0.0,
            status: Status::OK,
        }
    }

    /// Advances over `h` s at rate `w` (rad/s) and position `theta` (rad);
    /// returns the friction torque, N m.
    ///
    /// A non-finite `w`, `theta` or `h` holds `z` and returns the last torque
    /// with [`Status::NON_FINITE_INPUT`]; a torque that would not be finite
    /// does the same with [`Status::NON_FINITE_RESULT`]. `h <= 0` leaves `z`
    /// where it is.
    #[inline]
    pub fn update(&mut self, w: f64, theta: f64, h: f64) -> f64 {
        if !(w.is_finite() && theta.is_finite() && h.is_finite()) {
            self.status = Status::NON_FINITE_INPUT;
            return self.torque;
        }
        let (curve, bias) = self.curve.select(w, theta);
        let g = curve.magnitude(w);
        let z = self.config.z_step(g, self.z, w, h);
        let t = self.config.torque(g, curve.viscous(), z, w) + bias;
        if !t.is_finite() {
            self.status = Status::NON_FINITE_RESULT;
            return self.torque;
        }
        self.z = z;
        self.torque = t;
        self.status = Status::OK;
        t
    }

    /// Bristles back to rest.
    pub fn reset(&mut self) {
        self.z = 0.0;
        self.torque = 0.0;
        self.status = Status::OK;
    }

    /// Bristle deflection `z`, rad.
    pub fn z(&self) -> f64 {
        self.z
    }

    /// The last torque, N m.
    pub fn output(&self) -> f64 {
        self.torque
    }

    /// The LuGre coefficients.
    pub fn config(&self) -> &LuGreConfig {
        &self.config
    }

    /// The steady-state curve.
    pub fn curve(&self) -> &C {
        &self.curve
    }

    /// Flags of the last update.
    pub fn status(&self) -> Status {
        self.status
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::friction::fixtures::*;
    use proptest::prelude::*;

    fn lugre_cb1() -> LuGre {
        LuGre::new(
            LuGreParams {
                stiffness: 1000.0,
                damping: 0.05,
            }
            .try_build()
            .unwrap(),
            cb1(),
        )
    }

    #[test]
    fn lugre_steady_state_equals_the_stribeck_curve() {
        for w in [1e-4, -1e-4, 3e-3, -3e-3, 0.01, -0.01, 0.2, -0.2, 5.0, -5.0] {
            let mut l = lugre_cb1();
            let mut t = 0.0;
            for _ in 0..20_000 {
                t = l.update(w, 0.0, 1e-3);
            }
            assert!((t - cb1().torque(w)).abs() < 1e-12, "w = {w}: {t}");
            let z_ss = cb1().magnitude(w) * w.signum() / 1000.0;
            assert!((l.z() - z_ss).abs() < 1e-15);
        }
        // Improved curve: steady state = improved Stribeck, bias included.
        let f = quadrants().try_build().unwrap();
        let cfg = LuGreParams::default().try_build().unwrap();
        for (w, th) in [(0.004, -0.01), (0.004, 0.01), (-0.03, -0.01), (-0.03, 0.02)] {
            let mut l = LuGre::new(cfg, f);
            let mut t = 0.0;
            for _ in 0..5_000 {
                t = l.update(w, th, 1e-2);
            }
            assert!((t - f.torque(w, th)).abs() < 1e-12, "({w}, {th})");
        }
    }

    #[test]
    fn lugre_exact_step_agrees_with_fine_euler() {
        let cfg = LuGreParams::default().try_build().unwrap();
        let g = cb1().magnitude(0.004);
        for (z0, w) in [(0.0, 0.004), (3e-5, -0.004), (-5e-5, 0.004)] {
            let h = 1e-3;
            let exact = cfg.z_step(g, z0, w, h);
            let n = 100_000;
            let mut z = z0;
            for _ in 0..n {
                z += h / n as f64 * cfg.z_rate(g, z, w);
            }
            // Euler's global error is about (rate h / 2n) |dz|, 1e-12 here.
            assert!((exact - z).abs() < 1e-6 * g / 1000.0, "{exact} vs {z}");
        }
        // w = 0: z stays; h <= 0: z stays.
        assert_eq!(cfg.z_step(g, 2e-5, 0.0, 1.0).to_bits(), 2e-5f64.to_bits());
        assert_eq!(cfg.z_step(g, 2e-5, 1.0, -1.0).to_bits(), 2e-5f64.to_bits());
        assert_eq!(
            cfg.z_step(g, 2e-5, 1.0, f64::NAN).to_bits(),
            2e-5f64.to_bits()
        );
    }

    #[test]
    fn lugre_presliding_is_a_spring() {
        // Short motion from rest: z ≈ w t, T ≈ sigma0 w t + (sigma1 + B) w.
        let mut l = lugre_cb1();
        let (w, t) = (1e-4, 1e-3);
        let tq = l.update(w, 0.0, t);
        let spring = 1000.0 * w * t + (0.05 + 0.02) * w;
        assert!((tq - spring).abs() < 2e-3 * spring, "{tq} vs {spring}");
        assert!(l.config().presliding(0.06) > 1e-5 && l.config().presliding(0.06) < 1e-4);
        l.reset();
        assert!(l.z() == 0.0 && l.output() == 0.0);
    }

    #[test]
    fn lugre_without_strength_is_viscous_only() {
        let f = curve(0.0, 0.0, 0.01, 2.0, 0.02).try_build().unwrap();
        let cfg = LuGreParams::default().try_build().unwrap();
        let mut l = LuGre::new(cfg, f);
        for w in [0.0, 0.1, -0.3] {
            let t = l.update(w, 0.0, 1e-3);
            assert!((t - 0.02 * w).abs() < 1e-18);
            assert!(l.z() == 0.0);
        }
        assert!(cfg.z_rate(0.0, 1.0, 1.0) == 0.0);
        assert!(cfg.z_rate(f64::NAN, 1.0, 1.0) == 0.0);
        assert!((cfg.torque(-1.0, 0.02, 1.0, 2.0) - 0.04).abs() < 1e-18);
        assert!(cfg.z_step(0.0, 1.0, 1.0, 1.0) == 0.0);
    }

    #[test]
    fn lugre_holds_on_non_finite_input() {
        let mut l = lugre_cb1();
        let t = l.update(0.01, 0.0, 1e-3);
        let z = l.z();
        for (w, th, h) in [
            (f64::NAN, 0.0, 1e-3),
            (0.1, f64::INFINITY, 1e-3),
            (0.1, 0.0, f64::NAN),
        ] {
            assert_eq!(l.update(w, th, h).to_bits(), t.to_bits());
            assert!(l.status().contains(Status::NON_FINITE_INPUT));
            assert_eq!(l.z().to_bits(), z.to_bits());
        }
        assert!(
            LuGreParams {
                stiffness: 0.0,
                damping: 0.0
            }
            .try_build()
            .is_err()
        );
        assert!(matches!(
            LuGreParams {
                stiffness: 1.0,
                damping: -1.0
            }
            .try_build(),
            Err(Error::OutOfRange {
                field: "damping",
                ..
            })
        ));
    }

    proptest! {
        #[test]
        fn lugre_z_is_bounded_at_any_step_size(
            p in any_curve(),
            sigma0 in 1.0..1e6f64,
            steps in proptest::collection::vec((-10.0..10.0f64, prop_oneof![0.0..1e-3f64, 0.0..1e6f64]), 1..100),
        ) {
            let f = p.try_build().unwrap();
            let cfg = LuGreParams { stiffness: sigma0, damping: 0.0 }.try_build().unwrap();
            let mut l = LuGre::new(cfg, f);
            let bound = f.max_magnitude() / sigma0 * (1.0 + 1e-12);
            for (w, h) in steps {
                l.update(w, 0.0, h);
                prop_assert!(l.z().abs() <= bound, "z = {} > {}", l.z(), bound);
                // From rest at constant w: within this w's own g / sigma0.
                let z = cfg.z_step(f.magnitude(w), 0.0, w, h);
                prop_assert!(z.abs() <= f.magnitude(w) / sigma0 * (1.0 + 1e-12));
            }
        }
    }
}
