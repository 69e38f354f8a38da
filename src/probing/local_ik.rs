//! Warm-started inverse kinematics for the short moves of probing: Newton steps on the
//! nominal chain's geometric Jacobian from a nearby joint vector. A millimetre move
//! converges in two or three steps, several times cheaper than the closed form with all
//! of its branches; when it does not converge, or leaves the joint limits, the robot's
//! general solver is used instead, so the answer never depends on the shortcut.

use crate::robot::pose::rotation_log;
use crate::robot::{IkError, Joints, Pose, Robot};

/// Newton iterations before falling back to the general solver.
const MAX_STEPS: usize = 6;
/// Position tolerance, metres.
const POSITION_TOLERANCE: f64 = 1e-13;
/// Orientation tolerance, radians.
const ROTATION_TOLERANCE: f64 = 1e-13;
/// A Newton step below this (radians) is the last one needed.
const CONVERGED_STEP: f64 = 1e-7;

/// The nominal joints that reach `target`, starting from `near` (a solution of a pose
/// close by, on the branch to keep).
///
/// # Errors
/// As the robot's general inverse kinematics, when the shortcut does not apply.
pub fn inverse_near(robot: &Robot, target: &Pose, near: &Joints) -> Result<Joints, IkError> {
    let mut q = *near;
    for _ in 0..MAX_STEPS {
        let (pose, jacobian) = robot.nominal.forward_with_jacobian(&q);
        let dp = target.translation - pose.translation;
        let dr = rotation_log(&(target.rotation * pose.rotation.transpose()));
        if dp.amax() < POSITION_TOLERANCE && dr.amax() < ROTATION_TOLERANCE {
            if robot.nominal.within_limits(&q) {
                return Ok(q);
            }
            break;
        }
        let e = nalgebra::Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z);
        let Some(step) = jacobian.lu().solve(&e) else {
            break;
        };
        if step.amax() > 0.2 {
            break;
        }
        q += step;
        // Newton converges quadratically: after a step this small the remaining error
        // is of the order of its square times the chain's curvature (< 1e-13).
        if step.amax() < CONVERGED_STEP && robot.nominal.within_limits(&q) {
            return Ok(q);
        }
    }
    robot.inverse_nominal(target, near)
}
