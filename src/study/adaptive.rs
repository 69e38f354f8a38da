//! The adaptive Monte Carlo procedure of JCGM 101 (GUM Supplement 1) §7.9.
//!
//! Batches of `M = max(J, 10⁴)` trials, `J = ⌈100/(1 − p)⌉` for coverage `p` (0.95:
//! 2000, so 10⁴). After each batch `h ≥ 2`, the standard deviation over batches of each
//! of the estimate `y`, its standard uncertainty `u(y)` and the coverage interval ends
//! `y_low`, `y_high` is `s = √(Σ(v_r − v̄)² / (h(h − 1)))`. With `u(y) = c·10^ℓ`, `c` of
//! `n_dig` significant digits, `δ = ½·10^ℓ`; stop when `2s ≤ δ` for all four. The result
//! is reported from all `h·M` trials pooled.

/// What one batch says about the watched figure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatchSummary {
    /// The estimate (mean).
    pub estimate: f64,
    /// Its standard uncertainty (standard deviation of the values).
    pub uncertainty: f64,
    /// Lower end of the 95 % coverage interval (2.5 % quantile).
    pub low: f64,
    /// Upper end (97.5 % quantile).
    pub high: f64,
}

/// Trials per batch for coverage probability `p`: `max(⌈100/(1 − p)⌉, 10⁴)`.
pub fn batch_size(p: f64) -> u64 {
    ((100.0 / (1.0 - p)).ceil() as u64).max(10_000)
}

/// The stopping rule.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveRule {
    /// Significant digits wanted.
    pub digits: u32,
    batches: Vec<BatchSummary>,
}

impl AdaptiveRule {
    /// A rule for `digits` significant digits.
    pub fn new(digits: u32) -> Self {
        AdaptiveRule {
            digits,
            batches: Vec::new(),
        }
    }

    /// Records a batch; returns whether to stop.
    pub fn add(&mut self, batch: BatchSummary) -> bool {
        self.batches.push(batch);
        self.should_stop()
    }

    /// The number of batches so far.
    pub fn batches(&self) -> usize {
        self.batches.len()
    }

    /// The tolerance `δ = ½·10^ℓ` for the pooled uncertainty `u`.
    pub fn tolerance(&self, u: f64) -> f64 {
        if u <= 0.0 || !u.is_finite() {
            return 0.0;
        }
        let l = u.log10().floor() as i32 - (self.digits as i32 - 1);
        0.5 * 10f64.powi(l)
    }

    /// `s` of one of the four figures over the batches.
    fn spread(&self, f: impl Fn(&BatchSummary) -> f64) -> f64 {
        let h = self.batches.len() as f64;
        let mean = self.batches.iter().map(&f).sum::<f64>() / h;
        (self
            .batches
            .iter()
            .map(|b| (f(b) - mean).powi(2))
            .sum::<f64>()
            / (h * (h - 1.0)))
            .sqrt()
    }

    /// Whether the batches so far are enough.
    pub fn should_stop(&self) -> bool {
        if self.batches.len() < 2 {
            return false;
        }
        let h = self.batches.len() as f64;
        let u = self.batches.iter().map(|b| b.uncertainty).sum::<f64>() / h;
        let delta = self.tolerance(u);
        [
            self.spread(|b| b.estimate),
            self.spread(|b| b.uncertainty),
            self.spread(|b| b.low),
            self.spread(|b| b.high),
        ]
        .iter()
        .all(|s| 2.0 * s <= delta)
    }
}
