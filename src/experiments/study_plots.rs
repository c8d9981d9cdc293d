//! Study plots: final counts against a swept setting with +-1 sigma error bars, grouped by
//! the other swept settings, and mean N_d(t) curves per condition. Built here from the
//! records as plain lines, drawn by `outputs::plots`.

use serde_json::Value;

use crate::error::Result;
use crate::experiments::records::RunRow;
use crate::experiments::stats::{by_condition, stat};
use crate::experiments::study::{describe, Study};
use crate::outputs::plots::{line_plot, Axes, Line};

/// Axis label, with units, for a dotted config key.
pub fn key_label(key: &str) -> String {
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
        k => k.into(),
    }
}

/// Axis label for a quantity of [`crate::experiments::stats::QUANTITIES`].
pub fn quantity_label(q: &str) -> &'static str {
    match q {
        "n_d" => "bonds broken during the impact, N_d",
        "n_t" => "bonds broken in total, N_t = N_d + pre-broken",
        "gb" => "grain-boundary bonds broken",
        "matrix" => "matrix bonds broken",
        _ => "bonds",
    }
}

/// Lines of `q` against swept key `key`, one per combination of the other swept keys;
/// `None` when the key's values are not numbers.
pub fn count_vs_param_lines(
    study: &Study,
    rows: &[RunRow],
    key: &str,
    q: fn(&RunRow) -> u32,
) -> Option<Vec<Line>> {
    let others: Vec<String> = study
        .swept_keys()
        .into_iter()
        .filter(|k| k != key)
        .collect();
    let groups = by_condition(study, rows);
    let mut lines: Vec<Line> = Vec::new();
    for (c, g) in study.conditions.iter().zip(&groups) {
        if g.is_empty() {
            continue;
        }
        let x = c.params.get(key).and_then(Value::as_f64)?;
        let label_params: serde_json::Map<String, Value> = others
            .iter()
            .filter_map(|k| c.params.get(k).map(|v| (k.clone(), v.clone())))
            .collect();
        let label = if others.is_empty() {
            "mean +- 1 sigma".to_string()
        } else {
            describe(&label_params)
        };
        let s = stat(g, q);
        match lines.iter_mut().find(|l| l.label == label) {
            Some(l) => l.points.push((x, s.mean, s.std)),
            None => lines.push(Line {
                label,
                points: vec![(x, s.mean, s.std)],
            }),
        }
    }
    for l in &mut lines {
        l.points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    (!lines.is_empty()).then_some(lines)
}

/// `q` against swept key `key` with +-1 sigma error bars (see [`count_vs_param_lines`]).
pub fn count_vs_param(
    study: &Study,
    rows: &[RunRow],
    key: &str,
    q: (&str, fn(&RunRow) -> u32),
) -> Result<Option<Vec<u8>>> {
    let Some(lines) = count_vs_param_lines(study, rows, key, q.1) else {
        return Ok(None);
    };
    let title = format!("{} vs {}", quantity_label(q.0), key);
    let x = key_label(key);
    line_plot(
        &Axes {
            title: &title,
            x: &x,
            y: quantity_label(q.0),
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
                label: format!("{} (n={})", describe(&study.conditions[c].params), g.len()),
                points,
            }
        })
        .collect()
}

/// Mean N_d(t) per condition, for the first `max_curves` conditions.
pub fn mean_curves(study: &Study, rows: &[RunRow], max_curves: usize) -> Result<Vec<u8>> {
    let which: Vec<usize> = (0..study.conditions.len().min(max_curves)).collect();
    let lines = mean_curve_lines(study, rows, &which, |r, i| r.series.n_broken[i]);
    line_plot(
        &Axes {
            title: "mean broken bonds N_d(t) per condition",
            x: "time (ns)",
            y: "bonds broken during the impact, N_d",
        },
        &lines,
        false,
    )
}
