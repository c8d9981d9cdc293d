//! Particle exports of a real run: the XYZ trajectory, the LAMMPS dump and the LAMMPS data
//! files share one box that holds every particle at every frame, and a rerun clears them.

use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brittle-part-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run(out: &Path, extra: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_brittle"))
        .args(["run", "--out", out.to_str().unwrap()])
        .args(["--set", "lattice.nx=30", "--set", "lattice.ny=30"])
        .args(["--set", "run.steps=600", "--set", "impact.f_max=0.75"])
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn numbers(s: &str) -> Vec<f64> {
    s.split(' ').map(|x| x.parse().unwrap()).collect()
}

/// The quoted value of `key` in an extended-XYZ comment line.
fn quoted<'a>(line: &'a str, key: &str) -> &'a str {
    let start = line.find(&format!("{key}=\"")).unwrap() + key.len() + 2;
    &line[start..start + line[start..].find('"').unwrap()]
}

#[test]
fn one_box_holds_every_particle_of_every_frame_in_all_three_exports() {
    let out = tmp("box");
    run(
        &out,
        &["--frames", "0,300,600", "--export", "xyz,dump,data"],
    );
    let n = 900;

    // XYZ: box = Origin + diagonal of Lattice, the same at each frame.
    let xyz = std::fs::read_to_string(out.join("trajectory.xyz")).unwrap();
    let lines: Vec<&str> = xyz.lines().collect();
    let head = lines[1];
    let origin = numbers(quoted(head, "Origin"));
    let cell = numbers(quoted(head, "Lattice"));
    let (lo, hi) = (
        [origin[0], origin[1], origin[2]],
        [
            origin[0] + cell[0],
            origin[1] + cell[4],
            origin[2] + cell[8],
        ],
    );
    for f in 0..3 {
        let frame = &lines[f * (n + 2)..(f + 1) * (n + 2)];
        assert_eq!(quoted(frame[1], "Origin"), quoted(head, "Origin"));
        assert_eq!(quoted(frame[1], "Lattice"), quoted(head, "Lattice"));
        for row in &frame[2..] {
            let x = numbers(&row.split(' ').skip(1).take(3).collect::<Vec<_>>().join(" "));
            assert!((0..3).all(|k| lo[k] < x[k] && x[k] < hi[k]), "{row}");
        }
    }

    // The dump's bounds and the data files' bounds are the same numbers.
    let bounds = format!(
        "ITEM: BOX BOUNDS ff ff pp\n{} {}\n{} {}\n{} {}\n",
        lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]
    );
    let dump = std::fs::read_to_string(out.join("trajectory.dump")).unwrap();
    assert_eq!(dump.matches(&bounds).count(), 3, "{bounds}");
    for step in [0, 300, 600] {
        let data = out.join(format!("data/sample_{step:06}.data"));
        let text = std::fs::read_to_string(&data).unwrap();
        let want = format!(
            "{} {} xlo xhi\n{} {} ylo yhi\n{} {} zlo zhi\n",
            lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]
        );
        assert!(text.contains(&want), "{}", data.display());
        assert!(text.contains(&format!("\n{n} atoms\n")));
    }

    // A rerun without exports leaves none of them behind.
    run(&out, &[]);
    for f in ["trajectory.xyz", "trajectory.dump", "data"] {
        assert!(!out.join(f).exists(), "{f} left from the first run");
    }
}
