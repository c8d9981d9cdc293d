// One step of the FCC engine's fused step (src/engine/fcc/fused), per particle: the
// forces of its 12 slots in slot order on the displacements of the step (`u`), the break
// test of the bonds it holds (its forward slots), the load, the closing half kick and,
// where the step drifts on, the next half kick and the drift to `u_next`; a stage's
// damping between the kicks and its grips after them (fcc_grips.wgsl). Bit for bit the
// CPU's arithmetic: the same terms in the same order, nothing fused. A bond seen from its
// other end has the exact negative vector and difference, so both ends compute the same
// strain and force; the end that holds the bond writes its limit for the next step
// (`limit_next`; 0 once broken) and its break step, so every invocation reads the limits
// of the step and writes only its own. Replicas lie one after another in every buffer
// (their loads, one per step of the submission, after `loaded`'s entries). Every
// arithmetic result goes through `fl` (the prelude's flush of subnormal results, as the
// CPU engine's FTZ threads do).

@group(0) @binding(B_U) var<storage, read> u: array<f32>;
@group(0) @binding(B_U_NEXT) var<storage, read_write> u_next: array<f32>;
@group(0) @binding(B_V) var<storage, read_write> v: array<f32>;
@group(0) @binding(B_F) var<storage, read_write> f: array<f32>;
@group(0) @binding(B_LIMIT) var<storage, read> limit: array<f32>;
@group(0) @binding(B_LIMIT_NEXT) var<storage, read_write> limit_next: array<f32>;
@group(0) @binding(B_STATE) var<storage, read_write> state: array<u32>;
@group(0) @binding(B_LOADED) var<storage, read> loaded: array<u32>;
@group(0) @binding(B_EXT_V) var<storage, read_write> ext_v: array<f32>;
// Per step of the submission, replica and grip: the grip's force along the axis.
@group(0) @binding(B_GRIP_FORCE) var<storage, read_write> grip_force: array<f32>;
// Per replica and particle: a sphere's contact force this step (w = 1 where it touches),
// which the host computed at the drifted displacements, as the CPU does.
@group(0) @binding(B_CONTACT) var<storage, read> contact: array<vec4<f32>>;

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let site = site_of(gid);
    let p = site.p;
    if (site.replica >= params.sizes[2].w) {
        return;
    }
    let w = params.sizes[0].w;
    let base = site.base;
    let lim_base = limit_base(site);
    let kind = site.kind;
    let eps0 = params.law[0].y;
    let inv_r0sq = params.law[0].z;
    let k12 = params.law[0].x;
    let ux = u[base];
    let uy = u[base + w];
    let uz = u[base + 2u * w];
    var fx = 0.0;
    var fy = 0.0;
    var fz = 0.0;
    var broke = 0u;
    for (var s = 0u; s < 12u; s++) {
        let o = offset(kind, s);
        // Across the seam of wrapping rows, the partner's image one period over.
        let shift = seam_shift(site, o);
        let q = u32(i32(base) + o + shift);
        let d = vec3<f32>(fl(u[q] - ux), fl(u[q + w] - uy), fl(u[q + 2u * w] - uz));
        // A bond's limit is its holder's: this site's own for a forward slot, else the
        // partner's (across the seam too).
        let own = FORWARD[s] < 6u;
        let l = limit[u32(i32(lim_base) + offset(kind, 12u + s) + select(shift, 0, own))];
        let r = params.vectors[s].xyz;
        let eps = strain_measure3(r, d, eps0, inv_r0sq);
        let coef = force_coefficient(eps, k12);
        let kk = select(coef, 0.0, eps > l);
        // Where the block ends (l = ABSENT) nothing is added, as the CPU skips the slot.
        if (l >= 0.0) {
            fx = fl(fx + fl(kk * fl(r.x + d.x)));
            fy = fl(fy + fl(kk * fl(r.y + d.y)));
            fz = fl(fz + fl(kk * fl(r.z + d.z)));
        }
        let fwd = FORWARD[s];
        if (fwd < 6u && eps > l && l > 0.0) {
            broke = broke | (1u << fwd);
        }
    }
    for (var fw = 0u; fw < 6u; fw++) {
        let at = lim_base + fw * w;
        let now = ((broke >> fw) & 1u) == 1u;
        limit_next[at] = select(limit[at], 0.0, now);
        if (now) {
            state[at] = step.next;
        }
    }
    // The replica's load at this step, after the block's entries of `loaded`.
    let li = loaded[p];
    let entry = (step.ext_row - 1u) * params.sizes[2].w + site.replica;
    let load_at = params.sizes[1].y + LOAD_WORDS * entry;
    // Along the load's axis: z on a layer, x on a side (`params.flags.y`).
    let along_x = params.flags.y == 0u;
    if (li != 0u && loaded[load_at + 1u] != 0u) {
        let load = bitcast<f32>(loaded[load_at]);
        if (along_x) {
            fx = fl(fx + load);
        } else {
            fz = fl(fz + load);
        }
    }
    // A sphere's contact, after the load (the CPU's order).
    if (params.flags.w != 0u) {
        let cf = contact[site.replica * params.sizes[1].y + p - win.c_base];
        if (cf.w != 0.0) {
            fx = fl(fx + cf.x);
            fy = fl(fy + cf.y);
            fz = fl(fz + cf.z);
        }
    }
    // A particle of a fixed face feels no force: at rest from the start, it never moves.
    let held = params.flags.x;
    let i = site.col - PAD;
    let k = site.row / params.sizes[1].x - PAD_JK;
    let on_face = ((held & HELD_TOP) != 0u && k == 0u)
        || ((held & HELD_BOTTOM) != 0u && k + 1u == params.sizes[0].z)
        || ((held & HELD_LEFT) != 0u && i == 0u)
        || ((held & HELD_RIGHT) != 0u && i + 1u == params.sizes[0].x);
    if (on_face) {
        fx = 0.0;
        fy = 0.0;
        fz = 0.0;
    }
    // The grips' forces along the axis, for their pull and power (the host adds them up).
    let g = grip_of(p);
    if (g != NO_GRIP) {
        let rec = ((step.ext_row - 1u) * params.sizes[2].w + site.replica) * step.n_grips + g;
        grip_force[rec] = vec3<f32>(fx, fy, fz)[step.axis];
    }
    let h = params.law[0].w;
    let dt = params.law[1].x;
    var vv = vec3<f32>(
        fl(v[base] + fl(h * fx)),
        fl(v[base + w] + fl(h * fy)),
        fl(v[base + 2u * w] + fl(h * fz)),
    );
    if (step.damping != 0.0) {
        vv = damp(vv, p);
    }
    if (step.drift != 0u) {
        vv = vec3<f32>(fl(vv.x + fl(h * fx)), fl(vv.y + fl(h * fy)), fl(vv.z + fl(h * fz)));
        var un = vec3<f32>(fl(ux + fl(dt * vv.x)), fl(uy + fl(dt * vv.y)), fl(uz + fl(dt * vv.z)));
        if (g != NO_GRIP) {
            un[step.axis] = grip_u(g, site.replica);
            vv[step.axis] = grip_v(g);
        }
        u_next[base] = un.x;
        u_next[base + w] = un.y;
        u_next[base + 2u * w] = un.z;
        if (li != 0u) {
            ext_v[step.ext_row * params.sizes[1].z * params.sizes[2].w + loaded_at(site, li)] = select(vv.z, vv.x, along_x);
        }
    } else {
        u_next[base] = ux;
        u_next[base + w] = uy;
        u_next[base + 2u * w] = uz;
        if (g != NO_GRIP) {
            vv[step.axis] = grip_v(g);
        }
    }
    v[base] = vv.x;
    v[base + w] = vv.y;
    v[base + 2u * w] = vv.z;
    f[base] = fx;
    f[base + w] = fy;
    f[base + 2u * w] = fz;
}
