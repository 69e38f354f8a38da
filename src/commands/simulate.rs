//! `tcpcal simulate SCENARIO.toml --export TOUCHES.csv [--seed S]`: one simulated
//! calibration's raw touches, in the touch-log format, with the truth beside them.

use crate::error::{Error, Result};
use crate::math::{Vec3, to_mm};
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
    let nominal_world = scenario.trial_world(&mut streams.robot())?;
    // The true sphere placed as the study's trial 0 places it (`placement_uncertainty_mm`).
    let placed =
        nominal_world.with_sphere_placed(scenario.placement_offset(&mut streams.placement()))?;
    let world = placed.as_ref().unwrap_or(&nominal_world);
    // An exported log carries the recorded joint angles.
    let models = ProbingModels {
        record_joints: true,
        ..ProbingModels::from(&scenario)
    };
    let sim = simulate_calibration(
        world,
        &scenario.procedure,
        &models,
        &scenario.operator,
        &scenario.styli,
        CalibrationKinds {
            sphere: true,
            pin: scenario.pin_enabled,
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
    let pattern = pattern_lines(&sim.pattern_centers, world.scene.sphere_center);
    for line in &pattern {
        log.comments.push(format!(" {line}"));
    }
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
    for line in &pattern {
        out.push_str(line);
        out.push('\n');
    }
    for f in &sim.faults {
        out.push_str(&format!("fault: {f}\n"));
    }
    Ok(out)
}

/// Per stylus, where its pattern was planned and its pattern error (planned minus true
/// centre, mm): the sphere-placement error a locating stage removes.
fn pattern_lines(centers: &[(String, Vec3)], truth: Vec3) -> Vec<String> {
    centers
        .iter()
        .map(|(name, c)| {
            let e = c - truth;
            format!(
                "pattern of stylus `{name}` planned about ({:.4}, {:.4}, {:.4}) mm: pattern error (planned - true centre) ({:.4}, {:.4}, {:.4}) mm, {:.4} mm",
                to_mm(c.x),
                to_mm(c.y),
                to_mm(c.z),
                to_mm(e.x),
                to_mm(e.y),
                to_mm(e.z),
                to_mm(e.norm())
            )
        })
        .collect()
}
