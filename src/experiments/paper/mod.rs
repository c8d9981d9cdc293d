//! `brittle paper`: the source study of MODEL.md section 7, its figures and `report.md`.
//!
//! Two studies: 444 microcracked runs and 350 polycrystal runs, each an ordinary
//! resumable study in its own sub-directory; the figures are drawn from their records.
//! With [`Lattice::Fcc`] the same conditions run on a 3D block (MODEL.md section 9).

use std::fmt::Write as _;
use std::path::Path;

use serde_json::{json, Map, Value};

use crate::error::{Error, Result};
use crate::experiments::records::read_records;
use crate::experiments::runner::{run_study, StudyOptions};
use crate::experiments::study::{Study, StudyFile};
use crate::outputs::plots::{line_plot, Axes};
use crate::outputs::write_atomic;

mod figures;

use figures::{figures, svg_name, SOURCE_PLOTS};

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

/// The sample the study runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lattice {
    /// The source's 100 x 101 triangular lattice.
    Triangle,
    /// An FCC block of the source's 100 x 101 layers, this many of them (MODEL.md
    /// section 9: the 3D `al2o3`, the pulse on a disc of layer 0).
    Fcc(usize),
}

impl Lattice {
    /// The study's base config; with `grains`, the polycrystals' (on fcc their grains are
    /// Voronoi cells: zero-temperature Potts growth stalls near R = 4 r0 there).
    fn base(self, grains: bool) -> Value {
        match self {
            Lattice::Triangle => json!({}),
            Lattice::Fcc(nz) if grains => json!({
                "lattice": {"kind": "fcc", "nx": 100, "ny": 101, "nz": nz},
                "microstructure": {"grains": {"method": "voronoi"}}
            }),
            Lattice::Fcc(nz) => json!({"lattice": {"kind": "fcc", "nx": 100, "ny": 101, "nz": nz}}),
        }
    }

    /// The sample in words, for the report.
    fn describe(self) -> String {
        match self {
            Lattice::Triangle => "100 x 101 lattice".into(),
            Lattice::Fcc(nz) => format!("100 x 101 x {nz} fcc block"),
        }
    }
}

fn cond(pairs: &[(&str, f64)], seeds: u32) -> Map<String, Value> {
    let mut m: Map<String, Value> = pairs
        .iter()
        .map(|(k, v)| (k.to_string(), json!(v)))
        .collect();
    m.insert("seeds".into(), json!(seeds));
    m
}

/// The microcracked samples of MODEL.md section 7 (444 runs) on `lattice`; `quick` keeps
/// a few conditions with 3 seeds each.
pub fn microcrack_study(quick: bool, lattice: Lattice) -> StudyFile {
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
        base: lattice.base(false),
        grid: Default::default(),
        conditions,
        seeds: 1,
        seed: 2024,
    }
}

/// The polycrystals of MODEL.md section 7 (350 runs, 10 microstructures per condition) on
/// `lattice`; `quick` keeps a few ratios with 2 microstructures each.
pub fn polycrystal_study(quick: bool, lattice: Lattice) -> StudyFile {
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
        base: lattice.base(true),
        grid: Default::default(),
        conditions,
        seeds,
        seed: 2025,
    }
}

/// Runs (or resumes) both parts of the source study on `lattice` in `out` and writes the
/// figures and `report.md`.
pub fn run_paper(out: &Path, quick: bool, lattice: Lattice, opts: &StudyOptions) -> Result<()> {
    // Both studies are checked before either runs.
    let mc = Study::new(microcrack_study(quick, lattice))?;
    let pc = Study::new(polycrystal_study(quick, lattice)).map_err(|e| match lattice {
        Lattice::Fcc(nz) => Error::config(
            "--fcc-layers",
            format!("{nz} layers do not hold the polycrystals' grains (R = 15 r0 needs at least 8): {e}"),
        ),
        Lattice::Triangle => e,
    })?;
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
    let figs = figures((&mc, &mc_rows), (&pc, &pc_rows), &lattice.describe());
    let fig_dir = out.join("figures");
    std::fs::create_dir_all(&fig_dir).map_err(|e| Error::io(&fig_dir, e))?;
    let mut report = String::new();
    let _ = writeln!(
        report,
        "# The source study{}{}\n",
        if lattice == Lattice::Triangle {
            ""
        } else {
            " in 3D"
        },
        if quick { " (quick version)" } else { "" }
    );
    let sample = match lattice {
        Lattice::Triangle => "MODEL.md section 7 on the reference sample (Al2O3, 100 x 101 particles, 5000 steps of 0.1 ns, \
             triangular pulse over 500 steps on the 10 centre particles of row 0)"
            .to_string(),
        Lattice::Fcc(nz) => format!(
            "MODEL.md section 7's conditions on a 100 x 101 x {nz} fcc block (MODEL.md section 9: the 3D al2o3 \
             with the cleavage rule; 5000 steps of 0.1 ns; the triangular pulse over 500 steps, each pulse height \
             per particle, on the {} particles of layer 0 within 5 r0 of its middle; the polycrystals' grains are \
             Voronoi cells of the target radius, as zero-temperature Potts growth stalls near 4 r0 on this lattice). \
             The source is 2D: these are its figures' 3D counterparts, not a reproduction",
            fcc_disc_size(nz)?
        ),
    };
    let _ = writeln!(
        report,
        "{sample}. {} microcracked runs in \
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
            "## Figure {}: {}\n\n*{} the source's figure of {} (plot {} of the {} that \
             MODEL.md section 7 lists). Vector version: [`figures/{}`](figures/{}).*\n\n\
             ![{}](figures/{})\n\n{}\n",
            i + 1,
            f.title,
            match lattice {
                Lattice::Triangle => "Reproduces",
                Lattice::Fcc(_) => "The 3D counterpart of",
            },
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

/// The particles the 3D study's pulse loads on an `nz`-layer block.
fn fcc_disc_size(nz: usize) -> Result<usize> {
    let c = crate::config::RunConfig::from_value(Lattice::Fcc(nz).base(false))?;
    Ok(crate::sample_fcc::FccSample::build(&c)?.loaded.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_3d_study_runs_the_source_conditions_on_an_fcc_block() {
        for quick in [true, false] {
            let (flat, deep) = (
                polycrystal_study(quick, Lattice::Triangle),
                polycrystal_study(quick, Lattice::Fcc(10)),
            );
            assert_eq!(flat.conditions, deep.conditions);
            let m = Study::new(microcrack_study(quick, Lattice::Fcc(10))).unwrap();
            let p = Study::new(deep).unwrap();
            assert_eq!(
                m.runs.len(),
                Study::new(microcrack_study(quick, Lattice::Triangle))
                    .unwrap()
                    .runs
                    .len()
            );
            for r in m.runs.iter().chain(&p.runs) {
                let l = &r.config.lattice;
                assert_eq!(
                    (l.kind, l.nx, l.ny, l.nz),
                    (crate::config::LatticeKind::Fcc, 100, 101, 10)
                );
            }
        }
        // Too few layers for R = 15 r0 grains: refused before anything runs, naming the flag.
        let dir = std::env::temp_dir().join(format!("brittle-paper-fcc-{}", std::process::id()));
        let e = run_paper(&dir, true, Lattice::Fcc(4), &StudyOptions::cpu(1, None)).unwrap_err();
        assert!(
            e.to_string().contains("--fcc-layers") && e.to_string().contains("radius"),
            "{e}"
        );
        assert!(!dir.join("microcracks").exists());
        assert!(fcc_disc_size(4).unwrap() > 60);
    }
}
