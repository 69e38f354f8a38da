//! `[controller]`: approach speed, servo timing and what is recorded.

use super::context::Ctx;
use super::raw::RawController;
use crate::error::Result;
use crate::math::mm;
use crate::probing::controller::ControllerModel;

/// The controller model, SI units.
pub(super) fn validate(c: &RawController, ctx: &Ctx<'_>) -> Result<ControllerModel> {
    Ok(ControllerModel {
        approach_speed: mm(ctx.positive("controller.approach_speed_mm_s", c.approach_speed_mm_s)?),
        cycle: ctx.non_negative("controller.cycle_ms", c.cycle_ms)? * 1e-3,
        latency: ctx.non_negative("controller.latency_ms", c.latency_ms)? * 1e-3,
        recording: c.recording.into(),
        deceleration: mm(ctx.positive("controller.deceleration_mm_s2", c.deceleration_mm_s2)?),
    })
}
