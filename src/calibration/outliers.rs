//! The outlier test of every method, calibrated to a stated false-alarm rate, and the
//! robust refit that acts on it.
//!
//! **The statistic.** A touch's residual `e_i` is compared with the scatter of the
//! others through its leverage `h_ii` in the fit it belongs to: the externally
//! studentized residual
//!
//! ```text
//! t_i = e_i / (s_(i)·√(1 − h_ii)),   s_(i)² = (SSR − e_i²/(1 − h_ii)) / (ν − 1),
//! ```
//!
//! which for a linear(ised) least-squares fit with Gaussian noise follows Student's `t`
//! on `ν − 1` degrees of freedom (`ν` the fit's residual degrees of freedom). A robust
//! sigma from the median of all residuals is wrong here: the residuals of a small group
//! are few, strongly correlated and shrunk by the fit (`Var e_i = σ²(1 − h_ii)`).
//!
//! **The fits.** Two-step methods (`virtual-reference`, `stacked`): each group's own
//! sphere fit, rows `[u_iᵀ, −1]` (a free radius; `[u_iᵀ]` with a known one), `u_i` the
//! unit vector from the fitted centre to the touch; `s²` pooled over the stylus's groups,
//! `ν = Σ(n_g − p_g)`. `joint`: the one problem over every touch of every stylus, rows
//! `[(R_jᵀu_j)ᵀ, −1, −u_jᵀ]` for `t_k`, `ρ_k` (when estimated) and the shared centre,
//! `ν = N − unknowns`. `four-point`: each alignment's misfit vector `R_j·t + p_j − q` in
//! the linear model `[R_j  −I]·[t; q] = −p_j`, with the 3×3 leverage block `H_jj`:
//! `F_j = (e_jᵀ(I − H_jj)⁻¹e_j / 3) / s_(j)²` on `3` and `ν − 3` degrees of freedom.
//!
//! **Where a line and where a group is named.** A group whose own fit leaves
//! `n_g − p_g ≤ 1` residual degrees of freedom (5 touches, free radius) cannot locate an
//! outlier: its residuals are one number times a fixed vector, so every touch has the same
//! `|t_i|`. Such a group is tested as a whole, `F = SSR_g / s_(g)²` on `1` and `ν − 1`
//! degrees of freedom with `s_(g)²` the other groups' pooled scatter, and the *group* is
//! named. Where the group's fit has `≥ 2` residual degrees of freedom (and always for
//! `joint`, whose pooled residuals share the group's unknowns with every other group), each
//! touch is tested and its *line* named.
//!
//! **The threshold.** Bonferroni over every test of the log: a test flags when its
//! `p < α/m`, `α` = [`OUTLIER_FALSE_ALARM_RATE`] (1 %) and `m` the number of tests (touches
//! and groups), so that a clean log raises any outlier warning with probability at most
//! 1 % (measured: `tests/outliers.rs`). Residuals below [`OUTLIER_FLOOR_M`] never flag
//! (round-off on noise-free data).

use super::calibrate::calibrate;
use super::{
    Calibration, CalibrationOptions, FittedGroup, MethodInput, MethodOutput, StylusCalibration,
    StylusInput,
};
use crate::error::Result;
use crate::math::Mat3;
use crate::touchlog::{TouchKind, TouchLog};
use nalgebra::{DMatrix, DMatrixView, DVector, DVectorView, DVectorViewMut, SMatrix};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Blocks scattered or tested by one task of [`Model::tests`].
const TEST_PIECE: usize = 1024;

/// The family-wise false-alarm rate of the outlier test: the probability that a clean log
/// raises any outlier warning (Bonferroni over every test of the log).
pub const OUTLIER_FALSE_ALARM_RATE: f64 = 0.01;
/// Residuals below this never count as outliers (metres; 1 µm), so that round-off on
/// noise-free data is not flagged.
pub const OUTLIER_FLOOR_M: f64 = 1e-6;

/// Where an outlier is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OutlierLocation {
    /// One touch (or alignment), located by its studentized residual.
    Touch {
        /// Its line in the file (0 when not from a file).
        line: u64,
        /// Its index into the log's touch arrays.
        row: usize,
    },
    /// Somewhere in a group whose own fit cannot locate it (`n − p ≤ 1`).
    Group {
        /// The residual degrees of freedom of the group's own fit.
        dof: usize,
    },
}

/// A touch or group the outlier test flags.
#[derive(Debug, Clone, PartialEq)]
pub struct Outlier {
    /// The stylus's name.
    pub stylus: String,
    /// The group's label.
    pub group: String,
    /// The line of the group's first touch.
    pub group_line: u64,
    /// The number of touches of the group.
    pub group_touches: usize,
    /// A touch or the group.
    pub location: OutlierLocation,
    /// The touch's residual (its misfit's length for `four-point`), or the group's rms,
    /// metres.
    pub residual: f64,
    /// The test statistic: `|t|` for a touch of a sphere method, `F` otherwise.
    pub statistic: f64,
    /// Whether [`Outlier::statistic`] is a `t` (else an `F`).
    pub is_t: bool,
    /// Its degrees of freedom (`t`: the second only; `F`: both).
    pub dof: (usize, usize),
    /// The critical value of the statistic at `α/m`.
    pub critical: f64,
    /// Its p-value.
    pub p_value: f64,
    /// The number of tests `m` in the log.
    pub tests: usize,
}

impl Outlier {
    /// The line of the touch, when the test located one.
    pub fn line(&self) -> Option<u64> {
        match self.location {
            OutlierLocation::Touch { line, .. } => Some(line),
            OutlierLocation::Group { .. } => None,
        }
    }
}

/// What `--robust` did: the touches its iteratively trimmed refit removed.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustRefit {
    /// The removed touches, in the order removed (each the worst of its refit).
    pub removed: Vec<Outlier>,
    /// Why it stopped, when not because no located outlier remained.
    pub stopped: Option<String>,
}

impl RobustRefit {
    /// The lines of the removed touches.
    pub fn removed_lines(&self) -> Vec<u64> {
        self.removed.iter().filter_map(Outlier::line).collect()
    }
}

/// One touch (or alignment) in the linearised fit; its residual components `e` (1, or 3
/// for an alignment) and their rows `J` of its block's Jacobian are in the block's flat
/// arrays ([`Block::e`], [`Block::j`]), so that a million touches do not make two million
/// small allocations.
struct Unit {
    stylus: usize,
    group: usize,
    row: usize,
    alive: bool,
}

/// Touches that share unknowns: one group's own sphere fit (`own_group`), or the whole
/// joint or four-point problem.
struct Block {
    own_group: bool,
    params: usize,
    /// Residual components of each touch (the same for every touch of a block).
    components: usize,
    units: Vec<Unit>,
    /// Each touch's `components × params` rows of `J`, column-major, touch after touch.
    jacobian: Vec<f64>,
    /// Each touch's `components` residuals, touch after touch.
    residuals: Vec<f64>,
    a_inv: Option<DMatrix<f64>>,
}

impl Block {
    fn new(
        own_group: bool,
        params: usize,
        components: usize,
        units: Vec<Unit>,
        jacobian: Vec<f64>,
        residuals: Vec<f64>,
    ) -> Self {
        let mut b = Block {
            own_group,
            params,
            components,
            units,
            jacobian,
            residuals,
            a_inv: None,
        };
        b.refresh();
        b
    }

    /// Touch `i`'s rows of `J`.
    fn j(&self, i: usize) -> DMatrixView<'_, f64> {
        let n = self.components * self.params;
        DMatrixView::from_slice(
            &self.jacobian[i * n..(i + 1) * n],
            self.components,
            self.params,
        )
    }

    /// Touch `i`'s residuals.
    fn e(&self, i: usize) -> DVectorView<'_, f64> {
        let r = self.components;
        DVectorView::from_slice(&self.residuals[i * r..(i + 1) * r], r)
    }

    /// The indices of the alive touches.
    fn alive(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.units.len()).filter(|&i| self.units[i].alive)
    }

    /// Residual components of the alive touches.
    fn components(&self) -> usize {
        self.alive().count() * self.components
    }

    /// `(JᵀJ)⁻¹` over the alive touches (`None` when singular).
    fn refresh(&mut self) {
        // A group's own fit (3 or 4 unknowns) in a fixed-size matrix: the same arithmetic
        // in the same order, without the allocations of a dynamic one.
        match self.params {
            3 => return self.a_inv = self.fixed_inverse::<3>(),
            4 => return self.a_inv = self.fixed_inverse::<4>(),
            _ => {}
        }
        let p = self.params;
        let mut a = DMatrix::<f64>::zeros(p, p);
        // JᵀJ by rank-one updates in place (no temporary per touch).
        for i in self.alive() {
            let j = self.j(i);
            for r in 0..j.nrows() {
                for c in 0..p {
                    let jc = j[(r, c)];
                    if jc == 0.0 {
                        continue;
                    }
                    for d in c..p {
                        a[(c, d)] += jc * j[(r, d)];
                    }
                }
            }
        }
        for c in 0..p {
            for d in 0..c {
                a[(c, d)] = a[(d, c)];
            }
        }
        self.a_inv = a.cholesky().map(|c| c.inverse());
    }

    /// [`Block::refresh`]'s `(JᵀJ)⁻¹` for `P = params` unknowns.
    fn fixed_inverse<const P: usize>(&self) -> Option<DMatrix<f64>> {
        let mut a = SMatrix::<f64, P, P>::zeros();
        for i in self.alive() {
            let j = self.j(i);
            for r in 0..j.nrows() {
                for c in 0..P {
                    let jc = j[(r, c)];
                    if jc == 0.0 {
                        continue;
                    }
                    for d in c..P {
                        a[(c, d)] += jc * j[(r, d)];
                    }
                }
            }
        }
        for c in 0..P {
            for d in 0..c {
                a[(c, d)] = a[(d, c)];
            }
        }
        a.cholesky()
            .map(|c| DMatrix::from_column_slice(P, P, c.inverse().as_slice()))
    }

    /// Removes touch `i` and refits the rest by one Gauss–Newton step of the linearised
    /// problem (exact for a linear one): `δ = −(JᵀJ)⁻¹Jᵀe`, `e ← e + J·δ`.
    fn delete(&mut self, i: usize) {
        self.units[i].alive = false;
        self.refresh();
        let Some(a_inv) = &self.a_inv else { return };
        let mut g = DVector::<f64>::zeros(self.params);
        for k in self.alive() {
            g += self.j(k).transpose() * self.e(k);
        }
        let delta = -(a_inv * g);
        let alive: Vec<usize> = self.alive().collect();
        let r = self.components;
        for k in alive {
            let step = self.j(k) * &delta;
            let mut e = DVectorViewMut::from_slice(&mut self.residuals[k * r..(k + 1) * r], r);
            e += step;
        }
    }
}

/// `eᵀ(I − J·A⁻¹·Jᵀ)⁻¹e` of touch `i` of block `b` (its squared studentized residual
/// times the noise variance), or `None` when the touch alone determines an unknown (no
/// residual to test: an eigenvalue of `I − J·A⁻¹·Jᵀ` below 1e-9). A single residual
/// (every sphere touch) takes the scalar path `e²/(1 − h)`, `h = j·A⁻¹·jᵀ` its leverage,
/// without allocating.
fn studentized_square(b: &Block, i: usize, a_inv: &DMatrix<f64>) -> Option<f64> {
    let (j, e) = (b.j(i), b.e(i));
    if e.len() == 1 {
        let p = a_inv.nrows();
        let mut h = 0.0;
        for c in 0..p {
            let jc = j[(0, c)];
            if jc == 0.0 {
                continue;
            }
            let mut row = 0.0;
            for d in 0..p {
                row += a_inv[(c, d)] * j[(0, d)];
            }
            h += jc * row;
        }
        let m = 1.0 - h;
        return (m >= 1e-9).then(|| e[0] * e[0] / m);
    }
    let r = e.len();
    let m = DMatrix::<f64>::identity(r, r) - j * a_inv * j.transpose();
    if m.clone().symmetric_eigenvalues().min() < 1e-9 {
        return None;
    }
    let m = m.cholesky()?;
    Some(e.dot(&m.solve(&e)))
}

/// One test before the threshold is known.
struct Test {
    stylus: usize,
    group: usize,
    location: OutlierLocation,
    residual: f64,
    statistic: f64,
    is_t: bool,
    dof: (usize, usize),
    p_value: f64,
    /// `(block, unit)` of a located touch.
    unit: Option<(usize, usize)>,
}

/// Blocks whose scatter is pooled: one stylus of a two-step method or `four-point`, or
/// every stylus of `joint`.
struct Model<'a> {
    blocks: Blocks<'a>,
}

/// A model's blocks: stored (`joint`, `four-point`: one block), or, for the two-step
/// methods' one small block per group (200,000 of them in a million-touch log), made from
/// the group fits whenever needed, only the blocks a deletion changed kept.
enum Blocks<'a> {
    Stored(Vec<Block>),
    Groups {
        log: &'a TouchLog,
        stylus: usize,
        fits: &'a [FittedGroup<'a>],
        changed: BTreeMap<usize, Block>,
    },
}

impl Model<'_> {
    /// The number of blocks.
    fn len(&self) -> usize {
        match &self.blocks {
            Blocks::Stored(blocks) => blocks.len(),
            Blocks::Groups { fits, .. } => fits.len(),
        }
    }

    /// `f` of block `bi`.
    fn with_block<R>(&self, bi: usize, f: impl FnOnce(&Block) -> R) -> R {
        match &self.blocks {
            Blocks::Stored(blocks) => f(&blocks[bi]),
            Blocks::Groups {
                log,
                stylus,
                fits,
                changed,
            } => match changed.get(&bi) {
                Some(b) => f(b),
                None => f(&group_block(log, *stylus, bi, &fits[bi])),
            },
        }
    }

    /// Appends the squared residuals of block `bi`'s alive touches to `terms` (in touch
    /// order: the model's scatter is their sum in block order) and returns its residual
    /// degrees of freedom.
    fn scatter_terms(&self, bi: usize, terms: &mut Vec<f64>) -> usize {
        if let Blocks::Groups {
            log, fits, changed, ..
        } = &self.blocks
        {
            if !changed.contains_key(&bi) {
                // A group as fitted: its residuals without its leverages.
                let f = &fits[bi];
                for p in log.group_positions(f.group) {
                    let e = f.fit.sphere.residual(p);
                    terms.push(e * e);
                }
                return f.group.len().saturating_sub(f.fit.parameters());
            }
        }
        self.with_block(bi, |b| {
            for i in b.alive() {
                terms.push(b.e(i).norm_squared());
            }
            b.components().saturating_sub(b.params)
        })
    }

    /// Removes touch `ui` of block `bi` ([`Block::delete`]).
    fn delete(&mut self, bi: usize, ui: usize) {
        match &mut self.blocks {
            Blocks::Stored(blocks) => blocks[bi].delete(ui),
            Blocks::Groups {
                log,
                stylus,
                fits,
                changed,
            } => changed
                .entry(bi)
                .or_insert_with(|| group_block(log, *stylus, bi, &fits[bi]))
                .delete(ui),
        }
    }

    /// Every test of the model as its touches stand (see the module documentation): how
    /// many there are, and those `keep` accepts, in block and touch order. Only a
    /// statistic beyond the critical value at `level` gets its exact p-value (the
    /// incomplete beta function is the costly part on a big log); the others get 1.
    ///
    /// The blocks are scattered and tested in pieces on the rayon pool; the scatter is
    /// summed in block order and the tests kept in order, so that the result is the same
    /// on any number of threads.
    fn tests(&self, level: f64, keep: &(dyn Fn(&Test) -> bool + Sync)) -> (usize, Vec<Test>) {
        let pieces: Vec<usize> = (0..self.len()).step_by(TEST_PIECE).collect();
        let piece = |a: usize| a..(a + TEST_PIECE).min(self.len());
        let scatter: Vec<(Vec<f64>, usize)> = pieces
            .par_iter()
            .map(|&a| {
                let mut terms = Vec::new();
                let nu = piece(a).map(|bi| self.scatter_terms(bi, &mut terms)).sum();
                (terms, nu)
            })
            .collect();
        let mut ssr = 0.0;
        let mut nu = 0usize;
        for (terms, n) in scatter {
            for t in terms {
                ssr += t;
            }
            nu += n;
        }
        if let Blocks::Stored(blocks) = &self.blocks {
            if let [b] = blocks.as_slice() {
                if b.units.len() > 2 * TOUCH_PIECE {
                    if let Some(tested) = one_block_tests(b, ssr, nu, level, keep) {
                        return tested;
                    }
                }
            }
        }
        let tested: Vec<(usize, Vec<Test>)> = pieces
            .par_iter()
            .map(|&a| {
                let mut p_values = PValues::new(level);
                let mut p_value = |f: f64, d1: usize, d2: usize| p_values.get(f, d1, d2);
                let mut count = 0usize;
                let mut kept = Vec::new();
                let mut sink = |t: Test| {
                    count += 1;
                    if keep(&t) {
                        kept.push(t);
                    }
                };
                for bi in piece(a) {
                    self.with_block(bi, |b| block_tests(b, bi, ssr, nu, &mut p_value, &mut sink));
                }
                (count, kept)
            })
            .collect();
        let count = tested.iter().map(|(c, _)| c).sum();
        (
            count,
            tested.into_iter().flat_map(|(_, kept)| kept).collect(),
        )
    }

    /// The alive touches.
    fn touches(&self) -> usize {
        match &self.blocks {
            Blocks::Stored(blocks) => blocks.iter().map(|b| b.alive().count()).sum(),
            Blocks::Groups { fits, changed, .. } => fits
                .iter()
                .enumerate()
                .map(|(bi, f)| {
                    changed
                        .get(&bi)
                        .map_or(f.group.len(), |b| b.alive().count())
                })
                .sum(),
        }
    }
}

/// The p-values of [`Model::tests`] at a level, with the critical values found so far.
struct PValues {
    level: f64,
    critical: Vec<((usize, usize), f64)>,
}

impl PValues {
    fn new(level: f64) -> Self {
        PValues {
            level,
            critical: Vec::new(),
        }
    }

    /// `P(F > f)` for `F(d1, d2)` when `f` is beyond the critical value at the level, else 1.
    fn get(&mut self, f: f64, d1: usize, d2: usize) -> f64 {
        let crit = match self.critical.iter().find(|(d, _)| *d == (d1, d2)) {
            Some((_, c)) => *c,
            None => {
                let c = if self.level > 0.0 {
                    crate::stats::f_quantile(1.0 - self.level, d1 as f64, d2 as f64)
                } else {
                    f64::INFINITY
                };
                self.critical.push(((d1, d2), c));
                c
            }
        };
        // Slightly inside the critical value, so that the bisection's tolerance never
        // hides a p-value just below the level.
        if f >= crit * (1.0 - 1e-9) {
            f_upper_tail(f, d1, d2)
        } else {
            1.0
        }
    }
}

/// The tests of block `bi` given the model's pooled `ssr` and `nu` (see [`Model::tests`]).
fn block_tests(
    b: &Block,
    bi: usize,
    ssr: f64,
    nu: usize,
    p_value: &mut dyn FnMut(f64, usize, usize) -> f64,
    sink: &mut dyn FnMut(Test),
) {
    let dof_b = b.components().saturating_sub(b.params);
    let Some(first) = b.alive().next().map(|i| &b.units[i]) else {
        return;
    };
    if b.own_group && dof_b == 1 && nu >= 2 {
        // One residual dof: every touch has the same |t|; test the group.
        let ssr_b: f64 = b.alive().map(|i| b.e(i).norm_squared()).sum();
        let others = (ssr - ssr_b).max(0.0) / (nu - 1) as f64;
        let f = if others > 0.0 {
            ssr_b / others
        } else {
            f64::INFINITY
        };
        sink(Test {
            stylus: first.stylus,
            group: first.group,
            location: OutlierLocation::Group { dof: 1 },
            residual: (ssr_b / b.alive().count() as f64).sqrt(),
            statistic: f,
            is_t: false,
            dof: (1, nu - 1),
            p_value: p_value(f, 1, nu - 1),
            unit: None,
        });
        return;
    }
    if b.own_group && dof_b < 2 {
        return;
    }
    let Some(a_inv) = &b.a_inv else { return };
    for ui in b.alive() {
        if let Some(t) = touch_test(b, bi, ui, a_inv, ssr, nu, p_value) {
            sink(t);
        }
    }
}

/// The test of touch `ui` of block `bi` (see [`block_tests`]); `None` when it has none.
fn touch_test(
    b: &Block,
    bi: usize,
    ui: usize,
    a_inv: &DMatrix<f64>,
    ssr: f64,
    nu: usize,
    p_value: &mut dyn FnMut(f64, usize, usize) -> f64,
) -> Option<Test> {
    let u = &b.units[ui];
    let r = b.components;
    if nu <= r {
        return None;
    }
    let q = studentized_square(b, ui, a_inv)?;
    let s2 = (ssr - q).max(0.0) / (nu - r) as f64;
    let f = if s2 > 0.0 {
        q / r as f64 / s2
    } else {
        f64::INFINITY
    };
    Some(Test {
        stylus: u.stylus,
        group: u.group,
        location: OutlierLocation::Touch {
            line: 0,
            row: u.row,
        },
        residual: b.e(ui).norm(),
        statistic: if r == 1 { f.sqrt() } else { f },
        is_t: r == 1,
        dof: (r, nu - r),
        p_value: p_value(f, r, nu - r),
        unit: Some((bi, ui)),
    })
}

/// Touches of one block tested by one task of [`one_block_tests`].
const TOUCH_PIECE: usize = 4096;

/// [`Model::tests`] of a model that is one block of many touches (`joint`: every touch
/// in one fit): its touches tested in pieces on the rayon pool, kept in touch order (each
/// test on its own: the same on any number of threads). `None` for a block whose tests
/// are not per touch.
fn one_block_tests(
    b: &Block,
    ssr: f64,
    nu: usize,
    level: f64,
    keep: &(dyn Fn(&Test) -> bool + Sync),
) -> Option<(usize, Vec<Test>)> {
    if b.own_group {
        return None;
    }
    let Some(a_inv) = &b.a_inv else {
        return Some((0, Vec::new()));
    };
    let alive: Vec<usize> = b.alive().collect();
    let tested: Vec<(usize, Vec<Test>)> = alive
        .par_chunks(TOUCH_PIECE)
        .map(|piece| {
            let mut p_values = PValues::new(level);
            let mut p_value = |f: f64, d1: usize, d2: usize| p_values.get(f, d1, d2);
            let mut count = 0usize;
            let mut kept = Vec::new();
            for &ui in piece {
                if let Some(t) = touch_test(b, 0, ui, a_inv, ssr, nu, &mut p_value) {
                    count += 1;
                    if keep(&t) {
                        kept.push(t);
                    }
                }
            }
            (count, kept)
        })
        .collect();
    let count = tested.iter().map(|(c, _)| c).sum();
    Some((
        count,
        tested.into_iter().flat_map(|(_, kept)| kept).collect(),
    ))
}

/// Runs the outlier test on a method's output (see the module documentation), with
/// sequential identification: while the test locates more than one touch of a model, the
/// worst (smallest p-value) is named, removed from the linearised fit (one Gauss–Newton
/// step of the rest), and the rest tested again, at most a tenth of the model's touches.
/// One gross outlier pulls a small fit toward itself and makes its neighbours' residuals
/// too large for the noise as well ("swamping"); named from one pass they would be false
/// alarms. The threshold stays that of the first pass (`α/m`).
pub fn detect(input: &MethodInput<'_>, output: &MethodOutput) -> Vec<Outlier> {
    let log = input.log;
    let mut models = Vec::new();
    if !output.shared_station_centers.is_empty() {
        models.extend(joint_model(
            input,
            &output.styli,
            &output.shared_station_centers,
        ));
    } else {
        for (k, s) in input.styli.iter().enumerate() {
            let Some(result) = output.styli.get(k) else {
                continue;
            };
            models.push(if s.fits.is_empty() {
                four_point_model(log, k, s, result)
            } else {
                group_fit_model(log, k, s)
            });
        }
    }
    // Counted, not collected: a big log has a test per touch.
    let m: usize = models
        .iter()
        .map(|model| model.tests(0.0, &|_| false).0)
        .sum();
    let level = OUTLIER_FALSE_ALARM_RATE / m.max(1) as f64;
    let flags = |t: &Test| t.p_value < level && t.residual > OUTLIER_FLOOR_M;
    let mut found = Vec::new();
    for mut model in models {
        let cap = model.touches() / 10;
        let mut removed = 0;
        loop {
            let (_, mut flagged) = model.tests(level, &flags);
            let worst = flagged
                .iter()
                .enumerate()
                .filter(|(_, t)| t.unit.is_some())
                .min_by(|a, b| a.1.p_value.total_cmp(&b.1.p_value))
                .map(|(i, _)| i);
            let located = flagged.iter().filter(|t| t.unit.is_some()).count();
            let Some(worst) = worst.filter(|_| located >= 2 && removed < cap) else {
                found.append(&mut flagged);
                break;
            };
            let t = flagged.swap_remove(worst);
            if let Some((bi, ui)) = t.unit {
                model.delete(bi, ui);
            }
            removed += 1;
            found.push(t);
        }
    }
    found
        .into_iter()
        .map(|t| {
            let s = &input.styli[t.stylus];
            let g = s.groups[t.group];
            let f = crate::stats::f_quantile(1.0 - level, t.dof.0 as f64, t.dof.1 as f64);
            let location = match t.location {
                OutlierLocation::Touch { row, .. } => OutlierLocation::Touch {
                    line: log.lines.get(row).copied().unwrap_or(0),
                    row,
                },
                group => group,
            };
            Outlier {
                stylus: log.styli[s.index].name.clone(),
                group: g.label.clone(),
                group_line: log.group_line(g),
                group_touches: g.len(),
                location,
                residual: t.residual,
                statistic: t.statistic,
                is_t: t.is_t,
                dof: t.dof,
                critical: if t.is_t { f.sqrt() } else { f },
                p_value: t.p_value,
                tests: m,
            }
        })
        .collect()
}

/// The located outlier with the smallest p-value among those `keep` accepts, with its row.
fn worst_touch(outliers: &[Outlier], keep: impl Fn(usize) -> bool) -> Option<(&Outlier, usize)> {
    outliers
        .iter()
        .filter_map(|o| match o.location {
            OutlierLocation::Touch { row, .. } => Some((o, row)),
            OutlierLocation::Group { .. } => None,
        })
        .filter(|(_, row)| keep(*row))
        .min_by(|a, b| a.0.p_value.total_cmp(&b.0.p_value))
}

/// `P(F > f)` for `F(d1, d2)`.
fn f_upper_tail(f: f64, d1: usize, d2: usize) -> f64 {
    if f.is_nan() || f <= 0.0 {
        return 1.0;
    }
    let (d1, d2) = (d1 as f64, d2 as f64);
    crate::stats::incomplete_beta(d2 / (d2 + d1 * f), d2 / 2.0, d1 / 2.0)
}

/// Two-step methods: each group's own sphere fit is a block, rows `[u_iᵀ, −1]` (`[u_iᵀ]`
/// with a known radius), residuals about the fitted sphere.
fn group_fit_model<'a>(log: &'a TouchLog, k: usize, s: &'a StylusInput<'a>) -> Model<'a> {
    Model {
        blocks: Blocks::Groups {
            log,
            stylus: k,
            fits: &s.fits,
            changed: BTreeMap::new(),
        },
    }
}

/// The block of group `gi` (fit `f`) of stylus `k` as fitted: rows `[u_iᵀ, −1]`
/// (`[u_iᵀ]` with a known radius), residuals about the fitted sphere.
fn group_block(log: &TouchLog, k: usize, gi: usize, f: &FittedGroup<'_>) -> Block {
    let sphere = &f.fit.sphere;
    let params = f.fit.parameters();
    let n = f.group.len();
    let mut units = Vec::with_capacity(n);
    let mut jacobian = Vec::with_capacity(n * params);
    let mut residuals = Vec::with_capacity(n);
    for i in f.group.start..f.group.end {
        let p = log.positions[i];
        let u = (p - sphere.center).normalize();
        jacobian.extend([-u[0], -u[1], -u[2]]);
        if params == 4 {
            jacobian.push(-1.0);
        }
        residuals.push(sphere.residual(&p));
        units.push(Unit {
            stylus: k,
            group: gi,
            row: i,
            alive: true,
        });
    }
    Block::new(true, params, 1, units, jacobian, residuals)
}

/// `joint`: one block over every stylus, rows `[−u_jᵀ | (R_jᵀu_j)ᵀ, −1]` for the shared
/// centre and stylus `k`'s TCP and `ρ_k` (`ρ_k` a column exactly when `joint` estimated
/// it: [`super::RadiusEstimate::free`]).
fn joint_model(
    input: &MethodInput<'_>,
    results: &[StylusCalibration],
    centers: &[super::StationPoint],
) -> Option<Model<'static>> {
    let log = input.log;
    let mut offsets = Vec::with_capacity(input.styli.len());
    // The centres first (3 each), then per stylus its TCP and free ρ.
    let mut params = 3 * centers.len();
    let radii_known = centers
        .iter()
        .all(|c| log.sphere_radius_of(c.station).is_some());
    if results.len() != input.styli.len() {
        return None;
    }
    for (s, r) in input.styli.iter().zip(results) {
        let rho_free = r
            .radius
            .map_or(!radii_known || s.known_rho(log).is_none(), |e| e.free);
        offsets.push((params, rho_free));
        params += 3 + usize::from(rho_free);
    }
    // δ_s as the joint method has it: the stated radius differences from the first
    // station.
    let offset_of = |station: usize| match (
        log.sphere_radius_of(station),
        centers
            .first()
            .and_then(|c| log.sphere_radius_of(c.station)),
    ) {
        (Some(r), Some(r0)) if radii_known => r - r0,
        _ => 0.0,
    };
    let mut units = Vec::new();
    let mut jacobian = Vec::new();
    let mut residuals = Vec::new();
    for (k, s) in input.styli.iter().enumerate() {
        let (off, rho_free) = offsets[k];
        let r = results.get(k)?;
        let rho = r.rho?;
        for (gi, f) in s.fits.iter().enumerate() {
            let a_station = centers.iter().position(|c| c.station == f.group.station)?;
            let center = centers[a_station].point;
            let rho = rho + offset_of(f.group.station);
            for i in f.group.start..f.group.end {
                let d = log.rotations[i] * r.tcp + log.positions[i] - center;
                let u = d.normalize();
                let dt = log.rotations[i].transpose() * u;
                let at = jacobian.len();
                jacobian.resize(at + params, 0.0);
                let j = &mut jacobian[at..];
                for a in 0..3 {
                    j[3 * a_station + a] = -u[a];
                    j[off + a] = dt[a];
                }
                if rho_free {
                    j[off + 3] = -1.0;
                }
                residuals.push(d.norm() - rho);
                units.push(Unit {
                    stylus: k,
                    group: gi,
                    row: i,
                    alive: true,
                });
            }
        }
    }
    Some(Model {
        blocks: Blocks::Stored(vec![Block::new(
            false, params, 1, units, jacobian, residuals,
        )]),
    })
}

/// `four-point`: the linear model `[R_j  −I]·[t; q] = −p_j`, one block, each alignment a
/// 3-component residual `R_j·t + p_j − q`.
fn four_point_model(
    log: &TouchLog,
    k: usize,
    s: &StylusInput<'_>,
    result: &StylusCalibration,
) -> Model<'static> {
    let mut units = Vec::new();
    let mut jacobian = Vec::new();
    let mut residuals = Vec::new();
    for (gi, g) in s.groups.iter().enumerate() {
        for i in g.start..g.end {
            let mut j = DMatrix::zeros(3, 6);
            j.view_mut((0, 0), (3, 3)).copy_from(&log.rotations[i]);
            j.view_mut((0, 3), (3, 3)).copy_from(&(-Mat3::identity()));
            let e = log.rotations[i] * result.tcp + log.positions[i] - result.reference_point;
            jacobian.extend_from_slice(j.as_slice());
            residuals.extend_from_slice(e.as_slice());
            units.push(Unit {
                stylus: k,
                group: gi,
                row: i,
                alive: true,
            });
        }
    }
    Model {
        blocks: Blocks::Stored(vec![Block::new(false, 6, 3, units, jacobian, residuals)]),
    }
}

/// One warning per outlier: the line where the test locates it, else the group.
pub fn outlier_warnings(outliers: &[Outlier], warnings: &mut super::warnings::Warnings) {
    for o in outliers {
        let test = if o.is_t {
            format!(
                "studentized residual |t| = {:.1} > {:.1} (t on {} degrees of freedom, p = {:.1e})",
                o.statistic, o.critical, o.dof.1, o.p_value
            )
        } else {
            format!(
                "F = {:.1} > {:.1} on {} and {} degrees of freedom, p = {:.1e}",
                o.statistic, o.critical, o.dof.0, o.dof.1, o.p_value
            )
        };
        let rate = format!(
            "{} % false-alarm rate per log over {} tests",
            OUTLIER_FALSE_ALARM_RATE * 100.0,
            o.tests
        );
        let message = match o.location {
            OutlierLocation::Touch { line, .. } => format!(
                "stylus `{}`: touch at line {line} (group `{}`) is an outlier: residual {:.4} mm, {test}, at a {rate}; check it, drop it with `--exclude {line}`, or refit with `--robust`",
                o.stylus,
                o.group,
                o.residual * 1e3,
            ),
            OutlierLocation::Group { dof } => format!(
                "stylus `{}`: group `{}` (line {}) holds an outlier: its touches' rms {:.4} mm against the other groups' scatter, {test}, at a {rate}; with {} touches its own fit leaves {dof} residual degree of freedom, so no touch of it can be located: check its touches, drop them with `--exclude`, or calibrate with `joint`, whose pooled residuals can locate it",
                o.stylus,
                o.group,
                o.group_line,
                o.residual * 1e3,
                o.group_touches,
            ),
        };
        warnings.push(&format!("outlier {}", o.stylus), message);
    }
}

/// `--robust`: an iteratively trimmed refit. While the outlier test locates a touch, the
/// worst one (smallest p-value) is removed and the log recalibrated, at most a tenth of the
/// method's touches, never leaving a sphere group below the 4 touches a sphere fit needs. Trimming rather than Huber weights: a clean log's result is then exactly the
/// plain one (no touch passes the test at its 1 % family-wise rate, so nothing is removed),
/// the covariance stays the ordinary least-squares one of the kept touches, and what was
/// removed is a list of lines the user can check and reproduce with `--exclude`. A group
/// whose fit cannot locate its outlier is left alone (its warning stays).
///
/// # Errors
/// The errors of the first calibration; a later refit's error stops the trimming (the
/// last good result is returned, saying why).
pub fn robust_refit(log: &TouchLog, options: &CalibrationOptions) -> Result<Calibration> {
    let plain = CalibrationOptions {
        robust: false,
        ..*options
    };
    let kind = options.method.touch_kind();
    let touches: usize = log
        .groups
        .iter()
        .filter(|g| g.kind == kind)
        .map(|g| g.len())
        .sum();
    let cap = touches / 10;
    let mut current = log.clone();
    let mut result = calibrate(&current, &plain)?;
    let mut removed = Vec::new();
    let mut stopped = None;
    loop {
        let worst = worst_touch(&result.outliers, |row| {
            kind == TouchKind::Point
                || current
                    .groups
                    .iter()
                    .find(|g| (g.start..g.end).contains(&row))
                    .is_some_and(|g| g.len() > 4)
        });
        let Some((outlier, row)) = worst else { break };
        if removed.len() >= cap {
            stopped = Some(format!(
                "it removes at most a tenth of the {touches} touches ({cap})"
            ));
            break;
        }
        let outlier = outlier.clone();
        let trimmed = current.without_rows(&[row]);
        match calibrate(&trimmed, &plain) {
            Ok(r) => {
                removed.push(outlier);
                current = trimmed;
                result = r;
            }
            Err(e) => {
                stopped = Some(format!(
                    "removing line {} fails the refit ({e})",
                    outlier.line().unwrap_or(0)
                ));
                break;
            }
        }
    }
    let refit = RobustRefit { removed, stopped };
    result.warnings.push(robust_warning(&refit, touches));
    result.robust = Some(refit);
    Ok(result)
}

fn robust_warning(refit: &RobustRefit, touches: usize) -> String {
    let stopped = refit
        .stopped
        .as_ref()
        .map_or(String::new(), |s| format!("; it stopped because {s}"));
    if refit.removed.is_empty() {
        return format!(
            "robust refit (iteratively trimmed): no touch removed, the result is the ordinary fit of all {touches} touches{stopped}"
        );
    }
    let lines: Vec<String> = refit
        .removed
        .iter()
        .map(|o| {
            format!(
                "line {} (stylus `{}`, group `{}`, residual {:.4} mm, p = {:.1e})",
                o.line().unwrap_or(0),
                o.stylus,
                o.group,
                o.residual * 1e3,
                o.p_value
            )
        })
        .collect();
    format!(
        "robust refit (iteratively trimmed): removed {} of {touches} touches, worst first: {}; the result is the fit of the rest{stopped}",
        refit.removed.len(),
        lines.join(", ")
    )
}
