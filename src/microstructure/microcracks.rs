//! Microcracks: an exact number of bonds broken before the run, drawn uniformly without
//! replacement from a seeded RNG.

use rand::SeedableRng;

/// The RNG behind every seeded choice in brittle: Xoshiro256++ has a fixed, documented
/// algorithm, so a seed gives the same sample on every machine and rand release.
pub type SeedRng = rand::rngs::Xoshiro256PlusPlus;

/// An RNG for `seed`, separated by `stream` so that different uses of one seed
/// (microcracks, grains) draw independent numbers.
pub fn seeded_rng(seed: u64, stream: u64) -> SeedRng {
    SeedRng::seed_from_u64(seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// RNG stream used for microcracks.
pub const MICROCRACK_STREAM: u64 = 1;

/// The bond count that a fraction `p` of `n_bonds` means: `round(p * n_bonds)`.
pub fn count_for_fraction(p: f64, n_bonds: usize) -> usize {
    (p * n_bonds as f64).round() as usize
}

/// Pre-broken bonds a microcrack config asks for on a lattice of `n_bonds` bonds: one rule
/// for `fraction` and `count`, at most all bonds but one.
pub fn prebroken_count(
    cfg: &crate::config::MicrocrackConfig,
    n_bonds: usize,
) -> crate::Result<usize> {
    let (key, n) = match (cfg.fraction, cfg.count) {
        (Some(p), _) => (
            "microstructure.microcracks.fraction",
            count_for_fraction(p, n_bonds),
        ),
        (None, Some(c)) => ("microstructure.microcracks.count", c),
        (None, None) => return Ok(0),
    };
    if n >= n_bonds {
        let what = match cfg.fraction {
            Some(p) => format!("{} pre-breaks round(p N) = {n} bonds", crate::error::num(p)),
            None => format!("{n} bonds"),
        };
        return Err(crate::Error::config(
            key,
            format!(
                "{what}, but the lattice has {n_bonds}; at most {} (all but one) may be pre-broken",
                n_bonds - 1
            ),
        ));
    }
    Ok(n)
}

/// Chooses exactly `count` of `n_bonds` bonds uniformly without replacement.
pub fn choose(n_bonds: usize, count: usize, seed: u64) -> Vec<bool> {
    let mut rng = seeded_rng(seed, MICROCRACK_STREAM);
    let mut broken = vec![false; n_bonds];
    for b in rand::seq::index::sample(&mut rng, n_bonds, count.min(n_bonds)).iter() {
        broken[b] = true;
    }
    broken
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_count_and_reproducible() {
        let n = 29899;
        let c = count_for_fraction(0.03, n);
        assert_eq!(c, 897);
        let a = choose(n, c, 7);
        assert_eq!(a.iter().filter(|&&x| x).count(), c);
        assert_eq!(a, choose(n, c, 7));
        assert_ne!(a, choose(n, c, 8));
    }
}
