// The 2D kernels' uniform; placed in front of every 2D kernel at assembly
// (src/engine/gpu/kernels.rs), after the prelude that src/engine/gpu/layout.rs writes
// (constants, binding numbers, the Params/Replica/BondClass structs, neighbour()), and
// before bond_law.wgsl.

@group(0) @binding(B_PARAMS) var<uniform> params: Params;
// What this dispatch covers, and the first element bound of each windowed array
// (src/engine/gpu/windows): element x of one is at x - base.
@group(0) @binding(B_WINDOW) var<uniform> win: Window;
