//! `[sphere]` and `[pin]`: the calibration cell.

use super::context::Ctx;
use super::raw::{RawPin, RawSphere};
use crate::error::Result;
use crate::math::mm;
use crate::world::{FormError, SceneConfig};

/// The paper's scene with the file's sphere and pin, checked as a whole.
pub(super) fn validate(s: &RawSphere, pin: &RawPin, ctx: &Ctx<'_>) -> Result<SceneConfig> {
    let mut scene = SceneConfig::paper();
    scene.sphere_center = ctx.vec3_mm("sphere.center_mm", s.center_mm)?;
    scene.sphere_radius = mm(ctx.positive("sphere.radius_mm", s.radius_mm)?);
    scene.stem_radius = mm(ctx.positive("sphere.stem_radius_mm", s.stem_radius_mm)?);
    if ctx.finite("sphere.form_error_um", s.form_error_um)? != 0.0 {
        scene.sphere_form_error = Some(FormError {
            amplitude_m: s.form_error_um * 1e-6,
            lobes: s.form_error_lobes,
        });
    }
    ctx.non_negative(
        "sphere.placement_uncertainty_mm",
        s.placement_uncertainty_mm,
    )?;
    scene.pin_tip = ctx.vec3_mm("pin.tip_mm", pin.tip_mm)?;
    scene.validate().map_err(|m| ctx.bad("sphere", m))?;
    Ok(scene)
}
