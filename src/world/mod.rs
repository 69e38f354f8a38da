//! The simulated cell: the robot (nominal and true), the tool on its flange, and the
//! scene (calibration sphere, its stem and base, a pin, a table), held in rapier's
//! collider set with its query pipeline, and the contact queries the probing simulation
//! asks.
//!
//! The scene colliders are fixed and live in the broad-phase BVH that the query pipeline
//! searches. The robot links and the tool are kinematic bodies in the same sets, posed
//! from the *true* kinematics ([`World::pose_robot`]); they are the moving side of every
//! query and are not in the BVH. Contact along a move: the swept bounding box of the
//! whole tool (or arm) selects candidate scene colliders through the query pipeline;
//! each tool part is pruned against those by its own swept box; the pairs that remain
//! are cast exactly — closed form for a stylus ball or stem against the calibration
//! sphere, parry's shape casts otherwise.

mod analytic_cast;
mod bounds;
mod contact;
mod parts;
mod placement;
mod pose_check;
mod scene;
mod scene_file;

pub use analytic_cast::{RayEntry, point_segment_distance, ray_ball, ray_capsule};
pub use parts::MovingPart;
pub use pose_check::{PlannedTouch, TouchPlan};
pub use scene::{FormError, SceneConfig, SceneItem};
pub use scene_file::{FormErrorFile, SceneFile};

use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::math::parry_convert::{from_parry_vector, to_parry_pose, to_parry_vector};
use crate::robot::{Joints, Pose, Robot};
use crate::tool::Tool;
use bounds::Bounds;
use parry3d_f64::shape::{Ball, Cuboid, Cylinder, SharedShape};
use parts::MovingCollider;
use rapier3d_f64::prelude::{
    BroadPhaseBvh, ColliderBuilder, ColliderHandle, ColliderSet, IntegrationParameters,
    RigidBodyBuilder, RigidBodyHandle, RigidBodySet,
};
use std::path::PathBuf;

/// The first contact found along a move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// How far the flange travelled before the contact, metres.
    pub distance_m: f64,
    /// The same as a fraction of the move, in `[0, 1]`.
    pub fraction: f64,
    /// The moving collider that touched.
    pub moving: MovingPart,
    /// What it touched.
    pub scene: SceneItem,
    /// The scene surface's outward normal at the contact, base frame (unit, or zero when
    /// parry reports none).
    pub normal: Vec3,
    /// The two were already overlapping at the start of the move.
    pub penetrating_at_start: bool,
}

impl Contact {
    /// Whether this is stylus `stylus`'s ball touching the calibration sphere.
    pub fn is_ball_on_sphere(&self, stylus: usize) -> bool {
        self.moving == MovingPart::StylusBall(stylus) && self.scene == SceneItem::Sphere
    }
}

/// One fixed scene collider, cached for the narrow phase.
#[derive(Clone)]
struct SceneCollider {
    item: SceneItem,
    handle: ColliderHandle,
    pose: Pose,
    shape: SharedShape,
    bounds: Bounds,
}

/// The cell: robot, tool, scene and the rapier sets that hold their colliders.
pub struct World {
    /// The robot (nominal and true kinematics).
    pub robot: Robot,
    /// The tool on the flange; its shapes are the tool colliders, posed by the true
    /// flange.
    pub tool: Tool,
    /// The fixed scene's sizes and positions, base frame; its shapes are the scene
    /// colliders.
    pub scene: SceneConfig,
    /// Rigid bodies: one kinematic body per moving link, one for the tool.
    pub bodies: RigidBodySet,
    /// Every collider: the fixed scene, the links, the tool.
    pub colliders: ColliderSet,
    /// The broad phase whose BVH holds the scene colliders (the query pipeline's index).
    pub broad_phase: BroadPhaseBvh,
    scene_colliders: Vec<SceneCollider>,
    tool_colliders: Vec<MovingCollider>,
    link_colliders: Vec<MovingCollider>,
    link_bodies: [RigidBodyHandle; 6],
    tool_body: RigidBodyHandle,
    /// Base-frame joints that [`World::pose_robot`] last placed the kinematic bodies at.
    pub posed_joints: Joints,
}

impl World {
    /// Builds the world with the robot at zero joints.
    ///
    /// # Errors
    /// [`Error::Config`] when the scene sizes are invalid (`scene` names the source).
    pub fn new(robot: Robot, tool: Tool, scene: SceneConfig) -> Result<World> {
        scene.validate().map_err(|message| Error::Config {
            file: PathBuf::from("<scene>"),
            key: Some("scene".into()),
            message,
        })?;
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let mut broad_phase = BroadPhaseBvh::new();
        let scene_colliders = insert_scene(&scene, &mut colliders, &mut broad_phase);
        let tool_colliders = parts::tool_colliders(&tool);
        let link_colliders = parts::link_colliders(&robot.model.colliders);
        let (link_bodies, tool_body) = insert_moving(
            &link_colliders,
            &tool_colliders,
            &mut bodies,
            &mut colliders,
        );
        let mut world = World {
            robot,
            tool,
            scene,
            bodies,
            colliders,
            broad_phase,
            scene_colliders,
            tool_colliders,
            link_colliders,
            link_bodies,
            tool_body,
            posed_joints: Joints::zeros(),
        };
        world.pose_robot(&Joints::zeros());
        Ok(world)
    }

    /// Builds the world from a URDF file and a tool file (true kinematics = nominal until
    /// errors are applied to the robot).
    ///
    /// # Errors
    /// As [`Robot::load`], [`Tool::load`] and [`World::new`].
    pub fn load(
        urdf: &std::path::Path,
        tool: &std::path::Path,
        scene: SceneConfig,
    ) -> Result<World> {
        World::new(Robot::load(urdf)?, Tool::load(tool)?, scene)
    }

    /// Places the kinematic link and tool bodies (and their colliders) at joints `q`
    /// through the true kinematics (with the joint compliance's deflection).
    pub fn pose_robot(&mut self, q: &Joints) {
        let frames = self.robot.true_frames(q);
        let flange = self.robot.true_flange(q);
        for (i, handle) in self.link_bodies.iter().enumerate() {
            if let Some(body) = self.bodies.get_mut(*handle) {
                body.set_position(
                    to_parry_pose(&frames[i].rotation, &frames[i].translation),
                    false,
                );
            }
        }
        if let Some(body) = self.bodies.get_mut(self.tool_body) {
            body.set_position(to_parry_pose(&flange.rotation, &flange.translation), false);
        }
        self.bodies
            .propagate_modified_body_positions_to_colliders(&mut self.colliders);
        self.posed_joints = *q;
    }

    /// The true flange pose at joints `q` ([`Robot::true_flange`]).
    #[inline]
    pub fn true_flange(&self, q: &Joints) -> Pose {
        self.robot.true_flange(q)
    }

    /// A human-readable name of a moving part (`the stem of stylus `main``).
    pub fn describe_part(&self, part: MovingPart) -> String {
        match part {
            MovingPart::StylusBall(k) => {
                format!("the ball of stylus `{}`", self.tool.styli[k].name)
            }
            MovingPart::StylusStem(k) => {
                format!("the stem of stylus `{}`", self.tool.styli[k].name)
            }
            MovingPart::ToolBody(k) => format!("tool body `{}`", self.tool.bodies[k].name),
            MovingPart::Link(k) => {
                format!("robot link `{}`", self.robot.model.colliders[k].link_name)
            }
        }
    }

    /// Handles of the scene colliders in the collider set, in [`SceneItem::ALL`] order.
    pub fn scene_handles(&self) -> Vec<(SceneItem, ColliderHandle)> {
        self.scene_colliders
            .iter()
            .map(|s| (s.item, s.handle))
            .collect()
    }
}

/// The fixed scene's shapes and poses, base frame: the calibration sphere on its stem and
/// base, the pin, the table (in [`SceneItem`] index order).
fn scene_shapes(scene: &SceneConfig) -> [(SceneItem, SharedShape, Pose); 5] {
    let c = scene.sphere_center;
    let base_top = scene.table_top_z + scene.base_height;
    let stem_half = (c.z - base_top) * 0.5;
    let x_to_z = crate::math::rot_x(std::f64::consts::FRAC_PI_2);
    let pin_half = (scene.pin_tip.z - scene.table_top_z) * 0.5;
    let table_half = Vec3::new(
        scene.table_half_extents_xy[0],
        scene.table_half_extents_xy[1],
        scene.table_thickness * 0.5,
    );
    [
        (
            SceneItem::Sphere,
            SharedShape::new(Ball::new(scene.sphere_radius)),
            Pose::from_translation(c),
        ),
        (
            SceneItem::SphereStem,
            SharedShape::new(Cylinder::new(stem_half, scene.stem_radius)),
            Pose::new(x_to_z, Vec3::new(c.x, c.y, base_top + stem_half)),
        ),
        (
            SceneItem::SphereBase,
            SharedShape::new(Cylinder::new(scene.base_height * 0.5, scene.base_radius)),
            Pose::new(
                x_to_z,
                Vec3::new(c.x, c.y, scene.table_top_z + scene.base_height * 0.5),
            ),
        ),
        (
            SceneItem::Pin,
            SharedShape::new(Cylinder::new(pin_half, scene.pin_radius)),
            Pose::new(
                x_to_z,
                Vec3::new(
                    scene.pin_tip.x,
                    scene.pin_tip.y,
                    scene.table_top_z + pin_half,
                ),
            ),
        ),
        (
            SceneItem::Table,
            SharedShape::new(Cuboid::new(to_parry_vector(&table_half))),
            Pose::from_translation(Vec3::new(
                scene.table_center_xy[0],
                scene.table_center_xy[1],
                scene.table_top_z - table_half.z,
            )),
        ),
    ]
}

/// Inserts the fixed scene colliders into `colliders` and their boxes into the broad
/// phase's BVH (user data: the index in [`scene_shapes`]); returns them cached for the
/// narrow phase.
fn insert_scene(
    scene: &SceneConfig,
    colliders: &mut ColliderSet,
    broad_phase: &mut BroadPhaseBvh,
) -> Vec<SceneCollider> {
    let params = IntegrationParameters::default();
    let mut scene_colliders = Vec::new();
    for (index, (item, shape, pose)) in scene_shapes(scene).into_iter().enumerate() {
        let collider = ColliderBuilder::new(shape.clone())
            .position(to_parry_pose(&pose.rotation, &pose.translation))
            .user_data(index as u128)
            .build();
        let aabb = collider.compute_aabb();
        let handle = colliders.insert(collider);
        broad_phase.set_aabb(&params, handle, aabb);
        scene_colliders.push(SceneCollider {
            item,
            handle,
            pose,
            shape,
            bounds: Bounds {
                min: from_parry_vector(aabb.mins),
                max: from_parry_vector(aabb.maxs),
            },
        });
    }
    scene_colliders
}

/// Inserts one kinematic body per moving link and one for the tool, and the link and
/// tool colliders attached to them (not in the BVH); returns the link bodies and the
/// tool body.
fn insert_moving(
    link_colliders: &[MovingCollider],
    tool_colliders: &[MovingCollider],
    bodies: &mut RigidBodySet,
    colliders: &mut ColliderSet,
) -> ([RigidBodyHandle; 6], RigidBodyHandle) {
    let mut link_bodies = [RigidBodyHandle::invalid(); 6];
    for handle in link_bodies.iter_mut() {
        *handle = bodies.insert(RigidBodyBuilder::kinematic_position_based());
    }
    let tool_body = bodies.insert(RigidBodyBuilder::kinematic_position_based());
    for m in link_colliders.iter().chain(tool_colliders.iter()) {
        let parent = match m.body {
            Some(b) => link_bodies[b - 1],
            None => tool_body,
        };
        let collider = ColliderBuilder::new(m.shape.clone())
            .position(to_parry_pose(
                &m.shape_pose.rotation,
                &m.shape_pose.translation,
            ))
            .build();
        colliders.insert_with_parent(collider, parent, bodies);
    }
    (link_bodies, tool_body)
}
