// Where an FCC kernel's invocation is in the fused step's layout
// (src/engine/fcc/fused/layout.rs), replica after replica, and the uniforms both read:
// placed in front of both FCC kernels.

@group(0) @binding(B_PARAMS) var<uniform> params: FccParams;
// The step's settings (for the opening kick, the entry after a submission's steps).
@group(1) @binding(0) var<uniform> step: FccStepParams;
// The dispatch's window (src/engine/gpu/fcc/windows.rs): its sites and chunks, and where
// its bound ranges of the windowed arrays start.
@group(1) @binding(1) var<uniform> win: FccWindow;

struct Site {
    // The particle (its index in the block) and its replica (n_replicas past the end).
    p: u32,
    replica: u32,
    // Its row's padded index, its padded place in the row, and the index of its x
    // displacement (y, z: + w, + 2w) in the window's bound range.
    row: u32,
    col: u32,
    base: u32,
    // Its kind of row: j mod 2 and k mod 3.
    kind: u32,
}

// The invocation's site in the window (one past the last replica beyond its end).
fn site_of(gid: vec3<u32>) -> Site {
    let n = params.sizes[1].y;
    let all = win.p_begin + gid.x + gid.y * win.stride + gid.z * win.layer;
    if (all >= win.p_end) {
        return site_at(0u, params.sizes[2].w);
    }
    return site_at(all % n, all / n);
}

// The site of particle `p` of `replica`, its indices in the window's bound ranges.
fn site_at(p: u32, replica: u32) -> Site {
    let nx = params.sizes[0].x;
    let ny = params.sizes[0].y;
    let i = p % nx;
    let j = (p / nx) % ny;
    let k = p / (nx * ny);
    let row = (k + PAD_JK) * params.sizes[1].x + j + PAD_JK;
    let col = PAD + i;
    let base = replica * params.sizes[2].y + row * 3u * params.sizes[0].w + col - win.u_base;
    return Site(p, replica, row, col, base, (k % 3u) * 2u + j % 2u);
}

// The index of the site's first forward slot's limit (slot f: + f w) in the buffer, and
// in the window's bound range.
fn limit_index(site: Site) -> u32 {
    return site.replica * params.sizes[2].z + site.row * 6u * params.sizes[0].w + site.col;
}

fn limit_base(site: Site) -> u32 {
    return limit_index(site) - win.l_base;
}

// Offset number n (0-11: partners, 12-23: limits) of a kind of row.
fn offset(kind: u32, n: u32) -> i32 {
    let at = kind * 24u + n;
    return params.offsets[at / 4u][at % 4u];
}

// Where the rows wrap (`params.flags.z`), the shift of a partner at offset `o` from the
// site past either end of the row: the site one period (nx) back or on, -+nx (the CPU
// reads the same values from its ghost columns); 0 elsewhere.
fn seam_shift(site: Site, o: i32) -> i32 {
    if (params.flags.z == 0u) {
        return 0;
    }
    let nx = i32(params.sizes[0].x);
    // The step along the row (di, -2 to 2) of the offset (rows * 3w + di).
    let m = 3 * i32(params.sizes[0].w);
    let a = i32(site.col) - i32(PAD) + ((o % m) + m + 2) % m - 2;
    return select(select(0, -nx, a >= nx), nx, a < 0);
}

// Index into a per-replica row of the loaded particles (`ext_v`'s rows) of loaded
// particle number `li` (from 1) of the site's replica.
fn loaded_at(site: Site, li: u32) -> u32 {
    return site.replica * params.sizes[1].z + li - 1u;
}
