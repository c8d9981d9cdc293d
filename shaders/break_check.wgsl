// Stage 3: every intact bond longer than its rc at the new positions breaks and records
// the step n + 1. Irreversible: only INTACT bonds are examined.

@group(0) @binding(1) var<storage, read> ctrl: array<u32>;
@group(0) @binding(2) var<storage, read> u: array<vec2<f32>>;
@group(0) @binding(5) var<storage, read_write> break_step: array<u32>;
@group(0) @binding(6) var<storage, read> bond_class: array<u32>;
@group(0) @binding(7) var<storage, read> classes: array<BondClass>;
@group(0) @binding(8) var<storage, read> replicas: array<Replica>;
// (p, q, orientation, 0) of every bond.
@group(0) @binding(11) var<storage, read> bonds: array<vec4<u32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let b = gid.x;
    let r = gid.y;
    if (b >= params.n_bonds) {
        return;
    }
    let k = r * params.n_bonds + b;
    if (break_step[k] != INTACT) {
        return;
    }
    let bond = bonds[b];
    let base = r * params.n_particles;
    let d = u[base + bond.y] - u[base + bond.x];
    let c = classes[replicas[r].class_base + bond_class[k]];
    let eps = strain_measure(params.refs[bond.z].xy, d, c.eps0, c.inv_r0sq);
    if (eps > c.eps_c) {
        break_step[k] = ctrl[0] + 1u;
    }
}
