//! Studies and inputs that cannot lie: the hostile cases of issue 9, one test (or more)
//! per case, through the binary as a user runs it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The binary under test; `BRITTLE_BIN` points these tests at another build (to show that
/// an older one fails them).
fn bin() -> String {
    std::env::var("BRITTLE_BIN").unwrap_or_else(|_| env!("CARGO_BIN_EXE_brittle").into())
}

fn brittle_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(bin());
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("brittle runs")
}

fn brittle(args: &[&str]) -> Output {
    brittle_env(args, &[])
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brittle-trust-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A small study: 2 conditions x 3 seeds on 40 x 41 for 600 steps.
const STUDY: &str = r#"{
  "base": {"lattice": {"nx": 40, "ny": 41}, "run": {"steps": 600}},
  "grid": {"impact.f_max": [0.5, 0.75]},
  "seeds": 3, "seed": 7
}"#;

fn write(p: &Path, text: &str) {
    std::fs::write(p, text).unwrap();
}

fn run_study(file: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut a = vec!["study", s(file), "--out", s(out), "--threads", "2"];
    a.extend(extra);
    brittle(&a)
}

fn lines(p: &Path) -> Vec<String> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

fn csv_rows(p: &Path) -> Vec<Vec<String>> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_path(p)
        .unwrap();
    r.records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect()
}

/// A finished reference study and its files, made once per test that needs one.
fn finished(name: &str) -> (PathBuf, PathBuf, PathBuf) {
    let d = tmp(name);
    let file = d.join("s.json");
    write(&file, STUDY);
    let whole = d.join("whole");
    let o = run_study(&file, &whole, &[]);
    assert!(o.status.success(), "{}", err(&o));
    (d, file, whole)
}

// 1. Duplicate records, conflicting records, and one writer per study directory.
#[test]
fn case_01_resume_drops_identical_duplicates_and_refuses_conflicts() {
    let (d, file, whole) = finished("dup");
    let reference = std::fs::read(whole.join("conditions.csv")).unwrap();
    let log = whole.join("runs.jsonl");
    let last = lines(&log).pop().unwrap();
    std::fs::OpenOptions::new()
        .append(true)
        .open(&log)
        .and_then(|mut f| std::io::Write::write_all(&mut f, format!("{last}\n").as_bytes()))
        .unwrap();
    let o = run_study(&file, &whole, &[]);
    assert!(o.status.success(), "{}", err(&o));
    assert!(
        err(&o).contains("repeats the record of run 5"),
        "{}",
        err(&o)
    );
    assert_eq!(lines(&log).len(), 6, "each run once");
    assert_eq!(
        std::fs::read(whole.join("conditions.csv")).unwrap(),
        reference,
        "statistics of 3 runs per condition, as before"
    );
    // A different record of the same run: an error naming the run, nothing changed.
    let conflicting = last.replace("\"engine\":\"cpu", "\"engine\":\"other-cpu");
    assert_ne!(conflicting, last);
    let mut text = std::fs::read_to_string(&log).unwrap();
    text.push_str(&conflicting);
    text.push('\n');
    write(&log, &text);
    let o = run_study(&file, &whole, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", err(&o));
    assert!(
        err(&o).contains("run 5 has two different records"),
        "{}",
        err(&o)
    );
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn case_01_a_second_invocation_on_a_study_in_use_stops_at_once() {
    let d = tmp("lock");
    let file = d.join("s.json");
    write(&file, STUDY);
    let out = d.join("out");
    // This test process holds the directory, as a first `brittle study` would.
    let held = brittle::outputs::lock::lock_dir(&out, "--out").unwrap();
    let start = std::time::Instant::now();
    let o = run_study(&file, &out, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", err(&o));
    assert!(
        err(&o).contains("is in use by another brittle process"),
        "{}",
        err(&o)
    );
    assert!(start.elapsed().as_secs() < 20, "refused at once");
    assert!(!out.join("runs.jsonl").exists() && !out.join("study.json").exists());
    drop(held);
    let o = run_study(&file, &out, &[]);
    assert!(o.status.success(), "{}", err(&o));
    assert!(
        !out.join(brittle::outputs::lock::LOCK_FILE).exists(),
        "a finished study leaves no lock file"
    );
    // Two real overlapping invocations: one finishes, the other is refused.
    let out2 = d.join("out2");
    let mut first = Command::new(bin())
        .args(["study", s(&file), "--out", s(&out2), "--threads", "1"])
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !out2.join("study.json").exists() && t0.elapsed().as_secs() < 30 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let second = run_study(&file, &out2, &[]);
    let first_ok = first.wait().unwrap().success();
    assert!(first_ok);
    if second.status.success() {
        // The first had already finished: then the second found nothing to do.
        assert!(String::from_utf8_lossy(&second.stdout).contains("0 run now"));
    } else {
        assert!(err(&second).contains("in use"), "{}", err(&second));
    }
    assert_eq!(lines(&out2.join("runs.jsonl")).len(), 6);
    let _ = std::fs::remove_dir_all(d);
}

/// Two grains (left and right halves) of a 40 x 41 lattice as a CSV map; `flip` swaps them
/// and moves the boundary.
fn map_csv(cut: usize) -> String {
    let mut t = String::new();
    for _ in 0..41 {
        let row: Vec<&str> = (0..40).map(|i| if i < cut { "0" } else { "1" }).collect();
        t.push_str(&row.join(","));
        t.push('\n');
    }
    t
}

// 2. Input-file contents are part of a study's identity.
#[test]
fn case_02_a_changed_grain_map_is_refused_on_resume_and_merge() {
    let d = tmp("map");
    let map = d.join("map.csv");
    write(&map, &map_csv(20));
    let study = STUDY.replace(
        r#""run": {"steps": 600}}"#,
        &format!(
            r#""run": {{"steps": 600}}, "microstructure": {{"grains": {{"map": "{}", "gb_energy_ratio": 0.2}}}}}}"#,
            s(&map)
        ),
    );
    let file = d.join("s.json");
    write(&file, &study);
    let out = d.join("out");
    let o = run_study(&file, &out, &["--shard", "0/2"]);
    assert!(o.status.success(), "{}", err(&o));
    let manifest = std::fs::read_to_string(out.join("study.json")).unwrap();
    assert!(manifest.contains("sha256:"), "{manifest}");
    write(&map, &map_csv(10));
    let o = run_study(&file, &out, &["--shard", "0/2"]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("other contents of"), "{}", err(&o));
    // Shards run on different map contents do not merge.
    let other = d.join("other");
    let o = run_study(&file, &other, &["--shard", "1/2"]);
    assert!(o.status.success(), "{}", err(&o));
    let o = brittle(&["merge", s(&out), s(&other), "--out", s(&d.join("m"))]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("different contents"), "{}", err(&o));
    let _ = std::fs::remove_dir_all(d);
}

// 3. No panic on an empty bench ensemble.
#[test]
fn case_03_bench_refuses_an_empty_ensemble() {
    for (flag, v) in [("--ensemble", "0"), ("--steps", "0"), ("--gpu-steps", "0")] {
        let o = brittle(&["bench", "--steps", "10", flag, v]);
        assert_eq!(o.status.code(), Some(2), "{flag}: {}", err(&o));
        assert!(err(&o).contains(flag), "{}", err(&o));
        assert!(!err(&o).contains("panicked"));
    }
}

// 4. Malformed records are redone on resume and named on merge; later records survive.
#[test]
fn case_04_malformed_records_are_redone_and_named() {
    let (d, file, whole) = finished("malformed");
    let reference_log = std::fs::read(whole.join("runs.jsonl")).unwrap();
    let reference = std::fs::read(whole.join("conditions.csv")).unwrap();
    let cut = d.join("cut");
    std::fs::create_dir_all(&cut).unwrap();
    std::fs::copy(whole.join("study.json"), cut.join("study.json")).unwrap();
    let mut ls = lines(&whole.join("runs.jsonl"));
    let mut v: serde_json::Value = serde_json::from_str(&ls[1]).unwrap();
    v["series"]["n_broken"].as_array_mut().unwrap().pop();
    ls[1] = v.to_string();
    ls[2] = "{\"run\": 2, not json".into();
    write(&cut.join("runs.jsonl"), &(ls.join("\n") + "\n"));
    let o = run_study(&file, &cut, &[]);
    assert!(o.status.success(), "{}", err(&o));
    let e = err(&o);
    assert!(e.contains("line 2 has series of different lengths"), "{e}");
    assert!(e.contains("line 3 is not a run record"), "{e}");
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("2 run now"),
        "only those two are redone"
    );
    assert_eq!(
        std::fs::read(cut.join("runs.jsonl")).unwrap(),
        reference_log
    );
    assert_eq!(
        std::fs::read(cut.join("conditions.csv")).unwrap(),
        reference
    );
    // Merge names the file and the line.
    let shard = d.join("shard");
    let o = run_study(&file, &shard, &["--shard", "0/1"]);
    assert!(o.status.success(), "{}", err(&o));
    let mut ls = lines(&shard.join("runs.jsonl"));
    let mut v: serde_json::Value = serde_json::from_str(&ls[3]).unwrap();
    v["series"]["gb"].as_array_mut().unwrap().truncate(3);
    ls[3] = v.to_string();
    write(&shard.join("runs.jsonl"), &(ls.join("\n") + "\n"));
    let o = brittle(&["merge", s(&shard), "--out", s(&d.join("m"))]);
    assert_eq!(o.status.code(), Some(1), "{}", err(&o));
    assert!(
        err(&o).contains("runs.jsonl line 4 has series"),
        "{}",
        err(&o)
    );
    assert!(!err(&o).contains("panicked"));
    let _ = std::fs::remove_dir_all(d);
}

/// A real `brittle run` of `sets` (on a small, short sample unless `sets` says otherwise)
/// is refused with exit 2, naming `key`, and writes no result.
fn check_refused(sets: &[&str], key: &str) -> String {
    let out = tmp(&format!("refused-{}", key.replace(['.', '[', ']'], "_")));
    let mut a = vec!["run", "--out", s(&out)];
    for x in ["lattice.nx=20", "lattice.ny=21", "run.steps=50"] {
        if !sets
            .iter()
            .any(|y| y.split('=').next() == x.split('=').next())
        {
            a.extend(["--set", x]);
        }
    }
    for x in sets {
        a.extend(["--set", x]);
    }
    let o = brittle(&a);
    assert_eq!(o.status.code(), Some(2), "{sets:?}: {}", err(&o));
    let e = err(&o);
    assert!(e.contains(key), "{sets:?}: {e}");
    assert!(!e.contains("panicked"), "{e}");
    assert!(!out.join("summary.json").exists());
    let _ = std::fs::remove_dir_all(out);
    e
}

fn check_accepted(sets: &[&str]) {
    let mut a = vec!["run", "--check"];
    for x in sets {
        a.extend(["--set", x]);
    }
    let o = brittle(&a);
    assert!(o.status.success(), "{sets:?}: {}", err(&o));
}

// 5. Values that do not fit are refused, whatever number form they come in.
#[test]
fn case_05_out_of_range_numbers_are_refused() {
    // A negative count is a bad value of its option, not an unknown flag.
    for args in [
        ["run", "--check", "--threads", "-1"],
        ["run", "--check", "--magnify", "-3"],
    ] {
        let o = brittle(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", err(&o));
        assert!(err(&o).contains(args[2]), "{args:?}: {}", err(&o));
        assert!(
            !err(&o).contains("unexpected argument"),
            "{args:?}: {}",
            err(&o)
        );
    }
    for c in ["1e20", "1.8446744073709552e19", "1e300", "1e19", "-1e300"] {
        check_refused(&[&format!("impact.center={c}")], "impact.center");
    }
    for (set, key) in [
        ("lattice.nx=1e2", "lattice.nx"),
        ("lattice.nx=18446744073709551616", "lattice.nx"),
        ("run.steps=4294967296", "run.steps"),
        ("impact.width=-1", "impact.width"),
        ("seed=1e20", "seed"),
        ("seed=-3", "seed"),
        ("run.observe_every=0.5", "run.observe_every"),
    ] {
        check_refused(&[set], key);
    }
    check_accepted(&["seed=18446744073709551615"]);
    check_accepted(&["seed=\"11918899964885929644\""]);
}

// 6. Every condition checked in full before anything is written.
#[test]
fn case_06_every_condition_is_checked_before_the_first_run() {
    let d = tmp("validate");
    let map = d.join("map.csv");
    write(&map, &map_csv(20));
    let cases: Vec<(String, &str)> = vec![
        (
            r#""lattice.nx": [40, 6], "microstructure.microcracks.count": [1000]"#.into(),
            "microstructure.microcracks.count",
        ),
        (
            r#""lattice.nx": [40, 3], "microstructure.grains.radius": [3]"#.into(),
            "microstructure.grains.radius",
        ),
        (
            format!(
                r#""microstructure.grains.map": ["{}", "missing.csv"]"#,
                s(&map)
            ),
            "microstructure.grains.map",
        ),
        (r#""run.dt": [1e-10, 8e-10]"#.into(), "run.dt"),
    ];
    for (grid, key) in cases {
        let file = d.join("s.json");
        write(
            &file,
            &format!(
                r#"{{"base": {{"lattice": {{"nx": 40, "ny": 41}}, "run": {{"steps": 600}}}}, "grid": {{{grid}}}, "seeds": 2}}"#
            ),
        );
        let out = d.join("out");
        let o = run_study(&file, &out, &[]);
        assert_eq!(o.status.code(), Some(2), "{grid}: {}", err(&o));
        let e = err(&o);
        assert!(
            e.contains(key) && e.contains("condition 1 ("),
            "{grid}: {e}"
        );
        assert!(!out.join("runs.jsonl").exists() && !out.join("study.json").exists());
    }
    let file = d.join("s.json");
    write(&file, STUDY);
    let out = d.join("out");
    for (extra, key) in [
        (vec!["--maps", "--frames", "9999"], "--frames"),
        (vec!["--maps", "--export", "pdb"], "--export"),
        (vec!["--maps", "--fields", "temp"], "--fields"),
        (vec!["--frames", "300"], "--frames"),
        (vec!["--single", "1", "--frames", "9999"], "--frames"),
    ] {
        let start = std::time::Instant::now();
        let o = run_study(&file, &out, &extra);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", err(&o));
        assert!(err(&o).contains(key), "{extra:?}: {}", err(&o));
        assert!(!out.join("runs.jsonl").exists(), "{extra:?}: nothing run");
        assert!(start.elapsed().as_secs() < 20);
    }
    let _ = std::fs::remove_dir_all(d);
}

// 7. Size limits: memory estimated before allocating; threads clamped.
#[test]
fn case_07_what_does_not_fit_in_memory_is_refused_first() {
    let limit = [("BRITTLE_MEMORY_LIMIT", "8G")];
    let o = brittle_env(
        &[
            "run",
            "--set",
            "lattice.nx=16384",
            "--set",
            "lattice.ny=16384",
            "--out",
            "/nonexistent-brittle",
        ],
        &limit,
    );
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    let e = err(&o);
    assert!(
        e.contains("lattice") && e.contains("GiB of memory") && e.contains("available"),
        "{e}"
    );
    let d = tmp("memory");
    let file = d.join("s.json");
    write(
        &file,
        &STUDY.replace("\"seeds\": 3", "\"seeds\": 4294967295"),
    );
    let out = d.join("out");
    let o = brittle_env(&["study", s(&file), "--out", s(&out)], &limit);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(
        err(&o).contains("study: seeds") && err(&o).contains("available"),
        "{}",
        err(&o)
    );
    assert!(!out.exists());
    // A run that does not fit a smaller limit, refused by --check too, however the limit
    // is written; one that is not a size is an error on the variable, not a cap left off.
    for limit in ["512M", "512MiB", "0.5GB", "100 MB", "abc", "-5G"] {
        let o = brittle_env(
            &[
                "run",
                "--check",
                "--set",
                "lattice.nx=2000",
                "--set",
                "lattice.ny=2000",
            ],
            &[("BRITTLE_MEMORY_LIMIT", limit)],
        );
        assert_eq!(o.status.code(), Some(2), "{limit}: {}", err(&o));
        assert!(
            err(&o).contains("BRITTLE_MEMORY_LIMIT"),
            "{limit}: {}",
            err(&o)
        );
    }
    let o = brittle_env(&["run", "--check"], &[("BRITTLE_MEMORY_LIMIT", "8X")]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("is not a size"), "{}", err(&o));
    write(&file, STUDY);
    let o = brittle(&["study", s(&file), "--out", s(&out), "--threads", "100000"]);
    assert!(o.status.success(), "{}", err(&o));
    assert!(
        err(&o).contains("--threads 100000 is more than the"),
        "{}",
        err(&o)
    );
    let _ = std::fs::remove_dir_all(d);
}

// 8. One rule for fraction and count; checked arithmetic; plain messages.
#[test]
fn case_08_one_rule_true_messages_plain_numbers() {
    let small = ["lattice.nx=40", "lattice.ny=41"];
    let f = check_refused(
        &[
            small[0],
            small[1],
            "microstructure.microcracks.fraction=0.99999",
        ],
        "microstructure.microcracks.fraction",
    );
    let c = check_refused(
        &[small[0], small[1], "microstructure.microcracks.count=4759"],
        "microstructure.microcracks.count",
    );
    assert!(
        f.contains("at most 4758") && c.contains("at most 4758"),
        "{f}\n{c}"
    );
    check_accepted(&["impact.rise_steps=4294967295", "impact.fall_steps=1"]);
    check_accepted(&[
        "impact.rise_steps=4294967295",
        "impact.fall_steps=4294967295",
    ]);
    let e = check_refused(
        &["impact.rise_steps=0", "impact.fall_steps=0"],
        "impact.rise_steps",
    );
    assert!(e.contains("both 0"), "{e}");
    let e = check_refused(
        &[r#"material={"density": 3800, "bulk_modulus": 350e9, "surface_energy": 4, "r0": 1e300}"#],
        "material",
    );
    assert!(!e.contains("NaN") && e.contains("1e300"), "{e}");
    let e = check_refused(
        &["microstructure.grains.radius=1e300"],
        "microstructure.grains.radius",
    );
    assert!(e.contains("1e300") && !e.contains("00000000000"), "{e}");
}

// 9. Class names are unique.
#[test]
fn case_09_phase_names_that_collide_with_class_names_are_refused() {
    for names in [["a", "b", "a/b"], ["x", "y", "gb:x"]] {
        let phases = format!(
            r#"microstructure.phases=[{{"name":"{}","fraction":0.5}},{{"name":"{}","fraction":0.25}},{{"name":"{}","fraction":0.25}}]"#,
            names[0], names[1], names[2]
        );
        let e = check_refused(
            &["microstructure.grains.radius=5", &phases],
            "microstructure.phases[2].name",
        );
        assert!(e.contains("letters, digits"), "{e}");
    }
}

// 10. The output directory and the adapter are checked before the run, exit 2.
#[test]
fn case_10_out_and_adapter_are_checked_first() {
    let d = tmp("out");
    let file = d.join("a-file");
    write(&file, "x");
    let start = std::time::Instant::now();
    let o = brittle(&["run", "--out", s(&file)]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("--out"), "{}", err(&o));
    assert!(start.elapsed().as_secs() < 10, "refused before the run");
    let study = d.join("s.json");
    write(&study, STUDY);
    let o = brittle(&["study", s(&study), "--out", s(&file.join("sub"))]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("--out"), "{}", err(&o));
    // --adapter beside the CPU engine (every command's default) picks nothing: said so.
    for args in [
        vec!["run", "--check", "--adapter", "nvidia"],
        vec![
            "study",
            s(&study),
            "--check",
            "--adapter",
            "nvidia",
            "--out",
            s(&d.join("st")),
        ],
    ] {
        let o = brittle(&args);
        assert!(o.status.success(), "{args:?}: {}", err(&o));
        assert!(
            err(&o).contains("the CPU engine runs here and ignores it"),
            "{}",
            err(&o)
        );
    }
    let info = brittle(&["info"]);
    if String::from_utf8_lossy(&info.stdout).contains("no GPU adapter found") {
        println!("case_10 --adapter: SKIPPED (no GPU adapter on this machine)");
        return;
    }
    let o = brittle(&[
        "run",
        "--engine",
        "gpu",
        "--adapter",
        "no-such-adapter-xyz",
        "--out",
        s(&d.join("o")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("--adapter"), "{}", err(&o));
    assert!(!d.join("o").join("summary.json").exists());
}

// 11. CSV through a real writer.
#[test]
fn case_11_conditions_csv_quotes_values_with_commas() {
    let d = tmp("csv");
    let m1 = d.join("o,k.csv");
    let m2 = d.join("plain.csv");
    write(&m1, &map_csv(20));
    write(&m2, &map_csv(10));
    let file = d.join("s.json");
    write(
        &file,
        &format!(
            r#"{{"base": {{"lattice": {{"nx": 40, "ny": 41}}, "run": {{"steps": 300}}}},
                "grid": {{"microstructure.grains.map": ["{}", "{}"],
                          "material": [{{"preset": "al2o3", "mass": 3.3e-12}}, "al2o3"]}}}}"#,
            s(&m1),
            s(&m2)
        ),
    );
    let out = d.join("out");
    let o = run_study(&file, &out, &[]);
    assert!(o.status.success(), "{}", err(&o));
    let rows = csv_rows(&out.join("conditions.csv"));
    let n = rows[0].len();
    assert_eq!(rows.len(), 5);
    for r in &rows {
        assert_eq!(r.len(), n, "{r:?}");
    }
    let col = rows[0]
        .iter()
        .position(|h| h == "microstructure.grains.map")
        .unwrap();
    assert!(rows.iter().any(|r| r[col] == s(&m1)), "{rows:?}");
    let mat = rows[0].iter().position(|h| h == "material").unwrap();
    assert!(rows
        .iter()
        .any(|r| r[mat].starts_with('{') && r[mat].contains("3.3e-12")));
    let _ = std::fs::remove_dir_all(d);
}

// 12. Seeds as strings, exact.
#[test]
fn case_12_seeds_are_written_as_exact_strings() {
    let (d, _file, whole) = finished("seeds");
    let study = brittle::experiments::study::Study::from_json(STUDY).unwrap();
    let mut big = 0;
    for (line, spec) in lines(&whole.join("runs.jsonl")).iter().zip(&study.runs) {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_eq!(v["seed"], serde_json::Value::String(spec.seed.to_string()));
        big += (spec.seed > 1 << 53) as usize;
    }
    assert!(big > 0, "some derived seed is above 2^53");
    let _ = std::fs::remove_dir_all(d);
}

// 13. Exports once, duplicate keys and conditions refused, old outputs removed.
#[test]
fn case_13_duplicates_refused_and_old_outputs_removed() {
    let d = tmp("minor");
    let out = d.join("out");
    let small = [
        "--set",
        "lattice.nx=30",
        "--set",
        "lattice.ny=30",
        "--set",
        "run.steps=200",
    ];
    let mut a = vec![
        "run",
        "--out",
        s(&out),
        "--frames",
        "100,200",
        "--export",
        "xyz,xyz",
    ];
    a.extend(small);
    let o = brittle(&a);
    assert!(o.status.success(), "{}", err(&o));
    let xyz = std::fs::read_to_string(out.join("trajectory.xyz")).unwrap();
    assert_eq!(xyz.matches("step=").count(), 2, "each frame once");
    assert!(out.join("frames/crack_000100.png").exists());
    let mut a = vec!["run", "--out", s(&out)];
    a.extend(small);
    let o = brittle(&a);
    assert!(o.status.success(), "{}", err(&o));
    assert!(!out.join("trajectory.xyz").exists() && !out.join("frames").exists());
    assert!(out.join("summary.json").exists());
    // A key given twice with --set: the last would silently win.
    let o = brittle(&[
        "run",
        "--check",
        "--set",
        "lattice.nx=50",
        "--set",
        "lattice.nx=60",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(
        err(&o).contains("lattice.nx") && err(&o).contains("given twice with --set"),
        "{}",
        err(&o)
    );
    // Duplicate keys in a config file and in a study file.
    let cfg = d.join("c.json");
    write(&cfg, r#"{"impact": {"f_max": 0.5, "f_max": 0.7}}"#);
    let o = brittle(&["run", "--check", "--config", s(&cfg)]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(
        err(&o).contains("\"f_max\" appears twice") && err(&o).contains("impact"),
        "{}",
        err(&o)
    );
    let file = d.join("s.json");
    for (text, what) in [
        (r#"{"seeds": 2, "seeds": 3}"#, "\"seeds\" appears twice"),
        (
            r#"{"grid": {"impact.f_max": [0.5, 0.5]}}"#,
            "lists 0.5 twice",
        ),
        (
            r#"{"conditions": [{"impact.f_max": 0.5}, {"impact.f_max": 0.5}]}"#,
            "conditions 0 and 1 have the same settings",
        ),
    ] {
        write(&file, text);
        let o = brittle(&["study", s(&file), "--check", "--out", s(&d.join("st"))]);
        assert_eq!(o.status.code(), Some(2), "{text}: {}", err(&o));
        assert!(err(&o).contains(what), "{text}: {}", err(&o));
    }
    let _ = std::fs::remove_dir_all(d);
}

// 14. A run's outputs and a study's never share a directory; merge keeps to its study's.
#[test]
fn case_14_runs_studies_and_merges_keep_to_their_own_directories() {
    let d = tmp("kinds");
    let small = [
        "--set",
        "lattice.nx=30",
        "--set",
        "lattice.ny=31",
        "--set",
        "run.steps=100",
    ];
    let (run_dir, study_dir) = (d.join("run"), d.join("study"));
    let mut a = vec!["run", "--out", s(&run_dir)];
    a.extend(small);
    assert!(brittle(&a).status.success());
    let file = d.join("s.json");
    write(&file, STUDY);
    let o = run_study(&file, &run_dir, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(
        err(&o).contains("holds a run's outputs (summary.json)"),
        "{}",
        err(&o)
    );
    assert!(
        !run_dir.join("runs.jsonl").exists(),
        "nothing of the study written"
    );
    let o = brittle(&["study", s(&file), "--single", "0", "--out", s(&run_dir)]);
    assert!(
        o.status.success(),
        "a single run may replace a run: {}",
        err(&o)
    );
    assert!(run_study(&file, &study_dir, &[]).status.success());
    let mut a = vec!["run", "--out", s(&study_dir)];
    a.extend(small);
    let o = brittle(&a);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(
        err(&o).contains("holds a study's outputs (study.json)"),
        "{}",
        err(&o)
    );
    assert!(!study_dir.join("summary.json").exists());
    // Merging into a directory of another study would leave that study's plots about.
    let other = d.join("other");
    write(&file, &STUDY.replace("\"seed\": 7", "\"seed\": 8"));
    assert!(run_study(&file, &other, &[]).status.success());
    let o = brittle(&["merge", s(&study_dir), "--out", s(&other)]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("holds a different study"), "{}", err(&o));
    let o = brittle(&["merge", s(&study_dir), "--out", s(&run_dir)]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    let merged = d.join("merged");
    for _ in 0..2 {
        let o = brittle(&["merge", s(&study_dir), "--out", s(&merged)]);
        assert!(o.status.success(), "{}", err(&o));
    }
    assert_eq!(
        std::fs::read(merged.join("runs.jsonl")).unwrap(),
        std::fs::read(study_dir.join("runs.jsonl")).unwrap(),
        "a merge copies records unchanged"
    );
    let _ = std::fs::remove_dir_all(d);
}
