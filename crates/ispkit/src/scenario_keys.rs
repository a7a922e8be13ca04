//! The reference of every scenario key, generated from the code: the key
//! tree, types and descriptions (with their units) from the JSON Schema that
//! `schemars` derives from the scenario types (their doc comments), defaults
//! from `Scenario::default()`, and accepted ranges from the simulator's table
//! of them ([`ispkit_sim::scenario::keys`]), the constants its validation
//! checks with. `docs/scenario.md` is this module's output (written by
//! [`render`]), and a test fails if the committed file differs.

mod render;

use ispkit_sim::scenario::Scenario;
use ispkit_sim::scenario::keys;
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
    /// What validation accepts (from the simulator's table), or `-` for a
    /// key that is not a number or a documentation text.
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

struct Walker<'a> {
    defs: &'a Map<String, Value>,
    defaults: Value,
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
                let accepted = accepted(&key_path, &kind);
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
                            let accepted = accepted(&sub, &kind);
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
            sections: Vec::new(),
        };
        let at = w.section("Scenario", "", None, first_paragraph(&description(&schema)));
        w.properties(at, "", &schema, None);
        Ok(Reference {
            sections: w.sections,
        })
    }
}

/// What the key at `path` of type `kind` accepts, from the simulator's
/// table (numbers and texts), or `-`.
fn accepted(path: &str, kind: &str) -> String {
    let listed = ["number", "integer", "string"]
        .iter()
        .any(|t| kind.starts_with(t) && !kind.starts_with("string \""));
    match keys::accepted(path) {
        Some(a) if listed => a.to_string(),
        _ => "-".to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        // Ranges come from the validation's data: spot checks against the paper's blocks.
        let at = |p: &str| keys.iter().find(|k| k.path == p).unwrap().accepted.clone();
        assert_eq!(at("controller.law.projection.lambda"), "(0, 1]");
        assert_eq!(at("timing.ts"), "(0, inf)");
        assert_eq!(at("sensors.iag_rate.damping"), "[0.1, 5]");
        assert_eq!(at("controller.notch.depth_db"), "[0, 120]");
        assert_eq!(at("controller.pi.kp"), "[0, inf)");
        assert_eq!(at("controller.observer.min_denominator"), "(0, 1]");
        assert_eq!(at("environment.initial_angle_std"), "[0, 45]");
        assert_eq!(at("carrier.yaw.components.frequency_hz"), "[0, inf)");
        // Every numeric key has what it accepts.
        for k in &keys {
            if k.kind.starts_with("number") || k.kind.starts_with("integer") {
                assert_ne!(k.accepted, "-", "{}: nothing accepted", k.path);
            }
        }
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
