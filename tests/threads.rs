//! The CPU engine's schedules and thread counts give one result, to the bit: one run split
//! over threads by blocks of rows equals the one-thread run, and the one-pass step (whose
//! last step before an observation also adds up the potential energy) equals the
//! stage-by-stage passes it replaced (with their separate energy pass), whether it makes
//! several steps a pass (the default for large samples) or one.

mod common;

use brittle::engine::cpu::{Balance, CpuEngine, Schedule, PASS_STEPS};
use brittle::engine::{run_to_end, Engine, RunRecord, State};
use brittle::real::Real;
use brittle::Sample;
use common::{bits, sample};

/// The whole record (observations with their energies, to the bit) and the final state.
fn run<T: Real>(s: &Sample, mut e: CpuEngine<'_, T>) -> (RunRecord, State) {
    let rec = run_to_end(&mut e, s, &mut |_| Ok(())).unwrap();
    (rec, e.state().unwrap())
}

fn same(what: &str, a: &(RunRecord, State), b: &(RunRecord, State)) {
    assert_eq!(a.0.observations.len(), b.0.observations.len(), "{what}");
    for (x, y) in a.0.observations.iter().zip(&b.0.observations) {
        assert_eq!(x.broken, y.broken, "{what}: step {}", x.step);
        for (q, u, v) in [
            ("kinetic", x.kinetic, y.kinetic),
            ("potential", x.potential, y.potential),
            ("external work", x.external_work, y.external_work),
        ] {
            assert_eq!(u.to_bits(), v.to_bits(), "{what}: {q} at step {}", x.step);
        }
    }
    assert_eq!(a.0.break_steps, b.0.break_steps, "{what}: break steps");
    assert!(bits(&a.1) == bits(&b.1), "{what}: final states differ");
}

fn check_threads<T: Real>(s: &Sample, threads: &[usize]) {
    let one = run(s, CpuEngine::<T>::new(s));
    assert!(
        one.0.observations.last().unwrap().broken.total > 0,
        "the run breaks bonds"
    );
    // Several steps a pass (the default's and others), and a step a pass.
    let schedules = [
        Schedule::Wavefront(PASS_STEPS),
        Schedule::Wavefront(2),
        Schedule::Wavefront(4),
        Schedule::Rows,
    ];
    for &n in threads.iter().chain(&[1]) {
        for schedule in schedules {
            let e = CpuEngine::<T>::with_threads(s, n)
                .unwrap()
                .scheduled(schedule);
            assert_eq!(e.threads(), n.min(s.lattice.ny / 2));
            let what = format!("{n} threads, {schedule:?}, {}", T::NAME);
            same(&what, &run(s, e), &one);
        }
        // Blocks that split elsewhere every pass (the default moves them by measured
        // times, which differ from run to run), and blocks that never move.
        for (schedule, balance) in [
            (Schedule::Wavefront(PASS_STEPS), Balance::Shuffled(n as u64)),
            (Schedule::Rows, Balance::Shuffled(n as u64 + 100)),
            (Schedule::Wavefront(PASS_STEPS), Balance::Even),
        ] {
            let e = CpuEngine::<T>::with_threads(s, n)
                .unwrap()
                .scheduled(schedule)
                .balanced(balance);
            let what = format!("{n} threads, {schedule:?}, {balance:?}, {}", T::NAME);
            same(&what, &run(s, e), &one);
        }
    }
    let passes = run(s, CpuEngine::<T>::with_schedule(s, Schedule::Passes));
    same(&format!("passes, {}", T::NAME), &passes, &one);
}

#[test]
fn threads_and_schedules_agree_on_a_microcracked_polycrystal() {
    let s = sample(&[
        "lattice.nx=50",
        "lattice.ny=61",
        "impact.f_max=0.75",
        "run.steps=700",
        "microstructure.microcracks.fraction=0.03",
        "microstructure.grains.radius=4",
        "microstructure.grains.gb_energy_ratio=0.5",
    ]);
    check_threads::<f32>(&s, &[2, 3, 7]);
    check_threads::<f64>(&s, &[2, 5]);
}

#[test]
fn blocks_move_between_passes_and_keep_covering_the_rows() {
    let s = sample(&["lattice.nx=20", "lattice.ny=30", "run.steps=40"]);
    let blocks = |b: Balance| {
        let mut e = CpuEngine::<f32>::with_threads(&s, 3).unwrap().balanced(b);
        let mut seen = vec![e.blocks().to_vec()];
        for _ in 0..10 {
            e.advance(1).unwrap();
            let b = e.blocks().to_vec();
            assert_eq!((b.len(), b[0].start, b[2].end), (3, 0, 30), "{b:?}");
            assert!(b.windows(2).all(|w| w[0].end == w[1].start), "{b:?}");
            assert!(b.iter().all(|r| r.len() >= 2), "{b:?}");
            seen.push(b);
        }
        seen.dedup();
        seen.len()
    };
    assert!(blocks(Balance::Shuffled(1)) > 5);
    assert_eq!(blocks(Balance::Even), 1);
}

#[test]
fn blocks_of_two_rows_and_odd_widths() {
    // Blocks of two rows each (the fewest the engine takes), an odd row width, and more
    // threads asked for than blocks can be made.
    let s = sample(&[
        "lattice.nx=31",
        "lattice.ny=12",
        "impact.f_max=1.5",
        "impact.width=6",
        "run.steps=400",
        // Observations 7 steps apart: three pairs of steps, then one alone.
        "run.observe_every=7",
    ]);
    check_threads::<f32>(&s, &[6, 4]);
    assert_eq!(CpuEngine::<f32>::with_threads(&s, 50).unwrap().threads(), 6);
}

#[test]
fn threads_agree_on_shapes_boundaries_and_loads() {
    // The left-edge load spans the blocks: its work must add up in the one-thread order.
    for (what, s) in common::shaped_samples() {
        println!("{what}");
        check_threads::<f32>(&s, &[2, 3]);
    }
    let (_, s) = common::shaped_samples().remove(0);
    check_threads::<f64>(&s, &[2]);
}

#[test]
fn threads_agree_on_tension_with_damping() {
    // Grips on every row's ends (along x) in every block, and damping after each kick.
    for axis in ["x", "y"] {
        let s = sample(&[
            "lattice.nx=30",
            "lattice.ny=33",
            &format!(r#"tension={{"axis": "{axis}", "strain_rate": 2e5}}"#),
            "run.damping=2e7",
            "microstructure.microcracks.fraction=0.02",
            "run.steps=600",
        ]);
        check_threads::<f32>(&s, &[2, 3]);
        check_threads::<f64>(&s, &[2]);
    }
}

#[test]
fn threads_agree_on_stages() {
    let s = sample(&[
        "lattice.nx=30",
        "lattice.ny=33",
        // Stages of odd lengths: where one begins, a pair of steps in one pass must not.
        r#"stages=[{"steps": 301, "impact": {"f_max": 0.9}}, {"steps": 99, "damping": 1e8},
                   {"steps": 300, "tension": {"axis": "x", "strain_rate": 2e5}, "damping": 1e7}]"#,
    ]);
    check_threads::<f32>(&s, &[2, 3]);
    check_threads::<f64>(&s, &[2]);
}

#[test]
fn threads_agree_on_a_projectile() {
    let s = sample(&[
        "lattice.nx=40",
        "lattice.ny=41",
        r#"projectile={"radius": 5, "density": 3800, "speed": 300, "angle": 25}"#,
        "run.steps=700",
    ]);
    check_threads::<f32>(&s, &[2, 3]);
}

#[test]
fn the_vector_row_kernel_equals_the_passes_at_every_row_width_around_its_lanes() {
    // The one-pass step runs rows that span the lattice in AVX-512 registers (16 f32 or 8
    // f64 lanes, the row's ends in masked lanes) or AVX2 ones (8 or 4), whichever the CPU
    // has: rows narrower than one register, of one register, and one lane either side of
    // one and two.
    use brittle::engine::cpu::{simd_width, SimdWidth};
    if simd_width() == SimdWidth::Baseline {
        println!("SKIPPED in part: this CPU has no AVX2, so the row kernel does not run");
    }
    let mut broke = 0;
    for nx in [2, 3, 4, 5, 7, 8, 9, 15, 16, 17, 31, 33] {
        let width = format!("impact.width={}", (nx / 3).max(1));
        let mut set = vec![
            format!("lattice.nx={nx}"),
            "lattice.ny=9".to_string(),
            "impact.f_max=2".to_string(),
            width,
            "run.steps=300".to_string(),
            "microstructure.microcracks.fraction=0.05".to_string(),
        ];
        if nx >= 31 {
            // Two classes: per-bond constants.
            set.extend(["lattice.ny=30", "microstructure.grains.radius=3"].map(String::from));
        }
        let s = sample(&set.iter().map(String::as_str).collect::<Vec<_>>());
        for f32_run in [true, false] {
            let (rows, passes, what) = if f32_run {
                let rows = run(&s, CpuEngine::<f32>::new(&s));
                let passes = run(&s, CpuEngine::<f32>::with_schedule(&s, Schedule::Passes));
                (rows, passes, format!("nx = {nx}, f32"))
            } else {
                let rows = run(&s, CpuEngine::<f64>::new(&s));
                let passes = run(&s, CpuEngine::<f64>::with_schedule(&s, Schedule::Passes));
                (rows, passes, format!("nx = {nx}, f64"))
            };
            same(&what, &rows, &passes);
            let wavefront = if f32_run {
                let e = CpuEngine::<f32>::with_schedule(&s, Schedule::Wavefront(PASS_STEPS));
                run(&s, e)
            } else {
                let e = CpuEngine::<f64>::with_schedule(&s, Schedule::Wavefront(PASS_STEPS));
                run(&s, e)
            };
            same(&format!("{what}, wavefront"), &wavefront, &passes);
            broke += rows.0.observations.last().unwrap().broken.total;
        }
    }
    assert!(broke > 0, "the runs break bonds");
}

#[test]
fn the_row_kernel_in_avx2_registers_on_a_cpu_with_avx512() {
    // A CPU with AVX-512 steps in its registers, so the AVX2 copy of the row kernel (what
    // most laptops run) would go untested there: run the tests that compare the row
    // kernel with the passes again, in a child process capped at AVX2 (`BRITTLE_SIMD`
    // holds for a whole process).
    use brittle::engine::cpu::{simd_width, SimdWidth};
    if std::env::var_os("BRITTLE_SIMD").is_some() {
        return println!("(a child of this test, or capped by the caller: not run again)");
    }
    if simd_width() != SimdWidth::Avx512 {
        return println!("SKIPPED: this CPU has no AVX-512; the tests above ran its widest path");
    }
    let tests = [
        "the_vector_row_kernel_equals_the_passes_at_every_row_width_around_its_lanes",
        "threads_and_schedules_agree_on_a_microcracked_polycrystal",
    ];
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args(tests)
        .args(["--exact", "--test-threads", "1", "--nocapture"])
        .env("BRITTLE_SIMD", "avx2")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "capped at AVX2:\n{text}");
    assert!(
        text.contains("2 passed"),
        "capped at AVX2, both ran:\n{text}"
    );
}
