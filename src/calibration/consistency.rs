//! Do the groups agree with each other as well as their own scatter says they should?
//!
//! A sphere method has two independent measures of the noise: the scatter of the touches
//! about each group's own sphere (within-group, `ν = Σ(n_g − p_g)` degrees of freedom)
//! and the disagreement between the groups' virtual reference points once one TCP and
//! one reference point are fitted (`3n − 6` redundant equations for `n` groups). Under
//! the model (the robot's nominal kinematics exact, the sphere fixed, the right
//! conventions and radii) both estimate the same noise variance and their ratio follows
//! an F distribution; a misfit that the scatter cannot explain — a kinematic error, a
//! moved sphere, a wrong orientation convention or unit, a wrong radius — makes it large.
//! Because the noise variance is itself estimated (from as few as 4 degrees of freedom in
//! the paper's case), the test is an F test, not χ².
//!
//! When the test finds a misfit ([`INCLUDE_MISFIT_P`]), the reported uncertainty includes it
//! ([`BetweenGroupMisfit`]): a random-effects model gives every group's reference point,
//! besides its own noise `s²·V_i`, an isotropic between-group scatter `τ²·I`, estimated
//! by the method of moments from the stacked closures (DerSimonian–Laird). It is chosen
//! over a Birge-ratio scaling because a systematic robot error moves the reference points
//! in every direction, while the scatter's `V_i` is elongated along each group's pole
//! axis: scaling `V_i` would inflate the wrong directions. `τ²` has `3n − 6` degrees of
//! freedom, so the 95 % region then uses `F(3, 3n − 6)`.

use super::FittedGroup;
use crate::math::{Mat3, Mat6, Vec3, Vec6};
use crate::stats::{chi_square_cdf, f_cdf};

/// Below this p-value the data are declared inconsistent with the model (a warning, and
/// the misfit enters the uncertainty): one false alarm in 1,000 correct logs.
pub const REJECT_P: f64 = 1e-3;

/// Below this p-value the misfit enters the reported uncertainty (without a warning
/// unless `p < REJECT_P`). CALIBRATED, not derived: on 500 Monte Carlo cells of the
/// paper's Table 2 scenario with one arm configuration, the 95 % region of
/// `virtual-reference`, `stacked` and `joint` covered the effective TCP 79 %, 71 %, 81 %
/// of the time when the misfit entered only at `p < 0.001` (the test has little power
/// with 4 degrees of freedom of noise), 90 %, 87 %, 91 % at `p < 0.01`, and 95 %, 93 %,
/// 94 % at `p < 0.05`; with the kinematic errors off the sphere methods covered 95 %, 96 %
/// at `p < 0.01` but 97 % at `p < 0.05`. `p < 0.01` keeps both within their targets
/// (≥ 80 % and 93–97 %); `tests/uncertainty.rs` checks it.
pub const INCLUDE_MISFIT_P: f64 = 1e-2;

/// Residuals below this (metres, 1 nm) are rounding, not noise: the noise variance of a
/// test is at least its square, so that noise-free data never look inconsistent.
pub const ROUNDING_FLOOR_M: f64 = 1e-9;

/// Which distribution the statistic follows under the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConsistencyTest {
    /// Misfit mean square over an estimated noise variance: `F(dof, dof_noise)`.
    F,
    /// Misfit sum of squares over a stated noise variance: `χ²(dof)`.
    ChiSquare,
}

/// The outcome of a consistency test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Consistency {
    /// The test.
    pub test: ConsistencyTest,
    /// The statistic: `F` (misfit mean square / noise variance) or `χ²`.
    pub statistic: f64,
    /// Degrees of freedom of the misfit.
    pub dof: usize,
    /// Degrees of freedom of the estimated noise variance (`None` when it was stated).
    pub dof_noise: Option<usize>,
    /// The probability of a statistic at least this large under the model.
    pub p_value: f64,
    /// `√(misfit mean square / noise variance)`: about 1 when the model holds.
    pub birge_ratio: f64,
}

impl Consistency {
    /// The F test of a misfit sum of squares (`misfit_dof` degrees of freedom) against a
    /// noise sum of squares (`noise_dof`). `None` when either has no degrees of freedom.
    pub fn f_test(
        misfit_ss: f64,
        misfit_dof: usize,
        noise_ss: f64,
        noise_dof: usize,
    ) -> Option<Self> {
        if misfit_dof == 0 || noise_dof == 0 || !misfit_ss.is_finite() || !noise_ss.is_finite() {
            return None;
        }
        let noise = (noise_ss / noise_dof as f64).max(ROUNDING_FLOOR_M * ROUNDING_FLOOR_M);
        let f = misfit_ss.max(0.0) / misfit_dof as f64 / noise;
        Some(Consistency {
            test: ConsistencyTest::F,
            statistic: f,
            dof: misfit_dof,
            dof_noise: Some(noise_dof),
            p_value: (1.0 - f_cdf(f, misfit_dof as f64, noise_dof as f64)).clamp(0.0, 1.0),
            birge_ratio: f.sqrt(),
        })
    }

    /// The χ² test of a misfit sum of squares against a stated noise standard deviation
    /// `sigma` (metres). `None` without degrees of freedom or a positive `sigma`.
    pub fn chi_square_test(misfit_ss: f64, dof: usize, sigma: f64) -> Option<Self> {
        if dof == 0 || sigma.is_nan() || sigma <= 0.0 || !misfit_ss.is_finite() {
            return None;
        }
        let chi2 = misfit_ss.max(0.0) / (sigma * sigma);
        Some(Consistency {
            test: ConsistencyTest::ChiSquare,
            statistic: chi2,
            dof,
            dof_noise: None,
            p_value: (1.0 - chi_square_cdf(chi2, dof as f64)).clamp(0.0, 1.0),
            birge_ratio: (chi2 / dof as f64).sqrt(),
        })
    }

    /// The p-value as people read it: `0.412`, `3.2e-5`, or `< 1e-16` where it rounds to 0.
    pub fn p_value_text(&self) -> String {
        if self.p_value < 1e-16 {
            "< 1e-16".into()
        } else if self.p_value < 1e-3 {
            format!("= {:.1e}", self.p_value)
        } else {
            format!("= {:.3}", self.p_value)
        }
    }

    /// Whether the data disagree with the model (`p < REJECT_P`).
    pub fn rejects(&self) -> bool {
        self.p_value < REJECT_P
    }
}

/// The GLS closure test of the groups' reference points: `Σ r_iᵀ·V_i⁻¹·r_i` at the
/// weighted stacked solution, `σ²·χ²(3n − 6)` under the model, over the within-group
/// noise variance `noise_ss / noise_dof`. `None` with fewer than 3 groups, a singular
/// centre covariance or no noise degrees of freedom.
pub fn closure_test(
    fits: &[FittedGroup<'_>],
    noise_ss: f64,
    noise_dof: usize,
) -> Option<Consistency> {
    let n = fits.len();
    if n < 3 {
        return None;
    }
    let weights: Vec<Mat3> = fits
        .iter()
        .map(|f| f.info_inv.and_then(|v| v.try_inverse()))
        .collect::<Option<_>>()?;
    let (t, c) = weighted_stacked(
        fits.iter()
            .zip(&weights)
            .map(|(f, w)| (f.group.rotation, f.fit.sphere.center, *w)),
    )?;
    let s: f64 = fits
        .iter()
        .zip(&weights)
        .map(|(f, w)| {
            let r = f.group.rotation * t + f.fit.sphere.center - c;
            r.dot(&(w * r))
        })
        .sum();
    Consistency::f_test(s, 3 * n - 6, noise_ss, noise_dof)
}

/// [`closure_test`] with one reference point per station: `station[i]` is group `i`'s
/// station (`< stations`); the closures `r_i = R_i·t + P_i − c_{s_i}` at the weighted
/// stacked solution with a `c_s` per station, `3n − 3 − 3S` degrees of freedom. `None`
/// as [`closure_test`] says, or when the stations leave no degree of freedom.
pub fn closure_test_stations(
    fits: &[FittedGroup<'_>],
    station: &[usize],
    stations: usize,
    noise_ss: f64,
    noise_dof: usize,
) -> Option<Consistency> {
    let n = fits.len();
    let dof = (3 * n).checked_sub(3 + 3 * stations)?;
    if n < 3 || station.len() != n || dof == 0 {
        return None;
    }
    let weights: Vec<Mat3> = fits
        .iter()
        .map(|f| f.info_inv.and_then(|v| v.try_inverse()))
        .collect::<Option<_>>()?;
    // Normal equations of Σ (R_i·t + P_i − c_s)ᵀ·W_i·(…) over x = [t; c_1; …; c_S].
    let dim = 3 + 3 * stations;
    let mut normal = nalgebra::DMatrix::<f64>::zeros(dim, dim);
    let mut rhs = nalgebra::DVector::<f64>::zeros(dim);
    for ((f, w), &st) in fits.iter().zip(&weights).zip(station) {
        let r = f.group.rotation;
        let p = f.fit.sphere.center;
        let rtw = r.transpose() * w;
        let c = 3 + 3 * st;
        let mut add = |i: usize, j: usize, m: Mat3| {
            let mut view = normal.fixed_view_mut::<3, 3>(i, j);
            view += m;
        };
        add(0, 0, rtw * r);
        add(0, c, -rtw);
        add(c, 0, -(w * r));
        add(c, c, *w);
        let mut top = rhs.fixed_rows_mut::<3>(0);
        top -= rtw * p;
        let mut bottom = rhs.fixed_rows_mut::<3>(c);
        bottom += w * p;
    }
    let x = normal.cholesky()?.solve(&rhs);
    let t = x.fixed_rows::<3>(0).into_owned();
    let s: f64 = fits
        .iter()
        .zip(&weights)
        .zip(station)
        .map(|((f, w), &st)| {
            let c = x.fixed_rows::<3>(3 + 3 * st).into_owned();
            let r = f.group.rotation * t + f.fit.sphere.center - c;
            r.dot(&(w * r))
        })
        .sum();
    Consistency::f_test(s, dof, noise_ss, noise_dof)
}

/// The weighted stacked solve: `(t, c)` minimising `Σ (R_i·t + P_i − c)ᵀ·W_i·(R_i·t + P_i − c)`
/// over triples `(R_i, P_i, W_i)`; `None` when the normal matrix is singular.
pub fn weighted_stacked(
    groups: impl IntoIterator<Item = (Mat3, Vec3, Mat3)>,
) -> Option<(Vec3, Vec3)> {
    // Normal equations in blocks, A_i = [R_i  −I]:
    // [Σ RᵀWR  −Σ RᵀW; −Σ WR  Σ W]·[t; c] = [−Σ RᵀWP; Σ WP].
    let (mut tt, mut tc, mut cc) = (Mat3::zeros(), Mat3::zeros(), Mat3::zeros());
    let (mut bt, mut bc) = (Vec3::zeros(), Vec3::zeros());
    for (r, p, w) in groups {
        let rtw = r.transpose() * w;
        tt += rtw * r;
        tc -= rtw;
        cc += w;
        bt -= rtw * p;
        bc += w * p;
    }
    let normal = Mat6::from_fn(|i, j| match (i < 3, j < 3) {
        (true, true) => tt[(i, j)],
        (true, false) => tc[(i, j - 3)],
        (false, true) => tc[(j, i - 3)],
        (false, false) => cc[(i - 3, j - 3)],
    });
    let rhs = Vec6::from_fn(|i, _| if i < 3 { bt[i] } else { bc[i - 3] });
    let x = normal.cholesky()?.solve(&rhs);
    Some((
        x.fixed_rows::<3>(0).into_owned(),
        x.fixed_rows::<3>(3).into_owned(),
    ))
}

/// The between-group scatter of a random-effects model and what it adds to the TCP's
/// covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BetweenGroupMisfit {
    /// `τ`: the standard deviation per axis of a group's reference point beyond its own
    /// noise, metres (0 when the closures are no larger than the noise explains).
    pub sigma: f64,
    /// `τ²·Σ K_i·K_iᵀ`, m²: what the misfit adds to the TCP's covariance.
    pub covariance: Mat3,
    /// Degrees of freedom of `τ²`: `3n − 6`.
    pub dof: usize,
}

/// Estimates `τ²` from the stacked (unweighted) closures `r_i` of the groups' reference
/// points, with one random effect per distinct orientation (groups at the same
/// orientation see the same robot error, so they share it): with `Q` the stacked design's
/// residual maker (`r = Q·P`, `Q_ij = R_i·K_j − L_j + δ_ij·I`) and `Z` the map from
/// orientations to groups, `E[Σ|r_i|²] = s²·Σ tr(Q_ii·V_i) + τ²·tr(Q·Z·Zᵀ)`, so
/// `τ² = max(0, (Σ|r_i|² − s²·Σ tr(Q_ii·V_i)) / tr(Q·Z·Zᵀ))` on `3m − 6` degrees of
/// freedom for `m` distinct orientations. `k` are the method's maps from each `P_i` to
/// `t` (`t = Σ K_i·P_i + …`; `None`: the stacked solve's), so the misfit adds `τ²·Σ_o (Σ_{i∈o} K_i)(Σ_{i∈o} K_i)ᵀ`.
/// `duplicates` are the sets of groups at one orientation ([`super::PoseDesign`]).
/// `None` with fewer than 3 distinct orientations or a singular design.
pub fn between_group_misfit(
    fits: &[FittedGroup<'_>],
    noise_variance: f64,
    k: Option<&[Mat3]>,
    duplicates: &[Vec<usize>],
) -> Option<BetweenGroupMisfit> {
    let n = fits.len();
    if k.is_some_and(|k| k.len() != n) {
        return None;
    }
    // The orientation (cluster) of every group.
    let mut cluster: Vec<usize> = (0..n).collect();
    for set in duplicates {
        for &i in set.iter().filter(|&&i| i < n) {
            cluster[i] = set[0];
        }
    }
    let distinct = (0..n).filter(|&i| cluster[i] == i).count();
    if distinct < 3 {
        return None;
    }
    // Every group's maps are computed where they are used, and the sums are kept per
    // orientation: no per-group array (a big log has 200,000 groups).
    let rotation = |i: usize| fits[i].group.rotation;
    let stacked = super::tcp_stacked::CoefficientMap::new((0..n).map(rotation))?;
    let (t, c) =
        super::tcp_stacked::solve(fits.iter().map(|f| (f.group.rotation, f.fit.sphere.center)))?;
    let closures: f64 = fits
        .iter()
        .map(|f| (f.group.rotation * t + f.fit.sphere.center - c).norm_squared())
        .sum();
    let noise_variance = if noise_variance.is_finite() {
        noise_variance
    } else {
        0.0
    };
    let explained: f64 = (0..n)
        .map(|i| {
            let (ki, li) = stacked.at(&rotation(i));
            let qii = rotation(i) * ki - li + Mat3::identity();
            (qii * fits[i].info_inv.unwrap_or_else(Mat3::zeros)).trace()
        })
        .sum::<f64>()
        * noise_variance;
    // The orientations in ascending order of their first group, and each group's slot.
    let mut orientations = cluster.clone();
    orientations.sort_unstable();
    orientations.dedup();
    let slot = |i: usize| {
        orientations
            .binary_search(&cluster[i])
            .expect("every group's orientation is listed")
    };
    // Σ_o Σ_{i,j∈o} tr(Q_ij) = Σ_o [tr((Σ_{i∈o} R_i)(Σ_{j∈o} K_j)) − |o|·Σ_{j∈o} tr(L_j) + 3|o|],
    // linear in the number of groups (clusters can hold thousands of repeats).
    let mut sums: Vec<(Mat3, Mat3, f64, f64)> =
        vec![(Mat3::zeros(), Mat3::zeros(), 0.0, 0.0); orientations.len()];
    let mut k_sums = vec![Mat3::zeros(); orientations.len()];
    for i in 0..n {
        let (ks, ls) = stacked.at(&rotation(i));
        let o = slot(i);
        let entry = &mut sums[o];
        entry.0 += rotation(i);
        entry.1 += ks;
        entry.2 += ls.trace();
        entry.3 += 1.0;
        k_sums[o] += k.map_or(ks, |k| k[i]);
    }
    let shared_trace: f64 = sums
        .iter()
        .map(|(r, k, l, count)| (r * k).trace() - count * l + 3.0 * count)
        .sum();
    if shared_trace <= 0.0 {
        return None;
    }
    let tau2 = ((closures - explained) / shared_trace).max(0.0);
    let kk: Mat3 = k_sums.iter().map(|ko| ko * ko.transpose()).sum();
    Some(BetweenGroupMisfit {
        sigma: tau2.sqrt(),
        covariance: kk * tau2,
        dof: 3 * distinct - 6,
    })
}
