//! Faults injected from the scenario (`ispkit_sim::faults`), one test each,
//! on the CB-1 gimbal closed by the MRAC of Fig. 5 with the turbulence
//! observer of Eq. (18) (not the ideal one), in two configurations:
//!
//! - *safeguarded*: the adaptive law's deployment safeguards (`s0` projected
//!   onto `[-1, 1]`, `P <= 1e4` or `rho >= 1`), the supervisor, conditional
//!   anti-windup. Asserted: every controller output finite at every period,
//!   `s0` in its projection set, and the isolation (Eq. (1)) over one
//!   turbulence period (6 s) starting 2 s after the fault clears within 10 %
//!   of the isolation over the period before the fault.
//! - *pure*: the paper's laws exactly (`Safeguards::pure()`), no supervisor,
//!   no anti-windup: the tests record what goes wrong (see each test and the
//!   module docs of `ispkit_sim::faults`).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use ispkit_core::adaptive_law::{LawParams, ProjectionParams, RlsParams, Safeguards};
use ispkit_core::pi::AntiWindup;
use ispkit_core::supervisor::SupervisorParams;
use ispkit_sim::experiment::{CHANNELS, Experiment};
use ispkit_sim::faults::FaultParams;
use ispkit_sim::scenario::Scenario;

/// Start of every fault, s: after 6 s of settling and one turbulence period
/// of 6 s measured before it.
const ONSET: f64 = 12.0;
/// The CB-1 turbulence period, s.
const PERIOD: f64 = 6.0;

#[derive(Clone, Copy, PartialEq)]
enum Law {
    Pa,
    Rls,
}

fn scenario(law: Law, safeguarded: bool, fault: FaultParams) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/cb1-rls.toml");
    let mut s = Scenario::read(&path).unwrap();
    s.sensors.ideal_observer = false;
    let guards = if safeguarded {
        Safeguards::default()
    } else {
        Safeguards::pure()
    };
    s.controller.law = match law {
        Law::Pa => LawParams::Projection(ProjectionParams {
            safeguards: guards,
            ..ProjectionParams::cb1()
        }),
        Law::Rls => LawParams::Rls(RlsParams {
            safeguards: guards,
            ..RlsParams::cb1()
        }),
    };
    if safeguarded {
        s.controller.supervisor = SupervisorParams {
            enabled: true,
            ..SupervisorParams::default()
        };
        s.controller.pi.anti_windup = AntiWindup::Conditional;
    }
    // Two turbulence periods after a permanent fault, one after a cleared one.
    s.timing.duration = match fault.duration() {
        Some(_) => fault.end() + 2.0 + PERIOD + 0.5,
        None => ONSET + 2.0 + 2.0 * PERIOD + 0.5,
    };
    s.faults = vec![fault];
    s
}

/// A run's recorded signals, by channel name.
struct Run {
    table: ispkit_sim::Table,
    ts: f64,
}

impl Run {
    fn of(s: &Scenario) -> Run {
        let e = Experiment::new(s, Path::new(".")).unwrap();
        let r = e.run(0, true);
        Run {
            table: r.signals.unwrap().table().clone(),
            ts: s.timing.ts,
        }
    }

    fn channel(&self, name: &str) -> &[f64] {
        assert!(CHANNELS.iter().any(|c| c.0 == name), "no channel {name}");
        self.table.column(name).unwrap()
    }

    fn range(&self, from: f64, to: f64) -> std::ops::Range<usize> {
        let n = self.channel("t").len();
        let a = ((from / self.ts).round() as usize).min(n);
        let b = ((to / self.ts).round() as usize).min(n);
        a..b
    }

    /// Eq. (1) over `[from, to)`: `max |w1| / max |w|`, percent.
    fn isolation(&self, from: f64, to: f64) -> f64 {
        let r = self.range(from, to);
        let peak = |c: &str| {
            self.channel(c)[r.clone()]
                .iter()
                .fold(0.0f64, |m, x| m.max(x.abs()))
        };
        100.0 * peak("w1") / peak("w")
    }

    /// Every controller output finite at every period.
    fn assert_finite(&self, what: &str) {
        for c in ["v", "u", "ff", "w_obs", "s0", "gain", "fallback"] {
            let bad = self.channel(c).iter().position(|x| !x.is_finite());
            assert!(
                bad.is_none(),
                "{what}: `{c}` is not finite at t = {} s",
                bad.unwrap_or(0) as f64 * self.ts
            );
        }
    }

    fn max_abs(&self, c: &str, from: f64, to: f64) -> f64 {
        self.channel(c)[self.range(from, to)]
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()))
    }

    /// The last time the control voltage sat at its bound, s.
    fn last_saturated(&self) -> Option<f64> {
        self.channel("v")
            .iter()
            .rposition(|v| v.abs() >= 10.0)
            .map(|k| k as f64 * self.ts)
    }

    fn max(&self, c: &str, from: f64, to: f64) -> f64 {
        self.channel(c)[self.range(from, to)]
            .iter()
            .fold(f64::NEG_INFINITY, |m, x| m.max(*x))
    }
}

/// Runs `fault` with the safeguards on and asserts the contract; returns the
/// run and the isolation before and after.
fn safeguarded(law: Law, fault: FaultParams) -> (Run, f64, f64) {
    let clear = fault.end();
    let s = scenario(law, true, fault);
    let run = Run::of(&s);
    let what = format!("{:?}", s.faults[0]);
    run.assert_finite(&what);
    let s0 = run.max_abs("s0", 0.0, f64::INFINITY);
    assert!(s0 <= 1.0, "{what}: |s0| reached {s0}, outside [-1, 1]");
    let before = run.isolation(ONSET - PERIOD, ONSET);
    let after = run.isolation(clear + 2.0, clear + 2.0 + PERIOD);
    assert!(
        (after - before).abs() <= 0.1 * before,
        "{what}: isolation {after} % 2 s after the fault vs {before} % before"
    );
    (run, before, after)
}

/// Runs `fault` with the paper's pure laws; every output is still finite
/// (the blocks' own handling of non-finite values); returns the run and the
/// isolation before and after (as [`safeguarded`]).
fn pure(law: Law, fault: FaultParams) -> (Run, f64, f64) {
    let clear = fault.end();
    let s = scenario(law, false, fault);
    let run = Run::of(&s);
    run.assert_finite(&format!("pure {:?}", s.faults[0]));
    let before = run.isolation(ONSET - PERIOD, ONSET);
    let after = run.isolation(clear + 2.0, clear + 2.0 + PERIOD);
    (run, before, after)
}

/// `|s0|` before the fault, over the whole settled run up to it.
fn s0_before(run: &Run) -> f64 {
    run.max_abs("s0", 0.0, ONSET)
}

#[test]
fn gyro_dropout_to_nan() {
    let fault = FaultParams::GyroDropout {
        start: ONSET,
        duration: Some(0.5),
        hold: false,
    };
    let (run, ..) = safeguarded(Law::Rls, fault.clone());
    // The observer's non-finite input is a fault flag: the supervisor falls
    // back at once and returns after its recovery time.
    assert!(run.max("fallback", ONSET, ONSET + 0.01) > 0.0);
    assert_eq!(run.max("fallback", ONSET + 3.0, f64::INFINITY).to_bits(), 0);
    // Pure: the blocks' own NaN handling (the observer and the MRAC hold)
    // rides a short dropout out; nothing switches.
    let (p, before, after) = pure(Law::Rls, fault);
    assert_eq!(p.max("fallback", 0.0, f64::INFINITY).to_bits(), 0);
    assert!(
        (after - before).abs() <= 0.1 * before,
        "{after} vs {before}"
    );
}

#[test]
fn gyro_dropout_to_the_held_reading() {
    let fault = FaultParams::GyroDropout {
        start: ONSET,
        duration: Some(0.5),
        hold: true,
    };
    safeguarded(Law::Rls, fault.clone());
    // Pure: a held reading is finite, so nothing flags it; the observer
    // then reports a wrong turbulence and the RLS adapts on it: `s0`
    // leaves the set of stable models (more than 4 times its settled peak).
    let (p, ..) = pure(Law::Rls, fault);
    let during = p.max_abs("s0", ONSET, ONSET + 2.0);
    assert!(during > 1.0 && during > 4.0 * s0_before(&p), "{during}");
}

#[test]
fn gyro_spikes() {
    let fault = FaultParams::GyroSpikes {
        start: ONSET,
        duration: Some(1.0),
        amplitude: 20.0,
        interval: 0.05,
    };
    safeguarded(Law::Rls, fault.clone());
    // Pure: each 20 deg/s spike goes through the observer into the command:
    // the voltage hits its bound during the spikes (never before).
    let (p, ..) = pure(Law::Rls, fault);
    assert!(p.max_abs("v", 0.0, ONSET) < 10.0);
    assert!(p.max_abs("v", ONSET, ONSET + 1.0) >= 10.0);
}

#[test]
fn stuck_gyro() {
    let fault = FaultParams::StuckGyro {
        start: ONSET,
        duration: Some(1.0),
        value: None,
    };
    safeguarded(Law::Rls, fault.clone());
    // Pure: `s0` runs away to more than 10 times its settled peak while the
    // gyro is stuck, and the voltage reaches its bound.
    let (p, ..) = pure(Law::Rls, fault);
    let during = p.max_abs("s0", ONSET, ONSET + 2.0);
    assert!(during > 10.0 * s0_before(&p), "{during}");
    assert!(p.max_abs("v", ONSET, ONSET + 2.0) >= 10.0);
}

#[test]
fn resolver_glitches() {
    use ispkit_sim::faults::ResolverId;
    for (resolver, jump_deg) in [
        (ResolverId::Iag, Some(5.0)),
        (ResolverId::Iag, None),
        (ResolverId::Oag, Some(5.0)),
        (ResolverId::Ieg, Some(30.0)),
        (ResolverId::Oeg, None),
    ] {
        let fault = FaultParams::ResolverGlitch {
            start: ONSET,
            duration: Some(0.2),
            resolver,
            jump_deg,
        };
        safeguarded(Law::Rls, fault.clone());
        // Pure: a 0.2 s glitch is ridden out (the rate estimate and the
        // observer's NaN handling); isolation recovers as well.
        let (_, before, after) = pure(Law::Rls, fault);
        assert!(
            (after - before).abs() <= 0.1 * before,
            "{resolver:?}: {after} vs {before}"
        );
    }
}

#[test]
fn loss_of_excitation_for_a_minute() {
    let fault = FaultParams::LossOfExcitation {
        start: ONSET,
        duration: Some(60.0),
    };
    let (run, ..) = safeguarded(Law::Rls, fault.clone());
    // The covariance sits at its bound, `p_max = 1e4`.
    assert_eq!(
        run.max("gain", ONSET, ONSET + 60.0).to_bits(),
        1e4f64.to_bits()
    );
    // Pure: covariance wind-up. With x = w2(k-1) near 0, P grows by
    // 1 / lambda a period: by more than 25 orders of magnitude in the quiet
    // minute. When the turbulence returns the first excited steps have that
    // gain: s0 bursts (beyond 1e6) and the isolation is lost (over 100 %),
    // the voltage at its bound to the end of the run.
    let (p, _, after) = pure(Law::Rls, fault);
    let settled = p.max("gain", ONSET - 1.0, ONSET);
    let wound = p.max("gain", ONSET, ONSET + 60.0);
    assert!(wound > 1e25 * settled, "P {settled:e} -> {wound:e}");
    assert!(p.max_abs("s0", ONSET + 60.0, f64::INFINITY) > 1e6);
    assert!(after > 100.0, "{after}");
    assert!(p.last_saturated().unwrap() > ONSET + 60.0 + 2.0 + PERIOD);
}

#[test]
fn plant_change_for_a_while() {
    let fault = FaultParams::PlantChange {
        start: ONSET,
        duration: Some(5.0),
        friction_scale: 2.0,
        ke_scale: 0.7,
    };
    safeguarded(Law::Rls, fault.clone());
    // Pure: the RLS moves `s0` far outside the stable set (beyond 5) on the
    // changed plant; it comes back once the plant does.
    let (p, before, after) = pure(Law::Rls, fault);
    assert!(p.max_abs("s0", ONSET, ONSET + 5.0) > 5.0);
    assert!((after - before).abs() <= 0.1 * before);
}

#[test]
fn permanent_plant_change() {
    // Friction doubled, motor constant -30 %, for good: no return to the
    // old isolation (the compensator's model is now wrong), but a new steady
    // state: two successive turbulence periods agree within 10 %.
    let fault = FaultParams::PlantChange {
        start: ONSET,
        duration: None,
        friction_scale: 2.0,
        ke_scale: 0.7,
    };
    let periods = |run: &Run| {
        [
            run.isolation(ONSET - PERIOD, ONSET),
            run.isolation(ONSET + 2.0, ONSET + 2.0 + PERIOD),
            run.isolation(ONSET + 2.0 + PERIOD, ONSET + 2.0 + 2.0 * PERIOD),
        ]
    };
    for law in [Law::Rls, Law::Pa] {
        let s = scenario(law, true, fault.clone());
        let run = Run::of(&s);
        run.assert_finite("permanent plant change");
        assert!(run.max_abs("s0", 0.0, f64::INFINITY) <= 1.0);
        let [before, first, second] = periods(&run);
        assert!(
            (second - first).abs() <= 0.1 * first,
            "{first} then {second}"
        );
        // Worse than before, and far from lost (the MRAC and the PI still isolate).
        assert!(
            first > before && first < 4.0 * before,
            "{before} -> {first}"
        );
    }
    // Pure RLS: `s0` leaves the stable set (beyond 5) and stays there: the
    // isolation is lost for good (over 100 %).
    let (p, ..) = pure(Law::Rls, fault);
    let [_, first, second] = periods(&p);
    assert!(p.max_abs("s0", ONSET + 2.0, f64::INFINITY) > 5.0);
    assert!(first > 100.0 && second > 100.0, "{first} {second}");
}

#[test]
fn long_saturation() {
    // 12 V behind the +-10 V bound: the controller cannot hold the gimbal.
    let fault = FaultParams::LongSaturation {
        start: ONSET,
        duration: Some(3.0),
        offset_v: 12.0,
    };
    let (run, ..) = safeguarded(Law::Rls, fault.clone());
    assert!(
        run.max_abs("v", ONSET + 0.5, ONSET + 3.0) >= 10.0,
        "saturated during the fault"
    );
    // Pure (no anti-windup, no supervisor): the integrator winds up and `s0`
    // bursts; the voltage stays at its bound to the end of the run and the
    // isolation is lost.
    let (p, _, after) = pure(Law::Rls, fault);
    assert!(p.last_saturated().unwrap() > ONSET + 3.0 + 2.0 + PERIOD);
    assert!(p.max_abs("s0", ONSET, f64::INFINITY) > 100.0);
    assert!(after > 100.0, "{after}");
}

#[test]
fn observer_near_its_singularity() {
    // theta_e + theta_E = 89.5 deg: cos = 0.0087 in the observer's Eq. (18).
    let fault = FaultParams::ObserverSingularity {
        start: ONSET,
        duration: Some(1.0),
        elevation_sum_deg: 89.5,
    };
    safeguarded(Law::Rls, fault.clone());
    // Pure: the observer's estimate is amplified by 1 / cos and the RLS
    // follows it: `s0` leaves the stable set (beyond 2) during the fault.
    let (p, ..) = pure(Law::Rls, fault);
    assert!(p.max_abs("s0", ONSET, ONSET + 2.0) > 2.0);
}

#[test]
fn projection_law_under_the_same_faults() {
    // The PA's failure mode without excitation: rho decays by lambda a
    // period, the step gain x / rho tends to 1 / x (Eq. (9)'s tremble), and
    // when the turbulence returns s0 bursts (beyond 1e6).
    let quiet = FaultParams::LossOfExcitation {
        start: ONSET,
        duration: Some(60.0),
    };
    let (run, ..) = safeguarded(Law::Pa, quiet.clone());
    assert!(
        run.channel("gain").iter().all(|rho| *rho >= 1.0),
        "rho_min = 1"
    );
    let (p, _, after) = pure(Law::Pa, quiet);
    assert!(p.max_abs("s0", ONSET + 60.0, f64::INFINITY) > 1e6);
    assert!(after > 100.0, "{after}");
    for fault in [
        FaultParams::LongSaturation {
            start: ONSET,
            duration: Some(3.0),
            offset_v: 12.0,
        },
        FaultParams::StuckGyro {
            start: ONSET,
            duration: Some(1.0),
            value: None,
        },
        FaultParams::GyroDropout {
            start: ONSET,
            duration: Some(0.5),
            hold: false,
        },
    ] {
        safeguarded(Law::Pa, fault);
    }
}
