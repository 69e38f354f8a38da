//! The contact queries: the first contact of the tool along a straight move, of the arm's
//! links along a joint move, and of both; the analytic ball–sphere cast and gap.

use super::analytic_cast::{RayEntry, ray_ball, ray_capsule};
use super::bounds::{Bounds, world_bounds};
use super::parts::{LocalGeometry, MovingCollider};
use super::{Contact, SceneCollider, SceneItem, World};
use crate::math::Vec3;
use crate::math::parry_convert::{from_parry_vector, to_parry_pose, to_parry_vector};
use crate::robot::{JOINT_COUNT, Joints, Pose};
use parry3d_f64::query::{
    DefaultQueryDispatcher, NonlinearRigidMotion, ShapeCastOptions, cast_shapes,
    cast_shapes_nonlinear, intersection_test,
};
use rapier3d_f64::prelude::QueryFilter;

/// The swept boxes of this many moving parts are kept between the broad-phase query and
/// the pairwise tests (more parts are boxed twice).
const CACHED_BOUNDS: usize = 16;

/// The boxes of moving parts during one cast: their union (for the broad phase) and each
/// part's own, kept for the first [`CACHED_BOUNDS`] parts.
struct PartBoxes {
    all: Bounds,
    cache: [Bounds; CACHED_BOUNDS],
}

impl PartBoxes {
    fn new(parts: &[MovingCollider], boxed: impl Fn(&MovingCollider) -> Bounds) -> Self {
        let mut cache = [Bounds::empty(); CACHED_BOUNDS];
        let mut all = Bounds::empty();
        for (i, m) in parts.iter().enumerate() {
            let b = boxed(m);
            if i < CACHED_BOUNDS {
                cache[i] = b;
            }
            all = all.merged(&b);
        }
        PartBoxes { all, cache }
    }

    /// The box of part `i` (`m`), kept or computed again.
    fn of(
        &self,
        i: usize,
        m: &MovingCollider,
        boxed: impl Fn(&MovingCollider) -> Bounds,
    ) -> Bounds {
        if i < CACHED_BOUNDS {
            self.cache[i]
        } else {
            boxed(m)
        }
    }
}

impl World {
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
        let swept = |m: &MovingCollider| world_bounds(&m.geometry, flange).swept(translation);
        let boxes = PartBoxes::new(&self.tool_colliders, swept);
        let mask = self.scene_candidates(&boxes.all);
        if mask == 0 {
            return None;
        }
        let mut best: Option<Contact> = None;
        for (i, m) in self.tool_colliders.iter().enumerate() {
            let part_bounds = boxes.of(i, m, swept);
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
        let sphere = s.item == SceneItem::Sphere;
        let (distance, normal, inside) = match (&m.geometry, sphere) {
            (LocalGeometry::Ball { center, radius }, true) => {
                let b0 = flange.transform_point(center);
                let e = self.ball_on_sphere(&b0, direction, *radius)?;
                if e.distance > length || e.distance > limit {
                    return None;
                }
                let n = (b0 + direction * e.distance - self.scene.sphere_center).normalize();
                (e.distance, n, e.started_inside)
            }
            (LocalGeometry::Capsule { a, b, radius }, true) => {
                self.cast_capsule_on_sphere(flange, (a, b), *radius, direction, length, limit)?
            }
            _ => cast_general(m, flange, direction, length, s, limit)?,
        };
        Some(Contact {
            distance_m: distance,
            fraction: if length > 0.0 { distance / length } else { 0.0 },
            moving: m.part,
            scene: s.item,
            normal,
            penetrating_at_start: inside,
        })
    }

    /// The analytic cast of a capsule (segment `a → b` in the flange frame, `radius`)
    /// moving `length` along `direction` onto the calibration sphere: `(distance, normal,
    /// started inside)`, `None` when it misses within `length` or beyond `limit`.
    #[inline]
    fn cast_capsule_on_sphere(
        &self,
        flange: &Pose,
        (a, b): (&Vec3, &Vec3),
        radius: f64,
        direction: &Vec3,
        length: f64,
        limit: f64,
    ) -> Option<(f64, Vec3, bool)> {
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
        Some((e.distance, n, e.started_inside))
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
        let fs = self.robot.true_frames(q_start);
        let fe = self.robot.true_frames(q_end);
        self.cast_links_between(&fs, &fe)
    }

    /// [`World::cast_links`] between the true joint frames `fs` and `fe`.
    fn cast_links_between(
        &self,
        fs: &[Pose; JOINT_COUNT],
        fe: &[Pose; JOINT_COUNT],
    ) -> Option<Contact> {
        let truth = &self.robot.truth;
        let travel = (truth.flange_from_frames(fe).translation
            - truth.flange_from_frames(fs).translation)
            .norm();
        let moved = |m: &MovingCollider| {
            let b = m.body.unwrap_or(1) - 1;
            world_bounds(&m.geometry, &fs[b]).merged(&world_bounds(&m.geometry, &fe[b]))
        };
        let boxes = PartBoxes::new(&self.link_colliders, moved);
        // Only pairs whose boxes overlap are cast (below): when none does (the links of a
        // probing move are far from the cell's parts), the answer is known without the
        // broad phase.
        let any_pair = self.link_colliders.iter().enumerate().any(|(i, m)| {
            let bounds = boxes.of(i, m, moved);
            self.scene_colliders
                .iter()
                .any(|s| bounds.overlaps(&s.bounds))
        });
        if !any_pair {
            return None;
        }
        let mask = self.scene_candidates(&boxes.all);
        if mask == 0 {
            return None;
        }
        let mut best: Option<Contact> = None;
        for (i, m) in self.link_colliders.iter().enumerate() {
            let b = m.body.unwrap_or(1) - 1;
            let bounds = boxes.of(i, m, moved);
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
        let truth = &self.robot.truth;
        let fs = self.robot.true_frames(q_start);
        let fe = self.robot.true_frames(q_end);
        let start = truth.flange_from_frames(&fs);
        let end = truth.flange_from_frames(&fe);
        let tool = self.cast_tool(&start, &(end.translation - start.translation));
        let links = self.cast_links_between(&fs, &fe);
        match (tool, links) {
            (Some(t), Some(l)) => Some(if l.fraction < t.fraction { l } else { t }),
            (t, l) => t.or(l),
        }
    }
}

/// Parry's cast of moving collider `m` (flange at `flange`) `length` along `direction`
/// onto scene collider `s`, or its intersection test when `length` is zero: `(distance,
/// normal of the scene surface, started inside)`, `None` when it misses or hits beyond
/// `limit`.
#[inline]
fn cast_general(
    m: &MovingCollider,
    flange: &Pose,
    direction: &Vec3,
    length: f64,
    s: &SceneCollider,
    limit: f64,
) -> Option<(f64, Vec3, bool)> {
    let part_pose = flange.compose(&m.shape_pose);
    let pp = to_parry_pose(&part_pose.rotation, &part_pose.translation);
    let sp = to_parry_pose(&s.pose.rotation, &s.pose.translation);
    if length == 0.0 {
        let hit = intersection_test(&sp, s.shape.as_ref(), &pp, m.shape.as_ref())
            .is_ok_and(|i| i.intersecting);
        return hit.then(|| (0.0, Vec3::zeros(), true));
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
    let inside = hit.status == parry3d_f64::query::ShapeCastStatus::PenetratingOrWithinTargetDist
        && hit.time_of_impact == 0.0;
    Some((distance, normal, inside))
}
