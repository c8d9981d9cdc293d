//! Studies: sharding and merging, resuming after an interruption, redoing one run alone.

use std::path::{Path, PathBuf};
use std::process::Command;

use brittle::experiments::merge::merge;
use brittle::experiments::records::read_records;
use brittle::experiments::runner::{run_one, run_study, Shard, StudyOptions};
use brittle::experiments::study::Study;

const STUDY: &str = r#"{
  "name": "test",
  "base": {"lattice": {"nx": 30, "ny": 30}, "run": {"steps": 800, "observe_every": 20}},
  "grid": {"impact.f_max": [0.5, 0.75]},
  "conditions": [{"microstructure.microcracks.fraction": 0.03, "seeds": 3}, {"microstructure.microcracks.fraction": 0.065}],
  "seeds": 2,
  "seed": 42
}"#;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brittle-study-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn opts(threads: usize, shard: Option<Shard>) -> StudyOptions {
    StudyOptions::cpu(threads, shard)
}

#[test]
fn sharded_and_merged_equals_unsharded() {
    let study = Study::from_json(STUDY).unwrap();
    assert_eq!(study.runs.len(), 10);
    let whole = tmp("whole");
    run_study(&study, &whole, &opts(2, None)).unwrap();
    let shards: Vec<PathBuf> = (0..3).map(|k| tmp(&format!("shard{k}"))).collect();
    for (k, d) in shards.iter().enumerate() {
        run_study(&study, d, &opts(1, Some(Shard { index: k, count: 3 }))).unwrap();
        assert!(
            !d.join("conditions.csv").exists(),
            "a shard alone is not a finished study"
        );
    }
    let merged = tmp("merged");
    merge(&shards, &merged).unwrap();
    for f in [
        "conditions.csv",
        "runs.jsonl",
        "mean_timeseries.csv",
        "study.json",
        "plots/n_d_vs_impact_f_max.png",
    ] {
        assert_eq!(read(&whole.join(f)), read(&merged.join(f)), "{f} differs");
    }
    // Two shards out of three are not the whole study.
    let e = merge(&shards[..2], &tmp("partial"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("of the study's 10 runs"), "{e}");
}

#[test]
fn conditions_csv_holds_the_statistics_of_the_records() {
    let study = Study::from_json(STUDY).unwrap();
    let dir = tmp("stats");
    run_study(&study, &dir, &opts(2, None)).unwrap();
    let rows = read_records(&dir.join("runs.jsonl")).unwrap();
    let csv = String::from_utf8(read(&dir.join("conditions.csv"))).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for line in csv.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let c: usize = cells[0].parse().unwrap();
        let xs: Vec<f64> = rows
            .iter()
            .filter(|r| r.condition == c)
            .map(|r| r.n_broken as f64)
            .collect();
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let std = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        assert_eq!(cells[col("runs")], xs.len().to_string());
        assert!((cells[col("n_d_mean")].parse::<f64>().unwrap() - mean).abs() < 1e-6);
        assert!((cells[col("n_d_std")].parse::<f64>().unwrap() - std).abs() < 1e-6);
        assert!((cells[col("n_d_sem")].parse::<f64>().unwrap() - std / n.sqrt()).abs() < 1e-6);
    }
}

#[test]
fn an_interrupted_study_resumes_to_the_same_outputs() {
    let study = Study::from_json(STUDY).unwrap();
    let whole = tmp("uninterrupted");
    run_study(&study, &whole, &opts(2, None)).unwrap();
    // Interrupt: keep 4 whole records and half of the fifth, as a kill mid-write leaves it.
    let cut = tmp("cut");
    std::fs::create_dir_all(&cut).unwrap();
    std::fs::copy(whole.join("study.json"), cut.join("study.json")).unwrap();
    let log = String::from_utf8(read(&whole.join("runs.jsonl"))).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    let mut partial = lines[..4].join("\n");
    partial.push('\n');
    partial.push_str(&lines[4][..lines[4].len() / 2]);
    std::fs::write(cut.join("runs.jsonl"), partial).unwrap();
    let redone = run_study(&study, &cut, &opts(2, None)).unwrap();
    assert_eq!(redone, 6, "only the missing runs are run");
    for f in ["conditions.csv", "runs.jsonl", "mean_timeseries.csv"] {
        assert_eq!(read(&whole.join(f)), read(&cut.join(f)), "{f} differs");
    }
    // Running a finished study again does nothing.
    assert_eq!(run_study(&study, &cut, &opts(2, None)).unwrap(), 0);
}

#[test]
fn a_stopped_study_keeps_its_finished_runs_and_resumes() {
    // Runs of about 0.2 s each, so the stop comes while the study runs.
    let slow = STUDY.replace(
        r#""nx": 30, "ny": 30}, "run": {"steps": 800"#,
        r#""nx": 100, "ny": 101}, "run": {"steps": 2000"#,
    );
    let study = Study::from_json(&slow).unwrap();
    let whole = tmp("unstopped");
    run_study(&study, &whole, &opts(1, None)).unwrap();
    let cut = tmp("stopped");
    let o = opts(1, None);
    // Asked to stop while the study runs: the run in flight ends at its next observation.
    let stop = o.stop.clone();
    let stopper = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(300));
        stop.request();
    });
    let e = run_study(&study, &cut, &o).unwrap_err();
    stopper.join().unwrap();
    assert!(matches!(e, brittle::Error::Interrupted), "{e}");
    assert!(!cut.join("conditions.csv").exists());
    let kept = read_records(&cut.join("runs.jsonl")).unwrap();
    assert!(kept.len() < study.runs.len(), "{} runs kept", kept.len());
    let redone = run_study(&study, &cut, &opts(1, None)).unwrap();
    assert_eq!(redone, study.runs.len() - kept.len());
    for f in ["conditions.csv", "runs.jsonl"] {
        assert_eq!(read(&whole.join(f)), read(&cut.join(f)), "{f} differs");
    }
}

#[test]
fn a_killed_study_process_resumes() {
    let dir = tmp("killed");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("s.json");
    // Bigger runs so that the kill lands mid-study.
    std::fs::write(
        &file,
        STUDY
            .replace("\"steps\": 800", "\"steps\": 4000")
            .replace("\"nx\": 30, \"ny\": 30", "\"nx\": 60, \"ny\": 60"),
    )
    .unwrap();
    let out = dir.join("out");
    let bin = env!("CARGO_BIN_EXE_brittle");
    let args = [
        "study",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "1",
    ];
    let mut child = Command::new(bin).args(args).spawn().unwrap();
    let log = out.join("runs.jsonl");
    let start = std::time::Instant::now();
    while std::fs::read_to_string(&log).map_or(0, |s| s.lines().count()) < 2
        && start.elapsed().as_secs() < 60
    {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = read_records(&log).unwrap().len();
    assert!(before < 10, "the kill came after the study finished");
    assert!(!out.join("conditions.csv").exists());
    let o = Command::new(bin).args(args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = read_records(&log).unwrap();
    assert_eq!(rows.len(), 10);
    let mut ids: Vec<usize> = rows.iter().map(|r| r.run).collect();
    ids.dedup();
    assert_eq!(ids, (0..10).collect::<Vec<_>>(), "each run once, in order");
    assert!(out.join("conditions.csv").exists());
}

#[test]
fn any_run_redone_alone_gives_its_record() {
    let study = Study::from_json(STUDY).unwrap();
    let dir = tmp("single");
    run_study(&study, &dir, &opts(2, None)).unwrap();
    let rows = read_records(&dir.join("runs.jsonl")).unwrap();
    for n in [1, 7] {
        let alone = run_one(&study, &study.runs[n]).unwrap();
        assert_eq!(alone, rows[n]);
    }
    // The same through the command line, with full run outputs.
    let file = dir.join("s.json");
    std::fs::write(&file, STUDY).unwrap();
    let out = dir.join("run7");
    let o = Command::new(env!("CARGO_BIN_EXE_brittle"))
        .args([
            "study",
            file.to_str().unwrap(),
            "--single",
            "7",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value = serde_json::from_slice(&read(&out.join("summary.json"))).unwrap();
    assert_eq!(s["n_broken"], rows[7].n_broken);
    assert_eq!(s["n_prebroken"], rows[7].n_prebroken);
    assert_eq!(
        s["config"]["seed"],
        rows[7].seed.to_string(),
        "seeds are written as strings"
    );
}

#[test]
fn a_bad_study_file_fails_before_any_run() {
    let dir = tmp("bad");
    std::fs::create_dir_all(&dir).unwrap();
    for (text, key) in [
        (STUDY.replace("\"seeds\": 2", "\"seeds\": 0"), "seeds"),
        (STUDY.replace("impact.f_max", "impact.fmax"), "fmax"),
        (STUDY.replace("[0.5, 0.75]", "[]"), "grid.impact.f_max"),
        (STUDY.replace("[0.5, 0.75]", "[0.5, -2]"), "impact.f_max"),
    ] {
        let file = dir.join("s.json");
        std::fs::write(&file, text).unwrap();
        let out = dir.join("out");
        let o = Command::new(env!("CARGO_BIN_EXE_brittle"))
            .args([
                "study",
                file.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(key), "{key}: {err}");
        assert!(!out.join("runs.jsonl").exists());
    }
}

/// The text of `plots/NAME.svg` in `dir` (the SVG beside each PNG holds its text as text).
fn plot_text(dir: &Path, name: &str) -> String {
    String::from_utf8(read(&dir.join("plots").join(format!("{name}.svg")))).unwrap()
}

#[test]
fn plot_legends_give_their_runs_and_staged_n_d_says_all_stages() {
    let study = Study::from_json(STUDY).unwrap();
    let dir = tmp("legends");
    run_study(&study, &dir, &opts(2, None)).unwrap();
    // One line per microcrack fraction: 3 seeds at 0.03, 2 at 0.065.
    let t = plot_text(&dir, "n_d_vs_impact_f_max");
    assert!(t.contains("(n = 3)") && t.contains("(n = 2)"), "{t}");
    assert!(t.contains("bonds broken during the impact, N_d"));
    let staged = Study::from_json(
        r#"{"base": {"lattice": {"nx": 30, "ny": 30}, "stages": [
              {"name": "impact", "steps": 300, "impact": {"f_max": 0.5}},
              {"name": "pull", "steps": 300, "tension": {"axis": "y", "strain_rate": 2e4}}]},
            "grid": {"stages.0.impact.f_max": [0.5, 0.75]}, "seeds": 1, "seed": 3}"#,
    )
    .unwrap();
    let sdir = tmp("legends-staged");
    run_study(&staged, &sdir, &opts(2, None)).unwrap();
    for name in ["n_d_vs_time", "n_d_vs_stages_0_impact_f_max"] {
        let t = plot_text(&sdir, name);
        assert!(t.contains("bonds broken in all stages, N_d"), "{name}: {t}");
        assert!(!t.contains("during the impact"), "{name}");
    }
    let _ = std::fs::remove_dir_all(dir);
    let _ = std::fs::remove_dir_all(sdir);
}
