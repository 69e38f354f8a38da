//! `[probe]` and `[probe.stylus.NAME]`: pretravel and repeatability, µm in the file,
//! metres here.

use super::context::Ctx;
use super::raw::{RawProbe, RawStylusProbe};
use crate::error::Result;
use crate::math::deg;
use crate::probing::pretravel::PretravelModel;
use crate::tool::Tool;

/// The probe's pretravel model.
pub(super) fn validate(p: &RawProbe, ctx: &Ctx<'_>) -> Result<PretravelModel> {
    Ok(PretravelModel {
        lateral_mean: ctx.finite("probe.pretravel_lateral_um", p.pretravel_lateral_um)? * 1e-6,
        lobe_amplitude: ctx.finite("probe.lobe_amplitude_um", p.lobe_amplitude_um)? * 1e-6,
        lobe_phase: deg(ctx.finite("probe.lobe_phase_deg", p.lobe_phase_deg)?),
        axial: ctx.finite("probe.pretravel_axial_um", p.pretravel_axial_um)? * 1e-6,
        repeatability_sigma: ctx
            .non_negative("probe.repeatability_2sigma_um", p.repeatability_2sigma_um)?
            * 0.5e-6,
    })
}

/// The styli (indices into `tool`) with their own pretravel: `probe`'s model with the
/// keys each `[probe.stylus.NAME]` gives replaced.
pub(super) fn validate_styli(
    p: &RawProbe,
    probe: PretravelModel,
    tool: &Tool,
    ctx: &Ctx<'_>,
) -> Result<Vec<(usize, PretravelModel)>> {
    p.stylus
        .iter()
        .map(|(name, o)| {
            let k = ctx.stylus(tool, &format!("probe.stylus.{name}"), name)?;
            Ok((k, stylus_model(name, o, probe, ctx)?))
        })
        .collect()
}

fn stylus_model(
    name: &str,
    o: &RawStylusProbe,
    probe: PretravelModel,
    ctx: &Ctx<'_>,
) -> Result<PretravelModel> {
    let key = |field: &str| format!("probe.stylus.{name}.{field}");
    let value = |field: &str, v: Option<f64>| -> Result<Option<f64>> {
        v.map(|v| ctx.finite(&key(field), v)).transpose()
    };
    let mut m = probe;
    if let Some(v) = value("pretravel_lateral_um", o.pretravel_lateral_um)? {
        m.lateral_mean = v * 1e-6;
    }
    if let Some(v) = value("lobe_amplitude_um", o.lobe_amplitude_um)? {
        m.lobe_amplitude = v * 1e-6;
    }
    if let Some(v) = value("lobe_phase_deg", o.lobe_phase_deg)? {
        m.lobe_phase = deg(v);
    }
    if let Some(v) = value("pretravel_axial_um", o.pretravel_axial_um)? {
        m.axial = v * 1e-6;
    }
    if let Some(v) = o.repeatability_2sigma_um {
        m.repeatability_sigma = ctx.non_negative(&key("repeatability_2sigma_um"), v)? * 0.5e-6;
    }
    Ok(m)
}
