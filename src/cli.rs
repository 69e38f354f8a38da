//! The command line's definitions (clap); no logic lives here.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use tcpcal::commands::calibrate::CalibrateArgs;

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
    Run {
        /// The scenario (TOML).
        scenario: PathBuf,
        /// Number of trials (overrides the scenario).
        #[arg(long)]
        trials: Option<u64>,
        /// Random seed (overrides the scenario).
        #[arg(long)]
        seed: Option<u64>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Output directory (default: results/<scenario name>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Run only shard K of N of the trials (write a mergeable partial result).
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
    },
    /// Reproduce the paper's Tables 2, 3 and 4 (writes results/paper/); exit 1 when a gate fails.
    Paper {
        /// Trials per scenario (default: each scenario's, 10,000).
        #[arg(long)]
        trials: Option<u64>,
        /// Output directory (default: results/paper).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Directory holding paper_table2.toml, paper_table3.toml, paper_table4.toml
        /// (default: the tcpcal tree's scenarios/).
        #[arg(long)]
        scenarios: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Combine shard directories into one result.
    Merge {
        /// The shards' output directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where to write the merged result.
        #[arg(long)]
        out: PathBuf,
    },
    /// Validate a scenario: reachability, collisions, pose-set quality; print it resolved.
    Check {
        /// The scenario (TOML).
        scenario: PathBuf,
    },
    /// Simulate one calibration of a scenario and write its raw touches as a touch log.
    Simulate {
        /// The scenario (TOML).
        scenario: PathBuf,
        /// The touch log to write.
        #[arg(long, value_name = "TOUCHES.csv")]
        export: PathBuf,
        /// The random seed (default: the scenario's).
        #[arg(long)]
        seed: Option<u64>,
    },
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
    Fk {
        /// The robot's URDF (e.g. robots/ur10e.urdf).
        urdf: PathBuf,
        /// Six joint angles in degrees, comma-separated.
        #[arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            required = true
        )]
        joints_deg: Vec<f64>,
        /// Print JSON: {"position_mm": [x, y, z], "rotation": [[…], […], […]]}.
        #[arg(long)]
        json: bool,
    },
    /// Inverse kinematics: joint solutions for a flange pose.
    Ik {
        /// The robot's URDF.
        urdf: PathBuf,
        /// x,y,z in mm and A,B,C in degrees (KUKA convention, R = Rz(A)·Ry(B)·Rx(C)).
        #[arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            required = true
        )]
        pose_mm_deg: Vec<f64>,
        /// Six joint angles in degrees to choose the nearest solution (and warm-start DLS).
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
        seed_deg: Option<Vec<f64>>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}
