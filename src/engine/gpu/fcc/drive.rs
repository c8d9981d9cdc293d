//! A batch's stages on the GPU (tension, damping, stage starts): each stage begun on the
//! host by the mirrors, with the CPU's code ([`FccFused::begin_stage_on_host`]), its drive
//! written for the kernels, and the grips' forces the kernels record added up on the host
//! into the grips' work and the stress, as the CPU does.
//!
//! [`FccFused::begin_stage_on_host`]: crate::engine::fcc::FccFused

use super::batch::GpuFccBatch;
use super::layout::FccStepParams;
use crate::engine::fcc::fused::GRIP_CLASSES;
use crate::error::Result;

/// `x` as the kernels' `array<vec4<f32>, 3>`.
fn vec4s(x: [f32; GRIP_CLASSES]) -> [[f32; 4]; GRIP_CLASSES / 4] {
    std::array::from_fn(|i| std::array::from_fn(|k| x[4 * i + k]))
}

impl GpuFccBatch<'_> {
    /// The settings of the step that reaches `next` (drifting on if `drift`; `ext_row`
    /// its row of the loaded velocities), with the grips' travel at step `hold`.
    pub(super) fn step_params(
        &self,
        next: u32,
        drift: bool,
        ext_row: u32,
        hold: u32,
    ) -> FccStepParams {
        let mut p = FccStepParams {
            next,
            drift: u32::from(drift),
            ext_row,
            axis: 3,
            from_rest: 1,
            n_grips: 0,
            damping: 0.0,
            pad: 0,
            travel: [[0.0; 4]; GRIP_CLASSES / 4],
            grip_v: [[0.0; 4]; GRIP_CLASSES / 4],
        };
        if let Some(d) = &self.drive {
            p.axis = d.axis;
            p.from_rest = u32::from(d.from_rest);
            p.n_grips = d.n_grips() as u32;
            p.damping = d.damping;
            p.travel = vec4s(d.travel(hold));
            p.grip_v = vec4s(d.class_v);
        }
        p
    }

    /// Where step `step + 1` starts a stage, begins it on every replica's mirror at the
    /// device's state (their velocities written back) and writes its drive; the last step
    /// of the current stage (`u32::MAX` without a drive).
    pub(super) fn begin_stage(&mut self) -> Result<u32> {
        if !self.mirrors[0].has_drive() {
            return Ok(u32::MAX);
        }
        let next = self.step + 1;
        let starts = self.drive.is_none() || self.mirrors[0].starts_stage(next);
        if !starts {
            return Ok(self.mirrors[0].stage_end());
        }
        self.sync()?;
        let mut end = u32::MAX;
        let mut starts_u0 = Vec::new();
        let u_bytes = self.bufs.v.size() / self.mirrors.len() as u64;
        for (k, m) in self.mirrors.iter_mut().enumerate() {
            end = m.begin_stage_on_host();
            self.external_work[k] = m.external_work();
            let v = m.padded_velocities();
            self.ctx
                .queue
                .write_buffer(&self.bufs.v, k as u64 * u_bytes, bytemuck::cast_slice(v));
            starts_u0.extend(m.grip_starts().iter().map(|x| x.to_bits()));
        }
        let mut d = self.mirrors[0].device_drive()?.expect("a drive");
        d.sites.extend(starts_u0);
        self.ctx
            .queue
            .write_buffer(&self.bufs.drive_sites, 0, bytemuck::cast_slice(&d.sites));
        self.drive = Some(d);
        Ok(end)
    }

    /// The grips' forces the last submission of `m` steps recorded (empty without grips).
    pub(super) fn grip_forces(&self, m: u32) -> Result<Vec<f32>> {
        let g = self.drive.as_ref().map_or(0, |d| d.n_grips());
        if g == 0 {
            return Ok(Vec::new());
        }
        let len = (m as usize * self.mirrors.len() * g * 4) as u64;
        let enc = self.ctx.device.create_command_encoder(&Default::default());
        self.read_start(enc, &self.bufs.grip_force, len)
    }

    /// The grips' pull and power at step `i` of the last submission, from its record
    /// `forces`, on every replica's mirror: their work added to its external work.
    pub(super) fn pull_grips(&mut self, i: usize, forces: &[f32]) {
        let Some(d) = &self.drive else { return };
        let g = d.n_grips();
        if g == 0 {
            return;
        }
        let r = self.mirrors.len();
        for (k, m) in self.mirrors.iter_mut().enumerate() {
            let at = (i * r + k) * g;
            self.external_work[k] += m.grips_pulled(d, &forces[at..at + g]);
        }
    }
}
