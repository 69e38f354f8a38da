//! Streaming statistics whose result does not depend on the order of the values, so that
//! a study gives bit-identical figures on any number of threads, and shards merged give
//! exactly what one run gives.
//!
//! - Sums are exact ([`ExactSum`]: Shewchuk's non-overlapping partials, as in Python's
//!   `math.fsum`), so the mean and standard deviation are correctly rounded functions of
//!   the multiset of values.
//! - Quantiles come from a histogram with logarithmic bins of relative width
//!   [`RELATIVE_BIN`] (0.1 %): memory is bounded by the span of the occupied bins (dense
//!   up to [`super::bin_counts::MAX_DENSE`] bins, a few thousand for any realistic
//!   spread, sparse beyond), independent of the number of trials, and a quantile is
//!   exact to within half a bin (0.05 %).

use super::bin_counts::BinCounts;
use serde::{Deserialize, Serialize};

/// An exactly rounded running sum.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ExactSum {
    partials: Vec<f64>,
}

impl ExactSum {
    /// Adds a finite value exactly.
    pub fn add(&mut self, mut x: f64) {
        let mut i = 0;
        for j in 0..self.partials.len() {
            let mut y = self.partials[j];
            if x.abs() < y.abs() {
                std::mem::swap(&mut x, &mut y);
            }
            let hi = x + y;
            let lo = y - (hi - x);
            if lo != 0.0 {
                self.partials[i] = lo;
                i += 1;
            }
            x = hi;
        }
        self.partials.truncate(i);
        self.partials.push(x);
    }

    /// Adds another exact sum.
    pub fn merge(&mut self, other: &ExactSum) {
        for &p in &other.partials {
            self.add(p);
        }
    }

    /// The correctly rounded value of the sum.
    pub fn value(&self) -> f64 {
        let p = &self.partials;
        let Some(mut n) = p.len().checked_sub(1) else {
            return 0.0;
        };
        let mut hi = p[n];
        let mut lo = 0.0;
        while n > 0 {
            n -= 1;
            let x = hi;
            let y = p[n];
            hi = x + y;
            let yr = hi - x;
            lo = y - yr;
            if lo != 0.0 {
                break;
            }
        }
        // Round half-even correction, as in CPython's fsum.
        if n > 0 && ((lo < 0.0 && p[n - 1] < 0.0) || (lo > 0.0 && p[n - 1] > 0.0)) {
            let y = lo * 2.0;
            let x = hi + y;
            if y == x - hi {
                hi = x;
            }
        }
        hi
    }
}

/// Relative width of a histogram bin.
pub const RELATIVE_BIN: f64 = 1e-3;

/// A sparse logarithmic histogram of signed values.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    positive: BinCounts,
    negative: BinCounts,
    zeros: u64,
}

fn bin_of(magnitude: f64) -> i32 {
    (magnitude.ln() / RELATIVE_BIN.ln_1p()).floor() as i32
}

fn bin_center(bin: i32) -> f64 {
    ((bin as f64 + 0.5) * RELATIVE_BIN.ln_1p()).exp()
}

impl Histogram {
    /// Adds a finite value.
    pub fn add(&mut self, x: f64) {
        if x > 0.0 {
            self.positive.add(bin_of(x), 1);
        } else if x < 0.0 {
            self.negative.add(bin_of(-x), 1);
        } else {
            self.zeros += 1;
        }
    }

    /// Adds another histogram.
    pub fn merge(&mut self, other: &Histogram) {
        for (b, n) in other.positive.entries() {
            self.positive.add(b, n);
        }
        for (b, n) in other.negative.entries() {
            self.negative.add(b, n);
        }
        self.zeros += other.zeros;
    }

    /// The number of values.
    pub fn count(&self) -> u64 {
        self.positive.total() + self.negative.total() + self.zeros
    }

    /// The `p` quantile (nearest rank), to within half a bin.
    pub fn quantile(&self, p: f64) -> f64 {
        let n = self.count();
        if n == 0 {
            return f64::NAN;
        }
        let rank = ((p * n as f64).ceil() as u64).clamp(1, n);
        let mut seen = 0;
        for (b, c) in self.negative.entries().into_iter().rev() {
            seen += c;
            if seen >= rank {
                return -bin_center(b);
            }
        }
        seen += self.zeros;
        if seen >= rank {
            return 0.0;
        }
        for (b, c) in self.positive.entries() {
            seen += c;
            if seen >= rank {
                return bin_center(b);
            }
        }
        f64::NAN
    }

    /// The fraction of values at or below `x` (to within a bin).
    pub fn fraction_at_or_below(&self, x: f64) -> f64 {
        let n = self.count();
        if n == 0 {
            return f64::NAN;
        }
        let below: u64 = self
            .bins()
            .iter()
            .filter(|(_, hi, _)| *hi <= x || (*hi == 0.0 && x >= 0.0))
            .map(|b| b.2)
            .sum();
        below as f64 / n as f64
    }

    /// The occupied bins as `(lower edge, upper edge, count)`, ascending (for plots).
    pub fn bins(&self) -> Vec<(f64, f64, u64)> {
        let w = RELATIVE_BIN.ln_1p();
        let mut out: Vec<(f64, f64, u64)> = self
            .negative
            .entries()
            .into_iter()
            .rev()
            .map(|(b, c)| (-((b as f64 + 1.0) * w).exp(), -((b as f64) * w).exp(), c))
            .collect();
        if self.zeros > 0 {
            out.push((0.0, 0.0, self.zeros));
        }
        out.extend(
            self.positive
                .entries()
                .into_iter()
                .map(|(b, c)| (((b as f64) * w).exp(), ((b as f64 + 1.0) * w).exp(), c)),
        );
        out
    }
}

/// Everything a summary reports about one figure.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Statistic {
    count: u64,
    sum: ExactSum,
    sum_sq: ExactSum,
    min: Option<f64>,
    max: Option<f64>,
    histogram: Histogram,
}

impl Statistic {
    /// Adds a value; non-finite values are ignored (they are counted as failures by the
    /// caller).
    pub fn add(&mut self, x: f64) {
        if !x.is_finite() {
            return;
        }
        self.count += 1;
        self.sum.add(x);
        self.sum_sq.add(x * x);
        self.min = Some(self.min.map_or(x, |m| m.min(x)));
        self.max = Some(self.max.map_or(x, |m| m.max(x)));
        self.histogram.add(x);
    }

    /// Adds another statistic.
    pub fn merge(&mut self, other: &Statistic) {
        self.count += other.count;
        self.sum.merge(&other.sum);
        self.sum_sq.merge(&other.sum_sq);
        self.min = match (self.min, other.min) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        self.max = match (self.max, other.max) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        };
        self.histogram.merge(&other.histogram);
    }

    /// The number of values.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The mean.
    pub fn mean(&self) -> f64 {
        if self.count == 0 {
            f64::NAN
        } else {
            self.sum.value() / self.count as f64
        }
    }

    /// The sample standard deviation.
    pub fn std(&self) -> f64 {
        if self.count < 2 {
            return f64::NAN;
        }
        let n = self.count as f64;
        let mean = self.sum.value() / n;
        ((self.sum_sq.value() - n * mean * mean).max(0.0) / (n - 1.0)).sqrt()
    }

    /// The `p` quantile (histogram, within 0.05 %).
    pub fn quantile(&self, p: f64) -> f64 {
        self.histogram.quantile(p)
    }

    /// The largest value.
    pub fn max(&self) -> f64 {
        self.max.unwrap_or(f64::NAN)
    }

    /// The smallest value.
    pub fn min(&self) -> f64 {
        self.min.unwrap_or(f64::NAN)
    }

    /// The histogram (for plots).
    pub fn histogram(&self) -> &Histogram {
        &self.histogram
    }
}
