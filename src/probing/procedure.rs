//! The procedure: calibration orientations and the touch pattern of each group.
//!
//! For stylus `k` at flange orientation `R`, the pattern's pole is the direction from
//! the sphere centre toward the stylus's shank, `−R·a_k` (`a_k` the stylus axis in the
//! flange frame), or the sphere's top (base +z) for every stylus ([`Pole`]): one touch
//! at the pole and the rest evenly spaced on a ring at polar
//! angle `ring_polar` around it (default 45°; an assumed reading of the paper's five
//! touches). A touch's *normal* is the unit vector from the sphere centre to the ball
//! centre at contact; its *direction* is the motion: toward the centre (`radial`) or
//! along the stylus axis for every touch (`axial`).

use crate::adaptive::AdaptiveSettings;
use crate::math::{Mat3, Rot3, UnitVec3, Vec3};
use crate::robot::Joints;
use rand::RngExt;
use rand::SeedableRng;
use rand::rngs::StdRng;

/// How a touch approaches the sphere.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Approach {
    /// Along the surface normal, toward the centre.
    #[default]
    Radial,
    /// Along the pattern's axis (toward the sphere, against the pole) for every touch:
    /// along the stylus axis for the default pole.
    Axial,
}

/// Where a group's pattern is centred on the sphere.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Pole {
    /// Where the stylus points: `−R·a` (each stylus touches along its own axis).
    #[default]
    StylusAxis,
    /// The sphere's top, base +z, whatever the stylus (touching from above).
    SphereTop,
}

/// The procedure of one calibration, SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Procedure {
    /// Flange orientations, one group each.
    pub orientations: Vec<Mat3>,
    /// Touches per group (1 pole + a ring).
    pub touches_per_group: usize,
    /// Polar angle of the ring, radians.
    pub ring_polar: f64,
    /// The direction each touch moves in: radial (toward the centre) or axial.
    pub approach: Approach,
    /// Where each group's pattern (pole touch and ring) is centred on the sphere.
    pub pole: Pole,
    /// Stand-off before the touch, metres.
    pub standoff: f64,
    /// Retract after the touch, metres.
    pub retract: f64,
    /// Joints that seed the first inverse kinematics; their configuration is the one
    /// every group keeps (unless `group_seeds` is given).
    pub ik_seed: Joints,
    /// One seed per group: each group's inverse kinematics starts from its own seed
    /// (a configuration chosen per group); `None`: each group continues from the
    /// previous group's joints on the same configuration, as a controller would.
    pub group_seeds: Option<Vec<Joints>>,
    /// Adaptive probing: each group's touches planned one at a time
    /// ([`crate::adaptive`]); `None`: the fixed pattern of [`Procedure::group_targets`].
    pub adaptive: Option<AdaptiveSettings>,
}

/// One planned touch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TouchTarget {
    /// Group index, 0-based: the index into [`Procedure::orientations`].
    pub group: usize,
    /// Touch index within the group, 0-based (0 is the pole touch).
    pub index: usize,
    /// Flange orientation of the group, base frame (constant along the move).
    pub rotation: Mat3,
    /// Unit vector from the sphere centre to the ball centre at the planned contact.
    pub normal: Vec3,
    /// Unit direction of motion, base frame.
    pub direction: Vec3,
}

/// A unit vector `polar` radians from `pole`, at `azimuth` around it (reference
/// direction: `pole × x`, or `pole × y` when the pole is near x).
pub fn around(pole: &Vec3, polar: f64, azimuth: f64) -> Vec3 {
    let helper = if pole.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let e1 = pole.cross(&helper).normalize();
    let e2 = pole.cross(&e1);
    (pole * polar.cos() + (e1 * azimuth.cos() + e2 * azimuth.sin()) * polar.sin()).normalize()
}

impl Procedure {
    /// `orientation 2 (A, B, C = 0.0°, 0.0°, -180.0°)`, for messages.
    pub fn describe_orientation(&self, group: usize) -> String {
        let (a, b, c) = crate::math::matrix_to_abc(&self.orientations[group]);
        format!(
            "orientation {} (A, B, C = {:.1}°, {:.1}°, {:.1}°)",
            group + 1,
            a.to_degrees(),
            b.to_degrees(),
            c.to_degrees()
        )
    }

    /// The touches of one group for a stylus with unit axis `axis` (flange frame).
    pub fn group_targets(
        &self,
        group: usize,
        axis: &Vec3,
    ) -> impl Iterator<Item = TouchTarget> + '_ {
        let rotation = self.orientations[group];
        let pole = match self.pole {
            Pole::StylusAxis => -(rotation * axis).normalize(),
            Pole::SphereTop => Vec3::z(),
        };
        let ring = self.touches_per_group.saturating_sub(1).max(1);
        (0..self.touches_per_group).map(move |index| {
            let normal = if index == 0 {
                pole
            } else {
                let azimuth = std::f64::consts::TAU * (index - 1) as f64 / ring as f64;
                around(&pole, self.ring_polar, azimuth)
            };
            let direction = match self.approach {
                Approach::Radial => -normal,
                Approach::Axial => -pole,
            };
            TouchTarget {
                group,
                index,
                rotation,
                normal,
                direction,
            }
        })
    }
}

/// `count` rotations, each a tilt by up to `cone` radians about a random horizontal axis
/// followed by a random turn about z, from `seed` (reproducible). Multiply by the "tool
/// down" orientation to get flange orientations.
pub fn random_orientations(count: usize, cone: f64, seed: u64) -> Vec<Mat3> {
    let mut rng = StdRng::seed_from_u64(seed ^ 0x6f72_6965_6e74);
    (0..count)
        .map(|_| {
            let turn = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            let axis_angle = rng.random_range(0.0..std::f64::consts::TAU);
            // Uniform over the cone's solid angle.
            let tilt = (1.0 - rng.random::<f64>() * (1.0 - cone.cos())).acos();
            let axis = UnitVec3::new_normalize(Vec3::new(axis_angle.cos(), axis_angle.sin(), 0.0));
            let tilt_m = *Rot3::from_axis_angle(&axis, tilt).matrix();
            tilt_m * crate::math::rot_z(turn)
        })
        .collect()
}
