//! Parameters passed through an id string: `FrontierNav-Floorplan-v0:width=80,loop_prob=0.2`.
//!
//! Every procedural family has a serde parameter struct. The part of an id after the first `:`
//! is a comma-separated list of `key=value` pairs that override the fields of the preset the id
//! names; each value is parsed as the type of the field it sets (integer, number, `true`/`false`,
//! `none` for an optional field that is unset). An unknown key or a value of the wrong type is an
//! [`Error::Env`] that names the key. [`canonical_id`] writes the inverse: the base id followed by
//! the fields that differ from its preset, so `make(layout.id())` rebuilds the same layout.

use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

use crate::error::{Error, Result};

/// A parameter struct of a procedural family: serde-able, comparable, self-checking.
pub trait FamilyParams: Serialize + DeserializeOwned + Clone + PartialEq {
    /// Checks every field and every combination; the error names the field(s) at fault.
    fn validate(&self) -> Result<()>;
}

fn to_map<P: Serialize>(p: &P) -> Map<String, Value> {
    match serde_json::to_value(p) {
        Ok(Value::Object(m)) => m,
        // Parameter structs are plain structs of numbers and booleans.
        _ => unreachable!("parameter structs serialise to JSON objects"),
    }
}

/// Parses one override value as the JSON type of the field it replaces.
fn parse_value(key: &str, old: &Value, raw: &str) -> Result<Value> {
    let bad = |what: &str| Error::Env(format!("key `{key}`: expected {what}, got {raw:?}"));
    if raw == "none" {
        // Unsets an optional field; any other field rejects it when deserialised.
        return Ok(Value::Null);
    }
    Ok(match old {
        Value::Bool(_) => match raw {
            "true" => Value::Bool(true),
            "false" => Value::Bool(false),
            _ => return Err(bad("true or false")),
        },
        Value::Number(n) if n.is_f64() => {
            let v: f64 = raw.parse().map_err(|_| bad("a number"))?;
            serde_json::Number::from_f64(v)
                .map(Value::Number)
                .ok_or_else(|| bad("a finite number"))?
        }
        Value::Number(_) => {
            if let Ok(v) = raw.parse::<u64>() {
                Value::from(v)
            } else if let Ok(v) = raw.parse::<i64>() {
                Value::from(v)
            } else {
                return Err(bad("an integer"));
            }
        }
        Value::String(_) => Value::String(raw.to_string()),
        // An optional field that is unset: `none`, or a value of the field's inner type.
        Value::Null => {
            if let Ok(v) = raw.parse::<u64>() {
                Value::from(v)
            } else if let Ok(v) = raw.parse::<i64>() {
                Value::from(v)
            } else if let Some(n) = raw
                .parse::<f64>()
                .ok()
                .and_then(serde_json::Number::from_f64)
            {
                Value::Number(n)
            } else {
                match raw {
                    "true" => Value::Bool(true),
                    "false" => Value::Bool(false),
                    _ => return Err(bad("a value or `none`")),
                }
            }
        }
        Value::Array(_) | Value::Object(_) => return Err(bad("a scalar")),
    })
}

/// Applies the `key=value,...` list `overrides` (may be empty) to `preset` and validates the
/// result. `family` names the family in error messages.
pub fn apply_overrides<P: FamilyParams>(family: &str, preset: P, overrides: &str) -> Result<P> {
    let mut map = to_map(&preset);
    let mut keys: Vec<String> = map.keys().cloned().collect();
    keys.sort();
    let mut out = preset;
    for pair in overrides.split(',').filter(|s| !s.trim().is_empty()) {
        let (key, raw) = pair.split_once('=').ok_or_else(|| {
            Error::Env(format!(
                "{family}: parameter {pair:?} is not of the form key=value"
            ))
        })?;
        let (key, raw) = (key.trim(), raw.trim());
        let old = map.get(key).ok_or_else(|| {
            Error::Env(format!(
                "{family}: unknown key `{key}` (keys: {})",
                keys.join(", ")
            ))
        })?;
        let new = parse_value(key, old, raw)?;
        map.insert(key.to_string(), new);
        // Deserialise after every key, so a value the field cannot hold names its key.
        out = serde_json::from_value(Value::Object(map.clone()))
            .map_err(|e| Error::Env(format!("key `{key}`: {e} (got {raw:?})")))?;
    }
    out.validate()?;
    Ok(out)
}

fn format_value(v: &Value) -> String {
    match v {
        Value::Null => "none".into(),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// `base` followed by `:key=value,...` for every field of `params` that differs from `preset`
/// (nothing when none differs), sorted by key.
pub fn canonical_id<P: FamilyParams>(base: &str, preset: &P, params: &P) -> String {
    let (a, b) = (to_map(preset), to_map(params));
    let mut diffs: Vec<String> = b
        .iter()
        .filter(|(k, v)| a.get(*k) != Some(*v))
        .map(|(k, v)| format!("{k}={}", format_value(v)))
        .collect();
    diffs.sort();
    if diffs.is_empty() {
        base.to_string()
    } else {
        format!("{base}:{}", diffs.join(","))
    }
}

/// Checks `lo <= value <= hi` for the field `name`.
pub(crate) fn check_range<T: PartialOrd + std::fmt::Display>(
    name: &str,
    value: T,
    lo: T,
    hi: T,
) -> Result<()> {
    if value < lo || value > hi {
        return Err(Error::Env(format!(
            "`{name}` = {value} is out of range {lo}..={hi}"
        )));
    }
    Ok(())
}

/// Checks that the probability field `name` is in `[0, 1]` (and not NaN).
pub(crate) fn check_prob(name: &str, value: f64) -> Result<()> {
    if !(0.0..=1.0).contains(&value) {
        return Err(Error::Env(format!(
            "`{name}` = {value} is not a probability in [0, 1]"
        )));
    }
    Ok(())
}
