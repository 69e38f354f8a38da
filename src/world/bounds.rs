//! Axis-aligned bounding boxes for pruning: of a moving part on its carrier, swept along
//! a move, tested against the scene colliders' boxes.

use super::parts::LocalGeometry;
use crate::math::Vec3;
use crate::math::parry_convert::to_parry_vector;
use crate::robot::Pose;
use parry3d_f64::bounding_volume::Aabb;

/// An axis-aligned box, base frame, metres.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Bounds {
    pub(crate) min: Vec3,
    pub(crate) max: Vec3,
}

impl Bounds {
    #[inline]
    pub(crate) fn around(center: &Vec3, radius: f64) -> Self {
        let r = Vec3::repeat(radius);
        Bounds {
            min: center - r,
            max: center + r,
        }
    }
    #[inline]
    pub(crate) fn segment(a: &Vec3, b: &Vec3, radius: f64) -> Self {
        let r = Vec3::repeat(radius);
        Bounds {
            min: a.inf(b) - r,
            max: a.sup(b) + r,
        }
    }
    #[inline]
    pub(crate) fn swept(self, v: &Vec3) -> Self {
        Bounds {
            min: self.min.inf(&(self.min + v)),
            max: self.max.sup(&(self.max + v)),
        }
    }
    #[inline]
    pub(crate) fn merged(self, o: &Bounds) -> Self {
        Bounds {
            min: self.min.inf(&o.min),
            max: self.max.sup(&o.max),
        }
    }
    #[inline]
    pub(crate) fn overlaps(&self, o: &Bounds) -> bool {
        (0..3).all(|i| self.min[i] <= o.max[i] && o.min[i] <= self.max[i])
    }
    pub(crate) fn empty() -> Self {
        Bounds {
            min: Vec3::repeat(f64::INFINITY),
            max: Vec3::repeat(f64::NEG_INFINITY),
        }
    }
    pub(crate) fn to_parry(self) -> Aabb {
        Aabb::new(to_parry_vector(&self.min), to_parry_vector(&self.max))
    }
}

/// World-frame bounding box of a part on a carrier at `carrier`.
#[inline]
pub(crate) fn world_bounds(g: &LocalGeometry, carrier: &Pose) -> Bounds {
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
