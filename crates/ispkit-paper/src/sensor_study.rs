//! The sensor study: which sensor chain makes MRAC pay off on this platform?
//!
//! The question an engineer asks before buying parts. For each named chain
//! (the gimbals' angle sensors and the relative rates they give; the gyro
//! is the platform's in every chain):
//!
//! 1. the platform with the chain on every gimbal, its two calibrated values
//!    re-derived on the PI and PI + NFFCS rows ([`crate::calibration`]), as
//!    the default platform's were: a chain is compared on a platform that
//!    meets the paper's two calibrated figures with it, not on one tuned for
//!    another chain;
//! 2. the NFFCS from the calibration's own velocity-loop fit;
//! 3. for each MRAC period (1, 2, 5 and 10 ms), Table I re-identified at
//!    that period and the four rows run ([`crate::what_if`]): PI, PI +
//!    NFFCS, PA-MRAC and RLS-MRAC, on the same sensors, filters and
//!    environment draws.
//!
//! Nothing is tuned on an MRAC row: they are predictions of the model.

use std::path::Path;

use ispkit_sim::scenario::{CompensatorParams, Scenario};
use serde::Serialize;

use crate::calibration::{Calibration, CalibrationSettings, calibrate, candidate};
pub use crate::chain::{CHAIN_FILES, Chain, chains};
use crate::what_if::{Change, RowIsolation, what_if};
use crate::{PaperError, Plan, Progress, paper};

/// The MRAC periods of the study, in velocity-loop periods (1 ms each on
/// the paper platform).
pub const MRAC_DIVIDERS: [u32; 4] = [1, 2, 5, 10];

/// The four rows at one MRAC period.
#[derive(Debug, Clone, Serialize)]
pub struct PeriodRows {
    /// The MRAC's period, ms.
    pub mrac_period_ms: f64,
    /// Mean isolation of the four rows, %.
    pub rows: RowIsolation,
    /// Table I's b0 at this period.
    pub b0: f64,
    /// Table I's s0(0) at this period.
    pub s0: f64,
}

/// One chain's result.
#[derive(Debug, Clone, Serialize)]
pub struct ChainResult {
    /// The chain.
    pub name: String,
    /// What it is.
    pub description: String,
    /// Its calibration on the PI and PI + NFFCS rows.
    pub calibration: Calibration,
    /// The velocity loop's crossover at the calibrated `kp`, Hz: `kp Ke
    /// (180 / pi) / (2 pi J)` (published rate loops: 10-50 Hz), so that a
    /// calibration a real loop could not have is seen at once.
    pub loop_crossover_hz: f64,
    /// The four rows at each MRAC period, on the recalibrated platform.
    pub periods: Vec<PeriodRows>,
    /// The four rows at each MRAC period on the platform as given (its own
    /// calibration and compensator), only the chain changed: what swapping
    /// the sensors on this platform gives.
    pub periods_as_given: Vec<PeriodRows>,
}

/// The velocity loop's crossover at `kp` (V/(deg/s)) on `s`, Hz.
pub fn loop_crossover_hz(s: &Scenario, kp: f64) -> f64 {
    kp * s.plant.ke
        / ispkit_core::math::RAD_PER_DEG
        / (2.0 * std::f64::consts::PI * s.plant.inertia)
}

/// The study's result.
#[derive(Debug, Clone, Serialize)]
pub struct SensorStudy {
    /// The paper's four rows, %: PI, PI + NFFCS, PA-MRAC, RLS-MRAC.
    pub paper: RowIsolation,
    /// Experiments per row.
    pub experiments: u64,
    /// Each chain.
    pub chains: Vec<ChainResult>,
    /// Wall time, s.
    pub seconds: f64,
}

/// Runs the study on `platform` (relative paths against `base`) for
/// `chains` at the MRAC periods `dividers` (in velocity-loop periods).
pub fn sensor_study(
    platform: &Scenario,
    base: &Path,
    chains: &[Chain],
    dividers: &[u32],
    calibration: &CalibrationSettings,
    progress: &mut dyn Progress,
) -> Result<SensorStudy, PaperError> {
    let started = std::time::Instant::now();
    if dividers.is_empty() || dividers.contains(&0) {
        return Err(PaperError::Argument(
            "the MRAC periods must be at least one velocity-loop period".into(),
        ));
    }
    let plan = Plan::full(platform);
    let mut out = Vec::new();
    let steps = chains.len();
    for (i, chain) in chains.iter().enumerate() {
        progress.step(
            i + 1,
            steps,
            &format!(
                "{}: calibrating kp and the friction level on the PI and PI + NFFCS rows",
                chain.name
            ),
        );
        let s = chain.apply(platform);
        // Validate the chain on the platform before the long work.
        ispkit_sim::experiment::Experiment::new(&s, base)?;
        let (cal, model) = calibrate(&s, base, calibration, progress)?;
        let r = &cal.result;
        let mut calibrated = candidate(&s, r.kp, cal.ki_ratio, r.friction_level);
        calibrated.compensator = CompensatorParams::Curve(model.friction);
        let rows_at = |p: &Scenario, progress: &mut dyn Progress, label: &str| {
            let mut periods = Vec::new();
            for &n in dividers {
                progress.detail(&format!(
                    "{}: the four rows with the MRAC at {} ms ({label})",
                    chain.name,
                    f64::from(n) * platform.timing.ts * 1e3
                ));
                let w = what_if(p, base, &plan, &Change::MracDivider(n), progress)?;
                periods.push(PeriodRows {
                    mrac_period_ms: f64::from(n) * platform.timing.ts * 1e3,
                    rows: w.rows,
                    b0: w.b0,
                    s0: w.s0,
                });
            }
            Ok::<_, PaperError>(periods)
        };
        let periods = rows_at(&calibrated, progress, "recalibrated")?;
        let periods_as_given = rows_at(&s, progress, "the platform's calibration")?;
        out.push(ChainResult {
            name: chain.name.clone(),
            description: chain.description.clone(),
            loop_crossover_hz: loop_crossover_hz(&s, r.kp),
            calibration: cal,
            periods,
            periods_as_given,
        });
    }
    Ok(SensorStudy {
        paper: RowIsolation {
            pi: paper::PI,
            pi_nffcs: paper::PI_NFFCS,
            pa_mrac: paper::PA_MEAN,
            rls_mrac: paper::RLS_MEAN,
        },
        experiments: plan.experiments,
        chains: out,
        seconds: started.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_chains_read_and_run_on_the_platform() {
        let platform = crate::platform::default_platform().unwrap();
        let chains = chains().unwrap();
        assert_eq!(chains.len(), 3);
        for c in &chains {
            let s = c.apply(&platform);
            ispkit_sim::experiment::Experiment::new(&s, Path::new(".")).unwrap();
            assert!(!c.name.is_empty() && !c.description.is_empty());
            // Every chain keeps the platform's gyro: the study compares the
            // angle sensors only.
            assert_eq!(c.sensors.gyro, platform.sensors.gyro, "{}", c.name);
            assert!(!c.sensors.ideal_observer);
        }
    }

    #[test]
    fn the_loop_crossover_by_hand() {
        // kp 0.060825 V/(deg/s) = 3.4850 V/(rad/s); x Ke 0.1695 N m/V =
        // 0.59071 N m s/rad; / J 0.029 kg m^2 = 20.369 rad/s = 3.2419 Hz.
        let p = crate::platform::default_platform().unwrap();
        assert_eq!((p.plant.ke, p.plant.inertia), (0.1695, 0.029));
        let f = loop_crossover_hz(&p, 0.060825);
        assert!((f - 3.2419).abs() < 1e-4, "{f}");
        // Linear in kp.
        assert!((loop_crossover_hz(&p, 0.12165) - 2.0 * f).abs() < 1e-12);
    }

    #[test]
    fn the_64x_chain_is_the_platforms_own() {
        // The default platform carries the 64X chain and its filters: the
        // chain file and the platform must not drift apart.
        let platform = crate::platform::default_platform().unwrap();
        let c = chains()
            .unwrap()
            .into_iter()
            .find(|c| c.name.starts_with("64X"))
            .unwrap();
        assert_eq!(c.apply(&platform), platform);
        // The other two differ from it, so `reproduce` runs them as what-ifs.
        let changes = crate::reproduction::default_changes().unwrap();
        assert_eq!(changes.len(), 4);
    }

    #[test]
    fn a_bad_chain_file_names_itself_and_the_key() {
        let e = Chain::from_toml(
            "name = \"x\"\ndescription = \"y\"\n[sensors]\ngyro_x = 1\n",
            "chains/x.toml",
        )
        .unwrap_err();
        let m = e.to_string();
        assert!(m.contains("chains/x.toml") && m.contains("gyro_x"), "{m}");
        assert!(e.is_bad_input());
    }

    #[test]
    fn no_mrac_period_is_refused_before_any_run() {
        let platform = crate::platform::default_platform().unwrap();
        for d in [&[][..], &[1, 0][..]] {
            let e = sensor_study(
                &platform,
                Path::new("."),
                &[],
                d,
                &CalibrationSettings {
                    max_evaluations: 1,
                    ..CalibrationSettings::default()
                },
                &mut crate::Silent,
            )
            .unwrap_err();
            assert!(e.is_bad_input(), "{e}");
        }
    }
}
