//! Entry points for programs that embed tcpcal (the Python package in `python/`): a log
//! calibrated as `tcpcal calibrate` calibrates it, a study's `summary.json` value as
//! `tcpcal run` writes it, and an identification as `tcpcal identify` runs it, each
//! without going through files or command-line text.

use crate::calibration::{
    Calibration, CalibrationOptions, Method, RadiusMode, SphereFit, calibrate as run_calibration,
};
use crate::commands::calibrate::{apply_radius_flags, check_point_sigma, exclude_lines};
use crate::error::{Error, Result};
use crate::identification::from_log::{largest_pose_gap, problem_from_log};
use crate::identification::{
    Identification, Problem, RadiusMode as IdentificationRadius, identify,
};
use crate::math::{mm, to_mm};
use crate::report::summary_json::summary_json;
use crate::robot::Robot;
use crate::scenario::{Overrides, Scenario};
use crate::study::gates::evaluate;
use crate::study::{RunOptions, run};
use crate::touchlog::TouchLog;
use crate::touchlog::plausible::check_plausible;
use serde_json::Value;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// What `tcpcal calibrate` is asked for, less the reading of the file (the caller has
/// the log) and the output format.
#[derive(Debug, Clone, Default)]
pub struct CalibrateSettings {
    /// The method (`--method`).
    pub method: Method,
    /// The two-step methods' sphere fit (`--sphere-fit`).
    pub sphere_fit: SphereFit,
    /// Hold or estimate `ρ` (`--radius`).
    pub radius: RadiusMode,
    /// The sphere radius in mm, overriding the log's (`--sphere-radius-mm`).
    pub sphere_radius_mm: Option<f64>,
    /// Ball radii in mm, `1.0` or `main=1.0,upper=1.5` (`--ball-radius-mm`).
    pub ball_radius_mm: Option<String>,
    /// four-point: one alignment's standard deviation per axis, mm (`--point-sigma-mm`).
    pub point_sigma_mm: Option<f64>,
    /// Refit without the located outliers (`--robust`).
    pub robust: bool,
    /// Lines of the log to leave out (`--exclude`).
    pub exclude: Vec<u64>,
}

/// Calibrates `log` as `tcpcal calibrate` does with the same flags: the radius flags
/// applied, the excluded lines dropped, the plausibility check, then the calibration.
/// Returns the log as calibrated (with the flags applied, for
/// [`crate::report::calibration_json::calibration_json`]) and the result.
///
/// # Errors
/// [`Error::Usage`] for a bad setting (named by its flag), and every error of
/// [`crate::calibration::calibrate`].
pub fn calibrate_log(
    log: &TouchLog,
    settings: &CalibrateSettings,
) -> Result<(TouchLog, Calibration)> {
    let mut log = log.clone();
    exclude_lines(&mut log, &settings.exclude)?;
    apply_radius_flags(
        &mut log,
        settings.sphere_radius_mm,
        settings.ball_radius_mm.as_deref(),
    )?;
    check_point_sigma(settings.point_sigma_mm)?;
    let options = CalibrationOptions {
        method: settings.method,
        sphere_fit: settings.sphere_fit,
        radius: settings.radius,
        point_sigma: settings.point_sigma_mm.map(mm),
        robust: settings.robust,
        ..CalibrationOptions::default()
    };
    check_plausible(&log)?;
    let mut result = run_calibration(&log, &options)?;
    let mut excluded = settings.exclude.clone();
    excluded.sort_unstable();
    excluded.dedup();
    result.excluded_lines = excluded;
    Ok((log, result))
}

/// What `tcpcal run` is asked for, less the outputs.
#[derive(Debug, Clone, Default)]
pub struct StudySettings {
    /// Trials, overriding the scenario's (`--trials`).
    pub trials: Option<u64>,
    /// Seed, overriding the scenario's (`--seed`).
    pub seed: Option<u64>,
    /// Worker threads (`--threads`; default all cores).
    pub threads: Option<usize>,
    /// Set to stop the study between trials with [`Error::Cancelled`].
    pub cancel: Option<Arc<AtomicBool>>,
    /// Write `summary.json`, `summary.md`, `scenario.used.toml` and the plots here, as
    /// `tcpcal run --out` does (no `trials.csv`).
    pub out: Option<std::path::PathBuf>,
}

/// Runs the study of the scenario at `path` and returns the value `tcpcal run` writes
/// to `summary.json` (with its timing keys and gates).
///
/// # Errors
/// [`Error::Usage`] for 0 trials or a sweep scenario (run sweeps with `tcpcal run`); a
/// bad scenario; [`Error::Cancelled`] when `settings.cancel` is set during the run.
pub fn study_summary(path: &Path, settings: &StudySettings) -> Result<Value> {
    if settings.trials == Some(0) {
        return Err(Error::Usage {
            flag: "--trials".into(),
            message: "must be at least 1".into(),
        });
    }
    let overrides = Overrides {
        seed: settings.seed,
        trials: settings.trials,
    };
    let scenario = Scenario::load_with(path, overrides)?;
    if scenario.sweep.is_some() {
        return Err(Error::Usage {
            flag: "scenario".into(),
            message: format!(
                "{} is a sweep: run it with `tcpcal run`, which writes sweep.csv",
                path.display()
            ),
        });
    }
    let options = RunOptions {
        trials: settings.trials,
        seed: settings.seed,
        threads: settings.threads,
        progress: false,
        cancel: settings.cancel.clone(),
        ..RunOptions::default()
    };
    let study = run(&scenario, &options, None)?;
    let gates = match &settings.out {
        Some(out) => {
            crate::io::create_dir_all(out)?;
            crate::commands::run::write_outputs(&scenario, &study, out)?
        }
        None => evaluate(&scenario.study.gates, &study.stats),
    };
    Ok(summary_json(&scenario.name, &study, &gates, true))
}

/// A recorded flange pose this far (metres) from the nominal forward kinematics of its
/// joints means the poses and joints do not belong together.
const POSE_GAP_WARNING_M: f64 = 5e-3;

/// Identifies `robot`'s kinematic errors, the TCPs and the station centres from `log`
/// (with joints) as `tcpcal identify` does; returns the identification, its problem and
/// the warnings to add to its report (poses that do not match the joints).
///
/// # Errors
/// A log without joints, or data that cannot determine the problem.
pub fn identify_log(
    log: &TouchLog,
    robot: &Robot,
    radius: IdentificationRadius,
) -> Result<(Identification, Problem, Vec<String>)> {
    let problem = problem_from_log(log, radius)?;
    let mut warnings = Vec::new();
    if let Some((gap, line)) = largest_pose_gap(log, &robot.nominal) {
        if gap > POSE_GAP_WARNING_M {
            warnings.push(format!(
                "the log's flange poses differ from the nominal forward kinematics of its \
                 joints by up to {:.2} mm (line {line}): another robot model, a base or tool \
                 frame active in the controller, or joints in other units. Identification \
                 uses the joints only",
                to_mm(gap)
            ));
        }
    }
    let id = identify(&robot.nominal, &robot.model.joint_names, &problem)?;
    Ok((id, problem, warnings))
}
