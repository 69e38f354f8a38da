//! What a group's touches say about its centre, and whether that is enough.
//!
//! The estimate is the free-radius geometric sphere fit of the group's ball-centre
//! positions (the first step of the two-step methods), its noise `s² = SSR/(n − 4)` and
//! the standard uncertainty of the centre along its worst direction, `√(s²·λ_max((JᵀJ)⁻¹))`
//! ([`center_information_inverse`]). A touch farther than the residual limit from the
//! fitted sphere is set aside when the others fit within the limit without it.

use super::settings::{AdaptiveSettings, MAX_TOUCHES};
use crate::calibration::group_fit::center_information_inverse;
use crate::calibration::sphere_fit_geometric::fit_geometric;
use crate::math::Vec3;
use crate::stats::chi_square_cdf;

/// Unknowns of a free-radius sphere fit.
const FIT_UNKNOWNS: usize = 4;

/// The fitted state of one group.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupEstimate {
    /// The fitted centre, metres (same frame as the touches).
    pub centre: Vec3,
    /// The fitted radius, metres.
    pub radius: f64,
    /// The centre's standard uncertainty along its worst direction from the data's own
    /// noise, metres (NaN without a redundant touch).
    pub std: f64,
    /// The RMS residual `√(SSR/(n − 4))`, metres (NaN without a redundant touch).
    pub noise: f64,
    /// The largest |residual| of the touches in the fit, metres.
    pub worst_residual: f64,
    /// The touches the fit used.
    pub touches: usize,
    /// The touch (index into the group's touches) left out as a wrong contact, if one
    /// was.
    pub set_aside: Option<usize>,
    /// Its distance from the fitted sphere, metres (0 when none was set aside).
    pub set_aside_residual: f64,
    /// `SSR`, square metres.
    ssr: f64,
    /// `λ_max((JᵀJ)⁻¹)` of the centre, dimensionless.
    information_inverse_max: f64,
}

impl GroupEstimate {
    /// Degrees of freedom of the noise estimate.
    pub fn dof(&self) -> usize {
        self.touches.saturating_sub(FIT_UNKNOWNS)
    }

    /// The centre's standard uncertainty the stopping rule compares with the target,
    /// metres: [`GroupEstimate::std`] with the noise replaced by its one-sided
    /// `confidence` upper bound `√(SSR/χ²_{dof}(1 − confidence))` when `confidence > 0`.
    /// Infinite without a redundant touch.
    pub fn stopping_std(&self, confidence: f64) -> f64 {
        let dof = self.dof();
        if dof == 0 {
            return f64::INFINITY;
        }
        let variance = if confidence > 0.0 {
            self.ssr / chi_square_quantile(1.0 - confidence, dof as f64)
        } else {
            self.ssr / dof as f64
        };
        (variance * self.information_inverse_max).sqrt()
    }
}

/// Why a group stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// Its centre is known to the target (after the minimum count).
    TargetReached,
    /// The maximum count was reached before the target.
    MaxTouches,
    /// The maximum count was reached with a residual still above the limit: the group is
    /// flagged (a wrong contact the extra touches could not isolate).
    ResidualTooHigh,
}

/// How a group ended: why, and its last estimate (none when too few touches succeeded
/// to fit a sphere).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupOutcome {
    /// Why it stopped.
    pub reason: StopReason,
    /// Its last estimate.
    pub estimate: Option<GroupEstimate>,
}

/// The free-radius fit of `points` (`skip`: one index left out), or `None` with fewer
/// than 4 points or a failed fit.
fn fit(points: &[Vec3], skip: Option<usize>) -> Option<GroupEstimate> {
    let mut buffer = [Vec3::zeros(); MAX_TOUCHES];
    let mut n = 0;
    for (i, p) in points.iter().enumerate() {
        if Some(i) != skip && n < MAX_TOUCHES {
            buffer[n] = *p;
            n += 1;
        }
    }
    let used = &buffer[..n];
    if n < FIT_UNKNOWNS {
        return None;
    }
    let sphere = fit_geometric(used).ok()?.sphere;
    let residual = |p: &Vec3| (p - sphere.center).norm() - sphere.radius;
    let ssr: f64 = used.iter().map(|p| residual(p).powi(2)).sum();
    let worst_residual = used.iter().map(|p| residual(p).abs()).fold(0.0, f64::max);
    let information_inverse_max = center_information_inverse(used, &sphere, true)
        .map_or(f64::INFINITY, |m| m.symmetric_eigenvalues().max());
    let dof = n - FIT_UNKNOWNS;
    let (noise, std) = if dof > 0 {
        let s2 = ssr / dof as f64;
        (s2.sqrt(), (s2 * information_inverse_max).sqrt())
    } else {
        (f64::NAN, f64::NAN)
    };
    let set_aside_residual = skip.map_or(0.0, |i| residual(&points[i]).abs());
    Some(GroupEstimate {
        centre: sphere.center,
        radius: sphere.radius,
        std,
        noise,
        worst_residual,
        touches: n,
        set_aside: skip,
        set_aside_residual,
        ssr,
        information_inverse_max,
    })
}

/// The estimate of a group from its touches `points` (ball-centre positions): the fit of
/// all of them, or, when a touch is farther than `residual_limit` (metres) from it and
/// at least 6 touches were made, the fit without the worst touch if that one fits every
/// remaining touch within the limit. `None` with fewer than 4 touches or a failed fit.
pub fn estimate(points: &[Vec3], residual_limit: f64) -> Option<GroupEstimate> {
    let all = fit(points, None)?;
    if all.worst_residual <= residual_limit || points.len() < FIT_UNKNOWNS + 2 {
        return Some(all);
    }
    let worst = points
        .iter()
        .map(|p| ((p - all.centre).norm() - all.radius).abs())
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |best, (i, r)| {
            if r > best.1 { (i, r) } else { best }
        })
        .0;
    match fit(points, Some(worst)) {
        Some(without) if without.worst_residual <= residual_limit => Some(without),
        _ => Some(all),
    }
}

/// Whether a group with estimate `estimate` after `attempted` touches (faults included)
/// stops, and why; `None`: it goes on.
pub fn stop_reason(
    estimate: Option<&GroupEstimate>,
    attempted: usize,
    settings: &AdaptiveSettings,
) -> Option<StopReason> {
    let residual_ok = estimate.is_some_and(|e| e.worst_residual <= settings.residual_limit);
    if let Some(e) = estimate {
        if residual_ok
            && e.touches >= settings.min_touches
            && e.stopping_std(settings.stop_confidence) <= settings.target_std
        {
            return Some(StopReason::TargetReached);
        }
    }
    if attempted >= settings.max_touches {
        return Some(if residual_ok || estimate.is_none() {
            StopReason::MaxTouches
        } else {
            StopReason::ResidualTooHigh
        });
    }
    None
}

/// The `p` quantile of the χ² distribution with `k` degrees of freedom (bisection on
/// [`chi_square_cdf`] to a relative 1e-10).
pub fn chi_square_quantile(p: f64, k: f64) -> f64 {
    let (mut lo, mut hi) = (0.0_f64, k.max(1.0));
    while chi_square_cdf(hi, k) < p {
        hi *= 2.0;
    }
    while hi - lo > 1e-10 * hi {
        let mid = 0.5 * (lo + hi);
        if chi_square_cdf(mid, k) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}
