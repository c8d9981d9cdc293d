//! Study plots: final counts against a swept setting with +-1 sigma error bars, grouped by
//! the other swept settings, and mean N_d(t) curves per condition. Built here from the
//! records as plain lines, drawn by `outputs::plots`.

use serde_json::Value;

use crate::error::Result;
use crate::experiments::records::RunRow;
use crate::experiments::stats::{by_condition, stat};
use crate::experiments::study::Study;
use crate::outputs::canvas::Picture;
use crate::outputs::plots::{line_plot, Axes, Line};

/// Axis label, with units, for a dotted config key.
pub fn key_label(key: &str) -> String {
    // A stage's settings read as the top-level ones, with the stage named.
    if let Some((stage, rest)) = stage_key(key) {
        return format!("{} in stage {stage}", key_label(rest));
    }
    match key {
        "impact.f_max" => "pulse height F_max (N per particle)".into(),
        "microstructure.microcracks.fraction" => {
            "microcrack concentration (fraction of bonds pre-broken)".into()
        }
        "microstructure.microcracks.count" => "pre-broken bonds".into(),
        "microstructure.grains.gb_energy_ratio" => "GB energy ratio Phi(rc_gb) / Phi(rc)".into(),
        "microstructure.grains.radius" => "mean grain radius R / r0".into(),
        "impact.width" => "loaded width (particles)".into(),
        "run.steps" => "steps".into(),
        "tension.strain_rate" => "strain rate (1/s)".into(),
        k => k.into(),
    }
}

/// `stages.K.rest` as `(K, rest)`.
fn stage_key(key: &str) -> Option<(usize, &str)> {
    let rest = key.strip_prefix("stages.")?;
    let (k, rest) = rest.split_once('.')?;
    Some((k.parse().ok()?, rest))
}

/// A number as a legend writes it: `0.375`, `15`, `6.5` (no trailing zeros, no `.0`).
fn plain(x: f64) -> String {
    let s = format!("{:.6}", x);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// One setting as a legend names it: `F_max = 0.375 N`, `6.5 %` (a microcrack
/// concentration), `GB ratio 0.163`, `R = 15 r0`; an unknown key as `key = value`.
pub fn legend_value(key: &str, v: &Value) -> String {
    if let Some((_, rest)) = stage_key(key) {
        return legend_value(rest, v);
    }
    let Some(x) = v.as_f64() else {
        return format!(
            "{key} = {}",
            v.as_str().map_or(v.to_string(), str::to_string)
        );
    };
    match key {
        "impact.f_max" => format!("F_max = {} N", plain(x)),
        "microstructure.microcracks.fraction" => format!("{} %", plain(100.0 * x)),
        "microstructure.microcracks.count" => format!("{} pre-broken", plain(x)),
        "microstructure.grains.gb_energy_ratio" => format!("GB ratio {}", plain(x)),
        "microstructure.grains.radius" => format!("R = {} r0", plain(x)),
        "impact.width" => format!("width {} particles", plain(x)),
        "run.steps" => format!("{} steps", plain(x)),
        k => format!("{} = {}", k.rsplit('.').next().unwrap_or(k), plain(x)),
    }
}

/// A legend naming only `keys` (the settings that vary between the plotted lines) of a
/// condition's `params`, in that order; `all runs` when none is set.
pub fn legend(params: &serde_json::Map<String, Value>, keys: &[String]) -> String {
    let parts: Vec<String> = keys
        .iter()
        .filter_map(|k| params.get(k).map(|v| legend_value(k, v)))
        .collect();
    if parts.is_empty() {
        "all runs".into()
    } else {
        parts.join(", ")
    }
}

/// The keys whose values differ between the conditions `which` (a key set in some and
/// not in others also differs); for a single condition, the study's swept keys.
pub fn varying_keys(study: &Study, which: &[usize]) -> Vec<String> {
    if which.len() < 2 {
        return study.swept_keys();
    }
    study
        .swept_keys()
        .into_iter()
        .filter(|k| {
            let first = study.conditions[which[0]].params.get(k);
            which
                .iter()
                .any(|&c| study.conditions[c].params.get(k) != first)
        })
        .collect()
}

/// Axis label for a quantity of [`crate::experiments::stats::QUANTITIES`] in `study`:
/// N_d counts the breaks of every stage, which a staged study says.
pub fn quantity_label(study: &Study, q: &str) -> &'static str {
    match q {
        "n_d" => n_d_label(study),
        "n_t" => "bonds broken in total, N_t = N_d + pre-broken",
        "gb" => "grain-boundary bonds broken",
        "matrix" => "matrix bonds broken",
        "fragments" => "fragments at the end (sets joined by intact bonds)",
        "largest_fragment" => "particles in the largest fragment",
        "strength_mpa" => "tension strength, peak stress (MPa)",
        "residual_strength_mpa" => "residual strength after the earlier stages (MPa)",
        _ => "bonds",
    }
}

/// Axis label of N_d in `study`: a staged run's N_d counts the breaks of every stage (a
/// pull to failure among them), not only the impact's.
pub fn n_d_label(study: &Study) -> &'static str {
    if study.runs.iter().any(|r| !r.config.stages.is_empty()) {
        "bonds broken in all stages, N_d"
    } else {
        "bonds broken during the impact, N_d"
    }
}

/// Lines of `q` against swept key `key`, one per combination of the other swept keys;
/// `None` when the key's values are not numbers.
pub fn count_vs_param_lines(
    study: &Study,
    rows: &[RunRow],
    key: &str,
    q: fn(&RunRow) -> Option<f64>,
) -> Option<Vec<Line>> {
    let others: Vec<String> = study
        .swept_keys()
        .into_iter()
        .filter(|k| k != key)
        .collect();
    let groups = by_condition(study, rows);
    // Each line's points and the runs behind each point.
    let mut lines: Vec<(Line, Vec<usize>)> = Vec::new();
    for (c, g) in study.conditions.iter().zip(&groups) {
        if g.iter().all(|r| q(r).is_none()) {
            continue;
        }
        let x = c.params.get(key).and_then(Value::as_f64)?;
        let label = if others.is_empty() {
            "mean +- 1 sigma".to_string()
        } else {
            legend(&c.params, &others)
        };
        let s = stat(g, q);
        let n = g.iter().filter(|r| q(r).is_some()).count();
        match lines.iter_mut().find(|(l, _)| l.label == label) {
            Some((l, ns)) => {
                l.points.push((x, s.mean, s.std));
                ns.push(n);
            }
            None => lines.push((
                Line {
                    label,
                    points: vec![(x, s.mean, s.std)],
                },
                vec![n],
            )),
        }
    }
    let lines: Vec<Line> = lines
        .into_iter()
        .map(|(mut l, ns)| {
            l.points.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (lo, hi) = (ns.iter().min(), ns.iter().max());
            l.label = match (lo, hi) {
                (Some(lo), Some(hi)) if lo == hi => format!("{} (n = {lo})", l.label),
                (Some(lo), Some(hi)) => format!("{} (n = {lo}-{hi})", l.label),
                _ => l.label,
            };
            l
        })
        .collect();
    (!lines.is_empty()).then_some(lines)
}

/// `q` against swept key `key` with +-1 sigma error bars (see [`count_vs_param_lines`]).
pub fn count_vs_param(
    study: &Study,
    rows: &[RunRow],
    key: &str,
    q: (&str, fn(&RunRow) -> Option<f64>),
) -> Result<Option<Picture>> {
    let Some(lines) = count_vs_param_lines(study, rows, key, q.1) else {
        return Ok(None);
    };
    let x = key_label(key);
    // The title names the key as the axis does, without its units.
    let name = x.split(" (").next().unwrap_or(&x);
    let title = format!("{} vs {name}", quantity_label(study, q.0));
    line_plot(
        &Axes {
            title: &title,
            x: &x,
            y: quantity_label(study, q.0),
        },
        &lines,
        true,
    )
    .map(Some)
}

/// Mean N_d(t) (time in ns) of the conditions `which`, labelled by their settings.
pub fn mean_curve_lines(
    study: &Study,
    rows: &[RunRow],
    which: &[usize],
    q: fn(&RunRow, usize) -> u32,
) -> Vec<Line> {
    let groups = by_condition(study, rows);
    let keys = varying_keys(study, which);
    which
        .iter()
        .map(|&c| {
            let g = &groups[c];
            let dt = study
                .runs
                .iter()
                .find(|r| r.condition == c)
                .map_or(0.0, |r| r.config.run.dt);
            let steps = g.first().map_or(vec![], |r| r.series.step.clone());
            let points = steps
                .iter()
                .enumerate()
                .map(|(i, &s)| {
                    (
                        s as f64 * dt * 1e9,
                        g.iter().map(|r| q(r, i) as f64).sum::<f64>() / g.len() as f64,
                        0.0,
                    )
                })
                .collect();
            Line {
                label: format!(
                    "{} (n = {})",
                    legend(&study.conditions[c].params, &keys),
                    g.len()
                ),
                points,
            }
        })
        .collect()
}

/// Mean N_d(t) per condition, for the first `max_curves` conditions.
pub fn mean_curves(study: &Study, rows: &[RunRow], max_curves: usize) -> Result<Picture> {
    let which: Vec<usize> = (0..study.conditions.len().min(max_curves)).collect();
    let lines = mean_curve_lines(study, rows, &which, |r, i| r.series.n_broken[i]);
    line_plot(
        &Axes {
            title: "mean broken bonds N_d(t) per condition",
            x: "time (ns)",
            y: n_d_label(study),
        },
        &lines,
        false,
    )
}
