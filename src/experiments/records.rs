//! `runs.jsonl`: one JSON record per finished run, appended whole, read back on resume.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use crate::engine::RunRecord;
use crate::error::{Error, Result};
use crate::experiments::study::RunSpec;
use crate::observers::BrokenCounts;
use crate::sample::Sample;

/// Broken-bond time series of one run, at its observation steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Observation steps.
    pub step: Vec<u32>,
    /// Bonds broken during the run (N_d) at each step.
    pub n_broken: Vec<u32>,
    /// Matrix bonds broken.
    pub matrix: Vec<u32>,
    /// Boundary bonds broken.
    pub gb: Vec<u32>,
}

/// The record of one finished run of a study. It holds no timings, so the same run gives
/// the same record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRow {
    /// Global run index in the study.
    pub run: usize,
    /// Condition index.
    pub condition: usize,
    /// Replica index within the condition.
    pub replica: u32,
    /// The run's seed (its config's `seed`).
    pub seed: u64,
    /// The condition's settings.
    pub params: Map<String, Value>,
    /// Engine that ran it.
    pub engine: String,
    /// Pre-broken bonds.
    pub n_prebroken: u32,
    /// N_d.
    pub n_broken: u32,
    /// N_t.
    pub n_broken_total: u32,
    /// Matrix bonds broken during the run.
    pub n_broken_matrix: u32,
    /// Boundary bonds broken during the run.
    pub n_broken_gb: u32,
    /// Boundary bonds in the sample.
    pub n_gb_bonds: u32,
    /// First break during the run.
    pub first_break_step: Option<u32>,
    /// Broken bonds over time.
    pub series: Series,
}

impl RunRow {
    /// The record of `spec` run as `record` on `sample`.
    pub fn new(
        spec: &RunSpec,
        params: &Map<String, Value>,
        sample: &Sample,
        record: &RunRecord,
    ) -> Self {
        let c = BrokenCounts::from_break_steps(
            &sample.lattice,
            &sample.microstructure,
            &record.break_steps,
            u32::MAX - 1,
        );
        let pre = sample.microstructure.n_prebroken() as u32;
        let obs = &record.observations;
        RunRow {
            run: spec.index,
            condition: spec.condition,
            replica: spec.replica,
            seed: spec.seed,
            params: params.clone(),
            engine: record.info.engine.clone(),
            n_prebroken: pre,
            n_broken: c.total,
            n_broken_total: c.total + pre,
            n_broken_matrix: c.matrix,
            n_broken_gb: c.gb,
            n_gb_bonds: sample.microstructure.n_boundary_bonds() as u32,
            first_break_step: crate::engine::first_break_step(&record.break_steps),
            series: Series {
                step: obs.iter().map(|o| o.step).collect(),
                n_broken: obs.iter().map(|o| o.broken.total).collect(),
                matrix: obs.iter().map(|o| o.broken.matrix).collect(),
                gb: obs.iter().map(|o| o.broken.gb).collect(),
            },
        }
    }
}

/// Reads the whole records of a `runs.jsonl`. A last line without its newline or that does
/// not parse (a write cut short by a kill) is dropped and cut off the file, so appending can
/// go on from the last whole record.
pub fn read_and_repair(path: &Path) -> Result<Vec<RunRow>> {
    let file = match File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(vec![]),
        Err(e) => return Err(Error::io(path, e)),
    };
    let mut rows = Vec::new();
    let mut good_len = 0u64;
    let mut reader = BufReader::new(file);
    let mut line = String::new();
    loop {
        line.clear();
        let n = reader
            .read_line(&mut line)
            .map_err(|e| Error::io(path, e))?;
        if n == 0 {
            break;
        }
        if !line.ends_with('\n') {
            break; // cut short
        }
        match serde_json::from_str::<RunRow>(line.trim_end()) {
            Ok(r) => {
                rows.push(r);
                good_len += n as u64;
            }
            Err(_) => break,
        }
    }
    let len = std::fs::metadata(path)
        .map_err(|e| Error::io(path, e))?
        .len();
    if len != good_len {
        let f = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| Error::io(path, e))?;
        f.set_len(good_len).map_err(|e| Error::io(path, e))?;
    }
    Ok(rows)
}

/// Appends records to a `runs.jsonl`, one whole line per write.
pub struct RunLog {
    path: PathBuf,
    file: File,
}

impl RunLog {
    /// Opens (creating) the log for appending.
    pub fn open(path: &Path) -> Result<Self> {
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| Error::io(path, e))?;
        Ok(RunLog {
            path: path.to_path_buf(),
            file,
        })
    }

    /// Appends one record and flushes it to the OS.
    pub fn append(&mut self, row: &RunRow) -> Result<()> {
        let mut line = serde_json::to_string(row).expect("record serialises");
        line.push('\n');
        self.file
            .write_all(line.as_bytes())
            .map_err(|e| Error::io(&self.path, e))?;
        self.file.flush().map_err(|e| Error::io(&self.path, e))
    }
}

/// Writes records sorted by run index as a whole new `runs.jsonl` (atomically).
pub fn write_sorted(path: &Path, rows: &[RunRow]) -> Result<()> {
    let mut sorted: Vec<&RunRow> = rows.iter().collect();
    sorted.sort_by_key(|r| r.run);
    let mut text = String::new();
    for r in sorted {
        text.push_str(&serde_json::to_string(r).expect("record serialises"));
        text.push('\n');
    }
    crate::outputs::write_atomic(path, text.as_bytes())
}
