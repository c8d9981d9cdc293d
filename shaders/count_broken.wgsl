// Running counts of the bonds broken during the run, by class kind and orientation, per
// replica, with u32 atomics (order-independent, so deterministic). Dispatched indirectly
// over the gather's break list after the break check, so it sees each bond once: in the
// step its break was recorded (stale list entries of earlier steps carry an older step).
// An observation copies the counters (layout: model::BrokenCounts::counters).

@group(0) @binding(B_CTRL) var<storage, read> ctrl: array<u32>;
@group(0) @binding(B_BREAK_STEP) var<storage, read> break_step: array<u32>;
@group(0) @binding(B_BOND_CLASS) var<storage, read> bond_class: array<u32>;
@group(0) @binding(B_CLASSES) var<storage, read> classes: array<BondClass>;
@group(0) @binding(B_REPLICAS) var<storage, read> replicas: array<Replica>;
@group(0) @binding(B_BONDS) var<storage, read> bonds: array<u32>;
@group(0) @binding(B_COUNTS) var<storage, read_write> counts: array<atomic<u32>>;
@group(0) @binding(B_BREAK_LIST) var<storage, read> break_list: array<u32>;

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    for (var e = gid.x; e < arrayLength(&break_list); e = e + MAX_BREAK_GROUPS * WG) {
        let k = break_list[e];
        if (k == NO_BOND) {
            continue;
        }
        let r = k / params.n_bonds;
        let b = k - r * params.n_bonds;
        // A windowed batch runs this once per window of bonds, each on its own.
        if (b < win.b_begin || b >= win.b_end || break_step[k - win.b_base] != ctrl[0] + 1u) {
            continue;
        }
        let base = r * COUNTS_PER_REPLICA;
        let kind = classes[replicas[r].class_base + bond_class[k - win.b_base]].kind;
        atomicAdd(&counts[base + COUNT_TOTAL], 1u);
        atomicAdd(&counts[base + COUNT_KIND + min(kind, 1u)], 1u);
        atomicAdd(&counts[base + COUNT_ORIENTATION + (bonds[b - win.b_base] >> BOND_SHIFT)], 1u);
    }
}
