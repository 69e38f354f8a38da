//! The paper's TCP solve (eq. 21): consecutive differences of `R_i·t + P_i = c` remove
//! the unknown reference point `c`, leaving `D·t = b` with blocks `D_i = R_i − R_{i+1}`,
//! `b_i = P_{i+1} − P_i`, solved by least squares `t = (DᵀD)⁻¹Dᵀb` (eqs. 23–25).

use crate::math::{Mat3, Vec3};

/// Solves eq. 21 from the groups' `(R_i, P_i)` in order. Returns `None` when `DᵀD` is
/// singular (fewer than two distinct orientations, or all about one axis).
///
/// Allocation-free: the normal equations are accumulated pair by pair.
#[inline]
pub fn solve(pairs: impl IntoIterator<Item = (Mat3, Vec3)>) -> Option<Vec3> {
    let mut h = Mat3::zeros();
    let mut g = Vec3::zeros();
    let mut previous: Option<(Mat3, Vec3)> = None;
    for (r, p) in pairs {
        if let Some((r0, p0)) = previous {
            let d = r0 - r;
            h += d.transpose() * d;
            g += d.transpose() * (p - p0);
        }
        previous = Some((r, p));
    }
    let t = h.cholesky()?.solve(&g);
    t.iter().all(|v| v.is_finite()).then_some(t)
}

/// The linear map from each `P_j` to `t`: `t = Σ_j K_j·P_j` with
/// `K_j = (DᵀD)⁻¹(D_{j−1}ᵀ − D_jᵀ)` (`D_0 = D_n = 0`). Used to propagate the centres'
/// covariances to the TCP.
pub fn coefficients(rotations: &[Mat3]) -> Option<Vec<Mat3>> {
    coefficients_of(rotations.len(), |i| rotations[i])
}

/// [`coefficients`] of the `n` orientations `rotation(0..n)`, read where they are
/// needed (no array of them).
pub fn coefficients_of(n: usize, rotation: impl Fn(usize) -> Mat3) -> Option<Vec<Mat3>> {
    let d = |i: usize| rotation(i) - rotation(i + 1);
    let mut h = Mat3::zeros();
    for i in 0..n.saturating_sub(1) {
        let di = d(i);
        h += di.transpose() * di;
    }
    let h_inv = h.cholesky()?.inverse();
    Some(
        (0..n)
            .map(|j| {
                let before = if j > 0 {
                    d(j - 1).transpose()
                } else {
                    Mat3::zeros()
                };
                let after = if j + 1 < n {
                    d(j).transpose()
                } else {
                    Mat3::zeros()
                };
                h_inv * (before - after)
            })
            .collect(),
    )
}

/// The paper's whole method from raw touches: the default algebraic sphere fit of each
/// group `(R_i, points)`, then eq. 21. Allocation-free (the hot path of Monte Carlo).
///
/// # Errors
/// [`crate::Error::Degenerate`] when a group cannot be fitted or the orientations do not
/// determine the TCP.
#[inline]
pub fn solve_touches<'a>(
    groups: impl IntoIterator<Item = (Mat3, &'a [Vec3])>,
) -> crate::Result<Vec3> {
    let mut fit_error = None;
    let t = solve(groups.into_iter().map_while(|(r, points)| {
        match super::sphere_fit_algebraic::fit_algebraic(points) {
            Ok(sphere) => Some((r, sphere.center)),
            Err(e) => {
                fit_error = Some(e);
                None
            }
        }
    }));
    if let Some(e) = fit_error {
        return Err(e);
    }
    t.ok_or_else(|| crate::Error::degenerate_data("the orientations do not determine the TCP"))
}
