//! Inverse kinematics by damped least squares (Levenberg–Marquardt on the 6×6 geometric
//! Jacobian), warm-started from a seed and kept inside the joint limits.

use super::chain::{Chain, JOINT_COUNT, Joints};
use super::ik_error::IkError;
use super::pose::{Pose, rotation_log};
use crate::math::{Mat6, Vec6};

/// Settings of the damped-least-squares solver. Every field has a default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DlsOptions {
    /// Stop when the position error is below this, metres (default: 1e-12).
    pub position_tolerance_m: f64,
    /// Stop when the orientation error is below this, radians (default: 1e-12).
    pub rotation_tolerance_rad: f64,
    /// Iteration limit (default: 100).
    pub max_iterations: usize,
    /// Initial damping λ (default: 1e-6); raised when a step fails, lowered when it helps.
    pub initial_damping: f64,
    /// Largest joint change per iteration, radians (default: 0.5).
    pub max_step_rad: f64,
    /// A stalled solve whose Jacobian's smallest singular value is below this is reported
    /// as singular rather than unreachable (default: 1e-3; an arm of about a metre's
    /// reach has singular values of order 0.1–1 away from singularities).
    pub singular_threshold: f64,
}

impl Default for DlsOptions {
    fn default() -> Self {
        Self {
            position_tolerance_m: 1e-12,
            rotation_tolerance_rad: 1e-12,
            max_iterations: 100,
            initial_damping: 1e-6,
            max_step_rad: 0.5,
            singular_threshold: 1e-3,
        }
    }
}

/// Error twist `[Δp; Δθ]` from the current pose to the target, base frame.
#[inline]
fn pose_error(current: &Pose, target: &Pose) -> Vec6 {
    let dp = target.translation - current.translation;
    let dr = rotation_log(&(target.rotation * current.rotation.transpose()));
    Vec6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

#[inline]
fn split_norms(e: &Vec6) -> (f64, f64) {
    (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm())
}

/// Solves `chain.forward(q) = target` from `seed`, keeping every joint inside its limits.
///
/// Converges quadratically near the solution (the damping falls towards zero as steps
/// succeed), so a warm start a millimetre away needs three or four iterations.
///
/// # Errors
/// [`IkError::Unreachable`], [`IkError::Singular`] or [`IkError::JointLimit`] (a joint is
/// pinned at a limit while the error remains).
pub fn solve_dls(
    chain: &Chain,
    target: &Pose,
    seed: &Joints,
    options: &DlsOptions,
) -> Result<Joints, IkError> {
    let mut q = chain.clamp_to_limits(seed);
    let (pose, mut jac) = chain.forward_with_jacobian(&q);
    let mut err = pose_error(&pose, target);
    let mut cost = err.norm_squared();
    let mut lambda = options.initial_damping;
    for _ in 0..options.max_iterations {
        let (ep, er) = split_norms(&err);
        if ep <= options.position_tolerance_m && er <= options.rotation_tolerance_rad {
            return Ok(q);
        }
        let jt = jac.transpose();
        let mut normal: Mat6 = jt * jac;
        for i in 0..JOINT_COUNT {
            normal[(i, i)] += lambda * lambda;
        }
        let rhs = jt * err;
        let Some(chol) = normal.cholesky() else {
            lambda = (lambda * 10.0).max(1e-6);
            continue;
        };
        let mut step = chol.solve(&rhs);
        let largest = step.amax();
        if largest > options.max_step_rad {
            step *= options.max_step_rad / largest;
        }
        let candidate = chain.clamp_to_limits(&(q + step));
        let (cand_pose, cand_jac) = chain.forward_with_jacobian(&candidate);
        let cand_err = pose_error(&cand_pose, target);
        let cand_cost = cand_err.norm_squared();
        if cand_cost < cost {
            q = candidate;
            jac = cand_jac;
            err = cand_err;
            cost = cand_cost;
            lambda *= 0.1;
        } else {
            lambda = (lambda * 10.0).max(1e-9);
            if lambda > 1e3 {
                break;
            }
        }
    }
    let (ep, er) = split_norms(&err);
    if ep <= options.position_tolerance_m && er <= options.rotation_tolerance_rad {
        return Ok(q);
    }
    // Why did it stall? A joint pinned at a limit, a singular Jacobian, or out of reach.
    for i in 0..JOINT_COUNT {
        let at_limit = q[i] <= chain.lower_rad[i] || q[i] >= chain.upper_rad[i];
        if at_limit {
            return Err(IkError::JointLimit {
                joint: i,
                needed_rad: q[i],
                lower_rad: chain.lower_rad[i],
                upper_rad: chain.upper_rad[i],
            });
        }
    }
    let sigma_min = jac.singular_values().min();
    if sigma_min < options.singular_threshold {
        return Err(IkError::Singular {
            position_error_m: ep,
            rotation_error_rad: er,
            min_singular_value: sigma_min,
        });
    }
    Err(IkError::Unreachable {
        position_error_m: ep,
        rotation_error_rad: er,
    })
}
