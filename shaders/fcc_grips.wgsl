// A stage's drive on the FCC kernels (the CPU's src/engine/fcc/drive.rs, packed by
// src/engine/fcc/fused/device.rs's DeviceDrive): the grips of a tension test, prescribed
// along the axis after each drift, and viscous damping relative to the affine field.
// Placed in front of both FCC kernels, after fcc_site.wgsl. Results go through `fl`.

// Per particle its grip number + 1 (0: none), then per particle its affine velocity
// along the axis (f32 bits), then each grip's class, then per replica each grip's
// displacement along the axis where the stage started (f32 bits).
@group(0) @binding(B_DRIVE_SITES) var<storage, read> drive_sites: array<u32>;

const NO_GRIP: u32 = 0xffffffffu;

// Particle p's grip number under the step's tension test, or NO_GRIP.
fn grip_of(p: u32) -> u32 {
    if (step.axis > 2u) {
        return NO_GRIP;
    }
    // 0 (no grip) - 1 wraps to NO_GRIP.
    return drive_sites[p] - 1u;
}

fn grip_class(g: u32) -> u32 {
    return drive_sites[2u * params.sizes[1].y + g];
}

// Grip g's displacement along the axis at the step the drift reaches (the CPU's
// Drive::hold: its start plus its class's travel).
fn grip_u(g: u32, replica: u32) -> f32 {
    let c = grip_class(g);
    let travel = fl(step.travel[c / 4u][c % 4u]);
    if (step.from_rest != 0u) {
        return travel;
    }
    let at = 2u * params.sizes[1].y + step.n_grips * (1u + replica) + g;
    return fl(bitcast<f32>(drive_sites[at]) + travel);
}

// Grip g's velocity along the axis.
fn grip_v(g: u32) -> f32 {
    let c = grip_class(g);
    return fl(step.grip_v[c / 4u][c % 4u]);
}

// v - c (v - a) per component, a the affine velocity along the axis (0 off it and
// without a tension test): the CPU's `damped`.
fn damp(v: vec3<f32>, p: u32) -> vec3<f32> {
    let c = step.damping;
    var a = vec3<f32>(0.0, 0.0, 0.0);
    if (step.axis <= 2u) {
        a[step.axis] = bitcast<f32>(drive_sites[params.sizes[1].y + p]);
    }
    return vec3<f32>(
        fl(v.x - fl(c * fl(v.x - a.x))),
        fl(v.y - fl(c * fl(v.y - a.y))),
        fl(v.z - fl(c * fl(v.z - a.z))),
    );
}
