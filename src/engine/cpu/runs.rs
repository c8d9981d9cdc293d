//! The CPU step's inner loops over a run of particles or of bonds, written for the
//! compiler to vectorise: kicks, drift, force sums, and one run of bonds' forces.

use super::breaks::breaks_now;
use super::rows::RunConsts;
use crate::model::bond_law::{bond_energy, force_coefficient, strain_measure};
use crate::real::Real;

/// `v += h f; u += dt v` over a run.
#[inline(always)]
pub(super) fn kick_drift<T: Real>(v: &mut [T], u: &mut [T], f: &[T], h: T, dt: T) {
    let n = v.len();
    let (u, f) = (&mut u[..n], &f[..n]);
    for i in 0..n {
        v[i] += h * f[i];
        u[i] += dt * v[i];
    }
}

/// `v += h f; v += h f; u += dt v` over a run: a step's second half kick, then the
/// next step's first half kick and drift, with the same force.
#[inline(always)]
pub(super) fn kicks_drift<T: Real>(v: &mut [T], u: &mut [T], f: &[T], h: T, dt: T) {
    let n = v.len();
    let (u, f) = (&mut u[..n], &f[..n]);
    for i in 0..n {
        let half = v[i] + h * f[i];
        v[i] = half + h * f[i];
        u[i] += dt * v[i];
    }
}

/// `v += h f` over a run.
#[inline(always)]
pub(super) fn kick<T: Real>(v: &mut [T], f: &[T], h: T) {
    for (v, f) in v.iter_mut().zip(f) {
        *v += h * *f;
    }
}

/// Running sums of [`ordered_sum`] and [`squares_sum`]: element `i` of a run goes to
/// lane `i % LANES`. Sixteen f64 lanes are two AVX-512 registers, so the dependent adds
/// of one long chain no longer set the pace of an observation.
const LANES: usize = 16;

/// `sum(term(i))` over `0..n` in f64, in a fixed order: term `i` into lane `i % LANES`,
/// then the lanes added pairwise (strides 8, 4, 2, 1).
#[inline(always)]
fn lanes_sum(n: usize, term: impl Fn(usize) -> f64) -> f64 {
    let mut acc = [0.0f64; LANES];
    let full = n - n % LANES;
    for i in (0..full).step_by(LANES) {
        for (l, a) in acc.iter_mut().enumerate() {
            *a += term(i + l);
        }
    }
    for i in full..n {
        acc[i - full] += term(i);
    }
    let mut w = LANES;
    while w > 1 {
        w /= 2;
        for l in 0..w {
            acc[l] += acc[l + w];
        }
    }
    acc[0]
}

/// The sum of a run's values in f64, in [`lanes_sum`]'s order: the energies' ordered
/// partial sums, the same on any number of threads.
#[inline(always)]
pub(super) fn ordered_sum<T: Real>(x: &[T]) -> f64 {
    lanes_sum(x.len(), |i| x[i].to_f64())
}

/// `sum(a^2 + b^2)` over a run in f64, in [`lanes_sum`]'s order: a row's `|v|^2` or
/// `|u|^2`.
#[inline(always)]
pub(super) fn squares_sum<T: Real>(a: &[T], b: &[T]) -> f64 {
    let b = &b[..a.len()];
    lanes_sum(a.len(), |i| {
        let (x, y) = (a[i].to_f64(), b[i].to_f64());
        x * x + y * y
    })
}

/// `[|v|^2, |u|^2]` of rows, added in the order given.
pub(super) fn add_rows<'a>(rows: impl IntoIterator<Item = &'a [f64; 2]>) -> [f64; 2] {
    rows.into_iter()
        .fold([0.0; 2], |a, s| [a[0] + s[0], a[1] + s[1]])
}

/// `acc += x` over a run.
#[inline(always)]
pub(super) fn add_to<T: Real>(acc: &mut [T], x: &[T]) {
    for (a, x) in acc.iter_mut().zip(x) {
        *a += *x;
    }
}

/// `acc -= x` over a run.
#[inline(always)]
pub(super) fn sub_from<T: Real>(acc: &mut [T], x: &[T]) {
    for (a, x) in acc.iter_mut().zip(x) {
        *a -= *x;
    }
}

/// Force of one run of bonds at the new positions: `out = c d` is the force on each bond's
/// first particle, zero where the bond does not act (`eps > limit`: broken and stretched,
/// or breaking now). Returns how many break now; [`super::breaks::record_run_breaks`] records them. With
/// `ENERGY`, also each bond's potential energy where it acts (`out_e`).
#[inline(always)]
pub(super) fn bond_run<T: Real, const ENERGY: bool>(
    r: [T; 2],
    u: [&[T]; 4],
    k: &impl RunConsts<T>,
    limit: &[T],
    out_x: &mut [T],
    out_y: &mut [T],
    out_e: &mut [T],
) -> u32 {
    let n = out_x.len();
    let mut newly = 0u32;
    let (uxp, uyp, uxq, uyq) = (&u[0][..n], &u[1][..n], &u[2][..n], &u[3][..n]);
    let (limit, out_y, out_e) = (&limit[..n], &mut out_y[..n], &mut out_e[..n]);
    for t in 0..n {
        let [k12, inv_r0sq, eps0, a] = k.at(t);
        let dx = uxq[t] - uxp[t];
        let dy = uyq[t] - uyp[t];
        let eps = strain_measure(r[0], r[1], dx, dy, eps0, inv_r0sq);
        newly += breaks_now(eps, limit[t]) as u32;
        let c = force_coefficient(eps, k12);
        let c = if eps <= limit[t] { c } else { T::ZERO };
        out_x[t] = c * (r[0] + dx);
        out_y[t] = c * (r[1] + dy);
        if ENERGY {
            let phi = bond_energy(eps, a);
            out_e[t] = if eps <= limit[t] { phi } else { T::ZERO };
        }
    }
    newly
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::cpu::SimdWidth;

    /// Values of mixed sign and size, reproducible (a linear congruential sequence).
    fn values(n: usize) -> Vec<f32> {
        let mut x = 12345u32;
        (0..n)
            .map(|_| {
                x = x.wrapping_mul(1664525).wrapping_add(1013904223);
                (x >> 8) as f32 / (1u32 << 24) as f32 * 2.0 - 0.9
            })
            .collect()
    }

    #[test]
    fn the_ordered_sum_is_the_sum_for_every_length_and_remainder() {
        for n in [0, 1, 7, 15, 16, 17, 31, 33, 100, 2001] {
            let x = values(n);
            let naive: f64 = x.iter().map(|&v| v as f64).sum();
            let scale: f64 = x.iter().map(|&v| (v as f64).abs()).sum::<f64>().max(1e-300);
            let s = ordered_sum(&x);
            assert!(
                (s - naive).abs() <= 1e-14 * scale,
                "n = {n}: {s} vs {naive}"
            );
            let y = values(n + 3)[3..].to_vec();
            let sq: f64 = x
                .iter()
                .zip(&y)
                .map(|(&a, &b)| (a as f64).powi(2) + (b as f64).powi(2))
                .sum();
            let s = squares_sum(&x, &y);
            assert!(
                (s - sq).abs() <= 1e-14 * sq.max(1e-300),
                "n = {n}: {s} vs {sq}"
            );
        }
        // Integers add exactly in any order: every element is counted once.
        let ints: Vec<f64> = (1..=1000).map(f64::from).collect();
        assert_eq!(ordered_sum(&ints), 500_500.0);
    }

    #[test]
    fn the_ordered_sum_adds_in_lanes_not_in_one_chain() {
        // 1 + 16 tiny values: one chain would lose every tiny term against 1.0
        // (each is below half an ulp of 1); in lanes they add up among themselves
        // before meeting the 1.0 of lane 0.
        let tiny = f64::EPSILON / 4.0;
        let mut x = vec![tiny; 32];
        x[0] = 1.0;
        let chain = x.iter().fold(0.0, |a, b| a + b);
        assert_eq!(chain, 1.0);
        assert!(ordered_sum(&x) > 1.0, "{}", ordered_sum(&x));
    }

    /// [`lanes_sum`]'s order written out plainly, one term at a time.
    fn plain(terms: &[f64]) -> f64 {
        let mut acc = [0.0f64; LANES];
        for (i, t) in terms.iter().enumerate() {
            acc[i % LANES] += t;
        }
        for w in [8, 4, 2, 1] {
            for l in 0..w {
                acc[l] += acc[l + w];
            }
        }
        acc[0]
    }

    /// The run sums, and those in the vector registers `simd` allows (AVX-512's, AVX2's),
    /// against [`plain`].
    fn check<T: Real>(x: &[T], y: &[T], simd: SimdWidth) {
        let _ = simd; // (read on x86_64 only)
        for n in 0..x.len() {
            let (a, b) = (&x[..n], &y[..n]);
            let t: Vec<f64> = a.iter().map(|v| v.to_f64()).collect();
            let want = plain(&t).to_bits();
            assert_eq!(ordered_sum(a).to_bits(), want, "sum of {n}");
            let sq = |(p, q): (&T, &T)| p.to_f64() * p.to_f64() + q.to_f64() * q.to_f64();
            let t: Vec<f64> = a.iter().zip(b).map(sq).collect();
            let want_sq = plain(&t).to_bits();
            assert_eq!(squares_sum(a, b).to_bits(), want_sq, "squares of {n}");
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `simd` says the CPU has the instructions of each.
            unsafe {
                use super::super::wide;
                if simd == SimdWidth::Avx512 {
                    assert_eq!(wide::ordered_sum(a).to_bits(), want, "AVX-512 sum of {n}");
                    let s = wide::squares_sum(a, b).to_bits();
                    assert_eq!(s, want_sq, "AVX-512 squares of {n}");
                }
                if simd != SimdWidth::Baseline {
                    assert_eq!(wide::ordered_sum_ymm(a).to_bits(), want, "AVX2 sum of {n}");
                    let s = wide::squares_sum_ymm(a, b).to_bits();
                    assert_eq!(s, want_sq, "AVX2 squares of {n}");
                }
            }
        }
    }

    #[test]
    fn the_run_sums_add_in_their_lanes_order_to_the_bit() {
        // Values of many magnitudes and both signs, so any change of order shows.
        let v = |i: usize, s: f64| (i as f64 * s).sin() * 10f64.powi((i % 13) as i32 - 6);
        let x: Vec<f64> = (0..70).map(|i| v(i, 1.7)).collect();
        let y: Vec<f64> = (0..70).map(|i| v(i, 0.3)).collect();
        let simd = super::super::simd_width();
        if simd != SimdWidth::Avx512 {
            println!("SKIPPED in part: the CPU has no AVX-512, so those sums are not checked");
        }
        if simd == SimdWidth::Baseline {
            println!("SKIPPED in part: the CPU has no AVX2, so those sums are not checked");
        }
        check(&x, &y, simd);
        let f = |a: &[f64]| a.iter().map(|&z| z as f32).collect::<Vec<f32>>();
        check(&f(&x), &f(&y), simd);
    }
}
