//! Robots: a six-revolute-joint serial arm loaded from URDF, its forward kinematics,
//! geometric Jacobian, inverse kinematics (damped least squares, and the closed form for
//! Universal Robots arms), the kinematic error model that makes a *true* robot out of
//! the nominal one, and the true arm's joint compliance under gravity.
//!
//! All quantities are SI: metres and radians.

pub mod chain;
pub mod compliance;
pub mod configuration;
pub mod distribution;
pub mod error_model;
pub mod fast_trig;
pub mod ik_dls;
pub mod ik_error;
pub mod ik_ur;
pub mod ik_ur_near;
pub mod ik_ur_nearest;
pub mod jacobian_lu;
pub mod model;
pub mod pose;
pub mod ur_kinematics_yaml;
pub mod urdf;
pub mod urdf_write;

pub use chain::{Chain, JOINT_COUNT, Jacobian, Joints};
pub use compliance::{Deflection, JointCompliance, Payload};
pub use configuration::{ArmConfiguration, ConfigurationReference, kuka_turn};
pub use distribution::Distribution;
pub use error_model::{KinematicErrorModel, KinematicErrors};
pub use ik_dls::{DlsOptions, solve_dls};
pub use ik_error::IkError;
pub use ik_ur::{UrGeometry, UrSolutions, solve_ur_within_limits};
pub use ik_ur_near::{
    NEAR_UR_TILT_RAD, NEAR_UR_TRANSLATION_M, UrDeviation, solve_near_ur_within_limits,
};
pub use ik_ur_nearest::{BranchFilter, nearest_ur_taken, nearest_ur_within_limits};
pub use jacobian_lu::JacobianLu;
pub use model::{LinkCollider, LinkInertial, Primitive, RobotModel};
pub use pose::Pose;
pub use ur_kinematics_yaml::ur_kinematics_yaml;
pub use urdf::{ChainEnds, load_urdf_file, load_urdf_str};
pub use urdf_write::{identified_urdf, rpy_of_rotation};

use crate::error::Result;
use crate::math::Vec3;
use std::path::Path;

/// A simulated robot: the nominal model the controller uses, and the true model the
/// physics uses (equal until kinematic errors are applied).
///
/// Where the true arm is for joints `q` is asked through [`Robot::true_flange`],
/// [`Robot::true_frames`] or, near one pose, [`Robot::deflection_at`] with
/// [`Robot::true_flange_with`]: they add the joint compliance's deflection, so nothing
/// that evaluates `truth` from joints can forget it.
#[derive(Debug, Clone)]
pub struct Robot {
    /// The robot as loaded (names, collision geometry, nominal chain).
    pub model: RobotModel,
    /// The nominal chain: what the controller commands and reports with.
    pub nominal: Chain,
    /// The true chain: where the arm really is for given joint angles, before the joint
    /// compliance's deflection (evaluate it through [`Robot::true_flange`] and friends).
    pub truth: Chain,
    /// The closed-form solver of the nominal chain, when it is exactly a UR-type arm.
    pub ur: Option<UrGeometry>,
    /// The closed form of the nearest UR geometry, when the nominal chain is not exactly
    /// UR-shaped but within [`NEAR_UR_TRANSLATION_M`] and [`NEAR_UR_TILT_RAD`] of it (an
    /// identified UR): its solutions start damped least squares on the actual chain
    /// ([`solve_near_ur_within_limits`]). `None` when `ur` is set.
    pub ur_nearest: Option<UrGeometry>,
    /// The kinematic errors that make `truth` differ from `nominal` (all zero for
    /// [`Robot::new`]).
    pub errors: KinematicErrors,
    /// What the nominal chain's configuration signs are measured against.
    pub configuration_reference: ConfigurationReference,
    /// The true arm's joint compliance under gravity (`None`: a rigid arm, the default).
    pub compliance: Option<JointCompliance>,
}

impl Robot {
    /// A robot whose true kinematics equal the nominal ones.
    pub fn new(model: RobotModel) -> Self {
        Self::with_errors(model, KinematicErrors::default())
    }

    /// A robot whose true kinematics are the nominal ones with `errors`.
    pub fn with_errors(model: RobotModel, errors: KinematicErrors) -> Self {
        let nominal = model.chain;
        let ur = UrGeometry::from_chain(&nominal);
        let ur_nearest = match ur {
            Some(_) => None,
            None => UrGeometry::near(&nominal),
        };
        Robot {
            truth: errors.apply(&nominal),
            ur,
            ur_nearest,
            configuration_reference: ConfigurationReference::of(&nominal),
            nominal,
            model,
            errors,
            compliance: None,
        }
    }

    /// The deflection of the true arm at joints `q` (the joints the drives hold), to
    /// apply near `q` ([`Deflection::apply`]); none for a rigid arm, without any work.
    #[inline]
    pub fn deflection_at(&self, q: &Joints) -> Deflection {
        Deflection {
            offsets: self
                .compliance
                .as_ref()
                .map(|c| c.deflection(&self.truth, q)),
        }
    }

    /// The true flange pose at joints `q`, with the deflection `deflection` computed
    /// near them ([`Robot::deflection_at`]).
    #[inline]
    pub fn true_flange_with(&self, deflection: &Deflection, q: &Joints) -> Pose {
        self.truth.forward(&deflection.apply(q))
    }

    /// The true base-frame position of `point` (flange frame) at joints `q` deflected by
    /// `deflection` ([`Chain::forward_point`] of the true chain).
    #[inline]
    pub fn true_point_with(&self, deflection: &Deflection, q: &Joints, point: &Vec3) -> Vec3 {
        self.truth.forward_point(&deflection.apply(q), point)
    }

    /// The true flange pose at joints `q`, deflected by the compliance at `q`.
    #[inline]
    pub fn true_flange(&self, q: &Joints) -> Pose {
        self.true_flange_with(&self.deflection_at(q), q)
    }

    /// The true moving link frames ([`Chain::joint_frames`]) at joints `q`, deflected by
    /// the compliance at `q`.
    #[inline]
    pub fn true_frames(&self, q: &Joints) -> [Pose; JOINT_COUNT] {
        self.truth.joint_frames(&self.deflection_at(q).apply(q))
    }

    /// Gives the robot the kinematic errors `errors` (its true chain becomes the nominal
    /// one with them), keeping everything derived from the nominal chain.
    pub fn set_errors(&mut self, errors: KinematicErrors) {
        self.truth = errors.apply(&self.nominal);
        self.errors = errors;
    }

    /// A simulated robot: its kinematic errors drawn once from `error_model` with `rng`.
    pub fn draw<R: rand::Rng + ?Sized>(
        model: RobotModel,
        error_model: &KinematicErrorModel,
        rng: &mut R,
    ) -> Self {
        let errors = error_model.draw(rng);
        Self::with_errors(model, errors)
    }

    /// Loads a robot from a URDF file (base = the tree's root, flange = its only leaf).
    ///
    /// # Errors
    /// See [`load_urdf_file`].
    pub fn load(path: &Path) -> Result<Self> {
        Ok(Self::new(load_urdf_file(path, &ChainEnds::default())?))
    }

    /// Inverse kinematics of the nominal chain: the solution nearest `seed` inside the
    /// joint limits (closed form for UR arms; for a nearly UR-shaped chain the closed
    /// form of the nearest UR geometry refined by damped least squares; damped least
    /// squares from `seed` otherwise).
    ///
    /// # Errors
    /// [`IkError`] saying why the pose cannot be reached.
    pub fn inverse_nominal(&self, target: &Pose, seed: &Joints) -> Result<Joints, IkError> {
        match (&self.ur, &self.ur_nearest) {
            (None, Some(g)) => {
                solve_near_ur_within_limits(g, &self.nominal, target, seed).map(|s| s.joints[0])
            }
            _ => inverse_nearest(&self.nominal, self.ur.as_ref(), target, seed),
        }
    }

    /// The UR geometry whose closed form decides the branches: the exact one, else the
    /// nearest one of a nearly UR-shaped chain.
    fn branch_geometry(&self) -> Option<&UrGeometry> {
        self.ur.as_ref().or(self.ur_nearest.as_ref())
    }

    /// The configuration (inverse-kinematics branch) of joint angles `q` on the nominal
    /// chain (for a nearly UR-shaped chain, the shoulder side by the nearest UR
    /// geometry's wrist point, as its closed form chooses branches).
    pub fn configuration(&self, q: &Joints) -> ArmConfiguration {
        self.configuration_reference
            .configuration(&self.nominal, self.branch_geometry(), q)
    }

    /// The configuration of `q` for people: the three signs, and for arms other than UR
    /// the KUKA `Status`/`Turn` they give (`shoulder front, elbow +, wrist + (KUKA Status
    /// 'B010', Turn 'B000010')`).
    pub fn describe_configuration(&self, q: &Joints) -> String {
        let c = self.configuration(q);
        match self.branch_geometry() {
            Some(_) => c.describe(),
            None => format!(
                "{} (KUKA Status 'B{:03b}', Turn 'B{:06b}')",
                c.describe(),
                c.kuka_status(),
                kuka_turn(q)
            ),
        }
    }

    /// Inverse kinematics of the nominal chain that keeps the configuration of `seed`, as
    /// a controller moving from `seed` to `target` does: for UR arms the nearest
    /// closed-form solution on `seed`'s branch (the nearest of all when no solution on
    /// that branch is within the limits; for a nearly UR-shaped chain each refined by
    /// damped least squares), damped least squares from `seed` otherwise.
    /// Returns the joints and whether the configuration changed.
    ///
    /// # Errors
    /// [`IkError`] saying why the pose cannot be reached.
    pub fn inverse_keeping_configuration(
        &self,
        target: &Pose,
        seed: &Joints,
    ) -> Result<(Joints, bool), IkError> {
        let wanted = self.configuration(seed);
        let (q, reached) = self.inverse_on_configuration(target, seed, wanted)?;
        Ok((q, reached != wanted))
    }

    /// [`Robot::inverse_keeping_configuration`] for a caller that knows the configuration
    /// `wanted` the arm holds at `seed` (no forward kinematics to find it). Returns the
    /// joints and the configuration they are on (`wanted` unless a limit forced a
    /// change).
    ///
    /// # Errors
    /// [`IkError`] saying why the pose cannot be reached.
    pub fn inverse_on_configuration(
        &self,
        target: &Pose,
        seed: &Joints,
        wanted: ArmConfiguration,
    ) -> Result<(Joints, ArmConfiguration), IkError> {
        match (self.ur.as_ref(), self.ur_nearest.as_ref()) {
            (Some(g), _) => {
                // The nearest solution on `wanted` without solving every branch (what
                // `pick_branch` finds first); all of them when there is none.
                let on_wanted = OnConfiguration {
                    geometry: g,
                    reference: &self.configuration_reference,
                    wanted,
                };
                if let Some(q) = nearest_ur_taken(g, &self.nominal, target, seed, &on_wanted) {
                    return Ok((q, wanted));
                }
                let solutions = solve_ur_within_limits(g, &self.nominal, target, seed)?;
                Ok(self.pick_branch(g, &solutions, wanted))
            }
            (None, Some(g)) => {
                let solutions = solve_near_ur_within_limits(g, &self.nominal, target, seed)?;
                Ok(self.pick_branch(g, &solutions, wanted))
            }
            (None, None) => {
                let q = solve_dls(&self.nominal, target, seed, &DlsOptions::default())?;
                Ok((q, self.configuration(&q)))
            }
        }
    }

    /// The solution on configuration `wanted` among the closed-form `solutions` of `g`
    /// (sorted nearest the seed first), else the nearest, with its configuration.
    #[inline]
    fn pick_branch(
        &self,
        g: &UrGeometry,
        solutions: &UrSolutions,
        wanted: ArmConfiguration,
    ) -> (Joints, ArmConfiguration) {
        // Every branch shares the target's wrist point: the shoulder side of a solution
        // needs no forward kinematics.
        let p5 = solutions.wrist_point;
        let reference = &self.configuration_reference;
        let of = |q: &Joints| reference.with_shoulder(q, g.shoulder_front(q, &p5));
        let on_branch = solutions.as_slice().iter().find(|q| of(q) == wanted);
        match on_branch {
            Some(q) => (*q, wanted),
            None => (solutions.joints[0], of(&solutions.joints[0])),
        }
    }
}

/// The closed-form solutions on one arm configuration ([`Robot::inverse_on_configuration`]).
struct OnConfiguration<'a> {
    geometry: &'a UrGeometry,
    reference: &'a ConfigurationReference,
    wanted: ArmConfiguration,
}

impl BranchFilter for OnConfiguration<'_> {
    fn shoulder(&self, q1: f64, p5: &Vec3) -> bool {
        let mut q = Joints::zeros();
        q[0] = q1;
        self.geometry.shoulder_front(&q, p5) == self.wanted.shoulder_front
    }
    fn wrist(&self, q5: f64) -> bool {
        let mut q = Joints::zeros();
        q[4] = q5;
        self.reference.with_shoulder(&q, true).wrist_positive == self.wanted.wrist_positive
    }
    fn solution(&self, q: &Joints, p5: &Vec3) -> bool {
        self.reference
            .with_shoulder(q, self.geometry.shoulder_front(q, p5))
            == self.wanted
    }
}

/// Inverse kinematics of `chain`: with `ur` the nearest of the eight closed-form branches
/// ([`nearest_ur_within_limits`]), else damped least squares warm-started at `seed`.
///
/// # Errors
/// [`IkError`] saying why the pose cannot be reached.
pub fn inverse_nearest(
    chain: &Chain,
    ur: Option<&UrGeometry>,
    target: &Pose,
    seed: &Joints,
) -> Result<Joints, IkError> {
    match ur {
        Some(g) => nearest_ur_within_limits(g, chain, target, seed),
        None => solve_dls(chain, target, seed, &DlsOptions::default()),
    }
}
