//! Cutting numbers out of text fast, and quoting text in messages: what the text dialects
//! share.

/// Powers of ten that are exact in an `f64`.
const POW10: [f64; 16] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
];

/// A plain decimal (`-12.345`) the fast way, or `None` for anything else (exponents, long
/// mantissas, `NaN`), which the standard parser then takes.
///
/// With at most 15 digits the mantissa and the power of ten are exact, so one division is
/// correctly rounded: the result is bit-identical to `str::parse::<f64>`.
///
/// ```
/// use kokkaku_readkit::numbers::fast_decimal;
///
/// assert_eq!(fast_decimal("-12.345"), Some(-12.345));
/// assert_eq!(fast_decimal("1e3"), None);
/// ```
#[inline]
pub fn fast_decimal(s: &str) -> Option<f64> {
    let b = s.as_bytes();
    let (negative, digits) = match b.first()? {
        b'-' => (true, &b[1..]),
        b'+' => (false, &b[1..]),
        _ => (false, b),
    };
    let n = digits.len();
    let mut mantissa: u64 = 0;
    let mut i = 0;
    while i < n && digits[i].is_ascii_digit() {
        mantissa = mantissa
            .wrapping_mul(10)
            .wrapping_add(u64::from(digits[i] - b'0'));
        i += 1;
    }
    let mut decimals = 0;
    let point = i < n && digits[i] == b'.';
    if point {
        i += 1;
        let start = i;
        while i < n && digits[i].is_ascii_digit() {
            mantissa = mantissa
                .wrapping_mul(10)
                .wrapping_add(u64::from(digits[i] - b'0'));
            i += 1;
        }
        decimals = i - start;
    }
    // Only digits and one point; at most 15 digits, so the mantissa is exact (no wrap).
    let count = n - usize::from(point);
    if i != n || count == 0 || count > 15 {
        return None;
    }
    let v = mantissa as f64 / POW10[decimals];
    Some(if negative { -v } else { v })
}

/// A cell shortened for a message (24 characters and `…`), so a runaway cell does not flood
/// the diagnostic.
///
/// ```
/// use kokkaku_readkit::numbers::shorten;
///
/// assert_eq!(shorten("12.5"), "12.5");
/// assert_eq!(shorten(&"x".repeat(30)), format!("{}…", "x".repeat(24)));
/// ```
pub fn shorten(s: &str) -> String {
    if s.chars().count() > 24 {
        let head: String = s.chars().take(24).collect();
        format!("{head}…")
    } else {
        s.to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_decimals_match_the_standard_parser() {
        for s in [
            "0",
            "-0.5",
            "30.1714",
            "+12.",
            ".25",
            "123456789012345",
            "-0.000001",
            "999999.999999999",
        ] {
            assert_eq!(fast_decimal(s), Some(s.parse::<f64>().unwrap()), "{s}");
        }
        for s in [
            "1e3",
            "1.2.3",
            "",
            "-",
            ".",
            "1234567890123456",
            "nan",
            "1,5",
        ] {
            assert!(fast_decimal(s).is_none(), "{s}");
        }
    }
}
