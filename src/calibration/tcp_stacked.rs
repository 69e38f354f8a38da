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
    let n = rotations.len() as f64;
    let s: Mat3 = rotations.iter().sum();
    let m = Mat3::identity() * n - s.transpose() * s / n;
    let m_inv = m.cholesky()?.inverse();
    Some(
        rotations
            .iter()
            .map(|r| {
                let k = m_inv * (s.transpose() / n - r.transpose());
                let l = (s * k + Mat3::identity()) / n;
                (k, l)
            })
            .collect(),
    )
}

/// The `t` block of `(AᵀA)⁻¹` for the stacked design `A = [R_i  −I]` (per unit
/// variance of each `P_i` component): `M⁻¹`.
pub fn t_information_inverse(rotations: &[Mat3]) -> Option<Mat3> {
    let n = rotations.len() as f64;
    let s: Mat3 = rotations.iter().sum();
    let m = Mat3::identity() * n - s.transpose() * s / n;
    Some(m.cholesky()?.inverse())
}
