//! The noise-free part of the touches, computed once per trial.
//!
//! A study repeats a calibration several times on one simulated robot: each repeat
//! plans the same moves from the same joints, so the part of a touch that no random
//! draw enters (the start's inverse kinematics and Jacobian, the first contact along the
//! move, the exact joints at the cast's estimate: [`super::touch::PreparedMove`]) and
//! each group's start on the arm's configuration are the same in every repeat. A
//! [`TouchReplay`] records them in the first repeat and hands them to the next ones,
//! checked against everything they depend on (the stylus, the planned move, the joints
//! it starts from): a step that differs is computed again, so the results are those of
//! computing every step, bit for bit. It is only valid within one world and one set of
//! probing models (one trial); the caller makes a new one per trial.

use super::configuration::HeldPose;
use super::touch::{PreparedMove, TouchFault};
use crate::math::{Mat3, Vec3};
use crate::robot::Joints;

/// What a touch's noise-free part depends on, besides the world and the models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TouchKey {
    /// The stylus.
    pub(crate) stylus: usize,
    /// The flange orientation of the move.
    pub(crate) rotation: Mat3,
    /// The direction of the move.
    pub(crate) direction: Vec3,
    /// The flange position at the start of the move, metres.
    pub(crate) start: Vec3,
    /// The stand-off, metres.
    pub(crate) standoff: f64,
    /// The joints the start is solved nearest (`solve_start`) or the start joints.
    pub(crate) seed: Joints,
    /// Whether the start is solved from `seed`.
    pub(crate) solve_start: bool,
}

/// What a group's start depends on, besides the world and the procedure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GroupStartKey {
    /// The stylus.
    pub(crate) stylus: usize,
    /// The group.
    pub(crate) group: usize,
    /// The pose the arm holds before the group.
    pub(crate) held: HeldPose,
}

/// One recorded step.
// Stored by value: a trial records a few dozen steps in one vector, where
// boxing the large variant would allocate once per touch.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Step {
    /// A touch: its key and its noise-free part (or why its start cannot be reached).
    Touch(TouchKey, Result<PreparedMove, TouchFault>),
    /// A group's start: its key, the pose the arm holds after it and the outcome.
    GroupStart(GroupStartKey, HeldPose, Result<bool, TouchFault>),
}

/// The noise-free steps of one calibration, in the order it takes them, for the
/// repeats after it (module documentation).
#[derive(Debug, Clone, Default)]
pub struct TouchReplay {
    steps: Vec<Step>,
    cursor: usize,
    replayed: u64,
}

impl TouchReplay {
    /// An empty replay (for one trial).
    pub fn new() -> Self {
        Self::default()
    }

    /// Back to the first step: at the start of each calibration.
    pub fn rewind(&mut self) {
        self.cursor = 0;
    }

    /// How many steps are recorded.
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    /// How many steps were taken from the record instead of computed.
    pub fn replayed(&self) -> u64 {
        self.replayed
    }

    /// Whether no step is recorded.
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// The step at the cursor when `matches` it, else the one `compute` makes (recorded
    /// there, replacing the steps after it); the cursor moves on.
    fn step(&mut self, matches: impl Fn(&Step) -> bool, compute: impl FnOnce() -> Step) -> &Step {
        let i = self.cursor;
        self.cursor += 1;
        if i < self.steps.len() && matches(&self.steps[i]) {
            self.replayed += 1;
            return &self.steps[i];
        }
        self.steps.truncate(i);
        self.steps.push(compute());
        &self.steps[i]
    }

    /// The noise-free part of the touch with `key`, recorded or computed.
    pub(crate) fn touch(
        &mut self,
        key: TouchKey,
        compute: impl FnOnce() -> Result<PreparedMove, TouchFault>,
    ) -> &Result<PreparedMove, TouchFault> {
        let step = self.step(
            |s| matches!(s, Step::Touch(k, _) if *k == key),
            || Step::Touch(key, compute()),
        );
        match step {
            Step::Touch(_, prepared) => prepared,
            Step::GroupStart(..) => unreachable!("a touch step is recorded as a touch"),
        }
    }

    /// The pose after the group start with `key` and its outcome, recorded or computed
    /// (`compute` moves the arm from `key.held` and returns the outcome).
    pub(crate) fn group_start(
        &mut self,
        key: GroupStartKey,
        compute: impl FnOnce(&mut HeldPose) -> Result<bool, TouchFault>,
    ) -> (HeldPose, Result<bool, TouchFault>) {
        let step = self.step(
            |s| matches!(s, Step::GroupStart(k, ..) if *k == key),
            || {
                let mut held = key.held;
                let outcome = compute(&mut held);
                Step::GroupStart(key, held, outcome)
            },
        );
        match step {
            Step::GroupStart(_, held, outcome) => (*held, outcome.clone()),
            Step::Touch(..) => unreachable!("a group start is recorded as a group start"),
        }
    }
}
