//! Windows: an FCC block larger than one storage binding, stepped in pieces. Pure, no
//! device. (The 2D engine's are [`crate::engine::gpu::windows`].)
//!
//! A kernel sees only the range of a buffer it is bound to, at most
//! `max_storage_buffer_binding_size` (lavapipe: 128 MiB; a block's bond limits take 24
//! bytes a padded site). So a batch whose replica's limits exceed one binding holds that
//! one replica, and every dispatch runs once per *window*: a run of whole observation
//! chunks of particles ([`OBSERVE_CHUNK`]), with the per-component arrays (`u`,
//! `u_next`, `v`, `f`) and the per-limit arrays (`limit`, `limit_next`, `state`) bound
//! from one layer and row before its first particle's padded row to one layer and row
//! after its last (every partner of its particles, and every limit they read), and the
//! contacts over its particles. Every particle is stepped and every chunk summed by one
//! window, with the arithmetic of one dispatch, so the run is the same to the bit. The
//! tables per particle bound whole (the loaded flags, the drive's sites) must fit one
//! binding: 8 bytes a particle.

use std::ops::Range;

use super::layout::{FccWindow, WORKGROUP};
use crate::engine::fcc::fused::layout::{Shape, PAD_JK};
use crate::engine::fcc::observation::OBSERVE_CHUNK;
use crate::error::{Error, Result};

/// Bytes of a per-component array's padded row (three components), of a per-limit
/// array's (six forward slots), of a contact.
const U_ROW: u64 = 3 * 4;
const LIMIT_ROW: u64 = 6 * 4;
const CONTACT: u64 = 16;

/// The byte ranges a window binds its windowed buffers to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Bound {
    /// Of `u`, `u_next`, `v` and `f`.
    pub u: Range<u64>,
    /// Of `limit`, `limit_next` and `state`.
    pub limit: Range<u64>,
    /// Of the contacts, where spheres may touch (else the stub is bound whole).
    pub contact: Option<Range<u64>>,
}

/// One window: its uniform, its bound ranges (`None`: every buffer whole) and its grids.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Window {
    /// The kernels' [`FccWindow`].
    pub uniform: FccWindow,
    /// The ranges it binds.
    pub bound: Option<Bound>,
    /// Workgroups of its per-site dispatches (x, y, z).
    pub groups: [u32; 3],
    /// Workgroups of its observation (x, y: one invocation per chunk).
    pub observe_groups: [u32; 2],
}

impl Window {
    /// The window over sites `sites` and chunks `chunks` (each as `replica * count +
    /// index`) with bases `bases` (`u`, limit, contact) and ranges `bound`, its grids at
    /// most `cap` workgroups a dimension.
    fn new(
        sites: Range<u32>,
        chunks: Range<u32>,
        bases: [u32; 3],
        bound: Option<Bound>,
        cap: u32,
    ) -> Result<Self> {
        let cap = cap.max(1);
        let all = (sites.end - sites.start).div_ceil(WORKGROUP).max(1);
        let gx = all.min(cap);
        let gy = all.div_ceil(gx).min(cap);
        let gz = all.div_ceil(gx * gy);
        let observe = (chunks.end - chunks.start).div_ceil(WORKGROUP).max(1);
        let (ox, oy) = (observe.min(cap), observe.div_ceil(cap));
        if gz > cap || oy > cap {
            return Err(Error::Gpu(format!(
                "a window of {} sites exceeds this adapter's {cap} workgroups a dimension",
                sites.end - sites.start
            )));
        }
        let stride = gx * WORKGROUP;
        Ok(Window {
            uniform: FccWindow {
                p_begin: sites.start,
                p_end: sites.end,
                g_begin: chunks.start,
                g_end: chunks.end,
                u_base: bases[0],
                l_base: bases[1],
                c_base: bases[2],
                stride,
                layer: stride * gy,
                pad: [0; 3],
            },
            bound,
            groups: [gx, gy, gz],
            observe_groups: [ox, oy],
        })
    }
}

/// The one window over `r` replicas of `sh`, nothing windowed.
pub(crate) fn whole(sh: &Shape, r: usize, cap: u32) -> Result<Window> {
    let n = sh.nx * sh.ny * sh.nz;
    let sites = (n * r) as u32;
    let chunks = (n.div_ceil(OBSERVE_CHUNK) * r) as u32;
    Window::new(0..sites, 0..chunks, [0; 3], None, cap)
}

/// The windows of one replica of `sh` whose bound ranges each fit `max` bytes, at offsets
/// that are multiples of `align`, contacts bound if `spheres`, grids at most `cap`
/// workgroups a dimension: as few as that allows, each taking as many chunks as fit. An
/// error, naming the binding limit, where not even one chunk's window fits.
pub(crate) fn split(
    sh: &Shape,
    max: u64,
    align: u64,
    cap: u32,
    spheres: bool,
) -> Result<Vec<Window>> {
    let n = sh.nx * sh.ny * sh.nz;
    let chunks = n.div_ceil(OBSERVE_CHUNK);
    let align = align.max(4);
    let fits = |g0: usize, g1: usize| {
        let b = bound(sh, g0, g1, align, spheres);
        let c = b.contact.clone().unwrap_or(0..0);
        [b.u, b.limit, c].iter().all(|r| r.end - r.start <= max)
    };
    let mut out = Vec::new();
    let mut g0 = 0;
    while g0 < chunks {
        // The most chunks from g0 that fit: a window's ranges grow with its chunks.
        let (mut lo, mut hi) = (g0, chunks);
        while lo < hi {
            let mid = lo + (hi - lo).div_ceil(2);
            if fits(g0, mid) {
                lo = mid;
            } else {
                hi = mid - 1;
            }
        }
        if lo == g0 {
            return Err(Error::Gpu(format!(
                "a window of {OBSERVE_CHUNK} particles of this {} x {} x {} block and its neighbour layers take more than this adapter's {max}-byte storage binding (max_storage_buffer_binding_size): use a smaller lattice.nx x ny on the GPU",
                sh.nx, sh.ny, sh.nz
            )));
        }
        let b = bound(sh, g0, lo, align, spheres);
        let bases = [
            b.u.start / 4,
            b.limit.start / 4,
            b.contact.as_ref().map_or(0, |c| c.start / CONTACT),
        ]
        .map(|x| x as u32);
        let sites = (g0 * OBSERVE_CHUNK) as u32..(lo * OBSERVE_CHUNK).min(n) as u32;
        out.push(Window::new(
            sites,
            g0 as u32..lo as u32,
            bases,
            Some(b),
            cap,
        )?);
        g0 = lo;
    }
    Ok(out)
}

/// The ranges of the window of chunks `g0..g1` (not empty): its particles' padded rows,
/// one layer and one row more on each side, the starts aligned down to `align`.
fn bound(sh: &Shape, g0: usize, g1: usize, align: u64, spheres: bool) -> Bound {
    let n = sh.nx * sh.ny * sh.nz;
    let (first, last) = (g0 * OBSERVE_CHUNK, (g1 * OBSERVE_CHUNK).min(n) - 1);
    let row = |p: usize| sh.row((p / sh.nx) % sh.ny, p / (sh.nx * sh.ny));
    let reach = sh.h + 1;
    let rows = (sh.nz + 2 * PAD_JK) * sh.h;
    let lo = row(first).saturating_sub(reach) as u64;
    let hi = (row(last) + reach + 1).min(rows) as u64;
    let w = sh.w as u64;
    let span = |per_row: u64| (lo * per_row * w / align * align)..hi * per_row * w;
    Bound {
        u: span(U_ROW),
        limit: span(LIMIT_ROW),
        contact: spheres
            .then(|| (first as u64 * CONTACT / align * align)..(last as u64 + 1) * CONTACT),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shape(nx: usize, ny: usize, nz: usize) -> Shape {
        Shape {
            nx,
            ny,
            nz,
            w: nx + 4,
            h: ny + 2,
        }
    }

    /// Every particle in exactly one window, chunks whole, and every element its
    /// partners' and their bonds' limits can be at (one layer, one row and two columns
    /// away: the padding's reach) inside its window's bound ranges.
    fn check(sh: &Shape, windows: &[Window], max: u64, align: u64) {
        let n = (sh.nx * sh.ny * sh.nz) as u32;
        let mut next = (0, 0);
        for win in windows {
            let u = &win.uniform;
            assert_eq!((u.p_begin, u.g_begin), next);
            assert_eq!(u.p_begin, u.g_begin * OBSERVE_CHUNK as u32);
            assert!(u.p_end > u.p_begin);
            next = (u.p_end, u.g_end);
            let b = win.bound.as_ref().expect("bound");
            let c = b.contact.as_ref().expect("contacts");
            for r in [&b.u, &b.limit, c] {
                assert_eq!(r.start % align, 0);
                assert!(r.end - r.start <= max, "{r:?} past {max}");
            }
            assert_eq!(u.u_base as u64 * 4, b.u.start);
            assert_eq!(u.l_base as u64 * 4, b.limit.start);
            assert_eq!(u.c_base as u64 * CONTACT, c.start);
            let (h, w) = (sh.h as i64, sh.w as i64);
            for p in u.p_begin as usize..u.p_end as usize {
                let (i, j, k) = (p % sh.nx, (p / sh.nx) % sh.ny, p / (sh.nx * sh.ny));
                let row = sh.row(j, k) as i64;
                let col = (i + 2) as i64;
                assert!((c.start..c.end).contains(&(p as u64 * CONTACT)));
                for dr in [-h - 1, -h, -h + 1, -1, 0, 1, h - 1, h, h + 1] {
                    for dc in -2..=2 {
                        let (r, x) = ((row + dr) as u64, (col + dc) as u64);
                        let w = w as u64;
                        for a in 0..3 {
                            let at = ((r * 3 + a) * w + x) * 4;
                            assert!(b.u.contains(&at), "p {p}: u {at} in {:?}", b.u);
                        }
                        for f in 0..6 {
                            let at = ((r * 6 + f) * w + x) * 4;
                            assert!(b.limit.contains(&at), "p {p}: limit {at}");
                        }
                    }
                }
            }
        }
        assert_eq!(next, (n, n.div_ceil(OBSERVE_CHUNK as u32)));
    }

    #[test]
    fn the_windows_cover_the_block_and_bind_every_partner() {
        let sh = shape(13, 9, 11);
        let layer = (sh.h * 6 * sh.w * 4) as u64;
        for (max, align) in [(4 * layer, 256), (3 * layer, 16), (8 * layer, 64)] {
            let windows = split(&sh, max, align, 65535, true).unwrap();
            assert!(windows.len() > 1, "{max}: {} windows", windows.len());
            check(&sh, &windows, max, align);
            // As few as fit: two neighbours together would not.
            for pair in windows.windows(2) {
                let (a, b) = (&pair[0].uniform, &pair[1].uniform);
                let joined = bound(&sh, a.g_begin as usize, b.g_end as usize, align, true);
                assert!(joined.limit.end - joined.limit.start > max);
            }
        }
        // A binding that holds the whole block: one window over it.
        let all = split(&sh, 1 << 30, 256, 65535, true).unwrap();
        assert_eq!(all.len(), 1);
        check(&sh, &all, 1 << 30, 256);
        // Grids: a window's sites on at most 3 workgroups a dimension.
        let small = split(&sh, 3 * layer, 256, 3, true).unwrap();
        for win in &small {
            let [gx, gy, gz] = win.groups;
            let u = &win.uniform;
            assert!(gx <= 3 && gy <= 3 && gz <= 3);
            assert_eq!((u.stride, u.layer), (gx * WORKGROUP, gx * gy * WORKGROUP));
            assert!(gx * gy * gz * WORKGROUP >= u.p_end - u.p_begin);
        }
    }

    #[test]
    fn a_binding_below_one_windows_reach_is_refused_by_name() {
        let sh = shape(13, 9, 11);
        let layer = (sh.h * 6 * sh.w * 4) as u64;
        let e = split(&sh, layer, 256, 65535, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("max_storage_buffer_binding_size"), "{e}");
        // Without spheres the contacts are not windowed.
        let w = split(&sh, 4 * layer, 256, 65535, false).unwrap();
        assert!(w
            .iter()
            .all(|w| w.bound.as_ref().unwrap().contact.is_none()));
        assert!(w.iter().all(|w| w.uniform.c_base == 0));
        // The whole batch's window: every replica's sites and chunks, bases 0.
        let one = whole(&sh, 3, 65535).unwrap();
        let n: u32 = 13 * 9 * 11;
        assert_eq!(
            (one.uniform.p_end, one.uniform.g_end),
            (3 * n, 3 * n.div_ceil(64))
        );
        assert_eq!([one.uniform.u_base, one.uniform.l_base], [0, 0]);
        assert!(one.bound.is_none());
    }
}
