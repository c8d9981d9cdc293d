// Observation: bonds broken during the run, by class kind and orientation, per replica,
// with u32 atomics (order-independent, so deterministic). `counts` is cleared before.

@group(0) @binding(5) var<storage, read> break_step: array<u32>;
@group(0) @binding(6) var<storage, read> bond_class: array<u32>;
@group(0) @binding(7) var<storage, read> classes: array<BondClass>;
@group(0) @binding(8) var<storage, read> replicas: array<Replica>;
@group(0) @binding(11) var<storage, read> bonds: array<vec4<u32>>;
@group(0) @binding(13) var<storage, read_write> counts: array<atomic<u32>>;

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let b = gid.x;
    let r = gid.y;
    if (b >= params.n_bonds) {
        return;
    }
    let k = r * params.n_bonds + b;
    let s = break_step[k];
    if (s == INTACT || s == PREBROKEN) {
        return;
    }
    let base = r * COUNTS_PER_REPLICA;
    let kind = classes[replicas[r].class_base + bond_class[k]].kind;
    atomicAdd(&counts[base], 1u);
    atomicAdd(&counts[base + 1u + min(kind, 1u)], 1u);
    atomicAdd(&counts[base + 3u + bonds[b].z], 1u);
}
