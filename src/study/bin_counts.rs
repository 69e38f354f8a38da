//! The counts of a histogram's occupied bins, by bin index: a dense array over the span
//! of the bins met so far (a study adds millions of values to a few thousand bins near
//! each other, where a tree's lookups miss the cache), with the bins beyond
//! [`MAX_DENSE`] of that span in a tree. It reads and writes as the map from bin to
//! count, so that shards written by one build merge in another.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The most bins the dense array spans (256 KiB of counts: 0.1 % bins from 1e-9 to
/// 1e5 mm fit).
pub const MAX_DENSE: usize = 1 << 15;

/// Counts per bin index.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(from = "BTreeMap<i32, u64>", into = "BTreeMap<i32, u64>")]
pub struct BinCounts {
    /// The bin of `dense[0]`.
    first: i32,
    /// The counts of bins `first ..`, zero where none fell.
    dense: Vec<u64>,
    /// The bins outside the dense span that would have made it wider than [`MAX_DENSE`].
    beyond: BTreeMap<i32, u64>,
    /// The sum of all counts.
    total: u64,
}

impl BinCounts {
    /// Adds `n` values to bin `bin`.
    #[inline]
    pub fn add(&mut self, bin: i32, n: u64) {
        self.total += n;
        if self.dense.is_empty() {
            self.first = bin;
            self.dense.push(n);
            return;
        }
        let i = i64::from(bin) - i64::from(self.first);
        if let Ok(i) = usize::try_from(i) {
            if let Some(count) = self.dense.get_mut(i) {
                *count += n;
                return;
            }
        }
        let last = i64::from(self.first) + self.dense.len() as i64 - 1;
        let (lo, hi) = (
            i64::from(bin).min(i64::from(self.first)),
            i64::from(bin).max(last),
        );
        if hi - lo + 1 > MAX_DENSE as i64 {
            *self.beyond.entry(bin).or_default() += n;
        } else if i64::from(bin) < i64::from(self.first) {
            let grow = (i64::from(self.first) - i64::from(bin)) as usize;
            self.dense.splice(0..0, std::iter::repeat_n(0, grow));
            self.first = bin;
            self.dense[0] += n;
        } else {
            self.dense.resize((hi - lo + 1) as usize, 0);
            let i = (i64::from(bin) - i64::from(self.first)) as usize;
            self.dense[i] += n;
        }
    }

    /// The sum of all counts.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// The occupied bins and their counts, ascending.
    pub fn entries(&self) -> Vec<(i32, u64)> {
        let dense = self
            .dense
            .iter()
            .enumerate()
            .filter(|(_, n)| **n > 0)
            .map(|(i, n)| (self.first + i as i32, *n));
        let mut all: Vec<(i32, u64)> = dense
            .chain(self.beyond.iter().map(|(b, n)| (*b, *n)))
            .collect();
        all.sort_unstable_by_key(|(b, _)| *b);
        all
    }
}

impl PartialEq for BinCounts {
    /// The same counts in the same bins, however they are stored.
    fn eq(&self, other: &Self) -> bool {
        self.total == other.total && self.entries() == other.entries()
    }
}

impl From<BTreeMap<i32, u64>> for BinCounts {
    fn from(map: BTreeMap<i32, u64>) -> Self {
        let mut counts = BinCounts::default();
        for (b, n) in map {
            counts.add(b, n);
        }
        counts
    }
}

impl From<BinCounts> for BTreeMap<i32, u64> {
    fn from(counts: BinCounts) -> Self {
        counts.entries().into_iter().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Any order of adds, bins far apart (beyond the dense span) and a round trip through
    /// the map give the counts a map gives.
    #[test]
    fn counts_are_the_maps_whatever_the_order_and_span() {
        let bins: Vec<i32> = (0..5000)
            .map(|i: i64| ((i * 7919) % 2003 - 1000) as i32)
            .chain([-40_000, 90_000, 12, 12, -1_000_000])
            .collect();
        let mut map: BTreeMap<i32, u64> = BTreeMap::new();
        let mut forwards = BinCounts::default();
        let mut backwards = BinCounts::default();
        for &b in &bins {
            *map.entry(b).or_default() += 1;
            forwards.add(b, 1);
        }
        for &b in bins.iter().rev() {
            backwards.add(b, 1);
        }
        let expected: Vec<(i32, u64)> = map.iter().map(|(b, n)| (*b, *n)).collect();
        assert_eq!(forwards.entries(), expected);
        assert_eq!(forwards, backwards);
        assert_eq!(forwards.total(), bins.len() as u64);
        assert!(
            !forwards.beyond.is_empty(),
            "some bins lie beyond the dense span"
        );
        assert!(forwards.dense.len() <= MAX_DENSE);
        let round_trip = BinCounts::from(BTreeMap::from(forwards.clone()));
        assert_eq!(round_trip, forwards);
    }
}
