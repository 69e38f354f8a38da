//! `tcpcal simulate SCENARIO.toml --export TOUCHES.csv [--seed S]`: one simulated
//! calibration's raw touches, in the touch-log format, with the truth beside them.

use crate::error::{Error, Result};
use crate::probing::simulate::{CalibrationKinds, simulate_calibration};
use crate::probing::streams::TrialStreams;
use crate::probing::touch::ProbingModels;
use crate::scenario::{Overrides, Scenario};
use crate::touchlog::write_touch_log;
use std::path::Path;

/// The arguments of `simulate`.
#[derive(Debug, Clone, clap::Args)]
pub struct SimulateArgs {
    /// The scenario (TOML).
    pub scenario: std::path::PathBuf,
    /// The touch log to write.
    #[arg(long, value_name = "TOUCHES.csv")]
    pub export: std::path::PathBuf,
    /// The random seed (default: the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
}

/// Runs `simulate` and returns the message to print.
///
/// # Errors
/// A bad scenario, an unreachable pose, or a file that cannot be written.
pub fn simulate(scenario_file: &Path, export: &Path, seed: Option<u64>) -> Result<String> {
    // The seed override reseeds what the scenario draws at load (random orientations).
    let overrides = Overrides { seed, trials: None };
    let scenario = Scenario::load_with(scenario_file, overrides)?;
    let seed = scenario.seed;
    // The streams of trial 0 of a study with this seed: the same robot and touches.
    let streams = TrialStreams::new(seed, 0);
    let world = scenario.trial_world(&mut streams.robot())?;
    // An exported log carries the recorded joint angles.
    let models = ProbingModels {
        record_joints: true,
        ..ProbingModels::from(&scenario)
    };
    let sim = simulate_calibration(
        &world,
        &scenario.procedure,
        &models,
        &scenario.operator,
        &scenario.styli,
        CalibrationKinds {
            sphere: true,
            pin: true,
        },
        &streams.calibration(0),
    )?;
    let mut log = sim.log;
    if log.is_empty() {
        return Err(Error::degenerate_data(format!(
            "{}: no touch gave a pose: {}",
            scenario_file.display(),
            sim.faults.join("; ")
        )));
    }
    log.comments.push(format!(
        " simulated by tcpcal {} from scenario `{}` ({}), seed {seed}, trial 0",
        env!("CARGO_PKG_VERSION"),
        scenario.name,
        scenario_file.display()
    ));
    for f in &sim.faults {
        log.comments.push(format!(" fault (not in the log): {f}"));
    }
    write_touch_log(&log, export)?;
    let count =
        |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    let mut out = format!(
        "{}: {} rows ({}, {}) from scenario `{}`, seed {seed}\n",
        export.display(),
        log.len(),
        count(log.styli.len(), "stylus", "styli"),
        count(log.groups.len(), "group", "groups"),
        scenario.name
    );
    for f in &sim.faults {
        out.push_str(&format!("fault: {f}\n"));
    }
    Ok(out)
}
