//! Voronoi grains (`microstructure.grains.method = "voronoi"`): seeds at random sites, one
//! per mean grain volume (area in 2D) of the target radius, and each site in the grain of
//! its nearest seed (the nearest image along a periodic x; ties to the lower seed). The
//! usual 3D polycrystal of Neper or DREAM3D, for radii that zero-temperature Potts growth
//! does not reach (on the FCC lattice it stalls near 4 r0).

use crate::microstructure::microcracks::seeded_rng;

/// Random-number stream of the seeds (microcracks, grains and phases have theirs).
pub const VORONOI_STREAM: u64 = 4;

/// How many seeds make grains of mean radius `radius` among `n_sites` sites of `per_site`
/// area (2D) or volume (3D), in r0 units: at least one.
pub fn seed_count(n_sites: usize, per_site: f64, radius: f64, dims: u32) -> usize {
    let grain = if dims == 2 {
        std::f64::consts::PI * radius * radius
    } else {
        4.0 / 3.0 * std::f64::consts::PI * radius.powi(3)
    };
    ((n_sites as f64 * per_site / grain).round() as usize).clamp(1, n_sites)
}

/// The grain label of every site at `x` (r0) among `n_seeds` seeds drawn with `seed`:
/// the index of its nearest seed. `period_x` (r0) wraps x.
pub fn labels(x: &[[f64; 3]], n_seeds: usize, seed: u64, period_x: Option<f64>) -> Vec<u32> {
    let mut rng = seeded_rng(seed, VORONOI_STREAM);
    let mut chosen: Vec<usize> = rand::seq::index::sample(&mut rng, x.len(), n_seeds).into_vec();
    chosen.sort_unstable();
    let seeds: Vec<[f64; 3]> = chosen.iter().map(|&p| x[p]).collect();
    let grid = Grid::of(&seeds, x, period_x);
    x.iter().map(|&p| grid.nearest(&seeds, p) as u32).collect()
}

/// The seeds in cells of about one seed each, so a site's nearest is found in the cells
/// around its own.
struct Grid {
    lo: [f64; 3],
    cell: f64,
    n: [usize; 3],
    cells: Vec<Vec<u32>>,
    period_x: Option<f64>,
}

impl Grid {
    fn of(seeds: &[[f64; 3]], x: &[[f64; 3]], period_x: Option<f64>) -> Self {
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in x {
            for d in 0..3 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        let ext: Vec<f64> = (0..3).map(|d| (hi[d] - lo[d]).max(1.0)).collect();
        let dims = ext.iter().filter(|&&e| e > 1.0).count().max(1) as f64;
        let volume: f64 = ext.iter().product();
        let cell = (volume / seeds.len() as f64).powf(1.0 / dims).max(1.0);
        let n = [0, 1, 2].map(|d| (ext[d] / cell).floor() as usize + 1);
        let mut g = Grid {
            lo,
            cell,
            n,
            cells: vec![Vec::new(); n[0] * n[1] * n[2]],
            period_x,
        };
        for (k, s) in seeds.iter().enumerate() {
            let c = g.cell_of(*s);
            g.cells[(c[2] * n[1] + c[1]) * n[0] + c[0]].push(k as u32);
        }
        g
    }

    fn cell_of(&self, p: [f64; 3]) -> [usize; 3] {
        [0, 1, 2].map(|d| {
            (((p[d] - self.lo[d]) / self.cell).floor().max(0.0) as usize).min(self.n[d] - 1)
        })
    }

    fn dist2(&self, a: [f64; 3], b: [f64; 3]) -> f64 {
        let mut dx = b[0] - a[0];
        if let Some(l) = self.period_x {
            dx -= l * (dx / l).round();
        }
        dx * dx + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2)
    }

    /// The nearest seed of `p`: the cells in growing shells around p's, until the next
    /// shell is farther than the best seed found (every cell along a periodic x when the
    /// shell reaches around).
    fn nearest(&self, seeds: &[[f64; 3]], p: [f64; 3]) -> usize {
        let c = self.cell_of(p);
        let (mut best, mut best_d) = (usize::MAX, f64::INFINITY);
        let max_shell = *self.n.iter().max().expect("three axes");
        for shell in 0..=max_shell {
            // Every point in a cell of this shell is at least (shell - 1) cells away.
            let reach = (shell as f64 - 1.0).max(0.0) * self.cell;
            if best != usize::MAX && reach * reach > best_d {
                break;
            }
            let s = shell as i64;
            for dz in -s..=s {
                for dy in -s..=s {
                    for dx in -s..=s {
                        if dx.abs().max(dy.abs()).max(dz.abs()) != s {
                            continue;
                        }
                        let Some(cell) = self.cell_at(c, [dx, dy, dz]) else {
                            continue;
                        };
                        for &k in &self.cells[cell] {
                            let d = self.dist2(p, seeds[k as usize]);
                            if d < best_d || (d == best_d && (k as usize) < best) {
                                (best, best_d) = (k as usize, d);
                            }
                        }
                    }
                }
            }
        }
        best
    }

    /// The cell `step` from `c`: wrapped along a periodic x (each cell once a shell, so a
    /// shell wider than the grid along x stops there), none off the grid.
    fn cell_at(&self, c: [usize; 3], step: [i64; 3]) -> Option<usize> {
        let mut at = [0usize; 3];
        for d in 0..3 {
            let n = self.n[d] as i64;
            let mut v = c[d] as i64 + step[d];
            if d == 0 && self.period_x.is_some() {
                if step[0].abs() * 2 > n {
                    return None;
                }
                v = v.rem_euclid(n);
            }
            if !(0..n).contains(&v) {
                return None;
            }
            at[d] = v as usize;
        }
        Some((at[2] * self.n[1] + at[1]) * self.n[0] + at[0])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_site_takes_its_nearest_seed() {
        // A 3D cloud of sites, some seeds; the grid's answer is the brute-force one.
        let x: Vec<[f64; 3]> = (0..3000)
            .map(|k| {
                let k = k as f64;
                [(k * 0.37) % 31.0, (k * 0.61) % 17.0, (k * 0.13) % 9.0]
            })
            .collect();
        for (n, period) in [(1, None), (7, None), (60, None), (25, Some(31.0))] {
            let got = labels(&x, n, 5, period);
            let mut rng = seeded_rng(5, VORONOI_STREAM);
            let mut chosen: Vec<usize> = rand::seq::index::sample(&mut rng, x.len(), n).into_vec();
            chosen.sort_unstable();
            let d2 = |a: [f64; 3], b: [f64; 3]| {
                let mut dx = b[0] - a[0];
                if let Some(l) = period {
                    dx -= l * (dx / l).round();
                }
                dx * dx + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2)
            };
            for (p, &g) in x.iter().zip(&got) {
                let want = (0..n)
                    .min_by(|&a, &b| d2(*p, x[chosen[a]]).total_cmp(&d2(*p, x[chosen[b]])))
                    .unwrap();
                assert_eq!(
                    d2(*p, x[chosen[g as usize]]),
                    d2(*p, x[chosen[want]]),
                    "{n} seeds"
                );
            }
            assert_eq!(got, labels(&x, n, 5, period), "reproducible");
        }
        assert_eq!(seed_count(1000, 1.0, 1.0, 2), 318);
    }
}
