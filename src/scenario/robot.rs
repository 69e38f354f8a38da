//! `[robot]` and `[tool]`: the files they name, the true robot's kinematic errors and the
//! styli to calibrate.

use super::context::Ctx;
use super::raw::{RawRobot, RawTool};
use crate::error::Result;
use crate::robot::Robot;
use crate::tool::Tool;
use std::path::{Path, PathBuf};

/// The validated `[robot]`: the URDF file and the nominal robot it describes.
pub(super) struct RobotPart {
    pub urdf: PathBuf,
    pub robot: Robot,
}

/// The validated `[tool]`: the tool file, the tool and the styli to calibrate.
pub(super) struct ToolPart {
    pub file: PathBuf,
    pub tool: Tool,
    pub styli: Vec<usize>,
}

/// Resolves a data file named in a scenario: relative to the scenario's directory, else
/// relative to the tcpcal source tree (for the shipped robots and tools).
fn resolve(scenario_file: &Path, name: &str) -> Option<PathBuf> {
    let p = Path::new(name);
    if p.is_absolute() {
        return p.exists().then(|| p.to_path_buf());
    }
    let dir = scenario_file.parent().unwrap_or(Path::new("."));
    [dir.join(p), Path::new(env!("CARGO_MANIFEST_DIR")).join(p)]
        .into_iter()
        .find(|c| c.exists())
}

/// The file `name` given under `key`, resolved.
fn data_file(ctx: &Ctx<'_>, key: &str, name: &str) -> Result<PathBuf> {
    resolve(ctx.path, name).ok_or_else(|| {
        ctx.bad(
            key,
            format!("file `{name}` not found (relative to the scenario or the tcpcal tree)"),
        )
    })
}

/// Finds both files (the URDF's error first), loads the robot and checks the kinematic
/// error model; the tool is loaded after the robot so that errors come in file order.
pub(super) fn validate(
    robot: &RawRobot,
    tool: &RawTool,
    ctx: &Ctx<'_>,
) -> Result<(RobotPart, ToolPart)> {
    let urdf = data_file(ctx, "robot.urdf", &robot.urdf)?;
    let tool_file = data_file(ctx, "tool.file", &tool.file)?;
    let nominal = Robot::load(&urdf)?;
    robot
        .kinematic_errors
        .validate()
        .map_err(|(k, m)| ctx.bad(&format!("robot.kinematic_errors.{k}"), m))?;
    let tool_part = validate_tool(tool, tool_file, ctx)?;
    Ok((
        RobotPart {
            urdf,
            robot: nominal,
        },
        tool_part,
    ))
}

fn validate_tool(raw: &RawTool, file: PathBuf, ctx: &Ctx<'_>) -> Result<ToolPart> {
    let tool = Tool::load(&file)?;
    if raw.styli.is_empty() {
        return Err(ctx.bad("tool.styli", "name at least one stylus to calibrate".into()));
    }
    let styli = raw
        .styli
        .iter()
        .map(|name| ctx.stylus(&tool, "tool.styli", name))
        .collect::<Result<_>>()?;
    Ok(ToolPart { file, tool, styli })
}
