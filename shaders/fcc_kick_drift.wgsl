// The opening half kick and drift of an advance on the FCC engine, per particle, in place:
// v = v + h f, u = u + dt v (the step kernel does the later ones); the loaded particles'
// half-kicked velocity along the load's axis (`params.flags.y`) goes to row 0 of `ext_v` (each row: every replica's loaded
// particles) for the external work, after a stage's grips take their prescribed motion.
// Results go through `fl`, the prelude's flush of subnormals (as the CPU engine's FTZ
// threads).

@group(0) @binding(B_U) var<storage, read_write> u: array<f32>;
@group(0) @binding(B_V) var<storage, read_write> v: array<f32>;
@group(0) @binding(B_F) var<storage, read> f: array<f32>;
@group(0) @binding(B_LOADED) var<storage, read> loaded: array<u32>;
@group(0) @binding(B_EXT_V) var<storage, read_write> ext_v: array<f32>;

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let site = site_of(gid);
    let p = site.p;
    if (site.replica >= params.sizes[2].w) {
        return;
    }
    let w = params.sizes[0].w;
    let base = site.base;
    let h = params.law[0].w;
    let dt = params.law[1].x;
    for (var c = 0u; c < 3u; c++) {
        let at = base + c * w;
        let vc = fl(v[at] + fl(h * f[at]));
        v[at] = vc;
        u[at] = fl(u[at] + fl(dt * vc));
    }
    // A stage's grips where the drift reaches (fcc_grips.wgsl).
    let g = grip_of(p);
    if (g != NO_GRIP) {
        let at = base + step.axis * w;
        u[at] = grip_u(g, site.replica);
        v[at] = grip_v(g);
    }
    let li = loaded[p];
    if (li != 0u) {
        ext_v[loaded_at(site, li)] = v[base + params.flags.y * w];
    }
}
