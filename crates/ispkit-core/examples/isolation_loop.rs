//! The isolation loop of Fig. 1 built from the blocks: the PI velocity loop
//! closed on the gyro rate `w1` with reference 0, with and without the
//! friction feed-forward (NFFCS), against a turntable turbulence of π deg/s
//! at 1/6 Hz; the isolation meter gives Eq. (1) over the second half.
//!
//! The plant is written out here, as small as it can be: a rigid gimbal of
//! inertia `J` driven by `K_e v` against the friction of its bearing, which
//! turns with the relative rate `w2 = w1 - w` (semi-implicit Euler, 10
//! substeps per period). `ispkit-sim` has the real one (RK4, current loop,
//! sensors, structural mode).
//!
//! ```sh
//! cargo run --release -p ispkit-core --example isolation_loop
//! ```

use std::f64::consts::PI;

use ispkit_core::feedforward::{Nffcs, NffcsParams};
use ispkit_core::friction::{ImprovedStribeckParams, StribeckParams};
use ispkit_core::isolation::{IsolationMeter, IsolationParams};
use ispkit_core::pi::{Pi, PiParams};

const TS: f64 = 1e-3; // control period, s
const J: f64 = 0.05; // inertia, kg m^2
const KE: f64 = 0.6; // motor and amplifier, N m/V
const DEG: f64 = PI / 180.0;

/// One 12 s run; returns the isolation in percent.
fn isolation(with_nffcs: bool) -> Result<f64, ispkit_core::Error> {
    // The truth and the compensator's model: the same CB-1 curve here.
    let friction = ImprovedStribeckParams::uniform(StribeckParams::default()).try_build()?;
    let mut pi = Pi::new(PiParams::default().try_build(TS)?);
    let mut nffcs = Nffcs::new(NffcsParams::default().try_build(TS)?, friction);
    let mut meter = IsolationMeter::new(IsolationParams::from_seconds(6.0, None, TS)?.try_build()?);

    let (mut w1, mut theta2) = (0.0_f64, 0.0_f64); // rad/s, rad
    for k in 0..12_000 {
        let t = k as f64 * TS;
        let w = PI * DEG * (2.0 * PI * t / 6.0).sin(); // turbulence, rad/s
        let w2 = w1 - w;
        // The controller, in deg/s: error to the zero reference, and the
        // feed-forward from the relative rate and angle.
        let ff = if with_nffcs {
            nffcs.update(w2 / DEG, theta2 / DEG)
        } else {
            0.0
        };
        let v = pi.update(0.0 - w1 / DEG, ff);
        meter.update(w1 / DEG, w / DEG);
        // The plant over one period, voltage held.
        let h = TS / 10.0;
        for j in 0..10 {
            let tj = t + f64::from(j) * h;
            let wj = PI * DEG * (2.0 * PI * tj / 6.0).sin();
            let w2 = w1 - wj;
            w1 += h * (KE * v - friction.torque(w2, theta2)) / J;
            theta2 += h * (w1 - wj);
        }
    }
    meter
        .isolation_percent()
        .ok_or(ispkit_core::Error::NonFinite("isolation"))
}

fn main() -> Result<(), ispkit_core::Error> {
    let pi = isolation(false)?;
    let nffcs = isolation(true)?;
    println!("isolation (Eq. (1)): PI {pi:.3} %, PI + NFFCS {nffcs:.3} %");
    Ok(())
}
