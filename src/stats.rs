//! Small statistics helpers: the regularised incomplete beta function and the quantiles
//! of the F distribution, used for coverage factors of estimated covariances.

/// `ln Γ(x)` for `x > 0` (Lanczos approximation, |error| < 2e-10).
pub fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 6] = [
        76.180_091_729_471_46,
        -86.505_320_329_416_77,
        24.014_098_240_830_91,
        -1.231_739_572_450_155,
        0.001_208_650_973_866_179,
        -0.000_005_395_239_384_953,
    ];
    let mut y = x;
    let tmp = x + 5.5;
    let tmp = tmp - (x + 0.5) * tmp.ln();
    let mut ser = 1.000_000_000_190_015;
    for g in G {
        y += 1.0;
        ser += g / y;
    }
    -tmp + (2.506_628_274_631_000_5 * ser / x).ln()
}

/// The regularised incomplete beta function `I_x(a, b)`.
pub fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let front =
        (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp();
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_continued_fraction(x, a, b) / a
    } else {
        1.0 - front * beta_continued_fraction(1.0 - x, b, a) / b
    }
}

fn beta_continued_fraction(x: f64, a: f64, b: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..300 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        d = if d.abs() < TINY { TINY } else { d };
        c = 1.0 + aa / c;
        c = if c.abs() < TINY { TINY } else { c };
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        d = if d.abs() < TINY { TINY } else { d };
        c = 1.0 + aa / c;
        c = if c.abs() < TINY { TINY } else { c };
        d = 1.0 / d;
        let delta = d * c;
        h *= delta;
        if (delta - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

/// The regularised lower incomplete gamma function `P(a, x)` (series below `a + 1`,
/// Lentz continued fraction above; relative accuracy ≈ 1e-14).
pub fn incomplete_gamma(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let ln_front = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        let (mut term, mut sum, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..1000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        (sum.ln() + ln_front).exp().min(1.0)
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..1000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-15 {
                break;
            }
        }
        (1.0 - (ln_front.exp() * h)).max(0.0)
    }
}

/// The cumulative distribution function of the χ² distribution with `k` degrees of
/// freedom.
pub fn chi_square_cdf(x: f64, k: f64) -> f64 {
    incomplete_gamma(k / 2.0, x / 2.0)
}

/// The cumulative distribution function of the F distribution with `d1`, `d2` degrees
/// of freedom.
pub fn f_cdf(x: f64, d1: f64, d2: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    incomplete_beta(d1 * x / (d1 * x + d2), d1 / 2.0, d2 / 2.0)
}

/// The `p` quantile of the F distribution (bisection on [`f_cdf`], relative accuracy
/// 1e-12).
pub fn f_quantile(p: f64, d1: f64, d2: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    while f_cdf(hi, d1, d2) < p {
        hi *= 2.0;
        if hi > 1e12 {
            return f64::INFINITY;
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f_cdf(mid, d1, d2) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// The squared radius `k²` of the `p` coverage region `(x − x̂)ᵀ Σ̂⁻¹ (x − x̂) ≤ k²` of a
/// `dim`-dimensional estimate whose covariance `Σ̂ = s²·V` has its scale `s²` estimated
/// with `dof` degrees of freedom: `k² = dim · F⁻¹(p; dim, dof)`. With `dof = ∞` it is
/// the χ² quantile. Returns infinity when `dof` is 0.
pub fn coverage_radius_squared(p: f64, dim: usize, dof: usize) -> f64 {
    if dof == 0 {
        return f64::INFINITY;
    }
    thread_local! {
        static CACHE: std::cell::RefCell<std::collections::HashMap<(u64, usize, usize), f64>> =
            std::cell::RefCell::new(std::collections::HashMap::new());
    }
    let key = (p.to_bits(), dim, dof);
    if let Some(v) = CACHE.with(|c| c.borrow().get(&key).copied()) {
        return v;
    }
    // For very large dof use a large finite value: F(d1, ∞)·d1 is the χ² quantile.
    let d2 = (dof as f64).min(1e7);
    let v = dim as f64 * f_quantile(p, dim as f64, d2);
    CACHE.with(|c| {
        let mut c = c.borrow_mut();
        if c.len() < 4096 {
            c.insert(key, v);
        }
    });
    v
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn f_quantiles_match_tables() {
        // F(3, 10) 95% = 3.708; F(3, 30) 95% = 2.922; χ²(3) 95% = 7.815.
        assert!((f_quantile(0.95, 3.0, 10.0) - 3.708).abs() < 1e-3);
        assert!((f_quantile(0.95, 3.0, 30.0) - 2.922).abs() < 1e-3);
        assert!((coverage_radius_squared(0.95, 3, 10_000_000) - 7.815).abs() < 1e-3);
    }

    #[test]
    fn chi_square_cdf_matches_tables() {
        // χ²(3) 95 % = 7.815, χ²(6) 99.9 % = 22.458, χ²(1) 50 % = 0.4549.
        assert!((chi_square_cdf(7.815, 3.0) - 0.95).abs() < 1e-4);
        assert!((chi_square_cdf(22.458, 6.0) - 0.999).abs() < 1e-5);
        assert!((chi_square_cdf(0.4549, 1.0) - 0.5).abs() < 1e-4);
        assert_eq!(chi_square_cdf(0.0, 4.0), 0.0);
    }
}
