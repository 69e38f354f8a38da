//! Geometric (orthogonal-distance) sphere fits by Levenberg–Marquardt with an analytic
//! Jacobian: free radius (unknowns centre and radius) and known radius (centre only).
//!
//! Residual of point `x_i`: `d_i = |x_i − c| − r`; its gradient is `[−u_iᵀ, −1]` with
//! `u_i = (x_i − c)/|x_i − c|`.

use super::levenberg_marquardt::{Failure, Normal, condition, minimize};
use super::sphere_fit_algebraic::{Sphere, fit_algebraic};
use crate::error::{Error, Result};
use crate::math::{Mat3, Mat4, Vec3, Vec4};

const MAX_ITERATIONS: usize = 100;

/// The result of a geometric fit.
#[derive(Debug, Clone, Copy)]
pub struct GeometricFit {
    /// The fitted sphere (with the given radius for a known-radius fit).
    pub sphere: Sphere,
    /// Levenberg–Marquardt iterations used.
    pub iterations: usize,
    /// Condition number of `JᵀJ` at the solution.
    pub condition: f64,
}

fn failure(what: &str, f: Failure) -> Error {
    match f {
        Failure::Singular => Error::degenerate_data(format!(
            "{what}: singular normal matrix (points coplanar or too few)"
        )),
        Failure::NotConverged => Error::NotConverged {
            at: crate::error::DataContext::default(),
            what: what.into(),
            iterations: MAX_ITERATIONS,
            message: "Levenberg–Marquardt did not settle".into(),
        },
    }
}

/// The unit direction from `c` to `p` and the distance.
#[inline]
fn direction(p: &Vec3, c: &Vec3) -> (Vec3, f64) {
    let d = p - c;
    let n = d.norm();
    (if n > 0.0 { d / n } else { Vec3::zeros() }, n)
}

/// Geometric fit with free radius, started from the algebraic fit.
///
/// # Errors
/// [`Error::Degenerate`] for fewer than 4 or coplanar points; [`Error::NotConverged`]
/// when the iteration does not settle.
pub fn fit_geometric(points: &[Vec3]) -> Result<GeometricFit> {
    let start = fit_algebraic(points)?;
    let x0 = Vec4::new(start.center.x, start.center.y, start.center.z, start.radius);
    let solution = minimize(x0, MAX_ITERATIONS, |x| {
        let c = Vec3::new(x[0], x[1], x[2]);
        let mut n = Normal {
            jtj: Mat4::zeros(),
            gradient: Vec4::zeros(),
            cost: 0.0,
        };
        for p in points {
            let (u, dist) = direction(p, &c);
            let r = dist - x[3];
            let j = Vec4::new(-u.x, -u.y, -u.z, -1.0);
            n.jtj += j * j.transpose();
            n.gradient += j * r;
            n.cost += r * r;
        }
        n
    })
    .map_err(|f| failure("geometric sphere fit", f))?;
    let x = solution.x;
    Ok(GeometricFit {
        sphere: Sphere {
            center: Vec3::new(x[0], x[1], x[2]),
            radius: x[3],
        },
        iterations: solution.iterations,
        condition: condition(solution.normal.jtj.symmetric_eigenvalues().as_slice()),
    })
}

/// Geometric fit of the centre with a known radius `radius` (metres), started from the
/// algebraic fit's centre.
///
/// # Errors
/// As [`fit_geometric`].
pub fn fit_known_radius(points: &[Vec3], radius: f64) -> Result<GeometricFit> {
    let start = fit_algebraic(points)?;
    let solution = minimize(start.center, MAX_ITERATIONS, |c| {
        let mut n = Normal {
            jtj: Mat3::zeros(),
            gradient: Vec3::zeros(),
            cost: 0.0,
        };
        for p in points {
            let (u, dist) = direction(p, c);
            let r = dist - radius;
            n.jtj += u * u.transpose();
            n.gradient -= u * r;
            n.cost += r * r;
        }
        n
    })
    .map_err(|f| failure("known-radius sphere fit", f))?;
    Ok(GeometricFit {
        sphere: Sphere {
            center: solution.x,
            radius,
        },
        iterations: solution.iterations,
        condition: condition(solution.normal.jtj.symmetric_eigenvalues().as_slice()),
    })
}
