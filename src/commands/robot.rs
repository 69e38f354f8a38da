//! `tcpcal robot fk` and `tcpcal robot ik`: check a robot file and plan poses.

use crate::error::{Error, Result};
use crate::math::{deg, matrix_to_abc};
use crate::robot::{
    DlsOptions, Joints, Pose, Robot, solve_dls, solve_near_ur_within_limits, solve_ur_within_limits,
};
use std::fmt::Write as _;
use std::path::Path;

fn six(values: &[f64], flag: &str, what: &str) -> Result<[f64; 6]> {
    if values.len() != 6 {
        return Err(Error::Usage {
            flag: flag.into(),
            message: format!("needs 6 values ({what}), got {}", values.len()),
        });
    }
    if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error::Usage {
            flag: flag.into(),
            message: format!("value {} ({v}) is not a finite number", i + 1),
        });
    }
    let mut out = [0.0; 6];
    out.copy_from_slice(values);
    Ok(out)
}

fn joints_from_deg(v: &[f64; 6]) -> Joints {
    Joints::from_fn(|i, _| deg(v[i]))
}

fn joints_to_deg(q: &Joints) -> [f64; 6] {
    std::array::from_fn(|i| q[i].to_degrees())
}

/// `v` without a `-0.000000` look: values that print as zero at 6 decimals become `+0`.
fn tidy(v: f64) -> f64 {
    if v.abs() < 5e-7 { 0.0 } else { v }
}

fn json(value: serde_json::Value) -> String {
    // Serialising a `Value` cannot fail.
    serde_json::to_string_pretty(&value).unwrap_or_default() + "\n"
}

/// The arguments of `robot fk`.
#[derive(Debug, Clone, clap::Args)]
pub struct FkArgs {
    /// The robot's URDF (e.g. robots/ur10e.urdf), or a shipped robot's name (ur10e, ur5e,
    /// kr6_r900_sixx).
    pub urdf: std::path::PathBuf,
    /// Six joint angles in degrees, comma-separated (`-10,20,…` and `=-10,20,…` both work).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub joints_deg: Vec<f64>,
    /// Print JSON: {"position_mm": [x, y, z], "rotation": [[…], […], […]]}.
    #[arg(long)]
    pub json: bool,
}

/// The arguments of `robot ik`.
#[derive(Debug, Clone, clap::Args)]
pub struct IkArgs {
    /// The robot's URDF, or a shipped robot's name (ur10e, ur5e, kr6_r900_sixx).
    pub urdf: std::path::PathBuf,
    /// x,y,z in mm and A,B,C in degrees (KUKA convention, R = Rz(A)·Ry(B)·Rx(C)).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub pose_mm_deg: Vec<f64>,
    /// Six joint angles in degrees to choose the nearest solution (and warm-start DLS).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub seed_deg: Option<Vec<f64>>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// The robot `urdf` names: a URDF file, or a shipped robot's bare name (`ur10e`) when no
/// such file exists here.
///
/// # Errors
/// The file cannot be read or is not a six-joint arm.
pub fn load_robot(urdf: &Path) -> Result<Robot> {
    let name = urdf.to_string_lossy();
    if !urdf.exists() && crate::shipped::is_bare_name(&name) {
        if let Some(f) = crate::shipped::find(crate::shipped::ROBOTS, &name) {
            return Ok(Robot::new(crate::robot::load_urdf_str(
                f.text,
                Path::new(f.source),
                &crate::robot::ChainEnds::default(),
            )?));
        }
    }
    Robot::load(urdf)
}

/// Forward kinematics of the nominal model in `urdf` at `joints_deg` (degrees): the
/// flange pose in the base frame, as text (position mm, A, B, C deg) or as JSON
/// `{"position_mm": [x, y, z], "rotation": [[…], […], […]]}`.
///
/// # Errors
/// The URDF cannot be read or is not a six-joint arm; not exactly six finite joints.
pub fn fk(urdf: &Path, joints_deg: &[f64], json_output: bool) -> Result<String> {
    let q_deg = six(joints_deg, "--joints-deg", "j1..j6 in degrees")?;
    let robot = load_robot(urdf)?;
    let q = joints_from_deg(&q_deg);
    let flange = robot.nominal.forward(&q);
    let p = flange.translation * 1e3;
    let r = flange.rotation;
    if json_output {
        let rows: Vec<[f64; 3]> = (0..3).map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]).collect();
        return Ok(json(serde_json::json!({
            "position_mm": [p.x, p.y, p.z],
            "rotation": rows,
        })));
    }
    let (a, b, c) = matrix_to_abc(&r);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "robot `{}`: flange in the base frame",
        robot.model.name
    );
    let _ = writeln!(
        out,
        "  x, y, z = {:.6}, {:.6}, {:.6} mm",
        tidy(p.x),
        tidy(p.y),
        tidy(p.z)
    );
    let _ = writeln!(
        out,
        "  A, B, C = {:.6}, {:.6}, {:.6} deg",
        tidy(a.to_degrees()),
        tidy(b.to_degrees()),
        tidy(c.to_degrees())
    );
    let _ = writeln!(out, "  configuration: {}", robot.describe_configuration(&q));
    if let Some(i) = robot.nominal.first_joint_outside_limits(&q) {
        let _ = writeln!(
            out,
            "  note: joint {} (`{}`) is outside its limits [{:.3}, {:.3}] deg",
            i + 1,
            robot.model.joint_names[i],
            robot.nominal.lower_rad[i].to_degrees(),
            robot.nominal.upper_rad[i].to_degrees()
        );
    }
    Ok(out)
}

/// Every inverse-kinematics solution of `robot`'s nominal model for the flange pose
/// `target`, and the solver that found them (see [`ik`]): every closed-form branch within
/// the joint limits for UR arms (nearest `seed` first), for a nearly UR-shaped chain each
/// branch of the nearest UR geometry refined by damped least squares, otherwise the
/// damped least-squares solution from `seed`.
///
/// # Errors
/// The pose is unreachable (the error says why).
pub fn ik_solutions(
    robot: &Robot,
    target: &Pose,
    seed: &Joints,
) -> std::result::Result<(&'static str, Vec<Joints>), crate::robot::IkError> {
    Ok(match (&robot.ur, &robot.ur_nearest) {
        (Some(g), _) => {
            let all = solve_ur_within_limits(g, &robot.nominal, target, seed)?;
            ("closed-form", all.as_slice().to_vec())
        }
        (None, Some(g)) => {
            let all = solve_near_ur_within_limits(g, &robot.nominal, target, seed)?;
            ("closed-form-refined", all.as_slice().to_vec())
        }
        (None, None) => {
            let q = solve_dls(&robot.nominal, target, seed, &DlsOptions::default())?;
            ("damped-least-squares", vec![q])
        }
    })
}

/// Inverse kinematics of the nominal model in `urdf` for the flange pose `pose_mm_deg`
/// (x, y, z mm; A, B, C deg, `R = Rz(A)·Ry(B)·Rx(C)`): every closed-form branch within
/// the joint limits for UR arms (nearest `seed_deg` first; for a nearly UR-shaped chain,
/// such as an identified UR, each branch of the nearest UR geometry refined by damped
/// least squares), otherwise the damped least-squares solution from `seed_deg` (default:
/// all zeros). JSON: `{"solver": "closed-form" | "closed-form-refined" |
/// "damped-least-squares", "solutions_deg": [[j1, …, j6], …]}`.
///
/// # Errors
/// The URDF cannot be read or is not a six-joint arm; wrong number of values; the pose
/// is unreachable (the message says why).
pub fn ik(
    urdf: &Path,
    pose_mm_deg: &[f64],
    seed_deg: Option<&[f64]>,
    json_output: bool,
) -> Result<String> {
    let pose_values = six(
        pose_mm_deg,
        "--pose-mm-deg",
        "x, y, z in mm and A, B, C in degrees",
    )?;
    let seed = match seed_deg {
        Some(s) => joints_from_deg(&six(s, "--seed-deg", "j1..j6 in degrees")?),
        None => Joints::zeros(),
    };
    let robot = load_robot(urdf)?;
    let target = Pose::from_mm_abc_deg(pose_values);
    let unreachable = |e: crate::robot::IkError| Error::Usage {
        flag: "--pose-mm-deg".into(),
        message: format!("{}: robot `{}`: {e}", urdf.display(), robot.model.name),
    };
    let (solver, solutions) = ik_solutions(&robot, &target, &seed).map_err(unreachable)?;
    let in_deg: Vec<[f64; 6]> = solutions.iter().map(joints_to_deg).collect();
    if json_output {
        return Ok(json(serde_json::json!({
            "solver": solver,
            "solutions_deg": in_deg,
        })));
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "robot `{}`: {} solution(s) ({solver}), nearest the seed first; joints in degrees",
        robot.model.name,
        in_deg.len()
    );
    for (k, (q, joints)) in in_deg.iter().zip(&solutions).enumerate() {
        let cells: Vec<String> = q.iter().map(|v| format!("{:.6}", tidy(*v))).collect();
        let _ = writeln!(
            out,
            "  {}: {}   ({})",
            k + 1,
            cells.join(", "),
            robot.describe_configuration(joints)
        );
    }
    Ok(out)
}
