//! Windows: a sample larger than one storage binding, stepped in pieces. Pure, no device.
//!
//! A buffer may be larger than `max_storage_buffer_binding_size` (lavapipe: 128 MiB
//! bindings of buffers up to 2 GiB), but a kernel sees only the range it is bound to. So
//! a batch whose replica's arrays exceed one binding holds that one replica, and each
//! per-particle dispatch runs once per *particle window*: a range of particles, with the
//! per-particle arrays bound from a little before it to a little after it (a halo that
//! holds every neighbour of its particles). The break records run once per *bond window*,
//! and the energy's particle and bond terms once per window of each kind, into their own
//! components of the partial sums. Every particle and bond is stepped by one window, with
//! the same arithmetic as in one dispatch, so the results are the same to the bit.
//!
//! A batch that fits one binding has one window over everything ([`Plan::whole`]).

use std::ops::Range;

use super::layout::{
    Binding, GpuWindow, BOND_P_MASK, ENERGY_CHUNK, WINDOW_BONDS, WINDOW_PARTICLES, WORKGROUP,
};
use crate::error::{Error, Result};

/// Which index a windowed array is indexed by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Indexed {
    /// Per particle.
    Particle,
    /// Per bond.
    Bond,
    /// Per energy chunk.
    Chunk,
}

/// How a binding is indexed and the bytes of one element, if it is windowed; the other
/// bindings (tables per replica, per step or per grip, the break list) are bound whole.
pub fn element(b: Binding) -> Option<(Indexed, u64)> {
    Some(match b {
        Binding::U | Binding::UNext | Binding::V | Binding::VHalf | Binding::SlotState => {
            (Indexed::Particle, 8)
        }
        Binding::Slots => (Indexed::Particle, 12),
        Binding::Contact => (Indexed::Particle, 16),
        Binding::Bonds | Binding::BreakStep | Binding::BondClass => (Indexed::Bond, 4),
        Binding::Partials => (Indexed::Chunk, 16),
        _ => return None,
    })
}

/// One window: its uniform and the element ranges its windowed arrays are bound to
/// (`None`: every buffer whole).
#[derive(Clone, Debug, PartialEq)]
pub struct Window {
    /// The kernels' [`GpuWindow`].
    pub uniform: GpuWindow,
    /// Bound particles, bonds and energy chunks.
    pub bound: Option<[Range<u64>; 3]>,
    /// Whether the contact buffer is per particle (else a stub, bound whole).
    pub contact: bool,
}

impl Window {
    /// The bound range of `b`, in bytes, or `None` for the whole buffer.
    pub fn range(&self, b: Binding) -> Option<Range<u64>> {
        let (what, size) = element(b)?;
        if b == Binding::Contact && !self.contact {
            return None;
        }
        let r = &self.bound.as_ref()?[what as usize];
        Some(r.start * size..r.end * size)
    }

    /// Workgroups of the per-particle dispatch over its particles (x, z) at most
    /// `max_groups` a dimension.
    fn particle_groups(p: &Range<u32>, max_groups: u32) -> [u32; 2] {
        let all = (p.end - p.start).div_ceil(WORKGROUP).max(1);
        let x = all.min(max_groups.max(1));
        [x, all.div_ceil(x)]
    }

    /// Workgroups along x and z of its per-particle dispatch (`stride` particles a layer).
    pub fn particle_dispatch(&self) -> [u32; 2] {
        let u = &self.uniform;
        Self::particle_groups(&(u.p_begin..u.p_end), u.stride / WORKGROUP)
    }

    /// Workgroups along x of its energy dispatch.
    pub fn energy_dispatch(&self) -> u32 {
        (self.uniform.g_end - self.uniform.g_begin)
            .div_ceil(WORKGROUP)
            .max(1)
    }
}

/// The windows of a batch.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Windows of particles: the per-particle kernels and the energy's particle terms.
    pub particles: Vec<Window>,
    /// Windows of bonds: the break records and the energy's bond terms.
    pub bonds: Vec<Window>,
    /// Entries of the break list (every bond of every replica, unless windowed: then as
    /// many as one binding holds).
    pub break_list: u64,
}

/// Sizes of a batch a plan is made for.
#[derive(Clone, Copy, Debug)]
pub struct Sizes {
    /// Particles per replica.
    pub n: u32,
    /// Bonds per replica.
    pub nb: u32,
    /// Particles per row.
    pub nx: u32,
    /// Replicas.
    pub replicas: u32,
    /// Whether there is a per-particle contact buffer (16 bytes a particle).
    pub contact: bool,
}

impl Sizes {
    /// Energy chunks per replica.
    pub fn energy_groups(&self) -> u32 {
        self.n.max(self.nb).div_ceil(ENERGY_CHUNK)
    }

    /// Bytes a particle takes in its largest windowed array.
    pub fn particle_bytes(&self) -> u64 {
        if self.contact {
            16
        } else {
            12
        }
    }

    /// How many replicas' windowed arrays fit one binding of `binding` bytes each (0:
    /// not one's). The slots and the bond table are shared by the replicas.
    pub fn replicas_in(&self, binding: u64) -> u64 {
        let (n, nb) = (self.n as u64, self.nb as u64);
        if n * 12 > binding || nb * 4 > binding {
            return 0;
        }
        let contact = if self.contact { n * 16 } else { 0 };
        let per = [n * 8, contact, nb * 4, self.energy_groups() as u64 * 16];
        per.iter()
            .filter(|&&x| x > 0)
            .map(|&x| binding / x)
            .min()
            .unwrap_or(u64::MAX)
    }

    /// Whether every replica's windowed arrays fit one binding of `binding` bytes.
    pub fn fits(&self, binding: u64) -> bool {
        self.replicas_in(binding) >= self.replicas as u64
    }

    /// Particles on either side of a particle window that its particles' bonds reach:
    /// a row and a particle, and a row more across a periodic seam (`slot_neighbour`).
    fn halo(&self) -> u32 {
        2 * self.nx + 2
    }
}

/// Device limits a plan must meet.
#[derive(Clone, Copy, Debug)]
pub struct Bounds {
    /// `max_storage_buffer_binding_size` (no larger than `max_buffer_size`).
    pub binding: u64,
    /// `min_storage_buffer_offset_alignment`.
    pub align: u64,
    /// `max_compute_workgroups_per_dimension`.
    pub max_groups: u32,
}

impl Plan {
    /// Whether the batch runs in several windows.
    pub fn windowed(&self) -> bool {
        self.particles[0].bound.is_some()
    }

    /// The windows of the energy kernel, with their uniforms' places in [`Plan::all`]:
    /// the particle windows, and the bond windows where windowed (one window over
    /// everything does both terms).
    pub fn energy(&self) -> impl Iterator<Item = (usize, &Window)> {
        let bonds = if self.windowed() { self.bonds.len() } else { 0 };
        self.all().take(self.particles.len() + bonds)
    }

    /// The bond windows, with their uniforms' places in [`Plan::all`].
    pub fn bond_windows(&self) -> impl Iterator<Item = (usize, &Window)> {
        self.all().skip(self.particles.len())
    }

    /// Every window, particles' then bonds', with its place: the order of their uniforms.
    pub fn all(&self) -> impl Iterator<Item = (usize, &Window)> {
        self.particles.iter().chain(&self.bonds).enumerate()
    }

    /// One window over every particle, bond and chunk of every replica.
    pub fn whole(s: Sizes, max_groups: u32) -> Self {
        let p = 0..s.n;
        let [x, _] = Window::particle_groups(&p, max_groups);
        let w = Window {
            uniform: GpuWindow {
                p_end: s.n,
                stride: x * WORKGROUP,
                b_end: s.nb,
                g_end: s.energy_groups(),
                what: WINDOW_PARTICLES | WINDOW_BONDS,
                ..Default::default()
            },
            bound: None,
            contact: s.contact,
        };
        Plan {
            particles: vec![w.clone()],
            bonds: vec![w],
            break_list: s.nb as u64 * s.replicas as u64,
        }
    }

    /// The plan of a batch of sizes `s` (one replica when windowed) whose bonds are
    /// `bonds` ([`super::layout::bond_entry`]s, in the lattice's order: by rows of their
    /// first particle): [`Plan::whole`] where it fits one binding, else windows.
    pub fn new(s: Sizes, bonds: &[u32], lim: Bounds) -> Result<Self> {
        if s.fits(lim.binding) {
            return Ok(Self::whole(s, lim.max_groups));
        }
        if s.replicas != 1 {
            return Err(Error::Gpu(format!(
                "{} replicas of {} particles exceed one binding: a windowed batch holds one",
                s.replicas, s.n
            )));
        }
        let w = window_size(s, lim)?;
        let particles = (0..s.n)
            .step_by(w as usize)
            .map(|p0| particle_window(s, lim, p0..(p0 + w).min(s.n)))
            .collect();
        let bonds = bond_windows(s, bonds, lim, w)?;
        Ok(Plan {
            particles,
            bonds,
            break_list: (s.nb as u64).min(lim.binding / 4),
        })
    }
}

/// Whether a sample of sizes `s` can run in windows under `lim` (its rows fit one).
pub fn check_windows(s: Sizes, lim: Bounds) -> Result<()> {
    window_size(s, lim).map(|_| ())
}

/// Particles per window: as many as fit one binding with their halo and alignment, a
/// multiple of [`ENERGY_CHUNK`] (so no chunk of the energy spans two windows).
fn window_size(s: Sizes, lim: Bounds) -> Result<u32> {
    let per = lim.binding / s.particle_bytes();
    let slack = 2 * s.halo() as u64 + lim.align;
    let w = per.saturating_sub(slack) / ENERGY_CHUNK as u64 * ENERGY_CHUNK as u64;
    if w == 0 {
        return Err(Error::Gpu(format!(
            "rows of {} particles are too long to step in windows of max_storage_buffer_binding_size {} bytes",
            s.nx, lim.binding
        )));
    }
    // Each window's dispatches within the device's: its particles in at most
    // `max_groups` layers, its energy chunks in one row of workgroups.
    let g = lim.max_groups.max(1) as u64;
    let by_dispatch = (g * g).min(g * ENERGY_CHUNK as u64) * WORKGROUP as u64;
    Ok(w.min(by_dispatch).min(s.n as u64) as u32)
}

/// `x` rounded down to a multiple of `a`.
fn down(x: u64, a: u64) -> u64 {
    x / a * a
}

/// The elements of a windowed array bound from `lo` (rounded down to the offset
/// alignment, which every element size divides into whole elements) to `hi`.
fn bound_from(lo: u64, hi: u64, lim: Bounds) -> Range<u64> {
    down(lo, lim.align)..hi
}

/// The window that steps particles `p` (its halo bound around them).
fn particle_window(s: Sizes, lim: Bounds, p: Range<u32>) -> Window {
    let halo = s.halo();
    let parts = bound_from(
        p.start.saturating_sub(halo) as u64,
        (p.end + halo).min(s.n) as u64,
        lim,
    );
    let chunks = p.start / ENERGY_CHUNK..p.end.div_ceil(ENERGY_CHUNK);
    let [x, _] = Window::particle_groups(&p, lim.max_groups);
    let g = bound_from(chunks.start as u64, chunks.end as u64, lim);
    Window {
        uniform: GpuWindow {
            p_base: parts.start as u32,
            p_begin: p.start,
            p_end: p.end,
            stride: x * WORKGROUP,
            g_base: g.start as u32,
            g_begin: chunks.start,
            g_end: chunks.end,
            what: WINDOW_PARTICLES,
            ..Default::default()
        },
        // The bond arrays are bound (the energy kernel declares them) but not read.
        bound: Some([parts, 0..1, g]),
        contact: s.contact,
    }
}

/// Windows of bonds: each at most three times `w` bonds, as many as one binding holds together
/// with the particles their ends are among (the rows of their first particles and a
/// halo).
fn bond_windows(s: Sizes, bonds: &[u32], lim: Bounds, w: u32) -> Result<Vec<Window>> {
    let row_of = |b: u32| (bonds[b as usize] & BOND_P_MASK) / s.nx;
    let per_bond = lim.binding / 4 - lim.align;
    // A row's bonds are about three times its particles.
    let by_dispatch = lim.max_groups.max(1) as u64 * (ENERGY_CHUNK * WORKGROUP) as u64;
    let mut w = (3 * w as u64)
        .min(down(per_bond, ENERGY_CHUNK as u64))
        .min(by_dispatch) as u32;
    let mut out = Vec::new();
    let mut b0 = 0;
    while b0 < s.nb {
        let b1 = (b0 + w).min(s.nb);
        let p_lo = (row_of(b0) * s.nx).saturating_sub(s.halo());
        let p_hi = ((row_of(b1 - 1) + 1) * s.nx + s.halo()).min(s.n);
        let parts = bound_from(p_lo as u64, p_hi as u64, lim);
        if (parts.end - parts.start) * s.particle_bytes() > lim.binding {
            // Rows of bonds reach further than the particle window's halo: fewer bonds.
            w = down(w as u64 / 2, ENERGY_CHUNK as u64) as u32;
            if w == 0 {
                return Err(Error::Gpu(format!(
                    "the bonds of a row of {} particles do not fit max_storage_buffer_binding_size {}",
                    s.nx, lim.binding
                )));
            }
            continue;
        }
        let chunks = b0 / ENERGY_CHUNK..b1.div_ceil(ENERGY_CHUNK);
        let g = bound_from(chunks.start as u64, chunks.end as u64, lim);
        let bs = bound_from(b0 as u64, b1 as u64, lim);
        out.push(Window {
            uniform: GpuWindow {
                p_base: parts.start as u32,
                b_base: bs.start as u32,
                b_begin: b0,
                b_end: b1,
                g_base: g.start as u32,
                g_begin: chunks.start,
                g_end: chunks.end,
                what: WINDOW_BONDS,
                ..Default::default()
            },
            bound: Some([parts, bs, g]),
            contact: s.contact,
        });
        b0 = b1;
    }
    Ok(out)
}

#[cfg(test)]
mod tests;
