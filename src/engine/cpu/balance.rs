//! Where a threaded step splits the rows into blocks. Rows do not cost the same: the
//! wave front, the breaking bonds and the loaded patch move through the sample, and a
//! split into equal rows left one thread waiting on the other for 7% of a 4e6-particle
//! run (bench/RESULTS.md). So after each pass the blocks' measured times move the
//! boundaries for the next. Results do not depend on where the blocks split (every
//! particle's forces and every partial sum keep their order), only the speed does.

use std::ops::Range;

/// How a threaded CPU engine places its blocks' boundaries from pass to pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Balance {
    /// Each row's cost is estimated from the blocks' measured times (smoothed over
    /// passes), and the boundaries split the estimated cost evenly; no block falls below
    /// half its even share of rows. The default.
    Measured,
    /// Equal rows per block, fixed for the run.
    Even,
    /// Boundaries drawn anew for every pass from this seed, down to blocks of two rows:
    /// for tests that results do not depend on the split.
    Shuffled(u64),
}

/// The weight of a pass's measurement in a row's smoothed cost: enough to follow a wave
/// front over tens of passes, little enough that one noisy pass moves the split little.
const SMOOTHING: f64 = 0.25;

/// The state of [`Balance`] over a run.
#[derive(Clone, Debug)]
pub(super) struct Balancer {
    balance: Balance,
    /// Each row's smoothed cost, seconds a pass; empty until the first measurement.
    cost: Vec<f64>,
    /// The generator state of [`Balance::Shuffled`].
    draw: u64,
}

impl Balancer {
    /// A balancer of `balance` for a run.
    pub(super) fn new(balance: Balance) -> Self {
        let draw = match balance {
            Balance::Shuffled(seed) => seed,
            _ => 0,
        };
        Balancer {
            balance,
            cost: Vec::new(),
            draw,
        }
    }

    /// The blocks of the next pass over `ny` rows, from this pass's `blocks` (two or
    /// more, in row order, covering the rows) and each one's `seconds`; `None` keeps them.
    pub(super) fn next(
        &mut self,
        blocks: &[Range<usize>],
        seconds: &[f64],
    ) -> Option<Vec<Range<usize>>> {
        let ny = blocks.last()?.end;
        let n = blocks.len();
        let ends: Vec<usize> = match self.balance {
            Balance::Even => return None,
            Balance::Shuffled(_) => {
                let mut ends = Vec::with_capacity(n - 1);
                let mut start = 0;
                for b in 1..n {
                    // Leave at least two rows to this block and to each one after it.
                    let (lo, hi) = (start + 2, ny - 2 * (n - b));
                    start = lo + (splitmix(&mut self.draw) % (hi - lo + 1) as u64) as usize;
                    ends.push(start);
                }
                ends
            }
            Balance::Measured => {
                self.measure(blocks, seconds);
                let fewest = (ny / n / 2).max(2);
                even_cost_ends(&self.cost, n, fewest)
            }
        };
        let starts = std::iter::once(0).chain(ends.iter().copied());
        let next: Vec<Range<usize>> = starts
            .zip(ends.iter().copied().chain([ny]))
            .map(|(a, b)| a..b)
            .collect();
        (next != blocks).then_some(next)
    }

    /// Folds a pass's times into the rows' smoothed costs: each block's rows at its time
    /// per row.
    fn measure(&mut self, blocks: &[Range<usize>], seconds: &[f64]) {
        let first = self.cost.is_empty();
        if first {
            self.cost = vec![0.0; blocks.last().map_or(0, |b| b.end)];
        }
        for (rows, &t) in blocks.iter().zip(seconds) {
            let per_row = t / rows.len().max(1) as f64;
            for c in &mut self.cost[rows.clone()] {
                *c = if first {
                    per_row
                } else {
                    *c + SMOOTHING * (per_row - *c)
                };
            }
        }
    }
}

/// The ends of the first `n - 1` of `n` blocks that split the total of `cost` (one value
/// per row) most evenly, each block keeping at least `fewest` rows (`n * fewest` at most
/// the rows).
fn even_cost_ends(cost: &[f64], n: usize, fewest: usize) -> Vec<usize> {
    let ny = cost.len();
    let total: f64 = cost.iter().sum();
    let mut ends = Vec::with_capacity(n - 1);
    let (mut row, mut below) = (0, 0.0);
    for b in 1..n {
        let target = total * b as f64 / n as f64;
        // The row boundary whose cost above it is nearest the target.
        while row < ny && below + cost[row] <= target {
            below += cost[row];
            row += 1;
        }
        let mut end = row;
        if row < ny && target - below > below + cost[row] - target {
            end = row + 1;
        }
        let lo = ends.last().map_or(0, |&e| e) + fewest;
        ends.push(end.clamp(lo, ny - fewest * (n - b)));
    }
    ends
}

/// The next value of a SplitMix64 generator.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn measured_boundaries_split_the_cost_evenly() {
        // Rows 0..1000 cost twice what rows 1000..2000 do: the threads finish together
        // where 2 e = 2 (1000 - e) + 1000, at e = 750.
        let mut b = Balancer::new(Balance::Measured);
        let mut blocks = vec![0..1000, 1000..2000];
        let time = |r: &Range<usize>| r.clone().map(|j| if j < 1000 { 2.0 } else { 1.0 }).sum();
        for _ in 0..60 {
            let seconds: Vec<f64> = blocks.iter().map(time).collect();
            if let Some(next) = b.next(&blocks, &seconds) {
                blocks = next;
            }
        }
        assert_eq!(blocks[0].start, 0);
        assert_eq!(blocks[1].end, 2000);
        assert_eq!(blocks[0].end, blocks[1].start);
        assert!((blocks[0].end as i64 - 750).abs() <= 2, "{blocks:?}");
        let t: Vec<f64> = blocks.iter().map(time).collect();
        assert!((t[0] / t[1] - 1.0).abs() < 0.01, "{t:?}");
    }

    #[test]
    fn no_block_falls_below_half_its_share() {
        let mut b = Balancer::new(Balance::Measured);
        let blocks = vec![0..300, 300..600, 600..900];
        // The first block a hundred times slower a row: its rows go to two blocks of
        // 150, the fewest, and the third takes the rest.
        let next = b.next(&blocks, &[300.0, 3.0, 3.0]).unwrap();
        assert_eq!(next, vec![0..150, 150..300, 300..900]);
        // Even cost keeps the split.
        let mut b = Balancer::new(Balance::Measured);
        assert_eq!(b.next(&blocks, &[3.0, 3.0, 3.0]), None);
        // Even keeps it whatever the times.
        let mut b = Balancer::new(Balance::Even);
        assert_eq!(b.next(&blocks, &[300.0, 3.0, 3.0]), None);
    }

    #[test]
    fn shuffled_blocks_cover_the_rows_with_two_or_more_each() {
        let mut b = Balancer::new(Balance::Shuffled(7));
        let mut blocks = vec![0..3, 3..6, 6..9, 9..13];
        let mut seen = std::collections::HashSet::new();
        for _ in 0..200 {
            if let Some(next) = b.next(&blocks, &[1.0; 4]) {
                blocks = next;
            }
            assert_eq!(blocks.len(), 4);
            assert_eq!(blocks[0].start, 0);
            assert_eq!(blocks[3].end, 13);
            for w in blocks.windows(2) {
                assert_eq!(w[0].end, w[1].start);
            }
            assert!(blocks.iter().all(|r| r.len() >= 2), "{blocks:?}");
            seen.insert(blocks.clone());
        }
        // 13 rows in 4 blocks of 2 or more: C(8, 3) = 56 splits; most are drawn.
        assert!(seen.len() > 40, "{}", seen.len());
    }
}
