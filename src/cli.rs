//! The command line's definitions (clap); no logic lives here.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use tcpcal::calibration::{Method, SphereFit};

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
    Calibrate {
        /// The touch log (see README: "The touch-log CSV").
        touches: PathBuf,
        /// virtual-reference | stacked | joint | four-point.
        #[arg(long, default_value = "joint")]
        method: Method,
        /// Sphere fit of the two-step methods: algebraic | jacobi | geometric | known-radius.
        #[arg(long, default_value = "algebraic")]
        sphere_fit: SphereFit,
        /// Calibration sphere radius in mm (overrides the log's comment line).
        #[arg(long, value_name = "R")]
        sphere_radius_mm: Option<f64>,
        /// Ball radius in mm for every stylus (`1.0`) or per stylus (`main=1.0,upper=1.5`).
        #[arg(long, value_name = "r|NAME=r,...")]
        ball_radius_mm: Option<String>,
        /// Print one JSON object instead of the readable report.
        #[arg(long)]
        json: bool,
    },
}
