//! Expanding a study file's grid and conditions into its conditions, with the checks of
//! keys, values and duplicates.

use serde_json::{Map, Value};

use super::{describe, Condition, StudyFile};
use crate::error::{Error, Result};

/// The study's conditions: each listed condition with each grid point. Refuses a grid
/// key given twice, a value listed twice, and two conditions with the same settings.
pub(super) fn expand_conditions(file: &StudyFile) -> Result<Vec<Condition>> {
    for (k, v) in &file.grid {
        check_key(k, &format!("grid.{k}"))?;
        if v.is_empty() {
            return Err(Error::config(
                format!("study: grid.{k}"),
                "is an empty list; give at least one value",
            ));
        }
        if let Some(dup) = v.iter().enumerate().find(|(i, x)| v[..*i].contains(x)) {
            return Err(Error::config(
                format!("study: grid.{k}"),
                format!("lists {} twice; each value once", dup.1),
            ));
        }
    }
    let mut grid_points: Vec<Map<String, Value>> = vec![Map::new()];
    for (k, values) in &file.grid {
        let n = grid_points.len().saturating_mul(values.len());
        if n > MAX_CONDITIONS {
            return Err(too_many(n));
        }
        grid_points = grid_points
            .into_iter()
            .flat_map(|p| {
                values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.insert(k.clone(), v.clone());
                    q
                })
            })
            .collect();
    }
    let listed: Vec<(Map<String, Value>, u32)> = if file.conditions.is_empty() {
        vec![(Map::new(), file.seeds)]
    } else {
        file.conditions
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let mut c = c.clone();
                let seeds = match c.remove("seeds") {
                    None => file.seeds,
                    Some(v) => match v.as_u64() {
                        Some(n) if n >= 1 && n <= u32::MAX as u64 => n as u32,
                        _ => {
                            return Err(Error::config(
                                format!("study: conditions[{i}].seeds"),
                                format!("must be a whole number from 1 to {}, got {v}", u32::MAX),
                            ))
                        }
                    },
                };
                for k in c.keys() {
                    check_key(k, &format!("conditions[{i}].{k}"))?;
                }
                Ok((c, seeds))
            })
            .collect::<Result<_>>()?
    };
    let n = listed.len().saturating_mul(grid_points.len());
    if n > MAX_CONDITIONS {
        return Err(too_many(n));
    }
    let mut conditions: Vec<Condition> = Vec::new();
    // Settings as canonical text (keys sorted) to the condition that has them.
    let mut seen: std::collections::HashMap<String, usize> = Default::default();
    for (c, seeds) in &listed {
        for g in &grid_points {
            let mut params = c.clone();
            for (k, v) in g {
                if params.insert(k.clone(), v.clone()).is_some() {
                    return Err(Error::config(
                        format!("study: grid.{k}"),
                        "is also set in a listed condition; set it in one place",
                    ));
                }
            }
            let key = Value::Object(params.clone()).to_string();
            if let Some(&twin) = seen.get(&key) {
                return Err(Error::config(
                    "study: conditions",
                    format!(
                        "conditions {} and {} have the same settings ({}); list each condition once (give it more \"seeds\" instead)",
                        twin,
                        conditions.len(),
                        describe(&params)
                    ),
                ));
            }
            seen.insert(key, conditions.len());
            conditions.push(Condition {
                index: conditions.len(),
                params,
                seeds: *seeds,
            });
        }
    }
    Ok(conditions)
}

/// Most conditions a study may have.
pub const MAX_CONDITIONS: usize = 100_000;

fn too_many(n: usize) -> Error {
    Error::config(
        "study: grid",
        format!("makes {n} conditions; at most {MAX_CONDITIONS} are allowed"),
    )
}

fn check_key(key: &str, at: &str) -> Result<()> {
    if key == "seed" {
        return Err(Error::config(
            format!("study: {at}"),
            "run seeds derive from the study seed; set the study's \"seed\" instead",
        ));
    }
    Ok(())
}
