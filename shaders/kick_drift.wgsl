// Stages 1-2 of the first step after upload, and of the first step of a tension stage
// after the first (the gather does them for every other step): half kick with f(t_n),
// which `v_half` holds (zero before the first step, as on the CPU engine, which starts
// from rest with no forces recorded; the gather's force at a stage start), then drift
// into the other displacement buffer, with the fixed edges and grips held:
// v_half = v + h f; u_next = u + dt v_half, with v and u left as they are (the state at
// step n). Also records v_half along the load of the loaded particles for the external
// work.

@group(0) @binding(B_CTRL) var<storage, read> ctrl: array<u32>;
@group(0) @binding(B_U) var<storage, read> u: array<vec2<f32>>;
@group(0) @binding(B_V) var<storage, read> v: array<vec2<f32>>;
@group(0) @binding(B_V_HALF) var<storage, read_write> v_half: array<vec2<f32>>;
@group(0) @binding(B_U_NEXT) var<storage, read_write> u_next: array<vec2<f32>>;

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = win.p_begin + gid.x + gid.z * win.stride;
    let r = gid.y;
    if (p >= win.p_end) {
        return;
    }
    let i = r * params.n_particles + p - win.p_base;
    let n = ctrl[0];
    var vi = v[i] + params.half_dt_over_m * v_half[i];
    if (is_held(p)) {
        vi = vec2<f32>(0.0, 0.0);
    }
    record_load_velocity(p, r, n, vi);
    let next = hold_grip(p, r, n + 1u, vi, u[i] + params.dt * vi);
    v_half[i] = next.v;
    u_next[i] = next.u;
}
