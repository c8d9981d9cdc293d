// Advances the step counter kept on the GPU, after the last pass of a step.

@group(0) @binding(1) var<storage, read_write> ctrl: array<u32>;

@compute @workgroup_size(1)
fn main() {
    ctrl[0] = ctrl[0] + 1u;
}
