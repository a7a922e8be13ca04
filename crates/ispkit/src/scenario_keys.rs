//! The reference of every scenario key, generated from the code: the key
//! tree, types and descriptions from the JSON Schema that `schemars` derives
//! from the scenario types (their doc comments), defaults from
//! `Scenario::default()`, and accepted ranges from the validation itself
//! (each numeric key is set to probe values and the error `Experiment::new`
//! returns for it is read). `docs/scenario.md` is this module's output, and a
//! test fails if the committed file differs.

use std::fmt::Write as _;
use std::path::Path;

use ispkit_sim::SimError;
use ispkit_sim::experiment::Experiment;
use ispkit_sim::scenario::Scenario;
use serde_json::{Map, Value};

/// One key of a table.
#[derive(Debug, Clone, PartialEq)]
pub struct Key {
    /// Dotted path, e.g. `controller.pi.kp`.
    pub path: String,
    /// Type as written in TOML (`number`, `integer >= 0`, one of strings...).
    pub kind: String,
    /// Default in the default scenario, `required` or `absent`.
    pub default: String,
    /// What validation accepts (from probing it), or `-` if not probed.
    pub accepted: String,
    /// The doc comment of the field (first paragraph), with its unit.
    pub description: String,
}

/// One TOML table (or one variant of a table) and its scalar keys.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Path of the table (empty for the top level).
    pub path: String,
    /// Variant selector, e.g. `kind = "sine"`, if the table has variants.
    pub variant: Option<String>,
    /// The doc comment of the table's type or variant.
    pub description: String,
    /// Its scalar keys.
    pub keys: Vec<Key>,
    /// The type (and variant) the keys come from: tables of one owner take
    /// the same keys, with the same validation.
    pub owner: String,
}

/// The reference: every table of a scenario file, in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// The sections.
    pub sections: Vec<Section>,
}

/// A scenario with every optional table set and the variants the default
/// does not use (LuGre, RLS with safeguards, notch, current loop, motor,
/// structural mode, tracking-loop and filtered-difference rates, a
/// converter on a resolver, the sensors' documentation, back-calculation,
/// time-constant smoothing), so that their keys can be probed. Its values
/// only need to be valid.
const EVERY_TABLE: &str = r#"
[plant]
current_loop = { bandwidth_hz = 2000.0 }
motor = { torque_constant = 0.339, resistance = 4.5, supply_voltage = 28.0 }
structural_mode = { frequency_hz = 180.0, damping = 0.02, payload_fraction = 0.6 }

[plant.friction]
kind = "lu_gre"
bristles = { stiffness = 3540.0, damping = 0.02 }

[plant.friction.curve]
pos_left = { coulomb = 0.04, static = 0.06, stribeck_velocity = 0.01, exponent = 2.0, viscous = 0.02 }
pos_right = { coulomb = 0.04, static = 0.06, stribeck_velocity = 0.01, exponent = 2.0, viscous = 0.02 }
neg_left = { coulomb = 0.04, static = 0.06, stribeck_velocity = 0.01, exponent = 2.0, viscous = 0.02 }
neg_right = { coulomb = 0.04, static = 0.06, stribeck_velocity = 0.01, exponent = 2.0, viscous = 0.02 }

[sensors]
gyro = { bandwidth_hz = 150.0, part_class = "rate gyro", source = "data sheet" }
iag_resolver = { bits = 16, part_class = "resolver", source = "data sheet" }
ieg_resolver = { converter = { speed_ratio = 64, bits = 16 } }
iag_rate = { kind = "tracking_loop", bandwidth_hz = 50.0 }
oag_rate = { kind = "filtered_difference", cutoff_hz = 50.0 }

[controller]
mode = "mrac"

[controller.pi]
anti_windup = { back_calculation = { tracking_time = 0.1 } }

[controller.notch]
center_hz = 150.0
width_hz = 40.0
depth_db = 20.0

[controller.nffcs]
smoothing = { time_constant = 0.01 }

[controller.mrac]
b0 = 1.0
u_bound = 100.0

[controller.law.rls]
lambda = 0.95
p0 = 1000.0
s0_init = 0.0
safeguards = { pure = false, p_max = 1e6, rho_min = 1e-3 }

[controller.observer]
w1_filter = { cutoff_hz = 50.0 }
"#;

/// The rates the tables of [`EVERY_TABLE`] leave out: the converters'
/// velocity words (`kind = "converter"`), on IAG and OAG resolvers with
/// converters.
const CONVERTER_RATES: &str = r#"
[sensors]
iag_resolver = { converter = { speed_ratio = 64, bits = 16 } }
oag_resolver = { converter = { speed_ratio = 64, bits = 16 } }
iag_rate = { kind = "converter" }
oag_rate = { kind = "converter" }
"#;

/// Scenarios in which keys are probed, in order; the first that holds a key
/// is used: the default scenario, then [`EVERY_TABLE`] and
/// [`CONVERTER_RATES`]. All are built into the program, so its output does
/// not depend on the folder it runs in.
fn probe_bases() -> Vec<Scenario> {
    let mut bases = vec![Scenario::default()];
    for (text, name) in [
        (EVERY_TABLE, "every-table.toml"),
        (CONVERTER_RATES, "converter-rates.toml"),
    ] {
        if let Ok(s) = Scenario::from_toml(text, Path::new(name)) {
            bases.push(s);
        }
    }
    bases
}

/// `base` with the text key `path` set to `text` (added if absent), or
/// `None` when its table is not in `base` or the key holds something else.
fn with_text(base: &Scenario, path: &str, text: &str) -> Option<Scenario> {
    let mut root = toml::Value::try_from(base).ok()?;
    let (parent, name) = path.rsplit_once('.').unwrap_or(("", path));
    let mut node = &mut root;
    if !parent.is_empty() {
        for part in parent.split('.') {
            node = node.get_mut(part)?;
        }
    }
    let table = node.as_table_mut()?;
    if !matches!(table.get(name), None | Some(toml::Value::String(_))) {
        return None;
    }
    table.insert(name.to_owned(), toml::Value::String(text.to_owned()));
    root.try_into().ok()
}

/// What validation made of a probe value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Verdict {
    /// The scenario builds.
    Accepted,
    /// Refused by the validation of this key.
    Refused,
    /// Refused for something else (a file, another key): says nothing.
    Unclear,
}

struct Walker<'a> {
    defs: &'a Map<String, Value>,
    defaults: Value,
    bases: Vec<Scenario>,
    sections: Vec<Section>,
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_owned()
    } else {
        format!("{path}.{key}")
    }
}

/// Whitespace collapsed; only the first paragraph.
fn first_paragraph(text: &str) -> String {
    let para = text.split("\n\n").next().unwrap_or("");
    // Rustdoc links read as plain code here.
    para.split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .replace("[`", "`")
        .replace("`]", "`")
}

fn description(node: &Value) -> String {
    node.get("description")
        .and_then(Value::as_str)
        .unwrap_or("")
        .to_owned()
}

/// A default value as TOML-ish text.
fn show(v: &Value) -> String {
    match v {
        Value::String(s) => format!("\"{s}\""),
        Value::Null => "absent".to_owned(),
        Value::Array(a) if a.is_empty() => "[]".to_owned(),
        other => other.to_string(),
    }
}

/// An accepted interval: bounds and whether each is included.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Interval {
    lo: f64,
    lo_closed: bool,
    hi: f64,
    hi_closed: bool,
}

impl Interval {
    /// The first interval `[a, b]`, `(a, b)`, `[a, b)` or `(a, b]` of numbers
    /// in a message.
    fn find(message: &str) -> Option<Interval> {
        for (i, open) in message
            .char_indices()
            .filter(|(_, c)| matches!(c, '[' | '('))
        {
            let rest = &message[i + 1..];
            let Some(end) = rest.find([']', ')']) else {
                continue;
            };
            let Some((lo, hi)) = rest[..end].split_once(',') else {
                continue;
            };
            let (Ok(lo), Ok(hi)) = (lo.trim().parse::<f64>(), hi.trim().parse::<f64>()) else {
                continue;
            };
            // The smallest positive number as a closed bound is the code's
            // "above 0", and the largest one its "no upper bound".
            let (lo, lo_closed) = if lo > 0.0 && lo < 1e-300 {
                (0.0, false)
            } else {
                (lo, open == '[')
            };
            let (hi, hi_closed) = if hi >= 1e300 {
                (f64::INFINITY, false)
            } else {
                (hi, rest[end..].starts_with(']'))
            };
            return Some(Interval {
                lo,
                lo_closed,
                hi,
                hi_closed,
            });
        }
        None
    }

    /// Both constraints at once.
    fn intersect(self, other: Interval) -> Interval {
        let (lo, lo_closed) = if other.lo > self.lo {
            (other.lo, other.lo_closed)
        } else if other.lo < self.lo {
            (self.lo, self.lo_closed)
        } else {
            (self.lo, self.lo_closed && other.lo_closed)
        };
        let (hi, hi_closed) = if other.hi < self.hi {
            (other.hi, other.hi_closed)
        } else if other.hi > self.hi {
            (self.hi, self.hi_closed)
        } else {
            (self.hi, self.hi_closed && other.hi_closed)
        };
        Interval {
            lo,
            lo_closed,
            hi,
            hi_closed,
        }
    }
}

impl std::fmt::Display for Interval {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let num = |v: f64| {
            if v.is_infinite() {
                if v > 0.0 {
                    "inf".to_owned()
                } else {
                    "-inf".to_owned()
                }
            } else if v != 0.0 && v.abs() < 1e-4 {
                format!("{v:e}")
            } else {
                format!("{v}")
            }
        };
        write!(
            f,
            "{}{}, {}{}",
            if self.lo_closed { '[' } else { '(' },
            num(self.lo),
            num(self.hi),
            if self.hi_closed { ']' } else { ')' }
        )
    }
}

/// What an error message says is accepted: an interval, or the rule.
fn accepted_from(message: &str, probe: &str) -> Result<Interval, String> {
    if let Some(range) = Interval::find(message) {
        return Ok(range);
    }
    let above = |lo_closed| Interval {
        lo: 0.0,
        lo_closed,
        hi: f64::INFINITY,
        hi_closed: false,
    };
    if message.ends_with("must be a finite number greater than 0") {
        return Ok(above(false));
    }
    if message.ends_with("must be a finite number, 0 or greater") {
        return Ok(above(true));
    }
    // Other rules: the message without the key it starts with and without
    // the probe value.
    let rule = match message.strip_prefix('`').and_then(|m| m.split_once("`: ")) {
        Some((_, rest)) => rest,
        None => message,
    };
    let rule = if probe.len() > 3 {
        rule.replace(probe, "x")
    } else {
        match rule.strip_prefix(probe) {
            Some(rest) => format!("x{rest}"),
            None => rule.to_owned(),
        }
    };
    Err(match rule.strip_prefix("x is not accepted: ") {
        Some(rest) => rest.to_owned(),
        None => rule,
    })
}

/// Whether a validation error at `key` is about the probed `path`: the same
/// field name (a block's error names its own field, e.g.
/// `controller.nffcs.alpha` for `controller.nffcs.smoothing.alpha`).
fn same_key(key: &str, path: &str) -> bool {
    key.rsplit('.').next() == path.rsplit('.').next()
}

impl Walker<'_> {
    fn resolve<'n>(&'n self, node: &'n Value) -> (Option<&'n str>, &'n Value) {
        match node.get("$ref").and_then(Value::as_str) {
            Some(r) => {
                let name = r.trim_start_matches("#/$defs/");
                match self.defs.get(name) {
                    Some(def) => (Some(name), def),
                    None => (None, node),
                }
            }
            None => (None, node),
        }
    }

    fn default_at(&self, path: &str) -> Option<&Value> {
        let mut node = &self.defaults;
        for part in path.split('.') {
            node = node.get(part)?;
        }
        Some(node)
    }

    /// Sets the key to probe values in the first base scenario holding it and
    /// reads what the validation says.
    fn probe(&self, path: &str, integer: bool) -> String {
        let probes: &[f64] = if integer {
            &[0.0, 1e9]
        } else {
            &[-1e300, 0.0, 1e300]
        };
        for base in &self.bases {
            if base.with_value(path, 0.0).is_err() && base.with_value(path, 1.0).is_err() {
                continue;
            }
            let mut rules: Vec<String> = Vec::new();
            let mut range: Option<Interval> = None;
            let mut elsewhere: Vec<String> = Vec::new();
            for p in probes {
                let Ok(s) = base.with_value(path, *p) else {
                    continue;
                };
                match Experiment::new(&s, Path::new(".")) {
                    Ok(_) => {}
                    Err(SimError::Invalid { key, message }) if same_key(&key, path) => {
                        match accepted_from(&message, &format!("{p}")) {
                            Ok(r) => range = Some(range.map_or(r, |q| q.intersect(r))),
                            Err(rule) => {
                                if !rules.contains(&rule) {
                                    rules.push(rule);
                                }
                            }
                        }
                    }
                    Err(SimError::Invalid { key, .. }) => {
                        if !elsewhere.contains(&key) {
                            elsewhere.push(key);
                        }
                    }
                    Err(_) => {}
                }
            }
            if let Some(r) = range {
                return r.to_string();
            }
            return if rules.is_empty() && !elsewhere.is_empty() {
                let keys: Vec<String> = elsewhere.iter().map(|k| format!("`{k}`")).collect();
                format!("see {}", keys.join(", "))
            } else if rules.is_empty() {
                if integer {
                    "any".to_owned()
                } else {
                    "any finite".to_owned()
                }
            } else {
                rules.join("; ")
            };
        }
        "-".to_owned()
    }

    /// What validation accepts for a text key: its length (the longest
    /// accepted, found by bisection up to 2^20 characters), and whether an
    /// empty or blank text and a line break are refused; `-` when no probe
    /// is refused or one is refused for another key.
    fn probe_text(&self, path: &str) -> String {
        const LONGEST_PROBED: usize = 1 << 20;
        for base in &self.bases {
            let verdict = |text: &str| -> Option<Verdict> {
                let s = with_text(base, path, text)?;
                Some(match Experiment::new(&s, Path::new(".")) {
                    Ok(_) => Verdict::Accepted,
                    Err(SimError::Invalid { key, .. }) if same_key(&key, path) => Verdict::Refused,
                    Err(_) => Verdict::Unclear,
                })
            };
            let Some(word) = verdict("x") else {
                continue;
            };
            if word != Verdict::Accepted {
                return "-".to_owned();
            }
            let x = |n: usize| "x".repeat(n);
            let longest = match verdict(&x(LONGEST_PROBED)) {
                Some(Verdict::Accepted) => None,
                Some(Verdict::Refused) => {
                    // Accepted at lo, refused at hi.
                    let (mut lo, mut hi) = (1, LONGEST_PROBED);
                    while hi - lo > 1 {
                        let mid = lo + (hi - lo) / 2;
                        match verdict(&x(mid)) {
                            Some(Verdict::Accepted) => lo = mid,
                            Some(Verdict::Refused) => hi = mid,
                            _ => return "-".to_owned(),
                        }
                    }
                    Some(lo)
                }
                _ => return "-".to_owned(),
            };
            let refused = |text: &str| verdict(text) == Some(Verdict::Refused);
            let empty = refused("");
            let mut rules = vec![match (empty, longest) {
                (true, Some(n)) => format!("1 to {n} characters"),
                (false, Some(n)) => format!("0 to {n} characters"),
                (true, None) => "not empty".to_owned(),
                (false, None) => "any length".to_owned(),
            }];
            if empty && refused("   ") {
                rules.push("not blank".to_owned());
            }
            if refused("two\nlines") {
                rules.push("one line".to_owned());
            }
            // Nothing refused: the key may be free text or unused in this
            // base (a file of a variant not chosen); say nothing.
            return if rules == ["any length"] {
                "-".to_owned()
            } else {
                rules.join(", ")
            };
        }
        "-".to_owned()
    }

    fn section(
        &mut self,
        owner: &str,
        path: &str,
        variant: Option<String>,
        description: String,
    ) -> usize {
        self.sections.push(Section {
            path: path.to_owned(),
            owner: format!("{owner} {}", variant.as_deref().unwrap_or("")),
            variant,
            description,
            keys: Vec::new(),
        });
        self.sections.len() - 1
    }

    /// A struct's properties: scalars become keys of section `at`, tables
    /// and variants become sections after it.
    fn properties(&mut self, at: usize, path: &str, node: &Value, skip: Option<&str>) {
        let Some(props) = node.get("properties").and_then(Value::as_object) else {
            return;
        };
        let required: Vec<&str> = node
            .get("required")
            .and_then(Value::as_array)
            .map(|r| r.iter().filter_map(Value::as_str).collect())
            .unwrap_or_default();
        // Scalars first (TOML needs them before sub-tables), in name order.
        let mut nested = Vec::new();
        for (name, prop) in props {
            if Some(name.as_str()) == skip {
                continue;
            }
            let key_path = join(path, name);
            let doc = description(prop);
            let (optional, inner) = self.unwrap_option(prop);
            let (_, resolved) = self.resolve(inner);
            if let Some(kind) = self.scalar_kind(resolved, inner) {
                let default = match self.default_at(&key_path) {
                    Some(v) => show(v),
                    None if required.contains(&name.as_str()) => "required".to_owned(),
                    None => prop.get("default").map_or("absent".to_owned(), show),
                };
                let numeric = kind.starts_with("number") || kind.starts_with("integer");
                let accepted = if numeric {
                    self.probe(&key_path, kind.starts_with("integer"))
                } else if kind == "string" || kind == "string, optional" {
                    self.probe_text(&key_path)
                } else {
                    "-".to_owned()
                };
                let kind = if optional {
                    format!("{kind}, optional")
                } else {
                    kind
                };
                let doc = if doc.is_empty() {
                    description(resolved)
                } else {
                    doc
                };
                self.sections[at].keys.push(Key {
                    path: key_path,
                    kind,
                    default,
                    accepted,
                    description: first_paragraph(&doc),
                });
            } else {
                nested.push((key_path, doc, inner.clone()));
            }
        }
        for (key_path, doc, inner) in nested {
            self.table(&key_path, &doc, &inner);
        }
    }

    fn unwrap_option<'n>(&self, node: &'n Value) -> (bool, &'n Value) {
        if let Some(any) = node.get("anyOf").and_then(Value::as_array) {
            let non_null: Vec<&Value> = any
                .iter()
                .filter(|v| v.get("type").and_then(Value::as_str) != Some("null"))
                .collect();
            if non_null.len() == 1 && any.len() == 2 {
                return (true, non_null[0]);
            }
        }
        (false, node)
    }

    /// The TOML type of a scalar, or `None` for a table or variants of tables.
    fn scalar_kind(&self, node: &Value, raw: &Value) -> Option<String> {
        let ty = |n: &Value| -> Option<(String, bool)> {
            match n.get("type") {
                Some(Value::String(t)) => Some((t.clone(), false)),
                Some(Value::Array(ts)) => {
                    let t: Vec<&str> = ts.iter().filter_map(Value::as_str).collect();
                    let nullable = t.contains(&"null");
                    t.into_iter()
                        .find(|t| *t != "null")
                        .map(|t| (t.to_owned(), nullable))
                }
                _ => None,
            }
        };
        if let Some(one_of) = node.get("oneOf").and_then(Value::as_array) {
            // Variants that are all plain strings: an enum key.
            let names: Option<Vec<String>> = one_of
                .iter()
                .map(|v| {
                    v.get("const")
                        .and_then(Value::as_str)
                        .map(|c| format!("`\"{c}\"`"))
                })
                .collect();
            return names.map(|n| format!("one of {}", n.join(", ")));
        }
        let (t, nullable) = ty(node).or_else(|| ty(raw))?;
        let kind = match t.as_str() {
            "number" => "number".to_owned(),
            "integer" => match node.get("minimum").and_then(Value::as_f64) {
                Some(m) => format!("integer >= {m}"),
                None => "integer".to_owned(),
            },
            "boolean" => "boolean".to_owned(),
            "string" => "string".to_owned(),
            "array" => {
                let items = node.get("items").map(|i| self.resolve(i).1);
                match items.and_then(|i| i.get("type")).and_then(Value::as_str) {
                    Some("object") => return None,
                    Some(t) => format!("array of {t}"),
                    None => "array".to_owned(),
                }
            }
            _ => return None,
        };
        Some(if nullable {
            format!("{kind}, optional")
        } else {
            kind
        })
    }

    /// A table at `path` (a struct, a tagged enum of structs, or an array of
    /// tables).
    fn table(&mut self, path: &str, doc: &str, node: &Value) {
        let (optional, inner) = self.unwrap_option(node);
        let (name, def) = self.resolve(inner);
        let owner = name.unwrap_or(path).to_owned();
        let def = def.clone();
        let mut head = first_paragraph(doc);
        if optional {
            head.push_str(" (Optional: absent by default unless set below.)");
        }
        if def.get("type").and_then(Value::as_str) == Some("array") {
            if let Some(items) = def.get("items") {
                let (item_name, item) = self.resolve(items);
                let owner = item_name.unwrap_or(path).to_owned();
                let item = item.clone();
                let at = self.section(&owner, &format!("[{path}]"), None, join_text(&head, &item));
                self.properties(at, path, &item, None);
            }
            return;
        }
        if let Some(one_of) = def.get("oneOf").and_then(Value::as_array).cloned() {
            let type_doc = first_paragraph(&description(&def));
            let intro = match (head.is_empty(), type_doc.is_empty()) {
                (true, _) => type_doc.clone(),
                (false, true) => head.clone(),
                (false, false) => format!("{head} {type_doc}"),
            };
            // Plain-string variants and one-key variants holding a number
            // share one table: the key takes one of them.
            let mut shared: Option<usize> = None;
            let mut choices: Vec<String> = Vec::new();
            // One-key variants: a scalar or a table each.
            let (mut scalars, mut tables) = (0, Vec::new());
            for props in one_of
                .iter()
                .filter_map(|v| v.get("properties").and_then(Value::as_object))
                .filter(|p| p.len() == 1)
            {
                for (name, inner) in props {
                    let (_, r) = self.resolve(inner);
                    if self.scalar_kind(r, inner).is_some() {
                        scalars += 1;
                    } else {
                        tables.push(format!("`[{}]`", join(path, name)));
                    }
                }
            }
            let alternative = if scalars > 1 {
                "one of the keys here".to_owned()
            } else {
                format!("instead of {}", tables.join(" or "))
            };
            for v in one_of {
                let props = v.get("properties").and_then(Value::as_object);
                let tag = props.and_then(|p| {
                    p.iter()
                        .find(|(_, s)| s.get("const").is_some())
                        .map(|(k, s)| (k.clone(), s["const"].clone()))
                });
                let text = join_text(&intro, &v);
                if let Some((tag_key, tag_value)) = tag {
                    // Internally tagged: `kind = "..."` and the variant's keys.
                    let variant = format!("{tag_key} = {}", show(&tag_value));
                    let at = self.section(&owner, path, Some(variant), text);
                    let tag_path = join(path, &tag_key);
                    let chosen = self.default_at(&tag_path) == Some(&tag_value);
                    self.sections[at].keys.push(Key {
                        path: tag_path,
                        kind: format!("string {}", show(&tag_value)),
                        default: if chosen {
                            show(&tag_value)
                        } else {
                            "-".to_owned()
                        },
                        accepted: "-".to_owned(),
                        description: "Selects this variant.".to_owned(),
                    });
                    self.properties(at, path, &v, Some(&tag_key));
                } else if let Some(c) = v.get("const").and_then(Value::as_str) {
                    choices.push(format!("`\"{c}\"`: {}", first_paragraph(&description(&v))));
                } else if let Some(props) = props {
                    // Externally tagged: `[path.variant]`, or `variant = number`.
                    for (name, inner) in props {
                        let sub = join(path, name);
                        let (_, r) = self.resolve(inner);
                        let r = r.clone();
                        if let Some(kind) = self.scalar_kind(&r, inner) {
                            let at = *shared.get_or_insert_with(|| {
                                self.section(&owner, path, None, intro.clone())
                            });
                            let accepted = if kind.starts_with("number") {
                                self.probe(&sub, false)
                            } else {
                                "-".to_owned()
                            };
                            let default = self.default_at(&sub).map_or("absent".to_owned(), show);
                            self.sections[at].keys.push(Key {
                                path: sub,
                                kind: format!("{kind}, {alternative}"),
                                default,
                                accepted,
                                description: first_paragraph(&description(&v)),
                            });
                        } else {
                            let inner_doc = description(&r);
                            let at = self.section(
                                &owner,
                                &sub,
                                Some(format!("[{sub}]")),
                                join_text(&text, &Value::String(inner_doc)),
                            );
                            self.properties(at, &sub, &r, None);
                        }
                    }
                }
            }
            if !choices.is_empty() {
                // `key = "choice"`, or one of the tables above.
                let name = path.rsplit('.').next().unwrap_or(path);
                let parent = path.rsplit_once('.').map_or("", |p| p.0);
                let at = self.section(&owner, parent, Some(format!("{name} = ...")), intro);
                let default = self.default_at(path).map_or("absent".to_owned(), show);
                self.sections[at].keys.push(Key {
                    path: path.to_owned(),
                    kind: "string, or the table above".to_owned(),
                    default,
                    accepted: "-".to_owned(),
                    description: choices.join(" "),
                });
            }
            return;
        }
        let text = join_text(&head, &def);
        let at = self.section(&owner, path, None, text);
        self.properties(at, path, &def, None);
    }
}

/// `head` followed by the first paragraph of a node's description (or of a string).
fn join_text(head: &str, node: &Value) -> String {
    let d = match node {
        Value::String(s) => s.clone(),
        other => description(other),
    };
    let d = first_paragraph(&d);
    match (head.is_empty(), d.is_empty()) {
        (true, _) => d,
        (false, true) => head.to_owned(),
        (false, false) if head.contains(&d) => head.to_owned(),
        (false, false) => format!("{head} {d}"),
    }
}

impl Reference {
    /// Builds the reference from the code.
    pub fn generate() -> anyhow::Result<Reference> {
        let schema = serde_json::to_value(schemars::schema_for!(Scenario))?;
        let empty = Map::new();
        let defs = schema
            .get("$defs")
            .and_then(Value::as_object)
            .unwrap_or(&empty);
        let defaults = serde_json::to_value(Scenario::default())?;
        let mut w = Walker {
            defs,
            defaults,
            bases: probe_bases(),
            sections: Vec::new(),
        };
        let at = w.section("Scenario", "", None, first_paragraph(&description(&schema)));
        w.properties(at, "", &schema, None);
        let mut sections = w.sections;
        // A key not present in any probed scenario takes what the same
        // type's key accepts where it was probed.
        let probed: Vec<(String, String, String)> = sections
            .iter()
            .flat_map(|s| {
                s.keys.iter().filter(|k| k.accepted != "-").map(|k| {
                    let name = k.path.rsplit('.').next().unwrap_or("").to_owned();
                    (s.owner.clone(), name, k.accepted.clone())
                })
            })
            .collect();
        for s in &mut sections {
            for k in &mut s.keys {
                if k.accepted == "-" {
                    let name = k.path.rsplit('.').next().unwrap_or("");
                    if let Some((_, _, a)) =
                        probed.iter().find(|(o, n, _)| *o == s.owner && n == name)
                    {
                        k.accepted = a.clone();
                    }
                }
            }
        }
        Ok(Reference { sections })
    }

    /// Every key, one per line: `path  type  default  accepted  description`.
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        for s in &self.sections {
            for k in &s.keys {
                let when = s
                    .variant
                    .as_ref()
                    .filter(|v| v.contains(" = \""))
                    .map(|v| format!(" (with {v})"))
                    .unwrap_or_default();
                let _ = writeln!(
                    out,
                    "{}  [{}]  default {}  accepted {}  {}{when}",
                    k.path, k.kind, k.default, k.accepted, k.description
                );
            }
        }
        out
    }

    /// The reference as Markdown (`docs/scenario.md`).
    pub fn to_markdown(&self) -> String {
        let cell = |t: &str| t.replace('|', "\\|");
        let mut out = String::from(
            "# Scenario files: every key\n\n\
             <!-- Generated by `ispkit scenario keys --markdown` from the scenario types \
             (their doc comments), the default scenario and the validation code. \
             Do not edit: a test compares this file with the code's output. -->\n\n\
             A scenario is a TOML file; every key is optional unless its default reads \
             `required`, and unknown keys are rejected. *Default* is the value in \
             `ispkit scenario default` (`absent`: the key is not set). *Accepted* is what \
             validation accepts, read from the errors it gives (`[a, b]` closed, `(a, b)` \
             open; `any finite`: only NaN and infinities are rejected; `-`: not a number, \
             or not probed). A range that depends on other keys is the one at the \
             probed scenario: `ts` = 1 ms, a notch at 150 Hz. Units are in the \
             descriptions: SI for the plant, the paper's deg/s at the controller.\n\n\
             Tables with variants list each variant; choose one (for example \
             `kind = \"sine\"`) and set its keys.\n",
        );
        // Tables already written, to refer to instead of repeating the same keys.
        let mut written: Vec<(Vec<[String; 5]>, &str, String)> = Vec::new();
        for s in &self.sections {
            if s.keys.is_empty() && s.variant.is_none() {
                // A table that only holds tables.
                if !s.path.is_empty() {
                    let _ = write!(out, "\n## `[{}]`\n\n{}\n", s.path, s.description);
                }
                continue;
            }
            let title = if s.path.is_empty() {
                "Top level".to_owned()
            } else if let Some(array) = s.path.strip_prefix('[') {
                format!("`[[{}]]`", array.trim_end_matches(']'))
            } else {
                format!("`[{}]`", s.path)
            };
            let title = match &s.variant {
                Some(v) if v.starts_with('[') => format!("`{v}`"),
                Some(v) if v.starts_with('"') => format!("{title} = `{v}`"),
                Some(v) => format!("{title} with `{v}`"),
                None => title,
            };
            let _ = write!(out, "\n## {title}\n\n");
            if !s.description.is_empty() {
                let _ = writeln!(out, "{}\n", s.description);
            }
            if s.keys.is_empty() {
                continue;
            }
            let rows: Vec<[String; 5]> = s
                .keys
                .iter()
                .map(|k| {
                    [
                        format!("`{}`", k.path.rsplit('.').next().unwrap_or(&k.path)),
                        cell(&k.kind),
                        format!("`{}`", cell(&k.default)),
                        cell(&k.accepted),
                        cell(&k.description),
                    ]
                })
                .collect();
            if let Some((_, _, first)) = written
                .iter()
                .find(|(r, owner, _)| *r == rows && *owner == s.owner)
            {
                let _ = writeln!(out, "The same keys, defaults and ranges as {first}.");
                continue;
            }
            out.push_str("| key | type | default | accepted | description |\n");
            out.push_str("|---|---|---|---|---|\n");
            for r in &rows {
                let _ = writeln!(out, "| {} |", r.join(" | "));
            }
            written.push((rows, &s.owner, title));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_read_from_validation_messages() {
        let r = |m: &str| accepted_from(m, "-1e300").map(|i| i.to_string());
        assert_eq!(
            r("`lambda` = 1.5 is outside the accepted range [0.9, 0.999]").unwrap(),
            "[0.9, 0.999]"
        );
        // The code's "above 0" and "no upper bound".
        assert_eq!(
            r("`alpha` = 0 is outside the accepted range [2.2250738585072014e-308, 1]").unwrap(),
            "(0, 1]"
        );
        assert_eq!(
            r("`kp` = -1 is outside the accepted range [0, 1.7976931348623157e308]").unwrap(),
            "[0, inf)"
        );
        assert_eq!(
            r("the angle reaches 95 deg; it must stay within (-90, 90) deg").unwrap(),
            "(-90, 90)"
        );
        assert_eq!(
            r("0 must be a finite number greater than 0").unwrap(),
            "(0, inf)"
        );
        assert_eq!(
            accepted_from("`v_max`: must be greater than v_min", "0"),
            Err("must be greater than v_min".to_owned())
        );
        assert_eq!(
            accepted_from("1000000000 is not accepted: 0 or 8 to 24", "1000000000"),
            Err("0 or 8 to 24".to_owned())
        );
        // Two probes, two sides of one rule.
        let low = Interval::find("[0, 1.7976931348623157e308]").unwrap();
        let high = Interval::find("(-5, 120]").unwrap();
        assert_eq!(low.intersect(high).to_string(), "[0, 120]");
    }

    #[test]
    fn every_key_of_the_default_scenario_is_documented_with_its_default() {
        let reference = Reference::generate().unwrap();
        let keys: Vec<&Key> = reference.sections.iter().flat_map(|s| &s.keys).collect();
        let default = toml::Value::try_from(Scenario::default()).unwrap();
        let mut leaves = Vec::new();
        fn walk(v: &toml::Value, path: String, out: &mut Vec<(String, toml::Value)>) {
            match v {
                toml::Value::Table(t) => {
                    for (k, v) in t {
                        walk(v, join(&path, k), out);
                    }
                }
                other => out.push((path, other.clone())),
            }
        }
        walk(&default, String::new(), &mut leaves);
        assert!(leaves.len() > 100, "{}", leaves.len());
        for (path, value) in leaves {
            let shown = match &value {
                toml::Value::String(s) => format!("\"{s}\""),
                toml::Value::Float(f) => serde_json::to_string(f).unwrap(),
                other => other.to_string(),
            };
            // A key of a table with variants is listed once per variant
            // that has it; the default variant's entry holds the default.
            let key = keys
                .iter()
                .find(|k| k.path == path && k.default == shown)
                .unwrap_or_else(|| panic!("{path} = {shown} is not in the reference"));
            assert!(!key.description.is_empty(), "{path} has no description");
        }
        // Ranges come from validation: spot checks against the paper's blocks.
        let at = |p: &str| keys.iter().find(|k| k.path == p).unwrap().accepted.clone();
        assert_eq!(at("controller.law.projection.lambda"), "(0, 1]");
        assert_eq!(at("timing.ts"), "(0, inf)");
        assert_eq!(at("sensors.iag_rate.damping"), "[0.1, 5]");
        assert_eq!(at("controller.notch.depth_db"), "[0, 120]");
        // Every sensor key, the converter's and the documentation's
        // included, with what validation accepts.
        assert_eq!(
            at("sensors.iag_resolver.bits"),
            "0 (not quantized) or 8 to 32"
        );
        assert_eq!(at("sensors.iag_resolver.converter.bits"), "[8, 24]");
        assert_eq!(at("sensors.oeg_resolver.converter.speed_ratio"), "[1, 128]");
        assert_eq!(at("sensors.iag_resolver.converter.damping"), "[0.3, 5]");
        for key in [
            "sensors.gyro.part_class",
            "sensors.gyro.source",
            "sensors.iag_resolver.part_class",
            "sensors.oeg_resolver.source",
        ] {
            assert_eq!(
                at(key),
                "1 to 1000 characters, not blank, one line",
                "{key}"
            );
        }
        assert!(
            reference
                .sections
                .iter()
                .any(|s| s.path == "sensors.oag_rate"
                    && s.variant.as_deref() == Some("kind = \"converter\""))
        );
    }
}
