//! Cracks and their speed (MODEL.md section 8). A crack is a connected set of bonds broken
//! during the run (two join when they share a particle; pre-broken bonds are not part of
//! any). Its extent is the largest distance of its bonds' midpoints from its origin, the
//! midpoint of its first bond (of the larger crack's, where two merge).
//!
//! Speeds come from tracks, followed through the breaks in order: a bond that starts a
//! crack starts a track at 0; one that joins a crack moves its tip to its distance from the
//! track's origin if that is farther. Where a bond joins several cracks, their tracks end
//! and the merged crack starts a new one (from the larger crack's origin, at its extent
//! then), so a merge is no advance. The bonds of one step are taken together, so a tip
//! that breaks a bond just ahead in the step it breaks the one that links it grows. Each track's tip is read at the observation steps, and
//! its speed is the least-squares slope of advance against time over every stretch of at
//! least 5 r0 and three observations (a break or a burst of breaks inside one observation
//! interval is no speed); the run's crack speed is the fastest stretch of any track.

use crate::lattice::fcc::FccLattice;
use crate::lattice::Lattice;
use crate::microstructure::grain_map::UnionFind;
use crate::model::breaks::{INTACT, PREBROKEN};

/// Advance over which a crack speed is fitted, in r0.
pub const FIT_SPAN_R0: f64 = 5.0;
/// Fewest observations a fitted stretch spans.
pub const FIT_POINTS: usize = 3;

/// The cracks of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Cracks {
    /// Number of cracks at the end of the run.
    pub n_cracks: usize,
    /// Bonds in the largest crack.
    pub largest: usize,
    /// At each observation step, the extent of the crack that is largest then (most
    /// bonds), m: from the bonds broken by that step alone, so it can be read live.
    pub advance: Vec<f64>,
    /// The fastest fitted stretch of any track, m/s; none when no track advanced
    /// [`FIT_SPAN_R0`] over [`FIT_POINTS`] observations.
    pub max_speed: Option<f64>,
}

/// One crack while the breaks are followed.
struct Open {
    origin: [f64; 3],
    bonds: Vec<usize>,
    far: f64,
    track: Vec<(u32, f64)>,
}

/// The cracks of a run with final break states `break_steps`, observed at `steps`
/// (ascending); `dt` is the time step, s.
pub fn cracks(lattice: &Lattice, break_steps: &[u32], steps: &[u32], dt: f64) -> Cracks {
    let bonds = Bonds {
        n_particles: lattice.n_particles(),
        spacing: lattice.spacing,
        ends: &|b| {
            let bond = lattice.bonds[b];
            [bond.p as usize, bond.q as usize]
        },
        mid: &|b| {
            let bond = lattice.bonds[b];
            let p = lattice.site(bond.p as usize);
            let r = lattice.reference_vector(bond.orientation);
            [p[0] + 0.5 * r[0], p[1] + 0.5 * r[1], 0.0]
        },
    };
    cracks_of(&bonds, break_steps, steps, dt)
}

/// [`cracks`] of a run on the FCC block `l` (distances in 3D).
pub fn fcc_cracks(l: &FccLattice, break_steps: &[u32], steps: &[u32], dt: f64) -> Cracks {
    let bonds = Bonds {
        n_particles: l.n_particles(),
        spacing: l.spacing,
        ends: &|b| l.bonds[b].map(|p| p as usize),
        mid: &|b| {
            // From the first end along the bond (across a periodic seam, beside it).
            let a = l.site(l.bonds[b][0] as usize);
            let r = l.reference_vector(b);
            [0, 1, 2].map(|d| a[d] + 0.5 * r[d])
        },
    };
    cracks_of(&bonds, break_steps, steps, dt)
}

/// What the crack tracking needs of a lattice: its particles, spacing (m), and each bond's
/// ends and midpoint (m; z = 0 in 2D).
struct Bonds<'a> {
    n_particles: usize,
    spacing: f64,
    ends: &'a dyn Fn(usize) -> [usize; 2],
    mid: &'a dyn Fn(usize) -> [f64; 3],
}

fn cracks_of(lattice: &Bonds, break_steps: &[u32], steps: &[u32], dt: f64) -> Cracks {
    let mut broken: Vec<usize> = (0..break_steps.len())
        .filter(|&b| break_steps[b] != INTACT && break_steps[b] != PREBROKEN)
        .collect();
    broken.sort_by_key(|&b| (break_steps[b], b));
    let mid = lattice.mid;
    // In 2D the z terms are +0.0, which leaves the sum as it was, to the bit.
    let dist = |a: [f64; 3], b: [f64; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let mut uf = UnionFind::new(lattice.n_particles);
    // The crack of each union-find root that has broken bonds.
    let mut open: std::collections::HashMap<usize, Open> = Default::default();
    let mut ended: Vec<Vec<(u32, f64)>> = Vec::new();
    // The bonds of one step at a time: a tip that breaks a bond just ahead in the step it
    // breaks the one that links it grows, rather than starting a crack and merging.
    let mut advance = Vec::with_capacity(steps.len());
    let largest_far = |open: &std::collections::HashMap<usize, Open>| {
        open.values()
            .max_by_key(|c| (c.bonds.len(), std::cmp::Reverse(c.bonds[0])))
            .map_or(0.0, |c| c.far)
    };
    for group in broken.chunk_by(|&a, &b| break_steps[a] == break_steps[b]) {
        let s = break_steps[group[0]];
        while advance.len() < steps.len() && steps[advance.len()] < s {
            advance.push(largest_far(&open));
        }
        let mut touched: Vec<usize> = Vec::new();
        for &b in group {
            for x in (lattice.ends)(b) {
                let r = uf.find(x);
                if open.contains_key(&r) && !touched.contains(&r) {
                    touched.push(r);
                }
            }
        }
        for &b in group {
            let [p, q] = (lattice.ends)(b);
            uf.union(p, q);
        }
        let mut by_root: Vec<(usize, Vec<Open>, Vec<usize>)> = Vec::new();
        let slot = |by_root: &mut Vec<(usize, Vec<Open>, Vec<usize>)>, root: usize| match by_root
            .iter()
            .position(|e| e.0 == root)
        {
            Some(k) => k,
            None => {
                by_root.push((root, Vec::new(), Vec::new()));
                by_root.len() - 1
            }
        };
        for r in touched {
            let c = open.remove(&r).expect("touched cracks are open");
            let k = slot(&mut by_root, uf.find(r));
            by_root[k].1.push(c);
        }
        for &b in group {
            let k = slot(&mut by_root, uf.find((lattice.ends)(b)[0]));
            by_root[k].2.push(b);
        }
        for (root, mut parts, new) in by_root {
            parts.sort_by_key(|c| std::cmp::Reverse(c.bonds.len()));
            let mut crack = match parts.len() {
                0 => Open {
                    origin: mid(new[0]),
                    bonds: Vec::new(),
                    far: 0.0,
                    track: vec![(s, 0.0)],
                },
                _ => parts.remove(0),
            };
            let merged = !parts.is_empty();
            if merged {
                ended.push(std::mem::take(&mut crack.track));
            }
            let far = parts
                .iter()
                .flat_map(|c| c.bonds.iter())
                .chain(&new)
                .fold(crack.far, |f, &x| f.max(dist(mid(x), crack.origin)));
            for c in parts {
                ended.push(c.track);
                crack.bonds.extend(c.bonds);
            }
            crack.bonds.extend(&new);
            if merged {
                crack.track = vec![(s, far)];
            } else if far > crack.far {
                crack.track.push((s, far));
            }
            crack.far = far;
            open.insert(root, crack);
        }
    }
    while advance.len() < steps.len() {
        advance.push(largest_far(&open));
    }
    let span = FIT_SPAN_R0 * lattice.spacing;
    let mut finals: Vec<Open> = open.into_values().collect();
    finals.sort_by_key(|c| (std::cmp::Reverse(c.bonds.len()), c.bonds[0]));
    let max_speed = ended
        .iter()
        .chain(finals.iter().map(|c| &c.track))
        .filter_map(|t| fastest_stretch(&observed(t, steps), span, dt))
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))));
    Cracks {
        n_cracks: finals.len(),
        largest: finals.first().map_or(0, |c| c.bonds.len()),
        advance,
        max_speed,
    }
}

/// A track's tip at the observation steps from its first point to the first observation
/// at or after its last.
fn observed(track: &[(u32, f64)], steps: &[u32]) -> Vec<(u32, f64)> {
    let (Some(first), Some(last)) = (track.first(), track.last()) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut i = 0;
    for &s in steps.iter().filter(|&&s| s >= first.0) {
        while i + 1 < track.len() && track[i + 1].0 <= s {
            i += 1;
        }
        out.push((s, track[i].1));
        if s >= last.0 {
            break;
        }
    }
    out
}

/// The largest least-squares slope of advance against time over the points from each `i`
/// to the first `j` at least `span` further on and [`FIT_POINTS`] points long, m/s.
fn fastest_stretch(points: &[(u32, f64)], span: f64, dt: f64) -> Option<f64> {
    let n = points.len();
    // Prefix sums of t, a, t^2 and t a for O(1) fits.
    let mut pre = vec![[0.0f64; 4]; n + 1];
    for (i, &(s, a)) in points.iter().enumerate() {
        let t = s as f64 * dt;
        let p = pre[i];
        pre[i + 1] = [p[0] + t, p[1] + a, p[2] + t * t, p[3] + t * a];
    }
    let mut best: Option<f64> = None;
    let mut j = 0;
    for i in 0..n {
        j = j.max(i + FIT_POINTS - 1);
        while j < n && points[j].1 - points[i].1 < span {
            j += 1;
        }
        if j >= n {
            break;
        }
        let m = (j - i + 1) as f64;
        let [st, sa, stt, sta] = [0, 1, 2, 3].map(|k| pre[j + 1][k] - pre[i][k]);
        let var = stt - st * st / m;
        if var > 0.0 {
            let v = (sta - st * sa / m) / var;
            best = Some(best.map_or(v, |b: f64| b.max(v)));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_crack_running_along_a_row_has_the_speed_it_was_given() {
        // Break the +-60 bonds between rows 9 and 10 one column every 4 steps: the tip
        // moves r0 per 4 steps, 2.5e4 m/s at dt = 1e-10 s and r0 = 1e-5 m.
        let l = Lattice::new(40, 20, 1e-5).unwrap();
        let mut states = vec![INTACT; l.n_bonds()];
        for (b, bond) in l.bonds.iter().enumerate() {
            let (i, j) = (bond.p as usize % 40, bond.p as usize / 40);
            if j == 9 && bond.orientation as u8 != 0 {
                states[b] = 10 + 4 * i as u32;
            }
        }
        let steps: Vec<u32> = (0..=200).step_by(10).collect();
        let c = cracks(&l, &states, &steps, 1e-10);
        assert_eq!(c.n_cracks, 1);
        let v = c.max_speed.unwrap();
        assert!((v / 2.5e4 - 1.0).abs() < 0.05, "{v}");
        // The advance grows with time and reaches about 39 r0.
        assert!(c.advance.windows(2).all(|w| w[1] >= w[0]));
        assert!((c.advance.last().unwrap() / 1e-5 - 39.0).abs() < 1.0);
        // One isolated break is no speed; neither is a pre-broken set.
        let mut one = vec![INTACT; l.n_bonds()];
        one[100] = 50;
        one[200] = PREBROKEN;
        assert_eq!(cracks(&l, &one, &steps, 1e-10).max_speed, None);
    }

    #[test]
    fn a_crack_running_down_the_layers_has_the_speed_it_was_given_in_3d() {
        // Break every bond between layers k and k + 1 at step 10 + 6 k: a crack
        // growing down the stacking direction by one layer spacing (sqrt(2/3) r0) per
        // 6 steps.
        let l = FccLattice::new(8, 8, 30, 1e-5).unwrap();
        let layer = |p: u32| l.ijk(p as usize)[2];
        let states: Vec<u32> = l
            .bonds
            .iter()
            .map(|&[p, q]| match layer(p).min(layer(q)) {
                k if layer(p) != layer(q) => 10 + 6 * k as u32,
                _ => INTACT,
            })
            .collect();
        let steps: Vec<u32> = (0..=200).step_by(10).collect();
        let c = fcc_cracks(&l, &states, &steps, 1e-10);
        assert_eq!(c.n_cracks, 1);
        let want = l.layer_spacing() / 6e-10;
        let v = c.max_speed.unwrap();
        assert!((v / want - 1.0).abs() < 0.1, "{v} vs {want}");
        // The extent is measured in 3D: the 28 spacings from the first bonds' midplane to
        // the last's, and at most the layer's diagonal beside them (the origin is the
        // first bond's midpoint, at a corner).
        let h = l.layer_spacing();
        let e = l.extent();
        let most = (28.0 * h).hypot(e[0].hypot(e[1])) + l.spacing;
        let far = *c.advance.last().unwrap();
        assert!(
            far >= 28.0 * h && far <= most,
            "{far} of {h} spacings, {most}"
        );
        assert!(c.advance.windows(2).all(|w| w[1] >= w[0]));
    }
}
