//! A small Levenberg–Marquardt solver for fixed-size least-squares problems.
//!
//! The problem (residuals and their Jacobian) is kept apart from the solver: the caller
//! passes a function that returns the normal equations `JᵀJ`, the gradient `Jᵀr` and the
//! cost `Σ r²` at a point.

use nalgebra::{SMatrix, SVector};

/// The normal equations of a least-squares problem at one point.
#[derive(Debug, Clone, Copy)]
pub struct Normal<const N: usize> {
    /// `JᵀJ`.
    pub jtj: SMatrix<f64, N, N>,
    /// `Jᵀr`.
    pub gradient: SVector<f64, N>,
    /// `Σ r²`.
    pub cost: f64,
}

/// Where the solver stopped.
#[derive(Debug, Clone, Copy)]
pub struct Solution<const N: usize> {
    /// The minimiser.
    pub x: SVector<f64, N>,
    /// The normal equations there.
    pub normal: Normal<N>,
    /// Iterations used.
    pub iterations: usize,
}

/// Why the solver stopped without a solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Failure {
    /// `JᵀJ` is singular: the problem does not determine every unknown.
    Singular,
    /// The iteration cap was reached.
    NotConverged,
}

/// Minimises from `x0`. `scale` is the size of the unknowns (metres) for the stopping
/// test: a step below `1e-15·scale` or a cost decrease below `1e-30·scale²` stops.
///
/// # Errors
/// [`Failure::Singular`] or [`Failure::NotConverged`].
pub fn minimize<const N: usize>(
    x0: SVector<f64, N>,
    scale: f64,
    max_iterations: usize,
    mut normal_at: impl FnMut(&SVector<f64, N>) -> Normal<N>,
) -> Result<Solution<N>, Failure> {
    let mut x = x0;
    let mut current = normal_at(&x);
    let mut lambda = 1e-6;
    for it in 1..=max_iterations {
        let mut damped = current.jtj;
        for i in 0..N {
            damped[(i, i)] += lambda * current.jtj[(i, i)].max(1e-30);
        }
        let step = damped
            .cholesky()
            .map(|c| c.solve(&(-current.gradient)))
            .ok_or(Failure::Singular)?;
        let candidate = x + step;
        let next = normal_at(&candidate);
        if next.cost <= current.cost {
            let converged =
                step.amax() <= 1e-15 * scale || current.cost - next.cost <= 1e-30 * scale * scale;
            x = candidate;
            current = next;
            lambda = (lambda * 0.1).max(1e-12);
            if converged {
                return finish(x, current, it);
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e12 {
                // No step lowers the cost: at the minimum to rounding.
                return finish(x, current, it);
            }
        }
    }
    Err(Failure::NotConverged)
}

fn finish<const N: usize>(
    x: SVector<f64, N>,
    normal: Normal<N>,
    iterations: usize,
) -> Result<Solution<N>, Failure> {
    if normal.jtj.cholesky().is_none() {
        return Err(Failure::Singular);
    }
    Ok(Solution {
        x,
        normal,
        iterations,
    })
}

/// The condition number of a symmetric positive semi-definite matrix from its
/// eigenvalues (infinite when one is not positive).
pub fn condition(eigenvalues: &[f64]) -> f64 {
    let lo = eigenvalues.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = eigenvalues.iter().copied().fold(0.0, f64::max);
    if lo > 0.0 { hi / lo } else { f64::INFINITY }
}
