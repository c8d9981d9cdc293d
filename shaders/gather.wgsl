// Stages 4-5: bond forces gathered per particle over its 6 slots (no atomics, fixed
// order), the external force at t_{n+1}, then the second half kick v += h f.
//
// Slots are summed in the order 4, 5, 0, 3, 1, 2: the order in which the CPU engine's bond
// runs reach a particle, so the sums agree with the CPU term by term. For a slot s >= 3
// the reference vector and the displacement difference are the exact negatives of the
// bond's own, so eps is bitwise the bond's and the force its exact negative.

@group(0) @binding(1) var<storage, read> ctrl: array<u32>;
@group(0) @binding(2) var<storage, read> u: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> v: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read_write> f: array<vec2<f32>>;
@group(0) @binding(5) var<storage, read> break_step: array<u32>;
@group(0) @binding(6) var<storage, read> bond_class: array<u32>;
@group(0) @binding(7) var<storage, read> classes: array<BondClass>;
@group(0) @binding(8) var<storage, read> replicas: array<Replica>;
@group(0) @binding(9) var<storage, read> slots: array<u32>;
@group(0) @binding(10) var<storage, read> neighbours: array<u32>;

fn slot_force(p: u32, r: u32, s: u32, up: vec2<f32>) -> vec2<f32> {
    let b = slots[p * 6u + s];
    if (b == NO_BOND) {
        return vec2<f32>(0.0, 0.0);
    }
    let q = neighbours[p * 6u + s];
    let d = u[r * params.n_particles + q] - up;
    let k = r * params.n_bonds + b;
    let c = classes[replicas[r].class_base + bond_class[k]];
    let rv = params.refs[s].xy;
    let eps = strain_measure(rv, d, c.eps0, c.inv_r0sq);
    var coef = force_coefficient(eps, c.k12);
    // A broken bond only resists compression.
    if (break_step[k] != INTACT && eps > 0.0) {
        coef = 0.0;
    }
    return coef * (rv + d);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = gid.x;
    let r = gid.y;
    if (p >= params.n_particles) {
        return;
    }
    let i = r * params.n_particles + p;
    let up = u[i];
    var acc = slot_force(p, r, 4u, up);
    acc = acc + slot_force(p, r, 5u, up);
    acc = acc + slot_force(p, r, 0u, up);
    acc = acc + slot_force(p, r, 3u, up);
    acc = acc + slot_force(p, r, 1u, up);
    acc = acc + slot_force(p, r, 2u, up);
    if (is_impacted(p)) {
        acc.y = acc.y + pulse(replicas[r].f_max, ctrl[0] + 1u);
    }
    f[i] = acc;
    v[i] = v[i] + params.half_dt_over_m * acc;
}
