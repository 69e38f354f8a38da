//! `tcpcal identify TOUCHES.csv --robot URDF`: identify the robot's kinematic errors, every
//! stylus's TCP and every station's sphere centre from touches recorded with joints.

use crate::error::{Error, Result};
use crate::identification::RadiusMode;
use crate::math::to_mm;
use crate::report::identification_json::identification_json;
use crate::report::identification_text::identification_text;
use crate::touchlog::{Controller, ReadOptions, read_touch_log_with};
use std::path::PathBuf;

/// The arguments of `identify`.
#[derive(Debug, Clone, clap::Args)]
pub struct IdentifyArgs {
    /// The touch log, with joint columns `j1_deg..j6_deg` (and a `station` column for
    /// several sphere placements).
    pub touches: PathBuf,
    /// The robot's nominal URDF, or a shipped robot's name (ur10e, ur5e, kr6_r900_sixx).
    #[arg(long)]
    pub robot: PathBuf,
    /// Write the identified robot as a URDF here (for a UR, also the ROS ur_description
    /// kinematics YAML beside it, `NAME.kinematics.yaml`).
    #[arg(long, value_name = "FILE")]
    pub out_urdf: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// `free` (default): estimate ρ per stylus and station; `nominal`: hold ρ = sphere +
    /// ball radius.
    #[arg(long, default_value = "free", value_parser = ["free", "nominal"])]
    pub radius: String,
    /// Calibration sphere radius in mm (overrides the log's comment line).
    #[arg(long, value_name = "R")]
    pub sphere_radius_mm: Option<f64>,
    /// Ball radius in mm for every stylus (`1.0`) or per stylus (`main=1.0,upper=1.5`).
    #[arg(long, value_name = "r|NAME=r,...")]
    pub ball_radius_mm: Option<String>,
    /// The controller whose export the log is.
    #[arg(long, value_parser = Controller::value_parser())]
    pub controller: Option<Controller>,
    /// Read the touch-log column NAME from the file's column SOURCE (repeatable).
    #[arg(long = "column", value_name = "NAME=SOURCE")]
    pub columns: Vec<String>,
    /// Columns of the file to skip.
    #[arg(long, value_name = "a,b", value_delimiter = ',')]
    pub ignore_columns: Vec<String>,
}

/// Runs `identify`: the report as text or JSON.
///
/// # Errors
/// Bad input (the log, the URDF, flags), a log without joints, or data that cannot
/// determine the problem: every one exit status 2.
pub fn identify(args: &IdentifyArgs) -> Result<String> {
    let read = ReadOptions::from_flags(args.controller, &args.columns, &args.ignore_columns)?;
    let mut log = read_touch_log_with(&args.touches, &read)?;
    super::calibrate::apply_radius_flags(
        &mut log,
        args.sphere_radius_mm,
        args.ball_radius_mm.as_deref(),
    )?;
    let robot = super::robot::load_robot(&args.robot)?;
    let radius = if args.radius == "nominal" {
        RadiusMode::Nominal
    } else {
        RadiusMode::Free
    };
    let (id, problem, warnings) = crate::api::identify_log(&log, &robot, radius)?;
    let source = args.touches.display().to_string();
    let robot_name = args.robot.display().to_string();
    if let Some(path) = &args.out_urdf {
        let chain = id.errors.apply(&robot.nominal);
        let note = format!(
            "identified by tcpcal {} from {source} (nominal model {robot_name}); RMS residual {:.4} mm",
            env!("CARGO_PKG_VERSION"),
            to_mm(id.rms_residual)
        );
        let urdf = crate::robot::identified_urdf(&robot.model, &chain, &note);
        crate::io::write_atomic(path, urdf.as_bytes())?;
        if let Some(yaml) = crate::robot::ur_kinematics_yaml(&chain, &robot.model.name) {
            crate::io::write_atomic(&kinematics_yaml_path(path), yaml.as_bytes())?;
        }
    }
    if args.json {
        let value = identification_json(&id, &problem, &source, &robot_name, &warnings);
        serde_json::to_string_pretty(&value)
            .map(|s| s + "\n")
            .map_err(|e| Error::degenerate_data(format!("cannot write JSON: {e}")))
    } else {
        Ok(identification_text(
            &id,
            &problem,
            &source,
            &robot_name,
            &warnings,
        ))
    }
}

/// Where the UR kinematics YAML of `urdf` goes: beside it, `NAME.kinematics.yaml`.
pub fn kinematics_yaml_path(urdf: &std::path::Path) -> PathBuf {
    let stem = urdf
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "robot".into());
    urdf.with_file_name(format!("{stem}.kinematics.yaml"))
}
