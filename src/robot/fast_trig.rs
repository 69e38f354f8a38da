//! A fast, accurate `sin_cos` for joint angles: Cody–Waite reduction by π/2 and the
//! fdlibm kernel polynomials on `[−π/4, π/4]` (errors of about one ulp). Forward
//! kinematics spends most of its time here; the standard library's `sin_cos` makes two
//! libm calls.

// The constants are fdlibm's, quoted digit for digit.
#![allow(clippy::excessive_precision)]

const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
/// The first 33 bits of π/2.
const PIO2_HI: f64 = 1.570_796_326_734_125_614_17;
/// π/2 − `PIO2_HI`.
const PIO2_LO: f64 = 6.077_100_506_506_192_249_32e-11;

const S1: f64 = -1.666_666_666_666_663_243_48e-01;
const S2: f64 = 8.333_333_333_322_489_461_24e-03;
const S3: f64 = -1.984_126_982_985_794_931_34e-04;
const S4: f64 = 2.755_731_370_707_006_767_89e-06;
const S5: f64 = -2.505_076_025_340_686_341_95e-08;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-02;
const C2: f64 = -1.388_888_888_887_410_957_49e-03;
const C3: f64 = 2.480_158_728_947_672_941_78e-05;
const C4: f64 = -2.755_731_435_139_066_330_35e-07;
const C5: f64 = 2.087_572_321_298_174_827_90e-09;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

#[inline(always)]
fn kernel(r: f64) -> (f64, f64) {
    let z = r * r;
    let sin_poly = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    let s = r + r * z * (S1 + z * sin_poly);
    let cos_poly = C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6))));
    let half = 0.5 * z;
    let w = 1.0 - half;
    let c = w + (((1.0 - w) - half) + z * z * cos_poly);
    (s, c)
}

/// `(sin x, cos x)`, within a couple of ulps of the exact values for `|x| < 10⁵`; falls
/// back to the standard library outside that range.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() >= 1e5 {
        return x.sin_cos();
    }
    // Round to the nearest integer by the 1.5·2⁵² trick (no libm call).
    const SHIFTER: f64 = 6_755_399_441_055_744.0;
    let n = (x * FRAC_2_PI + SHIFTER) - SHIFTER;
    let r = (x - n * PIO2_HI) - n * PIO2_LO;
    let (s, c) = kernel(r);
    match (n as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `sin_cos` of six angles at once, without branches in the arithmetic so that the
/// compiler can vectorise it. Same accuracy as [`sin_cos`].
// Always inlined: left to its heuristics, LLVM sometimes keeps it out of line in
// `Chain::forward` (depending on how the crate splits into codegen units), which costs
// about 1 % of a whole study.
#[inline(always)]
pub fn sin_cos6(x: &[f64; 6]) -> ([f64; 6], [f64; 6]) {
    let mut s = [0.0; 6];
    let mut c = [0.0; 6];
    if !x.iter().all(|v| v.abs() < 1e5) {
        for i in 0..6 {
            (s[i], c[i]) = x[i].sin_cos();
        }
        return (s, c);
    }
    const SHIFTER: f64 = 6_755_399_441_055_744.0;
    for i in 0..6 {
        let n = (x[i] * FRAC_2_PI + SHIFTER) - SHIFTER;
        let r = (x[i] - n * PIO2_HI) - n * PIO2_LO;
        let (ks, kc) = kernel(r);
        let quadrant = n as i64;
        let swap = quadrant & 1 == 1;
        let (a, b) = if swap { (kc, ks) } else { (ks, kc) };
        let sign_s = if quadrant & 2 == 2 { -1.0 } else { 1.0 };
        let sign_c = if (quadrant + 1) & 2 == 2 { -1.0 } else { 1.0 };
        s[i] = sign_s * a;
        c[i] = sign_c * b;
    }
    (s, c)
}

#[cfg(test)]
mod unit_tests {
    use super::{sin_cos, sin_cos6};

    #[test]
    fn the_batched_form_equals_the_scalar_one() {
        let x = [-7.3, -1.0, 0.0, 0.8, 2.5, 13.7];
        let (s, c) = sin_cos6(&x);
        for i in 0..6 {
            assert_eq!((s[i], c[i]), sin_cos(x[i]), "{}", x[i]);
        }
        let big = [1e6, 0.0, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(sin_cos6(&big).0[0], 1e6f64.sin());
    }

    #[test]
    fn agrees_with_the_standard_library_to_a_few_ulps() {
        let mut x = -40.0f64;
        let mut worst = 0.0f64;
        while x < 40.0 {
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
            x += 0.000_731;
        }
        assert!(worst < 5e-16, "worst error {worst}");
        for x in [
            0.0,
            -0.0,
            1e-300,
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI,
            1e6,
        ] {
            let (s, c) = sin_cos(x);
            assert!(
                (s - x.sin()).abs() < 5e-16 && (c - x.cos()).abs() < 5e-16,
                "{x}"
            );
        }
        assert!(sin_cos(f64::NAN).0.is_nan());
    }
}
