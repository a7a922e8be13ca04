//! Faults injected from the scenario: a list of timed events that break a
//! sensor, take the excitation away, change the plant, drive the control
//! voltage into its bound or bring the observer's geometry near its
//! singularity. The default is no fault at all, and a scenario without faults
//! runs the very same arithmetic as before faults existed (the fault code is
//! not even visited).
//!
//! In a scenario, each fault is one `[[faults]]` table with its `kind`, its
//! `start` (s) and, except where noted, its `duration` (s; absent: to the end
//! of the run):
//!
//! ```toml
//! [[faults]]
//! kind = "gyro_dropout"      # the gyro gives NaN (or, hold = true, its reading at the onset)
//! start = 12.0               # s
//! duration = 0.5             # s
//! hold = false
//!
//! [[faults]]
//! kind = "loss_of_excitation"   # the carrier stops: every carrier rate is 0
//! start = 12.0
//! duration = 60.0
//! ```
//!
//! | kind | effect | parameters |
//! |---|---|---|
//! | `gyro_dropout` | the gyro reads NaN, or holds its reading at the fault's onset | `hold` (bool, default false) |
//! | `gyro_spikes` | `amplitude` (deg/s) added to the gyro reading every `interval` (s), alternating in sign | `amplitude`, `interval` (default 0.05 s) |
//! | `stuck_gyro` | the gyro reads a constant: `value` (deg/s) or its reading at the fault's onset | `value` (optional) |
//! | `resolver_glitch` | the chosen resolver's reading jumps by `jump_deg` (deg), or reads NaN | `resolver` (`iag`, `oag`, `ieg`, `oeg`), `jump_deg` (optional) |
//! | `loss_of_excitation` | the carrier's rates about every axis are 0 | none |
//! | `plant_change` | the true friction levels times `friction_scale`, the motor constant `K_e` times `ke_scale` | `friction_scale`, `ke_scale` (both default 1, positive) |
//! | `long_saturation` | `offset_v` (V) added to the amplifier input behind the controller's bound (a drive-electronics fault); large enough, the control voltage sits at its bound throughout | `offset_v` |
//! | `observer_singularity` | the inner elevation gimbal is turned so that `theta_e + theta_E = elevation_sum_deg` (deg), near 90 deg where the observer's `cos(theta_e + theta_E)` of Eq. (18) vanishes | `elevation_sum_deg` (default 89.5, in (-180, 180)) |
//!
//! A fault is active for the periods `k` with `start <= k ts < start +
//! duration` (both rounded to whole periods). Faults may overlap; for the
//! gyro the last listed active one wins, plant changes multiply.
//!
//! # What the tests find (`tests/faults.rs`)
//!
//! On the CB-1 gimbal with the MRAC of Fig. 5 and the observer of Eq. (18),
//! faults from 12 s on. With the safeguards on (the adaptive law's
//! [`Safeguards::default`], the supervisor, conditional anti-windup) no NaN
//! or infinity leaves a block, `s0` stays in its projection set `[-1, 1]`,
//! and the isolation over a turbulence period starting 2 s after each fault
//! clears is within 10 % of the period's before it. A permanent plant change
//! (friction doubled, `K_e` -30 %) settles to a new steady isolation (about
//! 8.8 % from 3.3 %: the compensator's model is now wrong). The supervisor
//! falls back at once on a gyro dropout (a non-finite input) and returns
//! after its recovery time; its weight is the recorded `fallback` channel.
//!
//! With the paper's pure laws (no supervisor, no anti-windup) every output
//! stays finite too, but the faults show what the safeguards are for:
//! - loss of excitation for a minute winds the fading-memory RLS covariance
//!   up: with `x = w2(k-1)` near 0, `P` grows by `1 / lambda` a period, from
//!   about 5 to about 2e32; when the turbulence returns `s0` bursts (beyond
//!   1e6) and the isolation is lost for good, the voltage at its bound. The
//!   PA fails the same way through its decaying `rho`;
//! - a long saturation (12 V behind the 10 V bound for 3 s) winds the PI
//!   integrator up and bursts `s0`: the voltage never leaves its bound again;
//! - a permanent plant change drives the RLS's `s0` out of the stable set
//!   for good (about 9): isolation about 300 %;
//! - a held or stuck gyro, spikes and the observer's singularity make the
//!   observer report a wrong turbulence, finite and so unflagged: `s0` leaves
//!   the set of stable models (up to about 19 for a stuck gyro) and the
//!   voltage reaches its bound, then recovers;
//! - a short NaN dropout and resolver glitches are ridden out by the blocks'
//!   own handling of non-finite values (hold), with or without safeguards.
//!
//! [`Safeguards::default`]: ispkit_core::adaptive_law::Safeguards::default

use serde::{Deserialize, Serialize};

use crate::error::{SimError, finite, positive};

/// Which resolver a glitch hits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum ResolverId {
    /// The inner azimuth gimbal's (`theta2_hat`).
    Iag,
    /// The outer azimuth gimbal's (`theta_A`).
    Oag,
    /// The inner elevation gimbal's (`theta_e`).
    Ieg,
    /// The outer elevation gimbal's (`theta_E`).
    Oeg,
}

fn default_interval() -> f64 {
    0.05
}

fn one() -> f64 {
    1.0
}

fn default_elevation_sum() -> f64 {
    89.5
}

/// One timed fault, as the scenario's `[[faults]]` tables give it. Times in
/// s; `duration` absent: to the end of the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FaultParams {
    /// The gyro reads NaN, or (`hold`) keeps its reading at the fault's onset.
    GyroDropout {
        /// Start, s.
        start: f64,
        /// Length, s.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        duration: Option<f64>,
        /// Hold the reading at the onset instead of reading NaN.
        #[serde(default)]
        hold: bool,
    },
    /// `amplitude` added to the gyro reading once every `interval`,
    /// alternating in sign, from the first faulty period on.
    GyroSpikes {
        /// Start, s.
        start: f64,
        /// Length, s.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        duration: Option<f64>,
        /// Size of a spike, deg/s.
        amplitude: f64,
        /// Time between spikes, s (at least one period).
        #[serde(default = "default_interval")]
        interval: f64,
    },
    /// The gyro reads a constant.
    StuckGyro {
        /// Start, s.
        start: f64,
        /// Length, s.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        duration: Option<f64>,
        /// The constant reading, deg/s; absent: the reading at the fault's onset.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        value: Option<f64>,
    },
    /// A resolver's reading jumps, or reads NaN.
    ResolverGlitch {
        /// Start, s.
        start: f64,
        /// Length, s.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        duration: Option<f64>,
        /// The resolver.
        resolver: ResolverId,
        /// The jump, deg; absent: the reading is NaN.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        jump_deg: Option<f64>,
    },
    /// The carrier stops: its rates about every axis are 0.
    LossOfExcitation {
        /// Start, s.
        start: f64,
        /// Length, s.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        duration: Option<f64>,
    },
    /// The true plant changes (the controller's models do not).
    PlantChange {
        /// Start, s.
        start: f64,
        /// Length, s; absent: for the rest of the run.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        duration: Option<f64>,
        /// Factor on every Coulomb and static friction level, positive.
        #[serde(default = "one")]
        friction_scale: f64,
        /// Factor on the motor/amplifier constant `K_e`, positive.
        #[serde(default = "one")]
        ke_scale: f64,
    },
    /// An offset on the amplifier input behind the controller's bound.
    LongSaturation {
        /// Start, s.
        start: f64,
        /// Length, s.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        duration: Option<f64>,
        /// The offset, V.
        offset_v: f64,
    },
    /// The elevation gimbals near the observer's singularity.
    ObserverSingularity {
        /// Start, s.
        start: f64,
        /// Length, s.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        duration: Option<f64>,
        /// `theta_e + theta_E` during the fault, deg, in (-180, 180).
        #[serde(default = "default_elevation_sum")]
        elevation_sum_deg: f64,
    },
}

impl FaultParams {
    /// The fault's start, s.
    pub fn start(&self) -> f64 {
        self.timing().0
    }

    /// The fault's length, s (`None`: to the end of the run).
    pub fn duration(&self) -> Option<f64> {
        self.timing().1
    }

    /// The start and the length every kind of fault has.
    fn timing(&self) -> (f64, Option<f64>) {
        match self {
            FaultParams::GyroDropout {
                start, duration, ..
            }
            | FaultParams::GyroSpikes {
                start, duration, ..
            }
            | FaultParams::StuckGyro {
                start, duration, ..
            }
            | FaultParams::ResolverGlitch {
                start, duration, ..
            }
            | FaultParams::LossOfExcitation {
                start, duration, ..
            }
            | FaultParams::PlantChange {
                start, duration, ..
            }
            | FaultParams::LongSaturation {
                start, duration, ..
            }
            | FaultParams::ObserverSingularity {
                start, duration, ..
            } => (*start, *duration),
        }
    }

    /// The end of the fault, s (infinite without a duration).
    pub fn end(&self) -> f64 {
        self.start() + self.duration().unwrap_or(f64::INFINITY)
    }

    /// Validates the fault for control period `ts` (s); errors name
    /// `prefix.field` (e.g. `faults[2].duration`).
    pub fn try_build(&self, prefix: &str, ts: f64) -> Result<Fault, SimError> {
        let key = |f: &str| format!("{prefix}.{f}");
        let start = finite(&key("start"), self.start())?;
        if start < 0.0 {
            return Err(SimError::invalid(
                key("start"),
                format!("must be 0 s or later, got {start}"),
            ));
        }
        let first = (start / ts).round();
        let end = match self.duration() {
            None => u64::MAX,
            Some(d) => {
                let d = positive(&key("duration"), d)?;
                let n = (d / ts).round().max(1.0);
                (first + n).min(1e18) as u64
            }
        };
        let first = first.min(1e18) as u64;
        let action = match *self {
            FaultParams::GyroDropout { hold, .. } => Action::Gyro(if hold {
                GyroFault::Hold
            } else {
                GyroFault::Nan
            }),
            FaultParams::GyroSpikes {
                amplitude,
                interval,
                ..
            } => {
                let amplitude = finite(&key("amplitude"), amplitude)?;
                let interval = positive(&key("interval"), interval)?;
                let every = (interval / ts).round();
                if !(1.0..=1e12).contains(&every) {
                    return Err(SimError::invalid(
                        key("interval"),
                        format!("{interval} s is {every} periods of {ts} s; accepted: 1 to 1e12"),
                    ));
                }
                Action::Gyro(GyroFault::Spikes {
                    amplitude,
                    every: every as u64,
                })
            }
            FaultParams::StuckGyro { value, .. } => Action::Gyro(match value {
                None => GyroFault::Hold,
                Some(v) => GyroFault::Value(finite(&key("value"), v)?),
            }),
            FaultParams::ResolverGlitch {
                resolver, jump_deg, ..
            } => Action::Resolver(
                resolver,
                match jump_deg {
                    None => f64::NAN,
                    Some(j) => finite(&key("jump_deg"), j)?,
                },
            ),
            FaultParams::LossOfExcitation { .. } => Action::Quiet,
            FaultParams::PlantChange {
                friction_scale,
                ke_scale,
                ..
            } => Action::Plant {
                friction: positive(&key("friction_scale"), friction_scale)?,
                ke: positive(&key("ke_scale"), ke_scale)?,
            },
            FaultParams::LongSaturation { offset_v, .. } => {
                Action::DriveOffset(finite(&key("offset_v"), offset_v)?)
            }
            FaultParams::ObserverSingularity {
                elevation_sum_deg, ..
            } => {
                let s = finite(&key("elevation_sum_deg"), elevation_sum_deg)?;
                if !(s > -180.0 && s < 180.0) {
                    return Err(SimError::invalid(
                        key("elevation_sum_deg"),
                        format!("must be in (-180, 180) deg, got {s}"),
                    ));
                }
                Action::Elevation(s.to_radians())
            }
        };
        Ok(Fault { first, end, action })
    }
}

/// What a gyro fault does to the reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GyroFault {
    /// NaN.
    Nan,
    /// The reading at the fault's first period.
    Hold,
    /// A constant, deg/s.
    Value(f64),
    /// `amplitude` (deg/s) every `every` periods, alternating in sign.
    Spikes {
        /// deg/s.
        amplitude: f64,
        /// Periods between spikes, `>= 1`.
        every: u64,
    },
}

/// What a fault does while it is active.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// To the gyro reading.
    Gyro(GyroFault),
    /// To a resolver's reading: a jump, deg (NaN: the reading is NaN).
    Resolver(ResolverId, f64),
    /// Carrier rates 0.
    Quiet,
    /// Factors on the true friction levels and `K_e`.
    Plant {
        /// On every Coulomb and static level.
        friction: f64,
        /// On `K_e`.
        ke: f64,
    },
    /// Offset on the amplifier input, V.
    DriveOffset(f64),
    /// `theta_e + theta_E`, rad.
    Elevation(f64),
}

/// A validated fault, in periods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// First faulty period.
    pub first: u64,
    /// First period after the fault (`u64::MAX`: never).
    pub end: u64,
    /// What it does.
    pub action: Action,
}

impl Fault {
    /// Whether period `k` is faulty.
    pub fn is_active(&self, k: u64) -> bool {
        (self.first..self.end).contains(&k)
    }
}

/// What the active faults do at one period, for every lane.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ActiveFaults {
    /// The gyro fault, and whether this is its first period.
    pub gyro: Option<(GyroFault, bool)>,
    /// The spike to add to the gyro reading this period, deg/s (0: none).
    pub spike: f64,
    /// Jumps on the IAG, OAG, IEG and OEG resolvers' readings, deg (NaN:
    /// the reading is NaN; 0: none).
    pub resolver: [f64; 4],
    /// Whether the carrier is still.
    pub quiet: bool,
    /// Factors on the true friction levels and `K_e`.
    pub plant: [f64; 2],
    /// Offset on the amplifier input, V.
    pub drive_offset: f64,
    /// `theta_e + theta_E`, rad, imposed by turning the inner elevation gimbal.
    pub elevation_sum: Option<f64>,
}

/// A scenario's faults, validated.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FaultSchedule {
    faults: Vec<Fault>,
}

impl FaultSchedule {
    /// Validates `params` (the scenario's `faults`) for control period `ts`.
    pub fn try_build(params: &[FaultParams], ts: f64) -> Result<FaultSchedule, SimError> {
        let faults = params
            .iter()
            .enumerate()
            .map(|(i, f)| f.try_build(&format!("faults[{i}]"), ts))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(FaultSchedule { faults })
    }

    /// Whether there is no fault.
    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }

    /// The faults.
    pub fn faults(&self) -> &[Fault] {
        &self.faults
    }

    /// What is active at period `k`; `None` when nothing is.
    pub fn at(&self, k: u64) -> Option<ActiveFaults> {
        let mut now = ActiveFaults {
            plant: [1.0; 2],
            ..ActiveFaults::default()
        };
        let mut any = false;
        for f in self.faults.iter().filter(|f| f.is_active(k)) {
            any = true;
            match f.action {
                Action::Gyro(g) => {
                    now.gyro = Some((g, k == f.first));
                    now.spike = match g {
                        GyroFault::Spikes { amplitude, every } => {
                            let n = (k - f.first) / every;
                            if !(k - f.first).is_multiple_of(every) {
                                0.0
                            } else if n.is_multiple_of(2) {
                                amplitude
                            } else {
                                -amplitude
                            }
                        }
                        _ => 0.0,
                    };
                }
                Action::Resolver(r, jump) => {
                    now.resolver[r as usize] = jump;
                }
                Action::Quiet => now.quiet = true,
                Action::Plant { friction, ke } => {
                    now.plant[0] *= friction;
                    now.plant[1] *= ke;
                }
                Action::DriveOffset(v) => now.drive_offset += v,
                Action::Elevation(s) => now.elevation_sum = Some(s),
            }
        }
        any.then_some(now)
    }
}

impl GyroFault {
    /// The faulty reading, given the sensor's own `reading` (deg/s), the
    /// `held` one (the reading at the fault's onset) and this period's `spike`.
    pub fn apply(&self, reading: f64, held: f64, spike: f64) -> f64 {
        match *self {
            GyroFault::Nan => f64::NAN,
            GyroFault::Hold => held,
            GyroFault::Value(v) => v,
            GyroFault::Spikes { .. } => reading + spike,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::fixtures::toml_error;

    fn parse(text: &str) -> Result<Vec<FaultParams>, String> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct F {
            faults: Vec<FaultParams>,
        }
        toml::from_str::<F>(text)
            .map(|f| f.faults)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn faults_are_timed_in_whole_periods() {
        let f = parse(
            "[[faults]]\nkind = \"gyro_dropout\"\nstart = 1.0\nduration = 0.0025\n\
             [[faults]]\nkind = \"plant_change\"\nstart = 2.0\nfriction_scale = 2.0\nke_scale = 0.7\n",
        )
        .unwrap();
        let s = FaultSchedule::try_build(&f, 1e-3).unwrap();
        // 0.0025 s at 1 ms: 2.5 periods rounds (half away from zero) to 3.
        assert_eq!(s.faults()[0].first, 1000);
        assert_eq!(s.faults()[0].end, 1003);
        assert_eq!(s.faults()[1].end, u64::MAX);
        assert!(s.at(999).is_none());
        let a = s.at(1000).unwrap();
        assert_eq!(a.gyro, Some((GyroFault::Nan, true)));
        assert_eq!(s.at(1002).unwrap().gyro, Some((GyroFault::Nan, false)));
        assert!(s.at(1003).is_none());
        let p = s.at(5_000_000).unwrap();
        assert_eq!(
            p.plant.map(f64::to_bits),
            [2.0f64.to_bits(), 0.7f64.to_bits()]
        );
        assert!(p.gyro.is_none() && !p.quiet);
    }

    #[test]
    fn spikes_alternate_at_their_interval() {
        let f = parse(
            "[[faults]]\nkind = \"gyro_spikes\"\nstart = 0.0\nduration = 1.0\namplitude = 5.0\ninterval = 0.01\n",
        )
        .unwrap();
        let s = FaultSchedule::try_build(&f, 1e-3).unwrap();
        let spikes: Vec<(u64, f64)> = (0..40)
            .filter_map(|k| s.at(k).map(|a| (k, a.spike)))
            .filter(|(_, x)| *x != 0.0)
            .collect();
        assert_eq!(spikes, [(0, 5.0), (10, -5.0), (20, 5.0), (30, -5.0)]);
    }

    #[test]
    fn bad_faults_name_their_key_and_range() {
        let cases = [
            (
                "kind = \"gyro_dropout\"\nstart = -1.0",
                "`faults[0].start`",
                "0 s or later",
            ),
            (
                "kind = \"gyro_dropout\"\nstart = 1.0\nduration = 0.0",
                "`faults[0].duration`",
                "greater than 0",
            ),
            (
                "kind = \"plant_change\"\nstart = 1.0\nke_scale = -0.3",
                "`faults[0].ke_scale`",
                "greater than 0",
            ),
            (
                "kind = \"gyro_spikes\"\nstart = 1.0\namplitude = 1.0\ninterval = 1e-5",
                "`faults[0].interval`",
                "1 to 1e12",
            ),
            (
                "kind = \"observer_singularity\"\nstart = 1.0\nelevation_sum_deg = 180.0",
                "`faults[0].elevation_sum_deg`",
                "(-180, 180)",
            ),
        ];
        for (body, key, what) in cases {
            let f = parse(&format!("[[faults]]\n{body}\n")).unwrap();
            let e = FaultSchedule::try_build(&f, 1e-3).unwrap_err().to_string();
            assert!(e.starts_with(key) && e.contains(what), "{e}");
        }
        // Unknown kinds and keys are parse errors naming them.
        let e = parse("[[faults]]\nkind = \"gyro_melt\"\nstart = 1.0\n").unwrap_err();
        assert!(e.contains("gyro_melt") && e.contains("gyro_dropout"), "{e}");
        let e =
            parse("[[faults]]\nkind = \"gyro_dropout\"\nstart = 1.0\nhodl = true\n").unwrap_err();
        assert!(e.contains("hodl"), "{e}");
        let e = parse("[[faults]]\nkind = \"resolver_glitch\"\nstart = 1.0\nresolver = \"xyz\"\n")
            .unwrap_err();
        assert!(e.contains("xyz") && e.contains("iag"), "{e}");
    }

    #[test]
    fn a_scenario_takes_faults_and_names_a_bad_one() {
        use crate::scenario::Scenario;
        use std::path::Path;
        let text = "[[faults]]\nkind = \"loss_of_excitation\"\nstart = 1.0\nduration = 2.0\n\
                    [[faults]]\nkind = \"long_saturation\"\nstart = 1.0\noffset_v = inf\n";
        let s = Scenario::from_toml(text, Path::new("f.toml")).unwrap();
        assert_eq!(s.faults.len(), 2);
        let e = crate::experiment::Experiment::new(&s, Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("`faults[1].offset_v`") && e.contains("finite"),
            "{e}"
        );
        // Without faults the scenario's TOML has no `faults` at all.
        assert!(!Scenario::default().to_toml().unwrap().contains("faults"));
        let e = toml_error("[[faults]]\nstart = 1.0\n", "f.toml");
        assert!(e.starts_with("f.toml: ") && e.contains("kind"), "{e}");
    }

    #[test]
    fn every_kind_round_trips_through_toml() {
        let all = vec![
            FaultParams::GyroDropout {
                start: 1.0,
                duration: Some(0.5),
                hold: true,
            },
            FaultParams::GyroSpikes {
                start: 1.0,
                duration: None,
                amplitude: 3.0,
                interval: 0.1,
            },
            FaultParams::StuckGyro {
                start: 1.0,
                duration: Some(1.0),
                value: Some(0.2),
            },
            FaultParams::ResolverGlitch {
                start: 1.0,
                duration: Some(1.0),
                resolver: ResolverId::Ieg,
                jump_deg: None,
            },
            FaultParams::LossOfExcitation {
                start: 1.0,
                duration: Some(60.0),
            },
            FaultParams::PlantChange {
                start: 1.0,
                duration: None,
                friction_scale: 2.0,
                ke_scale: 0.7,
            },
            FaultParams::LongSaturation {
                start: 1.0,
                duration: Some(3.0),
                offset_v: 12.0,
            },
            FaultParams::ObserverSingularity {
                start: 1.0,
                duration: Some(1.0),
                elevation_sum_deg: 89.5,
            },
        ];
        #[derive(Serialize, Deserialize)]
        struct F {
            faults: Vec<FaultParams>,
        }
        let text = toml::to_string(&F {
            faults: all.clone(),
        })
        .unwrap();
        assert_eq!(parse(&text).unwrap(), all, "{text}");
    }
}
