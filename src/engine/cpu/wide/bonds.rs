//! The bond forces of one chunk of a row, or of two side by side: the three runs of each
//! chunk as independent chains, every step taken for each chain in turn.

use super::lanes::{ld, st, Lanes};
use super::{Fixed, Masks, Streams};

/// `[expr(i) for i in indices]`, written out (closures would not inherit the kernel's
/// target features, so their vector operations would not be inlined).
macro_rules! each {
    ([$($i:literal),*], |$o:ident| $e:expr) => {
        [$({
            let $o = $i;
            $e
        }),*]
    };
}

/// Defines `$name`: the bond forces on the first particles of the three runs in the
/// `$h` chunks from column `c0` (`$i`: the chains, `3 h + run` for chunk `h`), zero where
/// a bond does not act: [`crate::engine::cpu`]'s `bond_run`, operation for operation.
/// Each step is taken for every chain in turn, so the core always has independent work
/// (one run after the other left it waiting on one chain; twelve chains, on four chunks,
/// spill registers). With `M`, lanes outside the masks are not read and their forces
/// not used. Bonds that break now go into the lanes of `breaking`; with `ENERGY`, each
/// bond's energy to its run's energies.
macro_rules! bond_forces {
    ($(#[$doc:meta])* $name:ident, $h:literal, [$($i:literal),*]) => {
        $(#[$doc])*
        #[inline(always)]
        pub(super) unsafe fn $name<
            L: Lanes,
            const ENERGY: bool,
            const PER_BOND: bool,
            const M: bool,
        >(
            s: &Streams<L>,
            k: &Fixed<L>,
            c0: usize,
            masks: [Masks<L>; $h],
            breaking: &mut L::M,
        ) -> [[L::V; 2]; 3 * $h] {
            let n = L::N;
            let cc = each!([$($i),*], |i| c0 + (i / 3) * n);
            let m = each!([$($i),*], |i| if M { masks[i / 3].run[i % 3] } else { L::all() });
            let up = each!([$($i),*], |i| {
                let row = masks[i / 3].row;
                let at = c0 + (i / 3) * n;
                [ld::<L, M>(s.u[0].wrapping_add(at), row), ld::<L, M>(s.u[1].wrapping_add(at), row)]
            });
            // The far ends: the next column, and row j + 1 at and left of the +60 bond's.
            let q = each!([$($i),*], |i| match i % 3 {
                0 => [s.u[0].wrapping_add(cc[i] + 1), s.u[1].wrapping_add(cc[i] + 1)],
                1 => [s.ua[0].wrapping_add(cc[i]), s.ua[1].wrapping_add(cc[i])],
                _ => [
                    s.ua[0].wrapping_add(cc[i]).wrapping_sub(1),
                    s.ua[1].wrapping_add(cc[i]).wrapping_sub(1),
                ],
            });
            let dx = each!([$($i),*], |o| L::vsub(ld::<L, M>(q[o][0], m[o]), up[o][0]));
            let dy = each!([$($i),*], |o| L::vsub(ld::<L, M>(q[o][1], m[o]), up[o][1]));
            let lim = each!([$($i),*], |o| ld::<L, M>(s.lim[o % 3].wrapping_add(cc[o]), m[o]));
            let kk = each!([$($i),*], |o| if PER_BOND {
                let kp = s.k[o % 3];
                [
                    ld::<L, M>(kp[0].wrapping_add(cc[o]), m[o]),
                    ld::<L, M>(kp[1].wrapping_add(cc[o]), m[o]),
                    ld::<L, M>(kp[2].wrapping_add(cc[o]), m[o]),
                    ld::<L, M>(kp[3].wrapping_add(cc[o]), m[o]),
                ]
            } else {
                k.uniform
            });
            let r = each!([$($i),*], |o| k.r[o % 3]);
            // strain_measure, force_coefficient and bond_energy.
            let t = each!([$($i),*], |o| L::vadd(L::vmul(r[o][0], dx[o]), L::vmul(r[o][1], dy[o])));
            let t = each!([$($i),*], |o| L::vadd(L::vmul(k.two, t[o]), L::vmul(dx[o], dx[o])));
            let t = each!([$($i),*], |o| L::vadd(t[o], L::vmul(dy[o], dy[o])));
            let eps = each!([$($i),*], |o| L::vadd(kk[o][2], L::vmul(t[o], kk[o][1])));
            let acts = each!([$($i),*], |o| L::and(L::vle(eps[o], lim[o]), m[o]));
            // Intact bonds that do not act: the bonds that break now, and where `eps` is
            // NaN (record_run_breaks, which decides, finds no break there).
            for o in [$($i),*] {
                let now = L::andnot(acts[o], L::and(L::vlt(k.zero, lim[o]), m[o]));
                *breaking = L::or(*breaking, now);
            }
            let g = each!([$($i),*], |o| L::vadd(k.three, eps[o]));
            let g = each!([$($i),*], |o| L::vadd(k.three, L::vmul(eps[o], g[o])));
            let g = each!([$($i),*], |o| L::vmul(eps[o], g[o]));
            let qg = each!([$($i),*], |o| L::vadd(k.one, g[o]));
            let den = each!([$($i),*], |o| L::vmul(qg[o], qg[o]));
            let den = each!([$($i),*], |o| L::vmul(den[o], L::vadd(k.one, eps[o])));
            let c = each!([$($i),*], |o| L::div_or_zero(acts[o], L::vmul(kk[o][0], g[o]), den[o]));
            if ENERGY {
                for o in [$($i),*] {
                    let x = L::div_or_zero(acts[o], g[o], qg[o]);
                    let phi = L::or_zero(acts[o], L::vmul(L::vmul(kk[o][3], x), x));
                    st::<L, M>(s.se[o % 3].wrapping_add(cc[o]), m[o], phi);
                }
            }
            each!([$($i),*], |o| [
                L::vmul(c[o], L::vadd(r[o][0], dx[o])),
                L::vmul(c[o], L::vadd(r[o][1], dy[o])),
            ])
        }
    };
}

bond_forces!(
    /// One chunk's three runs (a row's end, masked, or an inner chunk left over).
    chunk_bonds,
    1,
    [0, 1, 2]
);
bond_forces!(
    /// Two inner chunks' six runs side by side.
    pair_bonds,
    2,
    [0, 1, 2, 3, 4, 5]
);
