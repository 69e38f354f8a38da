//! `[verification]` and `[verification.stylus.NAME]`: the sphere measurements after
//! calibrating.

use super::context::Ctx;
use super::raw::RawVerification;
use crate::error::Result;
use crate::math::{Mat3, Vec3, abc_to_matrix, deg, vec_mm};
use crate::probing::procedure::Pole;
use crate::tool::Tool;

/// The validated `[verification]`.
pub(super) struct VerificationPart {
    pub measurements: usize,
    pub orientations: Vec<Mat3>,
    pub stylus_orientations: Vec<(usize, Vec<Mat3>)>,
    pub pole: Pole,
    pub station: Option<Vec3>,
}

fn matrices(abc_deg: &[[f64; 3]]) -> Vec<Mat3> {
    abc_deg
        .iter()
        .map(|a| abc_to_matrix(deg(a[0]), deg(a[1]), deg(a[2])))
        .collect()
}

/// The measurements, their orientations (per stylus where given), their pattern pole
/// (`procedure_pole` unless the file gives one) and their station.
pub(super) fn validate(
    v: &RawVerification,
    procedure_pole: Pole,
    tool: &Tool,
    ctx: &Ctx<'_>,
) -> Result<VerificationPart> {
    let orientations = matrices(&v.orientations_abc_deg);
    if v.measurements > 0 && orientations.is_empty() {
        return Err(ctx.bad(
            "verification.orientations_abc_deg",
            "give at least one orientation".into(),
        ));
    }
    let station = match v.station_center_mm {
        Some(c) if c.iter().all(|x| x.is_finite()) => Some(vec_mm(c[0], c[1], c[2])),
        Some(_) => {
            return Err(ctx.bad(
                "verification.station_center_mm",
                "must be three finite numbers".into(),
            ));
        }
        None => None,
    };
    let mut stylus_orientations = Vec::new();
    for (name, o) in &v.stylus {
        let k = ctx.stylus(tool, &format!("verification.stylus.{name}"), name)?;
        if o.orientations_abc_deg.is_empty() {
            return Err(ctx.bad(
                &format!("verification.stylus.{name}.orientations_abc_deg"),
                "give at least one orientation".into(),
            ));
        }
        stylus_orientations.push((k, matrices(&o.orientations_abc_deg)));
    }
    Ok(VerificationPart {
        measurements: v.measurements,
        orientations,
        stylus_orientations,
        pole: v.pole.map_or(procedure_pole, Into::into),
        station,
    })
}
