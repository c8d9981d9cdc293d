//! Per-kernel GPU times from timestamp queries, for `brittle bench --kernel-times`.
//!
//! Each dispatch of the profiled steps gets its own compute pass with a timestamp at its
//! start and end (the plain step records all its dispatches in one pass, so the profile
//! adds pass boundaries: its total is an upper bound of the plain step's time). The
//! results are the same either way: passes run in order.

use serde::Serialize;

use super::batch::Batch;
use super::kernels::{BoundKernel, KernelId};
use crate::error::{Error, Result};

/// Mean GPU time of one kernel.
#[derive(Clone, Debug, Serialize)]
pub struct KernelTime {
    /// Kernel name (`shaders/NAME.wgsl`).
    pub kernel: String,
    /// Dispatches timed.
    pub dispatches: u64,
    /// Mean time per dispatch, s.
    pub seconds_per_dispatch: f64,
}

/// Dispatches timed per submission (two timestamps each, within
/// [`wgpu::QUERY_SET_MAX_QUERIES`]).
const DISPATCHES_PER_SUBMISSION: u32 = 1024;

impl Batch {
    /// Advances `steps` steps with every dispatch timed, plus one energy dispatch per
    /// submission; `None` when the device has no `TIMESTAMP_QUERY`.
    pub fn profile(&mut self, steps: u32) -> Result<Option<Vec<KernelTime>>> {
        if !self.ctx.timestamps {
            return Ok(None);
        }
        let per_step = self.step_kernels(0).len() as u32;
        let energy = self.energy_kernels().len() as u32;
        let chunk_steps = (DISPATCHES_PER_SUBMISSION - energy) / per_step;
        let mut totals: Vec<(KernelId, u64, f64)> = Vec::new();
        let period = self.ctx.queue.get_timestamp_period() as f64 * 1e-9;
        let mut left = steps;
        while left > 0 {
            let n = left.min(chunk_steps);
            let ids = self.profile_chunk(n, period, &mut totals)?;
            self.step += n;
            left -= n;
            debug_assert_eq!(ids, n * per_step + self.energy_kernels().len() as u32);
        }
        Ok(Some(
            totals
                .into_iter()
                .map(|(id, count, secs)| KernelTime {
                    kernel: id.name().to_string(),
                    dispatches: count,
                    seconds_per_dispatch: secs / count as f64,
                })
                .collect(),
        ))
    }

    /// Times `n` steps and one energy dispatch in one submission; returns the dispatches.
    fn profile_chunk(
        &mut self,
        n: u32,
        period: f64,
        totals: &mut Vec<(KernelId, u64, f64)>,
    ) -> Result<u32> {
        self.write_drive(n);
        let mut order: Vec<&BoundKernel> = Vec::new();
        for k in 0..n {
            order.extend(self.step_kernels(self.step + k));
        }
        // One energy dispatch first, on the current state: it only writes the partial
        // sums, which the next observation writes again.
        let energy = self.energy_kernels();
        order.splice(0..0, energy);
        let count = order.len() as u32;
        let set = self.ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("kernel times"),
            ty: wgpu::QueryType::Timestamp,
            count: 2 * count,
        });
        let resolve = self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("kernel times"),
            size: 16 * count as u64,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let mut enc = self.encoder("profile");
        for (i, k) in order.iter().enumerate() {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(k.id.name()),
                timestamp_writes: Some(wgpu::ComputePassTimestampWrites {
                    query_set: &set,
                    beginning_of_pass_write_index: Some(2 * i as u32),
                    end_of_pass_write_index: Some(2 * i as u32 + 1),
                }),
            });
            k.dispatch(&mut pass, &self.buf.break_args);
        }
        enc.resolve_query_set(&set, 0..2 * count, &resolve, 0);
        let ids: Vec<KernelId> = order.iter().map(|k| k.id).collect();
        let data = self.read(enc, &[(&resolve, 0, 16 * count as u64)])?;
        let ticks: Vec<u64> = bytemuck::pod_collect_to_vec(&data[0]);
        for (i, id) in ids.into_iter().enumerate() {
            let dt = ticks[2 * i + 1].saturating_sub(ticks[2 * i]) as f64 * period;
            if !dt.is_finite() {
                return Err(Error::Gpu("timestamp query gave no time".into()));
            }
            match totals.iter_mut().find(|t| t.0 == id) {
                Some(t) => {
                    t.1 += 1;
                    t.2 += dt;
                }
                None => totals.push((id, 1, dt)),
            }
        }
        Ok(count)
    }
}
