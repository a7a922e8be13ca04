//! A demonstration axis in closed loop, for tests, examples and the
//! tutorial: records whose truth is known.

use rand::RngExt as _;

use super::RigidBodyParams;

/// The demonstration axis (deg, deg/s, N m): `J = 5e-4` N m s²/deg,
/// Coulomb 0.1 N m, viscous 2e-3 N m s/deg, offset 0.03 N m.
pub fn axis() -> RigidBodyParams {
    RigidBodyParams {
        inertia: 5e-4,
        coulomb_pos: 0.1,
        coulomb_neg: 0.1,
        static_pos: 0.1,
        static_neg: 0.1,
        viscous_pos: 2e-3,
        viscous_neg: 2e-3,
        offset: 0.03,
        ..RigidBodyParams::default()
    }
}

/// A closed-loop record of `p` at 1 kHz (deg, deg/s, N m): a PD loop (2 N m/deg,
/// 0.044 N m s/deg) on the measured position
/// (encoder noise `sigma` deg) tracks a two-tone reference; the body
/// `J dw/dt = u - offset - Tf(w)` is integrated by RK4, 10 substeps per
/// period, the torque held. Returns (torque, measured position).
pub fn pd_record(p: &RigidBodyParams, n: usize, sigma: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let ts = 1e-3;
    let mut rng = ispkit_data::seed::rng(seed);
    let (kp, kd) = (2.0, 0.044);
    // Faded in over the first second, so that the loop starts at rest.
    let r = |t: f64| {
        let fade = (t.clamp(0.0, 1.0) * std::f64::consts::FRAC_PI_2)
            .sin()
            .powi(2);
        fade * (10.0 * (std::f64::consts::TAU * 0.4 * t).sin()
            + 4.0 * (std::f64::consts::TAU * 1.1 * t + 1.0).sin())
    };
    let f = |w: f64, u: f64| (u - p.offset - p.friction(w)) / p.inertia;
    let (mut q, mut w) = (0.0f64, 0.0f64);
    let mut prev = 0.0;
    let mut torque = Vec::with_capacity(n);
    let mut position = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * ts;
        let y = q + sigma * rng.sample::<f64, _>(rand_distr::StandardNormal);
        let rd = (r(t) - r(t - ts)) / ts;
        let yd = if k == 0 { 0.0 } else { (y - prev) / ts };
        prev = y;
        let u = kp * (r(t) - y) + kd * (rd - yd);
        position.push(y);
        torque.push(u);
        (q, w) = integrate_period(|w| f(w, u), (q, w), ts);
    }
    (torque, position)
}

/// One period `ts` of the body `q' = w`, `w' = accel(w)` with its input
/// held: 10 steps of the classic fourth-order Runge–Kutta method, the
/// integration of [`pd_record`]. Returns `(q, w)` at the end of the period.
pub fn integrate_period(
    accel: impl Fn(f64) -> f64,
    (mut q, mut w): (f64, f64),
    ts: f64,
) -> (f64, f64) {
    let h = ts / 10.0;
    for _ in 0..10 {
        let (k1q, k1w) = (w, accel(w));
        let (k2q, k2w) = (w + 0.5 * h * k1w, accel(w + 0.5 * h * k1w));
        let (k3q, k3w) = (w + 0.5 * h * k2w, accel(w + 0.5 * h * k2w));
        let (k4q, k4w) = (w + h * k3w, accel(w + h * k3w));
        q += h / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
        w += h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
    }
    (q, w)
}
