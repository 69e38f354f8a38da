//! The noise-free part of the touches, computed once.
//!
//! A study repeats a calibration several times on one simulated robot per trial, and
//! every trial plans the same moves from the same joints. Two parts of a touch enter no
//! random draw: its nominal part (the start's inverse kinematics and Jacobian:
//! `touch::NominalMove`), which depends on the nominal robot only and is the same in every
//! trial, and its contact estimate (the first contact along the true move and the exact
//! joints there: `touch::ContactEstimate`), which depends on the trial's true robot and is
//! the same in every repeat. Each group's start on the arm's configuration is nominal
//! too, and so is each pin alignment's start (the joints with the ball on the pin tip,
//! where the operator's alignment begins: `operator::OperatorModel::align`). A [`TouchReplay`] records them as a calibration takes them and hands them to the
//! calibrations after it, checked against everything they depend on besides the
//! scenario (the stylus, the planned move, the joints it starts from): a step that
//! differs is computed again, so the results are those of computing every step, bit for
//! bit.
//!
//! It is valid for one scenario's world, tool and probing models (one per worker
//! thread of a study); [`TouchReplay::begin_trial`] forgets the contact estimates when
//! the true robot changes.

use super::configuration::HeldPose;
use super::touch::{ContactEstimate, NominalMove, StartMotion, TouchFault};
use crate::math::{Mat3, Vec3};
use crate::robot::{ArmConfiguration, JacobianLu, Joints};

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

/// What a pin alignment's nominal start depends on, besides the nominal robot and the
/// tool: the pin, the stylus, the flange orientation and the arm configuration it is
/// solved on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PinStartKey {
    /// The pin tip, base frame, metres.
    pub(crate) pin_tip: Vec3,
    /// The stylus.
    pub(crate) stylus: usize,
    /// The flange orientation of the alignment.
    pub(crate) rotation: Mat3,
    /// The configuration the arm holds.
    pub(crate) configuration: ArmConfiguration,
}

/// A pin alignment's nominal start: the nominal joints that put the ball centre on the
/// pin tip at the key's orientation on its configuration (solved from the joints the arm
/// held at the first alignment that needed them: a later one moves each by whole turns
/// nearest its own), and the factorised nominal Jacobian there.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PinStart {
    /// The joints, radians.
    pub(crate) joints: Joints,
    /// The factorised nominal Jacobian at them.
    pub(crate) lu: JacobianLu,
}

/// One recorded nominal step.
// Stored by value: a calibration records a few dozen steps in one vector, where boxing
// the large variant would allocate once per touch.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum NominalStep {
    /// A touch: its key and its nominal part (or why its start cannot be reached).
    Touch(TouchKey, Result<NominalMove, TouchFault>),
    /// A group's start: its key, the pose the arm holds after it and the outcome.
    GroupStart(GroupStartKey, HeldPose, Result<bool, TouchFault>),
}

/// A step's contact estimate in this trial.
#[allow(clippy::large_enum_variant)] // by value, as `NominalStep`
#[derive(Debug, Clone)]
enum TrialPart {
    /// Not known yet (a new trial, or a group start).
    Unknown,
    /// Computed: `None` when the start is singular or unreachable.
    Known(Option<Result<ContactEstimate, TouchFault>>),
}

/// The noise-free steps of a calibration, in the order it takes them, for the
/// calibrations after it (module documentation).
#[derive(Debug, Clone, Default)]
pub struct TouchReplay {
    /// The nominal part of every step, kept across trials.
    nominal: Vec<NominalStep>,
    /// The contact estimates of this trial's touches, by step.
    contacts: Vec<TrialPart>,
    cursor: usize,
    replayed: u64,
    /// The pin alignments' nominal starts, kept across trials (`None`: none on that
    /// configuration).
    pin_starts: Vec<(PinStartKey, Option<PinStart>)>,
}

impl TouchReplay {
    /// An empty replay (for one scenario and worker thread).
    pub fn new() -> Self {
        Self::default()
    }

    /// A new trial (a new true robot): forgets the contact estimates and rewinds.
    pub fn begin_trial(&mut self) {
        self.contacts.clear();
        self.cursor = 0;
    }

    /// Back to the first step: at the start of each calibration.
    pub fn rewind(&mut self) {
        self.cursor = 0;
    }

    /// How many steps are recorded.
    pub fn len(&self) -> usize {
        self.nominal.len()
    }

    /// Whether no step is recorded.
    pub fn is_empty(&self) -> bool {
        self.nominal.is_empty()
    }

    /// How many nominal parts and contact estimates were taken from the record instead
    /// of computed.
    pub fn replayed(&self) -> u64 {
        self.replayed
    }

    /// The nominal step at the cursor when `matches` it, else the one `compute` makes
    /// (recorded there, replacing the steps after it); the cursor moves on. Returns the
    /// step's index.
    fn nominal_step(
        &mut self,
        matches: impl Fn(&NominalStep) -> bool,
        compute: impl FnOnce() -> NominalStep,
    ) -> usize {
        let i = self.cursor;
        self.cursor += 1;
        if i < self.nominal.len() && matches(&self.nominal[i]) {
            self.replayed += 1;
            return i;
        }
        self.nominal.truncate(i);
        self.contacts.truncate(i);
        self.nominal.push(compute());
        i
    }

    /// The nominal part and the contact estimate of the touch with `key`, recorded or
    /// computed (`nominal`, then `contact` from a regular start); the estimate is `None`
    /// exactly when the start is singular or unreachable.
    pub(crate) fn touch(
        &mut self,
        key: TouchKey,
        nominal: impl FnOnce() -> Result<NominalMove, TouchFault>,
        contact: impl FnOnce(&NominalMove, &StartMotion) -> Result<ContactEstimate, TouchFault>,
    ) -> (
        &Result<NominalMove, TouchFault>,
        Option<&Result<ContactEstimate, TouchFault>>,
    ) {
        let i = self.nominal_step(
            |s| matches!(s, NominalStep::Touch(k, _) if *k == key),
            || NominalStep::Touch(key, nominal()),
        );
        if i >= self.contacts.len() {
            self.contacts.resize(i + 1, TrialPart::Unknown);
        }
        let NominalStep::Touch(_, recorded) = &self.nominal[i] else {
            unreachable!("a touch step is recorded as a touch")
        };
        match &mut self.contacts[i] {
            TrialPart::Known(_) => self.replayed += 1,
            unknown => {
                *unknown = TrialPart::Known(match recorded {
                    Ok(n) => n.start.as_ref().map(|start| contact(n, start)),
                    Err(_) => None,
                });
            }
        }
        let TrialPart::Known(estimate) = &self.contacts[i] else {
            unreachable!("the contact estimate was just recorded")
        };
        (recorded, estimate.as_ref())
    }

    /// The nominal start of the pin alignment with `key`, recorded or computed (by
    /// `compute`; not counted in [`TouchReplay::replayed`]).
    pub(crate) fn pin_start(
        &mut self,
        key: PinStartKey,
        compute: impl FnOnce() -> Option<PinStart>,
    ) -> Option<PinStart> {
        if let Some((_, start)) = self.pin_starts.iter().find(|(k, _)| *k == key) {
            return *start;
        }
        let start = compute();
        self.pin_starts.push((key, start));
        start
    }

    /// The pose after the group start with `key` and its outcome, recorded or computed
    /// (`compute` moves the arm from `key.held` and returns the outcome).
    pub(crate) fn group_start(
        &mut self,
        key: GroupStartKey,
        compute: impl FnOnce(&mut HeldPose) -> Result<bool, TouchFault>,
    ) -> (HeldPose, Result<bool, TouchFault>) {
        let i = self.nominal_step(
            |s| matches!(s, NominalStep::GroupStart(k, ..) if *k == key),
            || {
                let mut held = key.held;
                let outcome = compute(&mut held);
                NominalStep::GroupStart(key, held, outcome)
            },
        );
        match &self.nominal[i] {
            NominalStep::GroupStart(_, held, outcome) => (*held, outcome.clone()),
            NominalStep::Touch(..) => unreachable!("a group start is recorded as a group start"),
        }
    }
}
