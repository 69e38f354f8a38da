//! The arm's configuration across a procedure: where each group begins.
//!
//! A controller moving from one group to the next keeps its configuration (its
//! inverse-kinematics branch), so each group's first touch starts on the branch the arm
//! is already on ([`crate::robot::Robot::inverse_keeping_configuration`]); the touches of
//! a group then follow one another on that branch. A procedure may instead give every
//! group its own seed ([`Procedure::group_seeds`]): the group starts on that seed's
//! branch.

use super::procedure::Procedure;
use super::touch::{TouchFault, start_pose};
use crate::math::Mat3;
use crate::robot::{Joints, Pose};
use crate::world::World;

/// Moves `seed` (the joints the arm holds) to the start pose of group `group`'s first
/// touch by stylus `stylus`, on the configuration of the group's seed
/// ([`Procedure::group_seed`]). Returns whether the configuration had to change (no
/// solution on that branch within the joint limits).
///
/// # Errors
/// [`TouchFault::Unreachable`] when the start pose cannot be reached.
pub fn start_sphere_group(
    world: &World,
    procedure: &Procedure,
    stylus: usize,
    group: usize,
    seed: &mut Joints,
) -> Result<bool, TouchFault> {
    *seed = procedure.group_seed(group, seed);
    let tool = &world.tool.styli[stylus];
    let axis = (tool.ball_center - tool.stem_from).normalize();
    let Some(first) = procedure.group_targets(group, &axis).next() else {
        return Ok(false);
    };
    move_keeping_configuration(
        world,
        &start_pose(world, stylus, &first, procedure.standoff),
        seed,
    )
}

/// Moves `seed` to the nominal pin-alignment pose of stylus `stylus` at orientation
/// `rotation` (the ball centre on the pin tip), keeping the configuration of `seed`.
/// Returns whether the configuration had to change.
///
/// # Errors
/// [`TouchFault::Unreachable`] when the pose cannot be reached.
pub fn start_pin_alignment(
    world: &World,
    stylus: usize,
    rotation: &Mat3,
    seed: &mut Joints,
) -> Result<bool, TouchFault> {
    let t = world.tool.styli[stylus].ball_center;
    let pose = Pose::new(*rotation, world.scene.pin_tip - rotation * t);
    move_keeping_configuration(world, &pose, seed)
}

fn move_keeping_configuration(
    world: &World,
    pose: &Pose,
    seed: &mut Joints,
) -> Result<bool, TouchFault> {
    let (q, changed) = world
        .robot
        .inverse_keeping_configuration(pose, seed)
        .map_err(|e| TouchFault::Unreachable(e.to_string()))?;
    *seed = q;
    Ok(changed)
}
