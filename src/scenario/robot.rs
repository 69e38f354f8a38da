//! `[robot]` and `[tool]`: the files they name, the true robot's kinematic errors and the
//! styli to calibrate.
//!
//! `robot.urdf` and `tool.file` are resolved the same way: a bare name (no path separator,
//! no extension: `"ur10e"`, `"paper_probe"`) is a file shipped in the binary
//! ([`crate::shipped`]); anything else is a path, relative to the scenario file's folder
//! unless it is absolute.

use super::context::Ctx;
use super::raw::{RawRobot, RawTool};
use crate::error::Result;
use crate::robot::{ChainEnds, Robot, load_urdf_str};
use crate::shipped::{self, ShippedFile};
use crate::tool::Tool;
use std::path::{Path, PathBuf};

/// A robot or tool file named in a scenario, resolved.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DataFile {
    /// A file shipped in the binary, named by its bare name.
    Shipped(&'static ShippedFile),
    /// A file on disk, absolute.
    Path(PathBuf),
}

impl DataFile {
    /// How a scenario names this file so that it resolves from any folder: the shipped
    /// name, or the absolute path.
    pub fn scenario_value(&self) -> String {
        match self {
            DataFile::Shipped(f) => f.name.to_string(),
            DataFile::Path(p) => p.to_string_lossy().into_owned(),
        }
    }
}

impl std::fmt::Display for DataFile {
    /// `shipped ur10e`, or the path.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DataFile::Shipped(s) => write!(f, "shipped {}", s.name),
            DataFile::Path(p) => write!(f, "{}", p.display()),
        }
    }
}

/// The validated `[robot]`: the URDF file and the nominal robot it describes.
pub(super) struct RobotPart {
    pub urdf: DataFile,
    pub robot: Robot,
}

/// The validated `[tool]`: the tool file, the tool and the styli to calibrate.
pub(super) struct ToolPart {
    pub file: DataFile,
    pub tool: Tool,
    pub styli: Vec<usize>,
}

/// The file `name` given under `key` (`what` is "robot" or "tool", `shipped` the files
/// of that kind built in), resolved: a bare name is a shipped file, anything else a path
/// relative to the scenario's folder (or absolute).
fn data_file(
    ctx: &Ctx<'_>,
    key: &str,
    name: &str,
    what: &str,
    shipped: &'static [ShippedFile],
) -> Result<DataFile> {
    if shipped::is_bare_name(name) {
        return shipped::find(shipped, name)
            .map(DataFile::Shipped)
            .ok_or_else(|| {
                ctx.bad(
                    key,
                    format!(
                        "`{name}` is not a shipped {what} (shipped: {}); for a file of your own give a path (with its extension, or `./{name}`)",
                        shipped::names(shipped)
                    ),
                )
            });
    }
    let p = Path::new(name);
    let candidate = if p.is_absolute() {
        p.to_path_buf()
    } else {
        ctx.path.parent().unwrap_or(Path::new("")).join(p)
    };
    if !candidate.is_file() {
        return Err(ctx.bad(
            key,
            format!(
                "file `{name}` not found (looked for {}: a path is relative to the scenario's folder); a shipped {what} is named without path or extension: {}",
                std::path::absolute(&candidate)
                    .unwrap_or_else(|_| candidate.clone())
                    .display(),
                shipped::names(shipped)
            ),
        ));
    }
    let absolute = candidate
        .canonicalize()
        .or_else(|_| std::path::absolute(&candidate))
        .unwrap_or(candidate);
    Ok(DataFile::Path(absolute))
}

/// The robot of a URDF file.
fn load_robot(file: &DataFile) -> Result<Robot> {
    match file {
        DataFile::Shipped(f) => Ok(Robot::new(load_urdf_str(
            f.text,
            Path::new(f.source),
            &ChainEnds::default(),
        )?)),
        DataFile::Path(p) => Robot::load(p),
    }
}

/// The tool of a tool file.
fn load_tool(file: &DataFile) -> Result<Tool> {
    match file {
        DataFile::Shipped(f) => Tool::from_toml_str(f.text, Path::new(f.source)),
        DataFile::Path(p) => Tool::load(p),
    }
}

/// Finds both files (the URDF's error first), loads the robot and checks the kinematic
/// error model; the tool is loaded after the robot so that errors come in file order.
pub(super) fn validate(
    robot: &RawRobot,
    tool: &RawTool,
    ctx: &Ctx<'_>,
) -> Result<(RobotPart, ToolPart)> {
    let urdf = data_file(ctx, "robot.urdf", &robot.urdf, "robot", shipped::ROBOTS)?;
    let tool_file = data_file(ctx, "tool.file", &tool.file, "tool", shipped::TOOLS)?;
    let nominal = load_robot(&urdf)?;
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

fn validate_tool(raw: &RawTool, file: DataFile, ctx: &Ctx<'_>) -> Result<ToolPart> {
    let tool = load_tool(&file)?;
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
