//! `brittle paper`: the source study of MODEL.md section 7, its figures and `report.md`.
//!
//! Two studies: 444 microcracked runs and 350 polycrystal runs, each an ordinary
//! resumable study in its own sub-directory; the figures are drawn from their records.

use std::fmt::Write as _;
use std::path::Path;

use serde_json::{json, Map, Value};

use crate::error::{Error, Result};
use crate::experiments::records::{read_records, RunRow};
use crate::experiments::runner::{run_study, StudyOptions};
use crate::experiments::stats::{by_condition, stat};
use crate::experiments::study::{Study, StudyFile};
use crate::experiments::study_plots::mean_curve_lines;
use crate::outputs::plots::{line_plot, Axes, Line};
use crate::outputs::write_atomic;

/// Pulse heights of the study, N per particle.
pub const F_MAX: [f64; 6] = [0.25, 0.3125, 0.375, 0.5, 0.625, 0.75];
/// GB energy ratios of the polycrystal study.
pub const RATIOS: [f64; 9] = [
    0.0102, 0.0409, 0.0918, 0.1630, 0.2550, 0.3660, 0.4970, 0.6480, 0.8190,
];

const FRACTION: &str = "microstructure.microcracks.fraction";
const F: &str = "impact.f_max";
const RADIUS: &str = "microstructure.grains.radius";
const RATIO: &str = "microstructure.grains.gb_energy_ratio";

fn cond(pairs: &[(&str, f64)], seeds: u32) -> Map<String, Value> {
    let mut m: Map<String, Value> = pairs
        .iter()
        .map(|(k, v)| (k.to_string(), json!(v)))
        .collect();
    m.insert("seeds".into(), json!(seeds));
    m
}

/// The microcracked samples of MODEL.md section 7 (444 runs); `quick` keeps a few
/// conditions with 3 seeds each.
pub fn microcrack_study(quick: bool) -> StudyFile {
    let mut conditions = Vec::new();
    let table: Vec<(f64, Vec<(f64, u32)>)> = if quick {
        vec![
            (0.0, vec![(0.25, 1), (0.375, 1), (0.5, 1), (0.75, 1)]),
            (0.03, vec![(0.375, 3), (0.75, 3)]),
            (0.065, vec![(0.25, 3), (0.375, 3), (0.5, 3), (0.75, 3)]),
            (0.10, vec![(0.375, 3), (0.75, 3)]),
        ]
    } else {
        vec![
            (0.0, F_MAX.iter().map(|&f| (f, 1)).collect()),
            (0.01, vec![(0.375, 188), (0.75, 25)]),
            (0.03, vec![(0.375, 60), (0.75, 25)]),
            (
                0.065,
                vec![
                    (0.25, 10),
                    (0.3125, 10),
                    (0.375, 20),
                    (0.5, 10),
                    (0.625, 10),
                    (0.75, 35),
                ],
            ),
            (0.10, vec![(0.375, 20), (0.75, 25)]),
        ]
    };
    for (p, runs) in table {
        for (f, seeds) in runs {
            conditions.push(cond(&[(FRACTION, p), (F, f)], seeds));
        }
    }
    StudyFile {
        name: Some(
            if quick {
                "microcracks (quick)"
            } else {
                "microcracks"
            }
            .into(),
        ),
        base: json!({}),
        grid: Default::default(),
        conditions,
        seeds: 1,
        seed: 2024,
    }
}

/// The polycrystals of MODEL.md section 7 (350 runs, 10 microstructures per condition);
/// `quick` keeps a few ratios with 2 microstructures each.
pub fn polycrystal_study(quick: bool) -> StudyFile {
    let mut conditions = Vec::new();
    let seeds = if quick { 2 } else { 10 };
    let (both, all_f, small): (Vec<f64>, Vec<f64>, Vec<f64>) = if quick {
        (
            vec![0.0409, 0.819],
            vec![0.163, 0.497],
            vec![0.0409, 0.163, 0.497],
        )
    } else {
        (
            vec![0.0102, 0.0409, 0.0918, 0.2550, 0.3660, 0.6480, 0.8190],
            vec![0.1630, 0.4970],
            RATIOS.to_vec(),
        )
    };
    let fs: Vec<f64> = if quick {
        vec![0.3125, 0.5, 0.75]
    } else {
        F_MAX.to_vec()
    };
    for &r in &both {
        for f in [0.3125, 0.75] {
            conditions.push(cond(&[(RADIUS, 15.0), (RATIO, r), (F, f)], seeds));
        }
    }
    for &r in &all_f {
        for &f in &fs {
            conditions.push(cond(&[(RADIUS, 15.0), (RATIO, r), (F, f)], seeds));
        }
    }
    for &r in &small {
        conditions.push(cond(&[(RADIUS, 7.0), (RATIO, r), (F, 0.3125)], seeds));
    }
    StudyFile {
        name: Some(
            if quick {
                "polycrystals (quick)"
            } else {
                "polycrystals"
            }
            .into(),
        ),
        base: json!({}),
        grid: Default::default(),
        conditions,
        seeds,
        seed: 2025,
    }
}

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
struct Figure {
    file: &'static str,
    title: String,
    x: String,
    y: String,
    lines: Vec<Line>,
    markers: bool,
    about: String,
    /// The source's figure this one reproduces, as MODEL.md section 7 lists them.
    source: (usize, &'static str),
}

type Q = fn(&RunRow) -> u32;
const N_D: Q = |r| r.n_broken;
const N_T: Q = |r| r.n_broken_total;
const GB: Q = |r| r.n_broken_gb;
const MATRIX: Q = |r| r.n_broken_matrix;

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

fn figures(mc: &Study, mc_rows: &[RunRow], pc: &Study, pc_rows: &[RunRow]) -> Vec<Figure> {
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
        about: "One run per pulse height on the intact 100 x 101 lattice.".into(),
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
const SOURCE_PLOTS: usize = 7;

/// The SVG beside a figure's PNG.
fn svg_name(png: &str) -> String {
    format!("{}.svg", png.strip_suffix(".png").unwrap_or(png))
}

/// Runs (or resumes) both parts of the source study in `out` and writes the figures and
/// `report.md`.
pub fn run_paper(out: &Path, quick: bool, opts: &StudyOptions) -> Result<()> {
    // Both studies are checked before either runs.
    let mc = Study::new(microcrack_study(quick))?;
    let pc = Study::new(polycrystal_study(quick))?;
    let start = std::time::Instant::now();
    for (study, sub) in [(&mc, "microcracks"), (&pc, "polycrystals")] {
        eprintln!(
            "{sub}: {} conditions, {} runs",
            study.conditions.len(),
            study.runs.len()
        );
        run_study(study, &out.join(sub), opts)?;
    }
    let wall = start.elapsed().as_secs_f64();
    let mc_rows = read_records(&out.join("microcracks/runs.jsonl"))?;
    let pc_rows = read_records(&out.join("polycrystals/runs.jsonl"))?;
    let figs = figures(&mc, &mc_rows, &pc, &pc_rows);
    let fig_dir = out.join("figures");
    std::fs::create_dir_all(&fig_dir).map_err(|e| Error::io(&fig_dir, e))?;
    let mut report = String::new();
    let _ = writeln!(
        report,
        "# The source study{}\n",
        if quick { " (quick version)" } else { "" }
    );
    let _ = writeln!(
        report,
        "MODEL.md section 7 on the reference sample (Al2O3, 100 x 101 particles, 5000 steps of 0.1 ns, \
         triangular pulse over 500 steps on the 10 centre particles of row 0). {} microcracked runs in \
         `microcracks/`, {} polycrystal runs in `polycrystals/` ({} conditions in all); this call took {:.0} s \
         of wall time (runs already finished are not redone). Error bars are +-1 standard deviation over seeds; \
         the tables give mean, standard deviation and number of runs.\n",
        mc.runs.len(),
        pc.runs.len(),
        mc.conditions.len() + pc.conditions.len(),
        wall
    );
    for (i, f) in figs.iter().enumerate() {
        line_plot(
            &Axes {
                title: &f.title,
                x: &f.x,
                y: &f.y,
            },
            &f.lines,
            f.markers,
        )?
        .write(&fig_dir.join(f.file))?;
        let _ = writeln!(
            report,
            "## Figure {}: {}\n\n*Reproduces the source's figure of {} (plot {} of the {} that \
             MODEL.md section 7 lists). Vector version: [`figures/{}`](figures/{}).*\n\n\
             ![{}](figures/{})\n\n{}\n",
            i + 1,
            f.title,
            f.source.1,
            f.source.0,
            SOURCE_PLOTS,
            svg_name(f.file),
            svg_name(f.file),
            f.title,
            f.file,
            f.about
        );
        if f.markers {
            let _ = writeln!(report, "| line | {} | mean | std |\n|---|---|---|---|", f.x);
            for l in &f.lines {
                for p in &l.points {
                    let _ = writeln!(
                        report,
                        "| {} | {} | {:.1} | {:.1} |",
                        l.label, p.0, p.1, p.2
                    );
                }
            }
        } else {
            let _ = writeln!(report, "| line | value at the last step |\n|---|---|");
            for l in &f.lines {
                if let Some(p) = l.points.last() {
                    let _ = writeln!(report, "| {} | {:.1} (t = {:.0} ns) |", l.label, p.1, p.0);
                }
            }
        }
        report.push('\n');
    }
    write_atomic(&out.join("report.md"), report.as_bytes())
}
