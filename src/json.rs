//! JSON as brittle reads and writes it: config and study files parsed with duplicate keys
//! refused (serde_json keeps the last one silently), and seeds written as strings (a
//! 64-bit seed above 2^53 is not exact in jq, JavaScript or a float column).

use serde::de::{self, DeserializeSeed, MapAccess, SeqAccess, Visitor};
use serde::{Deserializer, Serializer};
use serde_json::{Map, Value};

use crate::error::{Error, Result};

/// Parses JSON text into a value, refusing a key given twice in one object. `what` names
/// the text in errors (`"--config"`, `"study"`); the error names the object's dotted path.
pub fn parse_strict(text: &str, what: &str) -> Result<Value> {
    let mut de = serde_json::Deserializer::from_str(text);
    let parsed: std::result::Result<Strict, _> = serde_path_to_error::deserialize(&mut de);
    let v = match parsed {
        Ok(v) => v.0,
        Err(e) => {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let key = if path == "." || path.is_empty() {
                what.to_string()
            } else {
                format!("{what}: {path}")
            };
            let msg = inner.to_string();
            return Err(Error::config(
                key,
                if msg.contains("appears twice") {
                    msg
                } else {
                    format!("is not valid JSON: {msg}")
                },
            ));
        }
    };
    de.end()
        .map_err(|e| Error::config(what, format!("is not valid JSON: {e}")))?;
    Ok(v)
}

/// A JSON value whose objects have no repeated key.
struct Strict(Value);

impl<'de> serde::Deserialize<'de> for Strict {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_any(StrictVisitor).map(Strict)
    }
}

struct StrictVisitor;

impl<'de> Visitor<'de> for StrictVisitor {
    type Value = Value;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("any JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> std::result::Result<Value, E> {
        Ok(Value::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> std::result::Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_u64<E>(self, v: u64) -> std::result::Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_f64<E>(self, v: f64) -> std::result::Result<Value, E> {
        Ok(Value::from(v))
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
                    "the key {key:?} appears twice in one object; give each key once"
                )));
            }
            let Strict(v) = map.next_value_seed(StrictSeed)?;
            out.insert(key, v);
        }
        Ok(Value::Object(out))
    }
}

struct StrictSeed;

impl<'de> DeserializeSeed<'de> for StrictSeed {
    type Value = Strict;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> std::result::Result<Strict, D::Error> {
        serde::Deserialize::deserialize(d)
    }
}

/// Serde adaptor for seeds: written as a decimal string, read from a string of digits or
/// a JSON integer (so `"seed": 7` in a config still works).
pub mod seed {
    use super::*;

    /// Writes the seed as a decimal string.
    pub fn serialize<S: Serializer>(v: &u64, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(&v.to_string())
    }

    /// Reads a seed from a whole JSON number or a string of decimal digits.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<u64, D::Error> {
        d.deserialize_any(SeedVisitor)
    }

    struct SeedVisitor;

    const RANGE: &str = "a seed is a whole number from 0 to 18446744073709551615, as a JSON integer or a string of digits";

    impl<'de> Visitor<'de> for SeedVisitor {
        type Value = u64;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str(RANGE)
        }
        fn visit_u64<E>(self, v: u64) -> std::result::Result<u64, E> {
            Ok(v)
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<u64, E> {
            u64::try_from(v).map_err(|_| E::custom(format!("{RANGE}; got {v}")))
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<u64, E> {
            let why = if v.is_finite() && v.fract() == 0.0 && v >= 0.0 {
                "not exact as a JSON float: write it as a string"
            } else {
                "not a whole number of 0 or more"
            };
            Err(E::custom(format!(
                "{RANGE}; got {} ({why})",
                crate::error::num(v)
            )))
        }
        fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<u64, E> {
            let digits = v.trim();
            if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
                return Err(E::custom(format!("{RANGE}; got {v:?}")));
            }
            digits
                .parse()
                .map_err(|_| E::custom(format!("{RANGE}; got {v:?}, which does not fit")))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_read_back_to_the_same_bits() {
        // Resume and merge read records back and write them again: serde_json's default
        // parser is a bit off on some numbers (this one, a strength in Pa, read 1 ulp
        // high), which changed records in runs.jsonl; `float_roundtrip` reads exactly.
        for text in [
            "1066133594.5129395",
            "5.6131e-6",
            "0.30000000000000004",
            "1e-300",
        ] {
            let v: f64 = serde_json::from_str(text).unwrap();
            assert_eq!(v, text.parse::<f64>().unwrap(), "{text}");
            let back: f64 = serde_json::from_str(&serde_json::to_string(&v).unwrap()).unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{text}");
        }
    }

    #[test]
    fn duplicate_keys_are_refused_with_their_path() {
        let e = parse_strict(r#"{"lattice": {"nx": 40, "nx": 50}}"#, "--config")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("lattice") && e.contains("\"nx\" appears twice"),
            "{e}"
        );
        let v = parse_strict(r#"{"a": [1, {"b": 2e3}], "c": null}"#, "x").unwrap();
        assert_eq!(v, serde_json::json!({"a": [1, {"b": 2000.0}], "c": null}));
        assert!(parse_strict("{} {}", "x").is_err(), "trailing text");
    }

    #[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
    struct S {
        #[serde(with = "seed")]
        seed: u64,
    }

    #[test]
    fn seeds_are_strings_and_read_back_from_either_form() {
        let big = 11918899964885929644u64;
        let text = serde_json::to_string(&S { seed: big }).unwrap();
        assert_eq!(text, r#"{"seed":"11918899964885929644"}"#);
        assert_eq!(serde_json::from_str::<S>(&text).unwrap().seed, big);
        assert_eq!(serde_json::from_str::<S>(r#"{"seed": 7}"#).unwrap().seed, 7);
        for bad in [
            r#"{"seed": 1e20}"#,
            r#"{"seed": -1}"#,
            r#"{"seed": "12x"}"#,
            r#"{"seed": "99999999999999999999"}"#,
        ] {
            let e = serde_json::from_str::<S>(bad).unwrap_err().to_string();
            assert!(e.contains("a seed is a whole number"), "{bad}: {e}");
        }
    }
}
