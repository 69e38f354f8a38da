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
    // At most 19 digits and one point: the mantissa then fits a u64.
    if digits.is_empty() || digits.len() > 20 {
        return None;
    }
    let mut mantissa: u64 = 0;
    let mut i = 0;
    while i < digits.len() && digits[i].is_ascii_digit() {
        mantissa = mantissa * 10 + u64::from(digits[i] - b'0');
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
            mantissa = mantissa * 10 + u64::from(digits[i] - b'0');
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

#[cfg(test)]
mod tests {
    use super::parse_plain_decimal;

    /// The fast path agrees with `str::parse` bit for bit wherever it answers, and
    /// answers for the plain decimals of a log.
    #[test]
    fn agrees_with_the_standard_parser() {
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let alphabet = b"0123456789.-+e";
        let mut answered = 0;
        for _ in 0..200_000 {
            let len = 1 + (next() % 22) as usize;
            let text: Vec<u8> = (0..len)
                .map(|i| {
                    let r = next();
                    // Mostly digits, a point now and then, a sign or exponent rarely.
                    let k = if i == 0 && r % 7 == 0 {
                        10 + (r % 3) as usize
                    } else if r % 9 == 0 {
                        10
                    } else if r % 101 == 0 {
                        13
                    } else {
                        (r % 10) as usize
                    };
                    alphabet[k]
                })
                .collect();
            let s = std::str::from_utf8(&text).unwrap();
            let fast = parse_plain_decimal(&text);
            let std = s.parse::<f64>().ok();
            if let Some(v) = fast {
                answered += 1;
                assert_eq!(Some(v.to_bits()), std.map(f64::to_bits), "{s}");
            }
        }
        assert!(answered > 50_000, "{answered}");
        for s in [
            "-179.999999999",
            "245.113500",
            "0",
            "-0.000",
            "1.",
            ".5",
            "+3.25",
        ] {
            let v = parse_plain_decimal(s.as_bytes()).expect(s);
            assert_eq!(v.to_bits(), s.parse::<f64>().unwrap().to_bits(), "{s}");
        }
        for s in [
            "", ".", "-", "1e3", "inf", "NaN", "1.2.3", "12,5", " 1", "1 ",
        ] {
            assert_eq!(parse_plain_decimal(s.as_bytes()), None, "{s}");
        }
    }
}
