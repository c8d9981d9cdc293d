// The particles a sphere may touch this step, per replica (src/engine/gpu/fcc/spheres.rs):
// each particle whose drifted position lies within the sphere's box (with a margin for
// f32) is listed with its displacement, so the host reads back those instead of the
// whole displacement buffer and computes the contacts in f64 from them, as the CPU does.
// The order of the list is the atomics' (the host sorts it); past the capacity only the
// count goes on (the host then reads every displacement).
//
// near[0]: the sites' steps in units of r0 (row parity x and y, stacking x and y);
// near[1]: the layer spacing / r0, the period along x / r0 (0: rows do not wrap), 1 / r0,
// the capacity per replica; near[2 + r]: replica r's box centre / r0 and half-width / r0
// (w <= 0: no sphere). hits: the replicas' counts, then each replica's `capacity` entries
// of (particle, ux, uy, uz bits).

@group(0) @binding(B_U) var<storage, read> u: array<f32>;
@group(0) @binding(B_NEAR) var<storage, read> near: array<vec4<f32>>;
@group(0) @binding(B_HITS) var<storage, read_write> hits: array<atomic<u32>>;

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let site = site_of(gid);
    let r = site.replica;
    if (r >= params.sizes[2].w) {
        return;
    }
    let b = near[2u + r];
    if (b.w <= 0.0) {
        return;
    }
    let steps = near[0];
    let g = near[1];
    let nx = params.sizes[0].x;
    let ny = params.sizes[0].y;
    let p = site.p;
    let i = f32(p % nx);
    let j = (p / nx) % ny;
    let k = p / (nx * ny);
    let s = f32(k % 3u);
    let w = params.sizes[0].w;
    let ux = u[site.base];
    let uy = u[site.base + w];
    let uz = u[site.base + 2u * w];
    var dx = i + f32(j % 2u) * steps.x + s * steps.z + ux * g.z - b.x;
    let dy = f32(j) * steps.y + s * steps.w + uy * g.z - b.y;
    let dz = f32(k) * g.x + uz * g.z - b.z;
    if (g.y > 0.0) {
        dx = dx - g.y * round(dx / g.y);
    }
    if (abs(dx) < b.w && abs(dy) < b.w && abs(dz) < b.w) {
        let cap = u32(g.w);
        let n = atomicAdd(&hits[r], 1u);
        if (n < cap) {
            let at = params.sizes[2].w + 4u * (r * cap + n);
            atomicStore(&hits[at], p);
            atomicStore(&hits[at + 1u], bitcast<u32>(ux));
            atomicStore(&hits[at + 2u], bitcast<u32>(uy));
            atomicStore(&hits[at + 3u], bitcast<u32>(uz));
        }
    }
}
