//! Kinematics of the two-axis four-gimbal platform (Section IV.B, Figs. 6-7).
//!
//! From the outside in: carrier `B`, outer azimuth gimbal OAG (`A`, about
//! `z_B`), outer elevation gimbal OEG (`E`, about `y_A`), inner elevation
//! gimbal IEG (`e`, about `y_E`) and inner azimuth gimbal IAG (`a`, about
//! `z_e`). Every rate is a vector of inertial angular velocity expressed in the
//! frame of its body, Eq. (14):
//!
//! ```text
//! w_A = T_BA w_B + [0 0 dth_A]^T      w_E = T_AE w_A + [0 dth_E 0]^T
//! w_e = T_Ee w_E + [0 dth_e 0]^T      w_a = T_ea w_e + [0 0 dth_a]^T
//! ```
//!
//! Units: angles in rad; rates in any one unit (rad/s or deg/s), since every
//! formula here is linear in the rates. The functions are pure: a non-finite
//! argument gives a non-finite result (they are not real-time blocks; the
//! [`observer`](crate::observer) is).

use crate::math::{cos, sin};

/// A vector `[x, y, z]` in one gimbal frame.
pub type Vec3 = [f64; 3];
/// A 3x3 matrix, row-major: `m[row][column]`.
pub type Mat3 = [[f64; 3]; 3];

#[inline]
fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline]
fn transpose(m: Mat3) -> Mat3 {
    [
        [m[0][0], m[1][0], m[2][0]],
        [m[0][1], m[1][1], m[2][1]],
        [m[0][2], m[1][2], m[2][2]],
    ]
}

#[inline]
fn mat_vec(m: Mat3, v: Vec3) -> Vec3 {
    m.map(|row| dot(row, v))
}

#[inline]
fn mat_mul(a: Mat3, b: Mat3) -> Mat3 {
    let bt = transpose(b);
    a.map(|row| bt.map(|col| dot(row, col)))
}

/// Frame change for a rotation by `theta` (rad) about `z` (form of `T_BA`, `T_ea`).
#[inline]
fn frame_z(theta: f64) -> Mat3 {
    let (c, s) = (cos(theta), sin(theta));
    [[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]
}

/// Frame change for a rotation by `theta` (rad) about `y` (form of `T_AE`, `T_Ee`).
#[inline]
fn frame_y(theta: f64) -> Mat3 {
    let (c, s) = (cos(theta), sin(theta));
    [[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]]
}

/// Eq. (15): `T_BA`, carrier frame to OAG frame; `theta_big_a` = θA (rad), OAG about `z`.
///
/// `[[cos θA, sin θA, 0], [-sin θA, cos θA, 0], [0, 0, 1]]`.
pub fn t_ba(theta_big_a: f64) -> Mat3 {
    frame_z(theta_big_a)
}

/// Eq. (15): `T_AE`, OAG frame to OEG frame; `theta_big_e` = θE (rad), OEG about `y`.
///
/// `[[cos θE, 0, -sin θE], [0, 1, 0], [sin θE, 0, cos θE]]`.
pub fn t_ae(theta_big_e: f64) -> Mat3 {
    frame_y(theta_big_e)
}

/// Eq. (15): `T_Ee`, OEG frame to IEG frame; `theta_e` = θe (rad), IEG about `y`.
///
/// `[[cos θe, 0, -sin θe], [0, 1, 0], [sin θe, 0, cos θe]]`.
pub fn t_ee(theta_e: f64) -> Mat3 {
    frame_y(theta_e)
}

/// Eq. (15): `T_ea`, IEG frame to IAG frame; `theta_a` = θa (rad), IAG about `z`.
///
/// `[[cos θa, sin θa, 0], [-sin θa, cos θa, 0], [0, 0, 1]]`.
pub fn t_ea(theta_a: f64) -> Mat3 {
    frame_z(theta_a)
}

/// Gimbal angles, rad: each gimbal relative to the next one outward.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct GimbalAngles {
    /// θA, outer azimuth gimbal about `z_B`, rad.
    pub oag: f64,
    /// θE, outer elevation gimbal about `y_A`, rad.
    pub oeg: f64,
    /// θe, inner elevation gimbal about `y_E`, rad.
    pub ieg: f64,
    /// θa, inner azimuth gimbal about `z_e`, rad.
    pub iag: f64,
}

/// Gimbal rates (time derivatives of [`GimbalAngles`]), in the unit of the carrier rate.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct GimbalRates {
    /// dθA/dt, outer azimuth gimbal relative to the carrier.
    pub oag: f64,
    /// dθE/dt, outer elevation gimbal relative to the OAG.
    pub oeg: f64,
    /// dθe/dt, inner elevation gimbal relative to the OEG.
    pub ieg: f64,
    /// dθa/dt, inner azimuth gimbal relative to the IEG (the resolver rate ŵ2).
    pub iag: f64,
}

/// Inertial angular velocity of every body, each in its own frame (Eq. (14)).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChainRates {
    /// `w_A`, OAG.
    pub oag: Vec3,
    /// `w_E`, OEG.
    pub oeg: Vec3,
    /// `w_e`, IEG.
    pub ieg: Vec3,
    /// `w_a`, IAG (carries the optical payload; `w_a[2]` is the gyro's `w1`).
    pub iag: Vec3,
}

/// Eq. (14), step by step: the inertial rate of each gimbal from the carrier's
/// rate `carrier` = `w_B` (carrier frame) and the gimbal angles and rates.
pub fn chain_rates(carrier: Vec3, angles: &GimbalAngles, rates: &GimbalRates) -> ChainRates {
    let oag = add(mat_vec(t_ba(angles.oag), carrier), [0.0, 0.0, rates.oag]);
    let oeg = add(mat_vec(t_ae(angles.oeg), oag), [0.0, rates.oeg, 0.0]);
    let ieg = add(mat_vec(t_ee(angles.ieg), oeg), [0.0, rates.ieg, 0.0]);
    let iag = add(mat_vec(t_ea(angles.iag), ieg), [0.0, 0.0, rates.iag]);
    ChainRates { oag, oeg, ieg, iag }
}

/// Eq. (16): the IAG's inertial rate `w_a` (IAG frame), all three components,
/// as the sum of the carrier's and each gimbal's contribution:
///
/// ```text
/// w_a = T_ea T_Ee T_AE T_BA w_B + T_ea T_Ee T_AE [0 0 dth_A]^T
///     + T_ea T_Ee [0 dth_E 0]^T + T_ea [0 dth_e 0]^T + [0 0 dth_a]^T
/// ```
///
/// Equal to `chain_rates(..).iag` (Eq. (14)) up to rounding.
pub fn iag_inertial_rate(carrier: Vec3, angles: &GimbalAngles, rates: &GimbalRates) -> Vec3 {
    let m_ea = t_ea(angles.iag);
    let m_eae = mat_mul(m_ea, t_ee(angles.ieg));
    let m_eaea = mat_mul(m_eae, t_ae(angles.oeg));
    let m_all = mat_mul(m_eaea, t_ba(angles.oag));
    let mut w = mat_vec(m_all, carrier);
    w = add(w, mat_vec(m_eaea, [0.0, 0.0, rates.oag]));
    w = add(w, mat_vec(m_eae, [0.0, rates.oeg, 0.0]));
    w = add(w, mat_vec(m_ea, [0.0, rates.ieg, 0.0]));
    add(w, [0.0, 0.0, rates.iag])
}

/// The factor `cos θe cos θE - sin θe sin θE` (= `cos(θe + θE)`) of Eqs. (17)-(18):
/// how much of an azimuth rate about `z_A` reaches the IAG's azimuth axis.
/// `theta_e` = θe (IEG), `theta_big_e` = θE (OEG), rad.
#[inline]
pub fn azimuth_coupling(theta_e: f64, theta_big_e: f64) -> f64 {
    cos(theta_e) * cos(theta_big_e) - sin(theta_e) * sin(theta_big_e)
}

/// Eq. (17): the azimuth (`z_a`) component of the IAG's inertial rate, the gyro's `w1`:
///
/// ```text
/// w1 = (w_Bx cos θA + w_By sin θA)(sin θe cos θE + cos θe sin θE)
///    + (w_Bz + dθA)(cos θe cos θE - sin θe sin θE) + dθa
/// ```
///
/// with `w_Bz` the carrier's azimuth turbulence `w` and `dθa` the resolver rate ŵ2.
///
/// This is exactly component `z` of Eq. (16) for every θa and every gimbal
/// rate, not an approximation: `T_ea` is a rotation about `z`, so it leaves
/// `z` components unchanged; `T_Ee T_AE` is one rotation about `y` by
/// `θe + θE`, whose bottom row is `[sin(θe+θE), 0, cos(θe+θE)]`; and the
/// elevation rates `dθE`, `dθe` lie along `y`, which that row ignores. So
/// `w1` depends neither on θa, nor on `dθE`, `dθe`, nor on the `y`
/// component of `T_BA w_B`. The printed equation agrees with this term by term.
pub fn azimuth_rate_eq17(carrier: Vec3, angles: &GimbalAngles, rates: &GimbalRates) -> f64 {
    let (se, ce) = (sin(angles.ieg), cos(angles.ieg));
    let (s_e, c_e) = (sin(angles.oeg), cos(angles.oeg));
    (carrier[0] * cos(angles.oag) + carrier[1] * sin(angles.oag)) * (se * c_e + ce * s_e)
        + (carrier[2] + rates.oag) * azimuth_coupling(angles.ieg, angles.oeg)
        + rates.iag
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::deg_to_rad;
    use proptest::prelude::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    fn vec_close(a: Vec3, b: Vec3, tol: f64) -> bool {
        a.iter().zip(b.iter()).all(|(x, y)| close(*x, *y, tol))
    }

    fn mat_close(a: Mat3, b: Mat3, tol: f64) -> bool {
        a.iter()
            .flatten()
            .zip(b.iter().flatten())
            .all(|(x, y)| close(*x, *y, tol))
    }

    fn det(m: Mat3) -> f64 {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    }

    const I3: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

    #[test]
    fn eq15_matrices_hand_values_at_30_and_90_degrees() {
        let (h, r) = (0.5, 3f64.sqrt() / 2.0);
        let z30 = [[r, h, 0.0], [-h, r, 0.0], [0.0, 0.0, 1.0]];
        let y30 = [[r, 0.0, -h], [0.0, 1.0, 0.0], [h, 0.0, r]];
        let a = deg_to_rad(30.0);
        assert!(mat_close(t_ba(a), z30, 1e-15));
        assert!(mat_close(t_ea(a), z30, 1e-15));
        assert!(mat_close(t_ae(a), y30, 1e-15));
        assert!(mat_close(t_ee(a), y30, 1e-15));
        let b = deg_to_rad(90.0);
        let z90 = [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
        let y90 = [[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]];
        assert!(mat_close(t_ba(b), z90, 1e-15));
        assert!(mat_close(t_ea(b), z90, 1e-15));
        assert!(mat_close(t_ae(b), y90, 1e-15));
        assert!(mat_close(t_ee(b), y90, 1e-15));
        // The carrier's x axis seen from an OAG turned by 90 deg points along -y_A.
        let v = mat_vec(t_ba(b), [1.0, 0.0, 0.0]);
        assert!(close(v[0], 0.0, 1e-15) && close(v[1], -1.0, 1e-15) && close(v[2], 0.0, 0.0));
    }

    #[test]
    fn eq14_chain_hand_computed() {
        // All angles 0: rates simply add along their axes.
        let rates = GimbalRates {
            oag: 1.0,
            oeg: 2.0,
            ieg: 3.0,
            iag: 4.0,
        };
        let c = chain_rates([0.5, 0.25, 0.125], &GimbalAngles::default(), &rates);
        assert!(vec_close(c.oag, [0.5, 0.25, 1.125], 0.0));
        assert!(vec_close(c.oeg, [0.5, 2.25, 1.125], 0.0));
        assert!(vec_close(c.ieg, [0.5, 5.25, 1.125], 0.0));
        assert!(vec_close(c.iag, [0.5, 5.25, 5.125], 0.0));
        // OEG at 90 deg: the OAG's azimuth rate appears along x_E.
        let angles = GimbalAngles {
            oeg: deg_to_rad(90.0),
            ..GimbalAngles::default()
        };
        let rates = GimbalRates {
            oag: 1.0,
            ..GimbalRates::default()
        };
        let c = chain_rates([0.0; 3], &angles, &rates);
        assert!(close(c.oeg[0], -1.0, 1e-15) && close(c.oeg[2], 0.0, 1e-15));
        assert!(close(c.iag[2], 0.0, 1e-15));
    }

    #[test]
    fn eq16_closed_form_equals_eq14_chain() {
        let angles = GimbalAngles {
            oag: 0.3,
            oeg: -0.7,
            ieg: 1.1,
            iag: 2.5,
        };
        let rates = GimbalRates {
            oag: 0.4,
            oeg: -1.3,
            ieg: 0.9,
            iag: -0.2,
        };
        let w_b = [0.8, -0.6, 1.7];
        let a = iag_inertial_rate(w_b, &angles, &rates);
        let b = chain_rates(w_b, &angles, &rates).iag;
        assert!(vec_close(a, b, 1e-14));
    }

    #[test]
    fn eq17_hand_computed_still_carrier_in_x_y() {
        // w_B = [0, 0, w]: w1 = (w + dθA) cos(θe + θE) + dθa.
        let angles = GimbalAngles {
            oag: 0.2,
            oeg: deg_to_rad(20.0),
            ieg: deg_to_rad(10.0),
            iag: 1.0,
        };
        let rates = GimbalRates {
            oag: 0.5,
            oeg: 7.0,
            ieg: -3.0,
            iag: 0.25,
        };
        let w1 = azimuth_rate_eq17([0.0, 0.0, 2.0], &angles, &rates);
        let expected = 2.5 * deg_to_rad(30.0).cos() + 0.25;
        assert!(close(w1, expected, 1e-15));
        assert!(close(
            azimuth_coupling(angles.ieg, angles.oeg),
            deg_to_rad(30.0).cos(),
            1e-15
        ));
    }

    #[test]
    fn eq15_orthonormal_with_unit_determinant() {
        for theta in [
            -3.0,
            -1.0,
            0.0,
            0.4,
            core::f64::consts::FRAC_PI_2,
            2.9,
            10.0,
        ] {
            for m in [t_ba(theta), t_ae(theta), t_ee(theta), t_ea(theta)] {
                assert!(mat_close(mat_mul(m, transpose(m)), I3, 1e-15));
                assert!(close(det(m), 1.0, 1e-15));
            }
        }
    }

    proptest! {
        #[test]
        fn eq15_orthonormal_for_any_angle(theta in -10.0..10.0f64) {
            for m in [t_ba(theta), t_ae(theta), t_ee(theta), t_ea(theta)] {
                prop_assert!(mat_close(mat_mul(m, transpose(m)), I3, 1e-15));
                prop_assert!(close(det(m), 1.0, 1e-15));
            }
        }

        #[test]
        fn eq16_equals_eq14_and_eq17_is_its_z_component(
            a in prop::array::uniform4(-7.0..7.0f64),
            r in prop::array::uniform4(-50.0..50.0f64),
            w_b in prop::array::uniform3(-50.0..50.0f64),
        ) {
            let angles = GimbalAngles { oag: a[0], oeg: a[1], ieg: a[2], iag: a[3] };
            let rates = GimbalRates { oag: r[0], oeg: r[1], ieg: r[2], iag: r[3] };
            let closed = iag_inertial_rate(w_b, &angles, &rates);
            let chained = chain_rates(w_b, &angles, &rates).iag;
            for (x, y) in closed.iter().zip(chained.iter()) {
                prop_assert!(close(*x, *y, 1e-12), "{x} vs {y}");
            }
            // Eq. (17) holds for any θa, dθE, dθe and w_Bx, w_By (see its doc).
            let z = azimuth_rate_eq17(w_b, &angles, &rates);
            prop_assert!(close(z, closed[2], 1e-12), "{z} vs {}", closed[2]);
            let other = GimbalAngles { iag: a[3] + 1.0, ..angles };
            let other_rates = GimbalRates { oeg: r[1] + 3.0, ieg: r[2] - 2.0, ..rates };
            let moved = iag_inertial_rate(w_b, &other, &other_rates)[2];
            prop_assert!(close(moved, closed[2], 1e-12));
        }
    }
}
