//! A rigid transform as a rotation matrix and a translation (metres): the frame type of
//! the kinematics. A matrix (not a quaternion) because forward kinematics multiplies many
//! of them and transforms points with them.

use crate::math::{Mat3, Vec3, abc_to_matrix, deg, matrix_to_abc, mm, to_mm};
use std::ops::Mul;

/// A rigid transform: `x ↦ rotation·x + translation`. As a pose, the frame's axes
/// (columns of `rotation`) and origin (`translation`, metres) in its parent frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Orthonormal rotation matrix, determinant +1.
    pub rotation: Mat3,
    /// Origin of the frame in the parent frame, metres.
    pub translation: Vec3,
}

impl Default for Pose {
    fn default() -> Self {
        Self::identity()
    }
}

impl Pose {
    /// The identity transform.
    #[inline]
    pub fn identity() -> Self {
        Self {
            rotation: Mat3::identity(),
            translation: Vec3::zeros(),
        }
    }

    /// A pose from its rotation and translation (metres).
    #[inline]
    pub fn new(rotation: Mat3, translation: Vec3) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// A pure translation (metres).
    #[inline]
    pub fn from_translation(translation: Vec3) -> Self {
        Self::new(Mat3::identity(), translation)
    }

    /// A pure rotation.
    #[inline]
    pub fn from_rotation(rotation: Mat3) -> Self {
        Self::new(rotation, Vec3::zeros())
    }

    /// A URDF `<origin xyz rpy>`: translation (metres) then fixed-axis roll, pitch, yaw
    /// (radians), `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Self::new(
            abc_to_matrix(rpy[2], rpy[1], rpy[0]),
            Vec3::new(xyz[0], xyz[1], xyz[2]),
        )
    }

    /// A pose from `x, y, z` in millimetres and KUKA `A, B, C` in degrees
    /// (`R = Rz(A)·Ry(B)·Rx(C)`).
    pub fn from_mm_abc_deg(v: [f64; 6]) -> Self {
        Self::new(
            abc_to_matrix(deg(v[3]), deg(v[4]), deg(v[5])),
            Vec3::new(mm(v[0]), mm(v[1]), mm(v[2])),
        )
    }

    /// This pose as `x, y, z` in millimetres and KUKA `A, B, C` in degrees.
    pub fn to_mm_abc_deg(&self) -> [f64; 6] {
        let (a, b, c) = matrix_to_abc(&self.rotation);
        [
            to_mm(self.translation.x),
            to_mm(self.translation.y),
            to_mm(self.translation.z),
            a.to_degrees(),
            b.to_degrees(),
            c.to_degrees(),
        ]
    }

    /// `self · other`: `other` expressed in `self`'s parent frame.
    #[inline]
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose {
            rotation: self.rotation * other.rotation,
            translation: self.translation + self.rotation * other.translation,
        }
    }

    /// The inverse transform.
    #[inline]
    pub fn inverse(&self) -> Pose {
        let rt = self.rotation.transpose();
        Pose {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// Transforms a point (metres).
    #[inline]
    pub fn transform_point(&self, p: &Vec3) -> Vec3 {
        self.rotation * p + self.translation
    }

    /// Rotates a direction.
    #[inline]
    pub fn transform_vector(&self, v: &Vec3) -> Vec3 {
        self.rotation * v
    }

    /// This pose moved by `offset` (metres, in the parent frame) at the same orientation.
    #[inline]
    pub fn translated(&self, offset: &Vec3) -> Pose {
        Pose::new(self.rotation, self.translation + offset)
    }
}

impl Mul for Pose {
    type Output = Pose;
    #[inline]
    fn mul(self, rhs: Pose) -> Pose {
        self.compose(&rhs)
    }
}

impl Mul<&Pose> for &Pose {
    type Output = Pose;
    #[inline]
    fn mul(self, rhs: &Pose) -> Pose {
        self.compose(rhs)
    }
}

/// The rotation vector (axis × angle, radians) of a rotation matrix, accurate for small
/// angles (used as the orientation error of inverse kinematics).
pub fn rotation_log(r: &Mat3) -> Vec3 {
    let vee = Vec3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    let cos_angle = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let sin_angle = vee.norm();
    if cos_angle > 0.0 {
        if sin_angle < 1e-4 {
            // Near the identity (every residual of an iterative solver):
            // angle / sin(angle) = 1 + sin²/6 + O(sin⁴), exact to 1e-17 here.
            return vee * (1.0 + sin_angle * sin_angle / 6.0);
        }
        // Away from π: angle from atan2, scale vee by angle / sin(angle).
        let angle = sin_angle.atan2(cos_angle);
        vee * (angle / sin_angle)
    } else {
        crate::math::matrix_to_rotvec(r)
    }
}
