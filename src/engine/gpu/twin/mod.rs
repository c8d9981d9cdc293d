//! The CPU twin of the GPU engine: every kernel of `shaders/` as a Rust function of the
//! same name, over the same packed buffers ([`Packed`]), run one invocation after another
//! in the order of the step (as vello keeps a CPU twin of each of its shaders). A change to
//! the GPU step can so be checked against [`crate::engine::cpu::CpuEngine`] on any machine,
//! without an adapter; on one, the twin's buffers can be compared with the GPU's.
//!
//! Each function follows its WGSL line by line, in f32, with the bond law of
//! [`crate::model::bond_law`] and the rule of [`crate::model::breaks::acts`], in the one
//! window over everything of a batch that fits one binding (bases 0; windowed batches are
//! tested against that on the device, `tests/gpu_windows.rs`).

mod energy;
mod grips;

pub use self::energy::energy;
pub use self::grips::grip_sum;
use self::grips::{damp, drive, grip_index, grip_slot, hold_grip};
use super::layout::{
    GpuReplica, Params, BOND_SHIFT, BREAK_COUNT, BROKEN, CLASS_MASK, COUNTS_PER_REPLICA,
    DRIVE_DAMPING, DRIVE_RESET, FIELD_BITS, FIELD_MASK, MAX_BREAK_GROUPS, NO_GRIP, ODD_ROW_BIT,
    PRESENT, WORKGROUP,
};
use super::packing::Packed;
use super::patches::ext_rows;
use crate::lattice::{slot_offset, NO_BOND, SLOT_STEPS};
use crate::model::bond_law::{force_coefficient, strain_measure};
use crate::model::breaks::acts;
use crate::model::held::Held;
use crate::model::{BrokenCounts, INTACT};

/// A batch's buffers on the host, laid out as on the GPU.
#[derive(Clone, Debug)]
pub struct TwinBuffers {
    /// The packed tables (params, replicas, classes, laws, slot states, bond classes, break
    /// states, slots, bonds), updated in place as on the GPU.
    pub packed: Packed,
    /// Step counter.
    pub ctrl: u32,
    /// Displacements; the state at step n is in `u[n % 2]`.
    pub u: [Vec<[f32; 2]>; 2],
    /// Velocities.
    pub v: Vec<[f32; 2]>,
    /// Half-kicked velocities.
    pub v_half: Vec<[f32; 2]>,
    /// Impacted particles' `v_y` per recorded step.
    pub ext_v: Vec<f32>,
    /// Broken-bond counters.
    pub counts: Vec<u32>,
    /// Energy partial sums.
    pub partials: Vec<[f32; 4]>,
    /// Indirect dispatch of the break check and the break list's length.
    pub break_args: [u32; 4],
    /// This step's new breaks.
    pub break_list: Vec<u32>,
    /// Grip particles' displacement where their stage started.
    pub grip_start: Vec<f32>,
    /// Grip particles' force at this step.
    pub grip_force: Vec<f32>,
    /// The grips' pull and power per step.
    pub grip_record: Vec<[f32; 2]>,
    /// A projectile's contact forces this step (empty without one).
    pub contact: Vec<[f32; 4]>,
}

fn pulse(b: &TwinBuffers, r: u32, n: u32) -> f32 {
    let q = &b.packed.params;
    if n < q.pulse_len {
        return b.packed.pulse[(r * q.pulse_len + n) as usize];
    }
    0.0
}

fn patch_index(p: u32, first: u32, width: u32, stride: u32) -> u32 {
    if p < first {
        return width;
    }
    let d = p - first;
    if stride == 1 {
        return d.min(width);
    }
    if !d.is_multiple_of(stride) {
        return width;
    }
    (d / stride).min(width)
}

fn load_index(q: &Params, p: u32) -> u32 {
    patch_index(p, q.impact_first, q.impact_width, q.impact_stride)
}

fn along_load(q: &Params, x: [f32; 2]) -> f32 {
    q.impact_sign * x[q.impact_axis as usize]
}

fn record_load_velocity(b: &mut TwinBuffers, p: u32, r: u32, n: u32, v: [f32; 2]) {
    let q = &b.packed.params;
    let k = load_index(q, p);
    if k < q.impact_width && n < q.ext_steps {
        let at = (n * q.n_replicas + r) * q.ext_width + k;
        b.ext_v[at as usize] = along_load(q, v);
    }
    if n == q.next_at {
        let j = patch_index(p, q.next_first, q.next_width, q.next_stride);
        if j < q.next_width {
            let row = q.ext_steps + q.next_row;
            let at = (row * q.n_replicas + r) * q.ext_width + j;
            b.ext_v[at as usize] = q.next_sign * v[q.next_axis as usize];
        }
    }
}

fn is_held(q: &Params, p: u32) -> bool {
    let (i, j) = (p % q.nx, p / q.nx);
    (q.held & Held::TOP != 0 && j == 0)
        || (q.held & Held::BOTTOM != 0 && j + 1 == q.ny)
        || (q.held & Held::LEFT != 0 && i == 0)
        || (q.held & Held::RIGHT != 0 && i + 1 == q.nx)
}

fn slot_neighbour(q: &Params, p: u32, s: u32, odd: bool) -> u32 {
    let nb = (p as i64 + slot_offset(s as usize, q.nx as usize, odd)) as u32;
    if q.periodic == 0 {
        return nb;
    }
    let st = SLOT_STEPS[s as usize];
    let dc = st.columns + (st.odd_shift && odd) as i64;
    let i = p % q.nx;
    if i == 0 && dc < 0 {
        nb.wrapping_add(q.nx)
    } else if i + 1 == q.nx && dc > 0 {
        nb.wrapping_sub(q.nx)
    } else {
        nb
    }
}

fn on_seam(q: &Params, p: u32) -> bool {
    q.periodic != 0 && p % q.nx + 1 == q.nx
}

fn field_of(w: u32, s: u32) -> u32 {
    (w >> (FIELD_BITS * (s % 3))) & FIELD_MASK
}

/// `kick_drift.wgsl`: stages 1-2 of the first step and of a later tension stage's,
/// reading `u[cur]` and the force in `v_half`.
pub fn kick_drift(b: &mut TwinBuffers, cur: usize) {
    let q = b.packed.params;
    let n = b.ctrl;
    for r in 0..q.n_replicas {
        for p in 0..q.n_particles {
            let i = (r * q.n_particles + p) as usize;
            let f = b.v_half[i];
            let mut vi = [
                b.v[i][0] + q.half_dt_over_m * f[0],
                b.v[i][1] + q.half_dt_over_m * f[1],
            ];
            if is_held(&q, p) {
                vi = [0.0; 2];
            }
            record_load_velocity(b, p, r, n, vi);
            let up = b.u[cur][i];
            let un = [up[0] + q.dt * vi[0], up[1] + q.dt * vi[1]];
            let (v, u) = hold_grip(b, p, r, n + 1, vi, un);
            b.v_half[i] = v;
            b.u[1 - cur][i] = u;
        }
    }
}

/// `gather.wgsl` (either variant: they compute the same): one step on the drifted
/// displacements in `u[cur]`, drifting into `u[1 - cur]`.
pub fn gather(b: &mut TwinBuffers, cur: usize) {
    let q = b.packed.params;
    let step = b.ctrl;
    for r in 0..q.n_replicas {
        let rep: GpuReplica = b.packed.replicas[r as usize];
        for p in 0..q.n_particles {
            let i = (r * q.n_particles + p) as usize;
            let up = b.u[cur][i];
            let w = b.packed.slot_state[i];
            let odd = (w[0] >> ODD_ROW_BIT) & 1;
            let mut acc = [0.0f32; 2];
            let mut fields = [0u32; 6];
            let order = if on_seam(&q, p) {
                [4u32, 5, 3, 0, 1, 2]
            } else {
                [4u32, 5, 0, 3, 1, 2]
            };
            for (k, s) in order.into_iter().enumerate() {
                let field = field_of(w[(s / 3) as usize], s);
                let at = Slot {
                    p,
                    r,
                    s,
                    odd: odd == 1,
                    class_base: rep.class_base,
                };
                let (force, out) = slot_force(b, cur, at, field, up);
                acc = if k == 0 {
                    force
                } else {
                    [acc[0] + force[0], acc[1] + force[1]]
                };
                fields[s as usize] = out;
            }
            let nw = [
                fields[0]
                    | (fields[1] << FIELD_BITS)
                    | (fields[2] << (2 * FIELD_BITS))
                    | (odd << ODD_ROW_BIT),
                fields[3] | (fields[4] << FIELD_BITS) | (fields[5] << (2 * FIELD_BITS)),
            ];
            b.packed.slot_state[i] = nw;
            if load_index(&q, p) < q.impact_width {
                acc[q.impact_axis as usize] += q.impact_sign * pulse(b, r, step + 1);
            }
            if q.contact != 0 {
                let c = b.contact[i];
                if c[2] != 0.0 {
                    acc = [acc[0] + c[0], acc[1] + c[1]];
                }
            }
            let h = q.half_dt_over_m;
            let m = step + 1;
            let dm = drive(b, r, m);
            let km = grip_index(&q, p, &dm);
            if km != NO_GRIP {
                b.grip_force[(r * q.grip_stride + km) as usize] = acc[dm.axis as usize];
            }
            let mut v1 = [b.v_half[i][0] + h * acc[0], b.v_half[i][1] + h * acc[1]];
            if is_held(&q, p) {
                v1 = [0.0; 2];
            }
            if dm.flags & DRIVE_DAMPING != 0 {
                v1 = damp(b, v1, p, &dm);
            }
            if km != NO_GRIP {
                v1[dm.axis as usize] = dm.grip_v[grip_slot(&q, km, &dm)];
            }
            b.v[i] = v1;
            if drive(b, r, m + 1).flags & DRIVE_RESET != 0 {
                b.v_half[i] = acc;
                continue;
            }
            let mut vh = [v1[0] + h * acc[0], v1[1] + h * acc[1]];
            if is_held(&q, p) {
                vh = [0.0; 2];
            }
            record_load_velocity(b, p, r, m, vh);
            let un = [up[0] + q.dt * vh[0], up[1] + q.dt * vh[1]];
            let (v, u) = hold_grip(b, p, r, m + 1, vh, un);
            b.v_half[i] = v;
            b.u[1 - cur][i] = u;
        }
    }
}

/// Slot `s` of particle `p` (on an odd row or not) of replica `r`, whose classes start at
/// `class_base`.
#[derive(Clone, Copy)]
struct Slot {
    p: u32,
    r: u32,
    s: u32,
    odd: bool,
    class_base: u32,
}

/// The force of a slot, on the displacements `u[cur]`, and the slot's new field
/// (`slot_force` in `gather.wgsl`), appending a new break to the break list.
fn slot_force(
    b: &mut TwinBuffers,
    cur: usize,
    at: Slot,
    field: u32,
    up: [f32; 2],
) -> ([f32; 2], u32) {
    let Slot {
        p,
        r,
        s,
        odd,
        class_base,
    } = at;
    if field & PRESENT == 0 {
        return ([0.0, 0.0], field);
    }
    let q = b.packed.params;
    let base = r * q.n_particles;
    let nb = slot_neighbour(&q, p, s, odd);
    let un = b.u[cur][(base + nb) as usize];
    let d = [un[0] - up[0], un[1] - up[1]];
    let law = b.packed.laws[(class_base + (field & CLASS_MASK)) as usize];
    let rv = q.refs[s as usize];
    let eps = strain_measure(rv[0], rv[1], d[0], d[1], law[2], law[1]);
    let mut coef = force_coefficient(eps, law[0]);
    let mut out = field;
    if field & BROKEN == 0 && eps > law[3] {
        out = field | BROKEN;
        if s < 3 {
            let at = b.break_args[BREAK_COUNT as usize];
            b.break_args[BREAK_COUNT as usize] += 1;
            b.break_list[at as usize] = r * q.n_bonds + b.packed.slots[(p * 3 + s) as usize];
            b.break_args[0] = b.break_args[0].max((at / WORKGROUP + 1).min(MAX_BREAK_GROUPS));
        }
    }
    if !acts(out & BROKEN != 0, eps) {
        coef = 0.0;
    }
    ([coef * (rv[0] + d[0]), coef * (rv[1] + d[1])], out)
}

/// The entries of the break list the indirect dispatch covers, in invocation order.
fn break_entries(b: &TwinBuffers) -> Vec<usize> {
    let len = b.break_list.len();
    let invocations = (b.break_args[0] * WORKGROUP) as usize;
    let stride = (MAX_BREAK_GROUPS * WORKGROUP) as usize;
    (0..invocations.min(len))
        .flat_map(|g| (g..len).step_by(stride))
        .collect()
}

/// `break_check.wgsl`: records the step of this step's new breaks.
pub fn break_check(b: &mut TwinBuffers) {
    for e in break_entries(b) {
        let k = b.break_list[e];
        if k != NO_BOND && b.packed.break_step[k as usize] == INTACT {
            b.packed.break_step[k as usize] = b.ctrl + 1;
        }
    }
}

/// `count_broken.wgsl`: adds this step's new breaks to the counters.
pub fn count_broken(b: &mut TwinBuffers) {
    let q = b.packed.params;
    for e in break_entries(b) {
        let k = b.break_list[e];
        if k != NO_BOND && b.packed.break_step[k as usize] == b.ctrl + 1 {
            let r = k / q.n_bonds;
            let bond = k - r * q.n_bonds;
            let base = (r * COUNTS_PER_REPLICA) as usize;
            let class = b.packed.replicas[r as usize].class_base + b.packed.bond_class[k as usize];
            let kind = b.packed.classes[class as usize].kind;
            b.counts[base + BrokenCounts::TOTAL] += 1;
            b.counts[base + BrokenCounts::KIND + kind.min(1) as usize] += 1;
            let o = (b.packed.bonds[bond as usize] >> BOND_SHIFT) as usize;
            b.counts[base + BrokenCounts::ORIENTATION + o] += 1;
        }
    }
}

/// `advance_step.wgsl`: the step counter, and the break list emptied.
pub fn advance_step(b: &mut TwinBuffers) {
    b.ctrl += 1;
    b.break_args[0] = 0;
    b.break_args[BREAK_COUNT as usize] = 0;
}

impl TwinBuffers {
    /// The buffers of `packed` at step 0, before the first drift.
    pub fn new(packed: Packed) -> Self {
        let q = packed.params;
        let rn = (q.n_replicas * q.n_particles) as usize;
        let r = q.n_replicas as usize;
        TwinBuffers {
            ctrl: 0,
            u: [vec![[0.0; 2]; rn], vec![[0.0; 2]; rn]],
            v_half: vec![[0.0; 2]; rn],
            ext_v: vec![
                0.0;
                (ext_rows(q.ext_steps, &packed.segments) * q.n_replicas * q.ext_width)
                    as usize
            ],
            counts: vec![0; r * COUNTS_PER_REPLICA as usize],
            partials: vec![[0.0; 4]; r * q.energy_groups as usize],
            break_args: [0, 1, 1, 0],
            break_list: vec![NO_BOND; packed.break_step.len()],
            grip_start: vec![0.0; r * q.grip_stride as usize],
            grip_force: vec![0.0; r * q.grip_stride as usize],
            grip_record: vec![[0.0; 2]; r * q.grip_steps as usize],
            contact: vec![[0.0; 4]; rn * q.contact as usize],
            v: packed.v0.clone(),
            packed,
        }
    }

    /// One step n -> n + 1, the kernels in the GPU batch's order.
    pub fn step(&mut self) {
        let cur = ((self.ctrl + 1) % 2) as usize;
        gather(self, cur);
        if self.packed.params.grip_stride > 0 {
            grip_sum(self);
        }
        break_check(self);
        count_broken(self);
        advance_step(self);
    }
}

mod batch;
pub use self::batch::{TwinBatch, TwinEngine};
