//! The adaptive Monte Carlo procedure of JCGM 101 (GUM Supplement 1) §7.9.
//!
//! Batches `h = 1, 2, …` of `M = max(J, 10⁴)` trials, `J = ⌈100/(1 − p)⌉` for coverage
//! `p` (0.95: 2000, so 10⁴). Each batch gives, for every watched method and stylus, the
//! estimate `y`, its standard uncertainty `u(y)` and the 95 % coverage interval ends
//! `y_low`, `y_high` of the watched metric ([`BatchSummary`]). After `h ≥ 2` batches the
//! standard deviation of the mean of each of the four over the batches is
//! `s = √(Σ(v_r − v̄)² / (h(h − 1)))`. The tolerance comes from the *pooled* `u(y)`, the
//! standard deviation of all the values of the `h` batches together
//! ([`pooled_uncertainty`]): with `u(y) = c·10^ℓ`, `c` of `n_dig` significant digits,
//! `δ = ½·10^ℓ`. The procedure stops when `2s ≤ δ` for all four figures of **every**
//! watched method and stylus (pairs without values are skipped). The result is reported
//! from all `h·M` trials pooled.
//!
//! The rule is global: it needs every batch. A sharded run therefore runs fixed batches
//! and `merge` applies the rule ([`AdaptiveRule::verdict`]) to all of them, estimating
//! from `s ∝ 1/√h` how many more batches it would need when the digits are not reached.

use super::accumulator::Statistic;
use serde::{Deserialize, Serialize};

/// What one batch says about the watched metric of one method and stylus.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BatchSummary {
    /// The number of values in the batch (for pooling).
    pub count: u64,
    /// The estimate `y` (mean).
    pub estimate: f64,
    /// Its standard uncertainty `u(y)` (sample standard deviation of the values).
    pub uncertainty: f64,
    /// Lower end of the 95 % coverage interval (2.5 % quantile).
    pub low: f64,
    /// Upper end (97.5 % quantile).
    pub high: f64,
}

impl BatchSummary {
    /// The summary of a batch's values of one method and stylus; `None` with fewer than
    /// two values (no standard deviation).
    pub fn of(s: &Statistic) -> Option<BatchSummary> {
        if s.count() < 2 {
            return None;
        }
        Some(BatchSummary {
            count: s.count(),
            estimate: s.mean(),
            uncertainty: s.std(),
            low: s.quantile(0.025),
            high: s.quantile(0.975),
        })
    }

    /// The four figures the rule watches: `y`, `u(y)`, `y_low`, `y_high`.
    pub fn figures(&self) -> [f64; 4] {
        [self.estimate, self.uncertainty, self.low, self.high]
    }
}

/// The names of [`BatchSummary::figures`], for messages.
pub const FIGURE_NAMES: [&str; 4] = ["mean", "std", "p2.5", "p97.5"];

/// Trials per batch for coverage probability `p`: `max(⌈100/(1 − p)⌉, 10⁴)`.
pub fn batch_size(p: f64) -> u64 {
    ((100.0 / (1.0 - p)).ceil() as u64).max(10_000)
}

/// The standard deviation of all the values of `batches` together (not the mean of the
/// batches' standard deviations): from each batch's count `n_r`, mean `m_r` and
/// standard deviation `s_r`, `√((Σ(n_r − 1)s_r² + Σn_r(m_r − m̄)²) / (N − 1))` with
/// `N = Σn_r` and `m̄` the pooled mean. NaN with fewer than two values.
pub fn pooled_uncertainty(batches: &[BatchSummary]) -> f64 {
    let n: f64 = batches.iter().map(|b| b.count as f64).sum();
    if n < 2.0 {
        return f64::NAN;
    }
    let mean = batches
        .iter()
        .map(|b| b.count as f64 * b.estimate)
        .sum::<f64>()
        / n;
    let within: f64 = batches
        .iter()
        .map(|b| (b.count as f64 - 1.0) * b.uncertainty.powi(2))
        .sum();
    let between: f64 = batches
        .iter()
        .map(|b| b.count as f64 * (b.estimate - mean).powi(2))
        .sum();
    ((within + between) / (n - 1.0)).sqrt()
}

/// The standard deviation of the mean of `values` (one per batch):
/// `√(Σ(v_r − v̄)² / (h(h − 1)))`; NaN with fewer than two.
pub fn spread(values: &[f64]) -> f64 {
    let h = values.len() as f64;
    if values.len() < 2 {
        return f64::NAN;
    }
    let mean = values.iter().sum::<f64>() / h;
    (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (h * (h - 1.0))).sqrt()
}

/// The tolerance `δ = ½·10^ℓ` for `digits` significant digits of `u = c·10^ℓ`
/// (`ℓ = ⌊log₁₀ u⌋ − digits + 1`); 0 for `u ≤ 0` or not finite.
pub fn tolerance(digits: u32, u: f64) -> f64 {
    if u <= 0.0 || !u.is_finite() {
        return 0.0;
    }
    let l = u.log10().floor() as i32 - (digits as i32 - 1);
    0.5 * 10f64.powi(l)
}

/// What the rule says about one watched method and stylus.
#[derive(Debug, Clone, PartialEq)]
pub struct PairVerdict {
    /// The pair's index in the batches' summaries.
    pub pair: usize,
    /// The batches with values for this pair.
    pub batches: usize,
    /// The pooled `u(y)` of all its values.
    pub pooled_uncertainty: f64,
    /// `δ` from the pooled `u(y)`.
    pub tolerance: f64,
    /// `s` of each of [`BatchSummary::figures`] over the batches.
    pub spreads: [f64; 4],
    /// Whether `2s ≤ δ` for all four.
    pub stable: bool,
    /// The batches this pair needs in all: its batches when stable, else
    /// `⌈h·(2s/δ)²⌉` for the worst figure (from `s ∝ 1/√h`, `δ` assumed fixed); `None`
    /// when that cannot be estimated (fewer than two batches, or `δ = 0`).
    pub batches_needed: Option<u64>,
}

/// What the rule says about all the batches so far.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// Significant digits wanted.
    pub digits: u32,
    /// Batches so far.
    pub batches: usize,
    /// Every watched pair that has values, in pair order.
    pub pairs: Vec<PairVerdict>,
    /// Whether the requested digits are reached: at least two batches, at least one
    /// pair with values, and every such pair stable.
    pub reached: bool,
    /// Further batches needed (0 when reached): the largest of the pairs' estimates
    /// minus the batches so far; `None` when some pair's need cannot be estimated.
    pub more_batches: Option<u64>,
}

impl Verdict {
    /// The pair and figure (an index into [`BatchSummary::figures`]) with the largest
    /// `2s/δ`: the furthest from the goal; `None` without pairs or spreads.
    pub fn worst(&self) -> Option<(&PairVerdict, usize)> {
        let ratio = |p: &PairVerdict, i: usize| {
            if p.tolerance > 0.0 {
                2.0 * p.spreads[i] / p.tolerance
            } else if p.spreads[i] > 0.0 {
                f64::INFINITY
            } else {
                0.0
            }
        };
        self.pairs
            .iter()
            .flat_map(|p| (0..4).map(move |i| (p, i)))
            .filter(|(p, i)| !ratio(p, *i).is_nan())
            .max_by(|a, b| ratio(a.0, a.1).total_cmp(&ratio(b.0, b.1)))
    }
}

/// The stopping rule over batches of summaries, one per watched pair (method and
/// stylus, flattened in a fixed order).
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveRule {
    /// Significant digits wanted.
    pub digits: u32,
    batches: Vec<Vec<Option<BatchSummary>>>,
}

impl AdaptiveRule {
    /// A rule for `digits` significant digits.
    pub fn new(digits: u32) -> Self {
        AdaptiveRule {
            digits,
            batches: Vec::new(),
        }
    }

    /// Records a batch: the summary of every watched pair (`None` where a pair has no
    /// values in this batch); returns whether to stop.
    pub fn add(&mut self, batch: Vec<Option<BatchSummary>>) -> bool {
        self.batches.push(batch);
        self.should_stop()
    }

    /// The number of batches so far.
    pub fn batches(&self) -> usize {
        self.batches.len()
    }

    /// The tolerance `δ = ½·10^ℓ` for the pooled uncertainty `u`.
    pub fn tolerance(&self, u: f64) -> f64 {
        tolerance(self.digits, u)
    }

    /// The verdict of one pair, `None` when it has no values in any batch.
    fn pair_verdict(&self, pair: usize) -> Option<PairVerdict> {
        let summaries: Vec<BatchSummary> = self
            .batches
            .iter()
            .filter_map(|b| b.get(pair).copied().flatten())
            .collect();
        if summaries.is_empty() {
            return None;
        }
        let h = summaries.len();
        let u = pooled_uncertainty(&summaries);
        let delta = self.tolerance(u);
        let spreads: [f64; 4] = std::array::from_fn(|i| {
            spread(&summaries.iter().map(|s| s.figures()[i]).collect::<Vec<_>>())
        });
        let stable = h >= 2 && spreads.iter().all(|s| 2.0 * s <= delta);
        let batches_needed = if stable {
            Some(h as u64)
        } else if h >= 2 && delta > 0.0 {
            let worst = spreads
                .iter()
                .map(|s| (2.0 * s / delta).powi(2))
                .fold(0.0, f64::max);
            Some(((h as f64 * worst).ceil() as u64).max(h as u64 + 1))
        } else {
            None
        };
        Some(PairVerdict {
            pair,
            batches: h,
            pooled_uncertainty: u,
            tolerance: delta,
            spreads,
            stable,
            batches_needed,
        })
    }

    /// What the rule says about the batches so far, for every pair.
    pub fn verdict(&self) -> Verdict {
        let pairs_count = self.batches.iter().map(Vec::len).max().unwrap_or(0);
        let pairs: Vec<PairVerdict> = (0..pairs_count)
            .filter_map(|p| self.pair_verdict(p))
            .collect();
        let h = self.batches.len();
        let reached = h >= 2 && !pairs.is_empty() && pairs.iter().all(|p| p.stable);
        let more_batches = if reached {
            Some(0)
        } else if h < 2 {
            // Not even the first check: at least two batches are needed.
            Some(2 - h as u64)
        } else if pairs.is_empty() {
            None
        } else {
            pairs
                .iter()
                .map(|p| p.batches_needed)
                .collect::<Option<Vec<u64>>>()
                .map(|needs| {
                    needs
                        .into_iter()
                        .max()
                        .unwrap_or(0)
                        .saturating_sub(h as u64)
                })
        };
        Verdict {
            digits: self.digits,
            batches: h,
            pairs,
            reached,
            more_batches,
        }
    }

    /// Whether the batches so far are enough.
    pub fn should_stop(&self) -> bool {
        self.verdict().reached
    }
}
