//! `--set key=value` overrides on a config's JSON: each key once, the value as JSON or as a
//! string, set along its dotted path.

use serde_json::Value;

use crate::error::{Error, Result};

/// Refuses a key given twice among the `key=value` settings of `option` (`--set`): the
/// last would silently win, as a repeated key in a config file would (also refused).
pub fn check_keys_once(sets: &[String], option: &str) -> Result<()> {
    let mut seen: Vec<(&str, &str)> = Vec::new();
    for a in sets {
        let key = a.split_once('=').map_or(a.as_str(), |(k, _)| k).trim();
        if let Some((_, first)) = seen.iter().find(|(k, _)| *k == key) {
            return Err(Error::config(
                key,
                format!("is given twice with {option} (`{first}` and `{a}`); give each key once"),
            ));
        }
        seen.push((key, a));
    }
    Ok(())
}

/// Applies one `dotted.key=value` override. The value is JSON where it parses as JSON,
/// else a string (so `precision=f64` works unquoted).
pub fn apply_override(root: &mut Value, assignment: &str) -> Result<()> {
    let (key, raw) = assignment.split_once('=').ok_or_else(|| {
        Error::config(
            assignment,
            "an override must look like key=value, e.g. impact.f_max=0.5",
        )
    })?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(Error::config(
            key,
            "is not a dotted key such as impact.f_max",
        ));
    }
    // A number past f64's range is not JSON that serde reads, but it is no string either.
    let numeric = raw
        .trim()
        .bytes()
        .all(|b| b.is_ascii_digit() || b"+-.eE".contains(&b))
        && raw.bytes().any(|b| b.is_ascii_digit());
    if numeric && raw.trim().parse::<f64>().is_ok_and(|v| !v.is_finite()) {
        return Err(Error::config(
            key,
            format!(
                "{} is past the largest number there is (about 1.8e308)",
                raw.trim()
            ),
        ));
    }
    let value: Value = match crate::json::parse_strict(raw, key) {
        Ok(v) => v,
        // Valid JSON that repeats a key is an error; anything else that is not JSON is a string.
        Err(e) if serde_json::from_str::<Value>(raw).is_ok() => return Err(e),
        Err(_) => Value::String(raw.to_string()),
    };
    set_path(root, key, value)
}

/// Sets `key` (dotted) in `root`, creating objects on the way. A part that indexes a
/// list (`stages.2.tension.strain_rate`) addresses an entry that exists.
pub fn set_path(root: &mut Value, key: &str, value: Value) -> Result<()> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut node = root;
    for (depth, part) in parts.iter().enumerate() {
        let last = depth + 1 == parts.len();
        if let Value::Array(list) = node {
            let n = list.len();
            let index = part
                .parse::<usize>()
                .ok()
                .filter(|&i| i < n)
                .ok_or_else(|| {
                    Error::config(
                        parts[..depth].join("."),
                        format!("is a list of {n}; \"{part}\" is not one of its indices 0..{n}"),
                    )
                })?;
            if last {
                list[index] = value;
                return Ok(());
            }
            node = &mut list[index];
            continue;
        }
        let obj = match node {
            Value::Object(map) => map,
            _ => {
                return Err(Error::config(
                    parts[..depth].join("."),
                    "is not an object, so it has no sub-keys",
                ))
            }
        };
        if last {
            obj.insert(part.to_string(), value);
            return Ok(());
        }
        let next_is_index = parts[depth + 1].parse::<usize>().is_ok();
        if next_is_index && !obj.contains_key(*part) {
            let key = parts[..=depth].join(".");
            return Err(Error::config(
                key.clone(),
                format!(
                    "is not given, so it has no entry {}: give the whole list first (in the config, or as --set '{key}=[...]')",
                    parts[depth + 1]
                ),
            ));
        }
        let child = obj.entry(part.to_string()).or_insert_with(|| {
            // A material sub-key without a material means "the default preset, overridden".
            if depth == 0 && *part == "material" {
                serde_json::json!({ "preset": "al2o3" })
            } else {
                Value::Object(Default::default())
            }
        });
        // `material: "al2o3"` with a sub-key override becomes `{ "preset": "al2o3", .. }`.
        if let Value::String(name) = child {
            if depth == 0 && *part == "material" {
                *child = serde_json::json!({ "preset": name.clone() });
            }
        }
        node = child;
    }
    unreachable!("loop returns at the last part")
}
