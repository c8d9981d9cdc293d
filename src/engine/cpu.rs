//! The CPU engine: the step of [`crate::engine`] over structure-of-arrays state, in f32 or
//! f64. Bonds are streamed run by run ([`crate::lattice::BondRun`]): a run's bond forces
//! go to a scratch buffer in one vectorisable loop, then are added to both end particles
//! in two more, so no loop has a store that aliases a load.

use crate::engine::{initial_break_steps, Engine, EngineInfo, Observation, State, INTACT};
use crate::error::{Error, Result};
use crate::model::bond_law::{bond_energy, force_coefficient, strain_measure, BondConstants};
use crate::model::breaks::acts;
use crate::model::{BrokenCounts, ClassKind};
use crate::real::Real;
use crate::sample::Sample;

/// Bond constants laid out per bond, so the streaming loops need no table lookups.
struct BondArrays<T> {
    k12: Vec<T>,
    inv_r0sq: Vec<T>,
    eps0: Vec<T>,
    eps_c: Vec<T>,
    a: Vec<T>,
}

/// CPU engine state for one sample.
pub struct CpuEngine<'s, T: Real> {
    sample: &'s Sample,
    step: u32,
    ux: Vec<T>,
    uy: Vec<T>,
    vx: Vec<T>,
    vy: Vec<T>,
    fx: Vec<T>,
    fy: Vec<T>,
    bonds: BondArrays<T>,
    break_step: Vec<u32>,
    scratch_x: Vec<T>,
    scratch_y: Vec<T>,
    half_dt_over_m: T,
    dt: T,
    external_work: f64,
    /// Bonds broken during the run so far, kept up to date as they break.
    broken: BrokenCounts,
    /// Kind of each class, for `broken`.
    class_kinds: Vec<ClassKind>,
    /// Last observed step with a finite state.
    last_finite_step: u32,
}

impl<'s, T: Real> CpuEngine<'s, T> {
    /// An engine at step 0: at rest in the undeformed lattice.
    pub fn new(sample: &'s Sample) -> Self {
        let l = &sample.lattice;
        let n = l.n_particles();
        let micro = &sample.microstructure;
        let class_constants: Vec<BondConstants<T>> = micro
            .classes
            .iter()
            .map(|c| c.constants(l.spacing, sample.breaking))
            .collect();
        let per_bond = |f: fn(&BondConstants<T>) -> T| -> Vec<T> {
            micro
                .bond_class
                .iter()
                .map(|&c| f(&class_constants[c as usize]))
                .collect()
        };
        let bonds = BondArrays {
            k12: per_bond(|c| c.k12),
            inv_r0sq: per_bond(|c| c.inv_r0sq),
            eps0: per_bond(|c| c.eps0),
            eps_c: per_bond(|c| c.eps_c),
            a: per_bond(|c| c.a),
        };
        let max_run = l.runs.iter().map(|r| r.len as usize).max().unwrap_or(0);
        let zeros = vec![T::ZERO; n];
        CpuEngine {
            sample,
            step: 0,
            ux: zeros.clone(),
            uy: zeros.clone(),
            vx: zeros.clone(),
            vy: zeros.clone(),
            fx: zeros.clone(),
            fy: zeros,
            bonds,
            break_step: initial_break_steps(sample),
            scratch_x: vec![T::ZERO; max_run],
            scratch_y: vec![T::ZERO; max_run],
            half_dt_over_m: T::from_f64(0.5 * sample.dt / sample.material.mass),
            dt: T::from_f64(sample.dt),
            external_work: 0.0,
            broken: BrokenCounts::default(),
            class_kinds: micro.class_kinds(),
            last_finite_step: 0,
        }
    }

    /// Steps with whatever vector instructions the CPU has. The arithmetic is the same
    /// IEEE operations on every path (Rust never contracts `a * b + c` into an FMA), so
    /// results do not depend on the path taken.
    fn advance_dispatch(&mut self, n: u32) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports AVX2 and FMA, checked just above.
            unsafe { self.advance_avx2(n) };
            return;
        }
        self.advance_portable(n);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn advance_avx2(&mut self, n: u32) {
        for _ in 0..n {
            self.step_once();
        }
    }

    fn advance_portable(&mut self, n: u32) {
        for _ in 0..n {
            self.step_once();
        }
    }

    /// One full step (stages 1-5 of [`crate::engine`]).
    #[inline(always)]
    fn step_once(&mut self) {
        let next = self.step + 1;
        // 1-2. half kick with f(t_n), drift.
        kick_drift(
            &mut self.vx,
            &mut self.ux,
            &self.fx,
            self.half_dt_over_m,
            self.dt,
        );
        kick_drift(
            &mut self.vy,
            &mut self.uy,
            &self.fy,
            self.half_dt_over_m,
            self.dt,
        );
        // External work over the drift, trapezoidal in the force: exact for the linear pulse.
        let impact = &self.sample.impact;
        let f_mean = 0.5 * (impact.force_at(self.step) + impact.force_at(next));
        if f_mean != 0.0 {
            let dt = self.dt.to_f64();
            let sum_v: f64 = impact.particles().map(|p| self.vy[p].to_f64()).sum();
            self.external_work += f_mean * dt * sum_v;
        }
        // 3-4. break check and bond forces at the new positions, then the external force.
        self.bond_forces(next);
        let f_ext = T::from_f64(impact.force_at(next));
        for p in impact.particles() {
            self.fy[p] += f_ext;
        }
        // 5. half kick with f(t_{n+1}).
        kick(&mut self.vx, &self.fx, self.half_dt_over_m);
        kick(&mut self.vy, &self.fy, self.half_dt_over_m);
        self.step = next;
    }

    /// Stages 3 and 4: break check of every intact bond, then bond forces into `fx, fy`.
    /// Both are done in one pass per bond: a bond's break affects only its own force.
    #[inline(always)]
    fn bond_forces(&mut self, step: u32) {
        self.fx.fill(T::ZERO);
        self.fy.fill(T::ZERO);
        let l = &self.sample.lattice;
        for run in &l.runs {
            let (b0, p0, len) = (run.first_bond as usize, run.p0 as usize, run.len as usize);
            let q0 = p0 + run.dq as usize;
            let r = l.reference_vector(run.orientation);
            let bonds = b0..b0 + len;
            let sx = &mut self.scratch_x[..len];
            let sy = &mut self.scratch_y[..len];
            let newly = bond_run(
                [T::from_f64(r[0]), T::from_f64(r[1])],
                [
                    &self.ux[p0..p0 + len],
                    &self.uy[p0..p0 + len],
                    &self.ux[q0..q0 + len],
                    &self.uy[q0..q0 + len],
                ],
                [
                    &self.bonds.k12[bonds.clone()],
                    &self.bonds.inv_r0sq[bonds.clone()],
                    &self.bonds.eps0[bonds.clone()],
                    &self.bonds.eps_c[bonds.clone()],
                ],
                &mut self.break_step[bonds.clone()],
                sx,
                sy,
                step,
            );
            add_to(&mut self.fx[p0..p0 + len], sx);
            add_to(&mut self.fy[p0..p0 + len], sy);
            sub_from(&mut self.fx[q0..q0 + len], sx);
            sub_from(&mut self.fy[q0..q0 + len], sy);
            if newly > 0 {
                self.count_new_breaks(bonds, step);
            }
        }
    }

    /// Adds the bonds of `bonds` that broke at `step` to the running counts.
    #[cold]
    fn count_new_breaks(&mut self, bonds: std::ops::Range<usize>, step: u32) {
        let micro = &self.sample.microstructure;
        for b in bonds {
            if self.break_step[b] == step {
                let kind = self.class_kinds[micro.bond_class[b] as usize];
                let orientation = self.sample.lattice.bonds[b].orientation as usize;
                self.broken.add(kind, orientation);
            }
        }
    }

    /// Potential energy of all bonds at the current positions, streamed run by run.
    fn potential_energy(&mut self) -> f64 {
        let l = &self.sample.lattice;
        let mut e = 0.0;
        for run in &l.runs {
            let (b0, p0, len) = (run.first_bond as usize, run.p0 as usize, run.len as usize);
            let q0 = p0 + run.dq as usize;
            let r = l.reference_vector(run.orientation);
            let (rx, ry) = (T::from_f64(r[0]), T::from_f64(r[1]));
            let (uxp, uyp) = (&self.ux[p0..p0 + len], &self.uy[p0..p0 + len]);
            let (uxq, uyq) = (&self.ux[q0..q0 + len], &self.uy[q0..q0 + len]);
            let (eps0, inv_r0sq) = (
                &self.bonds.eps0[b0..b0 + len],
                &self.bonds.inv_r0sq[b0..b0 + len],
            );
            let (a, bs) = (&self.bonds.a[b0..b0 + len], &self.break_step[b0..b0 + len]);
            let out = &mut self.scratch_x[..len];
            for t in 0..len {
                let eps = strain_measure(
                    rx,
                    ry,
                    uxq[t] - uxp[t],
                    uyq[t] - uyp[t],
                    eps0[t],
                    inv_r0sq[t],
                );
                let phi = bond_energy(eps, a[t]);
                out[t] = if acts(bs[t] != INTACT, eps) {
                    phi
                } else {
                    T::ZERO
                };
            }
            e += out.iter().map(|x| x.to_f64()).sum::<f64>();
        }
        e
    }
}

#[inline(always)]
fn kick_drift<T: Real>(v: &mut [T], u: &mut [T], f: &[T], h: T, dt: T) {
    let n = v.len();
    let (u, f) = (&mut u[..n], &f[..n]);
    for i in 0..n {
        v[i] += h * f[i];
        u[i] += dt * v[i];
    }
}

#[inline(always)]
fn kick<T: Real>(v: &mut [T], f: &[T], h: T) {
    for (v, f) in v.iter_mut().zip(f) {
        *v += h * *f;
    }
}

#[inline(always)]
fn add_to<T: Real>(acc: &mut [T], x: &[T]) {
    for (a, x) in acc.iter_mut().zip(x) {
        *a += *x;
    }
}

#[inline(always)]
fn sub_from<T: Real>(acc: &mut [T], x: &[T]) {
    for (a, x) in acc.iter_mut().zip(x) {
        *a -= *x;
    }
}

/// Break check and force of one run of bonds: `out = c d` is the force on each bond's first
/// particle; bonds that break record `step`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn bond_run<T: Real>(
    r: [T; 2],
    u: [&[T]; 4],
    k: [&[T]; 4],
    break_step: &mut [u32],
    out_x: &mut [T],
    out_y: &mut [T],
    step: u32,
) -> u32 {
    let n = out_x.len();
    let mut newly = 0u32;
    let (uxp, uyp, uxq, uyq) = (&u[0][..n], &u[1][..n], &u[2][..n], &u[3][..n]);
    let (k12, inv_r0sq, eps0, eps_c) = (&k[0][..n], &k[1][..n], &k[2][..n], &k[3][..n]);
    let (break_step, out_y) = (&mut break_step[..n], &mut out_y[..n]);
    for t in 0..n {
        let dx = uxq[t] - uxp[t];
        let dy = uyq[t] - uyp[t];
        let eps = strain_measure(r[0], r[1], dx, dy, eps0[t], inv_r0sq[t]);
        let s = break_step[t];
        let breaks = s == INTACT && eps > eps_c[t];
        newly += breaks as u32;
        let s = if breaks { step } else { s };
        break_step[t] = s;
        let c = force_coefficient(eps, k12[t]);
        let c = if acts(s != INTACT, eps) { c } else { T::ZERO };
        out_x[t] = c * (r[0] + dx);
        out_y[t] = c * (r[1] + dy);
    }
    newly
}

impl<T: Real> Engine for CpuEngine<'_, T> {
    fn info(&self) -> EngineInfo {
        EngineInfo {
            engine: "cpu".into(),
            precision: T::NAME.into(),
            adapter: None,
        }
    }

    fn step(&self) -> u32 {
        self.step
    }

    fn advance(&mut self, n: u32) -> Result<()> {
        self.advance_dispatch(n);
        Ok(())
    }

    fn observe(&mut self) -> Result<Observation> {
        let m = self.sample.material.mass;
        let mut kinetic = 0.0;
        let mut u_sq = 0.0;
        for i in 0..self.vx.len() {
            let (vx, vy) = (self.vx[i].to_f64(), self.vy[i].to_f64());
            kinetic += 0.5 * m * (vx * vx + vy * vy);
            u_sq += self.ux[i].to_f64().powi(2) + self.uy[i].to_f64().powi(2);
        }
        if !kinetic.is_finite() || !u_sq.is_finite() {
            return Err(Error::NonFinite {
                step: self.step,
                last_finite: self.last_finite_step,
            });
        }
        self.last_finite_step = self.step;
        Ok(Observation {
            step: self.step,
            broken: self.broken,
            kinetic,
            potential: self.potential_energy(),
            external_work: self.external_work,
        })
    }

    fn break_steps(&mut self) -> Result<Vec<u32>> {
        Ok(self.break_step.clone())
    }

    fn state(&mut self) -> Result<State> {
        let w = |v: &[T]| v.iter().map(|x| x.to_f64()).collect();
        Ok(State {
            ux: w(&self.ux),
            uy: w(&self.uy),
            vx: w(&self.vx),
            vy: w(&self.vy),
        })
    }
}
