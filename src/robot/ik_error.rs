//! Why inverse kinematics failed: a small `Copy` type, cheap to return from hot loops;
//! callers turn it into a crate [`Error`](crate::Error) with the context they know.

use std::fmt;

/// An inverse-kinematics failure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IkError {
    /// No joint vector reaches the pose: it lies outside the workspace (closed form: the
    /// wrist is out of reach, or too close to the base axis), or the iteration stalled
    /// far from it.
    Unreachable {
        /// Remaining position error, metres (the closest the solver got).
        position_error_m: f64,
        /// Remaining orientation error, radians.
        rotation_error_rad: f64,
    },
    /// The iteration stalled at a singular configuration (smallest singular value of the
    /// Jacobian below the threshold): move the target away from the singularity.
    Singular {
        /// Remaining position error, metres.
        position_error_m: f64,
        /// Remaining orientation error, radians.
        rotation_error_rad: f64,
        /// The Jacobian's smallest singular value where it stalled.
        min_singular_value: f64,
    },
    /// The pose is reachable, but only with a joint outside its limits.
    JointLimit {
        /// The joint (0-based).
        joint: usize,
        /// The angle it would need, radians (the nearest to its range).
        needed_rad: f64,
        /// Its lower limit, radians.
        lower_rad: f64,
        /// Its upper limit, radians.
        upper_rad: f64,
    },
}

impl fmt::Display for IkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            IkError::Unreachable {
                position_error_m,
                rotation_error_rad,
            } if position_error_m.is_nan() || rotation_error_rad.is_nan() => write!(
                f,
                "unreachable pose: no closed-form solution (out of reach, or the wrist too \
                 close to the base axis)"
            ),
            IkError::Unreachable {
                position_error_m,
                rotation_error_rad,
            } => write!(
                f,
                "unreachable pose (closest solution still {:.6} mm and {:.6}° away)",
                position_error_m * 1e3,
                rotation_error_rad.to_degrees()
            ),
            IkError::Singular {
                position_error_m,
                rotation_error_rad,
                min_singular_value,
            } => write!(
                f,
                "singular configuration (smallest Jacobian singular value {min_singular_value:.3e}; \
                 still {:.6} mm and {:.6}° away)",
                position_error_m * 1e3,
                rotation_error_rad.to_degrees()
            ),
            IkError::JointLimit {
                joint,
                needed_rad,
                lower_rad,
                upper_rad,
            } => write!(
                f,
                "joint {} would need {:.4}° outside its limits [{:.4}°, {:.4}°]",
                joint + 1,
                needed_rad.to_degrees(),
                lower_rad.to_degrees(),
                upper_rad.to_degrees()
            ),
        }
    }
}

impl std::error::Error for IkError {}
