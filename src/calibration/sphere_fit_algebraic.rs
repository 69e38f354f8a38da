//! The paper's centred algebraic sphere fit (eqs. 6–15), solved directly or by Jacobi
//! iteration.
//!
//! With `u_i = x_i − x̄` the conditions for the least-squares minimum of
//! `Σ (|x_i − c|² − R²)²` become `A·x = b` with `A = Σ u uᵀ`, `b = ½ Σ u |u|²`; the
//! centre is `x̄ + x` and `R² = |x|² + Σ|u|²/N`.

use crate::error::{Error, Result};
use crate::math::{Mat3, Vec3};

/// A fitted sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre, metres.
    pub center: Vec3,
    /// Radius, metres.
    pub radius: f64,
}

impl Sphere {
    /// The geometric residual of a point: its distance from the surface (positive
    /// outside).
    #[inline]
    pub fn residual(&self, p: &Vec3) -> f64 {
        (p - self.center).norm() - self.radius
    }

    /// The per-point geometric residuals.
    pub fn residuals<'a>(&'a self, points: &'a [Vec3]) -> impl Iterator<Item = f64> + 'a {
        points.iter().map(|p| self.residual(p))
    }

    /// Root mean square of the geometric residuals.
    pub fn rms(&self, points: &[Vec3]) -> f64 {
        if points.is_empty() {
            return 0.0;
        }
        (self.residuals(points).map(|r| r * r).sum::<f64>() / points.len() as f64).sqrt()
    }
}

/// The centred normal system of the algebraic fit.
#[derive(Debug, Clone, Copy)]
pub struct AlgebraicSystem {
    /// The mean of the points.
    pub mean: Vec3,
    /// `A = Σ u uᵀ` (eqs. 10–12, left side).
    pub matrix: Mat3,
    /// `b = ½ Σ u |u|²` (eqs. 10–12, right side).
    pub rhs: Vec3,
    /// `Σ |u|² / N`.
    pub mean_square: f64,
}

/// Options of the Jacobi iteration (eqs. 13–15).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JacobiOptions {
    /// Stop when the largest change of a component is below this, metres
    /// (default: 1e-13 m, i.e. 1e-10 mm).
    pub tolerance_m: f64,
    /// Give up after this many iterations (default: 10,000).
    pub max_iterations: usize,
}

impl Default for JacobiOptions {
    fn default() -> Self {
        JacobiOptions {
            tolerance_m: 1e-13,
            max_iterations: 10_000,
        }
    }
}

impl AlgebraicSystem {
    /// Builds the system from the points (no allocation).
    ///
    /// # Errors
    /// [`Error::Degenerate`] with fewer than 4 points.
    #[inline]
    pub fn new(points: &[Vec3]) -> Result<Self> {
        let n = points.len();
        if n < 4 {
            return Err(Error::degenerate_data(format!(
                "a sphere fit needs at least 4 points, got {n}"
            )));
        }
        let mean = points.iter().sum::<Vec3>() / n as f64;
        let mut matrix = Mat3::zeros();
        let mut rhs = Vec3::zeros();
        let mut sum_sq = 0.0;
        for p in points {
            let u = p - mean;
            let uu = u.norm_squared();
            matrix += u * u.transpose();
            rhs += u * uu;
            sum_sq += uu;
        }
        Ok(AlgebraicSystem {
            mean,
            matrix,
            rhs: rhs * 0.5,
            mean_square: sum_sq / n as f64,
        })
    }

    fn sphere(&self, x: Vec3) -> Sphere {
        Sphere {
            center: self.mean + x,
            radius: (x.norm_squared() + self.mean_square).sqrt(),
        }
    }

    /// Solves the system directly (Cholesky): the default sphere fit.
    ///
    /// # Errors
    /// [`Error::Degenerate`] when the points are coplanar or collinear (the matrix is
    /// singular).
    #[inline]
    pub fn solve_direct(&self) -> Result<Sphere> {
        let x = self
            .matrix
            .cholesky()
            .map(|c| c.solve(&self.rhs))
            .filter(|x| x.iter().all(|v| v.is_finite()))
            .ok_or_else(|| {
                Error::degenerate_data(
                    "the touch points of a group are coplanar or collinear: no unique sphere",
                )
            })?;
        Ok(self.sphere(x))
    }

    /// Solves the system by the paper's Jacobi iteration, `x ← D⁻¹((L + U)x + b)` from
    /// `x = 0`.
    ///
    /// # Errors
    /// [`Error::NotConverged`] when the iteration diverges or hits its cap (Jacobi
    /// converges only when the spectral radius of `D⁻¹(L + U)` is below 1, e.g. for a
    /// strictly diagonally dominant matrix); [`Error::Degenerate`] when a diagonal entry
    /// is zero.
    pub fn solve_jacobi(&self, options: &JacobiOptions) -> Result<(Sphere, usize)> {
        let a = &self.matrix;
        let d = Vec3::new(a[(0, 0)], a[(1, 1)], a[(2, 2)]);
        if d.iter().any(|&v| v <= 0.0 || !v.is_finite()) {
            return Err(Error::degenerate_data(
                "Jacobi iteration: a diagonal entry of the fit matrix is zero (points in a plane)",
            ));
        }
        let scale = self.mean_square.sqrt().max(f64::MIN_POSITIVE);
        let mut x = Vec3::zeros();
        let mut change = f64::INFINITY;
        for k in 1..=options.max_iterations {
            let off = a * x - d.component_mul(&x);
            let next = (self.rhs - off).component_div(&d);
            change = (next - x).amax();
            x = next;
            if !change.is_finite() || x.amax() > 1e6 * scale {
                return Err(Error::NotConverged {
                    at: crate::error::DataContext::default(),
                    what: "Jacobi iteration of the sphere fit".into(),
                    iterations: k,
                    message: format!(
                        "it diverges (|x| = {:.3e} m); the fit matrix is not diagonally dominant enough — use the direct solve",
                        x.amax()
                    ),
                });
            }
            if change < options.tolerance_m {
                return Ok((self.sphere(x), k));
            }
        }
        Err(Error::NotConverged {
            at: crate::error::DataContext::default(),
            what: "Jacobi iteration of the sphere fit".into(),
            iterations: options.max_iterations,
            message: format!(
                "the last change was {change:.3e} m, above the tolerance {:.3e} m — use the direct solve",
                options.tolerance_m
            ),
        })
    }

    /// The spectral radius of the Jacobi iteration matrix `D⁻¹(L + U)`; the iteration
    /// converges exactly when it is below 1.
    pub fn jacobi_spectral_radius(&self) -> f64 {
        let a = &self.matrix;
        let mut m = Mat3::zeros();
        for i in 0..3 {
            for j in 0..3 {
                if i != j {
                    m[(i, j)] = -a[(i, j)] / a[(i, i)];
                }
            }
        }
        m.complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max)
    }

    /// The condition number of the system matrix (ratio of its extreme eigenvalues).
    pub fn condition(&self) -> f64 {
        let e = self.matrix.symmetric_eigenvalues();
        let (lo, hi) = (e.min(), e.max());
        if lo <= 0.0 { f64::INFINITY } else { hi / lo }
    }
}

/// The default fit: the centred algebraic system solved directly.
///
/// # Errors
/// As [`AlgebraicSystem::new`] and [`AlgebraicSystem::solve_direct`].
#[inline]
pub fn fit_algebraic(points: &[Vec3]) -> Result<Sphere> {
    AlgebraicSystem::new(points)?.solve_direct()
}
