//! One simulated touch (design.md, "Simulated probing").
//!
//! The controller moves the flange along a straight line in its nominal Cartesian space
//! at constant orientation, from a stand-off toward the planned contact. The true stylus
//! ball follows the true kinematics of the commanded joint angles (shifted by the joints'
//! gear backlash against their motion, [`super::lost_motion`], and deflected by the
//! joints' compliance under gravity, [`crate::robot::compliance`]), offset by the move's
//! repeatability noise. The world's shape casts find the first contact along the move; if
//! it is not the intended ball on the sphere the touch is a collision fault. The contact
//! instant is then refined through the exact kinematics (a fixed point on the path
//! parameter that stops below [`CONTACT_TOLERANCE`]), the probe triggers after its pretravel, the
//! controller sees the trigger at its next servo tick after the input latency and records
//! either that pose (`latched`) or the pose after stopping (`after_stop`); the recorded
//! pose is the nominal forward kinematics of the recorded (optionally noisy) joints.

use super::controller::ControllerModel;
use super::local_ik::LocalIk;
use super::lost_motion::{LostMotion, MoveLostMotion};
use super::pretravel::{PretravelModel, StylusFrame};
use super::procedure::TouchTarget;
use super::robot_noise::RobotNoise;
use super::touch_replay::{TouchKey, TouchReplay};
use crate::math::{Mat3, Vec3};
use crate::robot::{Deflection, IkError, JacobianLu, Joints, Pose};
use crate::tool::Stylus;
use crate::world::World;
use rand::Rng;

/// The error models of one probing run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ProbingModels {
    /// The probe's pretravel (and lobing) for every stylus without its own (default: none).
    pub pretravel: PretravelModel,
    /// Styli (indices into the world's tool) with their own pretravel.
    pub stylus_pretravel: Vec<(usize, PretravelModel)>,
    /// Servo cycle, latency, approach speed and what the controller records at the
    /// trigger (default: [`ControllerModel::default`]).
    pub controller: ControllerModel,
    /// The robot's pose repeatability and encoder noise (default: none).
    pub noise: RobotNoise,
    /// The joints' gear backlash: the true joints lag the commanded ones against each
    /// joint's motion (default: none).
    pub lost_motion: LostMotion,
    /// Solve the recorded joint angles even without encoder noise (for exported logs);
    /// without it and without encoder noise the recorded pose is the commanded one,
    /// which is what the nominal kinematics of those joints give (default: false).
    pub record_joints: bool,
    /// Whether each touch's contact is refined again, by later calibrations of the same
    /// trial (a study with more than one repeat): each contact estimate then carries a
    /// second-order model of the kinematic error along the move, which costs about two
    /// refinements once and makes every refinement after it free of kinematics. The
    /// touches are the same either way to far below the contact tolerance (1e-15 m
    /// against 2e-12 m), not to the bit (default: false).
    pub repeated_contacts: bool,
}

impl ProbingModels {
    /// The pretravel of stylus `stylus` (its own, or the probe's).
    pub fn pretravel_of(&self, stylus: usize) -> &PretravelModel {
        self.stylus_pretravel
            .iter()
            .find(|(k, _)| *k == stylus)
            .map_or(&self.pretravel, |(_, m)| m)
    }
}

/// What the controller recorded for one touch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulatedTouch {
    /// The recorded flange pose (nominal kinematics of the recorded joints).
    pub recorded: Pose,
    /// The recorded joint angles, when solved (see [`ProbingModels::record_joints`]).
    pub joints: Option<Joints>,
    /// The direction of motion, base frame.
    pub direction: Vec3,
    /// The commanded flange position after the arm stopped.
    pub stop_position: Vec3,
    /// The path distance from the start to the true contact, metres.
    pub contact_distance: f64,
}

/// Why a touch gave no usable pose.
#[derive(Debug, Clone, PartialEq)]
pub enum TouchFault {
    /// Something other than the intended ball on the sphere touched first.
    Collision(String),
    /// Nothing touched within the move.
    Miss(String),
    /// A pose of the move cannot be reached.
    Unreachable(String),
}

impl std::fmt::Display for TouchFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TouchFault::Collision(m) => write!(f, "collision fault: {m}"),
            TouchFault::Miss(m) => write!(f, "missed: {m}"),
            TouchFault::Unreachable(m) => write!(f, "unreachable: {m}"),
        }
    }
}

/// The contact refinement stops when a step is below this, metres (2e-9 mm): above the
/// inverse kinematics' own tolerance (1e-12 m for the iterative solver), far below any
/// physical effect.
pub const CONTACT_TOLERANCE: f64 = 2e-12;

/// A refinement step below this (metres) is the last one: the next would be below
/// [`CONTACT_TOLERANCE`] (the iteration contracts by a factor below 0.01).
const FINAL_STEP: f64 = 1e-10;

/// Jogging steps of the operator's fallback alignment above this (metres) move the joints
/// by their first-order prediction; below it the joints are solved exactly.
pub const PREDICTION_STEP: f64 = 1e-8;

/// The contact refinement evaluates the kinematic error at first-order joints within
/// this distance along the move from its last exact joints, metres (20 µm: their
/// second-order error there, ~1e-9 rad for joints curving by a few rad/m², moves the
/// kinematic error at the ball by ~1e-13 m; at 50 µm the true ball ended up to 3e-12 m
/// off the sphere, at 20 µm 4e-13 m, test
/// `the_refined_true_ball_is_on_the_sphere_for_any_offset`).
const ANCHOR_STEP: f64 = 2e-5;

/// How far past the planned contact the move goes before it counts as a miss, metres.
pub const SEARCH_BEYOND: f64 = 3e-3;

/// The signed distance along unit `d` from `b` to where a ball centre enters the sphere
/// of radius `rho` about `c` (negative when `b` is already inside); `None` when the line
/// misses it.
#[inline]
pub fn entry_distance(b: &Vec3, d: &Vec3, c: &Vec3, rho: f64) -> Option<f64> {
    let w = b - c;
    let wd = w.dot(d);
    let disc = wd * wd - (w.norm_squared() - rho * rho);
    (disc >= 0.0).then(|| -wd - disc.sqrt())
}

/// Simulates one touch of stylus `stylus` (index into the world's tool) on the sphere.
/// `seed` holds the joints to start the inverse kinematics from and is updated to this
/// touch's start pose.
///
/// # Errors
/// A [`TouchFault`] when the touch gives no usable pose.
pub fn simulate_touch<R: Rng + ?Sized>(
    world: &World,
    models: &ProbingModels,
    stylus: usize,
    target: &TouchTarget,
    standoff: f64,
    seed: &mut Joints,
    rng: &mut R,
) -> Result<SimulatedTouch, TouchFault> {
    let path = TouchPath::plan(world, stylus, target, standoff);
    // The start pose: the general solver (closed form for UR arms), nearest the seed.
    let q_start = world
        .robot
        .inverse_nominal(&Pose::new(path.rotation, path.start), seed)
        .map_err(unreachable)?;
    *seed = q_start;
    touch_along(world, models, &path, stylus, &q_start, rng)
}

/// [`simulate_touch`] from known start joints `q_start`: the joints at the start pose
/// of the move ([`start_pose`]), e.g. where a group begins on the arm's configuration
/// (see [`super::configuration`]).
///
/// # Errors
/// A [`TouchFault`] when the touch gives no usable pose.
pub fn simulate_touch_from<R: Rng + ?Sized>(
    world: &World,
    models: &ProbingModels,
    stylus: usize,
    target: &TouchTarget,
    standoff: f64,
    q_start: &Joints,
    rng: &mut R,
) -> Result<SimulatedTouch, TouchFault> {
    let path = TouchPath::plan(world, stylus, target, standoff);
    touch_along(world, models, &path, stylus, q_start, rng)
}

/// [`simulate_touch`] (`solve_start`: the start solved nearest `seed`, which is updated
/// to it) or [`simulate_touch_from`] (`seed` holds the start joints), with the parts no
/// random draw enters taken from `replay` where an earlier calibration made the same
/// move: the nominal part ([`NominalMove`]) from any earlier trial of the study, the
/// contact estimate ([`ContactEstimate`]) from an earlier repeat of this trial. The same
/// result, bit for bit.
///
/// # Errors
/// A [`TouchFault`] when the touch gives no usable pose.
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate_touch_replayed<R: Rng + ?Sized>(
    world: &World,
    models: &ProbingModels,
    stylus: usize,
    target: &TouchTarget,
    standoff: f64,
    seed: &mut Joints,
    solve_start: bool,
    replay: &mut TouchReplay,
    rng: &mut R,
) -> Result<SimulatedTouch, TouchFault> {
    let path = TouchPath::plan(world, stylus, target, standoff);
    let key = TouchKey {
        stylus,
        rotation: path.rotation,
        direction: path.direction,
        start: path.start,
        standoff,
        seed: *seed,
        solve_start,
    };
    let (nominal, contact) = replay.touch(
        key,
        || {
            let q_start = if solve_start {
                world
                    .robot
                    .inverse_nominal(&Pose::new(path.rotation, path.start), seed)
                    .map_err(unreachable)?
            } else {
                *seed
            };
            Ok(prepare_nominal(world, models, &path, &q_start))
        },
        |nominal, start| {
            estimate_true_contact(world, models, &path, stylus, &nominal.q_start, start)
        },
    );
    let nominal = nominal.as_ref().map_err(Clone::clone)?;
    if solve_start {
        *seed = nominal.q_start;
    }
    finish_move(world, models, &path, stylus, nominal, contact, rng)
}

/// The touch of `path` from the start joints `q_start`.
#[inline]
fn touch_along<R: Rng + ?Sized>(
    world: &World,
    models: &ProbingModels,
    path: &TouchPath,
    stylus: usize,
    q_start: &Joints,
    rng: &mut R,
) -> Result<SimulatedTouch, TouchFault> {
    let nominal = prepare_nominal(world, models, path, q_start);
    let contact = nominal
        .start
        .as_ref()
        .map(|start| estimate_true_contact(world, models, path, stylus, q_start, start));
    finish_move(world, models, path, stylus, &nominal, contact.as_ref(), rng)
}

/// The part of a touch's move that depends on the nominal robot only: the start joints
/// and the Jacobian there. The same in every trial of a study ([`super::touch_replay`]).
#[derive(Debug, Clone)]
pub(crate) struct NominalMove {
    /// The start joints.
    pub(crate) q_start: Joints,
    /// The motion from a regular start; `None` at a singularity.
    pub(crate) start: Option<StartMotion>,
}

/// The motion along the move at a regular start.
#[derive(Debug, Clone)]
pub(crate) struct StartMotion {
    /// The factorised nominal Jacobian at the start.
    lu: JacobianLu,
    /// The joint motion per metre along the move there.
    dq: Joints,
    /// The move's gear backlash (deterministic given the move).
    lost: MoveLostMotion,
}

/// The cast's first contact along the true move and the exact nominal joints at its
/// estimate: the part of a touch that depends on the true robot but on no random draw,
/// the same in every repeat of a trial ([`super::touch_replay`]).
#[derive(Debug, Clone)]
pub(crate) struct ContactEstimate {
    /// The cast's path distance to the first contact, metres.
    distance: f64,
    /// The factorised Jacobian at the first-order joints there.
    lu: JacobianLu,
    /// The joint motion per metre along the move there.
    motion: Joints,
    /// The exact nominal joints there, or why they cannot be reached.
    joints: Result<Joints, TouchFault>,
    /// The joint compliance's deflection at those joints.
    deflection: Deflection,
    /// The true ball centre at those joints (the deflection and the move's lost motion
    /// applied), without the repeatability offset: the first step of every repeat's
    /// refinement.
    ball: Vec3,
    /// The kinematic error at the ball near there, to second order in the path
    /// distance ([`error_model`]), when [`ProbingModels::repeated_contacts`] and the
    /// joints are reachable.
    error: Option<ErrorAlongMove>,
}

/// The kinematic error at the ball (true minus nominal forward kinematics at the same
/// commanded joints, with the move's lost motion and the deflection) at the first-order
/// joints `q₀ + q'·u`, `u` metres along the move from an estimate's exact joints `q₀`,
/// to second order: `e₀ + e₁·u + e₂·u²`, from central differences at `u = ±h` with
/// `h` = [`ANCHOR_STEP`]. It costs three evaluations of the error, as much as about two
/// refinements, so an estimate carries it only when its contact is refined again
/// ([`ProbingModels::repeated_contacts`]); without it every refinement evaluates the
/// error exactly. Within `|u| ≤ h` it is the exact evaluation to ~1e-15 m: the error's
/// third derivative along the move is about the kinematic errors' size times the
/// joints' rate cubed (~1e-4 m × 10 rad³/m³), so the truncation is ~1e-18 m, and the
/// differences' rounding (~1e-15 m over `h`) adds ~1e-15 m (test
/// `the_error_model_is_the_exact_error_within_the_anchor_step`).
#[derive(Debug, Clone, Copy)]
struct ErrorAlongMove {
    e0: Vec3,
    e1: Vec3,
    e2: Vec3,
}

impl ErrorAlongMove {
    /// From the error at `u = 0` and the exact evaluation `at(u)`.
    fn new(e0: Vec3, at: impl Fn(f64) -> Vec3) -> Self {
        let h = ANCHOR_STEP;
        let (plus, minus) = (at(h), at(-h));
        ErrorAlongMove {
            e0,
            e1: (plus - minus) / (2.0 * h),
            e2: (plus - e0 * 2.0 + minus) / (2.0 * h * h),
        }
    }

    /// The error `u` metres along the move (`|u| ≤` [`ANCHOR_STEP`]).
    #[inline]
    fn at(&self, u: f64) -> Vec3 {
        self.e0 + (self.e1 + self.e2 * u) * u
    }
}

/// The kinematic error at the ball at commanded joints `q` ([`ErrorAlongMove`]), with
/// the deflection there (`deflection` is updated to it when the robot is compliant).
#[inline]
fn kinematic_error(
    robot: &crate::robot::Robot,
    lost: &MoveLostMotion,
    deflection: &mut Deflection,
    q: &Joints,
    t: &Vec3,
) -> Vec3 {
    let q_true = lost.true_joints(q);
    if deflection.offsets.is_some() {
        *deflection = robot.deflection_at(&q_true);
    }
    robot.true_point_with(deflection, &q_true, t) - robot.nominal.forward_point(q, t)
}

/// The nominal part of the touch of `path` from `q_start` ([`NominalMove`]).
pub(crate) fn prepare_nominal(
    world: &World,
    models: &ProbingModels,
    path: &TouchPath,
    q_start: &Joints,
) -> NominalMove {
    // The Jacobian at the start: the joint motion along the move, on the start's branch.
    let start = LocalIk::at(&world.robot, q_start).map(|local| {
        // The joint motion per metre along the move.
        let dq = local.joint_motion(&path.direction);
        StartMotion {
            lu: *local.lu(),
            dq,
            // Gear backlash (deterministic given the move): the true joints lag the commanded.
            lost: models.lost_motion.for_move(&dq, path.standoff),
        }
    });
    NominalMove {
        q_start: *q_start,
        start,
    }
}

/// The first contact along the true move of `path` from `q_start` (the end of the move
/// to first order: it only bounds the contact search, which the refinement makes exact)
/// and the contact estimate there.
///
/// # Errors
/// [`TouchFault::Miss`] or [`TouchFault::Collision`] from the cast.
pub(crate) fn estimate_true_contact(
    world: &World,
    models: &ProbingModels,
    path: &TouchPath,
    stylus: usize,
    q_start: &Joints,
    start: &StartMotion,
) -> Result<ContactEstimate, TouchFault> {
    let q_end = q_start + start.dq * path.travel;
    let lost = &start.lost;
    let (q_start_true, q_end_true) = (lost.true_joints(q_start), lost.true_joints(&q_end));
    let distance = first_ball_contact(world, stylus, &q_start_true, &q_end_true)?;
    let local = LocalIk::with_lu(&world.robot, start.lu);
    let mut estimate = estimate_contact(world, path, &local, q_start, &start.dq, distance, lost);
    if models.repeated_contacts {
        if let Ok(q0) = &estimate.joints {
            let model = error_model(&world.robot, &estimate, q0, lost, &path.stylus.ball_center);
            estimate.error = Some(model);
        }
    }
    Ok(estimate)
}

/// Draws the touch's noise and finishes it from its nominal part and its contact
/// estimate (`None` exactly when the start is singular): the repeatability offset, the
/// contact refinement, the trigger and the recording.
fn finish_move<R: Rng + ?Sized>(
    world: &World,
    models: &ProbingModels,
    path: &TouchPath,
    stylus: usize,
    nominal: &NominalMove,
    contact: Option<&Result<ContactEstimate, TouchFault>>,
    rng: &mut R,
) -> Result<SimulatedTouch, TouchFault> {
    let (Some(start), Some(estimate)) = (&nominal.start, contact) else {
        return Err(TouchFault::Unreachable(
            "the start of the move is at a singularity".into(),
        ));
    };
    let offset = models.noise.sample_offset(rng);
    let estimate = estimate.as_ref().map_err(Clone::clone)?;
    let contact = refine_contact(world, path, estimate, &offset, &start.lost)?;
    record(world, models, stylus, path, &contact, rng)
}

/// A touch aimed at a planned flange contact of its own (adaptive probing) instead of
/// the one on the nominal sphere along `target.normal`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AimedTarget {
    /// The touch: its orientation and direction (its normal is the intended spot's).
    pub target: TouchTarget,
    /// The flange position at the planned contact, base frame, metres.
    pub flange_contact: Vec3,
    /// The stand-off before the planned contact, metres.
    pub standoff: f64,
}

impl AimedTarget {
    /// The flange pose at the start of the move.
    pub fn start_pose(&self) -> Pose {
        Pose::new(
            self.target.rotation,
            self.flange_contact - self.target.direction * self.standoff,
        )
    }
}

/// [`simulate_touch`] of an [`AimedTarget`]: the start pose solved nearest `seed`, which
/// is updated to it.
///
/// # Errors
/// A [`TouchFault`] when the touch gives no usable pose.
pub fn simulate_aimed_touch<R: Rng + ?Sized>(
    world: &World,
    models: &ProbingModels,
    stylus: usize,
    aimed: &AimedTarget,
    seed: &mut Joints,
    rng: &mut R,
) -> Result<SimulatedTouch, TouchFault> {
    let path = TouchPath::aimed(world, stylus, aimed);
    let q_start = world
        .robot
        .inverse_nominal(&Pose::new(path.rotation, path.start), seed)
        .map_err(unreachable)?;
    *seed = q_start;
    touch_along(world, models, &path, stylus, &q_start, rng)
}

/// [`simulate_aimed_touch`] from known start joints `q_start` (the joints at
/// [`AimedTarget::start_pose`]).
///
/// # Errors
/// A [`TouchFault`] when the touch gives no usable pose.
pub fn simulate_aimed_touch_from<R: Rng + ?Sized>(
    world: &World,
    models: &ProbingModels,
    stylus: usize,
    aimed: &AimedTarget,
    q_start: &Joints,
    rng: &mut R,
) -> Result<SimulatedTouch, TouchFault> {
    let path = TouchPath::aimed(world, stylus, aimed);
    touch_along(world, models, &path, stylus, q_start, rng)
}

/// The flange pose at the start of the move of `target` by stylus `stylus` (the
/// stand-off `standoff` before the planned contact), base frame.
pub fn start_pose(world: &World, stylus: usize, target: &TouchTarget, standoff: f64) -> Pose {
    let path = TouchPath::plan(world, stylus, target, standoff);
    Pose::new(path.rotation, path.start)
}

/// The planned move of one touch: a straight line of the flange at constant
/// orientation, base frame, from the stand-off toward the nominal contact.
pub(crate) struct TouchPath<'a> {
    /// The stylus that should touch.
    stylus: &'a Stylus,
    /// The flange orientation along the whole move.
    pub(crate) rotation: Mat3,
    /// The unit direction of motion.
    pub(crate) direction: Vec3,
    /// The flange position at the start of the move, metres.
    pub(crate) start: Vec3,
    /// The stand-off: the distance from the start to the planned contact, metres.
    pub(crate) standoff: f64,
    /// The length of the move (stand-off plus [`SEARCH_BEYOND`]), metres.
    pub(crate) travel: f64,
    /// The nominal sphere radius plus ball radius, metres.
    rho_nominal: f64,
}

impl<'a> TouchPath<'a> {
    /// The planned move of `target` by stylus `stylus` with stand-off `standoff`.
    #[inline]
    pub(crate) fn plan(
        world: &'a World,
        stylus: usize,
        target: &TouchTarget,
        standoff: f64,
    ) -> Self {
        let tool = &world.tool.styli[stylus];
        let t = tool.ball_center;
        let rho_nominal = world.scene.sphere_radius + tool.ball_radius;
        let c = world.scene.planned_center();
        let r = target.rotation;
        let d = target.direction;
        // The planned (nominal) contact and the move.
        let p_contact = c + target.normal * rho_nominal - r * t;
        let p_start = p_contact - d * standoff;
        TouchPath {
            stylus: tool,
            rotation: r,
            direction: d,
            start: p_start,
            standoff,
            travel: standoff + SEARCH_BEYOND,
            rho_nominal,
        }
    }

    /// The move of an [`AimedTarget`]: toward its own planned contact.
    #[inline]
    fn aimed(world: &'a World, stylus: usize, aimed: &AimedTarget) -> Self {
        let tool = &world.tool.styli[stylus];
        let d = aimed.target.direction;
        TouchPath {
            stylus: tool,
            rotation: aimed.target.rotation,
            direction: d,
            start: aimed.flange_contact - d * aimed.standoff,
            standoff: aimed.standoff,
            travel: aimed.standoff + SEARCH_BEYOND,
            rho_nominal: world.scene.sphere_radius + tool.ball_radius,
        }
    }
}

/// The refined contact of one touch: the path distance from the start, the nominal
/// joints there, and the local inverse kinematics around it.
struct RefinedContact<'a> {
    /// The path distance from the start of the move to the true contact, metres.
    distance: f64,
    /// The nominal joints at that distance, to first order from exact ones within
    /// [`ANCHOR_STEP`] (a start for an exact solve nearby).
    joints: Joints,
    /// The factorised Jacobian near the contact.
    ik: LocalIk<'a>,
    /// The joint motion per metre along the move near the contact.
    motion: Joints,
}

#[inline]
fn unreachable(e: IkError) -> TouchFault {
    TouchFault::Unreachable(e.to_string())
}

/// The path distance (metres) of the first contact of anything along the true move from
/// `q_start` to `q_end`.
///
/// # Errors
/// [`TouchFault::Miss`] when nothing touches, [`TouchFault::Collision`] when something
/// other than stylus `stylus`'s ball on the sphere touches first or already at the start.
#[inline]
fn first_ball_contact(
    world: &World,
    stylus: usize,
    q_start: &Joints,
    q_end: &Joints,
) -> Result<f64, TouchFault> {
    let Some(first) = world.first_contact(q_start, q_end) else {
        return Err(TouchFault::Miss(format!(
            "nothing touched within {:.3} mm past the planned contact",
            SEARCH_BEYOND * 1e3
        )));
    };
    if !first.is_ball_on_sphere(stylus) || first.penetrating_at_start {
        return Err(TouchFault::Collision(format!(
            "{} touches {} first{}",
            world.describe_part(first.moving),
            first.scene.describe(),
            if first.penetrating_at_start {
                " (already at the start of the move)"
            } else {
                ""
            }
        )));
    }
    Ok(first.distance_m)
}

/// The contact estimate of the cast at path distance `cast_distance`: the Jacobian at
/// the first-order joints there (`q_start + dq·s`), the exact nominal joints there and
/// the joint compliance's deflection at them.
fn estimate_contact(
    world: &World,
    path: &TouchPath,
    local: &LocalIk,
    q_start: &Joints,
    dq: &Joints,
    cast_distance: f64,
    lost: &MoveLostMotion,
) -> ContactEstimate {
    let robot = &world.robot;
    let (r, d, p_start) = (path.rotation, path.direction, path.start);
    // The Jacobian at the cast's contact estimate (to first order) and the exact nominal
    // joints there. The refinement then moves by micrometres, where the first-order
    // joint motion `dq_contact` predicts the joints to ~1e-11 rad; it solves exactly only
    // once its steps are small, and converges on exact solutions only.
    let s = cast_distance;
    let guess = q_start + dq * s;
    let contact_ik = LocalIk::at(robot, &guess).unwrap_or_else(|| local.clone());
    let motion = contact_ik.joint_motion(&d);
    let joints = contact_ik
        .solve(&Pose::new(r, p_start + d * s), &guess)
        .map_err(unreachable);
    // The joint compliance's deflection (none without compliance): computed here and
    // at every step of the refinement. Frozen at the
    // first for the whole refinement it would be off by ~1e-9 rad at the contact (the
    // cast's estimate is micrometres away; `∂δq/∂q` is 1e-4 to 1e-3), ~1e-6 mm at the
    // ball (test `with_compliance_the_true_ball_of_a_simulated_touch_lies_on_the_sphere`).
    let (deflection, ball) = match &joints {
        Ok(q) => {
            let q_true = lost.true_joints(q);
            let deflection = robot.deflection_at(&q_true);
            let ball = robot.true_point_with(&deflection, &q_true, &path.stylus.ball_center);
            (deflection, ball)
        }
        Err(_) => (Deflection::default(), Vec3::zeros()),
    };
    ContactEstimate {
        distance: s,
        lu: *contact_ik.lu(),
        motion,
        joints,
        deflection,
        ball,
        error: None,
    }
}

/// The kinematic error's model about `estimate`'s exact joints `q0` ([`ErrorAlongMove`]),
/// with the move's lost motion `lost`, at the ball centre `t` (flange frame).
fn error_model(
    robot: &crate::robot::Robot,
    estimate: &ContactEstimate,
    q0: &Joints,
    lost: &MoveLostMotion,
    t: &Vec3,
) -> ErrorAlongMove {
    let e0 = estimate.ball - robot.nominal.forward_point(q0, t);
    ErrorAlongMove::new(e0, |u| {
        // Its own copy: each evaluation computes the deflection at its joints.
        let mut deflection = estimate.deflection;
        kinematic_error(robot, lost, &mut deflection, &(q0 + estimate.motion * u), t)
    })
}

/// Refines the contact from its noise-free estimate `estimate` through the exact
/// kinematics: the true ball (forward kinematics of the truth at the true joints, the
/// commanded ones with the move's lost motion `lost` and the joint compliance's
/// deflection there, plus the move's repeatability `offset`) enters the true sphere
/// (with its form error).
///
/// The true ball at path distance `s` is the nominal one, which the controller keeps on
/// the straight move (`p_start + d·s` plus the rotated TCP, exactly), plus the
/// kinematic error at the ball, true minus nominal forward kinematics at the same
/// commanded joints. That error varies slowly with the joints (by the size of the
/// kinematic errors, ~1e-4 m per radian), so it is evaluated at the first-order joints
/// `q(s_a) + q'·(s − s_a)` from the last exact ones (`s_a`, the estimate's at first):
/// their second-order error (~1e-9 rad over the tens of micrometres a repeatability offset
/// moves the contact) move it by ~1e-13 m. When the estimate carries a second-order
/// model of it ([`ErrorAlongMove`], exact there to ~1e-15 m; a study's repeated
/// calibrations), the refinement takes it from the model and evaluates no kinematics
/// unless the offset takes the contact beyond [`ANCHOR_STEP`], where the joints are
/// solved exactly again and the error is evaluated at every step. The fixed point on `s`
/// contracts by the slope of the true-vs-nominal mismatch along the move (far below
/// 0.01), so a step below [`FINAL_STEP`] leaves an error below [`CONTACT_TOLERANCE`].
///
/// # Errors
/// [`TouchFault::Miss`] when the true ball passes the sphere or the refinement does not
/// converge, [`TouchFault::Unreachable`] when a pose of the refinement cannot be reached.
#[inline]
fn refine_contact<'a>(
    world: &'a World,
    path: &TouchPath,
    estimate: &ContactEstimate,
    offset: &Vec3,
    lost: &MoveLostMotion,
) -> Result<RefinedContact<'a>, TouchFault> {
    let robot = &world.robot;
    let (t, c) = (path.stylus.ball_center, world.scene.sphere_center);
    let (r, d, p_start) = (path.rotation, path.direction, path.start);
    let rho_nominal = path.rho_nominal;
    let rho_at = |b: &Vec3| match world.scene.sphere_form_error {
        Some(form) => rho_nominal + form.deviation(&(b - c).normalize()),
        None => rho_nominal,
    };
    let contact_ik = LocalIk::with_lu(robot, estimate.lu);
    let dq_contact = estimate.motion;
    // The nominal ball on the straight move at path distance `s` (exact joints there put
    // the flange at `p_start + d·s`).
    let rt = r * t;
    let on_line = |s: f64| p_start + d * s + rt;
    // The last exact joints and their path distance.
    let (mut s_exact, mut q_exact) = (estimate.distance, estimate.joints.clone()?);
    let mut s = estimate.distance;
    // The first true ball: the estimate's, at its exact joints.
    let mut b = estimate.ball + offset;
    let mut deflection = estimate.deflection;
    // The error's model about the estimate's joints (when it has one), until the joints
    // are solved again.
    let mut model = estimate.error;
    for _ in 0..30 {
        let Some(step) = entry_distance(&b, &d, &c, rho_at(&b)) else {
            return Err(TouchFault::Miss("the true ball passes the sphere".into()));
        };
        s += step;
        let mut q = q_exact + dq_contact * (s - s_exact);
        if step.abs() < FINAL_STEP {
            return Ok(RefinedContact {
                distance: s,
                joints: q,
                ik: contact_ik,
                motion: dq_contact,
            });
        }
        if (s - s_exact).abs() > ANCHOR_STEP {
            q = contact_ik
                .solve(&Pose::new(r, p_start + d * s), &q)
                .map_err(unreachable)?;
            (s_exact, q_exact) = (s, q);
            model = None;
        }
        let error = match &model {
            Some(m) => m.at(s - s_exact),
            None => kinematic_error(robot, lost, &mut deflection, &q, &t),
        };
        b = on_line(s) + error + offset;
    }
    Err(TouchFault::Miss(
        "the contact refinement did not converge".into(),
    ))
}

/// Trigger, controller and recording after the true contact: samples the pretravel,
/// the servo phase and (when the recorded joints are solved) the encoder noise, in that
/// order.
///
/// # Errors
/// [`TouchFault::Unreachable`] when the recorded pose cannot be reached.
fn record<R: Rng + ?Sized>(
    world: &World,
    models: &ProbingModels,
    stylus: usize,
    path: &TouchPath,
    contact: &RefinedContact,
    rng: &mut R,
) -> Result<SimulatedTouch, TouchFault> {
    let (r, d, p_start) = (path.rotation, path.direction, path.start);
    let s = contact.distance;
    let frame = StylusFrame::from_stem(&path.stylus.stem_from, &path.stylus.ball_center);
    let pretravel = models
        .pretravel_of(stylus)
        .sample(&frame, &(r.transpose() * d), rng);
    let phase = models.controller.sample_phase(rng);
    let s_trigger = s + pretravel;
    let s_recorded = s_trigger + models.controller.recorded_distance(phase);
    let s_stop =
        s_trigger + models.controller.tick_distance(phase) + models.controller.stopping_distance();
    let p_recorded = p_start + d * s_recorded;
    let (recorded, joints) = if models.record_joints || models.noise.joint_sigma > 0.0 {
        let guess = contact.joints + contact.motion * (s_recorded - s);
        let q_recorded = contact
            .ik
            .solve(&Pose::new(r, p_recorded), &guess)
            .map_err(unreachable)?
            + models.noise.sample_joint_noise(rng);
        (world.robot.nominal.forward(&q_recorded), Some(q_recorded))
    } else {
        (Pose::new(r, p_recorded), None)
    };
    Ok(SimulatedTouch {
        recorded,
        joints,
        direction: d,
        stop_position: p_start + d * s_stop,
        contact_distance: s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::probing::streams::TrialStreams;
    use crate::scenario::Scenario;

    /// The estimate's second-order model of the kinematic error ([`ErrorAlongMove`])
    /// equals the exact evaluation at the first-order joints anywhere within
    /// [`ANCHOR_STEP`], to 1e-14 m: UR10e with the Table 2 kinematic errors (errors up
    /// to 0.55 mm), with the joint compliance under gravity (`identification_compliance`)
    /// and with the joints' lost motion alone (`lost_motion`, 60 arcsec of backlash on
    /// every joint); three robot draws each, every touch of the procedure.
    #[test]
    fn the_error_model_is_the_exact_error_within_the_anchor_step() {
        for (file, backlash_arcsec, compliant) in [
            ("scenarios/paper_table2.toml", 0.0, false),
            (
                "scenarios/studies/identification_compliance.toml",
                0.0,
                true,
            ),
            ("scenarios/studies/lost_motion.toml", 60.0, false),
        ] {
            let (worst, largest, deflected) = error_model_misfit(file, backlash_arcsec);
            assert_eq!(deflected, compliant, "{file}: the arm's compliance");
            // The errors are real and the model holds them.
            assert!(largest > 1e-6, "{file}: the error is only {largest:e} m");
            assert!(worst < 1e-14, "{file}: the model is {worst:e} m off");
        }
    }

    /// The worst difference between the error's model and its exact evaluation, and the
    /// largest error, over three trials of scenario `file` with `backlash_arcsec` of
    /// backlash added on every joint (metres), and whether the arm deflected.
    fn error_model_misfit(file: &str, backlash_arcsec: f64) -> (f64, f64, bool) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
        let s = Scenario::load(&path).expect("the scenario");
        let mut models = ProbingModels::from(&s);
        models
            .lost_motion
            .backlash
            .add_scalar_mut((backlash_arcsec / 3600.0).to_radians());
        let mut worst: f64 = 0.0;
        let mut largest: f64 = 0.0;
        let mut deflected = false;
        for trial in 0..3 {
            let world = s
                .trial_world(&mut TrialStreams::new(11, trial).robot())
                .expect("a world");
            let robot = &world.robot;
            let stylus = &world.tool.styli[s.styli[0]];
            let axis = (stylus.ball_center - stylus.stem_from).normalize();
            for group in 0..s.procedure.orientations.len() {
                for target in s.procedure.group_targets(group, &axis) {
                    let path = TouchPath::plan(&world, s.styli[0], &target, s.procedure.standoff);
                    let q_start = robot
                        .inverse_nominal(
                            &Pose::new(path.rotation, path.start),
                            &s.procedure.ik_seed,
                        )
                        .expect("the start");
                    let nominal = prepare_nominal(&world, &models, &path, &q_start);
                    let start = nominal.start.as_ref().expect("a regular start");
                    let estimate =
                        estimate_true_contact(&world, &models, &path, s.styli[0], &q_start, start)
                            .expect("a contact");
                    let q0 = estimate.joints.clone().expect("reachable");
                    deflected |= estimate.deflection.offsets.is_some();
                    let model =
                        error_model(robot, &estimate, &q0, &start.lost, &stylus.ball_center);
                    for i in -10..=10 {
                        let u = ANCHOR_STEP * f64::from(i) / 10.0;
                        let mut deflection = estimate.deflection;
                        let exact = kinematic_error(
                            robot,
                            &start.lost,
                            &mut deflection,
                            &(q0 + estimate.motion * u),
                            &stylus.ball_center,
                        );
                        worst = worst.max((model.at(u) - exact).norm());
                        largest = largest.max(exact.norm());
                    }
                }
            }
        }
        (worst, largest, deflected)
    }

    /// The refinement puts the true ball (the exact joints at the refined distance, their
    /// lost motion and deflection, plus the repeatability offset) on the true sphere to
    /// [`CONTACT_TOLERANCE`] (4e-13 m at worst here, both for an estimate without the
    /// error's model, which evaluates the error exactly, and for one with it, which
    /// takes it from the model within [`ANCHOR_STEP`]; the refinement that solved
    /// the joints exactly at its last steps, 1e-13 m), for offsets from none to 0.2 mm
    /// (beyond [`ANCHOR_STEP`], where it solves again and evaluates the error exactly).
    /// UR10e with the Table 2 kinematic errors, every touch of the procedure.
    #[test]
    fn the_refined_true_ball_is_on_the_sphere_for_any_offset() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper_table2.toml");
        let s = Scenario::load(&path).expect("the scenario");
        let world = s
            .trial_world(&mut TrialStreams::new(7, 0).robot())
            .expect("a world");
        let models = ProbingModels::from(&s);
        let robot = &world.robot;
        let stylus = &world.tool.styli[s.styli[0]];
        let axis = (stylus.ball_center - stylus.stem_from).normalize();
        let rho = world.scene.sphere_radius + stylus.ball_radius;
        let offsets = [
            Vec3::zeros(),
            Vec3::new(3e-6, -2e-6, 1e-6),
            Vec3::new(-2e-5, 3e-5, -1e-5),
            Vec3::new(4e-5, 1e-5, 3e-5),
            Vec3::new(-1e-4, -1.5e-4, 5e-5),
        ];
        let mut worst: f64 = 0.0;
        let mut checked = 0;
        for group in 0..s.procedure.orientations.len() {
            for target in s.procedure.group_targets(group, &axis) {
                let path = TouchPath::plan(&world, s.styli[0], &target, s.procedure.standoff);
                let q_start = robot
                    .inverse_nominal(&Pose::new(path.rotation, path.start), &s.procedure.ik_seed)
                    .expect("the start");
                let nominal = prepare_nominal(&world, &models, &path, &q_start);
                let start = nominal.start.as_ref().expect("a regular start");
                let estimate_with = |repeated_contacts| {
                    let models = ProbingModels {
                        repeated_contacts,
                        ..models.clone()
                    };
                    estimate_true_contact(&world, &models, &path, s.styli[0], &q_start, start)
                        .expect("a contact")
                };
                let (exact, modelled) = (estimate_with(false), estimate_with(true));
                assert!(exact.error.is_none() && modelled.error.is_some());
                for (estimate, offset) in [&exact, &modelled]
                    .into_iter()
                    .flat_map(|e| offsets.iter().map(move |o| (e, o)))
                {
                    let contact = refine_contact(&world, &path, estimate, offset, &start.lost)
                        .expect("refined");
                    let flange = Pose::new(
                        path.rotation,
                        path.start + path.direction * contact.distance,
                    );
                    let q = robot
                        .inverse_nominal(&flange, &contact.joints)
                        .expect("reachable");
                    let q_true = start.lost.true_joints(&q);
                    let ball = robot.true_point_with(
                        &robot.deflection_at(&q_true),
                        &q_true,
                        &stylus.ball_center,
                    ) + offset;
                    let gap = (ball - world.scene.sphere_center).norm() - rho;
                    worst = worst.max(gap.abs());
                    checked += 1;
                }
            }
        }
        assert!(checked >= 160, "{checked} contacts");
        assert!(
            worst < CONTACT_TOLERANCE,
            "the true ball is {worst:e} m off the sphere"
        );
    }
}
