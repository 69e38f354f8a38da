//! Warm-started inverse kinematics for the short moves of probing.
//!
//! [`inverse_near`] takes Newton steps on the nominal chain's geometric Jacobian from a
//! nearby joint vector: a millimetre move converges in two or three steps, several times
//! cheaper than the closed form with all of its branches. [`LocalIk`] goes further for
//! the many poses of one move: it factorises the Jacobian once and takes chord
//! (simplified Newton) steps with it, each one forward kinematics and a back
//! substitution. Both fall back to the robot's general solver when the shortcut does not
//! converge or leaves the joint limits, so the answer never depends on the shortcut.

use crate::math::{Vec3, Vec6};
use crate::robot::{IkError, JacobianLu, Joints, Pose, Robot};

/// Newton iterations before falling back to the general solver.
const MAX_STEPS: usize = 6;
/// Chord iterations before falling back to full Newton steps.
const MAX_CHORD_STEPS: usize = 12;
/// Position tolerance, metres.
const POSITION_TOLERANCE: f64 = 1e-13;
/// Orientation tolerance, radians.
const ROTATION_TOLERANCE: f64 = 1e-13;
/// A Newton step below this (radians) is the last one needed.
const CONVERGED_STEP: f64 = 1e-7;
/// The joint error (radians) a chord iteration may leave: about 1e-14 m at the flange of
/// an arm of 1.3 m reach, below the position tolerance.
const REMAINING_JOINT_ERROR: f64 = 1e-14;
/// A step larger than this (radians) means the linear model does not hold.
const MAX_STEP: f64 = 0.2;

/// The pose error of `pose` against `target` as a twist (position, rotation vector),
/// base frame.
#[inline]
fn pose_error(target: &Pose, pose: &Pose) -> Vec6 {
    let dp = target.translation - pose.translation;
    let dr = crate::robot::pose::rotation_log(&(target.rotation * pose.rotation.transpose()));
    Vec6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// Whether a pose error is within the tolerances.
#[inline]
fn converged(e: &Vec6) -> bool {
    e.fixed_rows::<3>(0).amax() < POSITION_TOLERANCE
        && e.fixed_rows::<3>(3).amax() < ROTATION_TOLERANCE
}

/// The nominal joints that reach `target`, starting from `near` (a solution of a pose
/// close by, on the branch to keep).
///
/// # Errors
/// As the robot's general inverse kinematics, when the shortcut does not apply.
pub fn inverse_near(robot: &Robot, target: &Pose, near: &Joints) -> Result<Joints, IkError> {
    let mut q = *near;
    for _ in 0..MAX_STEPS {
        let (pose, jacobian) = robot.nominal.forward_with_jacobian(&q);
        let e = pose_error(target, &pose);
        if converged(&e) {
            if robot.nominal.within_limits(&q) {
                return Ok(q);
            }
            break;
        }
        let Some(step) = JacobianLu::new(&jacobian).solve(&e) else {
            break;
        };
        if step.amax() > MAX_STEP {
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

/// The nominal Jacobian of one configuration, factorised once and reused for the
/// inverse kinematics of every pose of a short move near it (chord steps).
#[derive(Clone)]
pub struct LocalIk<'a> {
    robot: &'a Robot,
    lu: JacobianLu,
}

impl<'a> LocalIk<'a> {
    /// The factorised nominal Jacobian at joints `q`; `None` at a singularity.
    pub fn at(robot: &'a Robot, q: &Joints) -> Option<Self> {
        let (_, jacobian) = robot.nominal.forward_with_jacobian(q);
        let lu = JacobianLu::new(&jacobian);
        lu.is_invertible().then_some(LocalIk { robot, lu })
    }

    /// The local inverse kinematics of an earlier factorisation `lu` (of
    /// [`LocalIk::lu`]) on `robot`.
    pub fn with_lu(robot: &'a Robot, lu: JacobianLu) -> Self {
        LocalIk { robot, lu }
    }

    /// The factorised Jacobian.
    pub fn lu(&self) -> &JacobianLu {
        &self.lu
    }

    /// The first-order joint motion for a flange translation `translation` (base frame,
    /// metres) at constant orientation, at the factorised configuration; for a unit
    /// direction, the joint motion per metre of travel.
    pub fn joint_motion(&self, translation: &Vec3) -> Joints {
        let twist = Vec6::new(translation.x, translation.y, translation.z, 0.0, 0.0, 0.0);
        self.lu.solve(&twist).unwrap_or_else(Joints::zeros)
    }

    /// The nominal joints that reach `target`, from `guess` (close to the solution, on
    /// the branch to keep): chord steps with the factorised Jacobian, then
    /// [`inverse_near`] from the best iterate if they do not converge.
    ///
    /// # Errors
    /// As the robot's general inverse kinematics, when no shortcut applies.
    pub fn solve(&self, target: &Pose, guess: &Joints) -> Result<Joints, IkError> {
        let nominal = &self.robot.nominal;
        let mut q = *guess;
        let mut previous = f64::INFINITY;
        for _ in 0..MAX_CHORD_STEPS {
            let e = pose_error(target, &nominal.forward(&q));
            if converged(&e) {
                if nominal.within_limits(&q) {
                    return Ok(q);
                }
                break;
            }
            let Some(step) = self.lu.solve(&e) else {
                break;
            };
            let size = step.amax();
            if size > MAX_STEP {
                break;
            }
            q += step;
            // Chord steps converge linearly; with the rate ρ measured from the last two
            // steps, the error left after this one is at most ρ/(1 − ρ) times its size.
            let rate = size / previous;
            if previous.is_finite()
                && rate < 0.5
                && rate / (1.0 - rate) * size < REMAINING_JOINT_ERROR
                && nominal.within_limits(&q)
            {
                return Ok(q);
            }
            previous = size;
        }
        inverse_near(self.robot, target, &q)
    }
}
