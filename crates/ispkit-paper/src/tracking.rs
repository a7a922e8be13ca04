//! Step 4 (Section III.D, Figs. 3-4): the tracking system with the friction
//! compensation halved, simulated as the paper did (the identified model as
//! the plant) and on the simulated platform.

use std::path::Path;

use ispkit_core::controller::Measurements;
use ispkit_core::friction::VelocityLoopModel;
use ispkit_core::isolation::{IsolationMeter, IsolationParams};
use ispkit_core::math::RAD_PER_DEG;
use ispkit_sim::Table;
use ispkit_sim::scenario::Scenario;
use serde::Serialize;

use crate::PaperError;

/// Section III.D's figures.
#[derive(Debug, Clone, Serialize)]
pub struct Tracking {
    /// Isolation of the PA-MRAC tracking system over one 6000 ms period, %,
    /// simulated as the paper did: the identified velocity-loop model is the
    /// plant.
    pub pa_isolation_percent: f64,
    /// Same, RLS-MRAC.
    pub rls_isolation_percent: f64,
    /// Largest |tracking error| in the first 60 ms, PA and RLS, deg/s.
    pub initial_error_deg_s: [f64; 2],
    /// First time after which |error| stays below 10 % of its first-60 ms
    /// peak, PA and RLS, ms.
    pub convergence_ms: [f64; 2],
    /// The same window's RMS of the tracking error over the RMS of the
    /// turbulence, PA and RLS, %: Eq. (1) takes the maximum, which a stick
    /// at the turbulence's reversal can set alike for both laws; the RMS
    /// shows how they track the rest of the period.
    pub rms_percent: [f64; 2],
    /// The MRAC's period of the simulation, ms.
    pub mrac_period_ms: f64,
    /// The same tracking system on the simulated platform (LuGre truth,
    /// sensors, current loop, structural mode), PA and RLS, %: a prediction.
    pub platform_isolation_percent: [f64; 2],
}

/// The tracking system of Fig. 3 with the identified velocity-loop model
/// (input delay `delay`) as the plant, the scenario's controller (its NFFCS
/// built from the same model, so that `1 - gamma` of the model's friction
/// is left uncompensated), the reference `-w(k)` of the carrier profile,
/// Eq. (1) on `w2 + w` over the scenario's window. Returns the isolation, %,
/// and the signals `t`, `w`, `w2`, `u`, `v`, `s0`.
pub fn model_tracking(
    s: &Scenario,
    model: &VelocityLoopModel,
    delay: usize,
    base: &Path,
) -> Result<(f64, Table), PaperError> {
    let ts = s.timing.ts;
    let mut ctl = s
        .controller
        .try_build(ts, *model.friction())
        .map_err(|e| PaperError::core("controller", e))?;
    let profile = s.carrier.yaw.try_build("carrier.yaw", base)?;
    let window = IsolationParams::from_seconds(s.metric.settle, s.metric.length, ts)
        .and_then(|p| p.try_build())
        .map_err(|e| PaperError::core("metric", e))?;
    let mut meter = IsolationMeter::new(window);
    let n = (s.timing.duration / ts).round() as usize;
    let mut table = Table::with_columns(&["t", "w", "w2", "u", "v", "s0"]);
    table.reserve(n);
    let (mut wm, mut th) = (0.0, s.plant.initial_angle_deg);
    let mut late = ispkit_ident::velocity_loop::InputDelay::new(delay);
    for k in 0..n {
        let t = k as f64 * ts;
        let w = profile.rate(t) / RAD_PER_DEG;
        meter.update(wm + w, w);
        let m = Measurements {
            w1: wm,
            w2: wm,
            theta2: th,
            theta_e: 0.0,
            theta_big_e: 0.0,
            w2a: 0.0,
        };
        let out = ctl.update(&m, Some(w));
        table.push_row(&[t, w, wm, out.u, out.v, out.s0]);
        let next = model.step_with_stiction(wm, late.push(out.v), th);
        th += ts * wm;
        wm = next;
    }
    let phi = meter.report().map_or(f64::NAN, |r| r.percent());
    Ok((phi, table))
}

/// The tracking error `w2 + w` of a recorded run (columns `t`, `w`, `w2`),
/// and the time, ms.
pub fn tracking_error(sig: &Table) -> Result<(Vec<f64>, Vec<f64>), PaperError> {
    let t = sig.column("t")?;
    let w = sig.column("w")?;
    let w2 = sig.column("w2")?;
    Ok((
        t.iter().map(|t| t * 1e3).collect(),
        w2.iter().zip(w).map(|(a, b)| a + b).collect(),
    ))
}

/// RMS of the tracking error `w2 + w` over the RMS of `w`, %, on the
/// samples with `from <= t < to` (s) of a recorded run (columns `t`, `w`,
/// `w2`); NaN if the window is empty or `w` is zero there.
pub fn rms_percent(sig: &Table, from: f64, to: f64) -> Result<f64, PaperError> {
    let t = sig.column("t")?;
    let w = sig.column("w")?;
    let w2 = sig.column("w2")?;
    let (mut se, mut sw) = (0.0, 0.0);
    for ((t, w), w2) in t.iter().zip(w).zip(w2) {
        if *t >= from && *t < to {
            se += (w2 + w) * (w2 + w);
            sw += w * w;
        }
    }
    Ok(if sw > 0.0 {
        100.0 * (se / sw).sqrt()
    } else {
        f64::NAN
    })
}

/// Fig. 4's two figures of merit: the peak |error| in the first 60 ms, and
/// the time after which the error stays below 10 % of that peak (within
/// 60 ms), ms.
pub fn convergence(t_ms: &[f64], e: &[f64]) -> (f64, f64) {
    let n = t_ms.iter().take_while(|t| **t < 60.0).count();
    let peak = e.iter().take(n).fold(0.0f64, |m, v| m.max(v.abs()));
    let last_big = e
        .iter()
        .take(n)
        .rposition(|v| v.abs() > 0.1 * peak)
        .map_or(0.0, |i| t_ms.get(i).copied().unwrap_or(0.0));
    (peak, last_big)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rms_of_a_scaled_error_by_hand() {
        // w = sin, w2 = -0.9 sin: the error is 0.1 sin, 10 % of w in RMS
        // over any window; samples outside [1, 2) are not counted.
        let mut t = Table::with_columns(&["t", "w", "w2"]);
        for k in 0..3000 {
            let x = f64::from(k) * 1e-3;
            let w = (7.0 * x).sin();
            let w2 = if x < 1.0 { 5.0 } else { -0.9 * w };
            t.push_row(&[x, w, w2]);
        }
        let r = rms_percent(&t, 1.0, 2.0).unwrap();
        assert!((r - 10.0).abs() < 1e-9, "{r}");
        assert!(rms_percent(&t, 5.0, 6.0).unwrap().is_nan());
    }

    #[test]
    fn convergence_of_a_decaying_error_by_hand() {
        // e(t) = 2 exp(-t / 5 ms) on a 1 ms grid: peak 2 at t = 0; the last
        // sample above 0.2 is at t < 5 ln 10 = 11.51 ms, i.e. 11 ms.
        let t: Vec<f64> = (0..100).map(f64::from).collect();
        let e: Vec<f64> = t.iter().map(|t| -2.0 * (-t / 5.0).exp()).collect();
        let (peak, settled) = convergence(&t, &e);
        assert!((peak - 2.0).abs() < 1e-12);
        assert!((settled - 11.0).abs() < 1e-12, "{settled}");
        // Samples after 60 ms are not looked at.
        let mut late = e.clone();
        late[80] = 10.0;
        assert_eq!(convergence(&t, &late), (peak, settled));
    }
}
