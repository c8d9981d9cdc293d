//! A batch's spheres on the GPU: each replica's sphere is its mirror's, stepped on the
//! host in f64 by the CPU's code (`engine/fcc/sphere.rs`). Before each step the near
//! kernel (`shaders/fcc_near.wgsl`) lists the particles whose drifted positions lie in
//! each sphere's box, with their displacements; the host reads back that list (or, where
//! a box holds more than it lists, every displacement), computes the contact forces there
//! and writes them into the contact buffer, which the step kernel adds after the load, as
//! the CPU does; no float atomics (the forces on a sphere are summed on the host in the
//! CPU's order).

use super::batch::GpuFccBatch;
use super::buffers::Buffers;
use crate::engine::gpu::GpuContext;
use crate::error::Result;
use crate::lattice::fcc::FccLattice;
use crate::sample_fcc::FccSample;

/// What the near kernel adds to a box's half-width, in units of r0: far more than its f32
/// positions' rounding (a few 1e-5 r0 on blocks of a thousand spacings), so it lists
/// every particle the host's f64 test finds in the box.
const NEAR_MARGIN: f64 = 0.01;

/// Most particles the near kernel lists per replica of `samples` (whose displacements
/// take `u_len` floats each): the sites in the largest box of their spheres' with a
/// quarter to spare; 0 where that list would be no smaller than half the displacements,
/// or would not fit one storage binding of `binding` bytes.
pub(super) fn near_capacity(samples: &[&FccSample], u_len: usize, binding: u64) -> usize {
    let r0 = samples[0].lattice.spacing;
    let half = samples
        .iter()
        .flat_map(|s| s.stages.iter().filter_map(|st| st.projectile.as_ref()))
        .map(|sp| (sp.radius + sp.reach) / r0)
        .fold(0.0, f64::max);
    let side = 2.0 * (half + NEAR_MARGIN) + 2.0;
    // An fcc lattice holds sqrt(2) sites per r0^3.
    let cap = (side.powi(3) * std::f64::consts::SQRT_2 * 1.25).ceil() as usize + 64;
    let bytes = 4 * samples.len() * (1 + 4 * cap);
    if 2 * (1 + 4 * cap) >= u_len || bytes as u64 > binding {
        0
    } else {
        cap
    }
}

/// Writes the near kernel's header: the sites' steps, the layer spacing, the period and
/// 1 / r0 of `l`, and the capacity `cap`.
pub(super) fn write_near_header(ctx: &GpuContext, b: &Buffers, l: &FccLattice, cap: usize) {
    let r0 = l.spacing;
    let (row, stack) = (l.site_at(0, 1, 0), l.site_at(0, 0, 1));
    let period = if l.periodic_x { l.period_x() / r0 } else { 0.0 };
    let header: [[f32; 4]; 2] = [
        [row[0] / r0, row[1] / r0, stack[0] / r0, stack[1] / r0].map(|x| x as f32),
        [stack[2] / r0, period, 1.0 / r0, cap as f64].map(|x| x as f32),
    ];
    ctx.queue
        .write_buffer(&b.near, 0, bytemuck::cast_slice(&header));
}

/// Each replica's listed particles: ascending, each with its displacement.
type Listed = Vec<Vec<(usize, [f32; 3])>>;

impl GpuFccBatch<'_> {
    /// The spheres' first half kick and drift of step `next` and their contact forces at
    /// the device's current displacements, written for the step kernel.
    pub(super) fn touch_spheres(&mut self, next: u32) -> Result<()> {
        for m in &mut self.mirrors {
            m.sphere_drift();
        }
        if let Some(listed) = self.listed_near()? {
            for (k, near) in listed.iter().enumerate() {
                let contacts = self.mirrors[k].sphere_touch_listed(near, next);
                self.write_contacts(k, &contacts);
            }
            return Ok(());
        }
        let [u] = self
            .read(&[&self.bufs.u[self.current]])?
            .try_into()
            .expect("one buffer read");
        let u: Vec<f32> = bytemuck::pod_collect_to_vec(&u);
        let len = u.len() / self.mirrors.len();
        for k in 0..self.mirrors.len() {
            let contacts = self.mirrors[k].sphere_touch(&u[k * len..(k + 1) * len], next);
            self.write_contacts(k, &contacts);
        }
        Ok(())
    }

    /// Lists at most `cap` particles per replica near a sphere, or fewer if it was made
    /// with fewer (0: none; the host then reads every displacement): for tests, where a
    /// box holds more than are listed.
    pub fn list_near_at_most(&mut self, cap: usize) {
        self.near_capacity = self.near_capacity.min(cap);
        if self.near_capacity > 0 {
            let l = &self.mirrors[0].sample().lattice;
            write_near_header(&self.ctx, &self.bufs, l, self.near_capacity);
        }
    }

    /// Most particles the near kernel lists per replica and step (0: it does not run,
    /// where the list would be no smaller than half the displacements).
    pub fn near_capacity(&self) -> usize {
        self.near_capacity
    }

    /// The near kernel's list of each replica; none where it does not apply (no room for
    /// it, or a box reaching half the period of rows that wrap) or a box held more
    /// particles than it lists.
    fn listed_near(&mut self) -> Result<Option<Listed>> {
        let cap = self.near_capacity;
        if cap == 0 {
            return Ok(None);
        }
        let l = &self.mirrors[0].sample().lattice;
        let r0 = l.spacing;
        let half_period = l.periodic_x.then_some(0.5 * l.nx as f64);
        let mut boxes = vec![[0f32; 4]; self.mirrors.len()];
        for (b, m) in boxes.iter_mut().zip(&self.mirrors) {
            if let Some((c, half)) = m.sphere_box() {
                let h = half / r0 + NEAR_MARGIN;
                if half_period.is_some_and(|p| h + 1.0 >= p) {
                    return Ok(None);
                }
                *b = [c[0] / r0, c[1] / r0, c[2] / r0, h].map(|x| x as f32);
            }
        }
        let q = &self.ctx.queue;
        q.write_buffer(&self.bufs.near, 32, bytemuck::cast_slice(&boxes));
        let r = boxes.len();
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        enc.clear_buffer(&self.bufs.hits, 0, Some(4 * r as u64));
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.pipes.near);
            for (k, win) in self.windows.iter().enumerate() {
                pass.set_bind_group(0, &self.groups.near[k][self.current], &[]);
                pass.set_bind_group(1, &self.groups.step_params, &self.offsets(0, k));
                let [gx, gy, gz] = win.groups;
                pass.dispatch_workgroups(gx, gy, gz);
            }
        }
        let len = (4 * r * (1 + 4 * cap)) as u64;
        let words: Vec<u32> = self.read_start(enc, &self.bufs.hits, len)?;
        let (counts, entries) = words.split_at(r);
        if counts.iter().any(|&c| c as usize > cap) {
            return Ok(None);
        }
        Ok(Some(
            counts
                .iter()
                .enumerate()
                .map(|(k, &c)| {
                    let mine = &entries[4 * k * cap..][..4 * c as usize];
                    let mut listed: Vec<(usize, [f32; 3])> = mine
                        .chunks(4)
                        .map(|e| (e[0] as usize, [1, 2, 3].map(|i| f32::from_bits(e[i]))))
                        .collect();
                    listed.sort_unstable_by_key(|e| e.0);
                    listed
                })
                .collect(),
        ))
    }

    /// Clears the contact forces of replicas whose sphere has left (a stage without one).
    pub(super) fn clear_contacts(&mut self) {
        for k in 0..self.mirrors.len() {
            if !self.touched[k].is_empty() {
                self.write_contacts(k, &[]);
            }
        }
    }

    /// Writes replica `k`'s contact forces `contacts` (by particle, ascending) over the
    /// last step's, in one write of the range of particles either touches.
    fn write_contacts(&mut self, k: usize, contacts: &[(usize, [f32; 3])]) {
        let old = std::mem::take(&mut self.touched[k]);
        let new: Vec<usize> = contacts.iter().map(|c| c.0).collect();
        let all = old.iter().chain(&new);
        let (Some(&lo), Some(&hi)) = (all.clone().min(), all.max()) else {
            return;
        };
        let mut entries = vec![[0f32; 4]; hi + 1 - lo];
        for &(p, f) in contacts {
            entries[p - lo] = [f[0], f[1], f[2], 1.0];
        }
        let n = self.mirrors[k].sample().lattice.n_particles();
        let at = ((k * n + lo) * 16) as u64;
        self.ctx
            .queue
            .write_buffer(&self.bufs.contact, at, bytemuck::cast_slice(&entries));
        self.touched[k] = new;
    }
}
