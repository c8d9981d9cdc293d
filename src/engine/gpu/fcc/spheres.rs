//! A batch's spheres on the GPU: each replica's sphere is its mirror's, stepped on the
//! host in f64 by the CPU's code (`engine/fcc/sphere.rs`). Before each step the host
//! reads back the displacements the last kernel drifted to, computes the contact forces
//! there and writes them into the contact buffer, which the step kernel adds after the
//! load, as the CPU does; no float atomics (the forces on a sphere are summed on the host
//! in the CPU's order).

use super::batch::GpuFccBatch;
use crate::error::Result;

impl GpuFccBatch<'_> {
    /// The spheres' first half kick and drift of step `next` and their contact forces at
    /// the device's current displacements, written for the step kernel.
    pub(super) fn touch_spheres(&mut self, next: u32) -> Result<()> {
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
