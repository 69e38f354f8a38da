//! The command line's definitions (clap): one variant per subcommand, each wrapping the
//! arguments struct of its command in [`tcpcal::commands`]; no logic lives here.

use clap::{Parser, Subcommand};
use tcpcal::commands::calibrate::CalibrateArgs;
use tcpcal::commands::check::CheckArgs;
use tcpcal::commands::paper::PaperArgs;
use tcpcal::commands::robot::{FkArgs, IkArgs};
use tcpcal::commands::run::{MergeArgs, RunArgs};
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

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Calibrate the styli of a recorded touch log (CSV).
    Calibrate(CalibrateArgs),
    /// Run a scenario's Monte Carlo study; exit 1 when a gate fails.
    Run(RunArgs),
    /// Reproduce the paper's Tables 2, 3 and 4 (writes results/paper/); exit 1 when a gate fails.
    Paper(PaperArgs),
    /// Combine shard directories into one result.
    Merge(MergeArgs),
    /// Validate a scenario: reachability, collisions, pose-set quality; print it resolved.
    Check(CheckArgs),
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
