//! `[operator]`: the manual operator of the four-point method.

use super::context::Ctx;
use super::raw::RawOperator;
use crate::error::Result;
use crate::math::{Vec3, mm};
use crate::probing::operator::OperatorModel;

/// The operator model, SI units, with a unit line of sight.
pub(super) fn validate(o: &RawOperator, ctx: &Ctx<'_>) -> Result<OperatorModel> {
    let view = Vec3::new(
        o.view_direction[0],
        o.view_direction[1],
        o.view_direction[2],
    );
    if !view.iter().all(|v| v.is_finite()) || view.norm() < 1e-9 {
        return Err(ctx.bad(
            "operator.view_direction",
            "must be a non-zero direction".into(),
        ));
    }
    Ok(OperatorModel {
        lateral_sigma: mm(ctx.non_negative("operator.lateral_sigma_mm", o.lateral_sigma_mm)?),
        depth_sigma: mm(ctx.non_negative("operator.depth_sigma_mm", o.depth_sigma_mm)?),
        jog_increment: mm(ctx.non_negative("operator.jog_increment_mm", o.jog_increment_mm)?),
        pin_wobble_sigma: mm(
            ctx.non_negative("operator.pin_wobble_sigma_mm", o.pin_wobble_sigma_mm)?
        ),
        view_direction: view.normalize(),
    })
}
