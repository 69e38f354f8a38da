//! The manual operator of the traditional four-point method.
//!
//! In each orientation the operator jogs the flange in the controller's Cartesian frame
//! until the *true* tip looks aligned with the pin tip. What is left is modelled per
//! alignment: an error across the line of sight (σ per axis) and along it (depth, σ), the
//! pin pushed or wobbling sideways while the tip is near it (σ per horizontal axis), and
//! the jog increment (the flange ends on the jog grid: a uniform error of ±½ increment per
//! axis); plus the robot's own noise. The recorded pose is the nominal forward kinematics
//! of the (noisy) recorded joints: a `point` row of the touch log.

use super::configuration::{HeldPose, move_keeping_configuration};
use super::robot_noise::RobotNoise;
use super::touch::TouchFault;
use crate::math::{Mat3, Vec3, Vec6};
use crate::robot::{Joints, Pose};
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
        let robot = &world.robot;
        let t = world.tool.styli[stylus].ball_center;
        let target = world.scene.pin_tip + self.sample_tip_error(rng);
        let offset = noise.sample_offset(rng);
        // Jog until the true tip is at the target (a fixed point: the true robot differs
        // from the nominal one by a slowly varying offset), on the configuration the arm
        // holds (the nearest solution when a limit forces a change).
        let mut p = target - rotation * t;
        let configuration_changed =
            move_keeping_configuration(world, &Pose::new(*rotation, p), held)?;
        let mut q = held.joints;
        // Jogging moves the flange by micrometres: chord steps on one factorisation.
        let Some(local) = super::local_ik::LocalIk::at(robot, &q) else {
            return Err(TouchFault::Unreachable(
                "the alignment pose is at a singularity".into(),
            ));
        };
        let jog = |p: &Vec3, q: &Joints| {
            local
                .solve(&Pose::new(*rotation, *p), q)
                .map_err(|e| TouchFault::Unreachable(e.to_string()))
        };
        match chord_align(world, &local, rotation, &t, &target, &offset, &q) {
            Some((aligned, commanded)) => (q, p) = (aligned, commanded),
            // Large jogs move the joints by their first-order prediction, small ones are
            // solved exactly; the loop ends on an exact solution.
            None => {
                let mut exact = true;
                for _ in 0..30 {
                    let tip = true_tip(world, &q, &t) + offset;
                    let step = target - tip;
                    if exact && step.amax() < super::touch::CONTACT_TOLERANCE {
                        break;
                    }
                    p += step;
                    q += local.joint_motion(&step);
                    exact = step.amax() < super::touch::PREDICTION_STEP;
                    if exact {
                        q = jog(&p, &q)?;
                    }
                }
            }
        }
        // Three draws whatever the increment (uniform in [−½, ½) per axis).
        let grid = Vec3::from_fn(|_, _| rng.random::<f64>() - 0.5);
        if self.jog_increment > 0.0 {
            // From the first-order joints of the grid's offset (under half an increment).
            let to_grid = grid * self.jog_increment;
            p += to_grid;
            q = jog(&p, &(q + local.joint_motion(&to_grid)))?;
        }
        held.joints = q;
        let joints = q + noise.sample_joint_noise(rng);
        Ok(Alignment {
            recorded: robot.nominal.forward(&joints),
            joints,
            configuration_changed,
        })
    }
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
    local: &super::local_ik::LocalIk<'_>,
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
