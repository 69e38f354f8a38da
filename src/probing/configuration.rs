//! The arm's configuration across a procedure: where each group begins.
//!
//! A controller moving from one group to the next keeps its configuration (its
//! inverse-kinematics branch), so each group's first touch starts on the branch the arm
//! is already on ([`crate::robot::Robot::inverse_keeping_configuration`]); the touches of
//! a group then follow one another on that branch. A procedure may instead give every
//! group its own seed ([`Procedure::group_seeds`]): the group starts on that seed's
//! branch.

use super::procedure::{Procedure, TouchTarget};
use super::touch::{
    ProbingModels, SimulatedTouch, TouchFault, simulate_touch, simulate_touch_from,
    simulate_touch_replayed, start_pose,
};
use super::touch_replay::{GroupStartKey, TouchReplay};
use crate::math::Mat3;
use crate::robot::{ArmConfiguration, Joints, Pose};
use crate::world::World;
use rand::Rng;

/// The configuration the arm holds along a procedure, as far as the caller knows it: the
/// joints and, once known, their configuration (which saves finding it again).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldPose {
    /// The joints the arm holds.
    pub joints: Joints,
    /// Their configuration, when known.
    pub configuration: Option<ArmConfiguration>,
}

impl HeldPose {
    /// The arm at `joints`, configuration not yet known.
    pub fn at(joints: Joints) -> Self {
        HeldPose {
            joints,
            configuration: None,
        }
    }

    /// The arm as group `group` of `procedure` begins: at the group's own seed when the
    /// procedure gives one per group ([`Procedure::group_seeds`]), else as it is.
    pub fn begin_group(&mut self, procedure: &Procedure, group: usize) {
        if let Some(own) = procedure.group_seeds.as_ref().and_then(|s| s.get(group)) {
            *self = HeldPose::at(*own);
        }
    }
}

/// One touch of a group by stylus `stylus` from the pose `arm` holds: the group's first
/// touch starts where [`start_sphere_group`] put the arm (no second inverse kinematics),
/// the others from the previous touch's start; `arm` is left at this touch's start.
///
/// # Errors
/// A [`TouchFault`] when the touch gives no usable pose.
pub fn touch_in_group<R: Rng + ?Sized>(
    world: &World,
    models: &ProbingModels,
    stylus: usize,
    target: &TouchTarget,
    standoff: f64,
    arm: &mut HeldPose,
    rng: &mut R,
) -> Result<SimulatedTouch, TouchFault> {
    if target.index == 0 {
        simulate_touch_from(world, models, stylus, target, standoff, &arm.joints, rng)
    } else {
        simulate_touch(
            world,
            models,
            stylus,
            target,
            standoff,
            &mut arm.joints,
            rng,
        )
    }
}

/// [`touch_in_group`] with the touch's noise-free part from `replay` when an earlier
/// calibration of the trial made the same move ([`super::touch_replay`]); the same
/// result, bit for bit.
///
/// # Errors
/// A [`TouchFault`] when the touch gives no usable pose.
#[allow(clippy::too_many_arguments)]
pub(crate) fn touch_in_group_replayed<R: Rng + ?Sized>(
    world: &World,
    models: &ProbingModels,
    stylus: usize,
    target: &TouchTarget,
    standoff: f64,
    arm: &mut HeldPose,
    replay: &mut TouchReplay,
    rng: &mut R,
) -> Result<SimulatedTouch, TouchFault> {
    let solve_start = target.index != 0;
    let mut seed = arm.joints;
    let touch = simulate_touch_replayed(
        world,
        models,
        stylus,
        target,
        standoff,
        &mut seed,
        solve_start,
        replay,
        rng,
    );
    arm.joints = seed;
    touch
}

/// [`start_sphere_group`] taken from `replay` when an earlier calibration of the trial
/// started the group from the same pose.
///
/// # Errors
/// [`TouchFault::Unreachable`] when the start pose cannot be reached.
pub(crate) fn start_sphere_group_replayed(
    world: &World,
    procedure: &Procedure,
    stylus: usize,
    group: usize,
    held: &mut HeldPose,
    replay: &mut TouchReplay,
) -> Result<bool, TouchFault> {
    let key = GroupStartKey {
        stylus,
        group,
        held: *held,
    };
    let (after, outcome) = replay.group_start(key, |h| {
        start_sphere_group(world, procedure, stylus, group, h)
    });
    *held = after;
    outcome
}

/// Moves `held` (the pose the arm holds) to the start pose of group `group`'s first
/// touch by stylus `stylus`, on the configuration it holds or on the group's own seed's
/// ([`HeldPose::begin_group`]). Returns whether the configuration had to change (no
/// solution on that branch within the joint limits).
///
/// # Errors
/// [`TouchFault::Unreachable`] when the start pose cannot be reached.
pub fn start_sphere_group(
    world: &World,
    procedure: &Procedure,
    stylus: usize,
    group: usize,
    held: &mut HeldPose,
) -> Result<bool, TouchFault> {
    held.begin_group(procedure, group);
    let tool = &world.tool.styli[stylus];
    let axis = (tool.ball_center - tool.stem_from).normalize();
    let Some(first) = procedure.group_targets(group, &axis).next() else {
        return Ok(false);
    };
    move_keeping_configuration(
        world,
        &start_pose(world, stylus, &first, procedure.standoff),
        held,
    )
}

/// Moves `held` to the nominal pin-alignment pose of stylus `stylus` at orientation
/// `rotation` (the ball centre on the pin tip), keeping its configuration. Returns
/// whether the configuration had to change.
///
/// # Errors
/// [`TouchFault::Unreachable`] when the pose cannot be reached.
pub fn start_pin_alignment(
    world: &World,
    stylus: usize,
    rotation: &Mat3,
    held: &mut HeldPose,
) -> Result<bool, TouchFault> {
    let t = world.tool.styli[stylus].ball_center;
    let pose = Pose::new(*rotation, world.scene.pin_tip - rotation * t);
    move_keeping_configuration(world, &pose, held)
}

/// Moves `held` to `pose` on the configuration it holds; returns whether that had to
/// change.
///
/// # Errors
/// [`TouchFault::Unreachable`] when `pose` cannot be reached.
pub fn move_keeping_configuration(
    world: &World,
    pose: &Pose,
    held: &mut HeldPose,
) -> Result<bool, TouchFault> {
    let robot = &world.robot;
    let wanted = held
        .configuration
        .unwrap_or_else(|| robot.configuration(&held.joints));
    let (q, reached) = robot
        .inverse_on_configuration(pose, &held.joints, wanted)
        .map_err(|e| TouchFault::Unreachable(e.to_string()))?;
    *held = HeldPose {
        joints: q,
        configuration: Some(reached),
    };
    Ok(reached != wanted)
}
