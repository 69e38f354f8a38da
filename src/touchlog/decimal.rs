//! A fast path for the numbers a touch log is made of: plain decimals such as
//! `-179.999999999` or `245.113500`, without an exponent.
//!
//! The digits are read into an integer `m` with `k` digits after the point; when
//! `m ≤ 2⁵³` and `k ≤ 22`, both `m` and `10ᵏ` are exact doubles and one IEEE division
//! rounds `m / 10ᵏ` correctly (Clinger's fast path), which is the value `str::parse`
//! gives. Anything else (an exponent, more digits, `inf`, a stray character) is `None`,
//! and the caller parses the text the general way.

/// Powers of ten that are exact doubles.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The largest integer below which every integer is an exact double.
const EXACT_INTEGER: u64 = 1 << 53;

/// `text` as a plain decimal (`[+-]digits[.digits]`, at least one digit), correctly
/// rounded; `None` when it is not one or the fast path cannot round it exactly.
#[inline]
pub fn parse_plain_decimal(text: &[u8]) -> Option<f64> {
    let (negative, digits) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, text),
    };
    // At most 19 digits and one point: the mantissa then fits a u64 (more digits wrap
    // it, and the count below rejects them).
    if digits.is_empty() || digits.len() > 20 {
        return None;
    }
    let mut mantissa: u64 = 0;
    let mut i = 0;
    while i < digits.len() && digits[i].is_ascii_digit() {
        mantissa = push_digit(mantissa, digits[i]);
        i += 1;
    }
    let integer_digits = i;
    let mut fraction_digits = 0;
    if i < digits.len() {
        if digits[i] != b'.' {
            return None;
        }
        i += 1;
        while i < digits.len() && digits[i].is_ascii_digit() {
            mantissa = push_digit(mantissa, digits[i]);
            i += 1;
        }
        fraction_digits = i - integer_digits - 1;
        if i < digits.len() {
            return None;
        }
    }
    let count = integer_digits + fraction_digits;
    if count == 0 || count > 19 || mantissa > EXACT_INTEGER || fraction_digits >= POW10.len() {
        return None;
    }
    let value = mantissa as f64 / POW10[fraction_digits];
    Some(if negative { -value } else { value })
}

/// `mantissa` followed by the decimal digit `digit` (wrapping: the caller rejects more
/// than 19 digits).
#[inline]
fn push_digit(mantissa: u64, digit: u8) -> u64 {
    mantissa
        .wrapping_mul(10)
        .wrapping_add(u64::from(digit - b'0'))
}
