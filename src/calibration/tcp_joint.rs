//! The joint estimate: one nonlinear least-squares problem over every raw touch of every
//! stylus, residual `e_j = |R_j·t_k + p_j − c| − ρ_k`, unknowns `t_k` per stylus, one
//! shared sphere centre `c`, and `ρ_k` (sphere radius + ball radius) per stylus when it is
//! not known.
//!
//! The Jacobian row of touch `j` of stylus `k` is `∂e/∂t_k = (R_jᵀu)ᵀ`, `∂e/∂c = −uᵀ`,
//! `∂e/∂ρ_k = −1` with `u` the unit vector from `c` to the ball centre. The normal
//! matrix is block-arrow shaped (each stylus couples only with `c`), so every
//! Levenberg–Marquardt step eliminates the stylus blocks (4×4 each) onto a 3×3 system
//! for `c`: fixed-size arithmetic, no allocation per touch or per iteration once a
//! [`JointSolver`] is built.

use super::levenberg_marquardt::{Damping, at_rounding_floor, converged};
use super::sphere_fit_algebraic::fit_algebraic;
use super::tcp_stacked;
use crate::math::{Mat3, Mat4, Mat4x3, Vec3, Vec4};
use crate::touchlog::{Group, TouchLog};

/// The joint method's start for one stylus: the stacked solution (TCP, sphere centre)
/// from the algebraic sphere fits of its groups `groups` of `log`, without allocating;
/// `None` when a fit or the stacked solve fails.
pub fn stacked_start<'a>(
    log: &TouchLog,
    groups: impl IntoIterator<Item = &'a Group>,
) -> Option<(Vec3, Vec3)> {
    let mut failed = false;
    let solution = tcp_stacked::solve(groups.into_iter().map(|g| {
        let center = fit_algebraic(log.group_positions(g)).map(|s| s.center);
        failed |= center.is_err();
        (g.rotation, center.unwrap_or_default())
    }));
    if failed { None } else { solution }
}

/// One touch as the joint problem sees it.
#[derive(Debug, Clone, Copy)]
pub struct JointTouch {
    /// Index of the stylus (into the solver's styli).
    pub stylus: usize,
    /// Flange orientation in the base frame at the trigger.
    pub rotation: Mat3,
    /// Flange position, metres.
    pub position: Vec3,
}

/// Appends the sphere touches of `log`'s stylus `stylus` to `touches` as the joint
/// problem's stylus `k`.
pub fn push_sphere_touches(log: &TouchLog, stylus: usize, k: usize, touches: &mut Vec<JointTouch>) {
    for g in log
        .groups_of(stylus)
        .filter(|g| g.kind == crate::touchlog::TouchKind::Sphere)
    {
        touches.extend((g.start..g.end).map(|i| JointTouch {
            stylus: k,
            rotation: log.rotations[i],
            position: log.positions[i],
        }));
    }
}

/// The unknowns of the joint problem.
#[derive(Debug, PartialEq, Default)]
pub struct JointState {
    /// TCP of each stylus, metres.
    pub tcp: Vec<Vec3>,
    /// `ρ_k` of each stylus, metres.
    pub rho: Vec<f64>,
    /// Whether `ρ_k` is estimated (true) or held at its known value (false).
    pub rho_free: Vec<bool>,
    /// The shared sphere centre, metres.
    pub center: Vec3,
}

impl JointState {
    /// A start for styli whose `ρ_k` are known (`rho`) and held: TCPs and centre at 0.
    pub fn with_known_radii(rho: &[f64]) -> Self {
        JointState {
            tcp: vec![Vec3::zeros(); rho.len()],
            rho: rho.to_vec(),
            rho_free: vec![false; rho.len()],
            center: Vec3::zeros(),
        }
    }
}

impl Clone for JointState {
    fn clone(&self) -> Self {
        JointState {
            tcp: self.tcp.clone(),
            rho: self.rho.clone(),
            rho_free: self.rho_free.clone(),
            center: self.center,
        }
    }

    /// Field by field, reusing the vectors' capacity (the solver's hot loop relies on it).
    fn clone_from(&mut self, source: &Self) {
        self.tcp.clone_from(&source.tcp);
        self.rho.clone_from(&source.rho);
        self.rho_free.clone_from(&source.rho_free);
        self.center = source.center;
    }
}

/// The residual of one touch and its Jacobian row: `(e, ∂e/∂t_k, ∂e/∂c)`; `∂e/∂ρ_k = −1`.
#[inline]
pub fn residual_and_gradient(
    touch: &JointTouch,
    tcp: &Vec3,
    center: &Vec3,
    rho: f64,
) -> (f64, Vec3, Vec3) {
    let d = touch.rotation * tcp + touch.position - center;
    let n = d.norm();
    let u = if n > 0.0 { d / n } else { Vec3::zeros() };
    (n - rho, touch.rotation.transpose() * u, -u)
}

#[derive(Debug, Clone, Copy)]
struct Block {
    a: Mat4,
    b: Mat4x3,
    g: Vec4,
    a_inv: Mat4,
    delta: Vec4,
    tcp_information_inverse: Mat3,
}

impl Block {
    fn zero() -> Self {
        Block {
            a: Mat4::zeros(),
            b: Mat4x3::zeros(),
            g: Vec4::zeros(),
            a_inv: Mat4::zeros(),
            delta: Vec4::zeros(),
            tcp_information_inverse: Mat3::zeros(),
        }
    }
}

/// Builds the blocks of the normal equations at `s`; returns the centre block, the
/// centre gradient and the cost.
fn accumulate(
    blocks: &mut Vec<Block>,
    touches: &[JointTouch],
    s: &JointState,
) -> (Mat3, Vec3, f64) {
    blocks.clear();
    blocks.resize(s.tcp.len(), Block::zero());
    let mut c_block = Mat3::zeros();
    let mut g_c = Vec3::zeros();
    let mut cost = 0.0;
    for touch in touches {
        let k = touch.stylus;
        let (e, dt, dc) = residual_and_gradient(touch, &s.tcp[k], &s.center, s.rho[k]);
        let jk = Vec4::new(dt.x, dt.y, dt.z, if s.rho_free[k] { -1.0 } else { 0.0 });
        let block = &mut blocks[k];
        block.a += jk * jk.transpose();
        block.b += jk * dc.transpose();
        block.g += jk * e;
        c_block += dc * dc.transpose();
        g_c += dc * e;
        cost += e * e;
    }
    for (k, block) in blocks.iter_mut().enumerate() {
        if !s.rho_free[k] {
            block.a[(3, 3)] = 1.0;
        }
    }
    (c_block, g_c, cost)
}

/// The outcome of a joint solve.
#[derive(Debug, Clone)]
pub struct JointSolution {
    /// `Σ e²` at the estimate.
    pub cost: f64,
    /// Levenberg–Marquardt iterations used (accepted and rejected steps).
    pub iterations: usize,
    /// `(JᵀJ)⁻¹` block of `c` (multiply by `s²` for the covariance).
    pub center_information_inverse: Mat3,
    /// The number of unknowns estimated: 3 per TCP, 3 for the centre, 1 per free `ρ_k`
    /// (the residual dof is touches − unknowns).
    pub unknowns: usize,
}

/// Why the joint solve failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointFailure {
    /// The normal matrix is singular: the touches do not determine every unknown.
    Singular,
    /// The iteration cap was reached.
    NotConverged,
}

/// A reusable joint solver (its buffers are kept between calls).
#[derive(Debug)]
pub struct JointSolver {
    blocks: Vec<Block>,
    spare: Vec<Block>,
    trial: JointState,
    /// Maximum Levenberg–Marquardt iterations (default: 100).
    pub max_iterations: usize,
}

impl Default for JointSolver {
    /// [`JointSolver::new`]: at most 100 iterations.
    fn default() -> Self {
        Self::new()
    }
}

impl JointSolver {
    /// A solver with default settings.
    pub fn new() -> Self {
        JointSolver {
            blocks: Vec::new(),
            spare: Vec::new(),
            trial: JointState::default(),
            max_iterations: 100,
        }
    }

    /// Solves in place from the start values in `state` by Levenberg–Marquardt; on
    /// success `state` holds the estimate. Allocation-free once the solver has seen a
    /// problem of the same number of styli.
    ///
    /// # Errors
    /// [`JointFailure`] when the problem is singular or does not converge.
    pub fn solve(
        &mut self,
        touches: &[JointTouch],
        state: &mut JointState,
    ) -> Result<JointSolution, JointFailure> {
        let mut damping = Damping::new();
        let (mut c_block, mut g_c, mut cost) = accumulate(&mut self.blocks, touches, state);
        let mut trial = std::mem::take(&mut self.trial);
        let mut outcome = Err(JointFailure::NotConverged);
        for it in 1..=self.max_iterations.max(1) {
            let Some(dc) = self.step(&c_block, &g_c, &damping, state) else {
                outcome = Err(JointFailure::Singular);
                break;
            };
            trial.clone_from(state);
            let mut step_max = dc.amax();
            for (k, block) in self.blocks.iter().enumerate() {
                let d = block.delta;
                trial.tcp[k] += d.fixed_rows::<3>(0);
                if trial.rho_free[k] {
                    trial.rho[k] += d[3];
                }
                step_max = step_max.max(d.amax());
            }
            trial.center += dc;
            // The normal equations at the trial point, kept if the step is accepted.
            let (trial_c, trial_g, trial_cost) = accumulate(&mut self.spare, touches, &trial);
            let done = if trial_cost <= cost {
                let done = converged(step_max, cost, trial_cost);
                std::mem::swap(state, &mut trial);
                std::mem::swap(&mut self.blocks, &mut self.spare);
                (c_block, g_c, cost) = (trial_c, trial_g, trial_cost);
                damping.accept();
                done
            } else {
                // No step lowers the cost: at the minimum to rounding.
                damping.reject() || at_rounding_floor(step_max, cost, trial_cost)
            };
            if done {
                outcome = self.finish(state, cost, it, &c_block);
                break;
            }
        }
        self.trial = trial;
        outcome
    }

    /// `(JᵀJ)⁻¹` block of stylus `k`'s TCP after a successful [`JointSolver::solve`]
    /// (multiply by `s²` for the covariance).
    pub fn tcp_information_inverse(&self, k: usize) -> Mat3 {
        self.blocks[k].tcp_information_inverse
    }

    /// One damped Gauss–Newton step by block elimination; leaves each stylus's step in
    /// its block and returns the centre's. `None` when singular.
    fn step(
        &mut self,
        c_block: &Mat3,
        g_c: &Vec3,
        damping: &Damping,
        s: &JointState,
    ) -> Option<Vec3> {
        let mut schur = *c_block;
        for i in 0..3 {
            schur[(i, i)] += damping.of(c_block[(i, i)]);
        }
        let mut rhs = -*g_c;
        for (k, block) in self.blocks.iter_mut().enumerate() {
            let mut a = block.a;
            for i in 0..4 {
                if i < 3 || s.rho_free[k] {
                    a[(i, i)] += damping.of(block.a[(i, i)]);
                }
            }
            block.a_inv = a.cholesky()?.inverse();
            schur -= block.b.transpose() * block.a_inv * block.b;
            rhs += block.b.transpose() * block.a_inv * block.g;
        }
        let dc = schur.cholesky()?.solve(&rhs);
        for block in &mut self.blocks {
            block.delta = block.a_inv * (-block.g - block.b * dc);
        }
        Some(dc)
    }

    fn finish(
        &mut self,
        state: &JointState,
        cost: f64,
        iterations: usize,
        c_block: &Mat3,
    ) -> Result<JointSolution, JointFailure> {
        // (JᵀJ)⁻¹ blocks by the Schur complement: S = C − Σ Bᵀ A⁻¹ B,
        // cov(c) ∝ S⁻¹, cov(t_k) ∝ [A⁻¹ + A⁻¹ B S⁻¹ Bᵀ A⁻¹]_{3×3}.
        let mut schur = *c_block;
        for block in &mut self.blocks {
            block.a_inv = block.a.cholesky().ok_or(JointFailure::Singular)?.inverse();
            schur -= block.b.transpose() * block.a_inv * block.b;
        }
        let s_inv = schur.cholesky().ok_or(JointFailure::Singular)?.inverse();
        for block in &mut self.blocks {
            let inv = block.a_inv;
            let full = inv + inv * block.b * s_inv * block.b.transpose() * inv;
            block.tcp_information_inverse = full.fixed_view::<3, 3>(0, 0).into_owned();
        }
        let unknowns = 3 + state.tcp.len() * 3 + state.rho_free.iter().filter(|&&f| f).count();
        Ok(JointSolution {
            cost,
            iterations,
            center_information_inverse: s_inv,
            unknowns,
        })
    }
}
