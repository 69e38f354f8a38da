//! A small Levenberg–Marquardt solver for fixed-size least-squares problems.
//!
//! The problem (residuals and their Jacobian) is kept apart from the solver: the caller
//! passes a function that returns the normal equations `JᵀJ`, the gradient `Jᵀr` and the
//! cost `Σ r²` at a point.

use crate::math::{MatN, VecN};

/// The normal equations of a least-squares problem at one point.
#[derive(Debug, Clone, Copy)]
pub struct Normal<const N: usize> {
    /// `JᵀJ`, symmetric positive semi-definite (unknowns in metres).
    pub jtj: MatN<N>,
    /// `Jᵀr`: half the gradient of the cost.
    pub gradient: VecN<N>,
    /// `Σ r²`, square metres for residuals in metres.
    pub cost: f64,
}

/// Where the solver stopped.
#[derive(Debug, Clone, Copy)]
pub struct Solution<const N: usize> {
    /// The minimiser (to rounding: see [`converged`] and [`at_rounding_floor`]).
    pub x: VecN<N>,
    /// The normal equations at `x`; `jtj` is positive definite.
    pub normal: Normal<N>,
    /// Iterations used, counting rejected steps (1 ..= the cap).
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

/// A step whose largest component is below this (metres; 1e-9 mm) ends the iteration.
/// Residuals of a metre-sized cell carry rounding of about 1e-16 m each, so steps much
/// below this cannot be resolved.
pub const STEP_TOLERANCE_M: f64 = 1e-12;
/// A cost decrease below this fraction of the cost ends the iteration.
pub const RELATIVE_COST_TOLERANCE: f64 = 1e-12;

/// Whether an iteration has converged: the step or the relative cost decrease is
/// negligible.
#[inline]
pub fn converged(step_max: f64, cost: f64, new_cost: f64) -> bool {
    step_max <= STEP_TOLERANCE_M || cost - new_cost <= RELATIVE_COST_TOLERANCE * cost
}

/// Whether a rejected step only failed by rounding: it is tiny, or it raised the cost by
/// no more than the cost's rounding.
#[inline]
pub fn at_rounding_floor(step_max: f64, cost: f64, new_cost: f64) -> bool {
    step_max <= STEP_TOLERANCE_M || new_cost - cost <= RELATIVE_COST_TOLERANCE * cost
}

/// The Levenberg–Marquardt damping schedule (Marquardt's scaling): each diagonal entry
/// `d` of `JᵀJ` gets `λ·max(d, 1e-30)` added; an accepted step divides `λ` by 10 (down to
/// 1e-12), a rejected one multiplies it by 10, and above 1e12 no step will lower the
/// cost. Shared by [`minimize`] and the joint solver, so both damp alike.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Damping {
    /// The current damping factor `λ` (default: 1e-6).
    pub lambda: f64,
}

impl Damping {
    /// `λ` at the start.
    pub const START: f64 = 1e-6;
    /// The smallest `λ` an accepted step leaves.
    pub const MIN: f64 = 1e-12;
    /// Above this `λ` the iteration gives up lowering the cost.
    pub const MAX: f64 = 1e12;

    /// The schedule at its start, `λ` = [`Damping::START`].
    #[inline]
    pub fn new() -> Self {
        Damping {
            lambda: Self::START,
        }
    }

    /// What to add to a diagonal entry `diagonal` of `JᵀJ`.
    #[inline]
    pub fn of(&self, diagonal: f64) -> f64 {
        self.lambda * diagonal.max(1e-30)
    }

    /// After an accepted step: less damping.
    #[inline]
    pub fn accept(&mut self) {
        self.lambda = (self.lambda * 0.1).max(Self::MIN);
    }

    /// After a rejected step: more damping; `true` when `λ` has passed
    /// [`Damping::MAX`] (no step lowers the cost: the minimum to rounding).
    #[inline]
    pub fn reject(&mut self) -> bool {
        self.lambda *= 10.0;
        self.lambda > Self::MAX
    }
}

impl Default for Damping {
    fn default() -> Self {
        Self::new()
    }
}

/// Minimises from `x0` (unknowns in metres): stops when [`converged`], or when no
/// damping makes a step that lowers the cost (the minimum to rounding).
///
/// # Errors
/// [`Failure::Singular`] or [`Failure::NotConverged`].
pub fn minimize<const N: usize>(
    x0: VecN<N>,
    max_iterations: usize,
    mut normal_at: impl FnMut(&VecN<N>) -> Normal<N>,
) -> Result<Solution<N>, Failure> {
    let mut x = x0;
    let mut current = normal_at(&x);
    let mut damping = Damping::new();
    for it in 1..=max_iterations {
        let mut damped = current.jtj;
        for i in 0..N {
            damped[(i, i)] += damping.of(current.jtj[(i, i)]);
        }
        let step = damped
            .cholesky()
            .map(|c| c.solve(&(-current.gradient)))
            .ok_or(Failure::Singular)?;
        let candidate = x + step;
        let next = normal_at(&candidate);
        if next.cost <= current.cost {
            let done = converged(step.amax(), current.cost, next.cost);
            x = candidate;
            current = next;
            damping.accept();
            if done {
                return finish(x, current, it);
            }
        } else if damping.reject() || at_rounding_floor(step.amax(), current.cost, next.cost) {
            // No step lowers the cost: at the minimum to rounding.
            return finish(x, current, it);
        }
    }
    Err(Failure::NotConverged)
}

fn finish<const N: usize>(
    x: VecN<N>,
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
