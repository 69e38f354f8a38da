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
mod parts;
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
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::query::{
    DefaultQueryDispatcher, NonlinearRigidMotion, ShapeCastOptions, cast_shapes,
    cast_shapes_nonlinear, intersection_test,
};
use parry3d_f64::shape::{Ball, Cuboid, Cylinder, SharedShape};
use parts::{LocalGeometry, MovingCollider};
use rapier3d_f64::prelude::{
    BroadPhaseBvh, ColliderBuilder, ColliderHandle, ColliderSet, IntegrationParameters,
    QueryFilter, RigidBodyBuilder, RigidBodyHandle, RigidBodySet,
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

#[derive(Debug, Clone, Copy)]
struct Bounds {
    min: Vec3,
    max: Vec3,
}

impl Bounds {
    #[inline]
    fn around(center: &Vec3, radius: f64) -> Self {
        let r = Vec3::repeat(radius);
        Bounds {
            min: center - r,
            max: center + r,
        }
    }
    #[inline]
    fn segment(a: &Vec3, b: &Vec3, radius: f64) -> Self {
        let r = Vec3::repeat(radius);
        Bounds {
            min: a.inf(b) - r,
            max: a.sup(b) + r,
        }
    }
    #[inline]
    fn swept(self, v: &Vec3) -> Self {
        Bounds {
            min: self.min.inf(&(self.min + v)),
            max: self.max.sup(&(self.max + v)),
        }
    }
    #[inline]
    fn merged(self, o: &Bounds) -> Self {
        Bounds {
            min: self.min.inf(&o.min),
            max: self.max.sup(&o.max),
        }
    }
    #[inline]
    fn overlaps(&self, o: &Bounds) -> bool {
        (0..3).all(|i| self.min[i] <= o.max[i] && o.min[i] <= self.max[i])
    }
    fn empty() -> Self {
        Bounds {
            min: Vec3::repeat(f64::INFINITY),
            max: Vec3::repeat(f64::NEG_INFINITY),
        }
    }
    fn to_parry(self) -> Aabb {
        Aabb::new(to_parry_vector(&self.min), to_parry_vector(&self.max))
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
    /// The tool on the flange.
    pub tool: Tool,
    /// The scene's geometry.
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
        let params = IntegrationParameters::default();
        let mut scene_colliders = Vec::new();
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
        let items: [(SceneItem, SharedShape, Pose); 5] = [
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
        ];
        for (index, (item, shape, pose)) in items.into_iter().enumerate() {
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
        let tool_colliders = parts::tool_colliders(&tool);
        let link_colliders = parts::link_colliders(&robot.model.colliders);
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
            colliders.insert_with_parent(collider, parent, &mut bodies);
        }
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
    /// through the true kinematics.
    pub fn pose_robot(&mut self, q: &Joints) {
        let frames = self.robot.truth.joint_frames(q);
        let flange = self.robot.truth.forward(q);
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

    /// The true flange pose at joints `q`.
    #[inline]
    pub fn true_flange(&self, q: &Joints) -> Pose {
        self.robot.truth.forward(q)
    }

    /// Candidate scene colliders (a bit mask over [`SceneItem::ALL`]) whose boxes meet
    /// `bounds`, from the query pipeline's BVH.
    fn scene_candidates(&self, bounds: &Bounds) -> u8 {
        let pipeline = self.broad_phase.as_query_pipeline(
            &DefaultQueryDispatcher,
            &self.bodies,
            &self.colliders,
            QueryFilter::default(),
        );
        let mut mask = 0u8;
        for (_, collider) in pipeline.intersect_aabb_conservative(bounds.to_parry()) {
            mask |= 1 << (collider.user_data as u8);
        }
        mask
    }

    /// The first contact of the tool, at true flange pose `flange`, translated (constant
    /// orientation) by `translation` (metres, base frame). A zero translation checks for
    /// overlap at `flange`. Links are not included (see [`World::cast_links`]).
    pub fn cast_tool(&self, flange: &Pose, translation: &Vec3) -> Option<Contact> {
        let length = translation.norm();
        let direction = if length > 0.0 {
            translation / length
        } else {
            Vec3::zeros()
        };
        let mut all = Bounds::empty();
        for m in &self.tool_colliders {
            all = all.merged(&world_bounds(&m.geometry, flange).swept(translation));
        }
        let mask = self.scene_candidates(&all);
        if mask == 0 {
            return None;
        }
        let mut best: Option<Contact> = None;
        for m in &self.tool_colliders {
            let part_bounds = world_bounds(&m.geometry, flange).swept(translation);
            for (index, s) in self.scene_colliders.iter().enumerate() {
                if mask & (1 << index) == 0 || !part_bounds.overlaps(&s.bounds) {
                    continue;
                }
                let limit = best.map_or(f64::INFINITY, |b| b.distance_m);
                if let Some(c) = self.cast_pair(m, flange, &direction, length, s, limit) {
                    if best.is_none_or(|b| c.distance_m < b.distance_m) {
                        best = Some(c);
                    }
                }
            }
        }
        best
    }

    fn cast_pair(
        &self,
        m: &MovingCollider,
        flange: &Pose,
        direction: &Vec3,
        length: f64,
        s: &SceneCollider,
        limit: f64,
    ) -> Option<Contact> {
        let make = |distance: f64, normal: Vec3, inside: bool| Contact {
            distance_m: distance,
            fraction: if length > 0.0 { distance / length } else { 0.0 },
            moving: m.part,
            scene: s.item,
            normal,
            penetrating_at_start: inside,
        };
        let sphere = s.item == SceneItem::Sphere;
        match (&m.geometry, sphere) {
            (LocalGeometry::Ball { center, radius }, true) => {
                let b0 = flange.transform_point(center);
                let e = self.ball_on_sphere(&b0, direction, *radius)?;
                if e.distance > length || e.distance > limit {
                    return None;
                }
                let n = (b0 + direction * e.distance - self.scene.sphere_center).normalize();
                Some(make(e.distance, n, e.started_inside))
            }
            (LocalGeometry::Capsule { a, b, radius }, true) => {
                let (wa, wb) = (flange.transform_point(a), flange.transform_point(b));
                let c = self.scene.sphere_center;
                let e = ray_capsule(
                    &c,
                    &(-direction),
                    &wa,
                    &wb,
                    radius + self.scene.sphere_radius,
                )?;
                if e.distance > length || e.distance > limit {
                    return None;
                }
                // Normal: from the sphere centre towards the nearest stem point at contact.
                let shift = direction * e.distance;
                let (ca, cb) = (wa + shift, wb + shift);
                let ab = cb - ca;
                let t = ((c - ca).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
                let n = (ca + ab * t - c)
                    .try_normalize(1e-300)
                    .unwrap_or_else(Vec3::zeros);
                Some(make(e.distance, n, e.started_inside))
            }
            _ => {
                let part_pose = flange.compose(&m.shape_pose);
                let pp = to_parry_pose(&part_pose.rotation, &part_pose.translation);
                let sp = to_parry_pose(&s.pose.rotation, &s.pose.translation);
                if length == 0.0 {
                    let hit = intersection_test(&sp, s.shape.as_ref(), &pp, m.shape.as_ref())
                        .is_ok_and(|i| i.intersecting);
                    return hit.then(|| make(0.0, Vec3::zeros(), true));
                }
                let options = ShapeCastOptions {
                    max_time_of_impact: 1.0,
                    target_distance: 0.0,
                    stop_at_penetration: true,
                    compute_impact_geometry_on_penetration: true,
                };
                let hit = cast_shapes(
                    &sp,
                    to_parry_vector(&Vec3::zeros()),
                    s.shape.as_ref(),
                    &pp,
                    to_parry_vector(&(direction * length)),
                    m.shape.as_ref(),
                    options,
                )
                .ok()??;
                let distance = hit.time_of_impact * length;
                if distance > limit {
                    return None;
                }
                let normal = s.pose.rotation * from_parry_vector(hit.normal1);
                let inside = hit.status
                    == parry3d_f64::query::ShapeCastStatus::PenetratingOrWithinTargetDist
                    && hit.time_of_impact == 0.0;
                Some(make(distance, normal, inside))
            }
        }
    }

    /// The analytic ball–sphere cast, with the sphere's form error when it has one.
    #[inline]
    pub fn ball_on_sphere(
        &self,
        ball_center: &Vec3,
        direction: &Vec3,
        ball_radius: f64,
    ) -> Option<RayEntry> {
        let c = self.scene.sphere_center;
        let r_sum = self.scene.sphere_radius + ball_radius;
        let mut e = ray_ball(ball_center, direction, &c, r_sum)?;
        if let Some(form) = self.scene.sphere_form_error {
            if e.started_inside {
                return Some(e);
            }
            // Fixed point on the contact direction: converges in a few steps because the
            // deviation is tiny against the radius.
            for _ in 0..8 {
                let u = (ball_center + direction * e.distance - c).normalize();
                let next = ray_ball(ball_center, direction, &c, r_sum + form.deviation(&u))?;
                let done = (next.distance - e.distance).abs() < 1e-15;
                e = next;
                if done {
                    break;
                }
            }
        }
        Some(e)
    }

    /// The signed gap between stylus `stylus`'s ball and the calibration sphere surface
    /// (with its form error) with the flange at `flange` (true pose), metres: positive
    /// when apart, zero at contact, negative when overlapping. A smooth function of the
    /// flange pose, for root-finding the contact instant along a path.
    pub fn ball_gap(&self, flange: &Pose, stylus: usize) -> f64 {
        let s = &self.tool.styli[stylus];
        let offset = flange.transform_point(&s.ball_center) - self.scene.sphere_center;
        let distance = offset.norm();
        let surface = match self.scene.sphere_form_error {
            Some(form) if distance > 0.0 => {
                self.scene.sphere_radius + form.deviation(&(offset / distance))
            }
            _ => self.scene.sphere_radius,
        };
        distance - surface - s.ball_radius
    }

    /// The first contact of any moving link (not the base) while the true arm moves from
    /// joints `q_start` to `q_end`. Each link collider's motion is interpolated rigidly
    /// (its origin on a straight line, its rotation at a constant rate), which is exact at
    /// both ends and close for the short moves of probing.
    pub fn cast_links(&self, q_start: &Joints, q_end: &Joints) -> Option<Contact> {
        let fs = self.robot.truth.joint_frames(q_start);
        let fe = self.robot.truth.joint_frames(q_end);
        let travel = (self.robot.truth.forward(q_end).translation
            - self.robot.truth.forward(q_start).translation)
            .norm();
        let mut all = Bounds::empty();
        for m in &self.link_colliders {
            let b = m.body.unwrap_or(1) - 1;
            all = all.merged(
                &world_bounds(&m.geometry, &fs[b]).merged(&world_bounds(&m.geometry, &fe[b])),
            );
        }
        let mask = self.scene_candidates(&all);
        if mask == 0 {
            return None;
        }
        let mut best: Option<Contact> = None;
        for m in &self.link_colliders {
            let b = m.body.unwrap_or(1) - 1;
            let bounds =
                world_bounds(&m.geometry, &fs[b]).merged(&world_bounds(&m.geometry, &fe[b]));
            for (index, s) in self.scene_colliders.iter().enumerate() {
                if mask & (1 << index) == 0 || !bounds.overlaps(&s.bounds) {
                    continue;
                }
                let start = fs[b].compose(&m.shape_pose);
                let end = fe[b].compose(&m.shape_pose);
                let angvel =
                    crate::robot::pose::rotation_log(&(end.rotation * start.rotation.transpose()));
                let motion = NonlinearRigidMotion::new(
                    to_parry_pose(&start.rotation, &start.translation),
                    to_parry_vector(&Vec3::zeros()),
                    to_parry_vector(&(end.translation - start.translation)),
                    to_parry_vector(&angvel),
                );
                let fixed = NonlinearRigidMotion::constant_position(to_parry_pose(
                    &s.pose.rotation,
                    &s.pose.translation,
                ));
                let Ok(Some(hit)) = cast_shapes_nonlinear(
                    &fixed,
                    s.shape.as_ref(),
                    &motion,
                    m.shape.as_ref(),
                    0.0,
                    1.0,
                    true,
                ) else {
                    continue;
                };
                let fraction = hit.time_of_impact;
                if best.is_none_or(|c| fraction < c.fraction) {
                    best = Some(Contact {
                        distance_m: fraction * travel,
                        fraction,
                        moving: m.part,
                        scene: s.item,
                        normal: s.pose.rotation * from_parry_vector(hit.normal1),
                        penetrating_at_start: fraction == 0.0,
                    });
                }
            }
        }
        best
    }

    /// The first contact of the tool or the arm while the true arm moves from `q_start`
    /// to `q_end` (the tool translating straight between the two true flange poses).
    pub fn first_contact(&self, q_start: &Joints, q_end: &Joints) -> Option<Contact> {
        let start = self.true_flange(q_start);
        let end = self.true_flange(q_end);
        let tool = self.cast_tool(&start, &(end.translation - start.translation));
        let links = self.cast_links(q_start, q_end);
        match (tool, links) {
            (Some(t), Some(l)) => Some(if l.fraction < t.fraction { l } else { t }),
            (t, l) => t.or(l),
        }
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

/// World-frame bounding box of a part on a carrier at `carrier`.
#[inline]
fn world_bounds(g: &LocalGeometry, carrier: &Pose) -> Bounds {
    match g {
        LocalGeometry::Ball { center, radius } => {
            Bounds::around(&carrier.transform_point(center), *radius)
        }
        LocalGeometry::Capsule { a, b, radius } => Bounds::segment(
            &carrier.transform_point(a),
            &carrier.transform_point(b),
            *radius,
        ),
        LocalGeometry::General {
            bound_center,
            bound_radius,
            ..
        } => Bounds::around(&carrier.transform_point(bound_center), *bound_radius),
    }
}
