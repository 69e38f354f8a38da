//! A serial chain of six revolute joints, precomputed for fast kinematics.
//!
//! Every joint frame is arranged so that the joint turns about its own local `z` axis
//! (the loader folds any other axis direction into the neighbouring fixed transforms).
//! Forward kinematics is then `origin₁·Rz(q₁ + zero₁)·origin₂·Rz(q₂ + zero₂)···Rz(q₆ + zero₆)·flange`
//! on fixed-size matrices, without allocation.

use super::pose::Pose;
use crate::math::{Mat3, Mat6, Vec3, Vec6};

/// The six joint angles of an arm, radians.
pub type Joints = Vec6;

/// The 6×6 geometric Jacobian: rows `[v; ω]` (linear velocity of the flange origin, then
/// angular velocity, both in the base frame) per unit joint rate.
pub type Jacobian = Mat6;

/// Number of joints of every chain tcpcal handles.
pub const JOINT_COUNT: usize = 6;

/// The kinematic parameters of a six-revolute-joint serial arm.
///
/// The nominal model (what the controller believes) and the true model (nominal plus
/// kinematic errors, see [`super::error_model`]) are two values of this type.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chain {
    /// Pose of joint `i`'s frame (before its rotation) in the frame of joint `i − 1`
    /// (after its rotation); joint 1 relative to the robot base frame. The joint turns
    /// about the local `z` axis.
    pub origins: [Pose; JOINT_COUNT],
    /// The flange frame in joint 6's frame (after its rotation).
    pub flange: Pose,
    /// Added to every commanded joint angle before it turns the joint (radians); zero in
    /// a nominal model, the joint zero offsets in a true one.
    pub zero_offsets_rad: [f64; JOINT_COUNT],
    /// Lower joint limits, radians.
    pub lower_rad: [f64; JOINT_COUNT],
    /// Upper joint limits, radians.
    pub upper_rad: [f64; JOINT_COUNT],
}

/// `m ← m·Rz(θ)` from `sin θ`, `cos θ`.
#[inline(always)]
fn rotate_columns(m: &mut Mat3, s: f64, c: f64) {
    for r in 0..3 {
        let a = m[(r, 0)];
        let b = m[(r, 1)];
        m[(r, 0)] = c * a + s * b;
        m[(r, 1)] = c * b - s * a;
    }
}

impl Chain {
    /// The flange pose in the base frame at joint angles `q` (radians).
    ///
    /// The six joint transforms `originᵢ·Rz(qᵢ)` are independent; they are multiplied as
    /// a balanced tree `((T₁T₂)(T₃T₄))((T₅T₆)·flange)` so the dependent chain of products
    /// is three deep instead of seven.
    #[inline]
    pub fn forward(&self, q: &Joints) -> Pose {
        let (s, c) = self.joint_sin_cos(q);
        let t: [Pose; JOINT_COUNT] = std::array::from_fn(|i| {
            let o = &self.origins[i];
            let mut r = o.rotation;
            rotate_columns(&mut r, s[i], c[i]);
            Pose::new(r, o.translation)
        });
        let a = t[0].compose(&t[1]);
        let b = t[2].compose(&t[3]);
        let c = t[4].compose(&t[5]);
        let c = c.compose(&self.flange);
        a.compose(&b).compose(&c)
    }

    /// The base-frame position of `point` (given in the flange frame) at joints `q`: the
    /// chain applied to the point from the flange inwards, matrix by vector, without the
    /// orientation products of [`Chain::forward`] (equal to
    /// `forward(q).transform_point(point)` to rounding).
    #[inline]
    pub fn forward_point(&self, q: &Joints, point: &Vec3) -> Vec3 {
        let (s, c) = self.joint_sin_cos(q);
        let mut v = self.flange.rotation * point + self.flange.translation;
        for i in (0..JOINT_COUNT).rev() {
            // Rz(θᵢ)·v, then joint i's origin.
            let turned = Vec3::new(c[i] * v.x - s[i] * v.y, s[i] * v.x + c[i] * v.y, v.z);
            let o = &self.origins[i];
            v = o.rotation * turned + o.translation;
        }
        v
    }

    /// Sines and cosines of the joint angles plus zero offsets.
    #[inline(always)]
    fn joint_sin_cos(&self, q: &Joints) -> ([f64; JOINT_COUNT], [f64; JOINT_COUNT]) {
        let angles: [f64; JOINT_COUNT] = std::array::from_fn(|i| q[i] + self.zero_offsets_rad[i]);
        super::fast_trig::sin_cos6(&angles)
    }

    /// The frame of every joint after its rotation (the moving link frames), base frame.
    /// Link `i + 1`'s collision shapes are placed relative to entry `i`.
    pub fn joint_frames(&self, q: &Joints) -> [Pose; JOINT_COUNT] {
        let (s, c) = self.joint_sin_cos(q);
        let mut frames = [Pose::identity(); JOINT_COUNT];
        let mut m = Mat3::identity();
        let mut p = Vec3::zeros();
        for i in 0..JOINT_COUNT {
            let o = &self.origins[i];
            p += m * o.translation;
            m *= o.rotation;
            rotate_columns(&mut m, s[i], c[i]);
            frames[i] = Pose::new(m, p);
        }
        frames
    }

    /// The flange pose from the joint frames of [`Chain::joint_frames`] (equal to
    /// [`Chain::forward`] to rounding).
    #[inline]
    pub fn flange_from_frames(&self, frames: &[Pose; JOINT_COUNT]) -> Pose {
        frames[JOINT_COUNT - 1].compose(&self.flange)
    }

    /// The flange pose and the geometric Jacobian of the flange origin at `q`.
    pub fn forward_with_jacobian(&self, q: &Joints) -> (Pose, Jacobian) {
        let mut m = Mat3::identity();
        let mut p = Vec3::zeros();
        let (s, c) = self.joint_sin_cos(q);
        let mut axes = [Vec3::zeros(); JOINT_COUNT];
        let mut points = [Vec3::zeros(); JOINT_COUNT];
        for i in 0..JOINT_COUNT {
            let o = &self.origins[i];
            p += m * o.translation;
            m *= o.rotation;
            axes[i] = m.column(2).into_owned();
            points[i] = p;
            rotate_columns(&mut m, s[i], c[i]);
        }
        let flange = Pose::new(m * self.flange.rotation, p + m * self.flange.translation);
        let mut jac = Jacobian::zeros();
        for i in 0..JOINT_COUNT {
            let v = axes[i].cross(&(flange.translation - points[i]));
            jac.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
            jac.fixed_view_mut::<3, 1>(3, i).copy_from(&axes[i]);
        }
        (flange, jac)
    }

    /// Whether every joint of `q` lies within its limits (inclusive).
    #[inline]
    pub fn within_limits(&self, q: &Joints) -> bool {
        (0..JOINT_COUNT).all(|i| q[i] >= self.lower_rad[i] && q[i] <= self.upper_rad[i])
    }

    /// The first joint (0-based) of `q` outside its limits, if any.
    pub fn first_joint_outside_limits(&self, q: &Joints) -> Option<usize> {
        (0..JOINT_COUNT).find(|&i| !(q[i] >= self.lower_rad[i] && q[i] <= self.upper_rad[i]))
    }

    /// `q` with every joint clamped into its limits.
    #[inline]
    pub fn clamp_to_limits(&self, q: &Joints) -> Joints {
        let mut c = *q;
        for i in 0..JOINT_COUNT {
            c[i] = c[i].clamp(self.lower_rad[i], self.upper_rad[i]);
        }
        c
    }
}
