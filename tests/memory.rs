//! The memory estimate that refuses runs too big for the machine is honest: at least the
//! peak a run really allocates, and not so far above it that fitting runs are refused.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use brittle::experiments::ensemble::cpu_engine;
use brittle::experiments::fcc_run::{run_fcc, FccOutputs};
use brittle::experiments::single::run_and_write;
use brittle::outputs::extras::Extras;
use brittle::{RunConfig, Sample};

/// Counts live bytes and their peak.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            let now = LIVE.fetch_add(l.size(), Ordering::Relaxed) + l.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static A: Counting = Counting;

/// Peak bytes allocated above the start while building, running and writing `config`.
fn peak_of(config: &RunConfig) -> usize {
    let dir = std::env::temp_dir().join(format!("brittle-memory-{}", std::process::id()));
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    {
        let sample = Sample::build(config).unwrap();
        run_and_write(
            &sample,
            cpu_engine(&sample).as_mut(),
            &Extras::default(),
            &dir,
            &mut |_| Ok(()),
        )
        .unwrap();
    }
    let _ = std::fs::remove_dir_all(dir);
    PEAK.load(Ordering::Relaxed) - base
}

#[test]
fn the_estimate_bounds_the_peak_within_a_factor_of_three() {
    // One test in this binary, so no other thread allocates meanwhile.
    for (nx, ny, precision, grains) in [
        (200, 201, "f32", false),
        (300, 301, "f64", false),
        (200, 201, "f64", true),
    ] {
        let mut sets = vec![
            format!("lattice.nx={nx}"),
            format!("lattice.ny={ny}"),
            "run.steps=20".into(),
            format!("precision={precision}"),
            "microstructure.microcracks.fraction=0.05".into(),
        ];
        if grains {
            sets.push("microstructure.grains.radius=6".into());
        }
        let config = RunConfig::from_json_with_overrides(None, &sets).unwrap();
        let estimate = Sample::memory_estimate(&config) as usize;
        let peak = peak_of(&config);
        println!("{nx} x {ny} {precision} grains {grains}: estimate {estimate} B, peak {peak} B, ratio {:.2}", estimate as f64 / peak as f64);
        assert!(
            estimate >= peak && estimate <= 3 * peak,
            "{nx} x {ny} {precision} grains {grains}: estimate {estimate} B, peak {peak} B"
        );
    }
    // The fcc block's (its own accounting, FccSample::memory_estimate), with its
    // observations' bond energies.
    for (n, precision) in [(32, "f32"), (24, "f64")] {
        let sets = [
            "lattice.kind=fcc".to_string(),
            format!("lattice.nx={n}"),
            format!("lattice.ny={n}"),
            format!("lattice.nz={n}"),
            "run.steps=20".into(),
            format!("precision={precision}"),
            "microstructure.microcracks.fraction=0.05".into(),
        ];
        let config = RunConfig::from_json_with_overrides(None, &sets).unwrap();
        let estimate = Sample::memory_estimate(&config) as usize;
        let peak = peak_of_fcc(&config);
        println!(
            "fcc {n}^3 {precision}: estimate {estimate} B, peak {peak} B, ratio {:.2}",
            estimate as f64 / peak as f64
        );
        assert!(
            estimate >= peak && estimate <= 3 * peak,
            "fcc {n}^3 {precision}: estimate {estimate} B, peak {peak} B"
        );
    }
}

/// [`peak_of`] for an fcc config.
fn peak_of_fcc(config: &RunConfig) -> usize {
    let dir = std::env::temp_dir().join(format!("brittle-memory-fcc-{}", std::process::id()));
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    run_fcc(config, &FccOutputs::default(), None, &dir, &mut |_| {}).unwrap();
    let _ = std::fs::remove_dir_all(dir);
    PEAK.load(Ordering::Relaxed) - base
}
