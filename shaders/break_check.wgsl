// Stage 3 (records): every intact bond longer than its rc at the new positions breaks,
// irreversibly, and records the step n + 1. The test itself is made in the gather
// (gather.wgsl), on the eps the force uses; it marks the bond's slots BROKEN and appends
// the bond (replica * n_bonds + bond) to `break_list`. This kernel, dispatched
// indirectly over that list (no workgroups in a step without breaks), writes the step.
// Entries past this step's count are stale ones of earlier steps (their bonds are
// already recorded, so the INTACT test skips them) or NO_BOND.

@group(0) @binding(B_CTRL) var<storage, read> ctrl: array<u32>;
@group(0) @binding(B_BREAK_STEP) var<storage, read_write> break_step: array<u32>;
@group(0) @binding(B_BREAK_LIST) var<storage, read> break_list: array<u32>;

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    for (var e = gid.x; e < arrayLength(&break_list); e = e + MAX_BREAK_GROUPS * WG) {
        let k = break_list[e];
        if (k == NO_BOND) {
            continue;
        }
        // A windowed batch runs this once per window of bonds, each on its own.
        let b = k % params.n_bonds;
        if (b >= win.b_begin && b < win.b_end && break_step[k - win.b_base] == INTACT) {
            break_step[k - win.b_base] = ctrl[0] + 1u;
        }
    }
}
