//! Reading JSON strictly: a duplicate key is an error (serde_json keeps the last silently, so
//! `"inertia": [-1, 1, 1], "inertia": [1, 1, 1]` would pass), files are bounded in size, and
//! a syntax error quotes its line, shortened, so the field is named even where the parser
//! stops before it knows it.

use std::fmt;

use serde::de::{self, Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_json::{Map, Number, Value};

use crate::domain::error::{Result, SlewError};

/// The largest input file read, in bytes: a scenario, guess or plan is kilobytes; a file far
/// larger is refused before it is read (a 100 MB array would otherwise take gigabytes).
pub const MAX_FILE_BYTES: u64 = 16 * 1024 * 1024;

/// The most characters of a line quoted in a syntax error.
const QUOTE_CHARS: usize = 120;

/// Reads the JSON file at `path` (`what` says what it should be, for the error).
pub fn read_strict(path: &str, what: &str) -> Result<Value> {
    let cannot =
        |e: std::io::Error| SlewError::input(path, "", format!("cannot read the {what}: {e}"));
    let size = std::fs::metadata(path).map_err(cannot)?.len();
    if size > MAX_FILE_BYTES {
        return Err(SlewError::input(
            path,
            "",
            format!("the {what} is {size} bytes; expected at most {MAX_FILE_BYTES}"),
        ));
    }
    let text = std::fs::read_to_string(path).map_err(cannot)?;
    parse_strict(path, &text)
}

/// Parses `text` (from `file`) as JSON, refusing duplicate keys. An error names the field
/// path the parser had reached (`inertia[1]` for a `1e400` there), and quotes the line.
pub fn parse_strict(file: &str, text: &str) -> Result<Value> {
    let mut deserializer = serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize::<_, Strict>(&mut deserializer).map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." { String::new() } else { path };
        json_error(file, &field, text, e.inner())
    })?;
    deserializer
        .end()
        .map_err(|e| json_error(file, "", text, &e))?;
    Ok(value.0)
}

/// A JSON syntax error at `field` (empty: the file), with the offending line quoted
/// (shortened around the column).
fn json_error(file: &str, field: &str, text: &str, e: &serde_json::Error) -> SlewError {
    let line = text.lines().nth(e.line().saturating_sub(1)).unwrap_or("");
    let chars: Vec<char> = line.chars().collect();
    let quoted = if line.trim().is_empty() {
        String::new()
    } else if chars.len() <= QUOTE_CHARS {
        format!(" (line {}: `{}`)", e.line(), line.trim())
    } else {
        let end = e.column().clamp(QUOTE_CHARS, chars.len());
        let start = end - QUOTE_CHARS;
        let excerpt: String = chars[start..end].iter().collect();
        format!(" (line {}, before column {end}: `...{excerpt}`)", e.line())
    };
    let hint = if e.to_string().contains("out of range") {
        "; numbers must be finite"
    } else {
        ""
    };
    SlewError::input(file, field, format!("not valid JSON: {e}{quoted}{hint}"))
}

/// A JSON value whose objects have no duplicate keys.
struct Strict(Value);

impl<'de> Deserialize<'de> for Strict {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        deserializer.deserialize_any(StrictVisitor).map(Strict)
    }
}

struct StrictVisitor;

impl<'de> Visitor<'de> for StrictVisitor {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any JSON value")
    }

    fn visit_bool<E>(self, v: bool) -> std::result::Result<Value, E> {
        Ok(Value::Bool(v))
    }

    fn visit_i64<E>(self, v: i64) -> std::result::Result<Value, E> {
        Ok(Value::Number(v.into()))
    }

    fn visit_u64<E>(self, v: u64) -> std::result::Result<Value, E> {
        Ok(Value::Number(v.into()))
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<Value, E> {
        Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| E::custom("numbers must be finite"))
    }

    fn visit_str<E>(self, v: &str) -> std::result::Result<Value, E> {
        Ok(Value::String(v.to_string()))
    }

    fn visit_string<E>(self, v: String) -> std::result::Result<Value, E> {
        Ok(Value::String(v))
    }

    fn visit_unit<E>(self) -> std::result::Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_none<E>(self) -> std::result::Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_some<D: Deserializer<'de>>(self, d: D) -> std::result::Result<Value, D::Error> {
        Strict::deserialize(d).map(|s| s.0)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<Value, A::Error> {
        let mut out = Vec::new();
        while let Some(Strict(v)) = seq.next_element()? {
            out.push(v);
        }
        Ok(Value::Array(out))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> std::result::Result<Value, A::Error> {
        let mut out = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if out.contains_key(&key) {
                return Err(de::Error::custom(format!(
                    "duplicate key `{key}` (each key may appear once in an object)"
                )));
            }
            let Strict(v) = map.next_value()?;
            out.insert(key, v);
        }
        Ok(Value::Object(out))
    }
}

/// The pointer path of the first `null` in `v` outside a `scenario` key: serde_json writes a
/// NaN or an infinity as `null`, so a guess or plan serialised with one would lie and fail to
/// read back. Every writer of results checks it (the embedded scenario is the input as given).
pub fn first_null(v: &serde_json::Value) -> Option<String> {
    null_below(v, String::new())
}

fn null_below(v: &serde_json::Value, at: String) -> Option<String> {
    match v {
        serde_json::Value::Null => Some(if at.is_empty() { "/".into() } else { at }),
        serde_json::Value::Object(m) => m
            .iter()
            .filter(|(k, _)| k.as_str() != "scenario")
            .find_map(|(k, x)| null_below(x, format!("{at}/{k}"))),
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| null_below(x, format!("{at}/{i}"))),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_duplicate_key_is_refused_and_the_rest_parses_as_serde_json_does() {
        let e = parse_strict("s.json", r#"{"a": {"x": 1, "x": 2}}"#).unwrap_err();
        assert!(e.to_string().contains("duplicate key `x`"), "{e}");
        let text = r#"{"a": [1, -2, 3.25, 1e-300, 18446744073709551615], "b": null, "c": "z"}"#;
        let strict = parse_strict("s.json", text).unwrap();
        let plain: Value = serde_json::from_str(text).unwrap();
        assert_eq!(strict, plain);
    }

    #[test]
    fn a_number_out_of_range_names_its_field_path() {
        let text = "{\"name\": \"x\",\n \"inertia\": [\n 1,\n 1e400,\n 1\n]}";
        let e = parse_strict("s.json", text).unwrap_err().to_string();
        assert!(e.contains("`inertia[1]`") && e.contains("line 4"), "{e}");
        let e = parse_strict("s.json", r#"{"a": {"b": [0, {"c": 1e999}]}}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`a.b[1].c`"), "{e}");
    }

    #[test]
    fn a_long_line_is_quoted_short() {
        let text = format!("[{}x]", "1, ".repeat(100_000));
        let e = parse_strict("big.json", &text).unwrap_err().to_string();
        assert!(e.len() < 400, "{} characters", e.len());
        assert!(e.contains("line 1"), "{e}");
    }
}
