//! Writing a run's files atomically.

use std::fs;
use std::path::Path;

use crate::engine::RunRecord;
use crate::error::{Error, Result};
use crate::observers::fragments::{fragments, Fragments};
use crate::observers::timeseries_header;
use crate::outputs::bonds_table::{write_bonds_csv, BondRows};
use crate::outputs::crackmap::{self, CrackMapOptions};
use crate::outputs::plots::{line_plot, Axes, Line};
use crate::outputs::Summary;
use crate::sample::Sample;

/// Writes `bytes` to `path` through a temporary file in the same directory, so that
/// `path` is either absent, the old file, or the whole new file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = path.with_file_name(format!(".{name}.partial"));
    fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, e))?;
    fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// [`write_atomic`] of what `write` writes, streamed to the temporary file (through a
/// buffer) instead of built in memory first: for the large tables of large samples.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> Result<()> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = path.with_file_name(format!(".{name}.partial"));
    let file = fs::File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
    let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
    write(&mut w)
        .and_then(|()| std::io::Write::flush(&mut w))
        .map_err(|e| Error::io(&tmp, e))?;
    drop(w);
    fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// A `fmt::Write` over an `io::Write` that keeps the first I/O error: text made with
/// `write!` goes to the file as it is made, so a large export never sits in memory whole.
pub struct TextSink<'a> {
    w: &'a mut dyn std::io::Write,
    err: Option<std::io::Error>,
}

impl<'a> TextSink<'a> {
    /// A sink writing to `w`.
    pub fn new(w: &'a mut dyn std::io::Write) -> Self {
        TextSink { w, err: None }
    }

    /// The first I/O error, if any.
    pub fn finish(self) -> std::io::Result<()> {
        self.err.map_or(Ok(()), Err)
    }
}

impl std::fmt::Write for TextSink<'_> {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        if self.err.is_some() {
            return Err(std::fmt::Error);
        }
        self.w.write_all(s.as_bytes()).map_err(|e| {
            self.err = Some(e);
            std::fmt::Error
        })
    }
}

/// [`write_atomic_with`] of the text `write` makes into a [`TextSink`].
pub fn write_text_atomic(path: &Path, write: impl FnOnce(&mut TextSink)) -> Result<()> {
    write_atomic_with(path, |w| {
        let mut sink = TextSink::new(w);
        write(&mut sink);
        sink.finish()
    })
}

/// Removes the finished-run marker of an earlier run in `dir`, before a new run starts.
pub fn clear_finished_marker(dir: &Path) -> Result<()> {
    remove_if_there(&dir.join("summary.json"))
}

/// Files a run writes at the top of its directory.
const RUN_FILES: [&str; 18] = [
    "timeseries.csv",
    "crack_sections.png",
    "crack_sections.svg",
    "bonds.csv",
    "fragments.csv",
    "fragments.png",
    "fragments.svg",
    "stress_strain.png",
    "stress_strain.svg",
    "crack.png",
    "crack.svg",
    "crack_panel.png",
    "crack_panel.svg",
    "crack_steps.png",
    "crack_steps.svg",
    "crack.gif",
    "trajectory.xyz",
    "trajectory.dump",
];

/// Removes what an earlier run wrote into `dir` (its marker first), so that a new run's
/// directory never holds another run's frames or trajectories. Only brittle's own file
/// names are touched: `frames/crack_*.png|svg` and `frames/fragments.csv`, `fields/*_STEP.png|svg`, `data/sample_*.data`,
/// `vtk/frame_*.vtu` (and the legacy `.vtk`) and `vtk/run.pvd`.
pub fn clear_run_outputs(dir: &Path) -> Result<()> {
    clear_finished_marker(dir)?;
    for f in RUN_FILES {
        remove_if_there(&dir.join(f))?;
    }
    for (sub, ours) in [
        (
            "frames",
            (|n: &str| (n.starts_with("crack_") && picture(n)) || n == FRAME_FRAGMENTS)
                as fn(&str) -> bool,
        ),
        (crate::outputs::lammps::DATA_DIR, |n: &str| {
            n.starts_with("sample_") && n.ends_with(".data")
        }),
        ("fields", |n: &str| picture(n) && n.contains('_')),
        (crate::outputs::vtk::DIR, crate::outputs::vtk::is_ours),
    ] {
        let d = dir.join(sub);
        let Ok(entries) = fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            if e.file_name().to_str().is_some_and(ours) {
                remove_if_there(&e.path())?;
            }
        }
        let _ = fs::remove_dir(&d); // only if now empty
    }
    Ok(())
}

/// A picture's file name: a PNG or the SVG beside it.
fn picture(name: &str) -> bool {
    name.ends_with(".png") || name.ends_with(".svg")
}

fn remove_if_there(p: &Path) -> Result<()> {
    match fs::remove_file(p) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(Error::io(p, e)),
    }
}

/// Name of the per-frame fragment table in `frames/`.
pub const FRAME_FRAGMENTS: &str = "fragments.csv";

/// `fragments.csv`: columns `size,count`, one row per fragment size that occurs, in
/// ascending size (so `sum(size * count)` is the number of particles).
pub fn fragments_csv(f: &Fragments) -> String {
    let mut w = CsvText::new(&["size", "count"]);
    for &(size, count) in &f.distribution {
        w.row(&[size.to_string(), count.to_string()]);
    }
    w.finish()
}

/// The fragment-size distribution on log-log axes: number of fragments against size.
pub fn fragments_plot(f: &Fragments) -> Result<crate::outputs::canvas::Picture> {
    let title = format!(
        "Fragment sizes at the end of the run: {} fragment{}, largest {} particles",
        f.n_fragments,
        if f.n_fragments == 1 { "" } else { "s" },
        f.largest
    );
    let points: Vec<(f64, f64)> = f
        .distribution
        .iter()
        .map(|&(s, c)| (s as f64, c as f64))
        .collect();
    crate::outputs::plots::log_log_points(
        &crate::outputs::plots::Axes {
            title: &title,
            x: "fragment size (particles)",
            y: "number of fragments of that size",
        },
        &points,
    )
}

/// Stress (MPa) against strain (%) of each tension stage of a run, one line per stage;
/// none without a tension test.
pub fn stress_strain_plot(
    sample: &Sample,
    record: &RunRecord,
) -> Result<Option<crate::outputs::canvas::Picture>> {
    let lines: Vec<Line> = sample
        .stages
        .list
        .iter()
        .filter_map(|st| {
            let t = st.tension.as_ref()?;
            let points = record
                .observations
                .iter()
                .filter(|o| o.step >= st.first && o.step <= st.last())
                .map(|o| (t.strain((o.step - st.first) as f64 * sample.dt), o.stress))
                .collect();
            Some(stress_strain_line(&st.name, t.rate, points))
        })
        .collect();
    stress_strain_picture(&lines)
}

/// One tension stage's line of [`stress_strain_picture`]: `points` as (strain, stress in
/// Pa), drawn in % and MPa.
pub fn stress_strain_line(stage: &str, rate: f64, points: Vec<(f64, f64)>) -> Line {
    Line {
        label: format!("{stage} (strain rate {rate:e} 1/s)"),
        points: points
            .into_iter()
            .map(|(e, s)| (100.0 * e, s * 1e-6, 0.0))
            .collect(),
    }
}

/// The stress-strain plot of a run's tension stages (none without one).
pub fn stress_strain_picture(lines: &[Line]) -> Result<Option<crate::outputs::canvas::Picture>> {
    if lines.is_empty() {
        return Ok(None);
    }
    line_plot(
        &Axes {
            title: "stress against strain of the tension test",
            x: "strain (%)",
            y: "stress, the grips' pull over the cross-section (MPa)",
        },
        lines,
        false,
    )
    .map(Some)
}

/// The CSV dialect of every table: RFC 4180 quoting, `\n` line ends.
pub(crate) fn csv_writer<W: std::io::Write>(w: W) -> csv::Writer<W> {
    csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(w)
}

/// Writes CSV through a real CSV writer (RFC 4180: a value with a comma, quote or newline
/// is quoted), so that every reader splits the columns as written.
pub struct CsvText(csv::Writer<Vec<u8>>);

impl CsvText {
    /// A CSV with this header row.
    pub fn new<S: AsRef<str>>(header: &[S]) -> Self {
        let mut w = CsvText(csv_writer(Vec::new()));
        w.row(header);
        w
    }

    /// Appends one row.
    pub fn row<S: AsRef<str>>(&mut self, cells: &[S]) {
        self.0
            .write_record(cells.iter().map(|c| c.as_ref()))
            .expect("writing CSV to memory cannot fail");
    }

    /// The text.
    pub fn finish(self) -> String {
        let bytes = self
            .0
            .into_inner()
            .expect("writing CSV to memory cannot fail");
        String::from_utf8(bytes).expect("CSV of UTF-8 cells is UTF-8")
    }
}

/// The time series as CSV text.
pub fn timeseries_csv(sample: &Sample, record: &RunRecord) -> String {
    let mut header = timeseries_header(sample);
    header.push(CRACK_ADVANCE_COLUMN.into());
    let advance = crack_advance_um(sample, record);
    let mut w = CsvText::new(&header);
    for (o, a) in record.observations.iter().zip(advance) {
        let mut row = o.row(sample);
        row.push(format!("{a:.4}"));
        w.row(&row);
    }
    w.finish()
}

/// The time series' last column: the largest crack's tip advance.
pub const CRACK_ADVANCE_COLUMN: &str = "crack_tip_advance_um";

/// The largest crack's tip advance at each observation, um
/// ([`crate::observers::cracks`]).
pub fn crack_advance_um(sample: &Sample, record: &RunRecord) -> Vec<f64> {
    let steps: Vec<u32> = record.observations.iter().map(|o| o.step).collect();
    crate::observers::cracks::cracks(&sample.lattice, &record.break_steps, &steps, sample.dt)
        .advance
        .iter()
        .map(|a| a * 1e6)
        .collect()
}

/// Writes all outputs of a finished run into `dir`; `summary.json` last.
pub fn write_run(dir: &Path, sample: &Sample, record: &RunRecord) -> Result<Summary> {
    write_run_with(dir, sample, record, BondRows::Auto)
}

/// [`write_run`] with `bonds.csv` listing `rows`.
pub fn write_run_with(
    dir: &Path,
    sample: &Sample,
    record: &RunRecord,
    rows: BondRows,
) -> Result<Summary> {
    fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    write_atomic(
        &dir.join("timeseries.csv"),
        timeseries_csv(sample, record).as_bytes(),
    )?;
    write_atomic_with(&dir.join("bonds.csv"), |w| {
        write_bonds_csv(w, sample, &record.break_steps, rows.every_bond(sample))
    })?;
    crackmap::render(
        sample,
        &record.break_steps,
        &CrackMapOptions::final_state(sample),
    )?
    .write(&dir.join("crack.png"))?;
    let frags = fragments(&sample.lattice, &record.break_steps, u32::MAX - 1);
    write_atomic(&dir.join("fragments.csv"), fragments_csv(&frags).as_bytes())?;
    fragments_plot(&frags)?.write(&dir.join("fragments.png"))?;
    if let Some(plot) = stress_strain_plot(sample, record)? {
        plot.write(&dir.join("stress_strain.png"))?;
    }
    let summary = Summary::with_fragments(sample, record, &frags);
    let json = serde_json::to_string_pretty(&summary).expect("summary serialises");
    write_atomic(&dir.join("summary.json"), json.as_bytes())?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::outputs::bonds_table::bonds_csv;

    #[test]
    fn a_streamed_table_is_the_table_and_leaves_no_partial_file() {
        let mut c = crate::RunConfig::default();
        c.lattice.nx = 20;
        c.lattice.ny = 20;
        c.microstructure.microcracks.fraction = Some(0.05);
        let s = Sample::build(&c).unwrap();
        let states = crate::engine::initial_break_steps(&s);
        let dir = std::env::temp_dir().join(format!("brittle-files-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bonds.csv");
        for every in [true, false] {
            write_atomic_with(&path, |w| write_bonds_csv(w, &s, &states, every)).unwrap();
            let text = fs::read_to_string(&path).unwrap();
            assert_eq!(text, bonds_csv(&s, &states, every));
            let rows = text.lines().count() - 1;
            let want = if every {
                s.lattice.n_bonds()
            } else {
                s.microstructure.n_prebroken()
            };
            assert_eq!(rows, want);
        }
        assert!(!dir.join(".bonds.csv.partial").exists());
        let _ = fs::remove_dir_all(dir);
    }
}
