//! `brittle merge`: shard directories of one study combined into exactly the outputs of
//! the study run unsharded, with every shard record checked.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::experiments::records::{read_lines, unique_by_run, RunRow};
use crate::experiments::runner::{changed_input, finalize, not_of_study, StudyManifest};
use crate::experiments::study::Study;
use crate::outputs::lock::{check_kind, lock_dir, OutKind};
use crate::outputs::write_atomic;

/// Combines shard directories of one study into `out`: exactly the outputs of the study
/// run unsharded. Every run must be present in some shard; a line of a shard's
/// `runs.jsonl` that is not a whole record of the study is an error naming file and line.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<()> {
    let first = dirs
        .first()
        .ok_or_else(|| Error::config("merge", "give at least one study directory"))?;
    let mut manifests = Vec::new();
    for d in dirs {
        let p = d.join("study.json");
        let text = std::fs::read_to_string(&p).map_err(|e| Error::io(&p, e))?;
        let m: StudyManifest = serde_json::from_str(&text)
            .map_err(|e| Error::config("merge", format!("{}: {e}", p.display())))?;
        manifests.push(m);
    }
    let m0 = &manifests[0];
    for (d, m) in dirs.iter().zip(&manifests) {
        if let Some(changed) = changed_input(&m0.inputs, &m.inputs) {
            return Err(Error::config(
                "merge",
                format!(
                    "{} and {} were run on different contents of {changed}",
                    first.display(),
                    d.display()
                ),
            ));
        }
        if m.study != m0.study || m.inputs != m0.inputs {
            return Err(Error::config(
                "merge",
                format!(
                    "{} belongs to a different study than {}",
                    d.display(),
                    first.display()
                ),
            ));
        }
    }
    check_kind(out, OutKind::Study)?;
    // A directory of another study would keep that study's plots beside this one's.
    if let Ok(text) = std::fs::read_to_string(out.join("study.json")) {
        match serde_json::from_str::<StudyManifest>(&text) {
            Ok(m) if m.study == m0.study && m.inputs == m0.inputs => {}
            _ => {
                return Err(Error::config(
                    "--out",
                    format!(
                        "{} holds a different study; merge into a new directory (or one of this study's)",
                        out.display()
                    ),
                ))
            }
        }
    }
    let study = Study::new(m0.study.clone())?;
    if let Some(changed) = changed_input(&m0.inputs, &study.inputs) {
        return Err(Error::config(
            "merge",
            format!("{changed} has changed since the shards were run; restore it to merge them"),
        ));
    }
    let mut unique = unique_by_run(read_shard_records(&study, dirs)?, &mut |_, _, _| {})?;
    unique.sort_by_key(|r| r.run);
    if unique.len() != study.runs.len() {
        return Err(Error::config(
            "merge",
            format!("the directories hold {} of the study's {} runs; finish or add the missing shards first", unique.len(), study.runs.len()),
        ));
    }
    let _lock = lock_dir(out, "--out")?;
    write_atomic(
        &out.join("study.json"),
        serde_json::to_string_pretty(&StudyManifest::of(&study, None))
            .expect("serialises")
            .as_bytes(),
    )?;
    finalize(&study, out, &unique)
}

/// Every record of the shards, each with its file and line; a line that is not a whole
/// record of `study` is an error naming them.
fn read_shard_records(study: &Study, dirs: &[PathBuf]) -> Result<Vec<(RunRow, String)>> {
    let mut rows = Vec::new();
    for d in dirs {
        let path = d.join("runs.jsonl");
        let (lines, cut_short) = read_lines(&path)?;
        if cut_short {
            return Err(Error::Other(format!(
                "{}: the last line is cut short (the shard was interrupted); resume that shard, then merge",
                path.display()
            )));
        }
        for l in lines {
            let at = format!("{} line {}", path.display(), l.line);
            let r = l
                .record
                .and_then(|r| not_of_study(study, &r).map_or(Ok(r), Err))
                .map_err(|why| Error::Other(format!("{at} {why}")))?;
            rows.push((r, at));
        }
    }
    Ok(rows)
}
