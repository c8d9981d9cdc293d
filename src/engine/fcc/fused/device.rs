//! The fused step's state as the GPU engine's FCC kernels hold it (the same layout), so
//! the GPU engine keeps a fused engine as its host mirror: it uploads the mirror's arrays
//! at the start and loads the device's back into it to observe, so observations, break
//! states and fields come from the same code on both engines.

use super::driven::Located;
use super::layout::Consts;
use super::{count, FccFused};
use crate::engine::fcc::drive::{grip_travel, Field3};
use crate::engine::{INTACT, PREBROKEN};
use crate::error::Result;
use crate::lattice::NO_BOND;
use crate::model::{BrokenCounts, ClassKind};
use crate::real::Real;
use crate::sample_fcc::FccSample;

/// The arrays of a fused engine in its layout (see [`super::layout::Shape`]).
pub(crate) struct DeviceState<T> {
    /// Displacements at the current step.
    pub(crate) u: Vec<T>,
    pub(crate) v: Vec<T>,
    pub(crate) f: Vec<T>,
    /// The bonds' limits.
    pub(crate) limit: Vec<T>,
    /// The break state of the bond at each limit ([`INTACT`] where none).
    pub(crate) state_at: Vec<u32>,
    /// The step and the external work done so far.
    pub(crate) step: u32,
    pub(crate) external_work: f64,
}

impl<'s, T: Real> FccFused<'s, T> {
    /// The sample it runs.
    pub(crate) fn sample(&self) -> &'s FccSample {
        self.sample
    }

    /// Its constants and layout.
    pub(crate) fn consts(&self) -> &Consts<T> {
        &self.c
    }

    /// The energy scale `A` of every bond class, where they are one number (the GPU then
    /// sums an observation's energies on the device).
    pub(crate) fn energy_scale(&self) -> Option<T> {
        let a = self.class_a[0];
        self.class_a.iter().all(|&x| x == a).then_some(a)
    }

    /// One bit per limit, 32 to a word: set where the bond there is of a boundary class.
    pub(crate) fn boundary_bits(&self) -> Vec<u32> {
        let s = self.sample;
        let mut bits = vec![0u32; self.limit.len().div_ceil(32)];
        for (at, &b) in self.bond_at.iter().enumerate() {
            if b != NO_BOND
                && s.classes[s.bond_class[b as usize] as usize].kind == ClassKind::Boundary
            {
                bits[at / 32] |= 1 << (at % 32);
            }
        }
        bits
    }

    /// Its arrays, with the break states at the limits.
    pub(crate) fn device_state(&self) -> DeviceState<T> {
        let mut state_at = vec![INTACT; self.limit.len()];
        for (at, &b) in self.bond_at.iter().enumerate() {
            if b != NO_BOND {
                state_at[at] = self.state[b as usize];
            }
        }
        DeviceState {
            u: self.u.clone(),
            v: self.v.clone(),
            f: self.f.clone(),
            limit: self.limit.clone(),
            state_at,
            step: self.step,
            external_work: self.external_work,
        }
    }

    /// Takes `d` as its state: the arrays, the bonds' break states (in bond order), and
    /// the broken counts recounted from them.
    pub(crate) fn load_device_state(&mut self, d: DeviceState<T>) {
        let s = self.sample;
        let mut broken = BrokenCounts::default();
        for (at, &b) in self.bond_at.iter().enumerate() {
            if b == NO_BOND {
                continue;
            }
            let st = d.state_at[at];
            self.state[b as usize] = st;
            if st != INTACT && st != PREBROKEN {
                let kind = s.classes[s.bond_class[b as usize] as usize].kind;
                count(
                    &mut broken,
                    kind,
                    self.orientation[(at / self.c.shape.w) % 6],
                );
            }
        }
        self.broken = broken;
        (self.u, self.v, self.f, self.limit) = (d.u, d.v, d.f, d.limit);
        // The device indexes across the seam; the host's pass reads the ghost columns.
        self.mirror(super::Mirrored::U);
        self.mirror(super::Mirrored::Limits);
        self.step = d.step;
        self.external_work = d.external_work;
    }
}

/// Most grip velocities a stage has: grips of one velocity move alike, so the GPU gets
/// one prescribed travel per velocity and step (a face's sites lie at up to 6 distinct
/// coordinates along a row, by row parity and stacking: 12 over two faces).
pub(crate) const GRIP_CLASSES: usize = 12;

/// The current stage's drive as the GPU kernels take it (`shaders/fcc_step.wgsl`).
pub(crate) struct DeviceDrive {
    /// The tension axis (0, 1, 2), 3 without a tension test.
    pub(crate) axis: u32,
    /// `damping dt` (0 without damping).
    pub(crate) damping: f32,
    /// Per particle its grip number + 1 (0: not a grip), then per particle its affine
    /// velocity along the axis (f32 bits; 0 without tension), then each grip's class.
    pub(crate) sites: Vec<u32>,
    /// Each grip's displacement along the axis where the stage started (0 from rest).
    pub(crate) u0: Vec<f32>,
    /// Whether the grips start from rest (their displacement is the travel alone).
    pub(crate) from_rest: bool,
    /// Each class's velocity, as the grips take it.
    pub(crate) class_v: [f32; GRIP_CLASSES],
    class_vg: Vec<f64>,
    first: u32,
    dt: f64,
    /// Per particle its grip number, `u32::MAX` for none.
    index: Vec<u32>,
}

impl DeviceDrive {
    /// Grips of the stage.
    pub(crate) fn n_grips(&self) -> usize {
        self.u0.len()
    }

    /// Each class's travel at step `next` ([`grip_travel`], as the CPU's grips).
    pub(crate) fn travel(&self, next: u32) -> [f32; GRIP_CLASSES] {
        let mut out = [0.0; GRIP_CLASSES];
        if next > self.first {
            for (o, &vg) in out.iter_mut().zip(&self.class_vg) {
                *o = grip_travel(vg, self.first, next, self.dt);
            }
        }
        out
    }
}

/// The grips' forces along the axis recorded by the device, read as the drive reads a
/// force field (only its grips' entries exist).
struct GripForces<'a> {
    n: usize,
    index: &'a [u32],
    forces: &'a [f32],
}

impl Field3<f32> for GripForces<'_> {
    fn n(&self) -> usize {
        self.n
    }
    fn get(&self, p: usize, _: usize) -> f32 {
        self.forces[self.index[p] as usize]
    }
}

impl FccFused<'_, f32> {
    /// Whether it runs a drive (tension, damping or stages).
    pub(crate) fn has_drive(&self) -> bool {
        self.drive.is_some()
    }

    /// Whether step `next` starts a new stage (then [`FccFused::begin_stage_on_host`]
    /// must run at the device's state).
    pub(crate) fn starts_stage(&self, next: u32) -> bool {
        self.drive
            .as_ref()
            .is_some_and(|d| d.starts_stage(next).is_some())
    }

    /// Begins the stage that step `step + 1` starts, if it does, on the host (the CPU's
    /// code: the grips from where they are, the affine field, the work it does, added to
    /// its external work); the last step of the stage it is in.
    pub(crate) fn begin_stage_on_host(&mut self) -> u32 {
        // On its threads, which flush subnormals as the CPU run's do.
        let pool = std::sync::Arc::clone(&self.pool);
        pool.install(|| self.begin_stage_if_due())
    }

    /// The last step of the current stage (`u32::MAX` for the last or without stages).
    pub(crate) fn stage_end(&self) -> u32 {
        self.drive.as_ref().map_or(u32::MAX, |d| d.stage_end())
    }

    /// Its velocities in its layout (as the device holds them).
    pub(crate) fn padded_velocities(&self) -> &[f32] {
        &self.v
    }

    /// Its external work so far, J.
    pub(crate) fn external_work(&self) -> f64 {
        self.external_work
    }

    /// The current stage's drive for the device; an error naming `tension` where its
    /// grips move at more than [`GRIP_CLASSES`] velocities.
    pub(crate) fn device_drive(&self) -> Result<Option<DeviceDrive>> {
        let Some(d) = &self.drive else {
            return Ok(None);
        };
        let n = self.sample.lattice.n_particles();
        let mut sites = vec![0u32; 2 * n];
        let mut index = vec![u32::MAX; n];
        let (mut u0, mut class_vg, mut classes) = (Vec::new(), Vec::new(), Vec::new());
        let (mut axis, mut first, mut from_rest) = (3, 0, true);
        if let Some(g) = d.grips() {
            (axis, first, from_rest) = (g.axis as u32, g.first, g.u0.is_none());
            for (k, &(p, vg)) in g.grips.iter().enumerate() {
                sites[p] = k as u32 + 1;
                index[p] = k as u32;
                let c = match class_vg
                    .iter()
                    .position(|&x: &f64| x.to_bits() == vg.to_bits())
                {
                    Some(c) => c,
                    None => {
                        class_vg.push(vg);
                        class_vg.len() - 1
                    }
                };
                classes.push(c as u32);
            }
            if class_vg.len() > GRIP_CLASSES {
                return Err(crate::error::Error::config(
                    "tension",
                    format!("moves its grips at {} velocities, more than the {GRIP_CLASSES} the GPU's FCC kernels take: use the CPU engine", class_vg.len()),
                ));
            }
            u0 = self.grip_starts();
        }
        let (c, affine) = match d.damping() {
            Some((c, a, _)) => (c, a.map(|(_, a)| a)),
            None => (0.0, None),
        };
        if let Some(a) = affine {
            for (s, &x) in sites[n..].iter_mut().zip(a) {
                *s = x.to_bits();
            }
        }
        sites.extend(classes);
        let mut class_v = [0.0; GRIP_CLASSES];
        for (v, &vg) in class_v.iter_mut().zip(&class_vg) {
            *v = vg as f32;
        }
        Ok(Some(DeviceDrive {
            axis,
            damping: c,
            sites,
            u0,
            from_rest,
            class_v,
            class_vg,
            first,
            dt: self.sample.dt,
            index,
        }))
    }

    /// The current stage's grips' displacements along the axis where it started (empty
    /// without grips; zeros from rest): [`DeviceDrive::u0`] without the rest of it.
    pub(crate) fn grip_starts(&self) -> Vec<f32> {
        let Some(g) = self.drive.as_ref().and_then(|d| d.grips()) else {
            return Vec::new();
        };
        g.u0.map_or(vec![0.0; g.grips.len()], |u| u.to_vec())
    }

    /// The grips' pull and power from their forces along the axis at the step just
    /// made (`forces`, in the drive's order, as the device recorded them): the work
    /// they did over the step, J (the drive's pull, as on the CPU; also the stress it
    /// observes).
    pub(crate) fn grips_pulled(&mut self, dd: &DeviceDrive, forces: &[f32]) -> f64 {
        let f = GripForces {
            n: dd.index.len(),
            index: &dd.index,
            forces,
        };
        let dt = self.sample.dt;
        self.drive.as_mut().map_or(0.0, |d| d.pull(&f, dt))
    }
}

impl FccFused<'_, f32> {
    /// Whether a sphere is in flight (its stage's).
    pub(crate) fn has_sphere(&self) -> bool {
        self.strike.is_some()
    }

    /// The sphere's first half kick and drift of a step.
    pub(crate) fn sphere_drift(&mut self) {
        let dt = self.sample.dt;
        if let Some(st) = &mut self.strike {
            st.drift(dt);
        }
    }

    /// Where a particle must be to touch the sphere: the centre and the half-width of a
    /// box, m (none without a sphere).
    pub(crate) fn sphere_box(&self) -> Option<([f64; 3], f64)> {
        self.strike.as_ref().map(|s| s.reach_box())
    }

    /// The sphere's contact forces in step `next` (after [`FccFused::sphere_drift`]) at
    /// the device's drifted displacements `u` (this replica's padded array), in particle
    /// order: the CPU run's code, on its threads.
    pub(crate) fn sphere_touch(&mut self, u: &[f32], next: u32) -> Vec<(usize, [f32; 3])> {
        let pool = std::sync::Arc::clone(&self.pool);
        let w = self.c.shape.w;
        let (strike, at) = (&mut self.strike, &self.located);
        pool.install(|| {
            let Some(st) = strike else {
                return Vec::new();
            };
            st.touch(&Located { w, at, x: u }, next)
        })
    }

    /// [`FccFused::sphere_touch`] from `listed` alone (ascending particles with their
    /// displacements, among them every particle within the sphere's box): the same forces.
    pub(crate) fn sphere_touch_listed(
        &mut self,
        listed: &[(usize, [f32; 3])],
        next: u32,
    ) -> Vec<(usize, [f32; 3])> {
        let pool = std::sync::Arc::clone(&self.pool);
        let strike = &mut self.strike;
        pool.install(|| {
            strike
                .as_mut()
                .map_or(Vec::new(), |st| st.touch_listed(listed, next))
        })
    }

    /// The sphere's second half kick.
    pub(crate) fn sphere_kick(&mut self) {
        let dt = self.sample.dt;
        if let Some(st) = &mut self.strike {
            st.kick(dt);
        }
    }
}
