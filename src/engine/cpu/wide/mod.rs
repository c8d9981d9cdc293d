//! Row `j`'s bonds in vector registers (AVX-512's or AVX2's), for a row whose three runs
//! span it (no holes, no wrap bonds, row `j + 1` in the same block): the operations of
//! [`super::rows::row_bonds`] on the same values in the same order, so its results bit
//! for bit, in one pass over the row. Where `row_bonds` writes each run's forces to
//! scratch rows and adds them to both ends in four more passes, with scalar loops for the
//! lanes left over, this keeps a chunk's three bond forces in registers, adds them to row
//! `j` and row `j + 1` at once (the horizontal bond's reaction and the row above's shifted
//! bonds by a lane shift of the neighbouring chunk's forces), and handles the row's ends
//! with masked lanes. AVX2 has 16 registers to AVX-512's 32, so its pairs of chunks spill
//! some, yet ran 1.1-1.2x faster than its chunks one at a time (bench/RESULTS.md).
//!
//! Per particle the order of additions is `row_bonds`'s: row `j` gets `+F(0)` (its own
//! horizontal bond), `-F(0)` of the bond from its left neighbour, then `+F(+60)` and
//! `+F(-60)`; row `j + 1` gets `-F(+60)` then `-F(-60)` of the bonds from below.

mod bonds;
mod kicks;
mod lanes;
mod sums;
mod ymm;
mod zmm;

use self::bonds::{chunk_bonds, pair_bonds};
pub(in crate::engine::cpu) use self::kicks::{kick, kick_drift_clear};
use self::lanes::{add_in, lanes_in, ld, st, sub_in, Lanes, Ymm, Zmm};
#[cfg(test)]
pub(in crate::engine::cpu) use self::sums::{ordered_sum, ordered_sum_ymm};
#[cfg(test)]
pub(in crate::engine::cpu) use self::sums::{squares_sum, squares_sum_ymm};
use super::rows::{record_run_breaks, Block, Consts, Shared};
use super::simd::Width;
use crate::model::BrokenCounts;
use crate::real::Real;

/// `$body` with `L` the register of `$w` (`Zmm` or `Ymm`) for the precision `$t`, and
/// `$t`-typed arguments seen as that precision.
macro_rules! for_precision {
    ($t:ty, $w:ident, |$l:ident| $body:expr) => {{
        if ::std::any::TypeId::of::<$t>() == ::std::any::TypeId::of::<f32>() {
            type $l = $w<f32>;
            $body
        } else if ::std::any::TypeId::of::<$t>() == ::std::any::TypeId::of::<f64>() {
            type $l = $w<f64>;
            $body
        } else {
            unreachable!("Real is f32 or f64")
        }
    }};
}
pub(super) use for_precision;

/// [`super::rows::row_bonds`] of row `j` (a [`super::row_runs::full_rows`] row whose next
/// row is in the block) in the vector registers of `w`.
///
/// # Safety
/// The CPU must have `w`'s instructions, and `T` must be `f32` or `f64`.
#[inline(always)]
pub(super) unsafe fn row_bonds<T: Real>(
    w: Width,
    sh: &Shared<T>,
    blk: &mut Block<T>,
    j: usize,
    scratch: &mut [Vec<T>; 3],
    broken: &mut BrokenCounts,
    energies: &mut Vec<f64>,
) {
    match w {
        Width::Zmm => row_bonds_zmm(sh, blk, j, scratch, broken, energies),
        Width::Ymm => row_bonds_ymm(sh, blk, j, scratch, broken, energies),
    }
}

/// `runs::squares_sum(a, b)` (a row's `|v|^2` or `|u|^2`) in the vector registers of `w`.
///
/// # Safety
/// As [`row_bonds`].
#[inline(always)]
pub(super) unsafe fn squares_sum_in<T: Real>(w: Width, a: &[T], b: &[T]) -> f64 {
    match w {
        Width::Zmm => sums::squares_sum(a, b),
        Width::Ymm => sums::squares_sum_ymm(a, b),
    }
}

/// `row::<L, ..>` for this row's energy and constants, `L` of precision `T`.
macro_rules! row_of {
    ($w:ident, $row:ident, $sh:ident, $blk:ident, $j:ident, $scratch:ident, $broken:ident,
     $energies:ident) => {
        for_precision!(T, $w, |L| {
            // SAFETY: `L::T` is `T`, so the casts change nothing.
            let sh = &*($sh as *const Shared<T> as *const Shared<<L as Lanes>::T>);
            let blk = &mut *($blk as *mut Block<T> as *mut Block<<L as Lanes>::T>);
            let scratch = &mut *($scratch as *mut [Vec<T>; 3] as *mut [Vec<<L as Lanes>::T>; 3]);
            let per_bond = matches!(sh.bonds.consts, Consts::PerBond { .. });
            let (j, broken, energies) = ($j, $broken, $energies);
            match (sh.energy, per_bond) {
                (false, false) => $row::<L, false, false>(sh, blk, j, scratch, broken, energies),
                (false, true) => $row::<L, false, true>(sh, blk, j, scratch, broken, energies),
                (true, false) => $row::<L, true, false>(sh, blk, j, scratch, broken, energies),
                (true, true) => $row::<L, true, true>(sh, blk, j, scratch, broken, energies),
            }
        })
    };
}

/// [`row_bonds`] in AVX-512 registers.
#[inline]
#[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq,avx2,fma")]
unsafe fn row_bonds_zmm<T: Real>(
    sh: &Shared<T>,
    blk: &mut Block<T>,
    j: usize,
    scratch: &mut [Vec<T>; 3],
    broken: &mut BrokenCounts,
    energies: &mut Vec<f64>,
) {
    row_of!(Zmm, row_zmm, sh, blk, j, scratch, broken, energies)
}

/// [`row_bonds`] in AVX2 registers.
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn row_bonds_ymm<T: Real>(
    sh: &Shared<T>,
    blk: &mut Block<T>,
    j: usize,
    scratch: &mut [Vec<T>; 3],
    broken: &mut BrokenCounts,
    energies: &mut Vec<f64>,
) {
    row_of!(Ymm, row_ymm, sh, blk, j, scratch, broken, energies)
}

/// [`row`] compiled for AVX-512.
#[inline]
#[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq,avx2,fma")]
unsafe fn row_zmm<L: Lanes, const ENERGY: bool, const PER_BOND: bool>(
    sh: &Shared<L::T>,
    blk: &mut Block<L::T>,
    j: usize,
    scratch: &mut [Vec<L::T>; 3],
    broken: &mut BrokenCounts,
    energies: &mut Vec<f64>,
) {
    row::<L, ENERGY, PER_BOND>(sh, blk, j, scratch, broken, energies)
}

/// [`row`] compiled for AVX2.
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn row_ymm<L: Lanes, const ENERGY: bool, const PER_BOND: bool>(
    sh: &Shared<L::T>,
    blk: &mut Block<L::T>,
    j: usize,
    scratch: &mut [Vec<L::T>; 3],
    broken: &mut BrokenCounts,
    energies: &mut Vec<f64>,
) {
    row::<L, ENERGY, PER_BOND>(sh, blk, j, scratch, broken, energies)
}

/// Row `j`'s arrays at column 0 (wrapping pointers: a run that starts at column 1 has its
/// column-0 lane masked), as the chunks read and write them.
struct Streams<L: Lanes> {
    /// Row `j`'s displacements, and row `j + 1`'s at the far end of column 0's +60 bond.
    u: [*const L::T; 2],
    ua: [*const L::T; 2],
    /// Each run's limits.
    lim: [*const L::T; 3],
    /// With per-bond constants: each run's `k12`, `1/r0^2`, `eps0` and `A`.
    k: [[*const L::T; 4]; 3],
    /// Row `j`'s forces and row `j + 1`'s.
    f: [*mut L::T; 2],
    fa: [*mut L::T; 2],
    /// Each run's energies.
    se: [*mut L::T; 3],
}

/// The values every chunk of a row uses.
struct Fixed<L: Lanes> {
    uniform: [L::V; 4],
    /// Each run's reference vector.
    r: [[L::V; 2]; 3],
    zero: L::V,
    one: L::V,
    two: L::V,
    three: L::V,
}

/// A cache line on the kernel's stack ([`row`]): an over-aligned local that makes the
/// compiler align the kernel's frame to 64 bytes, so its 64-byte register spills (the
/// row's constants, which every chunk reloads) each lie on one cache line. Without it the
/// frame is only 16-byte aligned and most spills straddle two lines: 1.06x on the
/// reference case's 100-wide rows, 1.02x on 1600-wide ones (bench/RESULTS.md).
#[repr(align(64))]
struct LineAligned(#[allow(dead_code)] [u8; 64]);

/// A chunk's lanes: in the row, in each run, and with a left neighbour in the row.
struct Masks<L: Lanes> {
    row: L::M,
    run: [L::M; 3],
    left: L::M,
}

impl<L: Lanes> Masks<L> {
    /// The masks of the chunk at column `c0` of a row of `nx` whose runs' bonds start at
    /// the columns of `runs`. (A function, not a closure: a closure would not inherit the
    /// kernel's target features, and its call would leave every vector register to be
    /// saved: 1.06x with AVX2.)
    #[inline(always)]
    unsafe fn at(c0: usize, nx: usize, runs: &[std::ops::Range<usize>; 3]) -> Self {
        let n = L::N;
        let run = |o: usize| lanes_in(n, c0, runs[o].start, runs[o].end);
        Masks {
            row: L::mask(lanes_in(n, c0, 0, nx)),
            run: [L::mask(run(0)), L::mask(run(1)), L::mask(run(2))],
            left: L::mask(lanes_in(n, c0, 1, nx)),
        }
    }
}

impl<L: Lanes> Clone for Masks<L> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<L: Lanes> Copy for Masks<L> {}

/// The row kernel in registers `L`, inlined into its copy for `L`'s instructions.
#[inline(always)]
unsafe fn row<L: Lanes, const ENERGY: bool, const PER_BOND: bool>(
    sh: &Shared<L::T>,
    blk: &mut Block<L::T>,
    j: usize,
    scratch: &mut [Vec<L::T>; 3],
    broken: &mut BrokenCounts,
    energies: &mut Vec<f64>,
) {
    // Kept in memory (so the frame is aligned): see LineAligned.
    let line = LineAligned([0; 64]);
    std::hint::black_box(&line);
    let (l, n) = (sh.l, L::N);
    let (zero, one) = (<L::T as Real>::ZERO, <L::T as Real>::ONE);
    let nx = l.nx;
    let runs = &l.runs[sh.row_runs[j].clone()];
    let odd = j % 2 == 1;
    let row = j * nx - blk.base;
    let above = row + nx;
    // Every lane a mask lets through lies in rows j and j + 1 and in the row's bonds.
    assert!(above + nx <= blk.ux.len());
    let last = &runs[2];
    assert!((last.first_bond + last.len) as usize - blk.first_bond <= blk.limit.len());
    let i0 = [0, 1, 2].map(|o| runs[o].p0 as usize - j * nx);
    let bond = [0, 1, 2].map(|o| (runs[o].first_bond as usize).wrapping_sub(i0[o]));
    let per_bond = match &sh.bonds.consts {
        Consts::PerBond {
            k12,
            inv_r0sq,
            eps0,
            a,
        } => [k12.as_ptr(), inv_r0sq.as_ptr(), eps0.as_ptr(), a.as_ptr()],
        Consts::Uniform(_) => [std::ptr::null(); 4],
    };
    let limit = blk.limit.as_ptr().wrapping_sub(blk.first_bond);
    let ua = above + usize::from(odd);
    // Rows j and j + 1 of this step's forces (slices of nx: the lanes masks let through).
    let [fx, fy] = blk.f.now(j, nx);
    let f = [fx.as_mut_ptr(), fy.as_mut_ptr()];
    let [fx, fy] = blk.f.now(j + 1, nx);
    let fa = [fx.as_mut_ptr(), fy.as_mut_ptr()];
    let s = Streams {
        u: [blk.ux.as_ptr().add(row), blk.uy.as_ptr().add(row)],
        ua: [blk.ux.as_ptr().add(ua), blk.uy.as_ptr().add(ua)],
        lim: bond.map(|b| limit.wrapping_add(b)),
        // (Not built for uniform constants: this closure was once left out of line.)
        k: if PER_BOND {
            bond.map(|b| per_bond.map(|p| p.wrapping_add(b)))
        } else {
            [[std::ptr::null(); 4]; 3]
        },
        f,
        fa,
        se: [0, 1, 2].map(|o| scratch[o].as_mut_ptr().wrapping_sub(i0[o])),
    };
    let uniform = match &sh.bonds.consts {
        Consts::Uniform(k) => [
            L::splat(k[0]),
            L::splat(k[1]),
            L::splat(k[2]),
            L::splat(k[3]),
        ],
        Consts::PerBond { .. } => [L::splat(zero); 4],
    };
    let rv = |o: usize| {
        let v = l.reference_vector(runs[o].orientation);
        [L::T::from_f64(v[0]), L::T::from_f64(v[1])]
    };
    let r = [rv(0), rv(1), rv(2)];
    let k = Fixed {
        uniform,
        r: [
            [L::splat(r[0][0]), L::splat(r[0][1])],
            [L::splat(r[1][0]), L::splat(r[1][1])],
            [L::splat(r[2][0]), L::splat(r[2][1])],
        ],
        zero: L::splat(zero),
        one: L::splat(one),
        two: L::splat(one + one),
        three: L::splat(L::T::from_f64(3.0)),
    };
    let len = [0, 1, 2].map(|o| runs[o].len as usize);
    let runs_at = [0, 1, 2].map(|o| i0[o]..i0[o] + len[o]);
    let full = Masks::<L> {
        row: L::all(),
        run: [L::all(); 3],
        left: L::all(),
    };
    let mut prev = [[k.zero; 2]; 3];
    // The lanes of bonds that break now, in any chunk: one test after the row.
    let mut breaking = L::none();
    let mut c0 = 0;
    while c0 < nx {
        if c0 > 0 && c0 + 2 * n < nx {
            // Two inner chunks side by side.
            let f = pair_bonds::<L, ENERGY, PER_BOND, false>(&s, &k, c0, [full; 2], &mut breaking);
            let (f0, f1) = ([f[0], f[1], f[2]], [f[3], f[4], f[5]]);
            if odd {
                accumulate::<L, true, false>(&s, c0, full, f0, &mut prev);
                accumulate::<L, true, false>(&s, c0 + n, full, f1, &mut prev);
            } else {
                accumulate::<L, false, false>(&s, c0, full, f0, &mut prev);
                accumulate::<L, false, false>(&s, c0 + n, full, f1, &mut prev);
            }
            c0 += 2 * n;
            continue;
        }
        // One chunk: `$odd` row, `$masked` lanes.
        macro_rules! one {
            ($odd:literal, $masked:literal, $m:expr) => {
                chunk::<L, ENERGY, PER_BOND, $odd, $masked>(
                    &s,
                    &k,
                    c0,
                    $m,
                    &mut prev,
                    &mut breaking,
                )
            };
        }
        // Every lane of a chunk away from the row's ends is in every run.
        match (c0 > 0 && c0 + n < nx, odd) {
            (true, true) => one!(true, false, full),
            (true, false) => one!(false, false, full),
            (false, true) => one!(true, true, Masks::at(c0, nx, &runs_at)),
            (false, false) => one!(false, true, Masks::at(c0, nx, &runs_at)),
        }
        c0 += n;
    }
    if !odd {
        // Row j + 1's last chunk: the -60 bonds from its columns c + 1 are all in.
        let cp = c0 - n;
        let ms = [
            L::mask(lanes_in(n, cp, 0, nx)),
            L::mask(lanes_in(n, cp, 0, nx - 1)),
        ];
        for (a, fa) in s.fa.iter().enumerate() {
            let from_m60 = L::from_right(prev[2][a], k.zero);
            below::<L, true>(fa.add(cp), ms, [prev[1][a], from_m60]);
        }
    }
    for (o, r) in runs.iter().enumerate() {
        let (p0, q0, len) = (r.p0 as usize - blk.base, r.q0() - blk.base, r.len as usize);
        if L::bits(breaking) != 0 {
            // record_breaks finds which (if any) of the run's bonds broke.
            let u = [&blk.ux[p0..], &blk.uy[p0..], &blk.ux[q0..], &blk.uy[q0..]];
            let local = r.first_bond as usize - blk.first_bond;
            let local = local..local + len;
            let (limit, states) = (&mut blk.limit[local.clone()], &mut blk.break_step[local]);
            record_run_breaks(sh, r, u, limit, states, broken);
        }
        if ENERGY {
            energies.push(L::ordered_sum(&scratch[o][..len]));
        }
    }
}

/// The chunk of row `j` at column `c0`: its three bond forces, added to row `j` and to
/// row `j + 1` (on an even row, to row `j + 1`'s previous chunk, which needs this one's
/// first -60 bond). `prev` holds the previous chunk's forces; `M`: lanes outside `m`.
#[inline(always)]
unsafe fn chunk<
    L: Lanes,
    const ENERGY: bool,
    const PER_BOND: bool,
    const ODD: bool,
    const M: bool,
>(
    s: &Streams<L>,
    k: &Fixed<L>,
    c0: usize,
    m: Masks<L>,
    prev: &mut [[L::V; 2]; 3],
    breaking: &mut L::M,
) {
    let f = chunk_bonds::<L, ENERGY, PER_BOND, M>(s, k, c0, [m], breaking);
    accumulate::<L, ODD, M>(s, c0, m, f, prev);
}

/// Adds a chunk's bond forces `f` to row `j` and row `j + 1` ([`chunk`]).
#[inline(always)]
unsafe fn accumulate<L: Lanes, const ODD: bool, const M: bool>(
    s: &Streams<L>,
    c0: usize,
    m: Masks<L>,
    f: [[L::V; 2]; 3],
    prev: &mut [[L::V; 2]; 3],
) {
    for a in 0..2 {
        // Row j: its horizontal bond, its left neighbour's, then the two upward runs.
        let at = s.f[a].add(c0);
        let mut v = ld::<L, M>(at, m.row);
        v = add_in::<L, M>(m.run[0], v, f[0][a]);
        v = sub_in::<L, M>(m.left, v, L::from_left(prev[0][a], f[0][a]));
        v = add_in::<L, M>(m.run[1], v, f[1][a]);
        v = add_in::<L, M>(m.run[2], v, f[2][a]);
        st::<L, M>(at, m.row, v);
        if ODD {
            // Row j + 1, column c: the +60 bond from column c - 1, the -60 from c.
            let from_p60 = L::from_left(prev[1][a], f[1][a]);
            below::<L, M>(s.fa[a].add(c0), [m.left, m.row], [from_p60, f[2][a]]);
        } else if c0 > 0 {
            // Row j + 1, column c: the +60 bond from column c, the -60 from c + 1. The
            // previous chunk's columns lie inside the row, so no lane is masked.
            let from_m60 = L::from_right(prev[2][a], f[2][a]);
            let at = s.fa[a].add(c0 - L::N);
            below::<L, false>(at, [L::all(); 2], [prev[1][a], from_m60]);
        }
    }
    *prev = f;
}

/// Writes a chunk of row `j + 1`'s forces at `at`: zero less the bond forces `f` from
/// below, each in the lanes of its mask where `M`, in order. Row `j`'s bonds are the
/// first to add to row `j + 1`'s forces in a step, and the chunks write every lane of the
/// row (the masks' union), so the values there before are not read: a ring slot need not
/// be cleared for them ([`super::row_kicks::drift_ahead`]).
#[inline(always)]
unsafe fn below<L: Lanes, const M: bool>(at: *mut L::T, m: [L::M; 2], f: [L::V; 2]) {
    let mut v = L::splat(<L::T as Real>::ZERO);
    v = sub_in::<L, M>(m[0], v, f[0]);
    v = sub_in::<L, M>(m[1], v, f[1]);
    st::<L, M>(at, L::or(m[0], m[1]), v);
}
