//! The moving colliders (tool parts and robot links) in a form that is fast to cast: the
//! stylus balls and stems as analytic balls and capsules, everything else as a parry
//! shape with a bounding sphere for pruning.

use crate::math::parry_convert::to_parry_vector;
use crate::math::{Rot3, Vec3};
use crate::robot::{LinkCollider, Pose, Primitive};
use crate::tool::{Stylus, Tool, ToolShape};
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder, SharedShape};
use std::f64::consts::FRAC_PI_2;

/// Which moving collider touched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MovingPart {
    /// The ball of stylus `k` (index into [`Tool::styli`]).
    StylusBall(usize),
    /// The stem of stylus `k`.
    StylusStem(usize),
    /// Tool body `k` (index into [`Tool::bodies`]).
    ToolBody(usize),
    /// Robot collider `k` (index into [`crate::robot::RobotModel::colliders`]).
    Link(usize),
}

/// The exact geometry of a moving part in its carrier's frame (flange or link body).
#[derive(Debug, Clone, Copy)]
pub(crate) enum LocalGeometry {
    Ball {
        center: Vec3,
        radius: f64,
    },
    Capsule {
        a: Vec3,
        b: Vec3,
        radius: f64,
    },
    /// A parry shape (at [`MovingCollider::shape_pose`]), bounded by a sphere.
    General {
        bound_center: Vec3,
        bound_radius: f64,
    },
}

/// A moving collider: what it is, its geometry, and its parry shape.
#[derive(Clone)]
pub(crate) struct MovingCollider {
    pub part: MovingPart,
    /// The link body carrying it (1..=6), or `None` for the tool (carried by the flange).
    pub body: Option<usize>,
    pub geometry: LocalGeometry,
    pub shape: SharedShape,
    /// Pose of `shape` in the carrier frame.
    pub shape_pose: Pose,
}

/// `Rotation` taking parry's cylinder axis (y) onto the segment `from → to`.
fn y_onto(from: &Vec3, to: &Vec3) -> Pose {
    let axis = (to - from).normalize();
    let r = Rot3::rotation_between(&Vec3::y(), &axis)
        .unwrap_or_else(|| Rot3::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI));
    Pose::new(*r.matrix(), (from + to) * 0.5)
}

/// The tool's moving colliders: each stylus's ball and stem (in stylus order), then each
/// body.
pub(crate) fn tool_colliders(tool: &Tool) -> Vec<MovingCollider> {
    let mut out = Vec::new();
    for (k, s) in tool.styli.iter().enumerate() {
        out.extend(stylus_colliders(k, s));
    }
    for (k, b) in tool.bodies.iter().enumerate() {
        out.push(body_collider(k, &b.shape));
    }
    out
}

/// Stylus `k`'s ball (an analytic ball) and stem (an analytic capsule).
fn stylus_colliders(k: usize, s: &Stylus) -> [MovingCollider; 2] {
    [
        MovingCollider {
            part: MovingPart::StylusBall(k),
            body: None,
            geometry: LocalGeometry::Ball {
                center: s.ball_center,
                radius: s.ball_radius,
            },
            shape: SharedShape::new(Ball::new(s.ball_radius)),
            shape_pose: Pose::from_translation(s.ball_center),
        },
        MovingCollider {
            part: MovingPart::StylusStem(k),
            body: None,
            geometry: LocalGeometry::Capsule {
                a: s.stem_from,
                b: s.ball_center,
                radius: s.stem_radius,
            },
            shape: SharedShape::new(Capsule::new(
                to_parry_vector(&s.stem_from),
                to_parry_vector(&s.ball_center),
                s.stem_radius,
            )),
            shape_pose: Pose::identity(),
        },
    ]
}

/// Tool body `k`: spheres and capsules analytic, cylinders and boxes parry shapes with a
/// bounding sphere.
fn body_collider(k: usize, shape: &ToolShape) -> MovingCollider {
    let (shape, pose, bound_radius) = match *shape {
        ToolShape::Cylinder { from, to, radius } => {
            let half = (to - from).norm() * 0.5;
            (
                SharedShape::new(Cylinder::new(half, radius)),
                y_onto(&from, &to),
                half.hypot(radius),
            )
        }
        ToolShape::Capsule { from, to, radius } => {
            return MovingCollider {
                part: MovingPart::ToolBody(k),
                body: None,
                geometry: LocalGeometry::Capsule {
                    a: from,
                    b: to,
                    radius,
                },
                shape: SharedShape::new(Capsule::new(
                    to_parry_vector(&from),
                    to_parry_vector(&to),
                    radius,
                )),
                shape_pose: Pose::identity(),
            };
        }
        ToolShape::Cuboid {
            center,
            half_extents,
        } => (
            SharedShape::new(Cuboid::new(to_parry_vector(&half_extents))),
            Pose::from_translation(center),
            half_extents.norm(),
        ),
        ToolShape::Sphere { center, radius } => {
            return MovingCollider {
                part: MovingPart::ToolBody(k),
                body: None,
                geometry: LocalGeometry::Ball { center, radius },
                shape: SharedShape::new(Ball::new(radius)),
                shape_pose: Pose::from_translation(center),
            };
        }
    };
    MovingCollider {
        part: MovingPart::ToolBody(k),
        body: None,
        geometry: LocalGeometry::General {
            bound_center: pose.translation,
            bound_radius,
        },
        shape,
        shape_pose: pose,
    }
}

pub(crate) fn link_colliders(colliders: &[LinkCollider]) -> Vec<MovingCollider> {
    let mut out = Vec::new();
    for (k, c) in colliders.iter().enumerate() {
        if c.body == 0 {
            continue; // the base never moves relative to the scene
        }
        let p = c.pose_in_body;
        // URDF cylinders and capsules lie along local z; parry's along y.
        let z_to_y = Pose::from_rotation(crate::math::rot_x(FRAC_PI_2));
        let (shape, shape_pose, bound_radius) = match c.primitive {
            Primitive::Cuboid { half_extents } => (
                SharedShape::new(Cuboid::new(to_parry_vector(&half_extents))),
                p,
                half_extents.norm(),
            ),
            Primitive::Cylinder {
                radius,
                half_length,
            } => (
                SharedShape::new(Cylinder::new(half_length, radius)),
                p * z_to_y,
                half_length.hypot(radius),
            ),
            Primitive::Capsule {
                radius,
                half_length,
            } => (
                SharedShape::new(Capsule::new_y(half_length, radius)),
                p * z_to_y,
                half_length + radius,
            ),
            Primitive::Sphere { radius } => (SharedShape::new(Ball::new(radius)), p, radius),
        };
        let geometry = match c.primitive {
            Primitive::Sphere { radius } => LocalGeometry::Ball {
                center: p.translation,
                radius,
            },
            Primitive::Capsule {
                radius,
                half_length,
            } => {
                let axis = p.rotation.column(2) * half_length;
                LocalGeometry::Capsule {
                    a: p.translation - axis,
                    b: p.translation + axis,
                    radius,
                }
            }
            _ => LocalGeometry::General {
                bound_center: p.translation,
                bound_radius,
            },
        };
        out.push(MovingCollider {
            part: MovingPart::Link(k),
            body: Some(c.body),
            geometry,
            shape,
            shape_pose,
        });
    }
    out
}
