//! A target catalogue: one spacecraft with its constraints, and the targets an observation
//! scheduler moves between. Every ordered pair of targets is a slew ([`Catalogue::pair`]), so a
//! catalogue of `n` targets is `n (n - 1)` slews: what `slew table` plans (docs/table.md).
//!
//! ```json
//! {"name": "survey", "scenario": {a scenario without "name", "initial" and "target"},
//!  "reference": {"quaternion": [0, 0, 0, 1]},
//!  "targets": [{"name": "crab", "quaternion": [...]},
//!              {"name": "vela", "axis": [0, 0, 1], "angle_deg": 40},
//!              {"name": "grb", "sensor": "telescope", "direction": [0.6, 0.8, 0]}]}
//! ```
//!
//! A whole attitude (`quaternion`, or `axis` + `angle_deg`) is the same as a start and as an
//! end. A sensor direction is roll-free as an end (the optimiser chooses the roll, as a
//! scenario's roll-free target); as a start it is taken at its roll zero from the catalogue's
//! `reference` attitude (identity if absent): the attitude the shortest turn of that sensor
//! from the reference reaches, so that a start is always one definite attitude.

use serde_json::{Map, Value};

use crate::domain::attitude::Quaternion;
use crate::domain::error::{End, Result, SlewError};
use crate::domain::json::read_strict;
use crate::domain::roll::RollFree;
use crate::domain::scenario::{Scenario, MAX_NAME_CHARS};
use crate::pipeline::load::{with_settings, Loaded};

/// The most targets a catalogue may list (a table of them is about 10^8 slews).
pub const MAX_TARGETS: usize = 10_000;

/// The longest target name: a pair's scenario is named `FROM to TO`, and a scenario name is at
/// most `domain::scenario::MAX_NAME_CHARS` (100) characters.
pub const MAX_TARGET_NAME_CHARS: usize = 40;

/// One target of the catalogue.
#[derive(Debug, Clone)]
pub struct Target {
    /// Its name (unique in the catalogue; no commas, quotes or control characters, so that a
    /// CSV row and a `--pairs` line need no quoting).
    pub name: String,
    /// As an end: the target object as written, less its name (a scenario's `target`).
    end: Value,
    /// As a start: a scenario's `initial`.
    start: Value,
}

/// A validated catalogue.
#[derive(Debug, Clone)]
pub struct Catalogue {
    /// The file it was read from (errors and rows name it).
    pub file: String,
    /// Its name.
    pub name: String,
    /// The scenario every pair shares, without `name`, `initial` and `target`.
    base: Map<String, Value>,
    /// The targets, in the file's order.
    pub targets: Vec<Target>,
}

impl Catalogue {
    /// Reads and validates the catalogue at `path`: the fields, every target's form, and every
    /// target as a start and as an end of a slew (the pairs of the cycle `0 -> 1 -> ... -> 0`
    /// are each checked as a scenario, so an end inside a cone, a sensor direction no roll can
    /// reach or two targets at the same attitude are refused here, naming the target).
    pub fn load(path: &str) -> Result<Self> {
        Self::from_value(path, read_strict(path, "catalogue")?)
    }

    /// [`Catalogue::load`] on JSON already read; `file` names it in errors.
    pub fn from_value(file: &str, raw: Value) -> Result<Self> {
        let err = |field: &str, message: &str| SlewError::input(file, field, message);
        let Value::Object(top) = raw else {
            return Err(err(
                "",
                "expected a JSON object with name, scenario and targets",
            ));
        };
        for key in top.keys() {
            if !["name", "scenario", "reference", "targets"].contains(&key.as_str()) {
                return Err(err(
                    key,
                    "unknown field; expected name, scenario, reference or targets",
                ));
            }
        }
        let name = match top.get("name") {
            Some(Value::String(s))
                if !s.trim().is_empty()
                    && s.chars().count() <= MAX_NAME_CHARS
                    && !s.chars().any(char::is_control) =>
            {
                s.clone()
            }
            _ => {
                return Err(err(
                    "name",
                    &format!(
                        "expected a string of 1 to {MAX_NAME_CHARS} characters, no control                          characters"
                    ),
                ))
            }
        };
        let Some(Value::Object(base)) = top.get("scenario") else {
            return Err(err("scenario", "expected a scenario object"));
        };
        for key in ["name", "initial", "target"] {
            if base.contains_key(key) {
                return Err(err(
                    &format!("scenario.{key}"),
                    "expected no name, initial or target in the catalogue's scenario: each \
                     pair of targets is named and posed by the table",
                ));
            }
        }
        let reference = match top.get("reference") {
            None => serde_json::json!({"quaternion": [0.0, 0.0, 0.0, 1.0]}),
            Some(v @ Value::Object(_)) => whole_attitude(file, "reference", v)?,
            Some(_) => return Err(err(
                "reference",
                "expected an attitude object, {\"quaternion\": [...]} or {\"axis\", \"angle_deg\"}",
            )),
        };
        let Some(Value::Array(list)) = top.get("targets") else {
            return Err(err("targets", "expected an array of targets"));
        };
        if list.len() < 2 || list.len() > MAX_TARGETS {
            return Err(err(
                "targets",
                &format!("expected 2 to {MAX_TARGETS} targets, got {}", list.len()),
            ));
        }
        let mut catalogue = Catalogue {
            file: file.to_string(),
            name,
            base: base.clone(),
            targets: Vec::with_capacity(list.len()),
        };
        let mut seen = std::collections::HashMap::new();
        for (i, entry) in list.iter().enumerate() {
            let field = format!("targets[{i}]");
            let target = catalogue.target(&field, entry, &reference)?;
            if let Some(first) = seen.insert(target.name.clone(), i) {
                return Err(err(
                    &format!("{field}.name"),
                    &format!(
                        "'{}' is also targets[{first}]'s name; expected unique names",
                        target.name
                    ),
                ));
            }
            catalogue.targets.push(target);
        }
        let n = catalogue.targets.len();
        for i in 0..n {
            catalogue.pair(i, (i + 1) % n)?;
        }
        Ok(catalogue)
    }

    /// The scenario of the slew from target `from` to target `to` (indices), named `FROM to TO`,
    /// validated with both its stages' settings (the catalogue's `scenario.ipso` and
    /// `scenario.lgl`). An error names the catalogue and the targets.
    pub fn pair(&self, from: usize, to: usize) -> Result<Loaded> {
        let (a, b) = (&self.targets[from], &self.targets[to]);
        let mut raw = self.base.clone();
        raw.insert(
            "name".into(),
            Value::String(format!("{} to {}", a.name, b.name)),
        );
        raw.insert("initial".into(), a.start.clone());
        raw.insert("target".into(), b.end.clone());
        Scenario::from_value(&self.file, Value::Object(raw))
            .and_then(with_settings)
            .map_err(|e| match e {
                SlewError::Input {
                    field,
                    message,
                    end,
                    ..
                } => SlewError::input(
                    &self.file,
                    renamed(&field, end, from, to),
                    format!("the slew from '{}' to '{}': {message}", a.name, b.name),
                ),
                other => other,
            })
    }

    /// The index of the target named `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.targets.iter().position(|t| t.name == name)
    }

    /// One target entry validated: its name and form; a sensor direction's start resolved at
    /// its roll zero from `reference`.
    fn target(&self, field: &str, entry: &Value, reference: &Value) -> Result<Target> {
        let err =
            |f: &str, message: String| SlewError::input(&self.file, format!("{field}{f}"), message);
        let Value::Object(map) = entry else {
            return Err(err("", "expected a target object".into()));
        };
        let name = match map.get("name") {
            Some(Value::String(s)) => s.clone(),
            _ => return Err(err(".name", "expected a string".into())),
        };
        if name.trim().is_empty()
            || name.chars().count() > MAX_TARGET_NAME_CHARS
            || name.chars().any(|c| c.is_control() || c == ',' || c == '"')
        {
            return Err(err(
                ".name",
                format!(
                    "expected 1 to {MAX_TARGET_NAME_CHARS} characters, no commas, quotes or \
                     control characters, got {name:?}"
                ),
            ));
        }
        let mut end = map.clone();
        end.remove("name");
        let end = Value::Object(end);
        let start = if end.get("sensor").is_some() || end.get("direction").is_some() {
            self.roll_zero(field, &end, reference)?
        } else {
            whole_attitude(&self.file, field, &end)?
        };
        Ok(Target { name, end, start })
    }

    /// A sensor-direction target's start: its roll zero from `reference` (module docs), from a
    /// scenario posing it as the end of a slew from the reference with the cones left out (the
    /// reference itself need not be clear of them; the start is checked with the pairs).
    fn roll_zero(&self, field: &str, end: &Value, reference: &Value) -> Result<Value> {
        let mut raw = self.base.clone();
        for key in ["keep_out", "keep_in"] {
            raw.remove(key);
        }
        if let Some(Value::Array(sensors)) = raw.get_mut("sensors") {
            for s in sensors.iter_mut().filter_map(Value::as_object_mut) {
                s.remove("keep_out");
            }
        }
        for key in ["rate_limit", "lgl", "ipso"] {
            raw.remove(key);
        }
        raw.insert("name".into(), Value::String("roll zero".into()));
        raw.insert("initial".into(), reference.clone());
        raw.insert("target".into(), end.clone());
        let scenario =
            Scenario::from_value(&self.file, Value::Object(raw)).map_err(|e| match e {
                SlewError::Input {
                    field: f, message, ..
                } => SlewError::input(&self.file, f.replacen("target", field, 1), message),
                other => other,
            })?;
        let roll: &RollFree = scenario.roll_free.as_ref().ok_or_else(|| {
            SlewError::input(&self.file, field, "expected a sensor and a direction")
        })?;
        Ok(quaternion_value(&roll.reference))
    }
}

/// A whole attitude as written (`quaternion`, or `axis` + `angle_deg`), its form checked; its
/// numbers are checked with the pairs' scenarios.
fn whole_attitude(file: &str, field: &str, v: &Value) -> Result<Value> {
    let Value::Object(map) = v else {
        return Err(SlewError::input(file, field, "expected an attitude object"));
    };
    let keys: Vec<&str> = map.keys().map(String::as_str).collect();
    let ok = matches!(keys.as_slice(), ["quaternion"])
        || (keys.len() == 2 && keys.contains(&"axis") && keys.contains(&"angle_deg"));
    if !ok {
        return Err(SlewError::input(
            file,
            field,
            format!(
                "expected one of: \"quaternion\"; \"axis\" and \"angle_deg\"; \"sensor\" and \
                 \"direction\" (a target only), got the fields {keys:?}"
            ),
        ));
    }
    Ok(v.clone())
}

/// `{"quaternion": q}`.
fn quaternion_value(q: &Quaternion) -> Value {
    serde_json::json!({ "quaternion": q })
}

/// A pair scenario's error field as the catalogue's: `initial.x` is the start target's,
/// `target.x` the end target's, and so is an error about one end found through another field
/// (a cone that holds the end: its `end`, set by `domain::pointing::ends_clear`).
fn renamed(field: &str, end: Option<End>, from: usize, to: usize) -> String {
    match end {
        Some(End::Initial) => format!("targets[{from}]"),
        Some(End::Target) => format!("targets[{to}]"),
        None => {
            if let Some(rest) = field.strip_prefix("initial") {
                format!("targets[{from}]{rest}")
            } else if let Some(rest) = field.strip_prefix("target") {
                format!("targets[{to}]{rest}")
            } else {
                format!("scenario.{field}")
                    .trim_end_matches('.')
                    .to_string()
            }
        }
    }
}
