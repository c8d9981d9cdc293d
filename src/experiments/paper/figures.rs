//! The report's figures: which conditions each draws, its labels, and the figure of the
//! source (MODEL.md section 7) it reproduces.

use serde_json::Value;

use super::{F, FRACTION, F_MAX, RADIUS, RATIO, RATIOS};
use crate::experiments::records::RunRow;
use crate::experiments::stats::{by_condition, stat};
use crate::experiments::study::Study;
use crate::experiments::study_plots::mean_curve_lines;
use crate::outputs::plots::Line;

/// Index of the condition whose numeric settings are exactly `pairs`.
fn find(study: &Study, pairs: &[(&str, f64)]) -> Option<usize> {
    study.conditions.iter().position(|c| {
        c.params.len() == pairs.len()
            && pairs
                .iter()
                .all(|(k, v)| c.params.get(*k).and_then(Value::as_f64) == Some(*v))
    })
}

/// A figure of the report: its file, labels and lines.
pub(super) struct Figure {
    pub(super) file: &'static str,
    pub(super) title: String,
    pub(super) x: String,
    pub(super) y: String,
    pub(super) lines: Vec<Line>,
    pub(super) markers: bool,
    pub(super) about: String,
    /// The source's figure this one reproduces, as MODEL.md section 7 lists them.
    pub(super) source: (usize, &'static str),
}

type Q = fn(&RunRow) -> Option<f64>;
const N_D: Q = |r| Some(r.n_broken as f64);
const N_T: Q = |r| Some(r.n_broken_total as f64);
const GB: Q = |r| Some(r.n_broken_gb as f64);
const MATRIX: Q = |r| Some(r.n_broken_matrix as f64);

/// A line of `q` (mean +- std) over the conditions found by `at(x)` for each `x`, plotted at `x * scale`.
fn line(
    study: &Study,
    rows: &[RunRow],
    label: &str,
    xs: &[f64],
    scale: f64,
    q: Q,
    at: &dyn Fn(f64) -> Vec<(&'static str, f64)>,
) -> Line {
    let groups = by_condition(study, rows);
    let points = xs
        .iter()
        .filter_map(|&x| {
            let c = find(study, &at(x))?;
            let g = &groups[c];
            (!g.is_empty()).then(|| {
                let s = stat(g, q);
                (x * scale, s.mean, s.std)
            })
        })
        .collect();
    Line {
        label: label.into(),
        points,
    }
}

pub(super) fn figures(
    (mc, mc_rows): (&Study, &[RunRow]),
    (pc, pc_rows): (&Study, &[RunRow]),
    sample: &str,
) -> Vec<Figure> {
    let mut figs = Vec::new();
    let fractions = [0.0, 0.01, 0.03, 0.065, 0.10];
    // 1. Single runs of the grain-free lattice.
    let singles: Vec<usize> = F_MAX
        .iter()
        .filter_map(|&f| find(mc, &[(FRACTION, 0.0), (F, f)]))
        .collect();
    figs.push(Figure {
        file: "fig1_single_runs_n_vs_time.png",
        title: "Broken bonds vs time, single runs, no microcracks".into(),
        x: "time (ns)".into(),
        y: "bonds broken during the impact, N_d".into(),
        lines: mean_curve_lines(mc, mc_rows, &singles, |r, i| r.series.n_broken[i]),
        markers: false,
        about: format!("One run per pulse height on the intact {sample}."),
        source: (1, "broken bonds vs time for single runs"),
    });
    // 2. N_d and N_t vs concentration.
    let mut lines = Vec::new();
    for f in [0.375, 0.75] {
        lines.push(line(
            mc,
            mc_rows,
            &format!("N_d, F_max = {f} N"),
            &fractions,
            100.0,
            N_D,
            &|p| vec![(FRACTION, p), (F, f)],
        ));
        lines.push(line(
            mc,
            mc_rows,
            &format!("N_t, F_max = {f} N"),
            &fractions,
            100.0,
            N_T,
            &|p| vec![(FRACTION, p), (F, f)],
        ));
    }
    figs.push(Figure {
        file: "fig2_counts_vs_concentration.png",
        title: "Broken bonds vs microcrack concentration (mean +- 1 sigma)".into(),
        x: "microcrack concentration (% of bonds pre-broken)".into(),
        y: "broken bonds".into(),
        lines,
        markers: true,
        about: "N_d: bonds broken by the impact; N_t = N_d + pre-broken bonds.".into(),
        source: (
            2,
            "`N_d` and `N_t` vs microcrack concentration (at 0.375 and 0.75 N)",
        ),
    });
    // 3. Counts vs pulse height at 0 and 6.5 %.
    figs.push(Figure {
        file: "fig3_counts_vs_pulse_height.png",
        title: "Broken bonds vs pulse height (mean +- 1 sigma)".into(),
        x: "pulse height F_max (N per particle)".into(),
        y: "broken bonds".into(),
        lines: vec![
            line(mc, mc_rows, "N_d, no microcracks", &F_MAX, 1.0, N_D, &|f| {
                vec![(FRACTION, 0.0), (F, f)]
            }),
            line(
                mc,
                mc_rows,
                "N_d, 6.5 % microcracks",
                &F_MAX,
                1.0,
                N_D,
                &|f| vec![(FRACTION, 0.065), (F, f)],
            ),
            line(
                mc,
                mc_rows,
                "N_t, 6.5 % microcracks",
                &F_MAX,
                1.0,
                N_T,
                &|f| vec![(FRACTION, 0.065), (F, f)],
            ),
        ],
        markers: true,
        about: "Without microcracks N_t = N_d.".into(),
        source: (
            3,
            "`N_d` and `N_t` vs pulse height (0 and 6.5 % microcracks)",
        ),
    });
    // 4. N_d(t) at several concentrations.
    let at: Vec<usize> = fractions
        .iter()
        .filter_map(|&p| find(mc, &[(FRACTION, p), (F, 0.375)]))
        .collect();
    figs.push(Figure {
        file: "fig4_n_vs_time_by_concentration.png",
        title: "Mean N_d(t) at F_max = 0.375 N for several microcrack concentrations".into(),
        x: "time (ns)".into(),
        y: "bonds broken during the impact, N_d".into(),
        lines: mean_curve_lines(mc, mc_rows, &at, |r, i| r.series.n_broken[i]),
        markers: false,
        about: "Means over the seeds of each condition.".into(),
        source: (4, "`N_d(t)` at several concentrations"),
    });
    // 5. GB and matrix bonds vs GB energy ratio.
    let mut lines = Vec::new();
    for (radius, f, name) in [
        (15.0, 0.3125, "large"),
        (15.0, 0.75, "large"),
        (7.0, 0.3125, "small"),
    ] {
        for (q, qn) in [(GB, "GB"), (MATRIX, "matrix")] {
            lines.push(line(
                pc,
                pc_rows,
                &format!("{qn}, {name} grains, F_max = {f} N"),
                &RATIOS,
                1.0,
                q,
                &|r| vec![(RADIUS, radius), (RATIO, r), (F, f)],
            ));
        }
    }
    lines.retain(|l| !l.points.is_empty());
    figs.push(Figure {
        file: "fig5_gb_matrix_vs_ratio.png",
        title: "Broken GB and matrix bonds vs GB energy ratio (mean +- 1 sigma)".into(),
        x: "GB energy ratio Phi(rc_gb) / Phi(rc)".into(),
        y: "bonds broken during the impact".into(),
        lines,
        markers: true,
        about: "Large grains R = 15 r0, small grains R = 7 r0; 10 microstructures per condition in the full study.".into(),
        source: (5, "broken GB and matrix bonds vs GB energy ratio (large grains at 0.3125 and 0.75 N, small grains at 0.3125 N)"),
    });
    // 6. N_d vs pulse height for two ratios beside the grain-free lattice.
    let mut lines = vec![line(mc, mc_rows, "no grains", &F_MAX, 1.0, N_D, &|f| {
        vec![(FRACTION, 0.0), (F, f)]
    })];
    for r in [0.163, 0.497] {
        lines.push(line(
            pc,
            pc_rows,
            &format!("large grains, ratio {r}"),
            &F_MAX,
            1.0,
            N_D,
            &|f| vec![(RADIUS, 15.0), (RATIO, r), (F, f)],
        ));
    }
    figs.push(Figure {
        file: "fig6_polycrystal_vs_pulse_height.png",
        title: "Broken bonds vs pulse height: polycrystals beside the grain-free lattice".into(),
        x: "pulse height F_max (N per particle)".into(),
        y: "bonds broken during the impact, N_d".into(),
        lines,
        markers: true,
        about: "Large grains (R = 15 r0).".into(),
        source: (
            6,
            "broken bonds vs pulse height for ratios 0.163 and 0.497 beside the grain-free lattice",
        ),
    });
    // 7. GB and matrix N(t) for several ratios.
    let mut lines = Vec::new();
    for r in RATIOS {
        if let Some(c) = find(pc, &[(RADIUS, 15.0), (RATIO, r), (F, 0.75)]) {
            for (sel, qn) in [(0, "GB"), (1, "matrix")] {
                let mut l = mean_curve_lines(
                    pc,
                    pc_rows,
                    &[c],
                    if sel == 0 {
                        |r: &RunRow, i| r.series.gb[i]
                    } else {
                        |r: &RunRow, i| r.series.matrix[i]
                    },
                );
                if let Some(mut l) = l.pop() {
                    l.label = format!("{qn}, ratio {r}");
                    lines.push(l);
                }
            }
        }
    }
    lines.retain(|l| !l.points.is_empty());
    if lines.len() > 8 {
        // Keep the figure readable: every other ratio.
        lines = lines.chunks(2).step_by(2).flatten().cloned().collect();
    }
    figs.push(Figure {
        file: "fig7_gb_matrix_vs_time.png",
        title: "Mean broken GB and matrix bonds vs time, large grains, F_max = 0.75 N".into(),
        x: "time (ns)".into(),
        y: "bonds broken during the impact".into(),
        lines,
        markers: false,
        about: "Means over the microstructures of each ratio.".into(),
        source: (7, "GB and matrix `N(t)` for several ratios"),
    });
    figs
}

/// How many plots of the source MODEL.md section 7 lists.
pub(super) const SOURCE_PLOTS: usize = 7;

/// The SVG beside a figure's PNG.
pub(super) fn svg_name(png: &str) -> String {
    format!("{}.svg", png.strip_suffix(".png").unwrap_or(png))
}
