// Observation: partial sums, per replica, of |v|^2 and |u|^2 over particles and of the bond
// energy over bonds (broken bonds count only in compression), one per chunk of
// ENERGY_CHUNK consecutive indices i (particle i and bond i). The CPU adds the
// partials in f64.
//
// A windowed batch (src/engine/gpu/windows) adds the particle terms and the bond terms
// of a chunk in separate dispatches, each writing its own components: the sums are the
// same, since each component adds only its own terms.
//
// One invocation per chunk adds its 64 terms by the pairwise tree a 64-wide workgroup
// reduction would use (strides 32, 16, ..., 1), in the same order, but in private memory
// and with no barriers (which are slow on CPU drivers such as lavapipe).

@group(0) @binding(B_U) var<storage, read> u: array<vec2<f32>>;
@group(0) @binding(B_V) var<storage, read> v: array<vec2<f32>>;
@group(0) @binding(B_BREAK_STEP) var<storage, read> break_step: array<u32>;
@group(0) @binding(B_BOND_CLASS) var<storage, read> bond_class: array<u32>;
@group(0) @binding(B_CLASSES) var<storage, read> classes: array<BondClass>;
@group(0) @binding(B_REPLICAS) var<storage, read> replicas: array<Replica>;
@group(0) @binding(B_BONDS) var<storage, read> bonds: array<u32>;
@group(0) @binding(B_PARTIALS) var<storage, read_write> partials: array<vec4<f32>>;

fn term(i: u32, r: u32) -> vec4<f32> {
    // Element x of the bound per-particle arrays is at base + x - win.p_base.
    let base = r * params.n_particles;
    var acc = vec4<f32>(0.0, 0.0, 0.0, 0.0);
    if ((win.what & WINDOW_PARTICLES) != 0u && i >= win.p_begin && i < win.p_end) {
        let vv = v[base + i - win.p_base];
        let uu = u[base + i - win.p_base];
        acc.x = vv.x * vv.x + vv.y * vv.y;
        acc.y = uu.x * uu.x + uu.y * uu.y;
    }
    if ((win.what & WINDOW_BONDS) != 0u && i >= win.b_begin && i < win.b_end) {
        let k = r * params.n_bonds + i - win.b_base;
        // A bond from p in orientation o ends at p's neighbour in slot o.
        let p = bonds[i - win.b_base] & BOND_P_MASK;
        let o = bonds[i - win.b_base] >> BOND_SHIFT;
        let q = slot_neighbour(p, o, (p / params.nx) % 2u);
        let d = u[base + q - win.p_base] - u[base + p - win.p_base];
        let c = classes[replicas[r].class_base + bond_class[k]];
        let eps = strain_measure(params.refs[o].xy, d, c.eps0, c.inv_r0sq);
        if (acts(break_step[k] != INTACT, eps)) {
            acc.z = bond_energy(eps, c.a);
        }
    }
    return acc;
}

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let g = win.g_begin + gid.x;
    let r = gid.y;
    if (g >= win.g_end) {
        return;
    }
    var sums: array<vec4<f32>, ENERGY_CHUNK>;
    for (var li = 0u; li < ENERGY_CHUNK; li = li + 1u) {
        sums[li] = term(g * ENERGY_CHUNK + li, r);
    }
    for (var stride = ENERGY_CHUNK / 2u; stride > 0u; stride = stride / 2u) {
        for (var li = 0u; li < stride; li = li + 1u) {
            sums[li] = sums[li] + sums[li + stride];
        }
    }
    let at = r * params.energy_groups + g - win.g_base;
    if (win.what == (WINDOW_PARTICLES | WINDOW_BONDS)) {
        partials[at] = sums[0];
    } else if (win.what == WINDOW_PARTICLES) {
        partials[at].x = sums[0].x;
        partials[at].y = sums[0].y;
    } else {
        partials[at].z = sums[0].z;
    }
}
