//! `[procedure]`: the calibration orientations and the touch pattern.

use super::context::Ctx;
use super::raw::{RawConfiguration, RawProcedure};
use crate::error::Result;
use crate::math::{Mat3, abc_to_matrix, deg, mm, rot_x};
use crate::probing::procedure::{Procedure, random_orientations};
use crate::robot::Joints;

/// The procedure, SI units; `seed` draws random orientations, `ik_seed_deg` is
/// `robot.ik_seed_deg`.
pub(super) fn validate(
    pr: &RawProcedure,
    seed: u64,
    ik_seed_deg: [f64; 6],
    ctx: &Ctx<'_>,
) -> Result<Procedure> {
    if pr.touches_per_group < 4 {
        return Err(ctx.bad(
            "procedure.touches_per_group",
            format!(
                "{} touches cannot determine a sphere; use at least 4 (5 or more to estimate the noise)",
                pr.touches_per_group
            ),
        ));
    }
    Ok(Procedure {
        orientations: orientations(pr, seed, ctx)?,
        touches_per_group: pr.touches_per_group,
        ring_polar: deg(ctx.positive("procedure.ring_polar_deg", pr.ring_polar_deg)?),
        approach: pr.approach.into(),
        pole: pr.pole.into(),
        standoff: mm(ctx.positive("procedure.standoff_mm", pr.standoff_mm)?),
        retract: mm(ctx.positive("procedure.retract_mm", pr.retract_mm)?),
        ik_seed: ik_seed_deg.map(deg).into(),
        group_seeds: group_seeds(pr, ctx)?,
        adaptive: None,
    })
}

/// `procedure.group_ik_seed_deg` with `configuration = "per_group"` (one seed per
/// orientation), `None` with `keep`.
fn group_seeds(pr: &RawProcedure, ctx: &Ctx<'_>) -> Result<Option<Vec<Joints>>> {
    let groups = if pr.random_orientations > 0 {
        pr.random_orientations
    } else {
        pr.orientations_abc_deg.len()
    };
    match pr.configuration {
        RawConfiguration::Keep if pr.group_ik_seed_deg.is_empty() => Ok(None),
        RawConfiguration::Keep => Err(ctx.bad(
            "procedure.group_ik_seed_deg",
            "per-group seeds need procedure.configuration = \"per_group\"".into(),
        )),
        RawConfiguration::PerGroup if pr.group_ik_seed_deg.len() != groups => Err(ctx.bad(
            "procedure.group_ik_seed_deg",
            format!(
                "configuration = \"per_group\" needs one seed per orientation: {} given for {groups} orientations",
                pr.group_ik_seed_deg.len()
            ),
        )),
        RawConfiguration::PerGroup => pr
            .group_ik_seed_deg
            .iter()
            .map(|q| {
                for v in q {
                    ctx.finite("procedure.group_ik_seed_deg", *v)?;
                }
                Ok(Joints::from(q.map(deg)))
            })
            .collect::<Result<Vec<_>>>()
            .map(Some),
    }
}

/// The flange orientations: drawn at random (`random_orientations` > 0, tool down) or the
/// listed A, B, C angles.
fn orientations(pr: &RawProcedure, seed: u64, ctx: &Ctx<'_>) -> Result<Vec<Mat3>> {
    if pr.random_orientations > 0 {
        let cone = deg(ctx.positive("procedure.random_cone_deg", pr.random_cone_deg)?);
        return Ok(random_orientations(pr.random_orientations, cone, seed)
            .into_iter()
            .map(|r| r * rot_x(std::f64::consts::PI))
            .collect());
    }
    if pr.orientations_abc_deg.len() < 2 {
        return Err(ctx.bad(
            "procedure.orientations_abc_deg",
            "give at least 2 orientations (4 or more for a useful calibration)".into(),
        ));
    }
    pr.orientations_abc_deg
        .iter()
        .map(|a| {
            for v in a {
                ctx.finite("procedure.orientations_abc_deg", *v)?;
            }
            Ok(abc_to_matrix(deg(a[0]), deg(a[1]), deg(a[2])))
        })
        .collect()
}
