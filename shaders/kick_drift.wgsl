// Stages 1-2: half kick with f(t_n), then drift: v += h f; u += dt v (the CPU's kick_drift).
// Also records v_y of the impacted particles for the external work (step-major layout).

@group(0) @binding(1) var<storage, read> ctrl: array<u32>;
@group(0) @binding(2) var<storage, read_write> u: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> v: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> f: array<vec2<f32>>;
@group(0) @binding(12) var<storage, read_write> ext_v: array<f32>;

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = gid.x;
    let r = gid.y;
    if (p >= params.n_particles) {
        return;
    }
    let i = r * params.n_particles + p;
    let vi = v[i] + params.half_dt_over_m * f[i];
    v[i] = vi;
    u[i] = u[i] + params.dt * vi;
    let step = ctrl[0];
    if (is_impacted(p) && step < params.ext_steps) {
        ext_v[(step * params.n_replicas + r) * params.impact_width + (p - params.impact_first)] = vi.y;
    }
}
