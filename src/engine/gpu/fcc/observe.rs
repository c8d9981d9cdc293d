//! A batch's observations: counts and energies summed on the device by
//! `shaders/fcc_observe.wgsl`, one record per replica and chunk of particles, which the
//! host adds up in f64 as the CPU engines add the same chunks
//! ([`crate::engine::fcc::observation`]); an observation then reads back 32 bytes per 64
//! particles instead of every array. Where the kernel does not apply (classes of several
//! energy scales), the host mirrors observe from the device's arrays, with the same sums.

use rayon::prelude::*;

use super::batch::GpuFccBatch;
use super::layout::OBSERVE_WORDS;
use crate::engine::fcc::observation::{add_partials, OBSERVE_CHUNK};
use crate::engine::Observation;
use crate::error::{Error, Result};
use crate::model::BrokenCounts;

impl GpuFccBatch<'_> {
    /// Counts and energies of replica `k` at the current step.
    pub fn observe(&mut self, k: usize) -> Result<Observation> {
        let n = self.n_replicas();
        let all = self.observe_all()?;
        all.get(k)
            .cloned()
            .ok_or_else(|| Error::Gpu(format!("no replica {k} in a batch of {n}")))
    }

    /// [`GpuFccBatch::observe`] of every replica, in order (the first replica's error, as
    /// one by one).
    pub fn observe_all(&mut self) -> Result<Vec<Observation>> {
        if let Some(o) = &self.observed {
            return Ok(o.clone());
        }
        let all = if self.on_device {
            let sums = self.device_sums()?;
            let (step, work) = (self.step, &self.external_work);
            self.mirrors
                .iter()
                .zip(sums)
                .enumerate()
                .map(|(k, (m, (broken, sums)))| m.observed(step, broken, sums, work[k]).finish())
                .collect::<Result<Vec<_>>>()?
        } else {
            self.observe_on_host()?
        };
        self.observed = Some(all.clone());
        Ok(all)
    }

    /// Whether its observations are summed on the device (else on the host mirrors).
    pub fn observes_on_device(&self) -> bool {
        self.on_device
    }

    /// Sums observations on the device if `on` (where the kernel applies), else by the
    /// host mirrors from the device's arrays; the two give the same numbers (to the bit on
    /// lavapipe, `tests/gpu_fcc.rs`). By default on the device, but on a software adapter:
    /// there the device is this machine's CPU and memory, and the mirrors' vectorised sums
    /// are faster than the kernel (1.9 against 6.5 ms an observation of a 41 x 40 x 40
    /// block on lavapipe, bench/RESULTS.md), while a card reads back 32 bytes per 64
    /// particles instead of about 100 per particle.
    pub fn sum_on_device(&mut self, on: bool) {
        self.on_device = on && self.kernel_applies;
        self.observed = None;
    }

    /// Every replica's observation from its host mirror, loaded with the device's arrays
    /// (what an observation does where the kernel does not apply).
    pub fn observe_on_host(&mut self) -> Result<Vec<Observation>> {
        self.sync()?;
        let all: Vec<Result<Observation>> = self.mirrors.par_iter().map(|m| m.observe()).collect();
        all.into_iter().collect()
    }

    /// Each replica's broken counts and sums (`|v|^2`, the bonds' energy) from the
    /// observation kernel, in one submission and one read.
    fn device_sums(&mut self) -> Result<Vec<(BrokenCounts, [f64; 2])>> {
        let r = self.n_replicas();
        let n = self.mirrors[0].sample().lattice.n_particles();
        let chunks = n.div_ceil(OBSERVE_CHUNK);
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.pipes.observe);
            // Each window sums its chunks into their own records.
            for (k, win) in self.windows.iter().enumerate() {
                pass.set_bind_group(0, &self.groups.observe[k][self.current], &[]);
                pass.set_bind_group(1, &self.groups.step_params, &self.offsets(0, k));
                let [gx, gy] = win.observe_groups;
                pass.dispatch_workgroups(gx, gy, 1);
            }
        }
        let len = (chunks * r * OBSERVE_WORDS * 4) as u64;
        let words: Vec<u32> = self.read_start(enc, &self.bufs.records, len)?;
        Ok(words
            .chunks(chunks * OBSERVE_WORDS)
            .map(|rep| {
                let records = || rep.chunks(OBSERVE_WORDS);
                let mut counts = [0u32; BrokenCounts::COUNTERS];
                for rec in records() {
                    for (c, &x) in counts.iter_mut().zip(&rec[2..]) {
                        *c += x;
                    }
                }
                let sums = add_partials(
                    records().map(|rec| [0, 1].map(|i| f32::from_bits(rec[i]) as f64)),
                );
                (BrokenCounts::from_counters(&counts), sums)
            })
            .collect())
    }
}
