// Stage 3 (records): every intact bond longer than its rc at the new positions breaks,
// irreversibly, and records the step n + 1. The test itself is made in the gather
// (gather.wgsl), on the eps the force uses, which marks the bond's slots BROKEN and its
// slot on particle p (slots 0..2) NEW; this kernel, one invocation per particle, writes
// the step of each NEW slot's bond into break_step and clears NEW. A particle with no NEW
// slot (almost all, almost always) costs one load.

@group(0) @binding(1) var<storage, read> ctrl: array<u32>;
@group(0) @binding(5) var<storage, read_write> break_step: array<u32>;
@group(0) @binding(9) var<storage, read> slots: array<u32>;
@group(0) @binding(15) var<storage, read_write> slot_state: array<vec2<u32>>;

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = gid.x;
    let r = gid.y;
    if (p >= params.n_particles) {
        return;
    }
    let i = r * params.n_particles + p;
    let w = slot_state[i].x;
    if ((w & NEW_ANY) == 0u) {
        return;
    }
    for (var s = 0u; s < 3u; s = s + 1u) {
        if (((w >> (FIELD_BITS * s)) & NEW) != 0u) {
            break_step[r * params.n_bonds + slots[p * 6u + s]] = ctrl[0] + 1u;
        }
    }
    slot_state[i].x = w & ~NEW_ANY;
}
