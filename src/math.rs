//! The one place that picks precision and holds the math aliases and rotation conventions.
//!
//! Everything inside tcpcal is SI (metres, radians) in `f64`. Files use millimetres and
//! degrees; the conversion constants live here too.
//!
//! The crate has one precision and spells it `f64` (there is no `Real` alias to switch):
//! the aliases below fix nalgebra's scalar to it, and every other file takes its vector
//! and matrix types from here rather than from nalgebra.
//!
//! Rotation conventions (see `shared/design.md`):
//! - KUKA `A, B, C`: `R = Rz(A)·Ry(B)·Rx(C)` (the paper's eq. 22), the default;
//! - fixed-axis roll–pitch–yaw: `R = Rz(yaw)·Ry(pitch)·Rx(roll)` (the same matrix with
//!   `A = yaw, B = pitch, C = roll`);
//! - FANUC `W, P, R`: `R = Rz(R)·Ry(P)·Rx(W)` (the same matrix with `A = R, B = P, C = W`);
//! - unit quaternion, scalar first (ABB's q1..q4);
//! - rotation vector (UR's rx, ry, rz): angle `|r|`, axis `r/|r|`;
//! - rotated X-Y′-Z″ Euler angles (Stäubli): `R = Rx(α)·Ry(β)·Rz(γ)`;
//! - rotated Z-Y′-Z″ Euler angles (Kawasaki, Comau): `R = Rz(α)·Ry(β)·Rz(γ)`.
//!
//! The controller conventions are quoted from `shared/facts.md` ("Orientation
//! conventions"): "KUKA A, B, C: R = Rz(A)·Ry(B)·Rx(C)"; "FANUC W, P, R: R =
//! Rz(R)·Ry(P)·Rx(W) (the same matrix with A = R, B = P, C = W)"; "ABB: quaternion [q1,
//! q2, q3, q4] with q1 the scalar part"; "UR: rotation vector [rx, ry, rz], angle θ = |r|,
//! axis r/θ"; and the brand table: "fixed X-Y-Z (= R = Rz·Ry·Rx): FANUC, Yaskawa, Denso,
//! Dobot, Hyundai; rotated Z-Y′-X″ (the same matrix): ABB (Euler display), KUKA, Nachi,
//! Epson; rotated Z-Y′-Z″: Kawasaki, Comau, Doosan; rotated X-Y′-Z″: Stäubli. Sources
//! disagree on Stäubli (RoboDK's API groups it with Z-Y-Z): check against a controller
//! before relying on it."

use nalgebra::{
    Const, LU, Matrix3, Matrix4, Matrix4x3, Matrix6, Quaternion, Rotation3, SMatrix, SVector, Unit,
    UnitQuaternion, Vector3, Vector4, Vector6,
};

/// A 3-vector (a point or a direction), metres when it is a position.
pub type Vec3 = Vector3<f64>;
/// A unit 3-vector (an axis).
pub type UnitVec3 = Unit<Vector3<f64>>;
/// A 3×3 matrix; as a rotation it is orthonormal with determinant +1.
pub type Mat3 = Matrix3<f64>;
/// A rotation as nalgebra's `Rotation3`, for its constructors (axis–angle, between two
/// vectors); the crate stores rotations as [`Mat3`].
pub type Rot3 = Rotation3<f64>;
/// A 4-vector (a sphere's centre and radius, one stylus block's unknowns).
pub type Vec4 = Vector4<f64>;
/// A 4×4 matrix (normal equations of four unknowns).
pub type Mat4 = Matrix4<f64>;
/// A 4×3 matrix (the coupling of four unknowns with a 3-vector).
pub type Mat4x3 = Matrix4x3<f64>;
/// A 6-vector: joint angles in radians, or a twist (translation, rotation vector).
pub type Vec6 = Vector6<f64>;
/// A 6×6 matrix (a six-joint Jacobian or its normal matrix).
pub type Mat6 = Matrix6<f64>;
/// The LU factorisation of a [`Mat6`].
pub type Lu6 = LU<f64, Const<6>, Const<6>>;
/// An `N`-vector (the unknowns of a fixed-size least-squares problem).
pub type VecN<const N: usize> = SVector<f64, N>;
/// An `N`×`N` matrix.
pub type MatN<const N: usize> = SMatrix<f64, N, N>;

/// Metres per millimetre.
pub const M_PER_MM: f64 = 1e-3;
/// Millimetres per metre.
pub const MM_PER_M: f64 = 1e3;

/// Converts millimetres to metres.
#[inline]
pub fn mm(value_mm: f64) -> f64 {
    value_mm * M_PER_MM
}

/// Converts metres to millimetres.
#[inline]
pub fn to_mm(value_m: f64) -> f64 {
    value_m * MM_PER_M
}

/// Converts a vector in millimetres to metres.
#[inline]
pub fn vec_mm(x_mm: f64, y_mm: f64, z_mm: f64) -> Vec3 {
    Vec3::new(x_mm, y_mm, z_mm) * M_PER_MM
}

/// Rotation about x by `angle` radians.
#[inline]
pub fn rot_x(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about y by `angle` radians.
#[inline]
pub fn rot_y(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation about z by `angle` radians.
#[inline]
pub fn rot_z(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// KUKA `A, B, C` (radians) to a rotation matrix: `R = Rz(A)·Ry(B)·Rx(C)` (paper eq. 22).
///
/// ```
/// use tcpcal::math::{abc_to_matrix, matrix_to_abc};
/// let r = abc_to_matrix(0.3, -0.2, 1.1);
/// let (a, b, c) = matrix_to_abc(&r);
/// assert!((a - 0.3).abs() < 1e-12 && (b + 0.2).abs() < 1e-12 && (c - 1.1).abs() < 1e-12);
/// ```
#[inline]
pub fn abc_to_matrix(a: f64, b: f64, c: f64) -> Mat3 {
    let (sa, ca) = a.sin_cos();
    let (sb, cb) = b.sin_cos();
    let (sc, cc) = c.sin_cos();
    Mat3::new(
        ca * cb,
        ca * sb * sc - sa * cc,
        ca * sb * cc + sa * sc,
        sa * cb,
        sa * sb * sc + ca * cc,
        sa * sb * cc - ca * sc,
        -sb,
        cb * sc,
        cb * cc,
    )
}

/// A rotation matrix to KUKA `A, B, C` (radians), each in `(−π, π]`, `B` in `[−π/2, π/2]`.
///
/// At the gimbal lock (`B = ±90°`) only `A ∓ C` is defined; this returns `C = 0` and puts
/// the whole angle in `A`, which reproduces the matrix exactly.
pub fn matrix_to_abc(r: &Mat3) -> (f64, f64, f64) {
    let r31 = r[(2, 0)];
    let cb = (r[(0, 0)] * r[(0, 0)] + r[(1, 0)] * r[(1, 0)]).sqrt();
    let b = (-r31).atan2(cb);
    if cb > 1e-9 {
        let a = r[(1, 0)].atan2(r[(0, 0)]);
        let c = r[(2, 1)].atan2(r[(2, 2)]);
        (a, b, c)
    } else {
        // Gimbal lock: B = ±90°. With C = 0, R = Rz(A)·Ry(±90°):
        // r12 = −sin A, r22 = cos A.
        let a = (-r[(0, 1)]).atan2(r[(1, 1)]);
        (a, b, 0.0)
    }
}

/// Fixed-axis roll, pitch, yaw (radians) to a matrix: `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
#[inline]
pub fn rpy_to_matrix(roll: f64, pitch: f64, yaw: f64) -> Mat3 {
    abc_to_matrix(yaw, pitch, roll)
}

/// A rotation matrix to fixed-axis `(roll, pitch, yaw)` in radians.
pub fn matrix_to_rpy(r: &Mat3) -> (f64, f64, f64) {
    let (a, b, c) = matrix_to_abc(r);
    (c, b, a)
}

/// FANUC `W, P, R` (radians) to a matrix: `R = Rz(R)·Ry(P)·Rx(W)`.
///
/// `shared/facts.md`: "FANUC W, P, R: R = Rz(R)·Ry(P)·Rx(W) (the same matrix with A = R,
/// B = P, C = W)"; Yaskawa writes the same fixed X-Y-Z angles.
#[inline]
pub fn wpr_to_matrix(w: f64, p: f64, r: f64) -> Mat3 {
    abc_to_matrix(r, p, w)
}

/// A rotation matrix to FANUC `(W, P, R)` in radians (`P` in `[−π/2, π/2]`); at the
/// gimbal lock `W = 0`.
pub fn matrix_to_wpr(m: &Mat3) -> (f64, f64, f64) {
    let (a, b, c) = matrix_to_abc(m);
    (c, b, a)
}

/// Rotated X-Y′-Z″ Euler angles (radians) to a matrix: `R = Rx(α)·Ry(β)·Rz(γ)`
/// (Stäubli, per `shared/facts.md`: "rotated X-Y′-Z″: Stäubli. Sources disagree on
/// Stäubli (RoboDK's API groups it with Z-Y-Z): check against a controller before relying
/// on it").
///
/// ```
/// use tcpcal::math::{euler_xyz_to_matrix, rot_x, rot_y, rot_z};
/// let r = euler_xyz_to_matrix(0.3, -0.2, 1.1);
/// assert!((r - rot_x(0.3) * rot_y(-0.2) * rot_z(1.1)).norm() < 1e-15);
/// ```
#[inline]
pub fn euler_xyz_to_matrix(alpha: f64, beta: f64, gamma: f64) -> Mat3 {
    rot_x(alpha) * rot_y(beta) * rot_z(gamma)
}

/// A rotation matrix to rotated X-Y′-Z″ Euler angles `(α, β, γ)` in radians, `β` in
/// `[−π/2, π/2]`, `α` and `γ` in `(−π, π]`.
///
/// From `R = Rx(α)·Ry(β)·Rz(γ)`: `r13 = sin β`, `r23 = −sin α·cos β`,
/// `r33 = cos α·cos β`. `γ` is taken from what is left after removing `α` and `β`,
/// so the angles reproduce the matrix to rounding even at and near the gimbal lock
/// (`β = ±90°`, where only `α ± γ` is defined; there `α = 0`).
pub fn matrix_to_euler_xyz(r: &Mat3) -> (f64, f64, f64) {
    let beta = r[(0, 2)].atan2((r[(0, 0)] * r[(0, 0)] + r[(0, 1)] * r[(0, 1)]).sqrt());
    let alpha = if beta.cos() > 1e-12 {
        (-r[(1, 2)]).atan2(r[(2, 2)])
    } else {
        0.0
    };
    // Rz(γ) = Ry(β)ᵀ·Rx(α)ᵀ·R.
    let rest = rot_y(beta).transpose() * rot_x(alpha).transpose() * r;
    let gamma = rest[(1, 0)].atan2(rest[(0, 0)]);
    (alpha, beta, gamma)
}

/// Rotated Z-Y′-Z″ Euler angles (radians) to a matrix: `R = Rz(α)·Ry(β)·Rz(γ)`
/// (Kawasaki O, A, T and Comau A, E, R per `shared/facts.md`: "rotated Z-Y′-Z″: Kawasaki,
/// Comau, Doosan").
///
/// ```
/// use tcpcal::math::{euler_zyz_to_matrix, rot_y, rot_z};
/// let r = euler_zyz_to_matrix(0.3, 1.2, -2.1);
/// assert!((r - rot_z(0.3) * rot_y(1.2) * rot_z(-2.1)).norm() < 1e-15);
/// ```
#[inline]
pub fn euler_zyz_to_matrix(alpha: f64, beta: f64, gamma: f64) -> Mat3 {
    rot_z(alpha) * rot_y(beta) * rot_z(gamma)
}

/// A rotation matrix to rotated Z-Y′-Z″ Euler angles `(α, β, γ)` in radians, `β` in
/// `[0, π]`, `α` and `γ` in `(−π, π]`.
///
/// From `R = Rz(α)·Ry(β)·Rz(γ)`: `r13 = cos α·sin β`, `r23 = sin α·sin β`,
/// `r33 = cos β`. `γ` is taken from what is left after removing `α` and `β`, so the
/// angles reproduce the matrix to rounding even at and near the gimbal lock (`β = 0` or
/// `π`, where only `α ± γ` is defined; there `α = 0`).
pub fn matrix_to_euler_zyz(r: &Mat3) -> (f64, f64, f64) {
    let beta = (r[(0, 2)] * r[(0, 2)] + r[(1, 2)] * r[(1, 2)])
        .sqrt()
        .atan2(r[(2, 2)]);
    let alpha = if beta.sin() > 1e-12 {
        r[(1, 2)].atan2(r[(0, 2)])
    } else {
        0.0
    };
    // Rz(γ) = Ry(β)ᵀ·Rz(α)ᵀ·R.
    let rest = rot_y(beta).transpose() * rot_z(alpha).transpose() * r;
    let gamma = rest[(1, 0)].atan2(rest[(0, 0)]);
    (alpha, beta, gamma)
}

/// A quaternion `(w, x, y, z)` to a rotation matrix. The quaternion is normalised first;
/// returns `None` when its norm is not within 1e-4 of one or not finite.
pub fn quaternion_to_matrix(w: f64, x: f64, y: f64, z: f64) -> Option<Mat3> {
    let q = Quaternion::new(w, x, y, z);
    let n = q.norm();
    if !n.is_finite() || (n - 1.0).abs() > 1e-4 {
        return None;
    }
    let u = UnitQuaternion::from_quaternion(q);
    Some(*u.to_rotation_matrix().matrix())
}

/// A rotation matrix to a unit quaternion `(w, x, y, z)` with `w ≥ 0`.
pub fn matrix_to_quaternion(r: &Mat3) -> (f64, f64, f64, f64) {
    let u = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let q = u.quaternion();
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    (s * q.w, s * q.i, s * q.j, s * q.k)
}

/// A rotation vector (axis × angle, radians) to a rotation matrix (Rodrigues).
pub fn rotvec_to_matrix(v: &Vec3) -> Mat3 {
    *Rotation3::new(*v).matrix()
}

/// A rotation matrix to a rotation vector with angle in `[0, π]`.
pub fn matrix_to_rotvec(r: &Mat3) -> Vec3 {
    let u = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    u.scaled_axis()
}

/// The angle (radians, in `[0, π]`) of the relative rotation between two rotation matrices.
#[inline]
pub fn rotation_angle_between(a: &Mat3, b: &Mat3) -> f64 {
    // Robust for small angles: use the Frobenius distance, |A − B|_F = 2√2·sin(θ/2).
    let d = (a - b).norm();
    2.0 * (d / (2.0 * std::f64::consts::SQRT_2)).min(1.0).asin()
}

/// Projects a nearly orthonormal matrix onto the nearest rotation (polar decomposition
/// by SVD). Used to average several recorded orientations of one group.
pub fn nearest_rotation(m: &Mat3) -> Mat3 {
    let svd = m.svd(true, true);
    match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => {
            let mut d = Mat3::identity();
            if (u * v_t).determinant() < 0.0 {
                d[(2, 2)] = -1.0;
            }
            u * d * v_t
        }
        _ => *m,
    }
}

/// Degrees to radians.
#[inline]
pub fn deg(value_deg: f64) -> f64 {
    value_deg.to_radians()
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn abc_matches_eq22_product() {
        let (a, b, c) = (0.7, -0.4, 2.1);
        let r = rot_z(a) * rot_y(b) * rot_x(c);
        assert!((abc_to_matrix(a, b, c) - r).norm() < 1e-15);
    }
}

/// The one place that converts between nalgebra (the crate's math types) and the math
/// types of parry and rapier (glam `DVec3`, `DQuat` and glamx `DPose3` in parry 0.31).
///
/// Nothing else in the crate builds a parry vector, rotation or pose by hand.
pub mod parry_convert {
    use super::{Mat3, Vec3};
    use nalgebra::{Rotation3, UnitQuaternion};
    use parry3d_f64::math::{Pose as ParryPose, Rotation as ParryRotation, Vector as ParryVector};

    /// A nalgebra vector to a parry vector.
    #[inline]
    pub fn to_parry_vector(v: &Vec3) -> ParryVector {
        ParryVector::new(v.x, v.y, v.z)
    }

    /// A parry vector to a nalgebra vector.
    #[inline]
    pub fn from_parry_vector(v: ParryVector) -> Vec3 {
        Vec3::new(v.x, v.y, v.z)
    }

    /// A rotation matrix to a parry rotation (a unit quaternion).
    pub fn to_parry_rotation(r: &Mat3) -> ParryRotation {
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
        ParryRotation::from_xyzw(q.i, q.j, q.k, q.w).normalize()
    }

    /// A parry rotation to a rotation matrix.
    pub fn from_parry_rotation(q: ParryRotation) -> Mat3 {
        let u = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z));
        *u.to_rotation_matrix().matrix()
    }

    /// A rigid transform (rotation matrix, translation in metres) to a parry pose.
    pub fn to_parry_pose(rotation: &Mat3, translation: &Vec3) -> ParryPose {
        ParryPose::from_parts(to_parry_vector(translation), to_parry_rotation(rotation))
    }

    /// A parry pose to (rotation matrix, translation).
    pub fn from_parry_pose(pose: &ParryPose) -> (Mat3, Vec3) {
        (
            from_parry_rotation(pose.rotation),
            from_parry_vector(pose.translation),
        )
    }
}
