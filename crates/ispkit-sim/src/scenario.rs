//! Scenarios: everything one experiment needs, as a TOML file.
//!
//! Every key has a default (the CB-1 benchmark's value where CB-1 has one),
//! unknown keys are rejected, and validation errors name the key path and the
//! accepted range. `ispkit scenario default` prints the default scenario.

use std::path::{Path, PathBuf};

use ispkit_core::controller::ControllerParams;
use ispkit_core::friction::{ImprovedStribeckParams, StribeckParams};
use serde::{Deserialize, Serialize};

use crate::carrier::{CarrierParams, ElevationParams};
use crate::environment::EnvironmentParams;
use ispkit_core::Range;

use crate::error::{SimError, check};
use crate::plant::PlantParams;
use crate::sensors::{GyroParams, RateEstimatorParams, ResolverParams};
pub use crate::timing::{SUBSTEPS_RANGE, TS_RANGE};

/// Which of the paper's closed loops the experiment runs (DESIGN §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Topology {
    /// The carrier turbulence moves the platform; the controller isolates it
    /// (Fig. 1 with PI or PI + NFFCS, Fig. 5 with MRAC). Metric: Eq. (1) on
    /// the payload's inertial rate `w1`.
    #[default]
    Isolation,
    /// The carrier is still; the MRAC makes `w2` track the reversed turbulence
    /// `-w` of the `carrier.yaw` profile (Fig. 3). Metric: Eq. (1) on the
    /// tracking error `w2 + w`.
    Tracking,
}

/// Timing of the digital controller and the integration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct TimingParams {
    /// Velocity-loop (control) period, s.
    pub ts: f64,
    /// RK4 substeps per control period.
    pub substeps: u32,
    /// Length of the run, s.
    pub duration: f64,
}

impl Default for TimingParams {
    /// CB-1: 1 ms, 10 substeps, 12 s.
    fn default() -> Self {
        TimingParams {
            ts: 1e-3,
            substeps: 10,
            duration: 12.0,
        }
    }
}

/// The window over which isolation (Eq. (1)) is measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct MetricParams {
    /// Start of stable operation: samples with `t >= settle` are measured, s.
    pub settle: f64,
    /// Length of the window, s; absent: to the end of the run.
    pub length: Option<f64>,
}

impl Default for MetricParams {
    /// CB-1: from 6 s to the end (one turbulence period of 6 s).
    fn default() -> Self {
        MetricParams {
            settle: 6.0,
            length: None,
        }
    }
}

/// The sensors of the platform.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct SensorParams {
    /// Rate gyro on the IAG (gives `w1`).
    pub gyro: GyroParams,
    /// Resolver of the IAG (gives `theta2_hat`).
    pub iag_resolver: ResolverParams,
    /// Resolver of the OAG (gives `theta_A`).
    pub oag_resolver: ResolverParams,
    /// Resolver of the IEG (gives `theta_e`).
    pub ieg_resolver: ResolverParams,
    /// Resolver of the OEG (gives `theta_E`).
    pub oeg_resolver: ResolverParams,
    /// How `w2_hat` is obtained from the IAG resolver.
    pub iag_rate: RateEstimatorParams,
    /// How `w2A_hat` is obtained from the OAG resolver.
    pub oag_rate: RateEstimatorParams,
    /// Use the true turbulence instead of the observer of Eq. (18) (an ideal
    /// observer, as CB-1 and the paper's simulation of Section III.D assume).
    pub ideal_observer: bool,
}

/// The friction model the compensator (NFFCS) uses: never the plant's truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum CompensatorParams {
    /// A model given in the scenario, SI.
    Curve(ImprovedStribeckParams),
    /// A model file written by `ispkit identify --out` (TOML), relative to
    /// the scenario's folder.
    File(PathBuf),
}

impl Default for CompensatorParams {
    /// CB-1's compensator: the CB-1 curve.
    fn default() -> Self {
        CompensatorParams::Curve(ImprovedStribeckParams::uniform(StribeckParams::default()))
    }
}

/// How many experiments, and from which seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentsParams {
    /// Number of experiments of a campaign (each its own seed and environment).
    pub count: u32,
    /// Base seed; experiment `i` uses `experiment_seed(seed, i)`.
    pub seed: u64,
}

impl Default for ExperimentsParams {
    fn default() -> Self {
        ExperimentsParams { count: 1, seed: 1 }
    }
}

/// A whole experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Short name, used in reports.
    pub name: String,
    /// What the scenario is for.
    pub description: String,
    /// Which closed loop runs.
    pub topology: Topology,
    /// Control period, substeps, duration.
    pub timing: TimingParams,
    /// Isolation window.
    pub metric: MetricParams,
    /// The inner azimuth gimbal.
    pub plant: PlantParams,
    /// The carrier's motion (the turntable).
    pub carrier: CarrierParams,
    /// A time-varying velocity-loop reference added to `controller.u_ref`,
    /// deg/s (e.g. the identification signal of Eq. (20)); absent: constant.
    pub reference: Option<crate::carrier::ProfileParams>,
    /// The elevation gimbals' angles.
    pub elevation: ElevationParams,
    /// Gyro, resolvers, rate estimates, observer.
    pub sensors: SensorParams,
    /// The controller (mode, PI, notch, NFFCS, MRAC, adaptive law, observer filters).
    pub controller: ControllerParams,
    /// The compensator's friction model.
    pub compensator: CompensatorParams,
    /// What changes from one experiment to the next.
    pub environment: EnvironmentParams,
    /// Campaign size and seed.
    pub experiments: ExperimentsParams,
    /// Timed faults, none by default: `[[faults]]` tables, each with a `kind`
    /// (`gyro_dropout`, `gyro_spikes`, `stuck_gyro`, `resolver_glitch`,
    /// `loss_of_excitation`, `plant_change`, `long_saturation`,
    /// `observer_singularity`), a `start` and a `duration` (s; absent: to
    /// the end) and the kind's own keys, as the module `ispkit_sim::faults`
    /// lists them with their units.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<crate::faults::FaultParams>,
}

impl Default for Scenario {
    /// CB-1 in `nffcs` mode.
    fn default() -> Self {
        Scenario {
            name: "default".to_owned(),
            description: "The CB-1 benchmark plant and controller (PI + NFFCS).".to_owned(),
            topology: Topology::Isolation,
            timing: TimingParams::default(),
            metric: MetricParams::default(),
            plant: PlantParams::default(),
            carrier: CarrierParams::default(),
            reference: None,
            elevation: ElevationParams::default(),
            sensors: SensorParams {
                ideal_observer: true,
                ..SensorParams::default()
            },
            controller: ControllerParams::default(),
            compensator: CompensatorParams::default(),
            environment: EnvironmentParams::default(),
            experiments: ExperimentsParams::default(),
            faults: Vec::new(),
        }
    }
}

/// Accepted `timing.duration`, s (and 1 to 1e10 periods).
pub const DURATION_RANGE: Range = Range::POSITIVE;
/// Accepted `metric.settle`, s (and before the end of the run).
pub const SETTLE_RANGE: Range = ispkit_core::isolation::SETTLE_RANGE;

pub mod keys;

impl Scenario {
    /// Parses TOML; `name` (the file) is used in messages.
    pub fn from_toml(text: &str, name: &Path) -> Result<Scenario, SimError> {
        toml::from_str(text).map_err(|e| SimError::Parse {
            file: name.to_owned(),
            message: unknown_key_line(text, &e).unwrap_or_else(|| e.to_string()),
        })
    }

    /// Reads a scenario file.
    pub fn read(path: &Path) -> Result<Scenario, SimError> {
        let text = crate::input::read_toml_text(path)?;
        Self::from_toml(&text, path)
    }

    /// The scenario with every file it names (the compensator's model, the
    /// recorded carrier and reference profiles) made absolute against
    /// `base`, the folder its relative paths were resolved from: a copy
    /// written elsewhere (`ispkit run --out`) runs as the original did.
    pub fn with_absolute_files(&self, base: &Path) -> Scenario {
        let absolute = |p: &Path| -> PathBuf {
            if p.as_os_str().is_empty() || p.is_absolute() {
                p.to_owned()
            } else {
                std::path::absolute(base.join(p)).unwrap_or_else(|_| base.join(p))
            }
        };
        let profile = |p: &mut crate::carrier::ProfileParams| {
            if let crate::carrier::ProfileParams::Recorded { file, .. } = p {
                *file = absolute(file);
            }
        };
        let mut s = self.clone();
        if let CompensatorParams::File(f) = &mut s.compensator {
            *f = absolute(f);
        }
        profile(&mut s.carrier.roll);
        profile(&mut s.carrier.pitch);
        profile(&mut s.carrier.yaw);
        if let Some(r) = &mut s.reference {
            profile(r);
        }
        s
    }

    /// The scenario as TOML.
    pub fn to_toml(&self) -> Result<String, SimError> {
        toml::to_string(self).map_err(|e| SimError::invalid("", e))
    }

    /// Number of control periods of one run.
    pub fn periods(&self) -> Result<usize, SimError> {
        let ts = check("timing.ts", self.timing.ts, TS_RANGE)?;
        let duration = check("timing.duration", self.timing.duration, DURATION_RANGE)?;
        let n = (duration / ts).round();
        if !(1.0..=1e10).contains(&n) {
            return Err(SimError::invalid(
                "timing.duration",
                format!("gives {n} periods of {ts} s; accepted: 1 to 1e10"),
            ));
        }
        Ok(n as usize)
    }
}

/// For an unknown key, the parser points at the table that holds it; this
/// finds the key's own line in that table (a user misspelled it there) and
/// says so: `line 39: `frequncy_hz = 0.17` in [carrier.yaw]: unknown field
/// ...`. `None` for any other error, or if the key is not found.
fn unknown_key_line(text: &str, e: &toml::de::Error) -> Option<String> {
    let message = e.message();
    let rest = message.strip_prefix("unknown field `")?;
    let key = &rest[..rest.find('`')?];
    let start = e.span()?.start;
    // The table's header line (0-based), and the lines of that table.
    let header = text.get(..start)?.matches('\n').count();
    let lines: Vec<&str> = text.lines().collect();
    let table = lines.get(header)?.trim();
    let inner = format!("{}.", table.trim_end_matches(']'));
    for (i, line) in lines.iter().enumerate().skip(header + 1) {
        // Stop at the next table that is not one of this table's own
        // (an untagged table reports the header of the outermost one).
        let t = line.trim_start();
        if t.starts_with('[') && !t.starts_with(&inner) {
            break;
        }
        // `key =` at the line's start or inside an inline table.
        let is_key = line.match_indices(key).any(|(at, _)| {
            let before = line[..at].chars().next_back();
            let after = line[at + key.len()..].trim_start();
            !before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '-')
                && after.starts_with('=')
        });
        if is_key {
            return Some(format!(
                "line {}: `{}` in {table}: {message}",
                i + 1,
                line.trim()
            ));
        }
    }
    None
}

/// Where the key of an invalid setting (`SimError::Invalid`) is written in
/// the scenario file `file`: its line and column (1-based), as for unknown
/// keys. A key the file does not set (a default) is placed at the deepest
/// table of its path the file writes; `None` if the file writes none of it
/// or cannot be read again.
pub fn place_in_file(file: &Path, e: &SimError) -> Option<(usize, usize)> {
    let SimError::Invalid { key, .. } = e else {
        return None;
    };
    let text = std::fs::read_to_string(file).ok()?;
    key_place(&text, key)
}

/// The line and column (1-based) of the key path `key` (`controller.pi.kp`,
/// `faults[1].start`) in the TOML `text`, or of the deepest part of it that
/// the text holds.
pub fn key_place(text: &str, key: &str) -> Option<(usize, usize)> {
    use toml::de::{DeTable, DeValue};
    let root = DeTable::parse(text).ok()?;
    let mut table: &DeTable<'_> = root.get_ref();
    let mut found: Option<usize> = None;
    for part in key.split('.') {
        let (name, index) = match part.split_once('[') {
            Some((n, i)) => (n, i.trim_end_matches(']').parse::<usize>().ok()),
            None => (part, None),
        };
        let Some((k, v)) = table.iter().find(|(k, _)| k.get_ref().as_ref() == name) else {
            break;
        };
        found = Some(k.span().start);
        let v = match (v.get_ref(), index) {
            (DeValue::Array(a), Some(i)) => match a.get(i) {
                Some(item) => {
                    found = Some(item.span().start);
                    item
                }
                None => break,
            },
            _ => v,
        };
        match v.get_ref() {
            DeValue::Table(t) => table = t,
            _ => break,
        }
    }
    let at = found?;
    let before = text.get(..at)?;
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    Some((line, column))
}

/// Validates each block of a controller under its own scenario path (so a
/// bad `kp` is reported as `controller.pi.kp`).
pub fn validate_controller(c: &ControllerParams, ts: f64) -> Result<(), SimError> {
    use ispkit_core::adaptive_law::LawParams;
    let core = SimError::core;
    c.pi.try_build(ts).map_err(|e| core("controller.pi", e))?;
    if let Some(n) = &c.notch {
        n.try_build(ts).map_err(|e| core("controller.notch", e))?;
    }
    c.nffcs
        .try_build(ts)
        .map_err(|e| core("controller.nffcs", e))?;
    c.mrac.try_build().map_err(|e| core("controller.mrac", e))?;
    match &c.law {
        LawParams::Projection(p) => p.try_build().map(|_| ()),
        LawParams::Rls(p) => p.try_build().map(|_| ()),
    }
    .map_err(|e| {
        let prefix = match c.law {
            LawParams::Projection(_) => "controller.law.projection",
            LawParams::Rls(_) => "controller.law.rls",
        };
        core(prefix, e)
    })?;
    c.observer
        .try_build(ts)
        .map_err(|e| core("controller.observer", e))?;
    c.supervisor
        .try_build(ts)
        .map_err(|e| core("controller.supervisor", e))?;
    Ok(())
}

impl Scenario {
    /// A copy with the numeric key `key` (a dotted path such as
    /// `plant.inertia` or `carrier.yaw.frequency_hz`) set to `value`: the
    /// mechanism behind sweeps over any numeric key. An integer key (such as
    /// `timing.substeps`) takes `value` rounded, and rejects a fractional one.
    pub fn with_value(&self, key: &str, value: f64) -> Result<Scenario, SimError> {
        let mut root = toml::Value::try_from(self).map_err(|e| SimError::invalid(key, e))?;
        let node = entry_mut(&mut root, key)?;
        set_number(node, key, value)?;
        root.try_into()
            .map_err(|e: toml::de::Error| SimError::invalid(key, e.message()))
    }

    /// The value of the key `key` (a dotted path, as in
    /// [`with_value`](Scenario::with_value)): a number, a string, a boolean,
    /// or a table or array of them.
    ///
    /// # Errors
    ///
    /// [`SimError::Invalid`] naming the first part of the path that is not
    /// there, with the keys that are.
    pub fn value(&self, key: &str) -> Result<toml::Value, SimError> {
        let mut root = toml::Value::try_from(self).map_err(|e| SimError::invalid(key, e))?;
        entry_mut(&mut root, key).map(|v| v.clone())
    }

    /// A copy with the key `key` set to `value`. A number is set as by
    /// [`with_value`](Scenario::with_value); any other value replaces one of
    /// its own kind (a string a string, a boolean a boolean, a table a
    /// table), and the scenario is read back, so a string that names no
    /// variant (`controller.mode = "fast"`) is refused with the parser's
    /// message.
    ///
    /// # Errors
    ///
    /// [`SimError::Invalid`] naming `key`: no such key, a value of another
    /// kind, or one the scenario's types do not accept.
    pub fn with_toml_value(&self, key: &str, value: toml::Value) -> Result<Scenario, SimError> {
        let mut root = toml::Value::try_from(self).map_err(|e| SimError::invalid(key, e))?;
        let node = entry_mut(&mut root, key)?;
        match value {
            toml::Value::Float(v) => set_number(node, key, v)?,
            toml::Value::Integer(i) => match node {
                toml::Value::Integer(old) => *old = i,
                _ => set_number(node, key, i as f64)?,
            },
            other if other.same_type(node) => *node = other,
            other => {
                return Err(SimError::invalid(
                    key,
                    format!("holds {}, got {}", node.type_str(), other.type_str()),
                ));
            }
        }
        root.try_into()
            .map_err(|e: toml::de::Error| SimError::invalid(key, e.message()))
    }
}

/// The value at the dotted path `key` inside `root`, or an error naming the
/// first part that is not there and the keys that are.
fn entry_mut<'a>(root: &'a mut toml::Value, key: &str) -> Result<&'a mut toml::Value, SimError> {
    let mut node = root;
    let mut path = String::new();
    for part in key.split('.') {
        let table = match node {
            toml::Value::Table(t) => t,
            _ => {
                return Err(SimError::invalid(
                    key,
                    format!("`{path}` is not a table of keys"),
                ));
            }
        };
        let known: Vec<String> = table.keys().cloned().collect();
        node = table.get_mut(part).ok_or_else(|| {
            SimError::invalid(
                key,
                format!(
                    "no key `{part}`{}; the keys there are: {}",
                    if path.is_empty() {
                        String::new()
                    } else {
                        format!(" in `{path}`")
                    },
                    known.join(", ")
                ),
            )
        })?;
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(part);
    }
    Ok(node)
}

/// Sets the numeric `node` (the key `key`) to `value`: an integer key takes
/// it rounded, and refuses a fractional one.
fn set_number(node: &mut toml::Value, key: &str, value: f64) -> Result<(), SimError> {
    match node {
        toml::Value::Float(f) => *f = value,
        toml::Value::Integer(i) => {
            if value.fract() != 0.0 || !value.is_finite() || value.abs() > 9.0e15 {
                return Err(SimError::invalid(
                    key,
                    format!("takes an integer, got {}", ispkit_core::error::Num(value)),
                ));
            }
            *i = value as i64;
        }
        other => {
            return Err(SimError::invalid(
                key,
                format!("is not a numeric key (it holds {})", other.type_str()),
            ));
        }
    }
    Ok(())
}

/// What the tests of the scenario's parts share.
#[cfg(test)]
pub(crate) mod fixtures {
    use std::path::Path;

    use super::Scenario;

    /// The message of the error of reading `text` as scenario file `file`.
    pub(crate) fn toml_error(text: &str, file: &str) -> String {
        Scenario::from_toml(text, Path::new(file))
            .unwrap_err()
            .to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::toml_error;
    use super::*;

    #[test]
    fn a_key_path_reads_what_was_set() {
        let s = Scenario::default()
            .with_value("controller.mrac.b0", 0.25)
            .unwrap();
        assert_eq!(
            s.value("controller.mrac.b0").unwrap(),
            toml::Value::Float(0.25)
        );
        assert!(s.value("controller.mrac").unwrap().is_table());
        let e = s.value("controller.mracc.b0").unwrap_err().to_string();
        assert!(e.contains("no key `mracc` in `controller`"), "{e}");
    }

    #[test]
    fn a_toml_value_replaces_one_of_its_kind() {
        let s = Scenario::default();
        let t = s
            .with_toml_value("timing.substeps", toml::Value::Integer(3))
            .unwrap();
        assert_eq!(t.timing.substeps, 3);
        let t = s
            .with_toml_value("name", toml::Value::String("mine".into()))
            .unwrap();
        assert_eq!(t.name, "mine");
        let e = s
            .with_toml_value("timing.ts", toml::Value::String("fast".into()))
            .unwrap_err()
            .to_string();
        assert!(e.contains("`timing.ts`: holds float, got string"), "{e}");
        // A string that names no variant is refused by the types.
        let e = s.with_toml_value("controller.mode", toml::Value::String("fast".into()));
        assert!(e.is_err());
    }

    #[test]
    fn an_invalid_value_is_placed_on_its_line() {
        let text = "name = \"x\"\n\n[controller.pi]\nki = 1.0\nkp = -1\n\n[[faults]]\nkind = \"gyro_dropout\"\nstart = 1.0\n[[faults]]\nkind = \"gyro_dropout\"\nstart = -1.0\n";
        assert_eq!(key_place(text, "controller.pi.kp"), Some((5, 1)));
        assert_eq!(key_place(text, "faults[1].start"), Some((12, 1)));
        // A default under a table the file writes: the table's place.
        assert_eq!(key_place(text, "controller.pi.v_max").map(|p| p.0), Some(3));
        assert_eq!(key_place(text, "plant.inertia"), None);
        // An inline table: the key's own column.
        let inline = "[plant]\nmotor = { torque_constant = 0.3, resistance = -4.5, supply_voltage = 28.0 }\n";
        assert_eq!(key_place(inline, "plant.motor.resistance"), Some((2, 34)));
        let s = Scenario::from_toml(text, Path::new("x.toml")).unwrap();
        let e = crate::experiment::Experiment::new(&s, Path::new("."))
            .err()
            .unwrap();
        assert!(e.to_string().starts_with("`controller.pi.kp`"), "{e}");
    }

    #[test]
    fn a_misspelled_key_is_reported_on_its_own_line() {
        // The parser points at the table; the message names the key's line,
        // in a plain table and in an inline table of a sub-table.
        let text = "[carrier.yaw]\nkind = \"sine\"\n\namplitude = 1.0\nfrequncy_hz = 0.5\n";
        let e = toml_error(text, "s.toml");
        assert!(
            e.contains("line 5: `frequncy_hz = 0.5` in [carrier.yaw]: unknown field `frequncy_hz`"),
            "{e}"
        );
        let text = "[plant.friction]\nkind = \"static\"\n\n[plant.friction.curve]\npos_left = { coulomb = 0.04, stribeck_vel = 0.01 }\n";
        let e = toml_error(text, "s.toml");
        assert!(
            e.contains("line 5: ") && e.contains("unknown field `stribeck_vel`"),
            "{e}"
        );
        // Other errors keep the parser's own message.
        let e = toml_error("[timing\n", "s.toml");
        assert!(e.contains("line 1"), "{e}");
    }

    #[test]
    fn the_default_scenario_round_trips_through_toml() {
        let s = Scenario::default();
        let text = s.to_toml().unwrap();
        let back = Scenario::from_toml(&text, Path::new("default.toml")).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn unknown_keys_are_rejected_with_their_place() {
        let e = toml_error("[plant]\ninertial = 0.1\n", "s.toml");
        assert!(e.starts_with("s.toml: "), "{e}");
        assert!(e.contains("inertial") && e.contains("line 2"), "{e}");
        let e = toml_error("[timing]\nts = \"fast\"\n", "s.toml");
        assert!(e.contains("ts") && e.contains("line 2"), "{e}");
    }

    #[test]
    fn any_numeric_key_can_be_set_by_its_path() {
        let s = Scenario::default();
        let t = s.with_value("carrier.yaw.frequency_hz", 0.5).unwrap();
        assert_eq!(
            toml::Value::try_from(&t).unwrap()["carrier"]["yaw"]["frequency_hz"].as_float(),
            Some(0.5)
        );
        let t = s.with_value("plant.inertia", 0.08).unwrap();
        assert!((t.plant.inertia - 0.08).abs() < 1e-15);
        let t = s.with_value("timing.substeps", 20.0).unwrap();
        assert_eq!(t.timing.substeps, 20);
        assert!(s.with_value("timing.substeps", 2.5).is_err());
        let e = s.with_value("plant.inertiaa", 1.0).unwrap_err().to_string();
        assert!(
            e.contains("no key `inertiaa` in `plant`") && e.contains("inertia"),
            "{e}"
        );
        let e = s.with_value("name", 1.0).unwrap_err().to_string();
        assert!(e.contains("not a numeric key"), "{e}");
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        #[test]
        fn mutated_scenarios_never_panic_and_say_why(
            flips in proptest::collection::vec((0usize..4000, proptest::prelude::any::<u8>()), 1..8)
        ) {
            let mut bytes = Scenario::default().to_toml().unwrap().into_bytes();
            for (i, b) in flips {
                let n = bytes.len();
                bytes[i % n] = b;
            }
            let text = String::from_utf8_lossy(&bytes);
            match Scenario::from_toml(&text, Path::new("fuzz.toml")) {
                Ok(s) => {
                    // It parsed: building it either works or names a key.
                    if let Err(e) = crate::experiment::Experiment::new(&s, Path::new(".")) {
                        proptest::prop_assert!(!e.to_string().is_empty());
                    }
                }
                Err(e) => proptest::prop_assert!(e.to_string().starts_with("fuzz.toml: ")),
            }
        }
    }

    #[test]
    fn periods_follow_from_timing() {
        let s = Scenario::default();
        assert_eq!(s.periods().unwrap(), 12_000);
        let mut bad = s.clone();
        bad.timing.ts = 0.0;
        assert!(bad.periods().unwrap_err().to_string().contains("timing.ts"));
    }
}
