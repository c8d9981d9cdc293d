// An observation of the FCC engine on the device (src/engine/fcc/observation.rs): per
// replica and chunk of OBSERVE_CHUNK consecutive particles, the sums of |v|^2 and of the
// energy of the bonds each particle holds (its forward slots), and the chunk's broken
// bonds by class kind and orientation, in one record of OBSERVE_WORDS words. The host adds
// the records up in f64, so an observation reads back a few numbers per 64 particles
// instead of every array. Each term is the CPU's arithmetic, through `fl`; the terms of a
// chunk are added by the tree of a 64-wide reduction (strides 32, ..., 1) in private
// memory, as the CPU engines add them.

@group(0) @binding(B_U) var<storage, read> u: array<f32>;
@group(0) @binding(B_V) var<storage, read> v: array<f32>;
@group(0) @binding(B_LIMIT) var<storage, read> limit: array<f32>;
@group(0) @binding(B_STATE) var<storage, read> state: array<u32>;
// Per replica, one bit per limit (32 to a word): set where the bond is of a boundary class.
@group(0) @binding(B_BOUNDARY) var<storage, read> boundary: array<u32>;
@group(0) @binding(B_RECORDS) var<storage, read_write> records: array<u32>;

// The counts of one chunk: total, matrix, boundary, then the three in-plane orientations
// (as model::BrokenCounts::counters).
struct Tally {
    c: array<u32, 6>,
}

// Particle p's terms (|v|^2, the energy of its bonds), its broken bonds added to `t`.
fn terms(p: u32, r: u32, t: ptr<function, Tally>) -> vec2<f32> {
    let site = site_at(p, r);
    let w = params.sizes[0].w;
    let base = site.base;
    let vx = v[base];
    let vy = v[base + w];
    let vz = v[base + 2u * w];
    let k = fl(fl(fl(vx * vx) + fl(vy * vy)) + fl(vz * vz));
    let ux = u[base];
    let uy = u[base + w];
    let uz = u[base + 2u * w];
    let lim_base = limit_base(site);
    // The replica's share of the boundary bits starts at a word.
    let words = (params.sizes[2].z + 31u) / 32u;
    let own = limit_index(site) - r * params.sizes[2].z;
    var e = 0.0;
    for (var fw = 0u; fw < 6u; fw++) {
        let at = lim_base + fw * w;
        let l = limit[at];
        // Where the block ends (l = ABSENT) the slot holds no bond.
        if (l < 0.0) {
            continue;
        }
        let s = FORWARD_SLOTS[fw];
        let o = offset(site.kind, s);
        let q = u32(i32(base) + o + seam_shift(site, o));
        let d = vec3<f32>(fl(u[q] - ux), fl(u[q + w] - uy), fl(u[q + 2u * w] - uz));
        let eps = strain_measure3(params.vectors[s].xyz, d, params.law[0].y, params.law[0].z);
        // A broken bond (limit 0) holds energy in compression only.
        if (!(l == 0.0 && eps > 0.0)) {
            e = fl(e + bond_energy(eps, params.law[1].y));
        }
        let st = state[at];
        if (st != INTACT && st != PREBROKEN) {
            let bit = own + fw * w;
            let gb = (boundary[r * words + bit / 32u] >> (bit % 32u)) & 1u;
            (*t).c[0] += 1u;
            (*t).c[1u + gb] += 1u;
            let orientation = ORIENTATION[fw];
            if (orientation < 3u) {
                (*t).c[3u + orientation] += 1u;
            }
        }
    }
    return vec2<f32>(k, e);
}

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let n = params.sizes[1].y;
    let chunks = (n + OBSERVE_CHUNK - 1u) / OBSERVE_CHUNK;
    // The window's chunks (as replica * chunks + g).
    let all = win.g_begin + gid.x + gid.y * groups.x * WG;
    if (all >= win.g_end) {
        return;
    }
    let r = all / chunks;
    let g = all % chunks;
    var t: Tally;
    var sums: array<vec2<f32>, OBSERVE_CHUNK>;
    for (var li = 0u; li < OBSERVE_CHUNK; li++) {
        let p = g * OBSERVE_CHUNK + li;
        if (p < n) {
            sums[li] = terms(p, r, &t);
        } else {
            sums[li] = vec2<f32>(0.0, 0.0);
        }
    }
    for (var stride = OBSERVE_CHUNK / 2u; stride > 0u; stride = stride / 2u) {
        for (var li = 0u; li < stride; li++) {
            sums[li] = vec2<f32>(fl(sums[li].x + sums[li + stride].x), fl(sums[li].y + sums[li + stride].y));
        }
    }
    let at = all * OBSERVE_WORDS;
    records[at] = bitcast<u32>(sums[0].x);
    records[at + 1u] = bitcast<u32>(sums[0].y);
    for (var c = 0u; c < 6u; c++) {
        records[at + 2u + c] = t.c[c];
    }
}
