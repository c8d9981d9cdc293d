//! Property test of input checking: the default run config and a small study file,
//! mutated (keys dropped or renamed, values replaced by numbers, strings, nulls, huge and
//! negative values), must be accepted or refused with exit 2, never panic, and never
//! leave a `summary.json` or `conditions.csv` for a refused input.

use std::path::{Path, PathBuf};
use std::process::Command;

use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, TestRunner};
use serde_json::{json, Value};

/// Values a mutation puts in place of another.
fn replacements() -> Vec<Value> {
    vec![
        json!(0),
        json!(1),
        json!(-1),
        json!(3),
        json!(0.5),
        json!(1.5),
        json!(1e-300),
        json!(1e20),
        json!(-1e300),
        json!(1e300),
        json!(4294967295u64),
        json!(4294967296u64),
        json!(9007199254740993u64),
        json!(u64::MAX),
        json!(i64::MIN),
        json!(""),
        json!("abc"),
        json!("1e5"),
        json!("al2o3"),
        json!("f64"),
        json!("missing_map.csv"),
        json!(null),
        json!(true),
        json!([]),
        json!([1, 2]),
        json!({}),
        json!({"x": 1}),
    ]
}

/// Every path (keys and array indices) in `v`, the root excluded.
fn paths(v: &Value, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        Value::Object(m) => {
            for (k, c) in m {
                prefix.push(k.clone());
                out.push(prefix.clone());
                paths(c, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            for (i, c) in a.iter().enumerate() {
                prefix.push(i.to_string());
                out.push(prefix.clone());
                paths(c, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

/// What a mutation does at its path.
#[derive(Clone, Debug)]
enum Op {
    Drop,
    Rename,
    Replace(usize),
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        1 => Just(Op::Drop),
        1 => Just(Op::Rename),
        6 => (0..replacements().len()).prop_map(Op::Replace),
    ]
}

fn apply(root: &mut Value, path: &[String], op: &Op) {
    let (last, parent_path) = path.split_last().expect("non-empty path");
    let mut node = root;
    for p in parent_path {
        node = match node {
            Value::Object(m) => m.get_mut(p).expect("path exists"),
            Value::Array(a) => &mut a[p.parse::<usize>().unwrap()],
            _ => unreachable!(),
        };
    }
    match node {
        Value::Object(m) => match op {
            Op::Drop => {
                m.remove(last);
            }
            Op::Rename => {
                let v = m.remove(last).unwrap();
                m.insert(format!("{last}x"), v);
            }
            Op::Replace(k) => {
                m.insert(last.clone(), replacements()[*k].clone());
            }
        },
        Value::Array(a) => {
            let i: usize = last.parse().unwrap();
            match op {
                Op::Drop | Op::Rename => {
                    a.remove(i);
                }
                Op::Replace(k) => a[i] = replacements()[*k].clone(),
            }
        }
        _ => unreachable!(),
    }
}

/// Applies up to three mutations, each at a path of the value as it then is.
fn mutate(base: &Value, muts: &[(Index, Op)]) -> Value {
    let mut v = base.clone();
    for (at, op) in muts {
        let mut all = Vec::new();
        paths(&v, &mut Vec::new(), &mut all);
        if all.is_empty() {
            break;
        }
        apply(&mut v, &all[at.index(all.len())], op);
    }
    v
}

fn mutations() -> impl Strategy<Value = Vec<(Index, Op)>> {
    prop::collection::vec((any::<Index>(), op()), 1..=3)
}

fn default_config() -> Value {
    let mut v = brittle::RunConfig::default().to_value();
    // Small and short, so that an accepted config is cheap to check.
    v["lattice"] = json!({"nx": 30, "ny": 31});
    v["run"]["steps"] = json!(300);
    v["microstructure"]["microcracks"]["fraction"] = json!(0.02);
    v
}

fn small_study() -> Value {
    json!({
        "name": "fuzz",
        "base": {"lattice": {"nx": 30, "ny": 31}, "run": {"steps": 300, "observe_every": 10}},
        "grid": {"impact.f_max": [0.5, 0.75], "microstructure.microcracks.fraction": [0.0, 0.03]},
        "conditions": [{"microstructure.grains.radius": 3, "seeds": 2}, {"seeds": 1}],
        "seeds": 2,
        "seed": 5
    })
}

fn cases(default: u32) -> u32 {
    std::env::var("BRITTLE_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn runner(n: u32) -> TestRunner {
    TestRunner::new(Config {
        cases: n,
        failure_persistence: None,
        ..Config::default()
    })
}

/// In the library: any mutated config or study is accepted or refused with a config
/// error, never a panic. Thousands of cases in a second or two.
#[test]
fn mutated_inputs_never_panic_in_the_library() {
    let (cfg, study) = (default_config(), small_study());
    runner(cases(5000))
        .run(&(mutations(), any::<bool>()), |(m, which)| {
            if which {
                let v = mutate(&cfg, &m);
                if let Ok(c) = brittle::RunConfig::from_value(v) {
                    if let Err(e) = brittle::Sample::check(&c) {
                        prop_assert_eq!(e.exit_code(), 2, "{}", e);
                    }
                }
            } else {
                let v = mutate(&study, &m);
                if let Err(e) = brittle::experiments::study::Study::from_json(&v.to_string()) {
                    prop_assert_eq!(e.exit_code(), 2, "{}", e);
                }
            }
            Ok(())
        })
        .unwrap();
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brittle-fuzz-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn brittle(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_brittle"))
        .args(args)
        .output()
        .expect("brittle runs")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Through the binary: `--check` exits 0 or 2 and writes nothing; an input it refuses is
/// refused by the real command too (exit 2), with no result file.
#[test]
fn mutated_inputs_through_check_exit_0_or_2_and_write_nothing() {
    let d = tmp("bin");
    let (cfg, study) = (default_config(), small_study());
    let file = d.join("input.json");
    let out = d.join("out");
    let (accepted, refused) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    runner(cases(3000))
        .run(&(mutations(), any::<bool>()), |(m, is_run)| {
            let v = mutate(if is_run { &cfg } else { &study }, &m);
            std::fs::write(&file, v.to_string()).unwrap();
            let (cmd, result) = if is_run {
                (vec!["run", "--config", s(&file)], "summary.json")
            } else {
                (vec!["study", s(&file)], "conditions.csv")
            };
            let mut check = cmd.clone();
            check.extend(["--check", "--out", s(&out)]);
            let o = brittle(&check);
            let code = o.status.code();
            let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
            prop_assert!(code == Some(0) || code == Some(2), "{v}: {code:?} {stderr}");
            prop_assert!(!out.exists(), "--check wrote {}", out.display());
            let n = if code == Some(0) { &accepted } else { &refused };
            n.set(n.get() + 1);
            if code == Some(2) {
                let mut real = cmd.clone();
                real.extend(["--out", s(&out)]);
                let o = brittle(&real);
                let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
                prop_assert_eq!(o.status.code(), Some(2), "{} {}", v, stderr);
                prop_assert!(!out.join(result).exists());
                let _ = std::fs::remove_dir_all(&out);
            }
            Ok(())
        })
        .unwrap();
    let (a, r) = (accepted.get(), refused.get());
    println!("{a} mutated inputs accepted, {r} refused");
    assert!(
        a * 20 > a + r && r * 20 > a + r,
        "both outcomes are exercised: {a} accepted, {r} refused"
    );
    let _ = std::fs::remove_dir_all(d);
}
