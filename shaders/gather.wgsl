// One step n -> n+1 per particle, on the displacements u_{n+1} that the previous step
// (or kick_drift.wgsl, for the first) drifted to with the half-kicked velocity
// v_half = v_n + h f_n: stage 3's break test, the bond forces gathered over the
// particle's 6 slots (no atomics, fixed order) with the external force at t_{n+1}, the
// second half kick v_{n+1} = v_half + h f_{n+1}, and then stages 1-2 of the next step:
// v_half' = v_{n+1} + h f_{n+1}, u_{n+2} = u_{n+1} + dt v_half', written to the other
// displacement buffer (`u_next`, which held u_n: no invocation reads it here). `v` holds
// the state at step n+1 afterwards (for observations), `v_half` the next half kick.
//
// Slots are summed in the order 4, 5, 0, 3, 1, 2: the order in which the CPU engine's bond
// runs reach a particle, so the sums agree with the CPU term by term (4, 5, 3, 0, 1, 2 on
// the seam of a periodic lattice, whose wrap bonds are runs of their own). For a slot s >= 3
// the reference vector and the displacement difference are the exact negatives of the
// bond's own, so eps is bitwise the bond's and the force its exact negative.
//
// The break test of stage 3 (eps > eps_c on the new positions) is made here, on the eps
// the force uses, before the force: both ends of a bond see the same eps, so both mark
// their slot BROKEN in the same step. The end for which the bond is in slot 0..2 appends
// the bond to `break_list` (and grows the break check's indirect dispatch to cover it),
// for break_check.wgsl to record the step. Each invocation writes only its own
// particle's slot states.
//
// After the second half kick come the fixed edges, damping and the grips' velocity, and
// after the drift the grips' displacement, in the CPU engine's order (grips.wgsl).
//
// SINGLE_CLASS (a constant the kernel's assembly prepends) is true in the variant for
// batches whose replicas all have one bond class: the class constants of the replica are
// then loaded once per particle.

@group(0) @binding(B_CTRL) var<storage, read> ctrl: array<u32>;
@group(0) @binding(B_U) var<storage, read> u: array<vec2<f32>>;
@group(0) @binding(B_V) var<storage, read_write> v: array<vec2<f32>>;
@group(0) @binding(B_V_HALF) var<storage, read_write> v_half: array<vec2<f32>>;
@group(0) @binding(B_REPLICAS) var<storage, read> replicas: array<Replica>;
@group(0) @binding(B_SLOTS) var<storage, read> slots: array<u32>;
@group(0) @binding(B_SLOT_STATE) var<storage, read_write> slot_state: array<vec2<u32>>;
// (k12, inv_r0sq, eps0, eps_c) of every class of every replica.
@group(0) @binding(B_LAWS) var<storage, read> laws: array<vec4<f32>>;
@group(0) @binding(B_U_NEXT) var<storage, read_write> u_next: array<vec2<f32>>;
@group(0) @binding(B_BREAK_ARGS) var<storage, read_write> break_args: array<atomic<u32>>;
@group(0) @binding(B_BREAK_LIST) var<storage, read_write> break_list: array<u32>;
// A projectile's contact force on each particle at t_{n+1}, from the host (which reads the
// drifted displacements of the particles within its reach back each step): (x, y, 1 where
// in contact, 0). The CPU engine adds it after the pulse.
@group(0) @binding(B_CONTACT) var<storage, read> contact: array<vec4<f32>>;

struct SlotOut {
    force: vec2<f32>,
    field: u32,
}

fn slot_force(
    p: u32,
    r: u32,
    s: u32,
    field: u32,
    odd: u32,
    up: vec2<f32>,
    law0: vec4<f32>,
    cb: u32,
) -> SlotOut {
    if ((field & PRESENT) == 0u) {
        return SlotOut(vec2<f32>(0.0, 0.0), field);
    }
    let base = r * params.n_particles;
    let d = u[base + slot_neighbour(p, s, odd) - win.p_base] - up;
    var law = law0;
    if (!SINGLE_CLASS) {
        law = laws[cb + (field & CLASS_MASK)];
    }
    let rv = params.refs[s].xy;
    let eps = strain_measure(rv, d, law.z, law.y);
    var coef = force_coefficient(eps, law.x);
    var out = field;
    if ((field & BROKEN) == 0u && eps > law.w) {
        out = field | BROKEN;
        if (s < 3u) {
            let at = atomicAdd(&break_args[BREAK_COUNT], 1u);
            if (at < arrayLength(&break_list)) {
                break_list[at] = r * params.n_bonds + slots[(p - win.p_base) * 3u + s];
                atomicMax(&break_args[0], min(at / WG + 1u, MAX_BREAK_GROUPS));
            } else {
                // Only a windowed batch's list is shorter than its bonds: the host fails
                // the run rather than lose the break.
                atomicMax(&break_args[BREAK_OVERFLOW], 1u);
            }
        }
    }
    if (!acts((out & BROKEN) != 0u, eps)) {
        coef = 0.0;
    }
    return SlotOut(coef * (rv + d), out);
}

fn field_of(w: u32, s: u32) -> u32 {
    return (w >> (FIELD_BITS * (s % 3u))) & FIELD_MASK;
}

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = win.p_begin + gid.x + gid.z * win.stride;
    let r = gid.y;
    if (p >= win.p_end) {
        return;
    }
    let i = r * params.n_particles + p - win.p_base;
    let rep = replicas[r];
    let cb = rep.class_base;
    let law0 = laws[cb];
    let up = u[i];
    let w = slot_state[i];
    let odd = (w.x >> ODD_ROW_BIT) & 1u;
    let o4 = slot_force(p, r, 4u, field_of(w.y, 4u), odd, up, law0, cb);
    let o5 = slot_force(p, r, 5u, field_of(w.y, 5u), odd, up, law0, cb);
    let o0 = slot_force(p, r, 0u, field_of(w.x, 0u), odd, up, law0, cb);
    let o3 = slot_force(p, r, 3u, field_of(w.y, 3u), odd, up, law0, cb);
    let o1 = slot_force(p, r, 1u, field_of(w.x, 1u), odd, up, law0, cb);
    let o2 = slot_force(p, r, 2u, field_of(w.x, 2u), odd, up, law0, cb);
    var acc = o4.force;
    acc = acc + o5.force;
    if (on_seam(p)) {
        acc = acc + o3.force;
        acc = acc + o0.force;
    } else {
        acc = acc + o0.force;
        acc = acc + o3.force;
    }
    acc = acc + o1.force;
    acc = acc + o2.force;
    let nw = vec2<u32>(
        o0.field | (o1.field << FIELD_BITS) | (o2.field << (2u * FIELD_BITS)) | (odd << ODD_ROW_BIT),
        o3.field | (o4.field << FIELD_BITS) | (o5.field << (2u * FIELD_BITS)),
    );
    if (any(nw != w)) {
        slot_state[i] = nw;
    }
    let step = ctrl[0];
    if (load_index(p) < params.impact_width) {
        let f = params.impact_sign * pulse(r, step + 1u);
        if (params.impact_axis == 0u) {
            acc.x = acc.x + f;
        } else {
            acc.y = acc.y + f;
        }
    }
    if (params.contact != 0u) {
        let c = contact[i];
        if (c.z != 0.0) {
            acc = acc + c.xy;
        }
    }
    let h = params.half_dt_over_m;
    let m = step + 1u;
    let dm = drive(r, m);
    let km = grip_index(p, dm);
    if (km != NO_GRIP) {
        grip_force[r * params.grip_stride + km] = on_axis(acc, dm.axis);
    }
    var v1 = v_half[i] + h * acc;
    if (is_held(p)) {
        v1 = vec2<f32>(0.0, 0.0);
    }
    if ((dm.flags & DRIVE_DAMPING) != 0u) {
        v1 = damp(v1, p, dm);
    }
    if (km != NO_GRIP) {
        v1 = with_axis(v1, dm.axis, dm.grip_v[grip_slot(km, dm)]);
    }
    v[i] = v1;
    if ((drive(r, m + 1u).flags & DRIVE_RESET) != 0u) {
        // The host starts the next stage from the state at step m, then kick_drift.wgsl
        // makes the first half kick with this force.
        v_half[i] = acc;
        return;
    }
    var vh = v1 + h * acc;
    if (is_held(p)) {
        vh = vec2<f32>(0.0, 0.0);
    }
    record_load_velocity(p, r, m, vh);
    let next = hold_grip(p, r, m + 1u, vh, up + params.dt * vh);
    v_half[i] = next.v;
    u_next[i] = next.u;
}
