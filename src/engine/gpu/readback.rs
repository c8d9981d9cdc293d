//! What comes back from a batch: observations (read back in blocks, finished on the host
//! by [`super::host::HostSide`]), break states and displacements.

use super::batch::{Batch, STEPS_PER_SUBMISSION};
use super::host::Records;
use super::layout::BREAK_OVERFLOW;
use crate::engine::{Observation, State};
use crate::error::{Error, Result};

impl Batch {
    /// Copies `(buffer, offset, size)` ranges to the host (one submission, one wait).
    pub(super) fn read(
        &self,
        enc: wgpu::CommandEncoder,
        ranges: &[(&wgpu::Buffer, u64, u64)],
    ) -> Result<Vec<Vec<u8>>> {
        self.ctx.read_ranges(enc, ranges)
    }

    /// Advances to each step of `at` in turn (ascending, none before the current step) and
    /// observes every replica there; returns each replica's observations, in order.
    ///
    /// The observations' counts and energy partials are recorded into GPU buffers, indexed
    /// by observation, and read back together: once per submission of up to
    /// [`STEPS_PER_SUBMISSION`] steps (fewer when the records would not fit the window).
    /// `progress` gets the step after each submission.
    pub fn advance_observing(
        &mut self,
        at: &[u32],
        progress: &mut dyn FnMut(u32) -> Result<()>,
    ) -> Result<Vec<Vec<Observation>>> {
        let mut out: Vec<Vec<Observation>> = (0..self.len())
            .map(|_| Vec::with_capacity(at.len()))
            .collect();
        let mut j = 0;
        // With projectiles the host steps the discs between steps, and an observation
        // takes the discs as they are when it is read: one per submission, last in it.
        let discs = self.host.discs.is_some();
        while j < at.len() {
            // A stage starts after the observation of its first step, if one is asked for.
            if at[j] > self.step {
                self.before_step()?;
            }
            let free = self.steps_free();
            let mut enc = self.encoder("steps");
            let mut recorded = 0;
            let mut taken: Vec<u32> = Vec::new();
            while j < at.len()
                && taken.len() < self.obs_window as usize
                && (!discs || taken.is_empty())
            {
                let t = at[j];
                if t < self.step {
                    return Err(Error::Other(format!(
                        "GPU batch: observation at step {t} requested at step {}",
                        self.step
                    )));
                }
                let k = (t - self.step)
                    .min(STEPS_PER_SUBMISSION - recorded)
                    .min(self.steps_to_reset())
                    .min(free.saturating_sub(recorded));
                self.record_steps(&mut enc, k);
                recorded += k;
                if self.step < t {
                    break;
                }
                self.record_observation(&mut enc, taken.len() as u64);
                taken.push(t);
                j += 1;
            }
            if taken.is_empty() {
                self.ctx.queue.submit([enc.finish()]);
                self.ctx.check()?;
            } else {
                let obs = self.read_observations(enc, &taken)?;
                for (o, v) in out.iter_mut().zip(obs) {
                    o.extend(v);
                }
            }
            progress(self.step)?;
        }
        Ok(out)
    }

    /// Counts and energies of every replica at the current step.
    pub fn observe(&mut self) -> Result<Vec<Observation>> {
        let at = [self.step];
        Ok(self
            .advance_observing(&at, &mut |_| Ok(()))?
            .into_iter()
            .map(|mut o| o.swap_remove(0))
            .collect())
    }

    /// Submits `enc`, reads back the observation records of the steps `steps` and the
    /// recorded impact velocities, and turns them into observations.
    fn read_observations(
        &mut self,
        enc: wgpu::CommandEncoder,
        steps: &[u32],
    ) -> Result<Vec<Vec<Observation>>> {
        let m = steps.len() as u64;
        let (cs, ps) = (self.counts_size(), self.partials_size());
        let [a, b, c] = self.work_ranges(self.step);
        let data = self.read(
            enc,
            &[
                (&self.obs_counts, 0, m * cs),
                (&self.obs_partials, 0, m * ps),
                a,
                b,
                c,
                self.overflow_range(),
            ],
        )?;
        self.check_overflow(&data[5])?;
        // Copied out: the byte vectors carry no alignment guarantee.
        let counts: Vec<u32> = bytemuck::pod_collect_to_vec(&data[0]);
        let partials: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&data[1]);
        let work = self.work_data(self.step, &data[2..]);
        let (nc, np) = ((cs / 4) as usize, (ps / 16) as usize);
        let mut out: Vec<Vec<Observation>> = (0..self.len())
            .map(|_| Vec::with_capacity(steps.len()))
            .collect();
        for (k, &step) in steps.iter().enumerate() {
            self.host.add_work(step, &work.records());
            let obs = self.host.observation(
                step,
                &counts[k * nc..(k + 1) * nc],
                &partials[k * np..(k + 1) * np],
            )?;
            for (o, x) in out.iter_mut().zip(obs) {
                o.push(x);
            }
        }
        Ok(out)
    }

    /// The records the host's work up to `step` still needs, as read ranges: the pulse's
    /// velocities, the grips' pull and power, the patch changes' velocities.
    pub(super) fn work_ranges(&self, step: u32) -> [(&wgpu::Buffer, u64, u64); 3] {
        let (e0, hi) = self.host.ext_pending(step);
        let row = self.size.n_replicas as u64 * self.host.width as u64 * 4;
        let (g0, g1) = self.host.grip_pending(step);
        let grow = self.size.n_replicas as u64 * 8;
        let (c0, cn) = self.host.change_rows();
        [
            (
                &self.buf.ext_v,
                e0 as u64 * row,
                (hi - e0.min(hi)) as u64 * row,
            ),
            (
                &self.buf.grip_record,
                g0 as u64 * grow,
                (g1 - g0) as u64 * grow,
            ),
            (&self.buf.ext_v, c0 as u64 * row, cn as u64 * row),
        ]
    }

    /// The records of [`Batch::work_ranges`] at `step`, read back as `data`.
    pub(super) fn work_data(&self, step: u32, data: &[Vec<u8>]) -> WorkData {
        WorkData {
            ext_v: bytemuck::pod_collect_to_vec(&data[0]),
            e0: self.host.ext_pending(step).0,
            grips: bytemuck::pod_collect_to_vec(&data[1]),
            g0: self.host.grip_pending(step).0,
            changes: bytemuck::pod_collect_to_vec(&data[2]),
        }
    }

    /// Break state of every bond of every replica.
    pub fn break_steps(&self) -> Result<Vec<Vec<u32>>> {
        let enc = self.encoder("read break steps");
        let nb = self.size.n_bonds as usize;
        let size = (self.len() * nb * 4) as u64;
        let data = self.read(
            enc,
            &[(&self.buf.break_step, 0, size), self.overflow_range()],
        )?;
        self.check_overflow(&data[1])?;
        let all: Vec<u32> = bytemuck::pod_collect_to_vec(&data[0]);
        Ok(all.chunks(nb).map(|c| c.to_vec()).collect())
    }

    /// Where the break list's overflow flag is.
    fn overflow_range(&self) -> (&wgpu::Buffer, u64, u64) {
        (&self.buf.break_args, BREAK_OVERFLOW as u64 * 4, 4)
    }

    /// An error if a step's new breaks overflowed the break list (`flag`, read back from
    /// [`Batch::overflow_range`]): their steps would be lost.
    fn check_overflow(&self, flag: &[u8]) -> Result<()> {
        if bytemuck::pod_read_unaligned::<u32>(flag) == 0 {
            return Ok(());
        }
        Err(Error::Gpu(format!(
            "more bonds broke in one step than the break list holds ({} entries, one binding): run this sample on the CPU engine or a device with larger bindings",
            self.break_list_len
        )))
    }

    /// Displacements and velocities of every replica.
    pub fn states(&self) -> Result<Vec<State>> {
        let enc = self.encoder("read states");
        let n = self.size.n_particles as usize;
        let size = (self.len() * n * 8) as u64;
        let u = &self.buf.u[(self.step % 2) as usize];
        let data = self.read(enc, &[(u, 0, size), (&self.buf.v, 0, size)])?;
        let u: Vec<[f32; 2]> = bytemuck::pod_collect_to_vec(&data[0]);
        let v: Vec<[f32; 2]> = bytemuck::pod_collect_to_vec(&data[1]);
        Ok(super::host::states(&u, &v, n))
    }
}

/// The records of the host's work, read back ([`Batch::work_data`]).
pub(super) struct WorkData {
    ext_v: Vec<f32>,
    e0: u32,
    grips: Vec<[f32; 2]>,
    g0: u32,
    changes: Vec<f32>,
}

impl WorkData {
    /// As the host's [`Records`].
    pub(super) fn records(&self) -> Records<'_> {
        Records {
            ext_v: &self.ext_v,
            e0: self.e0,
            changes: &self.changes,
            grips: &self.grips,
            g0: self.g0,
        }
    }
}
