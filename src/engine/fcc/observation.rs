//! An FCC observation's energies, summed in the one order every FCC engine uses: the
//! CPU's two steps and the GPU's `shaders/fcc_observe.wgsl`, which sums them on the device
//! so an observation reads back a few numbers per 64 particles rather than every array.
//!
//! Per particle, in precision `T`: `|v|^2` as `(vx^2 + vy^2) + vz^2`, and the energy of
//! the bonds it holds (its forward slots, in order; across the seam of wrapping rows a
//! bond's holder can be its second end). Per chunk of [`OBSERVE_CHUNK`] consecutive
//! particles, the two terms summed by the pairwise tree of a 64-wide reduction (strides
//! 32, 16, ..., 1, zeros past the last particle); the chunks' sums then added in f64, in
//! order. In f32 the chunks lose a few units of 1e-7 against a sum in f64, which the
//! GPU cannot do; the same code on every engine keeps their observations equal to the bit.

use rayon::prelude::*;

use super::sphere::Strike;
use crate::engine::Observation;
use crate::error::{Error, Result};
use crate::model::BrokenCounts;
use crate::real::Real;

/// Particles per chunk of an observation's sums (`OBSERVE_CHUNK` in WGSL).
pub const OBSERVE_CHUNK: usize = 64;

/// One particle's terms: `|v|^2` and the energy of the bonds it holds.
pub(crate) type Terms<T> = [T; 2];

/// `|v|^2` of velocity `v`, in the kernel's order.
#[inline(always)]
pub(crate) fn speed_squared<T: Real>(v: [T; 3]) -> T {
    (v[0] * v[0] + v[1] * v[1]) + v[2] * v[2]
}

/// The energy of the bonds one particle holds, `energies` in forward slot order (`None`
/// where it holds none), added one after another from 0.
#[inline(always)]
pub(crate) fn held_energy<T: Real>(energies: impl Iterator<Item = Option<T>>) -> T {
    energies.flatten().fold(T::ZERO, |acc, e| acc + e)
}

/// The terms of chunk `g` of `n` particles (`term(p)` of each), summed by the tree.
fn chunk_sum<T: Real>(g: usize, n: usize, term: &impl Fn(usize) -> Terms<T>) -> Terms<T> {
    let mut sums = [[T::ZERO; 2]; OBSERVE_CHUNK];
    for (li, s) in sums.iter_mut().enumerate() {
        let p = g * OBSERVE_CHUNK + li;
        if p < n {
            *s = term(p);
        }
    }
    let mut stride = OBSERVE_CHUNK / 2;
    while stride > 0 {
        for li in 0..stride {
            let b = sums[li + stride];
            sums[li] = [sums[li][0] + b[0], sums[li][1] + b[1]];
        }
        stride /= 2;
    }
    sums[0]
}

/// The sums of `|v|^2` and of the bonds' energy over `n` particles whose terms are
/// `term(p)`, chunk by chunk on the current thread pool (whose threads flush subnormal
/// numbers, as the kernels do).
pub(crate) fn energy_sums<T: Real>(n: usize, term: impl Fn(usize) -> Terms<T> + Sync) -> [f64; 2] {
    let partials: Vec<Terms<T>> = (0..n.div_ceil(OBSERVE_CHUNK))
        .into_par_iter()
        .map(|g| chunk_sum(g, n, &term))
        .collect();
    add_partials(partials.iter().map(|t| t.map(|x| x.to_f64())))
}

/// Chunks' sums added in f64, in order.
pub(crate) fn add_partials(partials: impl Iterator<Item = [f64; 2]>) -> [f64; 2] {
    partials.fold([0.0, 0.0], |a, t| [a[0] + t[0], a[1] + t[1]])
}

/// What an FCC engine reports at `step` from its counts and sums, with the sphere's
/// energies added to the block's; an error where the state went non-finite or the sphere
/// went through the block.
pub(crate) struct Observed<'a> {
    pub(super) step: u32,
    pub(super) broken: BrokenCounts,
    /// `sum |v|^2` and the bonds' energy ([`energy_sums`]).
    pub(super) sums: [f64; 2],
    pub(super) mass: f64,
    pub(super) external_work: f64,
    pub(super) stress: f64,
    pub(super) strike: Option<&'a Strike>,
}

impl Observed<'_> {
    /// The observation.
    pub(crate) fn finish(self) -> Result<Observation> {
        // A sphere through the block is the cause of what follows (in f32 its speeds'
        // squares can pass the largest f32), so it is named first.
        if let Some(n) = self.strike.and_then(|s| s.through) {
            return Err(crate::engine::contact::through_error(n));
        }
        let kinetic = 0.5 * self.mass * self.sums[0];
        let potential = self.sums[1];
        if !(kinetic.is_finite() && potential.is_finite()) {
            return Err(Error::Other(format!(
                "the state is not finite at step {} (kinetic {kinetic:e} J, potential {potential:e} J): lower run.dt or the load",
                self.step
            )));
        }
        // The sphere's kinetic and contact energy count with the block's.
        let (sphere_k, contact) = self.strike.map_or((0.0, 0.0), Strike::energies);
        Ok(Observation {
            step: self.step,
            broken: self.broken,
            kinetic: kinetic + sphere_k,
            potential: potential + contact,
            external_work: self.external_work,
            stress: self.stress,
            projectile: None,
            sphere: self.strike.map(|s| s.flight.observed()),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The chunked sums are the f64 sums within f32 rounding, count every particle once
    /// (a last chunk part full), and depend on the order only through rounding.
    #[test]
    fn chunked_sums_are_the_plain_sums_within_rounding() {
        let n = 1000;
        let term = |p: usize| -> Terms<f32> {
            let x = (p as f32 * 0.37).sin();
            [x * x, 1.0 + (p % 7) as f32]
        };
        let [k, e] = energy_sums(n, term);
        let exact: [f64; 2] = (0..n).fold([0.0, 0.0], |a, p| {
            let t = term(p);
            [a[0] + t[0] as f64, a[1] + t[1] as f64]
        });
        assert!(
            (k - exact[0]).abs() <= 1e-6 * exact[0],
            "{k} vs {}",
            exact[0]
        );
        // Small integers add exactly in f32: the tree loses nothing.
        assert_eq!(e, exact[1]);
        assert_eq!(energy_sums(0, term), [0.0, 0.0]);
        // One particle fewer: its terms are gone, no more.
        let [_, e1] = energy_sums(n - 1, term);
        assert_eq!(e - e1, term(n - 1)[1] as f64);
    }

    /// Within a chunk the tree adds in its own order: a chunk's sum differs from the one
    /// after another sum where rounding shows.
    #[test]
    fn the_tree_is_the_kernels_order() {
        let term = |p: usize| -> Terms<f32> { [if p == 0 { 1.0 } else { 1e-8 }, 0.0] };
        let tree = chunk_sum(0, OBSERVE_CHUNK, &term)[0];
        let serial = (0..OBSERVE_CHUNK).fold(0.0f32, |a, p| a + term(p)[0]);
        // One after another every 1e-8 is lost against 1; pairwise they add up first.
        assert_eq!(serial, 1.0);
        assert!(tree > 1.0, "{tree}");
        assert_eq!(
            held_energy([Some(1.0f32), None, Some(2.0)].into_iter()),
            3.0
        );
        assert_eq!(speed_squared([1.0f32, 2.0, 3.0]), 14.0);
    }
}
