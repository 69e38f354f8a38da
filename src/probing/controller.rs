//! Controller timing: when the trigger is seen and which pose is recorded.
//!
//! The probe's signal is seen at the first servo tick at or after `trigger + latency`
//! (facts.md: UR e-Series cycle 2 ms; no hardware position latch, so the instant is known
//! only to one cycle). The tick phase relative to the move start is random per touch.
//! `Latched` records the pose at that tick; `AfterStop` (the paper's wording: stop at
//! once, then record) adds the stopping distance `v²/(2a)` of a constant deceleration.

use rand::{Rng, RngExt};

/// Which pose the controller records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RecordingMode {
    /// The pose at the servo tick that saw the trigger.
    #[default]
    Latched,
    /// The pose after the arm has stopped.
    AfterStop,
}

impl RecordingMode {
    /// The name used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            RecordingMode::Latched => "latched",
            RecordingMode::AfterStop => "after_stop",
        }
    }
}

/// The controller of a probing move, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerModel {
    /// Approach speed along the path, m/s (default: 10 mm/s).
    pub approach_speed: f64,
    /// Servo cycle, s; 0 means a perfect latch (default: 0).
    pub cycle: f64,
    /// Input latency before the signal reaches the controller, s (default: 0).
    pub latency: f64,
    /// What is recorded (default: latched).
    pub recording: RecordingMode,
    /// Deceleration of the stop, m/s² (default: 1 m/s²).
    pub deceleration: f64,
}

impl Default for ControllerModel {
    fn default() -> Self {
        ControllerModel {
            approach_speed: 0.010,
            cycle: 0.0,
            latency: 0.0,
            recording: RecordingMode::Latched,
            deceleration: 1.0,
        }
    }
}

impl ControllerModel {
    /// The stopping distance `v²/(2a)`, metres.
    pub fn stopping_distance(&self) -> f64 {
        self.approach_speed * self.approach_speed / (2.0 * self.deceleration)
    }

    /// The path distance from the trigger to the servo tick that sees it, for a tick
    /// phase `phase` in `[0, 1)` (the fraction of a cycle from the last tick to the
    /// signal's arrival): `v·(latency + (1 − phase)·cycle)`.
    pub fn tick_distance(&self, phase: f64) -> f64 {
        self.approach_speed * (self.latency + (1.0 - phase) * self.cycle)
    }

    /// The path distance past the trigger at which the pose is recorded.
    pub fn recorded_distance(&self, phase: f64) -> f64 {
        let tick = self.tick_distance(phase);
        match self.recording {
            RecordingMode::Latched => tick,
            RecordingMode::AfterStop => tick + self.stopping_distance(),
        }
    }

    /// A uniform random tick phase in `[0, 1)`. One draw whatever the cycle (with no
    /// cycle the phase does not matter: [`ControllerModel::tick_distance`] ignores it),
    /// so that the draws after it do not depend on the cycle.
    pub fn sample_phase<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        rng.random::<f64>()
    }
}
