//! The stacked TCP solve: all groups' `R_i·t − c = −P_i` at once, unknowns `t` and the
//! reference point `c` (`[R_i  −I]·[t; c] = −P_i`).
//!
//! The normal equations are reduced to `t` alone (Schur complement):
//! `(n·I − SᵀS/n)·t = Sᵀ·ΣP/n − Σ R_iᵀP_i` with `S = ΣR_i`, then `c = (S·t + ΣP)/n`.
//! The same solve serves the four-point method, where `P_i` is the flange position of
//! an alignment on a fixed point.

use crate::math::{Mat3, Vec3};

/// Solves for `(t, c)` from `(R_i, P_i)` pairs. Returns `None` when the orientations do
/// not determine `t`. Allocation-free.
#[inline]
pub fn solve(pairs: impl IntoIterator<Item = (Mat3, Vec3)>) -> Option<(Vec3, Vec3)> {
    let mut n = 0.0;
    let mut s = Mat3::zeros();
    let mut sum_p = Vec3::zeros();
    let mut sum_rtp = Vec3::zeros();
    for (r, p) in pairs {
        n += 1.0;
        s += r;
        sum_p += p;
        sum_rtp += r.transpose() * p;
    }
    if n < 2.0 {
        return None;
    }
    let m = Mat3::identity() * n - s.transpose() * s / n;
    let t = m.cholesky()?.solve(&(s.transpose() * sum_p / n - sum_rtp));
    let c = (s * t + sum_p) / n;
    (t.iter().chain(c.iter()).all(|v| v.is_finite())).then_some((t, c))
}

/// The linear maps from each `P_i` to `t` and to `c`: `t = Σ K_i·P_i`, `c = Σ L_i·P_i`
/// with `K_i = M⁻¹(Sᵀ/n − R_iᵀ)` and `L_i = (S·K_i + I)/n`.
pub fn coefficients(rotations: &[Mat3]) -> Option<Vec<(Mat3, Mat3)>> {
    let map = CoefficientMap::new(rotations.iter().copied())?;
    Some(rotations.iter().map(|r| map.at(r)).collect())
}

/// The maps of [`coefficients`] one at a time, without an array of them (a big log has a
/// group per five touches): `at(R_i)` is `(K_i, L_i)`, the same numbers.
#[derive(Debug, Clone, Copy)]
pub struct CoefficientMap {
    n: f64,
    s: Mat3,
    m_inv: Mat3,
}

impl CoefficientMap {
    /// The map of the orientations `rotations` (in their order); `None` for a singular
    /// design.
    pub fn new(rotations: impl Iterator<Item = Mat3>) -> Option<Self> {
        let mut count = 0usize;
        let s: Mat3 = rotations.inspect(|_| count += 1).sum();
        let n = count as f64;
        let m = Mat3::identity() * n - s.transpose() * s / n;
        let m_inv = m.cholesky()?.inverse();
        Some(CoefficientMap { n, s, m_inv })
    }

    /// `(K_i, L_i)` of the orientation `r` (one of the map's).
    pub fn at(&self, r: &Mat3) -> (Mat3, Mat3) {
        let (n, s) = (self.n, self.s);
        let k = self.m_inv * (s.transpose() / n - r.transpose());
        let l = (s * k + Mat3::identity()) / n;
        (k, l)
    }
}

/// The `t` block of `(AᵀA)⁻¹` for the stacked design `A = [R_i  −I]` (per unit
/// variance of each `P_i` component): `M⁻¹`.
pub fn t_information_inverse(rotations: &[Mat3]) -> Option<Mat3> {
    let n = rotations.len() as f64;
    let s: Mat3 = rotations.iter().sum();
    let m = Mat3::identity() * n - s.transpose() * s / n;
    Some(m.cholesky()?.inverse())
}

/// The stacked solve with one reference point per station: `R_i·t − c_{s_i} = −P_i` from
/// triples `(R_i, P_i, s_i)`, `s_i < stations`. Eliminating each `c_s` leaves
/// `Σ_s (n_s·I − S_sᵀS_s/n_s)·t = Σ_s S_sᵀ·ΣP_s/n_s − Σ R_iᵀP_i` with `S_s = Σ_{i∈s} R_i`,
/// then `c_s = (S_s·t + ΣP_s)/n_s`. With one station it is [`solve`]. `None` when a
/// station has no pair or the orientations do not determine `t`.
pub fn solve_stations(pairs: &[(Mat3, Vec3, usize)], stations: usize) -> Option<(Vec3, Vec<Vec3>)> {
    if stations == 1 {
        let (t, c) = solve(pairs.iter().map(|(r, p, _)| (*r, *p)))?;
        return Some((t, vec![c]));
    }
    let sums = station_sums(pairs.iter().map(|(r, _, s)| (r, *s)), stations)?;
    let mut sum_p = vec![Vec3::zeros(); stations];
    let mut sum_rtp = Vec3::zeros();
    for (r, p, s) in pairs {
        sum_p[*s] += p;
        sum_rtp += r.transpose() * p;
    }
    let m = normal_matrix(&sums);
    let mut rhs = -sum_rtp;
    for ((s, n), p) in sums.iter().zip(&sum_p) {
        rhs += s.transpose() * p / *n;
    }
    let t = m.cholesky()?.solve(&rhs);
    let c: Vec<Vec3> = sums
        .iter()
        .zip(&sum_p)
        .map(|((s, n), p)| (s * t + p) / *n)
        .collect();
    (t.iter()
        .chain(c.iter().flat_map(|c| c.iter()))
        .all(|v| v.is_finite()))
    .then_some((t, c))
}

/// The linear maps of [`solve_stations`]: `t = Σ K_i·P_i` and `c_s = Σ_i L_si·P_i`, with
/// `K_i = M⁻¹(S_sᵀ/n_s − R_iᵀ)` (`s = s_i`) and `L_si = (S_s·K_i + δ_{s,s_i}·I)/n_s`.
/// Returns `K_i` per pair and `L_si` per station and pair (`[s][i]`).
pub fn coefficients_stations(
    pairs: &[(Mat3, usize)],
    stations: usize,
) -> Option<(Vec<Mat3>, Vec<Vec<Mat3>>)> {
    let sums = station_sums(pairs.iter().map(|(r, s)| (r, *s)), stations)?;
    let m_inv = normal_matrix(&sums).cholesky()?.inverse();
    let k: Vec<Mat3> = pairs
        .iter()
        .map(|(r, s)| {
            let (ss, n) = &sums[*s];
            m_inv * (ss.transpose() / *n - r.transpose())
        })
        .collect();
    let l = sums
        .iter()
        .enumerate()
        .map(|(st, (ss, n))| {
            pairs
                .iter()
                .zip(&k)
                .map(|((_, s), ki)| {
                    let own = if *s == st {
                        Mat3::identity()
                    } else {
                        Mat3::zeros()
                    };
                    (ss * ki + own) / *n
                })
                .collect()
        })
        .collect();
    Some((k, l))
}

/// Per station `(S_s, n_s)`; `None` when a station has no pair.
fn station_sums<'a>(
    rotations: impl Iterator<Item = (&'a Mat3, usize)>,
    stations: usize,
) -> Option<Vec<(Mat3, f64)>> {
    let mut sums = vec![(Mat3::zeros(), 0.0); stations];
    for (r, s) in rotations {
        let entry = sums.get_mut(s)?;
        entry.0 += r;
        entry.1 += 1.0;
    }
    sums.iter().all(|(_, n)| *n > 0.0).then_some(sums)
}

/// `M = Σ_s (n_s·I − S_sᵀS_s/n_s)`.
fn normal_matrix(sums: &[(Mat3, f64)]) -> Mat3 {
    sums.iter()
        .map(|(s, n)| Mat3::identity() * *n - s.transpose() * s / *n)
        .sum()
}
