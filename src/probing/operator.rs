//! The manual operator of the traditional four-point method.
//!
//! In each orientation the operator jogs the flange in the controller's Cartesian frame
//! until the *true* tip looks aligned with the pin tip. What is left is modelled per
//! alignment: an error across the line of sight (σ per axis) and along it (depth, σ), the
//! pin pushed or wobbling sideways while the tip is near it (σ per horizontal axis), and
//! the jog increment (the flange ends on the jog grid: a uniform error of ±½ increment per
//! axis); plus the robot's own noise. The recorded pose is the nominal forward kinematics
//! of the (noisy) recorded joints: a `point` row of the touch log.

use super::configuration::{HeldPose, move_keeping_configuration, start_pin_alignment};
use super::local_ik::LocalIk;
use super::robot_noise::RobotNoise;
use super::touch::TouchFault;
use super::touch_replay::{PinStart, PinStartKey, TouchReplay};
use crate::math::{Mat3, Vec3, Vec6};
use crate::robot::{ArmConfiguration, Joints, Pose};
use crate::world::World;
use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};

/// The operator, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OperatorModel {
    /// Alignment error across the line of sight, σ per axis, metres (default: 0).
    pub lateral_sigma: f64,
    /// Alignment error along the line of sight, σ, metres (default: 0).
    pub depth_sigma: f64,
    /// Jog increment, metres; 0 = continuous (default: 0).
    pub jog_increment: f64,
    /// Sideways displacement of the pin tip while aligning, σ per horizontal axis,
    /// metres (default: 0).
    pub pin_wobble_sigma: f64,
    /// The line of sight, unit, base frame (default: +y).
    pub view_direction: Vec3,
}

/// One pin alignment as the controller recorded it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Alignment {
    /// The recorded flange pose (nominal kinematics of the recorded joints).
    pub recorded: Pose,
    /// The recorded joints.
    pub joints: Joints,
    /// Whether the arm had to leave the configuration it held (no solution on it
    /// within the joint limits).
    pub configuration_changed: bool,
}

impl Default for OperatorModel {
    fn default() -> Self {
        OperatorModel {
            lateral_sigma: 0.0,
            depth_sigma: 0.0,
            jog_increment: 0.0,
            pin_wobble_sigma: 0.0,
            view_direction: Vec3::y(),
        }
    }
}

/// `σ·z` for one standard normal draw `z` (drawn whatever σ, so that the draws after it
/// do not depend on σ).
fn gauss<R: Rng + ?Sized>(rng: &mut R, sigma: f64) -> f64 {
    let z: f64 = StandardNormal.sample(rng);
    z * sigma
}

impl OperatorModel {
    /// Where the operator puts the true tip, relative to the pin tip: the alignment
    /// error plus the pin's wobble.
    pub fn sample_tip_error<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec3 {
        let v = self.view_direction;
        let helper = if v.z.abs() < 0.9 {
            Vec3::z()
        } else {
            Vec3::x()
        };
        let e1 = (helper - v * v.dot(&helper)).normalize();
        let e2 = v.cross(&e1);
        e1 * gauss(rng, self.lateral_sigma)
            + e2 * gauss(rng, self.lateral_sigma)
            + v * gauss(rng, self.depth_sigma)
            + Vec3::new(
                gauss(rng, self.pin_wobble_sigma),
                gauss(rng, self.pin_wobble_sigma),
                0.0,
            )
    }

    /// One alignment of stylus `stylus` on the pin at flange orientation `rotation`,
    /// starting from the pose `held` the arm holds and keeping its configuration where
    /// the joint limits allow (`held` is left at the aligned joints).
    ///
    /// # Errors
    /// [`TouchFault::Unreachable`] when the pose cannot be reached.
    pub fn align<R: Rng + ?Sized>(
        &self,
        world: &World,
        noise: &RobotNoise,
        stylus: usize,
        rotation: &Mat3,
        held: &mut HeldPose,
        rng: &mut R,
    ) -> Result<Alignment, TouchFault> {
        self.align_replaying(world, noise, stylus, rotation, held, None, rng)
    }

    /// [`OperatorModel::align`], with the alignment's nominal start ([`PinStart`]) from
    /// `replay` when an earlier alignment solved it: the same result, bit for bit.
    ///
    /// The operator jogs from the pin's nominal pose on the configuration the arm holds:
    /// chord steps from its joints, on the nominal Jacobian factorised there, bring the
    /// true tip to the target ([`chord_align`]). When they do not converge, leave the
    /// configuration's nearest solution or come near a limit, or the pin's pose is not
    /// reachable on it, or the arm has no closed-form inverse kinematics (UR), the
    /// alignment starts again from the exact inverse kinematics at the target and jogs
    /// from there.
    ///
    /// # Errors
    /// [`TouchFault::Unreachable`] when the pose cannot be reached.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn align_replaying<R: Rng + ?Sized>(
        &self,
        world: &World,
        noise: &RobotNoise,
        stylus: usize,
        rotation: &Mat3,
        held: &mut HeldPose,
        replay: Option<&mut TouchReplay>,
        rng: &mut R,
    ) -> Result<Alignment, TouchFault> {
        let robot = &world.robot;
        let t = world.tool.styli[stylus].ball_center;
        let target = world.scene.pin_tip + self.sample_tip_error(rng);
        let offset = noise.sample_offset(rng);
        let wanted = held
            .configuration
            .unwrap_or_else(|| robot.configuration(&held.joints));
        let key = PinStartKey {
            pin_tip: world.scene.pin_tip,
            stylus,
            rotation: *rotation,
            configuration: wanted,
        };
        let solve = || pin_start(world, stylus, rotation, held);
        // The closed form places each joint nearest the held one, whichever joints a
        // start was solved from; other solvers may not, so they always solve.
        let start = match replay {
            _ if robot.ur.is_none() => None,
            Some(replay) => replay.pin_start(key, solve),
            None => solve(),
        };
        let from_pin = start.and_then(|start| {
            align_from_pin(world, rotation, &t, &target, &offset, held, &start, wanted)
        });
        let (mut q, mut p, local, configuration_changed) = match from_pin {
            Some((q, p, local)) => {
                *held = HeldPose {
                    joints: q,
                    configuration: Some(wanted),
                };
                (q, p, local, false)
            }
            None => self.align_from_target(world, rotation, &t, &target, &offset, held)?,
        };
        // Three draws whatever the increment (uniform in [−½, ½) per axis).
        let grid = Vec3::from_fn(|_, _| rng.random::<f64>() - 0.5);
        if self.jog_increment > 0.0 {
            // From the first-order joints of the grid's offset (under half an increment).
            let to_grid = grid * self.jog_increment;
            p += to_grid;
            q = solve_at(&local, rotation, &p, &(q + local.joint_motion(&to_grid)))?;
        }
        held.joints = q;
        let joints = q + noise.sample_joint_noise(rng);
        Ok(Alignment {
            recorded: robot.nominal.forward(&joints),
            joints,
            configuration_changed,
        })
    }

    /// The alignment from the exact inverse kinematics at the target's commanded pose on
    /// the configuration `held` holds (the nearest solution when a limit forces a
    /// change): the aligned joints, the commanded flange position, the local inverse
    /// kinematics there and whether the configuration changed. `held` is left at the
    /// target's joints and their configuration.
    fn align_from_target<'w>(
        &self,
        world: &'w World,
        rotation: &Mat3,
        t: &Vec3,
        target: &Vec3,
        offset: &Vec3,
        held: &mut HeldPose,
    ) -> Result<(Joints, Vec3, LocalIk<'w>, bool), TouchFault> {
        let robot = &world.robot;
        // Jog until the true tip is at the target (a fixed point: the true robot differs
        // from the nominal one by a slowly varying offset).
        let mut p = target - rotation * t;
        let configuration_changed =
            move_keeping_configuration(world, &Pose::new(*rotation, p), held)?;
        let mut q = held.joints;
        // Jogging moves the flange by micrometres: chord steps on one factorisation.
        let Some(local) = LocalIk::at(robot, &q) else {
            return Err(TouchFault::Unreachable(
                "the alignment pose is at a singularity".into(),
            ));
        };
        match chord_align(world, &local, rotation, t, target, offset, &q) {
            Some((aligned, commanded)) => (q, p) = (aligned, commanded),
            // Large jogs move the joints by their first-order prediction, small ones are
            // solved exactly; the loop ends on an exact solution.
            None => {
                let mut exact = true;
                for _ in 0..30 {
                    let tip = true_tip(world, &q, t) + offset;
                    let step = target - tip;
                    if exact && step.amax() < super::touch::CONTACT_TOLERANCE {
                        break;
                    }
                    p += step;
                    q += local.joint_motion(&step);
                    exact = step.amax() < super::touch::PREDICTION_STEP;
                    if exact {
                        q = solve_at(&local, rotation, &p, &q)?;
                    }
                }
            }
        }
        Ok((q, p, local, configuration_changed))
    }
}

/// An alignment from the pin's start is kept only when each joint ends within this of
/// the held one (radians, half a turn less 1e-3 rad, above the held joints' scatter
/// between calibrations): no equivalent a whole turn away is then as near, so the closed
/// form from the held joints gives the same one.
const NEAREST_TURN: f64 = std::f64::consts::PI - 1e-3;

/// `q` with each joint moved by whole turns to lie nearest `reference`'s.
fn nearest_turns(q: &Joints, reference: &Joints) -> Joints {
    use std::f64::consts::TAU;
    Joints::from_fn(|i, _| q[i] + TAU * ((reference[i] - q[i]) / TAU).round())
}

/// A joint of an alignment from the pin's start this close to a limit (radians) may be
/// one the inverse kinematics would have put a turn away: the alignment then starts
/// again from the target's inverse kinematics.
const LIMIT_CLEARANCE: f64 = 0.01;

/// The alignment from the pin's nominal start `start` on configuration `wanted`: chord
/// steps from first-order joints where the nominal tip makes up for the true tip's offset
/// from it there (the kinematic error) and the robot's `offset`, so that they start
/// micrometres from the solution. The aligned joints, the commanded flange position and
/// the local inverse kinematics; `None` when the steps do not converge or end off the
/// solution the closed form would give from `held` (a joint nearly half a turn from the
/// held one, within [`LIMIT_CLEARANCE`] of a limit, or on another configuration).
#[allow(clippy::too_many_arguments)]
fn align_from_pin<'w>(
    world: &'w World,
    rotation: &Mat3,
    t: &Vec3,
    target: &Vec3,
    offset: &Vec3,
    held: &HeldPose,
    start: &PinStart,
    wanted: ArmConfiguration,
) -> Option<(Joints, Vec3, LocalIk<'w>)> {
    let robot = &world.robot;
    let local = LocalIk::with_lu(robot, start.lu);
    // Each joint a whole number of turns nearest the held one, as the closed form places
    // them.
    let q_pin = nearest_turns(&start.joints, &held.joints);
    let error = true_tip(world, &q_pin, t) - world.scene.pin_tip;
    let shift = target - offset - error - world.scene.pin_tip;
    let q0 = q_pin + local.joint_motion(&shift);
    let (q, p) = chord_align(world, &local, rotation, t, target, offset, &q0)?;
    // Clear of the limits too: the jog grid moves a joint by ~1e-5 rad.
    let chain = &robot.nominal;
    let nearest = (0..6).all(|i| {
        (q[i] - held.joints[i]).abs() < NEAREST_TURN
            && q[i] >= chain.lower_rad[i] + LIMIT_CLEARANCE
            && q[i] <= chain.upper_rad[i] - LIMIT_CLEARANCE
    });
    (nearest && robot.configuration(&q) == wanted).then_some((q, p, local))
}

/// The nominal start of an alignment of stylus `stylus` at orientation `rotation` from
/// the pose `held` the arm holds ([`start_pin_alignment`]): the joints with the ball
/// centre on the pin tip and the Jacobian there; `None` when that pose is not reachable
/// on the held configuration or is singular.
fn pin_start(world: &World, stylus: usize, rotation: &Mat3, held: &HeldPose) -> Option<PinStart> {
    let mut at_pin = *held;
    let changed = start_pin_alignment(world, stylus, rotation, &mut at_pin).ok()?;
    let local = LocalIk::at(&world.robot, &at_pin.joints).filter(|_| !changed)?;
    Some(PinStart {
        joints: at_pin.joints,
        lu: *local.lu(),
    })
}

/// The exact nominal joints at flange position `p` and orientation `rotation`, by chord
/// steps on `local` from `q`.
fn solve_at(
    local: &LocalIk<'_>,
    rotation: &Mat3,
    p: &Vec3,
    q: &Joints,
) -> Result<Joints, TouchFault> {
    local
        .solve(&Pose::new(*rotation, *p), q)
        .map_err(|e| TouchFault::Unreachable(e.to_string()))
}

/// The true position of the flange point `t` at joints `q`, with the joint compliance's
/// deflection there (the jogs span the kinematic error and the sag, up to a millimetre,
/// over which the deflection changes by ~1e-6 rad).
#[inline]
fn true_tip(world: &World, q: &Joints, t: &Vec3) -> Vec3 {
    let robot = &world.robot;
    robot.true_point_with(&robot.deflection_at(q), q, t)
}

/// Chord steps on the nominal Jacobian factorised in `local`, from the joints `q` of the
/// commanded first guess, toward joints whose true tip (plus the robot's `offset`) is at
/// `target` and whose nominal orientation is `rotation`: the position and orientation
/// errors corrected in one step each time. The true chain differs from the nominal one by
/// a slowly varying offset, so the steps contract by its slope (~1e-3) and a few reach
/// the tolerances ([`super::touch::CONTACT_TOLERANCE`] at the tip, 1e-13 rad). The
/// aligned joints and the commanded flange position there (their nominal forward
/// kinematics); `None` when the steps do not converge within the joint limits.
fn chord_align(
    world: &World,
    local: &LocalIk<'_>,
    rotation: &Mat3,
    t: &Vec3,
    target: &Vec3,
    offset: &Vec3,
    q: &Joints,
) -> Option<(Joints, Vec3)> {
    /// Orientation tolerance, radians (as the local inverse kinematics').
    const ROTATION_TOLERANCE: f64 = 1e-13;
    /// A step larger than this (radians) means the linear model does not hold.
    const MAX_STEP: f64 = 0.2;
    let nominal = &world.robot.nominal;
    let mut q = *q;
    for _ in 0..30 {
        let dp = target - (true_tip(world, &q, t) + offset);
        let pose = nominal.forward(&q);
        let dr = crate::robot::pose::rotation_log(&(rotation * pose.rotation.transpose()));
        if dp.amax() < super::touch::CONTACT_TOLERANCE && dr.amax() < ROTATION_TOLERANCE {
            return nominal.within_limits(&q).then_some((q, pose.translation));
        }
        let step = local
            .lu()
            .solve(&Vec6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z))?;
        if step.amax() > MAX_STEP {
            return None;
        }
        q += step;
    }
    None
}
