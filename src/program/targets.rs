//! One source of targets: the moves the simulator makes, as a robot program makes them.
//!
//! [`plan_program`] turns a scenario's procedure into the ordered list of planned moves
//! per stylus, group and touch with the simulator's own functions: the touch pattern of
//! [`Procedure::group_targets`], the move of `TouchPath::plan` (flange start pose,
//! direction, stand-off plus [`crate::probing::touch::SEARCH_BEYOND`]), and the arm's
//! configuration of [`start_sphere_group`] (the joints the simulator's inverse kinematics
//! chooses at the group start on the held configuration) and of the simulator's next
//! touches (the nominal inverse kinematics seeded by the previous touch's start).
//!
//! Optionally a first group `locate` of each stylus touches the sphere at the first
//! orientation around the nominal centre ([`LOCATE_GROUP`]): the same pattern as the
//! first group, so every target of the locating stage is a target the simulator plans.

use crate::error::{Error, Result};
use crate::math::{Mat3, Vec3};
use crate::probing::configuration::{HeldPose, start_sphere_group};
use crate::probing::procedure::{Procedure, TouchTarget};
use crate::probing::touch::TouchPath;
use crate::robot::{ArmConfiguration, Joints, Pose};
use crate::world::World;

/// The group label of the locating stage (kind `locate` in the touch log).
pub const LOCATE_GROUP: &str = "locate";

/// One planned touch: a straight search move of the flange at constant orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedMove {
    /// Touch index within the group, 0-based (0 is the pole touch).
    pub index: usize,
    /// Flange pose at the start of the move (the stand-off before the planned contact),
    /// base frame, metres.
    pub start: Pose,
    /// Unit direction of motion, base frame.
    pub direction: Vec3,
    /// How far the search move goes from the start before it counts as a miss: the
    /// stand-off plus the simulator's search beyond the planned contact, metres.
    pub search: f64,
    /// The nominal joints at the start pose (radians), on the group's configuration.
    pub joints: Joints,
}

/// One planned group: a stylus at one flange orientation.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedGroup {
    /// The stylus's name.
    pub stylus: String,
    /// Index of the stylus in the scenario's tool.
    pub stylus_index: usize,
    /// The group label of the touch log: `locate`, or `1`, `2`, … as the simulator's
    /// export labels them.
    pub label: String,
    /// Whether this is the locating stage (kind `locate`).
    pub locate: bool,
    /// Index into the procedure's orientations.
    pub orientation: usize,
    /// Flange orientation of the group, base frame.
    pub rotation: Mat3,
    /// The arm configuration the group keeps.
    pub configuration: ArmConfiguration,
    /// The touches, in order.
    pub moves: Vec<PlannedMove>,
}

/// Every planned move of a program, in the order the program runs them.
#[derive(Debug, Clone, PartialEq)]
pub struct ProgramPlan {
    /// The groups in order: per stylus, the locating stage (when asked for), then the
    /// pattern's groups.
    pub groups: Vec<PlannedGroup>,
    /// The sphere centre the plan was made for, base frame, metres.
    pub sphere_center: Vec3,
    /// Approach (search) speed, m/s.
    pub approach_speed: f64,
    /// Retract distance after each touch, metres (back along the move).
    pub retract: f64,
}

impl ProgramPlan {
    /// Every touch the program makes, locating touches included.
    pub fn touch_count(&self) -> usize {
        self.groups.iter().map(|g| g.moves.len()).sum()
    }
}

/// The procedure's moves of stylus `stylus` in group `group` (0-based orientation) on
/// `world`, starting from the arm `arm` holds and leaving it at the last touch's start
/// ([`start_sphere_group`] for the first touch, the nominal inverse kinematics seeded by
/// the previous start for the others: what the simulator does).
///
/// # Errors
/// [`Error::Pose`] naming the stylus, orientation and touch when a pose is unreachable.
fn plan_group(
    world: &World,
    procedure: &Procedure,
    stylus: usize,
    group: usize,
    arm: &mut HeldPose,
) -> Result<(ArmConfiguration, Vec<PlannedMove>)> {
    let tool = &world.tool.styli[stylus];
    let axis = (tool.ball_center - tool.stem_from).normalize();
    let where_ = |touch: &str| {
        format!(
            "stylus `{}`, {}, {touch}",
            tool.name,
            procedure.describe_orientation(group)
        )
    };
    start_sphere_group(world, procedure, stylus, group, arm).map_err(|f| Error::Pose {
        pose: where_("start of the group"),
        message: f.to_string(),
    })?;
    let configuration = arm
        .configuration
        .unwrap_or_else(|| world.robot.configuration(&arm.joints));
    let mut moves = Vec::with_capacity(procedure.touches_per_group);
    for target in procedure.group_targets(group, &axis) {
        let planned =
            plan_move(world, stylus, &target, procedure.standoff, arm).map_err(|message| {
                Error::Pose {
                    pose: where_(&format!("touch {}", target.index + 1)),
                    message,
                }
            })?;
        moves.push(planned);
    }
    Ok((configuration, moves))
}

/// One touch's move from the arm's held pose; updates the held joints as the simulator's
/// `simulate_touch` updates its seed.
fn plan_move(
    world: &World,
    stylus: usize,
    target: &TouchTarget,
    standoff: f64,
    arm: &mut HeldPose,
) -> std::result::Result<PlannedMove, String> {
    let path = TouchPath::plan(world, stylus, target, standoff);
    let start = Pose::new(path.rotation, path.start);
    if target.index > 0 {
        arm.joints = world
            .robot
            .inverse_nominal(&start, &arm.joints)
            .map_err(|e| e.to_string())?;
    }
    if !path.direction.iter().all(|v| v.is_finite()) || path.direction.norm() < 0.5 {
        return Err("degenerate plan: the move has no direction".into());
    }
    Ok(PlannedMove {
        index: target.index,
        start,
        direction: path.direction,
        search: path.travel,
        joints: arm.joints,
    })
}

/// The program's plan for `styli` (indices into the world's tool) on `world` (its scene's
/// sphere centre is where the pattern is planned), with a locating stage first for each
/// stylus when `locate` is set. `approach_speed` (m/s) is the controller's.
///
/// A scenario file as `program` and `import-krl-dat` use it: its text (what the program's
/// hash is of), the scenario, its nominal cell and the planned moves.
pub struct PlannedScenario {
    /// The file's text.
    pub text: String,
    /// The validated scenario.
    pub scenario: crate::scenario::Scenario,
    /// The cell the moves are planned in.
    pub world: World,
    /// The moves, as [`plan_program`] gives them.
    pub plan: ProgramPlan,
    /// Whether they begin each stylus with a locating stage.
    pub locate: bool,
}

/// Reads the scenario at `path`, builds its cell and plans its moves (with a locating
/// stage when `locate` says so of the scenario).
///
/// # Errors
/// The file cannot be read, the scenario's own errors, and [`plan_program`]'s.
pub fn plan_scenario_file(
    path: &std::path::Path,
    locate: impl FnOnce(&crate::scenario::Scenario) -> bool,
) -> Result<PlannedScenario> {
    let text = crate::io::read_to_string(path, "cannot read scenario")?;
    let scenario = crate::scenario::Scenario::from_toml_str(&text, path)?;
    let locate = locate(&scenario);
    let world = World::new(
        scenario.robot.clone(),
        scenario.tool.clone(),
        scenario.scene,
    )?;
    let plan = plan_program(
        &world,
        &scenario.procedure,
        &scenario.styli,
        scenario.controller.approach_speed,
        locate,
    )?;
    Ok(PlannedScenario {
        text,
        scenario,
        world,
        plan,
        locate,
    })
}

/// # Errors
/// [`Error::Pose`] when a pose cannot be reached; [`Error::Degenerate`] for a plan
/// without touches.
pub fn plan_program(
    world: &World,
    procedure: &Procedure,
    styli: &[usize],
    approach_speed: f64,
    locate: bool,
) -> Result<ProgramPlan> {
    let mut groups = Vec::new();
    for &k in styli {
        let name = world.tool.styli[k].name.clone();
        let mut arm = HeldPose::at(procedure.ik_seed);
        if locate {
            // The locating stage plans the first group's pattern from the seed pose; the
            // pattern's groups then start again from the seed, so that their joints are
            // exactly the simulator's.
            let mut locate_arm = arm;
            let (configuration, moves) = plan_group(world, procedure, k, 0, &mut locate_arm)?;
            groups.push(PlannedGroup {
                stylus: name.clone(),
                stylus_index: k,
                label: LOCATE_GROUP.into(),
                locate: true,
                orientation: 0,
                rotation: procedure.orientations[0],
                configuration,
                moves,
            });
        }
        for group in 0..procedure.orientations.len() {
            let (configuration, moves) = plan_group(world, procedure, k, group, &mut arm)?;
            groups.push(PlannedGroup {
                stylus: name.clone(),
                stylus_index: k,
                label: (group + 1).to_string(),
                locate: false,
                orientation: group,
                rotation: procedure.orientations[group],
                configuration,
                moves,
            });
        }
    }
    let plan = ProgramPlan {
        groups,
        sphere_center: world.scene.planned_center(),
        approach_speed,
        retract: procedure.retract,
    };
    if plan.touch_count() == 0 {
        return Err(Error::degenerate_data(
            "degenerate plan: the procedure has no touches",
        ));
    }
    Ok(plan)
}

/// `world` with its sphere at `center` (metres, base frame): the world a pattern
/// centred on a located sphere is planned in.
///
/// # Errors
/// When the scene with the moved sphere is not valid.
pub fn world_with_sphere_at(world: &World, center: &Vec3) -> Result<World> {
    let mut scene = world.scene;
    scene.sphere_center = *center;
    scene.planned_sphere_center = None;
    World::new(world.robot.clone(), world.tool.clone(), scene)
}
