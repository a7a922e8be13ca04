//! The settings of one run of the procedure, and the scenarios of its steps,
//! built from the platform.

use std::f64::consts::PI;
use std::path::Path;

use ispkit_core::adaptive_law::{LawParams, ProjectionParams, RlsParams, Safeguards};
use ispkit_core::controller::Mode;
use ispkit_sim::campaign::{CampaignResult, Shard, run_campaign};
use ispkit_sim::carrier::{ProfileParams, SineComponent};
use ispkit_sim::experiment::Experiment;
use ispkit_sim::scenario::{CompensatorParams, Scenario, Topology};

use crate::PaperError;

/// How much of the procedure to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Experiments per controller.
    pub experiments: u64,
    /// Duration of an experiment, s.
    pub duration: f64,
    /// Settling time before Eq. (1) is measured, s.
    pub settle: f64,
    /// Duration of an identification run, s.
    pub identification_duration: f64,
    /// Objective evaluations of the velocity-loop fit's global search.
    pub fit_evaluations: u64,
    /// Levenberg-Marquardt iterations of its polish, per candidate delay.
    pub fit_polish_iterations: u64,
    /// The fit's coordinates held at stated values (the record does not
    /// identify them; [`crate::identifiability::fixed_coordinates`]).
    pub fit_fixed: ispkit_ident::velocity_loop::FixedCoordinates,
    /// The reach of its Stribeck-velocity search over the record's largest
    /// rate ([`crate::identifiability::STRIBECK_REACH`]).
    pub fit_stribeck_reach: f64,
    /// Generations of the GA of Eq. (19).
    pub eq19_generations: u64,
    /// Worker threads of the campaigns (`None`: one per core).
    pub threads: Option<usize>,
}

impl Plan {
    /// The paper's plan on `platform`: its experiment count and timing, and
    /// identification runs of two periods of Eq. (20) (12 s).
    pub fn full(platform: &Scenario) -> Plan {
        Plan {
            experiments: u64::from(platform.experiments.count.max(1)),
            duration: platform.timing.duration,
            settle: platform.metric.settle,
            identification_duration: 12.0,
            fit_evaluations: 8000,
            fit_polish_iterations: 60,
            fit_fixed: crate::identifiability::fixed_coordinates(),
            fit_stribeck_reach: crate::identifiability::STRIBECK_REACH,
            eq19_generations: 300,
            threads: None,
        }
    }

    /// A smoke test: three experiments of 9 s, a shorter fit.
    pub fn quick() -> Plan {
        Plan {
            experiments: 3,
            duration: 9.0,
            settle: 3.0,
            identification_duration: 12.0,
            fit_evaluations: 1500,
            fit_polish_iterations: 20,
            fit_fixed: crate::identifiability::fixed_coordinates(),
            fit_stribeck_reach: crate::identifiability::STRIBECK_REACH,
            eq19_generations: 150,
            threads: None,
        }
    }
}

/// The identification signal of Eq. (20), t in seconds, deg/s.
pub fn eq20_profile() -> ProfileParams {
    let c = |a: f64, period: f64| SineComponent {
        amplitude: a,
        frequency_hz: 1.0 / period,
        phase_deg: 90.0,
    };
    ProfileParams::Multisine {
        components: vec![c(PI / 2.0, 6.0), c(PI / 3.0, 3.0), c(PI / 6.0, 2.0)],
    }
}

/// `s` with controller `mode`, named `<name>-<suffix>`.
pub fn with_mode(s: &Scenario, suffix: &str, mode: Mode) -> Scenario {
    let mut s = s.clone();
    s.name = format!("{}-{suffix}", s.name);
    s.controller.mode = mode;
    s
}

/// Runs a campaign of `scenario` with `n` experiments.
pub fn campaign(
    scenario: &Scenario,
    base: &Path,
    n: u64,
    threads: Option<usize>,
    record: bool,
) -> Result<CampaignResult, PaperError> {
    let e = Experiment::new(scenario, base)?;
    Ok(run_campaign(&e, n, Shard::WHOLE, threads, record, &|_| {})?)
}

/// The scenario of an identification run: the platform on a still carrier,
/// the velocity loop following Eq. (20), the nominal environment, and the
/// outer azimuth gimbal held (its follow-up off), as an engineer identifies
/// one axis: with the OAG following, the IAG's bearing turns relative to a
/// moving mount (`w1 = w2 + dthA/dt`), and a record of the gyro rate no
/// longer shows the bearing's friction as a function of the rate it sees.
pub fn identification_scenario(platform: &Scenario, plan: &Plan, mode: Mode) -> Scenario {
    let mut s = with_mode(platform, "identification", mode);
    s.plant.follow_up_hz = 0.0;
    if mode == Mode::Pi {
        // The PI loop uses no compensator; the platform's may not exist yet.
        s.compensator = CompensatorParams::default();
    }
    s.carrier.yaw = ProfileParams::Zero;
    s.carrier.roll = ProfileParams::Zero;
    s.carrier.pitch = ProfileParams::Zero;
    s.reference = Some(eq20_profile());
    s.environment = Default::default();
    s.timing.duration = plan.identification_duration;
    s.metric.settle = 0.0;
    s
}

/// The MRAC's settings from Table I: `b0`, `s0(0)` and the laws of Sections
/// IV.D and IV.E (PA: lambda 0.99, rho(0) = 1; RLS: lambda 0.95, P(0) =
/// 1000), without safeguards, as the paper runs them.
pub fn mrac_laws(s0: f64) -> [LawParams; 2] {
    [
        LawParams::Projection(ProjectionParams {
            lambda: 0.99,
            rho0: 1.0,
            s0_init: s0,
            safeguards: Safeguards::pure(),
        }),
        LawParams::Rls(RlsParams {
            lambda: 0.95,
            p0: 1000.0,
            s0_init: s0,
            safeguards: Safeguards::pure(),
        }),
    ]
}

/// The row names, in the order of [`controller_scenarios`].
pub const ROWS: [&str; 4] = ["pi", "pi_nffcs", "pa_mrac", "rls_mrac"];

/// The four controllers' scenarios of Tables II-III: the same platform,
/// sensors, filters and environment draws for every row; only the
/// controller's mode and law differ.
pub fn controller_scenarios(platform: &Scenario, plan: &Plan, b0: f64, s0: f64) -> [Scenario; 4] {
    let mut base = platform.clone();
    base.timing.duration = plan.duration;
    base.metric.settle = plan.settle;
    base.controller.mrac.b0 = b0;
    let [pa, rls] = mrac_laws(s0);
    let mut pa_s = with_mode(&base, "pa-mrac", Mode::Mrac);
    pa_s.controller.law = pa;
    let mut rls_s = with_mode(&base, "rls-mrac", Mode::Mrac);
    rls_s.controller.law = rls;
    [
        with_mode(&base, "pi", Mode::Pi),
        with_mode(&base, "pi-nffcs", Mode::PiNffcs),
        pa_s,
        rls_s,
    ]
}

/// Section III.D: the tracking system (Fig. 3) with the friction compensation
/// halved, an ideal reference `-w`, over one 6000 ms period after settling.
pub fn tracking_scenario(mrac: &Scenario) -> Scenario {
    let mut s = mrac.clone();
    s.name = format!("{}-tracking", s.name);
    s.topology = Topology::Tracking;
    s.sensors.ideal_observer = true;
    // Fig. 3 is the inner gimbal alone: no outer gimbal follows it.
    s.plant.follow_up_hz = 0.0;
    s.controller.nffcs.gamma *= 0.5;
    s.environment = Default::default();
    s.timing.duration = 12.0;
    s.metric.settle = 6.0;
    s.metric.length = Some(6.0);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq20_is_the_papers_three_cosines() {
        // u(t) = pi/2 cos(2 pi t/6) + pi/3 cos(2 pi t/3) + pi/6 cos(2 pi t/2)
        // (Eq. (20); a sine at phase 90 deg is a cosine).
        let p = eq20_profile()
            .try_build("reference", Path::new("."))
            .unwrap();
        for t in [0.0, 0.37, 1.5, 2.0, 4.25, 5.999] {
            let want = PI / 2.0 * (2.0 * PI * t / 6.0).cos()
                + PI / 3.0 * (2.0 * PI * t / 3.0).cos()
                + PI / 6.0 * (2.0 * PI * t / 2.0).cos();
            let got = p.rate(t) / ispkit_core::math::RAD_PER_DEG;
            assert!((got - want).abs() < 1e-9, "t {t}: {got} vs {want}");
        }
        // The peak is pi at t = 0.
        assert!((p.rate(0.0) / ispkit_core::math::RAD_PER_DEG - PI).abs() < 1e-12);
    }

    #[test]
    fn the_four_rows_differ_only_in_the_controller() {
        let platform = crate::platform::default_platform().unwrap();
        let rows = controller_scenarios(&platform, &Plan::quick(), 0.9, 0.1);
        for r in &rows[1..] {
            assert_eq!(r.sensors, rows[0].sensors);
            assert_eq!(r.environment, rows[0].environment);
            assert_eq!(r.plant, rows[0].plant);
            assert_eq!(r.carrier, rows[0].carrier);
            assert_eq!(r.timing, rows[0].timing);
            assert_eq!(r.experiments, rows[0].experiments);
            assert_eq!(r.controller.mrac_divider, platform.controller.mrac_divider);
        }
        assert_eq!(rows[2].controller.mrac.b0.to_bits(), 0.9f64.to_bits());
        let modes: Vec<Mode> = rows.iter().map(|r| r.controller.mode).collect();
        assert_eq!(modes, [Mode::Pi, Mode::PiNffcs, Mode::Mrac, Mode::Mrac]);
    }
}
