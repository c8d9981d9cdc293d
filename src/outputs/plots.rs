//! Study plots: final counts against a swept setting with +-1 sigma error bars, grouped by
//! the other swept settings, and mean N_d(t) curves per condition.

use plotters::prelude::*;
use serde_json::Value;

use crate::error::{Error, Result};
use crate::experiments::records::RunRow;
use crate::experiments::stats::{by_condition, mean_series, stat};
use crate::experiments::study::{describe, Study};
use crate::outputs::crackmap::{encode_png, register_font, FONT};

/// Axis label, with units, for a dotted config key.
pub fn key_label(key: &str) -> String {
    match key {
        "impact.f_max" => "pulse height F_max (N per particle)".into(),
        "microstructure.microcracks.fraction" => "microcrack concentration (fraction of bonds pre-broken)".into(),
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

const W: u32 = 900;
const H: u32 = 600;

fn err(e: impl std::fmt::Display) -> Error {
    Error::Other(format!("drawing a plot failed: {e}"))
}

fn color(i: usize) -> RGBColor {
    let c = Palette99::pick(i).to_rgba();
    RGBColor(c.0, c.1, c.2)
}

/// `q` against swept key `key`, one line per combination of the other swept keys.
/// `None` when the key's values are not numbers.
pub fn count_vs_param(study: &Study, rows: &[RunRow], key: &str, q: (&str, fn(&RunRow) -> u32)) -> Result<Option<Vec<u8>>> {
    let others: Vec<String> = study.swept_keys().into_iter().filter(|k| k != key).collect();
    let groups = by_condition(study, rows);
    // series label -> points (x, mean, std)
    let mut series: Vec<(String, Vec<(f64, f64, f64)>)> = Vec::new();
    for (c, g) in study.conditions.iter().zip(&groups) {
        if g.is_empty() {
            continue;
        }
        let Some(x) = c.params.get(key).and_then(Value::as_f64) else { return Ok(None) };
        let label_params: serde_json::Map<String, Value> =
            others.iter().filter_map(|k| c.params.get(k).map(|v| (k.clone(), v.clone()))).collect();
        let label = if others.is_empty() { "mean +- 1 sigma".to_string() } else { describe(&label_params) };
        let s = stat(g, q.1);
        match series.iter_mut().find(|(l, _)| *l == label) {
            Some((_, pts)) => pts.push((x, s.mean, s.std)),
            None => series.push((label, vec![(x, s.mean, s.std)])),
        }
    }
    if series.is_empty() {
        return Ok(None);
    }
    for (_, pts) in &mut series {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    let xs = series.iter().flat_map(|(_, p)| p.iter().map(|t| t.0));
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    let pad = if x1 > x0 { 0.06 * (x1 - x0) } else { 0.5 * x0.abs().max(1.0) };
    let y1 = series.iter().flat_map(|(_, p)| p.iter().map(|t| t.1 + t.2)).fold(0.0, f64::max).max(1.0) * 1.1;
    register_font();
    let mut buf = vec![255u8; (W * H * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (W, H)).into_drawing_area();
        let title = format!("{} vs {}", quantity_label(q.0), key);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 18))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(x0 - pad..x1 + pad, 0.0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(key_label(key))
            .y_desc(quantity_label(q.0))
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
            .draw()
            .map_err(err)?;
        for (i, (label, pts)) in series.iter().enumerate() {
            let c = color(i);
            chart.draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), c.stroke_width(2))).map_err(err)?
                .label(label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
            chart
                .draw_series(pts.iter().map(|p| ErrorBar::new_vertical(p.0, p.1 - p.2, p.1, p.1 + p.2, c.filled(), 8)))
                .map_err(err)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 12))
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    encode_png(W, H, buf).map(Some)
}

/// Mean N_d(t) per condition (time in ns), at most `max_curves` conditions.
pub fn mean_curves(study: &Study, rows: &[RunRow], max_curves: usize) -> Result<Vec<u8>> {
    let groups = by_condition(study, rows);
    let mut curves = Vec::new();
    for (c, g) in study.conditions.iter().zip(&groups).take(max_curves) {
        let (steps, nd, _, _) = mean_series(g);
        let dt = study.runs.iter().find(|r| r.condition == c.index).map_or(0.0, |r| r.config.run.dt);
        let pts: Vec<(f64, f64)> = steps.iter().zip(&nd).map(|(&s, st)| (s as f64 * dt * 1e9, st.mean)).collect();
        curves.push((format!("{} (n={})", describe(&c.params), g.len()), pts));
    }
    let t1 = curves.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)).fold(1e-9, f64::max);
    let y1 = curves.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)).fold(1.0, f64::max) * 1.1;
    register_font();
    let mut buf = vec![255u8; (W * H * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (W, H)).into_drawing_area();
        let mut chart = ChartBuilder::on(&root)
            .caption("mean broken bonds N_d(t) per condition", (FONT, 18))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(0.0..t1, 0.0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("time (ns)")
            .y_desc("bonds broken during the impact, N_d")
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
            .draw()
            .map_err(err)?;
        for (i, (label, pts)) in curves.into_iter().enumerate() {
            let c = color(i);
            chart
                .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                .map_err(err)?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 11))
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    encode_png(W, H, buf)
}
