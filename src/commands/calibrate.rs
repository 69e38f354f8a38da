//! `tcpcal calibrate TOUCHES.csv`: calibrate a recorded touch log.

use crate::calibration::{CalibrationOptions, Method, SphereFit, calibrate as run_calibration};
use crate::error::{Error, Result};
use crate::math::mm;
use crate::report::{calibration_json::calibration_json, calibration_text::calibration_text};
use crate::touchlog::{TouchLog, read_touch_log};
use std::path::PathBuf;

/// The arguments of `calibrate`.
#[derive(Debug, Clone)]
pub struct CalibrateArgs {
    /// The touch log.
    pub touches: PathBuf,
    /// The method (default: joint).
    pub method: Method,
    /// The sphere fit of the two-step methods (default: algebraic).
    pub sphere_fit: SphereFit,
    /// `--sphere-radius-mm`.
    pub sphere_radius_mm: Option<f64>,
    /// `--ball-radius-mm`: `r` for every stylus or `NAME=r,NAME=r`.
    pub ball_radius_mm: Option<String>,
    /// Print JSON instead of the readable report.
    pub json: bool,
    /// `joint`: estimate the effective radius even when the radii are known.
    pub free_radius: bool,
}

/// Applies `--sphere-radius-mm` and `--ball-radius-mm` to a log (flags win over the
/// log's comment line).
///
/// # Errors
/// [`Error::Usage`] for a non-positive radius, a malformed list or an unknown stylus.
pub fn apply_radius_flags(
    log: &mut TouchLog,
    sphere_radius_mm: Option<f64>,
    ball_radius_mm: Option<&str>,
) -> Result<()> {
    let usage = |flag: &str, message: String| Error::Usage {
        flag: flag.into(),
        message,
    };
    if let Some(r) = sphere_radius_mm {
        if !r.is_finite() || r <= 0.0 {
            return Err(usage(
                "--sphere-radius-mm",
                format!("{r} must be a positive length"),
            ));
        }
        log.sphere_radius = Some(mm(r));
    }
    let Some(text) = ball_radius_mm else {
        return Ok(());
    };
    let parse = |v: &str| -> Result<f64> {
        crate::touchlog::parse_positive_mm("--ball-radius-mm", v)
            .map_err(|m| usage("--ball-radius-mm", m))
    };
    if !text.contains('=') {
        let r = parse(text)?;
        for s in &mut log.styli {
            s.ball_radius = Some(mm(r));
        }
        return Ok(());
    }
    for item in text.split(',') {
        let (name, value) = item
            .split_once('=')
            .ok_or_else(|| usage("--ball-radius-mm", format!("`{item}` is not NAME=RADIUS")))?;
        let r = parse(value)?;
        let i = log.stylus_index(name.trim()).ok_or_else(|| {
            usage(
                "--ball-radius-mm",
                format!(
                    "the log has no stylus `{name}` (styli: {})",
                    log.styli
                        .iter()
                        .map(|s| s.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
        })?;
        log.styli[i].ball_radius = Some(mm(r));
    }
    Ok(())
}

/// Runs `calibrate` and returns what to print.
///
/// # Errors
/// Any error of reading the log or calibrating it.
pub fn calibrate(args: &CalibrateArgs) -> Result<String> {
    let mut log = read_touch_log(&args.touches)?;
    apply_radius_flags(
        &mut log,
        args.sphere_radius_mm,
        args.ball_radius_mm.as_deref(),
    )?;
    let options = CalibrationOptions {
        method: args.method,
        sphere_fit: args.sphere_fit,
        estimate_radius: args.free_radius,
        ..CalibrationOptions::default()
    };
    let result = run_calibration(&log, &options)?;
    Ok(if args.json {
        let mut s = serde_json::to_string_pretty(&calibration_json(&log, &result))
            .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
        s.push('\n');
        s
    } else {
        calibration_text(&log, &result)
    })
}
