//! The command line's definitions (clap): one variant per subcommand, each wrapping the
//! arguments struct of its command in [`tcpcal::commands`]; no logic lives here.

use clap::{Parser, Subcommand};
use std::ffi::OsString;
use tcpcal::commands::calibrate::CalibrateArgs;
use tcpcal::commands::check::CheckArgs;
use tcpcal::commands::merge::MergeArgs;
use tcpcal::commands::paper::PaperArgs;
use tcpcal::commands::record::RecordArgs;
use tcpcal::commands::robot::{FkArgs, IkArgs};
use tcpcal::commands::run::RunArgs;
use tcpcal::commands::simulate::SimulateArgs;

/// Touch-probe TCP calibration for six-axis robots, and a physics test bench that tells
/// how accurate a calibration procedure really is.
#[derive(Debug, Parser)]
#[command(name = "tcpcal", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

impl Cli {
    /// Whether the command prints JSON (`calibrate --json` / `--format json`,
    /// `robot fk|ik --json`): its errors are then printed as JSON on stdout too.
    pub fn wants_json(&self) -> bool {
        match &self.command {
            Command::Calibrate(a) => a.wants_json(),
            Command::Identify(a) => a.json,
            Command::Correct(a) => a.json,
            Command::Robot {
                command: RobotCommand::Fk(a),
            } => a.json,
            Command::Robot {
                command: RobotCommand::Ik(a),
            } => a.json,
            _ => false,
        }
    }
}

/// Whether a command line that clap rejected asked for JSON output: `calibrate` or
/// `robot` (or `correct`) with `--json`, `--format json` or `--format=json`.
pub fn args_want_json(args: &[OsString]) -> bool {
    let args: Vec<&str> = args.iter().skip(1).filter_map(|a| a.to_str()).collect();
    let json_command = matches!(
        args.iter().find(|a| !a.starts_with('-')),
        Some(&"calibrate" | &"robot" | &"correct")
    );
    json_command
        && (args.contains(&"--json")
            || args.contains(&"--format=json")
            || args.windows(2).any(|w| w == ["--format", "json"]))
}

/// A clap error as the crate's [`tcpcal::Error::Usage`]: the flag clap names (when it
/// names one) and its message without the `error: ` prefix and the help hint.
pub fn usage_error(e: &clap::Error) -> tcpcal::Error {
    let flag = match e.get(clap::error::ContextKind::InvalidArg) {
        Some(clap::error::ContextValue::String(s)) => {
            s.split_whitespace().next().unwrap_or_default().to_string()
        }
        _ => String::new(),
    };
    let rendered = e.render().to_string();
    let message = rendered
        .trim_start_matches("error: ")
        .lines()
        .filter(|l| !l.starts_with("For more information"))
        .collect::<Vec<_>>()
        .join("\n")
        .trim()
        .to_string();
    tcpcal::Error::Usage { flag, message }
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Calibrate the styli of a recorded touch log (CSV).
    Calibrate(CalibrateArgs),
    /// Identify the robot's kinematic errors, TCPs and sphere centres from touches with joints.
    Identify(crate::commands::identify::IdentifyArgs),
    /// Correct desired tool poses for a controller with the nominal model, so that the
    /// identified robot reaches them: the targets to send, and their joints.
    Correct(crate::commands::correct::CorrectArgs),
    /// Run a scenario's Monte Carlo study; exit 1 when a gate fails.
    Run(RunArgs),
    /// Reproduce the paper's Tables 2, 3 and 4 (writes results/paper/); exit 1 when a gate fails.
    Paper(PaperArgs),
    /// Combine shard directories into one result.
    Merge(MergeArgs),
    /// Validate a scenario: reachability, collisions, pose-set quality; print it resolved.
    Check(CheckArgs),
    /// Record the touch log a generated robot program sends, live (loopback by default;
    /// a network address must be given with --listen).
    Record(RecordArgs),
    /// Simulate one calibration of a scenario and write its raw touches as a touch log.
    Simulate(SimulateArgs),
    /// Check a robot file: forward and inverse kinematics.
    Robot {
        /// fk | ik.
        #[command(subcommand)]
        command: RobotCommand,
    },
}

/// `tcpcal robot …`.
#[derive(Debug, Subcommand)]
pub enum RobotCommand {
    /// Forward kinematics: the flange pose in the base frame for given joint angles.
    Fk(FkArgs),
    /// Inverse kinematics: joint solutions for a flange pose.
    Ik(IkArgs),
}
