//! A scalar random parameter: fixed, normal or uniform, with `sample` and `mean`.
//!
//! In TOML (externally tagged, units in the enclosing key):
//!
//! ```toml
//! a = { fixed = 0.1 }
//! b = { normal = { mean = 0.0, std = 0.05 } }
//! c = { uniform = { low = -0.1, high = 0.1 } }
//! ```

use rand::distr::{Distribution as _, StandardUniform};
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// A distribution of one scalar.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Distribution {
    /// Always this value.
    Fixed(f64),
    /// Gaussian.
    Normal {
        /// Mean, in the unit of the quantity it draws.
        mean: f64,
        /// Standard deviation (≥ 0).
        std: f64,
    },
    /// Uniform on `[low, high]`.
    Uniform {
        /// Lower end, in the unit of the quantity it draws.
        low: f64,
        /// Upper end (≥ `low`).
        high: f64,
    },
}

impl Default for Distribution {
    fn default() -> Self {
        Distribution::Fixed(0.0)
    }
}

impl Distribution {
    /// One draw. Every kind consumes one number from `rng` (a fixed value too), so that
    /// the draws after it do not depend on the distribution's kind or parameters.
    pub fn sample<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        match *self {
            Distribution::Fixed(v) => {
                let _: f64 = StandardUniform.sample(rng);
                v
            }
            Distribution::Normal { mean, std } => {
                let z: f64 = StandardNormal.sample(rng);
                mean + std * z
            }
            Distribution::Uniform { low, high } => {
                let u: f64 = StandardUniform.sample(rng);
                low + (high - low) * u
            }
        }
    }

    /// The mean.
    pub fn mean(&self) -> f64 {
        match *self {
            Distribution::Fixed(v) => v,
            Distribution::Normal { mean, .. } => mean,
            Distribution::Uniform { low, high } => 0.5 * (low + high),
        }
    }

    /// Checks the parameters: finite, `std ≥ 0`, `low ≤ high`. Returns what is wrong.
    pub fn validate(&self) -> Result<(), String> {
        match *self {
            Distribution::Fixed(v) if !v.is_finite() => {
                Err(format!("fixed value {v} is not finite"))
            }
            Distribution::Normal { mean, std }
                if !(mean.is_finite() && std.is_finite() && std >= 0.0) =>
            {
                Err(format!(
                    "normal needs a finite mean and std ≥ 0 (got mean {mean}, std {std})"
                ))
            }
            Distribution::Uniform { low, high }
                if !(low.is_finite() && high.is_finite() && low <= high) =>
            {
                Err(format!(
                    "uniform needs finite low ≤ high (got {low}, {high})"
                ))
            }
            _ => Ok(()),
        }
    }
}
