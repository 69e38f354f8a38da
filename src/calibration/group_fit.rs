//! The sphere fit of one group of touches and the covariance of its centre — the first
//! step of the two-step methods (the centre is the group's virtual reference point).

use super::SphereFit;
use super::sphere_fit_algebraic::{AlgebraicSystem, JacobiOptions, Sphere};
use super::sphere_fit_geometric::{fit_geometric, fit_known_radius};
use crate::error::Result;
use crate::math::{Mat3, Vec3};

/// A fitted group.
#[derive(Debug, Clone, Copy)]
pub struct GroupSphere {
    /// The fitted sphere: centre `P_i` (the virtual reference point) and radius.
    pub sphere: Sphere,
    /// Condition number of the fit's system (NaN when not asked for: [`fit_group`]).
    pub condition: f64,
    /// Iterations of an iterative fit (Jacobi or Levenberg–Marquardt).
    pub iterations: Option<usize>,
    /// Whether the radius was estimated (false for a known-radius fit).
    pub free_radius: bool,
}

impl GroupSphere {
    /// Parameters the fit estimated (4 with a free radius, 3 otherwise).
    pub fn parameters(&self) -> usize {
        if self.free_radius { 4 } else { 3 }
    }
}

/// Fits one group. `known_radius` (metres) is used by [`SphereFit::KnownRadius`] only;
/// `condition` says whether the algebraic fits compute their system's condition number
/// (an eigen-decomposition, read by the group reports only; NaN without).
///
/// # Errors
/// The fit's own errors (too few or coplanar points, Jacobi non-convergence).
pub fn fit_group(
    points: &[Vec3],
    fit: SphereFit,
    known_radius: Option<f64>,
    jacobi: &JacobiOptions,
    condition: bool,
) -> Result<GroupSphere> {
    let condition_of = |system: &AlgebraicSystem| {
        if condition {
            system.condition()
        } else {
            f64::NAN
        }
    };
    Ok(match fit {
        SphereFit::Algebraic => {
            let system = AlgebraicSystem::new(points)?;
            GroupSphere {
                sphere: system.solve_direct()?,
                condition: condition_of(&system),
                iterations: None,
                free_radius: true,
            }
        }
        SphereFit::Jacobi => {
            let system = AlgebraicSystem::new(points)?;
            let (sphere, iterations) = system.solve_jacobi(jacobi)?;
            GroupSphere {
                sphere,
                condition: condition_of(&system),
                iterations: Some(iterations),
                free_radius: true,
            }
        }
        SphereFit::Geometric => {
            let g = fit_geometric(points)?;
            GroupSphere {
                sphere: g.sphere,
                condition: g.condition,
                iterations: Some(g.iterations),
                free_radius: true,
            }
        }
        SphereFit::KnownRadius => {
            let radius = known_radius.unwrap_or(f64::NAN);
            let g = fit_known_radius(points, radius)?;
            GroupSphere {
                sphere: g.sphere,
                condition: g.condition,
                iterations: Some(g.iterations),
                free_radius: false,
            }
        }
    })
}

/// `(JᵀJ)⁻¹` of the centre for unit residual variance, from the geometric residuals'
/// Jacobian at the fitted sphere; with a free radius the radius is eliminated
/// (`Σuuᵀ − (Σu)(Σu)ᵀ/n`). To leading order this is the covariance of every common fit
/// (algebraic or geometric, Al-Sharadqah & Chernov 2009) divided by the noise variance.
pub fn center_information_inverse(
    points: &[Vec3],
    sphere: &Sphere,
    free_radius: bool,
) -> Option<Mat3> {
    let mut uu = Mat3::zeros();
    let mut su = Vec3::zeros();
    for p in points {
        let d = p - sphere.center;
        let n = d.norm();
        if n == 0.0 {
            return None;
        }
        let u = d / n;
        uu += u * u.transpose();
        su += u;
    }
    if free_radius {
        uu -= su * su.transpose() / points.len() as f64;
    }
    uu.cholesky().map(|c| c.inverse())
}

/// The half-angle (radians) of the cap the points cover, seen from the centre: the
/// largest angle between a point's direction and the mean direction.
pub fn cap_half_angle(points: &[Vec3], center: &Vec3) -> f64 {
    let dirs = points.iter().map(|p| (p - center).normalize());
    let mean = dirs.clone().sum::<Vec3>();
    if mean.norm() < 1e-12 {
        return std::f64::consts::PI;
    }
    let m = mean.normalize();
    dirs.map(|u| u.dot(&m).clamp(-1.0, 1.0).acos())
        .fold(0.0, f64::max)
}

/// How far the points are from lying in a plane: `√(λ_min/λ_max)` of their scatter
/// matrix (0 for coplanar points, about 1 for a full spread).
pub fn out_of_plane_ratio(points: &[Vec3]) -> f64 {
    let n = points.len() as f64;
    let mean = points.iter().sum::<Vec3>() / n;
    let scatter: Mat3 = points
        .iter()
        .map(|p| (p - mean) * (p - mean).transpose())
        .sum();
    let e = scatter.symmetric_eigenvalues();
    if e.max() <= 0.0 {
        return 0.0;
    }
    (e.min().max(0.0) / e.max()).sqrt()
}
