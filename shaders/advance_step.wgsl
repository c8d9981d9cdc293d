// Advances the step counter kept on the GPU, after the last pass of a step, and empties
// the break list for the next step (its indirect dispatch shrinks to zero workgroups).

@group(0) @binding(B_CTRL) var<storage, read_write> ctrl: array<u32>;
@group(0) @binding(B_BREAK_ARGS) var<storage, read_write> break_args: array<u32>;

@compute @workgroup_size(1)
fn main() {
    ctrl[0] = ctrl[0] + 1u;
    break_args[0] = 0u;
    break_args[BREAK_COUNT] = 0u;
}
