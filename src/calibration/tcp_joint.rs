//! The joint estimate: one nonlinear least-squares problem over every raw touch of every
//! stylus, residual `e_j = |R_j·t_k + p_j − c_s| − (ρ_k + δ_s)`, unknowns `t_k` per
//! stylus, one sphere centre `c_s` per station (shared by every stylus that touched it),
//! and `ρ_k` (sphere radius + ball radius) per stylus when it is not known; `δ_s` is the
//! known difference of station `s`'s sphere radius from the first station's (0 for one
//! sphere moved between stations).
//!
//! The Jacobian row of touch `j` of stylus `k` at station `s` is `∂e/∂t_k = (R_jᵀu)ᵀ`,
//! `∂e/∂c_s = −uᵀ`, `∂e/∂ρ_k = −1` with `u` the unit vector from `c_s` to the ball
//! centre. The normal matrix is block-arrow shaped (each stylus couples only with the
//! centres of the stations it touched), so every Levenberg–Marquardt step eliminates the
//! stylus blocks (4×4 each) onto a `3S×3S` system for the centres: with one station a
//! 3×3 system in fixed-size arithmetic; with `S` stations a dense system in buffers kept
//! by the [`JointSolver`]. Either way no allocation per touch or per iteration once the
//! solver has seen a problem of the same shape.

use super::levenberg_marquardt::{Damping, at_rounding_floor, converged};
use super::sphere_fit_algebraic::fit_algebraic;
use super::tcp_stacked;
use crate::math::{Mat3, Mat4, Mat4x3, Vec3, Vec4};
use crate::touchlog::{Group, TouchLog};
use nalgebra::{DMatrix, DVector};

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
    /// Index of the station (into [`JointState::centers`]).
    pub station: usize,
    /// Flange orientation in the base frame at the trigger.
    pub rotation: Mat3,
    /// Flange position, metres.
    pub position: Vec3,
}

/// Appends the sphere touches of `log`'s stylus `stylus` to `touches` as the joint
/// problem's stylus `k`, each at its group's station (the log's station index).
pub fn push_sphere_touches(log: &TouchLog, stylus: usize, k: usize, touches: &mut Vec<JointTouch>) {
    for g in log
        .groups_of(stylus)
        .filter(|g| g.kind == crate::touchlog::TouchKind::Sphere)
    {
        touches.extend((g.start..g.end).map(|i| JointTouch {
            stylus: k,
            station: g.station,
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
    /// `ρ_k` of each stylus at the first station, metres.
    pub rho: Vec<f64>,
    /// Whether `ρ_k` is estimated (true) or held at its known value (false).
    pub rho_free: Vec<bool>,
    /// The sphere centre of each station, metres (one for a one-station problem).
    pub centers: Vec<Vec3>,
    /// `δ_s`: each station's known sphere radius minus the first station's, metres (held;
    /// the same length as `centers`).
    pub rho_offsets: Vec<f64>,
}

impl JointState {
    /// A one-station start for styli whose `ρ_k` are known (`rho`) and held: TCPs and
    /// centre at 0.
    pub fn with_known_radii(rho: &[f64]) -> Self {
        JointState {
            tcp: vec![Vec3::zeros(); rho.len()],
            rho: rho.to_vec(),
            rho_free: vec![false; rho.len()],
            centers: vec![Vec3::zeros()],
            rho_offsets: vec![0.0],
        }
    }
}

impl Clone for JointState {
    fn clone(&self) -> Self {
        JointState {
            tcp: self.tcp.clone(),
            rho: self.rho.clone(),
            rho_free: self.rho_free.clone(),
            centers: self.centers.clone(),
            rho_offsets: self.rho_offsets.clone(),
        }
    }

    /// Field by field, reusing the vectors' capacity (the solver's hot loop relies on it).
    fn clone_from(&mut self, source: &Self) {
        self.tcp.clone_from(&source.tcp);
        self.rho.clone_from(&source.rho);
        self.rho_free.clone_from(&source.rho_free);
        self.centers.clone_from(&source.centers);
        self.rho_offsets.clone_from(&source.rho_offsets);
    }
}

/// The residual of one touch and its Jacobian row: `(e, ∂e/∂t_k, ∂e/∂c)`; `∂e/∂ρ_k = −1`.
/// `rho` is the touch's whole `ρ` (with its station's offset).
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
    g: Vec4,
    a_inv: Mat4,
    delta: Vec4,
    /// `(JᵀJ)⁻¹` block of the stylus's `[t; ρ]` (the `ρ` row and column are meaningless
    /// when `ρ` is held).
    information_inverse: Mat4,
}

impl Block {
    fn zero() -> Self {
        Block {
            a: Mat4::zeros(),
            g: Vec4::zeros(),
            a_inv: Mat4::zeros(),
            delta: Vec4::zeros(),
            information_inverse: Mat4::zeros(),
        }
    }
}

/// The normal equations at one point: per stylus its block, per (stylus, station) the
/// coupling block `B_ks` (flat, `k·S + s`), per station its centre block and gradient.
#[derive(Debug, Default)]
struct Normal {
    blocks: Vec<Block>,
    cross: Vec<Mat4x3>,
    c_blocks: Vec<Mat3>,
    g_c: Vec<Vec3>,
    cost: f64,
}

/// Builds the normal equations at `s` into `n`.
fn accumulate(n: &mut Normal, touches: &[JointTouch], s: &JointState) {
    let stations = s.centers.len();
    n.blocks.clear();
    n.blocks.resize(s.tcp.len(), Block::zero());
    n.cross.clear();
    n.cross.resize(s.tcp.len() * stations, Mat4x3::zeros());
    n.c_blocks.clear();
    n.c_blocks.resize(stations, Mat3::zeros());
    n.g_c.clear();
    n.g_c.resize(stations, Vec3::zeros());
    let mut cost = 0.0;
    if s.tcp.len() == 1 && stations == 1 {
        accumulate_one(n, touches, s);
        return;
    }
    for touch in touches {
        let (k, st) = (touch.stylus, touch.station);
        let rho = s.rho[k] + s.rho_offsets[st];
        let (e, dt, dc) = residual_and_gradient(touch, &s.tcp[k], &s.centers[st], rho);
        let jk = Vec4::new(dt.x, dt.y, dt.z, if s.rho_free[k] { -1.0 } else { 0.0 });
        let block = &mut n.blocks[k];
        cost += add_touch(
            (&mut block.a, &mut block.g),
            &mut n.cross[k * stations + st],
            (&mut n.c_blocks[st], &mut n.g_c[st]),
            (jk, dc, e),
        );
    }
    for (k, block) in n.blocks.iter_mut().enumerate() {
        if !s.rho_free[k] {
            block.a[(3, 3)] = 1.0;
        }
    }
    n.cost = cost;
}

/// One touch's products added to the sums it enters: its stylus's `[t; ρ]` block and
/// gradient, the stylus–station cross block, the station's centre block and gradient
/// (`jk`: the touch's `[t; ρ]` row, `dc`: its centre row, `e`: its residual). Returns
/// `e²`, the touch's share of the cost.
#[inline(always)]
fn add_touch(
    (a, g): (&mut Mat4, &mut Vec4),
    cross: &mut Mat4x3,
    (c_block, g_c): (&mut Mat3, &mut Vec3),
    (jk, dc, e): (Vec4, Vec3, f64),
) -> f64 {
    *a += jk * jk.transpose();
    *g += jk * e;
    *cross += jk * dc.transpose();
    *c_block += dc * dc.transpose();
    *g_c += dc * e;
    e * e
}

/// [`accumulate`] for one stylus at one station (the usual log), its sums kept in locals
/// instead of the blocks: the same operations in the same order ([`add_touch`]), so the
/// same normal equations bit for bit.
fn accumulate_one(n: &mut Normal, touches: &[JointTouch], s: &JointState) {
    let (tcp, center) = (s.tcp[0], s.centers[0]);
    let rho = s.rho[0] + s.rho_offsets[0];
    let rho_column = if s.rho_free[0] { -1.0 } else { 0.0 };
    let (mut a, mut g) = (Mat4::zeros(), Vec4::zeros());
    let mut cross = Mat4x3::zeros();
    let (mut c_block, mut g_c) = (Mat3::zeros(), Vec3::zeros());
    let mut cost = 0.0;
    for touch in touches {
        let (e, dt, dc) = residual_and_gradient(touch, &tcp, &center, rho);
        let jk = Vec4::new(dt.x, dt.y, dt.z, rho_column);
        cost += add_touch(
            (&mut a, &mut g),
            &mut cross,
            (&mut c_block, &mut g_c),
            (jk, dc, e),
        );
    }
    if !s.rho_free[0] {
        a[(3, 3)] = 1.0;
    }
    let block = &mut n.blocks[0];
    (block.a, block.g) = (a, g);
    n.cross[0] = cross;
    (n.c_blocks[0], n.g_c[0]) = (c_block, g_c);
    n.cost = cost;
}

/// The outcome of a joint solve.
#[derive(Debug, Clone)]
pub struct JointSolution {
    /// `Σ e²` at the estimate.
    pub cost: f64,
    /// Levenberg–Marquardt iterations used (accepted and rejected steps).
    pub iterations: usize,
    /// `(JᵀJ)⁻¹` block of the first station's centre (multiply by `s²` for the
    /// covariance; every station's: [`JointSolver::center_information_inverse`]).
    pub center_information_inverse: Mat3,
    /// The number of unknowns estimated: 3 per TCP, 3 per centre, 1 per free `ρ_k` (the
    /// residual dof is touches − unknowns).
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
    normal: Normal,
    spare: Normal,
    trial: JointState,
    /// The centres' step (`3S`), and the dense `3S×3S` Schur complement of a
    /// multi-station problem (unused with one station).
    dc: DVector<f64>,
    schur: DMatrix<f64>,
    /// `S⁻¹` of a multi-station problem after a successful solve.
    schur_inverse: DMatrix<f64>,
    /// `(JᵀJ)⁻¹` block of each station's centre after a successful solve.
    center_information_inverses: Vec<Mat3>,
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
            normal: Normal::default(),
            spare: Normal::default(),
            trial: JointState::default(),
            dc: DVector::zeros(0),
            schur: DMatrix::zeros(0, 0),
            schur_inverse: DMatrix::zeros(0, 0),
            center_information_inverses: Vec::new(),
            max_iterations: 100,
        }
    }

    /// Solves in place from the start values in `state` by Levenberg–Marquardt; on
    /// success `state` holds the estimate. Allocation-free once the solver has seen a
    /// problem of the same number of styli and stations.
    ///
    /// # Errors
    /// [`JointFailure`] when the problem is singular or does not converge.
    pub fn solve(
        &mut self,
        touches: &[JointTouch],
        state: &mut JointState,
    ) -> Result<JointSolution, JointFailure> {
        let mut damping = Damping::new();
        accumulate(&mut self.normal, touches, state);
        let mut trial = std::mem::take(&mut self.trial);
        let mut outcome = Err(JointFailure::NotConverged);
        for it in 1..=self.max_iterations.max(1) {
            if !self.step(&damping, state) {
                outcome = Err(JointFailure::Singular);
                break;
            }
            trial.clone_from(state);
            let mut step_max = self.dc.amax();
            for (k, block) in self.normal.blocks.iter().enumerate() {
                let d = block.delta;
                trial.tcp[k] += d.fixed_rows::<3>(0);
                if trial.rho_free[k] {
                    trial.rho[k] += d[3];
                }
                step_max = step_max.max(d.amax());
            }
            for (st, c) in trial.centers.iter_mut().enumerate() {
                *c += self.dc.fixed_rows::<3>(3 * st);
            }
            // The normal equations at the trial point, kept if the step is accepted.
            accumulate(&mut self.spare, touches, &trial);
            let (cost, trial_cost) = (self.normal.cost, self.spare.cost);
            let done = if trial_cost <= cost {
                let done = converged(step_max, cost, trial_cost);
                std::mem::swap(state, &mut trial);
                std::mem::swap(&mut self.normal, &mut self.spare);
                damping.accept();
                done
            } else {
                // No step lowers the cost: at the minimum to rounding.
                damping.reject() || at_rounding_floor(step_max, cost, trial_cost)
            };
            if done {
                outcome = self.finish(state, it);
                break;
            }
        }
        self.trial = trial;
        outcome
    }

    /// `(JᵀJ)⁻¹` block of stylus `k`'s TCP after a successful [`JointSolver::solve`]
    /// (multiply by `s²` for the covariance).
    pub fn tcp_information_inverse(&self, k: usize) -> Mat3 {
        self.normal.blocks[k]
            .information_inverse
            .fixed_view::<3, 3>(0, 0)
            .into_owned()
    }

    /// `(JᵀJ)⁻¹` entry of stylus `k`'s `ρ_k` after a successful [`JointSolver::solve`]
    /// (multiply by `s²` for its variance); `None` when `ρ_k` was held.
    pub fn rho_information_inverse(&self, k: usize, state: &JointState) -> Option<f64> {
        state.rho_free[k].then(|| self.normal.blocks[k].information_inverse[(3, 3)])
    }

    /// The multiple correlation of stylus `k`'s free `ρ_k` with its TCP after a successful
    /// [`JointSolver::solve`]: `R = √(m_tρᵀ·M_tt⁻¹·m_tρ / m_ρρ)` from the `[t; ρ]` block
    /// `M` of `(JᵀJ)⁻¹`, the largest correlation of `ρ_k` with any component of the TCP
    /// (on a cap around the stylus axis: the TCP along that axis). It depends on the
    /// touches' geometry only, not on their noise; freeing `ρ_k` multiplies the TCP's
    /// variance in that direction by `1/(1 − R²)`. `None` when `ρ_k` was held or the
    /// block is singular.
    pub fn rho_tcp_correlation(&self, k: usize, state: &JointState) -> Option<f64> {
        if !state.rho_free[k] {
            return None;
        }
        let m = self.normal.blocks[k].information_inverse;
        let tt = m.fixed_view::<3, 3>(0, 0).into_owned();
        let t_rho = m.fixed_view::<3, 1>(0, 3).into_owned();
        let rho_rho = m[(3, 3)];
        let explained = t_rho.dot(&tt.cholesky()?.solve(&t_rho));
        (rho_rho > 0.0 && explained.is_finite())
            .then(|| (explained / rho_rho).clamp(0.0, 1.0).sqrt())
    }

    /// `(JᵀJ)⁻¹` block of station `station`'s centre after a successful
    /// [`JointSolver::solve`] (multiply by `s²` for the covariance).
    pub fn center_information_inverse(&self, station: usize) -> Mat3 {
        self.center_information_inverses[station]
    }

    /// One damped Gauss–Newton step by block elimination; leaves each stylus's step in
    /// its block and the centres' in `self.dc`. `false` when singular.
    fn step(&mut self, damping: &Damping, s: &JointState) -> bool {
        let n = &mut self.normal;
        for (k, block) in n.blocks.iter_mut().enumerate() {
            let mut a = block.a;
            for i in 0..4 {
                if i < 3 || s.rho_free[k] {
                    a[(i, i)] += damping.of(block.a[(i, i)]);
                }
            }
            let Some(ch) = a.cholesky() else {
                return false;
            };
            block.a_inv = ch.inverse();
        }
        let stations = n.c_blocks.len();
        if self.dc.len() != 3 * stations {
            self.dc = DVector::zeros(3 * stations);
        }
        if stations == 1 {
            // Fixed-size arithmetic for the usual one-sphere log.
            let c_block = n.c_blocks[0];
            let mut schur = c_block;
            for i in 0..3 {
                schur[(i, i)] += damping.of(c_block[(i, i)]);
            }
            let mut rhs = -n.g_c[0];
            for (block, b) in n.blocks.iter().zip(&n.cross) {
                schur -= b.transpose() * block.a_inv * b;
                rhs += b.transpose() * block.a_inv * block.g;
            }
            let Some(ch) = schur.cholesky() else {
                return false;
            };
            let dc = ch.solve(&rhs);
            for (block, b) in n.blocks.iter_mut().zip(&n.cross) {
                block.delta = block.a_inv * (-block.g - b * dc);
            }
            self.dc.copy_from(&dc);
            return true;
        }
        let dim = 3 * stations;
        let mut schur = std::mem::replace(&mut self.schur, DMatrix::zeros(0, 0));
        if schur.nrows() != dim {
            schur = DMatrix::zeros(dim, dim);
        }
        schur.fill(0.0);
        for st in 0..stations {
            let c_block = n.c_blocks[st];
            let mut diag = c_block;
            for i in 0..3 {
                diag[(i, i)] += damping.of(c_block[(i, i)]);
            }
            schur
                .fixed_view_mut::<3, 3>(3 * st, 3 * st)
                .copy_from(&diag);
            self.dc.fixed_rows_mut::<3>(3 * st).copy_from(&(-n.g_c[st]));
        }
        schur_reduce(n, &mut schur, Some(&mut self.dc));
        let Some(ch) = nalgebra::Cholesky::new(schur) else {
            return false;
        };
        ch.solve_mut(&mut self.dc);
        self.schur = ch.unpack();
        for (k, block) in n.blocks.iter_mut().enumerate() {
            let mut r = -block.g;
            for st in 0..stations {
                r -= n.cross[k * stations + st] * self.dc.fixed_rows::<3>(3 * st);
            }
            block.delta = block.a_inv * r;
        }
        true
    }

    fn finish(
        &mut self,
        state: &JointState,
        iterations: usize,
    ) -> Result<JointSolution, JointFailure> {
        // (JᵀJ)⁻¹ blocks by the Schur complement: S = C − Σ Bᵀ A⁻¹ B,
        // cov(c) ∝ S⁻¹, cov(t_k) ∝ [A⁻¹ + A⁻¹ B S⁻¹ Bᵀ A⁻¹]_{3×3}.
        let n = &mut self.normal;
        for block in &mut n.blocks {
            block.a_inv = block.a.cholesky().ok_or(JointFailure::Singular)?.inverse();
        }
        let stations = n.c_blocks.len();
        let inverses = &mut self.center_information_inverses;
        inverses.clear();
        if stations == 1 {
            let mut schur = n.c_blocks[0];
            for (block, b) in n.blocks.iter().zip(&n.cross) {
                schur -= b.transpose() * block.a_inv * b;
            }
            let s_inv = schur.cholesky().ok_or(JointFailure::Singular)?.inverse();
            for (block, b) in n.blocks.iter_mut().zip(&n.cross) {
                let inv = block.a_inv;
                block.information_inverse = inv + inv * b * s_inv * b.transpose() * inv;
            }
            inverses.push(s_inv);
        } else {
            // In the solver's buffers, sized by the steps: no allocation.
            let dim = 3 * stations;
            let mut schur = std::mem::replace(&mut self.schur, DMatrix::zeros(0, 0));
            if schur.nrows() != dim {
                schur = DMatrix::zeros(dim, dim);
            }
            schur.fill(0.0);
            for (st, c) in n.c_blocks.iter().enumerate() {
                schur.fixed_view_mut::<3, 3>(3 * st, 3 * st).copy_from(c);
            }
            schur_reduce(n, &mut schur, None);
            let ch = nalgebra::Cholesky::new(schur).ok_or(JointFailure::Singular)?;
            let s_inv = &mut self.schur_inverse;
            if s_inv.nrows() != dim {
                *s_inv = DMatrix::zeros(dim, dim);
            }
            s_inv.fill_with_identity();
            ch.solve_mut(s_inv);
            self.schur = ch.unpack();
            for (k, block) in n.blocks.iter_mut().enumerate() {
                // A⁻¹ B_k S⁻¹ B_kᵀ A⁻¹ with B_k = [B_k1 … B_kS].
                let inv = block.a_inv;
                let mut full = inv;
                for a in 0..stations {
                    let wa = inv * n.cross[k * stations + a];
                    for b in 0..stations {
                        let wb = inv * n.cross[k * stations + b];
                        let s_ab = s_inv.fixed_view::<3, 3>(3 * a, 3 * b).into_owned();
                        full += wa * s_ab * wb.transpose();
                    }
                }
                block.information_inverse = full;
            }
            inverses.extend(
                (0..stations).map(|st| s_inv.fixed_view::<3, 3>(3 * st, 3 * st).into_owned()),
            );
        }
        let unknowns =
            3 * stations + state.tcp.len() * 3 + state.rho_free.iter().filter(|&&f| f).count();
        Ok(JointSolution {
            cost: n.cost,
            iterations,
            center_information_inverse: inverses[0],
            unknowns,
        })
    }
}

/// Subtracts every stylus's `B_kᵀ A_k⁻¹ B_k` from the dense `schur` (its `a_inv` set) and,
/// when given, adds `B_kᵀ A_k⁻¹ g_k` to `rhs`; pairs (stylus, station) without touches
/// are skipped (their block is zero).
fn schur_reduce(n: &Normal, schur: &mut DMatrix<f64>, mut rhs: Option<&mut DVector<f64>>) {
    let stations = n.c_blocks.len();
    let touched = |b: &Mat4x3| b.iter().any(|v| *v != 0.0);
    for (k, block) in n.blocks.iter().enumerate() {
        let cross = &n.cross[k * stations..(k + 1) * stations];
        for (a, ba) in cross.iter().enumerate().filter(|(_, b)| touched(b)) {
            let wa = block.a_inv * ba;
            if let Some(rhs) = rhs.as_deref_mut() {
                let add = wa.transpose() * block.g;
                let mut view = rhs.fixed_rows_mut::<3>(3 * a);
                view += add;
            }
            for (b, bb) in cross.iter().enumerate().filter(|(_, b)| touched(b)) {
                let m = bb.transpose() * wa;
                let mut view = schur.fixed_view_mut::<3, 3>(3 * b, 3 * a);
                view -= m;
            }
        }
    }
}
