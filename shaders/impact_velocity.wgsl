// The impacted particles' v_y after the first half kick of each step of the pulse, for
// the external work (added on the host, in f64). Included by the kernels that drift
// (kick_drift.wgsl, gather.wgsl), after common.wgsl.

// Step-major: [step][replica][impacted column].
@group(0) @binding(B_EXT_V) var<storage, read_write> ext_v: array<f32>;

fn record_impact_velocity(p: u32, r: u32, n: u32, vy: f32) {
    if (is_impacted(p) && n < params.ext_steps) {
        ext_v[(n * params.n_replicas + r) * params.impact_width + (p - params.impact_first)] = vy;
    }
}
