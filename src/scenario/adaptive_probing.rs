//! `[adaptive_probing]`: the settings of adaptive probing ([`crate::adaptive`]).

use super::RawScenario;
use super::context::Ctx;
use crate::adaptive::{AdaptiveSettings, MAX_TOUCHES};
use crate::error::Result;
use crate::math::mm;

/// The settings of `raw.adaptive_probing`, SI units; `None` when the table is absent or
/// `enabled = false`.
///
/// # Errors
/// [`crate::Error::Config`] naming the key: a non-positive target or residual limit,
/// `min_touches` below 5, `max_touches` below `min_touches` or above
/// [`MAX_TOUCHES`], `stop_confidence` outside [0, 1), or adaptive probing in an
/// identification study.
pub(super) fn validate(raw: &RawScenario, ctx: &Ctx<'_>) -> Result<Option<AdaptiveSettings>> {
    let Some(a) = raw.adaptive_probing.as_ref().filter(|a| a.enabled) else {
        return Ok(None);
    };
    if raw.identification.is_some() {
        return Err(ctx.bad(
            "adaptive_probing.enabled",
            "adaptive probing is not simulated in identification studies".into(),
        ));
    }
    let target_std = mm(ctx.positive("adaptive_probing.target_std_mm", a.target_std_mm)?);
    let residual_limit =
        mm(ctx.positive("adaptive_probing.residual_limit_mm", a.residual_limit_mm)?);
    if a.min_touches < 5 {
        return Err(ctx.bad(
            "adaptive_probing.min_touches",
            format!(
                "{} touches leave a sphere fit no redundancy to estimate its noise; use at least 5",
                a.min_touches
            ),
        ));
    }
    if a.max_touches < a.min_touches || a.max_touches > MAX_TOUCHES {
        return Err(ctx.bad(
            "adaptive_probing.max_touches",
            format!(
                "{} must be at least min_touches ({}) and at most {MAX_TOUCHES}",
                a.max_touches, a.min_touches
            ),
        ));
    }
    let stop_confidence =
        ctx.non_negative("adaptive_probing.stop_confidence", a.stop_confidence)?;
    if stop_confidence >= 1.0 {
        return Err(ctx.bad(
            "adaptive_probing.stop_confidence",
            format!("{stop_confidence} must be below 1 (0: no margin)"),
        ));
    }
    Ok(Some(AdaptiveSettings {
        target_std,
        min_touches: a.min_touches,
        max_touches: a.max_touches,
        residual_limit,
        stop_confidence,
    }))
}
