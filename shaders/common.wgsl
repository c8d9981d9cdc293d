// Shared definitions of the GPU engine's kernels; concatenated in front of every kernel
// at pipeline creation (see src/engine/gpu/kernels.rs). The bond law is the one of
// src/model/bond_law.rs, term for term.

const INTACT: u32 = 0xffffffffu;
const PREBROKEN: u32 = 0u;
const NO_BOND: u32 = 0xffffffffu;

// Slot states: per replica, per particle, a vec2<u32> of three 10-bit fields, slots 0..2
// in .x and 3..5 in .y (field of slot s at bit 10 (s % 3)): class index in bits 0-7,
// BROKEN, PRESENT (the slot has a bond); bit 30 of .x: the particle's row is odd.
const FIELD_BITS: u32 = 10u;
const FIELD_MASK: u32 = 0x3ffu;
const CLASS_MASK: u32 = 0xffu;
const BROKEN: u32 = 0x100u;
const PRESENT: u32 = 0x200u;
const ODD_ROW_BIT: u32 = 30u;

// `break_args`: the break check's indirect dispatch (x, y, z) and, at index 3, the length
// of `break_list` in this step.
const BREAK_COUNT: u32 = 3u;
// Largest indirect dispatch over the break list (the WebGPU minimum of
// max_compute_workgroups_per_dimension); past it, invocations stride through the list.
const MAX_BREAK_GROUPS: u32 = 65535u;

// Counters per replica in the `counts` buffer: total, matrix, gb, by orientation (3), pad.
const COUNTS_PER_REPLICA: u32 = 8u;

struct Params {
    n_particles: u32,
    n_bonds: u32,
    n_replicas: u32,
    impact_first: u32,
    impact_width: u32,
    rise: u32,
    fall: u32,
    // Steps whose impact-particle velocities are recorded for the external work.
    ext_steps: u32,
    half_dt_over_m: f32,
    dt: f32,
    // Workgroups per replica of the energy kernel.
    energy_groups: u32,
    // Particles per row.
    nx: u32,
    // Reference vector of slot s (60 s degrees) in .xy; slots 3..5 are exact negatives of 0..2.
    refs: array<vec4<f32>, 6>,
}

struct Replica {
    f_max: f32,
    class_base: u32,
    _p0: u32,
    _p1: u32,
}

struct BondClass {
    k12: f32,
    inv_r0sq: f32,
    eps0: f32,
    eps_c: f32,
    a: f32,
    // 0 = matrix, 1 = boundary.
    kind: u32,
    _p0: u32,
    _p1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;

// eps = (|ref + du|^2 - r0^2) / r0^2, as bond_law::strain_measure.
fn strain_measure(r: vec2<f32>, d: vec2<f32>, eps0: f32, inv_r0sq: f32) -> f32 {
    return eps0 + (2.0 * (r.x * d.x + r.y * d.y) + d.x * d.x + d.y * d.y) * inv_r0sq;
}

fn sixth_power_excess(eps: f32) -> f32 {
    return eps * (3.0 + eps * (3.0 + eps));
}

// F_p = c (ref + du), as bond_law::force_coefficient.
fn force_coefficient(eps: f32, k12: f32) -> f32 {
    let g = sixth_power_excess(eps);
    let q = 1.0 + g;
    return k12 * g / (q * q * (1.0 + eps));
}

fn bond_energy(eps: f32, a: f32) -> f32 {
    let g = sixth_power_excess(eps);
    let x = g / (1.0 + g);
    return a * x * x;
}

// Triangular pulse of model/impact.rs at step n.
fn pulse(f_max: f32, n: u32) -> f32 {
    let r = params.rise;
    let f = params.fall;
    if (n <= r) {
        if (r == 0u) {
            return f_max;
        }
        return f_max * f32(n) / f32(r);
    }
    // n - r, not r + f, which can overflow (as in model/impact.rs).
    if (n - r < f) {
        return f_max * f32(f - (n - r)) / f32(f);
    }
    return 0.0;
}

fn is_impacted(p: u32) -> bool {
    return p >= params.impact_first && p < params.impact_first + params.impact_width;
}
