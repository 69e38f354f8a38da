//! `[robot_noise]`: pose repeatability and encoder noise.

use super::context::Ctx;
use super::raw::RawRobotNoise;
use crate::error::Result;
use crate::math::{deg, mm};
use crate::probing::robot_noise::RobotNoise;

/// The robot noise model: ISO 9283 RP turned into a per-axis σ.
pub(super) fn validate(n: &RawRobotNoise, ctx: &Ctx<'_>) -> Result<RobotNoise> {
    Ok(RobotNoise {
        flange_sigma: mm(
            ctx.non_negative("robot_noise.repeatability_rp_mm", n.repeatability_rp_mm)?
        ) / RobotNoise::RP_PER_SIGMA,
        joint_sigma: deg(ctx.non_negative(
            "robot_noise.joint_encoder_sigma_deg",
            n.joint_encoder_sigma_deg,
        )?),
    })
}
