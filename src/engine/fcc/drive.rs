//! What drives the FCC reference step besides the pulse (MODEL.md section 8 on the FCC
//! lattice), stage by stage: the grips of a tension test ([`FccTension`]), viscous
//! damping relative to its affine field (to rest without one), and the start of a
//! tension stage after the first (the centre-of-mass velocity removed, the affine field
//! added, the grips from where the block is).

use crate::model::fcc_tension::FccTension;
use crate::real::Real;
use crate::sample_fcc::FccSample;

/// Per-particle vectors as the drive and the sphere read them: the reference step's
/// `[[T; 3]]` or the fused step's padded component arrays.
pub(super) trait Field3<T> {
    /// Number of particles (sites of the block).
    fn n(&self) -> usize;
    /// Component `c` of particle `p`.
    fn get(&self, p: usize, c: usize) -> T;
    /// The vector of particle `p`.
    fn get3(&self, p: usize) -> [T; 3] {
        [self.get(p, 0), self.get(p, 1), self.get(p, 2)]
    }
}

/// A [`Field3`] that can be written.
pub(super) trait Field3Mut<T>: Field3<T> {
    /// Sets component `c` of particle `p`.
    fn set(&mut self, p: usize, c: usize, x: T);
}

impl<T: Copy> Field3<T> for [[T; 3]] {
    fn n(&self) -> usize {
        self.len()
    }
    fn get(&self, p: usize, c: usize) -> T {
        self[p][c]
    }
}

impl<T: Copy> Field3Mut<T> for [[T; 3]] {
    fn set(&mut self, p: usize, c: usize, x: T) {
        self[p][c] = x;
    }
}

/// `damping dt`, the tension axis and each particle's affine velocity along it (none
/// without a tension test), and the stage's index: [`Drive::damping`].
pub(super) type StageDamping<'a, T> = (T, Option<(usize, &'a [T])>, usize);

/// The sum of every component squared, in particle order (`2 K / m` of velocities `v`).
pub(super) fn sum_squares<T: Real, F: Field3<T> + ?Sized>(v: &F) -> f64 {
    (0..v.n())
        .map(|p| {
            (0..3)
                .map(|c| v.get(p, c).to_f64() * v.get(p, c).to_f64())
                .sum::<f64>()
        })
        .sum::<f64>()
}

/// Damping of one velocity component `v` towards `a` with `c = damping dt`: the one
/// formula of both steps.
#[inline(always)]
pub(super) fn damped<T: Real>(v: T, c: T, a: T) -> T {
    v - c * (v - a)
}

/// One stage's drive.
struct StageDrive<T> {
    first: u32,
    last: u32,
    tension: Option<FccTension>,
    /// `damping dt`, and each particle's affine velocity along the axis (none without
    /// tension).
    c: T,
    affine: Vec<T>,
    /// The grip particles, their grip (0 low, 1 high) and their velocity along the axis
    /// (f64): in particle order.
    grips: Vec<(usize, usize, f64)>,
}

/// The grips and damping of a run's stages, and the grips' pull and power at the last
/// step.
pub(super) struct Drive<T> {
    stages: Vec<StageDrive<T>>,
    current: usize,
    /// The grips' displacement along the axis where the current tension stage started
    /// (none: from rest, the first stage).
    u0: Option<Vec<T>>,
    mass: f64,
    /// The lattice's present sites (`None`: all), which alone take the stage start.
    present: Option<Vec<bool>>,
    /// The grips' outward pull (both added), N, and their power, W.
    pull: f64,
    power: f64,
}

impl<T: Real> Drive<T> {
    /// The drive of `s`: `None` with one stage and neither tension nor damping.
    pub(super) fn of(s: &FccSample) -> Option<Self> {
        if !s.staged && !s.any_tension() && !s.any_damping() {
            return None;
        }
        let l = &s.lattice;
        let stages = s
            .stages
            .iter()
            .map(|st| {
                let t = st.tension.as_ref();
                StageDrive {
                    first: st.first,
                    last: st.last(),
                    tension: st.tension.clone(),
                    c: T::from_f64(st.damping * s.dt),
                    // Absent sites (a cut shape) stay at rest: no affine velocity, no grip.
                    affine: t.map_or(Vec::new(), |t| {
                        (0..l.n_particles())
                            .map(|p| match l.is_present(p) {
                                true => T::from_f64(t.affine_velocity(l.site(p))),
                                false => T::ZERO,
                            })
                            .collect()
                    }),
                    grips: t.map_or(Vec::new(), |t| {
                        (0..l.n_particles())
                            .filter(|&p| l.is_present(p))
                            .filter_map(|p| {
                                let g = t.grip_of(l, p)?;
                                Some((p, g, t.affine_velocity(l.site(p))))
                            })
                            .collect()
                    }),
                }
            })
            .collect();
        Some(Drive {
            stages,
            current: 0,
            u0: None,
            mass: s.material.mass,
            present: l.present.clone(),
            pull: 0.0,
            power: 0.0,
        })
    }

    fn stage(&self) -> &StageDrive<T> {
        &self.stages[self.current]
    }

    /// The velocities a run starts from: the affine field of its first stage's tension.
    pub(super) fn start<V: Field3Mut<T> + ?Sized>(&self, v: &mut V) {
        let st = self.stage();
        let Some(t) = &st.tension else { return };
        for (p, &a) in st.affine.iter().enumerate() {
            v.set(p, t.axis, a);
        }
    }

    /// The last step of the current stage, `u32::MAX` for the last stage: where a run
    /// must stop to begin the next one.
    pub(super) fn stage_end(&self) -> u32 {
        match self.current + 1 < self.stages.len() {
            true => self.stages[self.current].last,
            false => u32::MAX,
        }
    }

    /// The current stage's `damping dt` (none where 0), its tension axis and each
    /// particle's affine velocity along it, and the stage's index (which changes when the
    /// affine field does).
    pub(super) fn damping(&self) -> Option<StageDamping<'_, T>> {
        let st = self.stage();
        (st.c != T::ZERO).then(|| {
            let affine = st.tension.as_ref().map(|t| (t.axis, st.affine.as_slice()));
            (st.c, affine, self.current)
        })
    }

    /// Before making step `next`: where a new stage with a tension test starts, the
    /// centre-of-mass velocity is removed and the affine field added (in f64, rounded
    /// once) and the grips start from where they are, their pull and power from the
    /// forces `f` at their starting velocity (the first point of the trapezoid of their
    /// work). Returns the change of kinetic energy, work done on the block.
    pub(super) fn begin_step<F: Field3<T> + ?Sized, V: Field3Mut<T> + ?Sized>(
        &mut self,
        next: u32,
        (u, f): (&F, &F),
        v: &mut V,
    ) -> f64 {
        let k = stage_of_drive(&self.stages, next);
        if k == self.current {
            return 0.0;
        }
        self.current = k;
        (self.pull, self.power) = (0.0, 0.0);
        let st = &self.stages[k];
        let Some(t) = &st.tension else {
            return 0.0;
        };
        for &(p, g, vg) in &st.grips {
            let force = -f.get(p, t.axis).to_f64();
            self.pull += if g == 0 { -force } else { force };
            self.power += force * vg;
        }
        let kinetic = |v: &V| 0.5 * self.mass * sum_squares(v);
        let before = kinetic(v);
        let here = |p: usize| self.present.as_ref().is_none_or(|m| m[p]);
        let listed: Vec<usize> = (0..v.n()).filter(|&p| here(p)).collect();
        let n = listed.len() as f64;
        let mean: [f64; 3] =
            std::array::from_fn(|c| listed.iter().map(|&p| v.get(p, c).to_f64()).sum::<f64>() / n);
        for &p in &listed {
            let a = st.affine[p];
            for (c, m) in mean.iter().enumerate() {
                let a = if c == t.axis { a.to_f64() } else { 0.0 };
                v.set(p, c, T::from_f64(v.get(p, c).to_f64() - m + a));
            }
        }
        for &(p, _, vg) in &st.grips {
            v.set(p, t.axis, T::from_f64(vg));
        }
        self.u0 = Some(st.grips.iter().map(|&(p, _, _)| u.get(p, t.axis)).collect());
        kinetic(v) - before
    }

    /// After the drift to step `next` (time step `dt`): the grips of a tension stage
    /// where they are prescribed, moving at their velocity.
    pub(super) fn hold<F: Field3Mut<T> + ?Sized>(&self, next: u32, dt: f64, u: &mut F, v: &mut F) {
        let st = self.stage();
        let Some(t) = &st.tension else { return };
        for (i, &(p, _, vg)) in st.grips.iter().enumerate() {
            let du = grip_travel(vg, st.first, next, dt);
            let x = match &self.u0 {
                None => du,
                Some(u0) => u0[i] + du,
            };
            u.set(p, t.axis, x);
            v.set(p, t.axis, T::from_f64(vg));
        }
    }

    /// From the step's forces: the grips' pull and power (in a tension stage); returns
    /// the work they did over the step (trapezoidal in the power), J.
    pub(super) fn pull<F: Field3<T> + ?Sized>(&mut self, f: &F, dt: f64) -> f64 {
        let st = &self.stages[self.current];
        let Some(t) = &st.tension else {
            self.pull = 0.0;
            return 0.0;
        };
        let (mut pull, mut power) = (0.0, 0.0);
        for &(p, g, vg) in &st.grips {
            // The grip's force on the particle: minus the bonds'.
            let force = -f.get(p, t.axis).to_f64();
            pull += if g == 0 { -force } else { force };
            power += force * vg;
        }
        let work = 0.5 * (self.power + power) * dt;
        (self.pull, self.power) = (pull, power);
        work
    }

    /// After the closing half kick: damping relative to the affine field, then the grips
    /// of a tension stage at their velocity.
    pub(super) fn damp(&self, v: &mut [[T; 3]]) {
        let st = self.stage();
        let c = st.c;
        if c != T::ZERO {
            let axis = st.tension.as_ref().map(|t| t.axis);
            for (p, v) in v.iter_mut().enumerate() {
                for (k, v) in v.iter_mut().enumerate() {
                    let a = if Some(k) == axis {
                        st.affine[p]
                    } else {
                        T::ZERO
                    };
                    *v = damped(*v, c, a);
                }
            }
        }
        self.hold_velocity(v);
    }

    /// The current stage's grips (none without a tension test).
    pub(super) fn grips(&self) -> Option<GripList<'_, T>> {
        let st = self.stage();
        let t = st.tension.as_ref()?;
        Some(GripList {
            axis: t.axis,
            first: st.first,
            grips: st.grips.iter().map(|&(p, _, vg)| (p, vg)).collect(),
            u0: self.u0.as_deref(),
        })
    }

    /// The stage that step `next` starts, if it starts one other than the current.
    pub(super) fn starts_stage(&self, next: u32) -> Option<usize> {
        let k = stage_of_drive(&self.stages, next);
        (k != self.current).then_some(k)
    }

    /// The grips of a tension stage at their velocity (after the closing half kick and
    /// the damping).
    pub(super) fn hold_velocity<V: Field3Mut<T> + ?Sized>(&self, v: &mut V) {
        let st = self.stage();
        if let Some(t) = &st.tension {
            for &(p, _, vg) in &st.grips {
                v.set(p, t.axis, T::from_f64(vg));
            }
        }
    }

    /// The stress of the current stage's tension test, Pa (0 without one).
    pub(super) fn stress(&self) -> f64 {
        self.stage()
            .tension
            .as_ref()
            .map_or(0.0, |t| self.pull / (2.0 * t.area))
    }
}

/// How far a grip of velocity `vg` has moved along the axis at step `next` of a stage
/// that started at step `first` (time step `dt`), rounded once.
pub(super) fn grip_travel<T: Real>(vg: f64, first: u32, next: u32, dt: f64) -> T {
    T::from_f64(vg * ((next - first) as f64 * dt))
}

/// The current stage's grips as a device takes them ([`Drive::grips`]).
pub(super) struct GripList<'a, T> {
    /// The tension axis and the step the stage started from.
    pub axis: usize,
    pub first: u32,
    /// The grip particles and their velocities along the axis, in the drive's order.
    pub grips: Vec<(usize, f64)>,
    /// Their displacements along the axis where the stage started (none: from rest).
    pub u0: Option<&'a [T]>,
}

/// The stage that makes step `n` ([`crate::model::fcc_stages::stage_of`]'s rule).
fn stage_of_drive<T>(stages: &[StageDrive<T>], n: u32) -> usize {
    stages
        .iter()
        .position(|s| n <= s.last)
        .unwrap_or(stages.len() - 1)
}
