//! The improved Stribeck model (Section II.A): a direction- and
//! position-dependent curve, one classic curve per sub-movement and a bias per
//! half-plane.

use super::{
    FrictionModel, StribeckConfig, StribeckParams, VelocityLoopModel, positive_direction, saturate,
};
use crate::error::Error;
use macro_rules_attribute::apply;

/// Half-plane of the gimbal position (Section IV.C): `theta <= 0` is the left
/// half-plane, `theta > 0` the right one. A NaN position counts as left.
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum HalfPlane {
    /// `theta <= 0`.
    Left,
    /// `theta > 0`.
    Right,
}

impl HalfPlane {
    /// The half-plane of position `theta` (any angle unit: only its sign matters).
    #[inline]
    pub fn of(theta: f64) -> HalfPlane {
        if theta > 0.0 {
            HalfPlane::Right
        } else {
            HalfPlane::Left
        }
    }
}

/// One of the four sub-movements of the improved Stribeck model (Section II.A):
/// direction of motion × half-plane of gimbal position.
///
/// Direction: negative iff `w < 0`; `w = 0` (and NaN) counts as positive. At
/// `w = 0` the choice does not change any torque (the Stribeck part vanishes
/// there and the bias depends on the half-plane only), it only decides which
/// curve reports `g(0)`.
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum SubMovement {
    /// Positive direction (left to right, `w >= 0`), left half-plane.
    PosLeft,
    /// Positive direction, right half-plane.
    PosRight,
    /// Negative direction (`w < 0`), left half-plane.
    NegLeft,
    /// Negative direction, right half-plane.
    NegRight,
}

impl SubMovement {
    /// All four, in the order of [`VelocityLoopModel::PARAMETER_NAMES`].
    pub const ALL: [SubMovement; 4] = [
        SubMovement::PosLeft,
        SubMovement::PosRight,
        SubMovement::NegLeft,
        SubMovement::NegRight,
    ];

    /// The sub-movement at rate `w` and position `theta` (any units: only signs matter).
    #[inline]
    pub fn of(w: f64, theta: f64) -> SubMovement {
        SubMovement::new(positive_direction(w), HalfPlane::of(theta))
    }

    /// The sub-movement of a direction (`positive`) and a half-plane.
    #[inline]
    pub fn new(positive: bool, half_plane: HalfPlane) -> SubMovement {
        match (positive, half_plane) {
            (true, HalfPlane::Left) => SubMovement::PosLeft,
            (true, HalfPlane::Right) => SubMovement::PosRight,
            (false, HalfPlane::Left) => SubMovement::NegLeft,
            (false, HalfPlane::Right) => SubMovement::NegRight,
        }
    }

    /// Whether the direction of motion is positive.
    pub fn is_positive(self) -> bool {
        matches!(self, SubMovement::PosLeft | SubMovement::PosRight)
    }

    /// The half-plane.
    pub fn half_plane(self) -> HalfPlane {
        match self {
            SubMovement::PosLeft | SubMovement::NegLeft => HalfPlane::Left,
            SubMovement::PosRight | SubMovement::NegRight => HalfPlane::Right,
        }
    }

    /// The name used in files and parameter names: `pos_left`, `pos_right`, `neg_left`, `neg_right`.
    pub fn name(self) -> &'static str {
        match self {
            SubMovement::PosLeft => "pos_left",
            SubMovement::PosRight => "pos_right",
            SubMovement::NegLeft => "neg_left",
            SubMovement::NegRight => "neg_right",
        }
    }

    /// Qualified field names of this sub-movement's Stribeck values.
    pub(super) fn field_names(self) -> &'static [&'static str; 5] {
        match self {
            SubMovement::PosLeft => &POS_LEFT_FIELDS,
            SubMovement::PosRight => &POS_RIGHT_FIELDS,
            SubMovement::NegLeft => &NEG_LEFT_FIELDS,
            SubMovement::NegRight => &NEG_RIGHT_FIELDS,
        }
    }
}

const fn five(start: usize) -> [&'static str; 5] {
    let n = &VelocityLoopModel::PARAMETER_NAMES;
    [
        n[start],
        n[start + 1],
        n[start + 2],
        n[start + 3],
        n[start + 4],
    ]
}
const POS_LEFT_FIELDS: [&str; 5] = five(2);
const POS_RIGHT_FIELDS: [&str; 5] = five(7);
const NEG_LEFT_FIELDS: [&str; 5] = five(12);
const NEG_RIGHT_FIELDS: [&str; 5] = five(17);

/// Settings of the improved Stribeck model (Section II.A):
///
/// ```text
/// Tf(w, theta) = Tf_i(w) + bias_h(theta),   i = SubMovement::of(w, theta),  h = HalfPlane::of(theta)
/// ```
///
/// one classic Stribeck curve per sub-movement (direction of motion ×
/// half-plane of gimbal position) plus a torque bias per half-plane, which
/// stands for the cable restraint and mass imbalance that make the half-planes
/// differ (over ±4 deg they act as a bias whose sign flips at `theta = 0`,
/// DESIGN.md §2a). The bias is a torque opposing the drive like friction: a
/// positive bias pushes towards negative rates.
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", serde(default))]
pub struct ImprovedStribeckParams {
    /// Positive direction, left half-plane.
    pub pos_left: StribeckParams,
    /// Positive direction, right half-plane.
    pub pos_right: StribeckParams,
    /// Negative direction, left half-plane.
    pub neg_left: StribeckParams,
    /// Negative direction, right half-plane.
    pub neg_right: StribeckParams,
    /// Torque bias in the left half-plane (`theta <= 0`), N m; finite, any sign.
    pub bias_left: f64,
    /// Torque bias in the right half-plane (`theta > 0`), N m; finite, any sign.
    pub bias_right: f64,
}

/// `uniform` and `stribeck` of a model that holds one curve per
/// sub-movement (`pos_left`, ..., `neg_right`) and a bias per half-plane.
macro_rules! curve_per_sub_movement {
    ($model:ident, $curve:ty, $uniform_doc:literal, $stribeck_doc:literal) => {
        #[doc = $uniform_doc]
        pub fn uniform(curve: $curve) -> Self {
            $model {
                pos_left: curve,
                pos_right: curve,
                neg_left: curve,
                neg_right: curve,
                bias_left: 0.0,
                bias_right: 0.0,
            }
        }

        #[doc = $stribeck_doc]
        #[inline]
        pub fn stribeck(&self, sub: SubMovement) -> &$curve {
            match sub {
                SubMovement::PosLeft => &self.pos_left,
                SubMovement::PosRight => &self.pos_right,
                SubMovement::NegLeft => &self.neg_left,
                SubMovement::NegRight => &self.neg_right,
            }
        }
    };
}

impl ImprovedStribeckParams {
    curve_per_sub_movement!(
        ImprovedStribeckParams,
        StribeckParams,
        "The same curve for all four sub-movements and no bias: the classic model.",
        "The settings of one sub-movement."
    );

    /// The model with each sub-movement's curve passed through `curve` and
    /// each half-plane's bias through `bias` (a friction level scaled, say).
    pub fn map(
        &self,
        curve: impl Fn(&StribeckParams) -> StribeckParams,
        bias: impl Fn(f64) -> f64,
    ) -> Self {
        ImprovedStribeckParams {
            pos_left: curve(&self.pos_left),
            pos_right: curve(&self.pos_right),
            neg_left: curve(&self.neg_left),
            neg_right: curve(&self.neg_right),
            bias_left: bias(self.bias_left),
            bias_right: bias(self.bias_right),
        }
    }

    /// Validates every curve and bias; errors name the field as
    /// `pos_left.coulomb`, ..., `bias_right`.
    pub fn try_build(&self) -> Result<ImprovedStribeckConfig, Error> {
        let build = |s: SubMovement| self.stribeck(s).build_named(s.field_names());
        Ok(ImprovedStribeckConfig {
            pos_left: build(SubMovement::PosLeft)?,
            pos_right: build(SubMovement::PosRight)?,
            neg_left: build(SubMovement::NegLeft)?,
            neg_right: build(SubMovement::NegRight)?,
            bias_left: BIAS_RANGE.check("bias_left", self.bias_left)?,
            bias_right: BIAS_RANGE.check("bias_right", self.bias_right)?,
        })
    }
}

/// Accepted torque biases `bias_left` and `bias_right`, N m.
pub const BIAS_RANGE: crate::Range = crate::Range::FINITE;

/// A validated improved Stribeck model; see [`ImprovedStribeckParams`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImprovedStribeckConfig {
    pos_left: StribeckConfig,
    pos_right: StribeckConfig,
    neg_left: StribeckConfig,
    neg_right: StribeckConfig,
    bias_left: f64,
    bias_right: f64,
}

impl ImprovedStribeckConfig {
    curve_per_sub_movement!(
        ImprovedStribeckConfig,
        StribeckConfig,
        "The classic curve for every sub-movement, no bias.",
        "The curve of one sub-movement."
    );

    /// The curve in force at rate `w` and position `theta`.
    #[inline]
    pub fn select(&self, w: f64, theta: f64) -> &StribeckConfig {
        self.stribeck(SubMovement::of(w, theta))
    }

    /// The torque bias of a half-plane, N m.
    #[inline]
    pub fn bias(&self, half_plane: HalfPlane) -> f64 {
        match half_plane {
            HalfPlane::Left => self.bias_left,
            HalfPlane::Right => self.bias_right,
        }
    }

    /// `Tf(w, theta) = Tf_i(w) + bias_h(theta)`, N m; see [`ImprovedStribeckParams`].
    ///
    /// A non-finite `w` gives the bias alone; a NaN `theta` counts as left.
    #[inline]
    pub fn torque(&self, w: f64, theta: f64) -> f64 {
        let half = HalfPlane::of(theta);
        let curve = self.stribeck(SubMovement::new(positive_direction(w), half));
        saturate(curve.torque(w) + self.bias(half))
    }

    /// The settings this model was built from.
    pub fn params(&self) -> ImprovedStribeckParams {
        ImprovedStribeckParams {
            pos_left: self.pos_left.params(),
            pos_right: self.pos_right.params(),
            neg_left: self.neg_left.params(),
            neg_right: self.neg_right.params(),
            bias_left: self.bias_left,
            bias_right: self.bias_right,
        }
    }
}

impl FrictionModel for ImprovedStribeckConfig {
    #[inline]
    fn torque(&self, w: f64, theta: f64) -> f64 {
        ImprovedStribeckConfig::torque(self, w, theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::friction::fixtures::*;

    #[test]
    fn map_passes_each_sub_movement_and_each_bias_through_once() {
        let p = ImprovedStribeckParams {
            bias_left: 0.25,
            bias_right: -0.5,
            ..quadrants()
        };
        let m = p.map(
            |c| StribeckParams {
                coulomb: c.coulomb + 1.0,
                ..*c
            },
            |b| 2.0 * b,
        );
        for sub in [
            SubMovement::PosLeft,
            SubMovement::PosRight,
            SubMovement::NegLeft,
            SubMovement::NegRight,
        ] {
            let (before, after) = (p.stribeck(sub), m.stribeck(sub));
            assert_eq!(after.coulomb.to_bits(), (before.coulomb + 1.0).to_bits());
            assert_eq!(
                after.static_friction.to_bits(),
                before.static_friction.to_bits()
            );
        }
        assert_eq!(m.bias_left.to_bits(), 0.5f64.to_bits());
        assert_eq!(m.bias_right.to_bits(), (-1.0f64).to_bits());
    }

    #[test]
    fn section2a_improved_stribeck_picks_the_sub_movement_of_each_quadrant() {
        let p = quadrants();
        let f = p.try_build().unwrap();
        // (w, theta) -> expected sub-movement; theta = 0 is left, w = 0 is positive.
        let cases = [
            (0.5, -0.01, SubMovement::PosLeft),
            (0.5, 0.0, SubMovement::PosLeft),
            (0.5, 0.02, SubMovement::PosRight),
            (-0.5, -0.03, SubMovement::NegLeft),
            (-0.5, 0.0, SubMovement::NegLeft),
            (-0.5, 0.01, SubMovement::NegRight),
            (0.0, 0.01, SubMovement::PosRight),
        ];
        for (w, theta, sub) in cases {
            assert_eq!(SubMovement::of(w, theta), sub);
            assert_eq!(SubMovement::new(sub.is_positive(), sub.half_plane()), sub);
            let c = f.stribeck(sub);
            assert_eq!(f.select(w, theta), c);
            let bias = if theta > 0.0 { -0.003 } else { 0.005 };
            let expected = c.torque(w) + bias;
            assert!((f.torque(w, theta) - expected).abs() < 1e-16, "{sub:?}");
            // At |w| = 0.5 every curve is at Tc + B w: check the quadrant's own Tc.
            if w != 0.0 {
                let sp = p.stribeck(sub);
                let tcbw = w.signum() * sp.coulomb + sp.viscous * w + bias;
                assert!((f.torque(w, theta) - tcbw).abs() < 1e-12, "{sub:?}");
            }
        }
        // Names and order.
        let names: Vec<&str> = SubMovement::ALL.iter().map(|s| s.name()).collect();
        assert_eq!(names, ["pos_left", "pos_right", "neg_left", "neg_right"]);
    }

    #[test]
    fn section2a_bias_flips_with_the_half_plane() {
        let f = quadrants().try_build().unwrap();
        // At rest only the bias acts.
        assert!((f.torque(0.0, -0.05) - 0.005).abs() < 1e-18);
        assert!((f.torque(0.0, 0.0) - 0.005).abs() < 1e-18);
        assert!((f.torque(0.0, 1e-9) + 0.003).abs() < 1e-18);
        assert!((f.torque(f64::NAN, f64::NAN) - 0.005).abs() < 1e-18);
        assert!((f.bias(HalfPlane::of(0.1)) + 0.003).abs() < 1e-18);
        // Uniform model = classic model.
        let u = ImprovedStribeckParams::uniform(StribeckParams::default())
            .try_build()
            .unwrap();
        for (w, th) in [(0.003, -1.0), (-0.02, 1.0), (0.0, 0.0)] {
            assert_eq!(u.torque(w, th).to_bits(), cb1().torque(w).to_bits());
        }
        assert_eq!(u, ImprovedStribeckConfig::uniform(cb1()));
        assert_eq!(cb1(), StribeckConfig::default());
    }
}
