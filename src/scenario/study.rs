//! `[study]` and `[outputs]`: how many trials, the methods compared, what the adaptive
//! procedure watches and what is written.

use super::context::Ctx;
use super::raw::{RawStudy, RawTrials};
use super::{MethodSpec, Trials};
use crate::calibration::CalibrationOptions;
use crate::error::Result;
use crate::study::metric::Metric;

/// The validated `[study]`.
pub(super) struct StudyPart {
    pub trials: Trials,
    pub adaptive_metric: Metric,
    pub repeats: usize,
    pub methods: Vec<MethodSpec>,
}

/// Checks the trial count, the repeats, the methods and the adaptive metric, in that
/// order.
pub(super) fn validate(st: &RawStudy, ctx: &Ctx<'_>) -> Result<StudyPart> {
    let trials = trials(st, ctx)?;
    if st.repeats == 0 {
        return Err(ctx.bad("study.repeats", "must be at least 1".into()));
    }
    let methods = methods(&st.methods, ctx)?;
    let adaptive_metric = st
        .adaptive_metric
        .parse()
        .map_err(|e| ctx.bad("study.adaptive_metric", e))?;
    Ok(StudyPart {
        trials,
        adaptive_metric,
        repeats: st.repeats,
        methods,
    })
}

fn trials(st: &RawStudy, ctx: &Ctx<'_>) -> Result<Trials> {
    match &st.trials {
        RawTrials::Count(0) => Err(ctx.bad("study.trials", "must be at least 1".into())),
        RawTrials::Count(n) => Ok(Trials::Fixed(*n)),
        RawTrials::Mode(m) if m == "adaptive" => {
            if !(1..=6).contains(&st.adaptive_digits) {
                return Err(ctx.bad(
                    "study.adaptive_digits",
                    format!("{} must be 1 to 6", st.adaptive_digits),
                ));
            }
            Ok(Trials::Adaptive {
                digits: st.adaptive_digits,
            })
        }
        RawTrials::Mode(m) => Err(ctx.bad(
            "study.trials",
            format!("`{m}` is neither a number nor \"adaptive\""),
        )),
    }
}

fn methods(names: &[String], ctx: &Ctx<'_>) -> Result<Vec<MethodSpec>> {
    if names.is_empty() {
        return Err(ctx.bad("study.methods", "name at least one method".into()));
    }
    let mut methods: Vec<MethodSpec> = Vec::new();
    for name in names {
        let spec = parse_method_spec(name).map_err(|e| ctx.bad("study.methods", e))?;
        if methods.iter().any(|x| x.name == *name) {
            return Err(ctx.bad("study.methods", format!("`{name}` is listed twice")));
        }
        methods.push(spec);
    }
    Ok(methods)
}

/// A study method as written in `study.methods`: a `calibrate` method name, optionally
/// `:VARIANT` with a sphere fit (`virtual-reference:geometric`) or a method's own variant
/// (`joint:free-radius`) ([`CalibrationOptions::from_spec`]).
///
/// # Errors
/// The method's or the variant's message.
pub fn parse_method_spec(name: &str) -> Result<MethodSpec, String> {
    Ok(MethodSpec {
        name: name.to_string(),
        options: CalibrationOptions::from_spec(name)?,
    })
}
