//! `[robot_noise]`: pose repeatability, encoder noise and the joints' gear backlash.

use super::context::Ctx;
use super::raw::{RawBacklash, RawRobotNoise};
use crate::error::Result;
use crate::math::{deg, mm};
use crate::probing::lost_motion::LostMotion;
use crate::probing::robot_noise::RobotNoise;
use crate::robot::Joints;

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

/// The largest backlash accepted, arcsec: 1° is a worn-out gear train, not a robot.
pub const MAX_BACKLASH_ARCSEC: f64 = 3600.0;

/// The joints' lost motion: `backlash_arcsec`, one value for every joint or one per
/// joint, each zero or positive and at most [`MAX_BACKLASH_ARCSEC`].
pub(super) fn validate_lost_motion(n: &RawRobotNoise, ctx: &Ctx<'_>) -> Result<LostMotion> {
    const KEY: &str = "robot_noise.backlash_arcsec";
    let joints = Joints::zeros().len();
    let values = match &n.backlash_arcsec {
        RawBacklash::Every(b) => vec![*b; joints],
        RawBacklash::PerJoint(v) if v.len() == joints => v.clone(),
        RawBacklash::PerJoint(v) => {
            return Err(ctx.bad(
                KEY,
                format!(
                    "give one value for every joint or {joints} values, one per joint (got {})",
                    v.len()
                ),
            ));
        }
    };
    let mut backlash = Joints::zeros();
    for (i, &b) in values.iter().enumerate() {
        let b = ctx.non_negative(KEY, b)?;
        if b > MAX_BACKLASH_ARCSEC {
            return Err(ctx.bad(
                KEY,
                format!(
                    "joint {}: {b} arcsec is more than {MAX_BACKLASH_ARCSEC} arcsec (1°), not a working gear train",
                    i + 1
                ),
            ));
        }
        backlash[i] = deg(b / 3600.0);
    }
    Ok(LostMotion { backlash })
}
