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
    Calibration, CalibrationOptions, MethodInput, MethodOutput, RadiusMode, StylusCalibration,
    StylusInput,
};
use crate::error::Result;
use crate::math::{Mat3, Mat4, Mat6, Vec3, Vec4};
use crate::touchlog::{TouchKind, TouchLog};
use nalgebra::{DMatrix, DVector, Matrix3x6};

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
}

/// Runs the outlier test on a method's output (see the module documentation).
pub fn detect(input: &MethodInput<'_>, output: &MethodOutput) -> Vec<Outlier> {
    let log = input.log;
    let mut tests = Vec::new();
    for (k, s) in input.styli.iter().enumerate() {
        let Some(result) = output.styli.get(k) else {
            continue;
        };
        if s.fits.is_empty() {
            four_point_tests(log, k, s, result, &mut tests);
        } else if output.shared_sphere_center.is_none() {
            group_fit_tests(log, k, s, &mut tests);
        }
    }
    if let Some(center) = output.shared_sphere_center {
        joint_tests(input, &output.styli, &center, &mut tests);
    }
    let m = tests.len();
    let level = OUTLIER_FALSE_ALARM_RATE / m.max(1) as f64;
    tests
        .into_iter()
        .filter(|t| t.p_value < level && t.residual > OUTLIER_FLOOR_M)
        .map(|t| {
            let s = &input.styli[t.stylus];
            let g = s.groups[t.group];
            let f = crate::stats::f_quantile(1.0 - level, t.dof.0 as f64, t.dof.1 as f64);
            Outlier {
                stylus: log.styli[s.index].name.clone(),
                group: g.label.clone(),
                group_line: log.group_line(g),
                group_touches: g.len(),
                location: t.location,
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

/// Sequential identification: when the test locates more than one touch, the worst
/// (smallest p-value) is named and the rest are the outliers of the log recalibrated
/// without it, and so on. One gross outlier pulls a small fit toward itself and makes its
/// neighbours' residuals too large for the noise as well ("swamping"); named from one pass
/// they would be false alarms, after the worst is removed they are not. `first` is
/// [`detect`]'s single pass on `log`; a refit that fails keeps it.
pub fn confirm(log: &TouchLog, options: &CalibrationOptions, first: Vec<Outlier>) -> Vec<Outlier> {
    let located = first.iter().filter(|o| o.line().is_some()).count();
    if located < 2 {
        return first;
    }
    let Some((worst, row)) = worst_touch(&first, |_| true) else {
        return first;
    };
    let plain = CalibrationOptions {
        robust: false,
        ..*options
    };
    let Ok(rest) = calibrate(&log.without_rows(&[row]), &plain) else {
        return first;
    };
    let mut out = vec![worst.clone()];
    out.extend(rest.outliers.into_iter().map(|mut o| {
        if let OutlierLocation::Touch { row: r, .. } = &mut o.location {
            *r += usize::from(*r >= row);
        }
        o
    }));
    out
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
    if f.is_nan() {
        return 1.0;
    }
    if f <= 0.0 {
        return 1.0;
    }
    let (d1, d2) = (d1 as f64, d2 as f64);
    crate::stats::incomplete_beta(d2 / (d2 + d1 * f), d2 / 2.0, d1 / 2.0)
}

/// The externally studentized residual test of one touch: `(|t|, p)` on `ν − 1`
/// degrees of freedom, or `None` when the touch alone determines a parameter.
fn t_test(e: f64, h: f64, ssr: f64, nu: usize) -> Option<(f64, f64)> {
    let one_minus_h = 1.0 - h;
    if nu < 2 || one_minus_h < 1e-9 {
        return None;
    }
    let q = e * e / one_minus_h;
    let s2 = (ssr - q).max(0.0) / (nu - 1) as f64;
    let t2 = if s2 > 0.0 { q / s2 } else { f64::INFINITY };
    Some((t2.sqrt(), f_upper_tail(t2, 1, nu - 1)))
}

/// Two-step methods: every group's own sphere fit (see the module documentation).
fn group_fit_tests(log: &TouchLog, k: usize, s: &StylusInput<'_>, tests: &mut Vec<Test>) {
    let mut ssr = 0.0;
    let mut nu = 0usize;
    for f in &s.fits {
        ssr += f
            .fit
            .sphere
            .residuals(log.group_positions(f.group))
            .map(|e| e * e)
            .sum::<f64>();
        nu += f.group.len().saturating_sub(f.fit.parameters());
    }
    if nu < 2 {
        return;
    }
    for (gi, f) in s.fits.iter().enumerate() {
        let points = log.group_positions(f.group);
        let sphere = &f.fit.sphere;
        let dof_g = f.group.len().saturating_sub(f.fit.parameters());
        if dof_g == 0 {
            continue;
        }
        let residuals: Vec<f64> = sphere.residuals(points).collect();
        let ssr_g: f64 = residuals.iter().map(|e| e * e).sum();
        if dof_g == 1 {
            let others = (ssr - ssr_g).max(0.0) / (nu - 1) as f64;
            let f_stat = if others > 0.0 {
                ssr_g / others
            } else {
                f64::INFINITY
            };
            tests.push(Test {
                stylus: k,
                group: gi,
                location: OutlierLocation::Group { dof: dof_g },
                residual: (ssr_g / points.len() as f64).sqrt(),
                statistic: f_stat,
                is_t: false,
                dof: (1, nu - 1),
                p_value: f_upper_tail(f_stat, 1, nu - 1),
            });
            continue;
        }
        let free = if f.fit.free_radius { 1.0 } else { 0.0 };
        let rows: Vec<Vec4> = points
            .iter()
            .map(|p| {
                let u = (p - sphere.center).normalize();
                Vec4::new(u.x, u.y, u.z, free)
            })
            .collect();
        let mut a: Mat4 = rows.iter().map(|r| r * r.transpose()).sum();
        if !f.fit.free_radius {
            a[(3, 3)] = 1.0;
        }
        let Some(a_inv) = a.cholesky().map(|c| c.inverse()) else {
            continue;
        };
        for (j, (row, e)) in rows.iter().zip(&residuals).enumerate() {
            let h = row.dot(&(a_inv * row));
            if let Some((t, p)) = t_test(*e, h, ssr, nu) {
                let i = f.group.start + j;
                tests.push(Test {
                    stylus: k,
                    group: gi,
                    location: OutlierLocation::Touch {
                        line: log.lines[i],
                        row: i,
                    },
                    residual: e.abs(),
                    statistic: t,
                    is_t: true,
                    dof: (1, nu - 1),
                    p_value: p,
                });
            }
        }
    }
}

/// `joint`: the pooled residuals of the one problem over every stylus, with the leverages
/// of its Jacobian (`ρ_k` estimated exactly when `joint` estimates it: `--free-radius` or
/// an unknown radius).
fn joint_tests(
    input: &MethodInput<'_>,
    results: &[StylusCalibration],
    center: &Vec3,
    tests: &mut Vec<Test>,
) {
    let log = input.log;
    let free = input.options.radius == RadiusMode::Free;
    // Column layout: the centre, then per stylus its TCP and (when free) its ρ.
    let mut offsets = Vec::with_capacity(input.styli.len());
    let mut unknowns = 3;
    for s in &input.styli {
        let rho_free = free || s.known_rho(log).is_none();
        offsets.push((unknowns, rho_free));
        unknowns += 3 + usize::from(rho_free);
    }
    let mut rows: Vec<(usize, usize, usize, DVector<f64>, f64)> = Vec::new();
    for (k, s) in input.styli.iter().enumerate() {
        let (Some(r), (off, rho_free)) = (results.get(k), offsets[k]) else {
            return;
        };
        let Some(rho) = r.rho else { return };
        for (gi, f) in s.fits.iter().enumerate() {
            for i in f.group.start..f.group.end {
                let d = log.rotations[i] * r.tcp + log.positions[i] - center;
                let u = d.normalize();
                let dt = log.rotations[i].transpose() * u;
                let mut row = DVector::zeros(unknowns);
                for a in 0..3 {
                    row[a] = -u[a];
                    row[off + a] = dt[a];
                }
                if rho_free {
                    row[off + 3] = -1.0;
                }
                rows.push((k, gi, i, row, d.norm() - rho));
            }
        }
    }
    let n = rows.len();
    if n < unknowns + 2 {
        return;
    }
    let nu = n - unknowns;
    let mut a = DMatrix::<f64>::zeros(unknowns, unknowns);
    for (.., row, _) in &rows {
        a += row * row.transpose();
    }
    let Some(a_inv) = a.cholesky().map(|c| c.inverse()) else {
        return;
    };
    let ssr: f64 = rows.iter().map(|r| r.4 * r.4).sum();
    for (k, gi, i, row, e) in &rows {
        let h = row.dot(&(&a_inv * row));
        if let Some((t, p)) = t_test(*e, h, ssr, nu) {
            tests.push(Test {
                stylus: *k,
                group: *gi,
                location: OutlierLocation::Touch {
                    line: log.lines[*i],
                    row: *i,
                },
                residual: e.abs(),
                statistic: t,
                is_t: true,
                dof: (1, nu - 1),
                p_value: p,
            });
        }
    }
}

/// `four-point`: the linear model `[R_j  −I]·[t; q] = −p_j` with 3×3 leverage blocks.
fn four_point_tests(
    log: &TouchLog,
    k: usize,
    s: &StylusInput<'_>,
    result: &StylusCalibration,
    tests: &mut Vec<Test>,
) {
    let rows: Vec<(usize, usize)> = s
        .groups
        .iter()
        .enumerate()
        .flat_map(|(gi, g)| (g.start..g.end).map(move |i| (gi, i)))
        .collect();
    let nu = (3 * rows.len()).saturating_sub(6);
    if nu < 4 {
        return;
    }
    let jacobian = |i: usize| {
        let mut j = Matrix3x6::<f64>::zeros();
        j.fixed_view_mut::<3, 3>(0, 0).copy_from(&log.rotations[i]);
        j.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-Mat3::identity()));
        j
    };
    let a: Mat6 = rows
        .iter()
        .map(|&(_, i)| jacobian(i).transpose() * jacobian(i))
        .sum();
    let Some(a_inv) = a.cholesky().map(|c| c.inverse()) else {
        return;
    };
    let misfit =
        |i: usize| log.rotations[i] * result.tcp + log.positions[i] - result.reference_point;
    let ssr: f64 = rows.iter().map(|&(_, i)| misfit(i).norm_squared()).sum();
    for &(gi, i) in &rows {
        let j = jacobian(i);
        let h = j * a_inv * j.transpose();
        let Some(m) = (Mat3::identity() - h).cholesky() else {
            continue;
        };
        let e = misfit(i);
        let q = e.dot(&m.solve(&e));
        let s2 = (ssr - q).max(0.0) / (nu - 3) as f64;
        let f = if s2 > 0.0 {
            q / 3.0 / s2
        } else {
            f64::INFINITY
        };
        tests.push(Test {
            stylus: k,
            group: gi,
            location: OutlierLocation::Touch {
                line: log.lines[i],
                row: i,
            },
            residual: e.norm(),
            statistic: f,
            is_t: false,
            dof: (3, nu - 3),
            p_value: f_upper_tail(f, 3, nu - 3),
        });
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
