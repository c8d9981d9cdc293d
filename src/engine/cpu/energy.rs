//! The sums of an observation, when the step before it did not add them up: the
//! potential energy per run of bonds, summed in run order, on the engine's threads; and
//! `|v|^2`, `|u|^2` per row, in row order.

use rayon::prelude::*;

use super::rows::{per_bond, row_squares, Consts, RunConsts};
use super::runs::{add_rows, ordered_sum};
use super::CpuEngine;
#[cfg(target_arch = "x86_64")]
use super::{simd_width, SimdWidth};
use crate::lattice::BondRun;
use crate::model::bond_law::{bond_energy, strain_measure};
use crate::real::Real;

impl<T: Real> CpuEngine<'_, T> {
    /// Potential energy of all bonds at the current positions: per run, then summed in
    /// run order (so the threads' partial sums add up as one thread's do).
    pub(super) fn potential_energy(&self) -> f64 {
        let runs = &self.sample.lattice.runs;
        let sums: Vec<f64> = match &self.pool {
            Some(pool) => {
                let chunks: Vec<&[BondRun]> = self
                    .blocks
                    .iter()
                    .map(|b| {
                        let r = self.row_runs[b.start].start..self.row_runs[b.end - 1].end;
                        &runs[r]
                    })
                    .collect();
                let parts: Vec<Vec<f64>> =
                    pool.install(|| chunks.par_iter().map(|c| self.energies_simd(c)).collect());
                parts.concat()
            }
            None => self.energies_simd(runs),
        };
        sums.iter().fold(0.0, |e, s| e + s)
    }

    /// `[|v|^2, |u|^2]` of the state, row by row in row order: what the pass of a step
    /// before an observation adds up ([`row_squares`]).
    pub(super) fn squares(&self) -> [f64; 2] {
        let nx = self.sample.lattice.nx;
        let a = [&self.ux[..], &self.uy[..], &self.vx[..], &self.vy[..]];
        let rows: Vec<[f64; 2]> = (0..self.sample.lattice.ny)
            .map(|j| row_squares(None, nx, j, 0, a))
            .collect();
        add_rows(&rows)
    }

    /// The potential energy of each of `runs`, with the widest vector instructions the
    /// CPU has.
    fn energies_simd(&self, runs: &[BondRun]) -> Vec<f64> {
        #[cfg(target_arch = "x86_64")]
        match simd_width() {
            // SAFETY: simd_width checked that the CPU has these features.
            SimdWidth::Avx512 => return unsafe { self.energies_avx512(runs) },
            // SAFETY: as above.
            SimdWidth::Avx2 => return unsafe { self.energies_avx2(runs) },
            SimdWidth::Baseline => {}
        }
        self.energies(runs)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq,avx2,fma")]
    unsafe fn energies_avx512(&self, runs: &[BondRun]) -> Vec<f64> {
        self.energies(runs)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn energies_avx2(&self, runs: &[BondRun]) -> Vec<f64> {
        self.energies(runs)
    }

    #[inline(always)]
    fn energies(&self, runs: &[BondRun]) -> Vec<f64> {
        let [mut out, _, _] = Self::scratch_rows(self.sample);
        runs.iter().map(|r| self.run_energy(r, &mut out)).collect()
    }

    /// Potential energy of one run of bonds (those that act: `eps <= limit`).
    #[inline(always)]
    fn run_energy(&self, run: &BondRun, out: &mut [T]) -> f64 {
        let b = run.first_bond as usize..(run.first_bond + run.len) as usize;
        match &self.bonds.consts {
            Consts::Uniform(k) => self.run_energy_with(run, k, out),
            c @ Consts::PerBond { .. } => self.run_energy_with(run, &per_bond(c, b), out),
        }
    }

    #[inline(always)]
    fn run_energy_with(&self, run: &BondRun, k: &impl RunConsts<T>, out: &mut [T]) -> f64 {
        let l = &self.sample.lattice;
        let (b0, p0, len) = (run.first_bond as usize, run.p0 as usize, run.len as usize);
        let q0 = run.q0();
        let r = l.reference_vector(run.orientation);
        let (rx, ry) = (T::from_f64(r[0]), T::from_f64(r[1]));
        let (uxp, uyp) = (&self.ux[p0..p0 + len], &self.uy[p0..p0 + len]);
        let (uxq, uyq) = (&self.ux[q0..q0 + len], &self.uy[q0..q0 + len]);
        let limit = &self.limit[b0..b0 + len];
        let out = &mut out[..len];
        for t in 0..len {
            let [_, inv_r0sq, eps0, a] = k.at(t);
            let eps = strain_measure(rx, ry, uxq[t] - uxp[t], uyq[t] - uyp[t], eps0, inv_r0sq);
            let phi = bond_energy(eps, a);
            out[t] = if eps <= limit[t] { phi } else { T::ZERO };
        }
        ordered_sum(out)
    }
}
