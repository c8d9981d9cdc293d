//! How a batch of FCC replicas fits a device: the replicas one batch holds, the windows
//! its dispatches run in (one, or a large block's [`super::windows`]), and the memory it
//! takes on a software adapter.

use super::windows::{self, Window};
use super::STEPS_PER_SUBMISSION;
use crate::engine::fcc::fused::layout::Shape;
use crate::error::{Error, Result};
use crate::sample_fcc::FccSample;

/// Bytes one replica takes in the largest buffer (its bond limits; their break states
/// take as many).
pub(super) fn limit_bytes(s: &FccSample) -> u64 {
    Shape::of(&s.lattice).len3() as u64 * 2 * 4
}

/// How many replicas of `s` one batch holds on a device of `limits`: each buffer within
/// one storage binding (the limits, and under a pull a submission's grip forces and the
/// drive's table, which hold every replica's grips); past it, one replica stepped in
/// windows ([`super::windows`]); an error where even that does not fit.
pub fn max_replicas(limits: &wgpu::Limits, s: &FccSample) -> Result<usize> {
    let max = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    let per = limit_bytes(s);
    if per > max {
        batch_windows(limits, s, 1)?;
        return Ok(1);
    }
    let mut most = max / per;
    let grips = grip_room(s) as u64;
    if grips > 0 {
        let record = 4 * STEPS_PER_SUBMISSION as u64 * grips;
        let sites = 4 * (2 * s.lattice.n_particles() as u64 + grips);
        most = most
            .min(max / record)
            .min(max.saturating_sub(sites) / (4 * grips));
        if most == 0 {
            return Err(Error::Gpu(format!(
                "the grips of this block's faces take {record} bytes of forces a submission, past this adapter's {max}-byte storage binding (max_storage_buffer_binding_size): use a smaller lattice on the GPU"
            )));
        }
    }
    Ok(most as usize)
}

/// The windows a batch of `r` replicas of `s` is dispatched in on a device of `limits`:
/// one over everything where a replica's buffers fit one binding, else one replica's
/// [`windows::split`], whose tables bound whole (8 bytes a particle) must fit one binding
/// and whose buffers the largest buffer.
pub(super) fn batch_windows(limits: &wgpu::Limits, s: &FccSample, r: usize) -> Result<Vec<Window>> {
    let binding = limits.max_storage_buffer_binding_size;
    let per = limit_bytes(s);
    let sh = Shape::of(&s.lattice);
    let cap = limits.max_compute_workgroups_per_dimension;
    if per <= binding.min(limits.max_buffer_size) {
        return Ok(vec![windows::whole(&sh, r, cap)?]);
    }
    if per > limits.max_buffer_size {
        return Err(Error::Gpu(format!(
            "the block's bond limits take {per} bytes, past this adapter's {}-byte max_buffer_size: use a smaller lattice.nx x ny x nz on the GPU",
            limits.max_buffer_size
        )));
    }
    // Bound whole: the drive's table (two words a particle, then the grips' class and
    // start) and the grips' forces at each step of a submission.
    let grips = grip_room(s) as u64;
    let tables = [
        (
            "drive's table",
            4 * (2 * s.lattice.n_particles() as u64 + 2 * grips),
        ),
        ("grips' forces", 4 * STEPS_PER_SUBMISSION as u64 * grips),
    ];
    for (what, bytes) in tables {
        if bytes > binding {
            return Err(Error::Gpu(format!(
                "the block's {what} takes {bytes} bytes, past this adapter's {binding}-byte storage binding (max_storage_buffer_binding_size): use a smaller lattice.nx x ny x nz on the GPU"
            )));
        }
    }
    let align = limits.min_storage_buffer_offset_alignment as u64;
    windows::split(&sh, binding, align, cap, s.any_projectile())
}

/// Bytes of memory a batch of `r` replicas takes on a software adapter, `lens` the
/// displacements and limits of each, `n` particles a replica, with contacts if
/// `spheres`: the two displacement buffers, velocities and forces (4 bytes an entry), the
/// two limit buffers and the break states (4 bytes a limit), per particle the contacts
/// (16 bytes a replica), the loaded flags and the drive's table (12 bytes), and a sync's
/// staging and host copies of one displacement, velocity, force, limit and state buffer
/// (twice 4 bytes an entry); the rest is small.
pub(super) fn device_bytes(
    r: usize,
    [u_len, limit_len]: [usize; 2],
    n: usize,
    spheres: bool,
) -> u64 {
    let buffers = 4 * (4 * u_len + 3 * limit_len) + if spheres { 16 * n } else { 0 };
    let sync = 2 * 4 * (3 * u_len + 2 * limit_len);
    (r * (buffers + sync) + 12 * n) as u64
}

/// Room for the grips of `s`'s tension stages (0: none): twice its largest face.
pub(super) fn grip_room(s: &FccSample) -> usize {
    let l = &s.lattice;
    let faces = [l.nx * l.ny, l.ny * l.nz, l.nx * l.nz];
    if s.any_tension() {
        2 * faces.into_iter().max().unwrap_or(0)
    } else {
        0
    }
}
