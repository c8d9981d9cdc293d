//! Traces of FCC runs on the CPU's fused f32 step and on the GPU, and the criteria they
//! are compared by: shared by `tests/gpu_fcc.rs` and `tests/gpu_fcc_windows.rs`.

#![allow(dead_code)]

use brittle::engine::fcc::{FccEngine, FccStepping};
use brittle::engine::gpu::fcc::GpuFccEngine;
use brittle::engine::gpu::Gpu;
use brittle::engine::{INTACT, PREBROKEN};
use brittle::sample_fcc::FccSample;

/// Bits of a run's fields, break steps and observation after each advance of `chunks`.
pub type Trace = Vec<Vec<u64>>;

/// The bits of a field's components, particle after particle.
pub fn bits(x: Vec<[f64; 3]>) -> Vec<u64> {
    x.iter().flatten().map(|v| v.to_bits()).collect()
}

/// The bits of an observation's numbers and counts.
pub fn obs_bits(o: &brittle::engine::Observation) -> Vec<u64> {
    let mut b = vec![
        o.step as u64,
        o.kinetic.to_bits(),
        o.potential.to_bits(),
        o.external_work.to_bits(),
        o.broken.total as u64,
        o.broken.gb as u64,
        o.stress.to_bits(),
    ];
    b.extend(o.broken.counters().map(u64::from));
    b.extend(o.sphere.iter().flatten().map(|x| x.to_bits()));
    b
}

/// The trace of `s` on the CPU's fused f32 step, advanced by `chunks`.
pub fn on_cpu(s: &FccSample, chunks: &[u32]) -> Trace {
    let mut e = FccEngine::<f32>::new(s);
    assert_eq!(e.step_kind(), "fused");
    let mut t = Vec::new();
    for &n in chunks {
        e.advance(n);
        let o = e.observe().unwrap();
        t.extend([bits(e.displacements()), bits(e.velocities())]);
        t.push(e.break_steps().iter().map(|&x| x as u64).collect());
        t.push(obs_bits(&o));
    }
    t
}

/// The trace of `s` on `g`, observed by the kernel, advanced by `chunks`.
pub fn on_gpu(g: &Gpu, s: &FccSample, chunks: &[u32]) -> Trace {
    let mut e = GpuFccEngine::new(g, s).unwrap();
    // Observed by the kernel, as on a card (a software adapter's default is the host).
    e.sum_on_device(true);
    let mut t = Vec::new();
    for &n in chunks {
        e.advance(n).unwrap();
        let o = e.observe().unwrap();
        t.extend([
            bits(e.displacements().unwrap()),
            bits(e.velocities().unwrap()),
        ]);
        t.push(e.break_steps().unwrap().iter().map(|&x| x as u64).collect());
        t.push(obs_bits(&o));
    }
    t
}

/// Asserts that two traces are the same to the bit, naming the first item that differs.
pub fn same(what: &str, a: &Trace, b: &Trace) {
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        let first = x.iter().zip(y).position(|(p, q)| p != q);
        assert!(
            first.is_none(),
            "{what}: item {i} differs first at {first:?}"
        );
    }
    assert_eq!(a.len(), b.len());
}

/// Whether `g` runs the kernels' arithmetic as the CPU does, to the bit (lavapipe does
/// not contract multiply-adds).
pub fn bitwise(g: &Gpu) -> bool {
    g.adapter_name().contains("llvmpipe")
}

/// The GPU trace `b` against the CPU's `a`: [`same`] where the adapter is [`bitwise`], else
/// [`close`].
pub fn agree(g: &Gpu, what: &str, a: &Trace, b: &Trace) {
    if bitwise(g) {
        same(what, a, b)
    } else {
        close(what, a, b)
    }
}

/// The broken bonds of a trace's break states (broken during the run).
pub fn broken_set(states: &[u64]) -> Vec<usize> {
    let (intact, pre) = (INTACT as u64, PREBROKEN as u64);
    (0..states.len())
        .filter(|&b| states[b] != intact && states[b] != pre)
        .collect()
}

/// The 2D parity tests' criteria for an adapter that may fuse multiply-adds, at each
/// advance of the traces (4 items each: displacements, velocities, break states,
/// observation): before the first break, fields within 1e-4 of their largest; after it,
/// the first break step within one step, the broken sets' IoU at least 0.95 and N_d
/// within 5%; energies and work within 1e-4 of their sum's scale before the first break,
/// 1e-2 after.
pub fn close(what: &str, a: &Trace, b: &Trace) {
    assert_eq!(a.len(), b.len());
    let f = |x: &[u64]| -> Vec<f64> { x.iter().map(|&v| f64::from_bits(v)).collect() };
    for (c, (x, y)) in a.chunks(4).zip(b.chunks(4)).enumerate() {
        let (ba, bb) = (broken_set(&x[2]), broken_set(&y[2]));
        if ba.is_empty() {
            for i in 0..2 {
                let (u, w) = (f(&x[i]), f(&y[i]));
                let scale = u.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                let d = u
                    .iter()
                    .zip(&w)
                    .fold(0.0_f64, |m, (p, q)| m.max((p - q).abs()));
                assert!(
                    d <= 1e-4 * scale,
                    "{what}, advance {c}, field {i}: {d:e} of {scale:e}"
                );
            }
        } else {
            assert!(
                !bb.is_empty(),
                "{what}, advance {c}: bonds break on the CPU only"
            );
            let first = |s: &[u64], set: &[usize]| set.iter().map(|&i| s[i]).min().unwrap();
            let (fa, fb) = (first(&x[2], &ba), first(&y[2], &bb));
            assert!(
                fa.abs_diff(fb) <= 1,
                "{what}, advance {c}: first break {fa} vs {fb}"
            );
            let inter = ba.iter().filter(|i| bb.binary_search(i).is_ok()).count();
            let iou = inter as f64 / (ba.len() + bb.len() - inter) as f64;
            assert!(iou >= 0.95, "{what}, advance {c}: broken-set IoU {iou}");
        }
        let (oa, ob) = (&x[3], &y[3]);
        assert_eq!(oa[0], ob[0], "{what}: the step");
        let e = |o: &[u64], k: usize| f64::from_bits(o[k]);
        let scale = (1..4).map(|k| e(oa, k).abs()).sum::<f64>();
        let tol = if ba.is_empty() { 1e-4 } else { 1e-2 };
        for (k, name) in [(1, "kinetic"), (2, "potential"), (3, "work")] {
            let d = (e(oa, k) - e(ob, k)).abs();
            assert!(
                d <= tol * scale,
                "{what}, advance {c}: {name} {d:e} of {scale:e}"
            );
        }
        let (na, nb) = (oa[4] as f64, ob[4] as f64);
        assert!(
            (na - nb).abs() <= 0.05 * na,
            "{what}, advance {c}: N_d {na} vs {nb}"
        );
    }
}
