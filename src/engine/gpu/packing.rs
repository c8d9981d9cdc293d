//! Packing samples into a batch's buffer contents: pure, no device. How many fit the
//! device ([`max_replicas`]) and the contents of every buffer ([`Packed`]), which the GPU
//! uploads and the CPU twin ([`super::twin`]) steps; which samples may share a batch is
//! [`super::batch_key`]'s.

pub use super::batch_key::{check_compatible, BatchKey};
pub use super::drive::{drive_table, DriveSizes};
use super::layout::{
    bond_entry, GpuClass, GpuDrive, GpuReplica, Params, BOND_P_MASK, BROKEN, CLASS_MASK,
    ENERGY_CHUNK, FIELD_BITS, ODD_ROW_BIT, PRESENT, WORKGROUP,
};
use super::patches::{ext_rows, ext_width, segments, set_segment};
use super::windows::{check_windows, Bounds, Sizes};
use crate::engine::tension::initial_velocities;
use crate::error::{Error, Result};
use crate::lattice::{Orientation, NO_BOND, SLOTS};
use crate::model::breaks::{initial_states, kind_index};
use crate::model::held::Held;
use crate::model::tension::affine_offsets;
use crate::sample::Sample;

/// Steps whose impacted-particle velocities are recorded for the external work.
pub fn ext_steps(s: &Sample) -> u32 {
    s.impact.duration_steps().min(s.steps)
}

/// Replicas of `sample`'s size that fit one batch under the device's limits: 1 where one
/// replica's arrays exceed a binding (the batch then runs in [`super::windows`]).
pub fn max_replicas(limits: &wgpu::Limits, sample: &Sample) -> Result<usize> {
    let seg = segments(sample);
    let ext = ext_rows(ext_steps(sample), &seg) as u64 * ext_width(&seg) as u64 * 4;
    let pulse = (ext_steps(sample) as u64 + 1) * 4;
    let d = DriveSizes::of(sample);
    let tables = [
        ext,
        pulse,
        d.drive_ring as u64 * std::mem::size_of::<GpuDrive>() as u64,
        d.grip_steps as u64 * 8,
        d.grip_stride as u64 * 4,
    ];
    let l = &sample.lattice;
    let sizes = Sizes {
        n: l.n_particles() as u32,
        nb: l.n_bonds() as u32,
        nx: l.nx as u32,
        replicas: 1,
        contact: sample.stages.any_projectile(),
    };
    max_replicas_of(limits, sizes, &tables)
}

/// [`max_replicas`] of a sample of `s`'s sizes (its `replicas` ignored) whose other
/// per-replica buffers (pulse record and table, drive table, grip buffers), bound whole,
/// take `tables` bytes each. The per-particle dispatch runs in layers along z when its
/// workgroups exceed one dimension; the energy kernel's is `ENERGY_CHUNK` times narrower
/// and stays in x. A windowed sample's windows are sized to fit both.
pub fn max_replicas_of(limits: &wgpu::Limits, s: Sizes, tables: &[u64]) -> Result<usize> {
    let (n, b) = (s.n as u64, s.nb as u64);
    if n > BOND_P_MASK as u64 + 1 {
        return Err(Error::Gpu(format!(
            "{n} particles: the GPU's bond table holds at most {}",
            BOND_P_MASK as u64 + 1
        )));
    }
    let max = limits.max_compute_workgroups_per_dimension.max(1) as u64;
    let binding = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    if let Some(t) = tables.iter().find(|&&t| t > binding) {
        return Err(Error::Gpu(format!(
            "a per-step table of {t} bytes (pulse record, drive or grips) exceeds max_storage_buffer_binding_size {binding}"
        )));
    }
    let one = Sizes { replicas: 1, ..s };
    if !one.fits(binding) {
        // Windowed: each buffer whole must still fit the device's largest buffer.
        let largest = (n * s.particle_bytes()).max(b * 4);
        if largest > limits.max_buffer_size {
            return Err(Error::Gpu(format!(
                "one replica of {n} particles needs a buffer of {largest} bytes, over max_buffer_size {}",
                limits.max_buffer_size
            )));
        }
        let bounds = Bounds {
            binding,
            align: limits.min_storage_buffer_offset_alignment as u64,
            max_groups: max as u32,
        };
        check_windows(one, bounds)?;
        return Ok(1);
    }
    // In one window: its dispatches must fit the device's.
    let particle_groups = n.div_ceil(WORKGROUP as u64).max(1);
    let layers = particle_groups.div_ceil(particle_groups.min(max));
    let energy_groups = (s.energy_groups() as u64).div_ceil(WORKGROUP as u64);
    if layers > max || energy_groups > max {
        return Err(Error::Gpu(format!(
            "lattice too large for one dispatch: its {n} particles need {particle_groups} workgroups ({layers} layers) and {energy_groups} for the energy, each at most max_compute_workgroups_per_dimension {max}"
        )));
    }
    let by_tables = tables.iter().filter(|&&t| t > 0).map(|&t| binding / t);
    let r = by_tables.fold(one.replicas_in(binding), u64::min).min(max);
    Ok(r as usize)
}

/// The initial contents of a batch's buffers (all replicas at step 0), and what the host
/// keeps per replica.
#[derive(Clone, Debug)]
pub struct Packed {
    /// The uniform.
    pub params: Params,
    /// Per replica.
    pub replicas: Vec<GpuReplica>,
    /// Every class of every replica, replica by replica.
    pub classes: Vec<GpuClass>,
    /// `(k12, inv_r0sq, eps0, eps_c)` of each entry of `classes`.
    pub laws: Vec<[f32; 4]>,
    /// Slot-state words per particle per replica (see [`slot_state`]).
    pub slot_state: Vec<[u32; 2]>,
    /// Class index per bond per replica.
    pub bond_class: Vec<u32>,
    /// Break state per bond per replica.
    pub break_step: Vec<u32>,
    /// Bond of each of the 3 forward slots (0, 1, 2: the bonds it holds) of each particle
    /// (shared): what the gather appends to the break list.
    pub slots: Vec<u32>,
    /// Each bond as [`bond_entry`] (shared).
    pub bonds: Vec<u32>,
    /// The load at steps `0..pulse_len` per replica, N (`pulse.wgsl`'s table).
    pub pulse: Vec<f32>,
    /// Whether every replica has one bond class (the single-class gather may run).
    pub single_class: bool,
    /// Velocities at step 0 per particle per replica (a tension test's affine start).
    pub v0: Vec<[f32; 2]>,
    /// [`GpuDrive`] at steps `0..drive_ring` per replica (`grips.wgsl`'s table, its
    /// first ring; [`super::drive::DriveRing`] writes the later steps' entries).
    pub drive: Vec<GpuDrive>,
    /// Sites' offsets from the affine field's centre (shared; [`Binding::Affine`]).
    ///
    /// [`Binding::Affine`]: super::layout::Binding::Affine
    pub affine: Vec<f32>,
    /// Steps at which a tension stage after the first starts: the batch stops there for
    /// the host to reset the velocities.
    pub resets: Vec<u32>,
    /// The pulse's patches ([`segments`]): the batch rewrites the load fields of
    /// `params` where the patch changes.
    pub segments: Vec<(u32, crate::model::Impact)>,
}

/// The slot-state words of particle `p` of `sample` (whose slot table is `slots`,
/// [`crate::lattice::Lattice::slots`]): slots 0..2 in the first word, 3..5 in the second,
/// [`FIELD_BITS`] bits each (class index, [`BROKEN`], [`PRESENT`]); bit [`ODD_ROW_BIT`]
/// of the first word marks an odd row.
pub fn slot_state(sample: &Sample, slots: &[u32], p: usize) -> [u32; 2] {
    let l = &sample.lattice;
    let m = &sample.microstructure;
    let mut w = [0u32; 2];
    for slot in 0..SLOTS {
        let b = slots[p * SLOTS + slot];
        if b == NO_BOND {
            continue;
        }
        let class = m.bond_class[b as usize] as u32;
        let broken = if m.prebroken[b as usize] { BROKEN } else { 0 };
        w[slot / 3] |= (class | PRESENT | broken) << (FIELD_BITS * (slot % 3) as u32);
    }
    if (p / l.nx) % 2 == 1 {
        w[0] |= 1 << ODD_ROW_BIT;
    }
    w
}

impl Packed {
    /// Packs `samples` (checked with [`check_compatible`]).
    pub fn new(samples: &[&Sample]) -> Result<Self> {
        check_compatible(samples)?;
        let s0 = samples[0];
        let l = &s0.lattice;
        let (n, nb) = (l.n_particles(), l.n_bonds());
        let segments = segments(s0);
        let mut refs = [[0f32; 4]; 6];
        for (s, o) in Orientation::ALL.iter().enumerate() {
            let v = l.reference_vector(*o);
            let (x, y) = (v[0] as f32, v[1] as f32);
            refs[s] = [x, y, 0.0, 0.0];
            refs[s + 3] = [-x, -y, 0.0, 0.0];
        }
        let mut params = Params {
            n_particles: n as u32,
            n_bonds: nb as u32,
            n_replicas: samples.len() as u32,
            ext_width: ext_width(&segments),
            ext_steps: ext_steps(s0),
            pulse_len: ext_steps(s0) + 1,
            held: Held::of(&s0.config.boundaries).bits(),
            periodic: l.periodic_x as u32,
            half_dt_over_m: (0.5 * s0.dt / s0.material.mass) as f32,
            dt: s0.dt as f32,
            energy_groups: n.max(nb).div_ceil(ENERGY_CHUNK as usize) as u32,
            nx: l.nx as u32,
            ny: l.ny as u32,
            refs,
            drive_len: DriveSizes::of(s0).drive_len,
            drive_ring: DriveSizes::of(s0).drive_ring,
            grip_stride: DriveSizes::of(s0).grip_stride,
            grip_steps: DriveSizes::of(s0).grip_steps,
            contact: s0.stages.any_projectile() as u32,
            // Set by the batch from the device's dispatch limit.
            ..Default::default()
        };
        set_segment(&mut params, &segments, 0);
        let affine = if params.drive_len > 0 {
            let (x, y) = affine_offsets(l.nx, l.ny, l.spacing);
            x.iter().flatten().chain(&y).map(|&o| o as f32).collect()
        } else {
            Vec::new()
        };
        let resets = s0
            .stages
            .list
            .iter()
            .skip(1)
            .filter(|st| st.tension.is_some())
            .map(|st| st.first)
            .collect();
        // Every slot's bond, for the slot states; the device keeps the forward ones.
        let all_slots = l.slots();
        let mut p = Packed {
            params,
            replicas: Vec::with_capacity(samples.len()),
            classes: Vec::new(),
            laws: Vec::new(),
            slot_state: Vec::with_capacity(samples.len() * n),
            bond_class: Vec::with_capacity(samples.len() * nb),
            break_step: Vec::with_capacity(samples.len() * nb),
            slots: all_slots
                .chunks(SLOTS)
                .flat_map(|c| c[..3].iter().copied())
                .collect(),
            bonds: l
                .bonds
                .iter()
                .map(|b| bond_entry(b.p, b.orientation as u32))
                .collect(),
            single_class: samples.iter().all(|s| s.microstructure.classes.len() == 1),
            pulse: Vec::with_capacity(samples.len() * (ext_steps(s0) as usize + 1)),
            v0: Vec::with_capacity(samples.len() * n),
            drive: Vec::new(),
            affine,
            resets,
            segments,
        };
        for (i, s) in samples.iter().enumerate() {
            p.add_replica(i, s, &all_slots)?;
        }
        Ok(p)
    }

    /// Appends replica `i`, sample `s`, whose lattice's slot table is `slots`.
    fn add_replica(&mut self, i: usize, s: &Sample, slots: &[u32]) -> Result<()> {
        let classes = &s.microstructure.classes;
        if classes.len() > CLASS_MASK as usize + 1 {
            return Err(Error::Gpu(format!(
                "sample {i} has {} bond classes; the GPU engine holds at most {}",
                classes.len(),
                CLASS_MASK + 1
            )));
        }
        // The same f32 force as the CPU engine's `T::from_f64(force_at(n))`.
        self.pulse
            .extend((0..self.params.pulse_len).map(|n| s.impact.force_at(n) as f32));
        self.replicas.push(GpuReplica {
            f_max: s.impact.f_max as f32,
            class_base: self.classes.len() as u32,
            ..Default::default()
        });
        for c in classes {
            let k = c.constants::<f32>(s.lattice.spacing, s.breaking);
            // WGSL may assume finite values: "never breaks" is the largest f32.
            let eps_c = if k.eps_c.is_finite() {
                k.eps_c
            } else {
                f32::MAX
            };
            self.laws.push([k.k12, k.inv_r0sq, k.eps0, eps_c]);
            self.classes.push(GpuClass {
                k12: k.k12,
                inv_r0sq: k.inv_r0sq,
                eps0: k.eps0,
                eps_c,
                a: k.a,
                kind: kind_index(c.kind),
                ..Default::default()
            });
        }
        let m = &s.microstructure;
        self.bond_class
            .extend(m.bond_class.iter().map(|&c| c as u32));
        self.break_step.extend(initial_states(&m.prebroken));
        for p in 0..s.lattice.n_particles() {
            self.slot_state.push(slot_state(s, slots, p));
        }
        let (vx, vy) = initial_velocities::<f32>(s);
        self.v0.extend(vx.iter().zip(&vy).map(|(&x, &y)| [x, y]));
        self.drive.extend(drive_table(s, self.params.drive_ring));
        Ok(())
    }

    /// Replicas packed.
    pub fn n_replicas(&self) -> usize {
        self.replicas.len()
    }
}

#[cfg(test)]
mod tests {
    use super::super::layout::FIELD_MASK;
    use super::*;
    use crate::config::RunConfig;

    fn sample(seed: u64, f_max: f64) -> Sample {
        let mut c = RunConfig {
            seed,
            ..RunConfig::default()
        };
        c.lattice.nx = 12;
        c.lattice.ny = 9;
        c.impact.width = 4;
        c.impact.f_max = f_max;
        c.microstructure.microcracks.fraction = Some(0.05);
        Sample::build(&c).unwrap()
    }

    /// Sizes of an `nx` x `ny` lattice with every site.
    fn sizes(nx: u32, ny: u32) -> Sizes {
        Sizes {
            n: nx * ny,
            nb: 3 * nx * ny - 2 * nx - 2 * ny + 1,
            nx,
            replicas: 1,
            contact: false,
        }
    }

    #[test]
    fn the_widest_dispatch_is_per_particle_and_a_sample_past_a_binding_runs_windowed() {
        let limits = wgpu::Limits::default(); // 65,535 workgroups, 128 MiB bindings
                                              // 1500 x 1501: 105,000 workgroups of bonds, but 35,000 of particles: fits.
        let s = sizes(1500, 1501);
        assert!(s.nb.div_ceil(64) > 65_535);
        assert!(max_replicas_of(&limits, s, &[4000]).unwrap() >= 1);
        // 2100 x 2101: 68,900 workgroups of particles, in two layers: fits.
        assert!(max_replicas_of(&limits, sizes(2100, 2101), &[4000]).is_ok());
        // With 4 workgroups a dimension, 1280 particles need 5 layers: refused, naming
        // the limit.
        let tiny = wgpu::Limits {
            max_compute_workgroups_per_dimension: 4,
            ..limits.clone()
        };
        let e = max_replicas_of(&tiny, sizes(128, 10), &[4000]).unwrap_err();
        assert!(
            e.to_string()
                .contains("max_compute_workgroups_per_dimension"),
            "{e}"
        );
        // 2000 x 2001 fits one 128 MiB binding: 12e6 bonds of 4 bytes, and the forward
        // slots' 12 bytes a particle (48 MB); its break states take 48 MB a replica.
        let s = sizes(2000, 2001);
        assert_eq!(max_replicas_of(&limits, s, &[4000]).unwrap(), 2);
        let binding = |mib: u64| wgpu::Limits {
            max_storage_buffer_binding_size: mib << 20,
            ..limits.clone()
        };
        assert_eq!(max_replicas_of(&binding(64), s, &[4000]).unwrap(), 1);
        // With 32 MiB its topology does not fit one binding: one replica, in windows.
        assert!(!s.fits(32 << 20));
        assert_eq!(max_replicas_of(&binding(32), s, &[4000]).unwrap(), 1);
        // Its windows' dispatches are sized to the device's: with 64 workgroups a
        // dimension (977 layers in one window) it still runs.
        let narrow = wgpu::Limits {
            max_compute_workgroups_per_dimension: 64,
            ..binding(32)
        };
        assert_eq!(max_replicas_of(&narrow, s, &[4000]).unwrap(), 1);
        // Past max_buffer_size it is refused, naming the limit; so is a table past a
        // binding.
        let small = wgpu::Limits {
            max_buffer_size: 32 << 20,
            ..binding(32)
        };
        let e = max_replicas_of(&small, s, &[4000]).unwrap_err();
        assert!(e.to_string().contains("max_buffer_size"), "{e}");
        let e = max_replicas_of(&binding(32), s, &[64 << 20]).unwrap_err();
        assert!(e.to_string().contains("table"), "{e}");
        // 2400 x 2401 (5.8e6 particles) fits 128 MiB: its forward slots take 69 MB (a table
        // of all six, 138 MB, did not).
        let s = sizes(2400, 2401);
        assert!(s.n as u64 * 24 > 128 << 20);
        assert!(max_replicas_of(&limits, s, &[4000]).unwrap() >= 1);
        assert!(s.fits(128 << 20));
    }

    #[test]
    fn slot_states_encode_class_broken_present_and_row() {
        let s = sample(3, 0.5);
        let l = &s.lattice;
        let slots = l.slots();
        for p in 0..l.n_particles() {
            let w = slot_state(&s, &slots, p);
            assert_eq!((w[0] >> ODD_ROW_BIT) & 1, ((p / l.nx) % 2) as u32);
            for slot in 0..SLOTS {
                let f = (w[slot / 3] >> (FIELD_BITS * (slot % 3) as u32)) & FIELD_MASK;
                let b = slots[p * SLOTS + slot];
                assert_eq!(f & PRESENT != 0, b != NO_BOND);
                if b != NO_BOND {
                    let b = b as usize;
                    assert_eq!(f & BROKEN != 0, s.microstructure.prebroken[b]);
                    assert_eq!(f & CLASS_MASK, s.microstructure.bond_class[b] as u32);
                }
            }
        }
    }

    #[test]
    fn replicas_are_packed_one_after_another() {
        let (a, b) = (sample(1, 0.5), sample(2, 0.25));
        let p = Packed::new(&[&a, &b]).unwrap();
        let (n, nb) = (a.lattice.n_particles(), a.lattice.n_bonds());
        assert_eq!(p.n_replicas(), 2);
        assert_eq!((p.slot_state.len(), p.break_step.len()), (2 * n, 2 * nb));
        assert_eq!(p.replicas[1].f_max, 0.25);
        assert_eq!(
            p.replicas[1].class_base as usize,
            a.microstructure.classes.len()
        );
        assert_eq!(
            p.break_step[nb..],
            initial_states(&b.microstructure.prebroken)[..]
        );
        assert_eq!(p.slot_state[n + 5], slot_state(&b, &b.lattice.slots(), 5));
        assert!(p.single_class);
        assert_eq!(p.params.refs[4][0], -p.params.refs[1][0]);
    }

    #[test]
    fn a_sample_that_differs_is_refused_by_name() {
        let a = sample(1, 0.5);
        let mut c = a.config.clone();
        c.run.observe_every = 7;
        let b = Sample::build(&c).unwrap();
        let e = check_compatible(&[&a, &b]).unwrap_err().to_string();
        assert!(
            e.contains("sample 1") && e.contains("run.observe_every"),
            "{e}"
        );
        assert_eq!(BatchKey::of_config(&c).unwrap(), BatchKey::of(&b));
    }

    #[test]
    fn unbreakable_bonds_get_the_largest_finite_threshold() {
        let mut c = sample(1, 0.5).config;
        c.run.breaking = false;
        let p = Packed::new(&[&Sample::build(&c).unwrap()]).unwrap();
        assert!(p.laws.iter().all(|l| l[3] == f32::MAX));
    }
}
