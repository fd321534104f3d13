//! Cutting numbers out of text fast, and quoting text in messages: what the text dialects
//! share.
//!
//! The text readers spend most of their time turning short decimals (`-12.3456`,
//! `1.02500E+01`) into floats. [`scan_f64`] reads the common form — sign, digits, `.`, digits,
//! optional exponent — in one pass with Clinger's fast path: when the digits make an integer
//! `m ≤ 2⁵³` and the power of ten `10^e` has `|e| ≤ 22`, both are exact doubles, so the one
//! multiplication or division between them is correctly rounded, which is what the standard
//! parser returns. Anything else (more digits, far exponents, `inf`, `NaN`, blanks) is left to
//! the standard parser by [`parse_f64`], so every result is bit-identical to
//! `str::parse::<f64>` (and likewise for `f32`).
//!
//! [`find_byte`] is the line and cell splitter's search: eight bytes per step.

/// Powers of ten that are exact in an `f64` (5²² < 2⁵³).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Powers of ten that are exact in an `f32` (5¹⁰ < 2²⁴).
const POW10_F32: [f32; 11] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];

/// The largest mantissa an `f64` holds exactly.
const MAX_EXACT_F64: u64 = 1 << 53;

/// The largest mantissa an `f32` holds exactly.
const MAX_EXACT_F32: u64 = 1 << 24;

/// A decimal cut into its parts: `(-1)^negative · mantissa · 10^exp`, `len` bytes long.
#[derive(Clone, Copy, Debug)]
struct Decimal {
    negative: bool,
    mantissa: u64,
    exp: i32,
    len: usize,
}

/// Cuts the longest number of the fast form at the start of `b`:
/// `[+-] digit* ["." digit*] [("e"|"E") [+-] digit+]`, at least one mantissa digit, at most
/// 19 of them (so `u64` holds the mantissa). `None` when `b` does not start with one, or the
/// exponent marker has no digits (`1e`, `1e+`: the standard parser refuses those too).
#[inline]
fn cut(b: &[u8]) -> Option<Decimal> {
    let n = b.len();
    let mut i = 0;
    let mut negative = false;
    if let Some(&s) = b.first()
        && (s == b'-' || s == b'+')
    {
        negative = s == b'-';
        i = 1;
    }
    let mut mantissa: u64 = 0;
    let start = i;
    while i < n {
        let d = b[i].wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        // Wrapping: more than 19 digits are refused below, before the value is used.
        mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    let integer = i - start;
    let mut fraction = 0;
    if i < n && b[i] == b'.' {
        i += 1;
        let first = i;
        while i < n {
            let d = b[i].wrapping_sub(b'0');
            if d > 9 {
                break;
            }
            mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(d));
            i += 1;
        }
        fraction = i - first;
    }
    let digits = integer + fraction;
    if digits == 0 || digits > 19 {
        return None;
    }
    // At most 19 digits got here, so the cast keeps the count.
    let mut exp = -i32::from(fraction as u8);
    if i < n && (b[i] | 0x20) == b'e' {
        i += 1;
        let mut exp_negative = false;
        if i < n && (b[i] == b'-' || b[i] == b'+') {
            exp_negative = b[i] == b'-';
            i += 1;
        }
        let first = i;
        let mut e: i32 = 0;
        while i < n {
            let d = b[i].wrapping_sub(b'0');
            if d > 9 {
                break;
            }
            // Saturates far beyond the fast range; such numbers go to the standard parser.
            if e < 100_000 {
                e = e * 10 + i32::from(d);
            }
            i += 1;
        }
        if i == first {
            return None;
        }
        exp += if exp_negative { -e } else { e };
    }
    Some(Decimal {
        negative,
        mantissa,
        exp,
        len: i,
    })
}

impl Decimal {
    /// The correctly rounded `f64`, when the fast path gives it.
    #[inline]
    fn to_f64(self) -> Option<f64> {
        let v = if self.mantissa == 0 {
            // Zero times any power of ten is zero, as the standard parser says.
            0.0
        } else if self.mantissa > MAX_EXACT_F64 {
            return None;
        } else {
            let m = self.mantissa as f64;
            match self.exp {
                0..=22 => m * POW10[self.exp as usize],
                -22..=-1 => m / POW10[self.exp.unsigned_abs() as usize],
                _ => return None,
            }
        };
        Some(if self.negative { -v } else { v })
    }

    /// The correctly rounded `f32`, when the fast path gives it: the same argument in single
    /// precision (rounding an `f64` result to `f32` would round twice).
    #[inline]
    fn to_f32(self) -> Option<f32> {
        let v = if self.mantissa == 0 {
            0.0
        } else if self.mantissa > MAX_EXACT_F32 {
            return None;
        } else {
            let m = self.mantissa as f32;
            match self.exp {
                0..=10 => m * POW10_F32[self.exp as usize],
                -10..=-1 => m / POW10_F32[self.exp.unsigned_abs() as usize],
                _ => return None,
            }
        };
        Some(if self.negative { -v } else { v })
    }
}

/// The number of the fast form at the start of `b` and its length in bytes, or `None` when
/// `b` does not start with one or it needs the full parser (over 19 digits, a mantissa above
/// 2⁵³ or a power of ten beyond 10²²). The caller checks that the byte after it ends the
/// cell; then the value is bit-identical to `str::parse::<f64>` of the cell.
///
/// ```
/// use kokkaku_readkit::numbers::scan_f64;
///
/// assert_eq!(scan_f64(b"-12.345,7"), Some((-12.345, 7)));
/// assert_eq!(scan_f64(b"1.025E+01 "), Some((10.25, 9)));
/// assert_eq!(scan_f64(b"nan"), None);
/// ```
#[inline]
pub fn scan_f64(b: &[u8]) -> Option<(f64, usize)> {
    let d = cut(b)?;
    Some((d.to_f64()?, d.len))
}

/// [`scan_f64`] in single precision: bit-identical to `str::parse::<f32>` of the cell.
#[inline]
pub fn scan_f32(b: &[u8]) -> Option<(f32, usize)> {
    let d = cut(b)?;
    Some((d.to_f32()?, d.len))
}

/// The whole of `b` as a number of the fast form, or `None` (then the standard parser
/// decides; see [`parse_f64`]).
///
/// ```
/// use kokkaku_readkit::numbers::fast_f64;
///
/// assert_eq!(fast_f64(b"30.1714"), Some(30.1714));
/// assert_eq!(fast_f64(b"1e3"), Some(1000.0));
/// assert_eq!(fast_f64(b" 1"), None);
/// ```
#[inline]
pub fn fast_f64(b: &[u8]) -> Option<f64> {
    match scan_f64(b) {
        Some((v, len)) if len == b.len() => Some(v),
        _ => None,
    }
}

/// [`fast_f64`] in single precision.
#[inline]
pub fn fast_f32(b: &[u8]) -> Option<f32> {
    match scan_f32(b) {
        Some((v, len)) if len == b.len() => Some(v),
        _ => None,
    }
}

/// `b` as `str::parse::<f64>` reads it (`None` where that fails, or `b` is not UTF-8), the
/// common short forms without the standard parser's overhead.
///
/// ```
/// use kokkaku_readkit::numbers::parse_f64;
///
/// assert_eq!(parse_f64(b"-0.6018"), Some(-0.6018));
/// assert_eq!(parse_f64(b"12345678901234567890"), Some(12345678901234567890.0));
/// assert!(parse_f64(b"NaN").is_some_and(f64::is_nan));
/// assert_eq!(parse_f64(b"1,5"), None);
/// ```
#[inline]
pub fn parse_f64(b: &[u8]) -> Option<f64> {
    fast_f64(b).or_else(|| std::str::from_utf8(b).ok()?.parse().ok())
}

/// `b` as `str::parse::<f32>` reads it.
#[inline]
pub fn parse_f32(b: &[u8]) -> Option<f32> {
    fast_f32(b).or_else(|| std::str::from_utf8(b).ok()?.parse().ok())
}

/// A number of the fast form filling all of `s` (see [`fast_f64`]), or `None` for anything
/// else (blanks, `NaN`, over 19 digits), which the standard parser then takes.
///
/// ```
/// use kokkaku_readkit::numbers::fast_decimal;
///
/// assert_eq!(fast_decimal("-12.345"), Some(-12.345));
/// assert_eq!(fast_decimal("nan"), None);
/// ```
#[inline]
pub fn fast_decimal(s: &str) -> Option<f64> {
    fast_f64(s.as_bytes())
}

/// The first `needle` in `hay`, eight bytes per step (the SWAR zero-byte test: in `w − 0x01…`
/// a byte borrows exactly where `w` has a zero byte or a borrow arrives from below, so the
/// lowest flagged byte is the first match).
///
/// ```
/// use kokkaku_readkit::numbers::find_byte;
///
/// assert_eq!(find_byte(b'\n', b"0.5,1.5\r\n2"), Some(8));
/// assert_eq!(find_byte(b'\n', b"no newline"), None);
/// ```
#[inline]
pub fn find_byte(needle: u8, hay: &[u8]) -> Option<usize> {
    const LO: u64 = 0x0101_0101_0101_0101;
    const HI: u64 = 0x8080_8080_8080_8080;
    let pattern = LO * u64::from(needle);
    let (words, tail) = hay.as_chunks::<8>();
    for (k, w) in words.iter().enumerate() {
        let x = u64::from_le_bytes(*w) ^ pattern;
        let hit = x.wrapping_sub(LO) & !x & HI;
        if hit != 0 {
            return Some(8 * k + (hit.trailing_zeros() / 8) as usize);
        }
    }
    tail.iter()
        .position(|b| *b == needle)
        .map(|i| 8 * words.len() + i)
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
    use proptest::prelude::*;

    /// `parse_f64` and `parse_f32` against the standard parser, bit for bit (NaN as NaN).
    fn same_as_std(s: &str) {
        let want: Option<f64> = s.parse().ok();
        let got = parse_f64(s.as_bytes());
        assert_eq!(
            got.map(|v| if v.is_nan() { u64::MAX } else { v.to_bits() }),
            want.map(|v| if v.is_nan() { u64::MAX } else { v.to_bits() }),
            "f64 {s:?}"
        );
        let want: Option<f32> = s.parse().ok();
        let got = parse_f32(s.as_bytes());
        assert_eq!(
            got.map(|v| if v.is_nan() { u32::MAX } else { v.to_bits() }),
            want.map(|v| if v.is_nan() { u32::MAX } else { v.to_bits() }),
            "f32 {s:?}"
        );
        // The fast form never claims what the standard parser refuses or reads otherwise.
        if let Some(v) = fast_f64(s.as_bytes()) {
            assert_eq!(
                Some(v.to_bits()),
                s.parse::<f64>().ok().map(f64::to_bits),
                "{s:?}"
            );
        }
    }

    #[test]
    fn edge_cases_match_the_standard_parser() {
        for s in [
            "0",
            "-0",
            "+0",
            "-0.0",
            "0e999999999",
            "-0e-999999999",
            "-0.5",
            "30.1714",
            "+12.",
            "12.e3",
            ".25",
            ".e1",
            ".",
            "",
            "-",
            "+",
            "e5",
            "1e",
            "1e+",
            "1E-",
            "1e5",
            "1E+22",
            "1e23",
            "1e-22",
            "1e-23",
            "9007199254740992",
            "9007199254740993",
            "9007199254740993e-5",
            "123456789012345678",
            "1234567890123456789",
            "12345678901234567890",
            "0.000000000000000000001",
            "0000000000000000000001",
            "1.7976931348623157e308",
            "1.8e308",
            "4.9e-324",
            "2.5e-324",
            "16777216",
            "16777217",
            "16777217e-3",
            "3.4028235e38",
            "1.02500E+01",
            "-2.50000E-01",
            "1.0x",
            "1,5",
            "1.2.3",
            " 1",
            "1 ",
            "nan",
            "NaN",
            "inf",
            "-infinity",
            "0x10",
            "１",
            "1_000",
        ] {
            same_as_std(s);
        }
    }

    #[test]
    fn scans_stop_where_the_number_does() {
        assert_eq!(scan_f64(b"12.5\t3"), Some((12.5, 4)));
        assert_eq!(scan_f64(b"-1.5e2,"), Some((-150.0, 6)));
        // An exponent marker without digits is no number, whatever follows.
        assert_eq!(scan_f64(b"1e,"), None);
        assert_eq!(scan_f64(b"-,"), None);
        assert_eq!(scan_f32(b"0.25 x"), Some((0.25, 4)));
        // The forms the dialects write take the fast path; the rest are left to std.
        for s in [
            "30.1714",
            "-0.6018",
            "1.02500E+01",
            "+12.",
            ".25",
            "9007199254740992",
        ] {
            assert!(fast_f64(s.as_bytes()).is_some(), "{s}");
        }
        for s in [
            "1e23",
            "9007199254740993",
            "12345678901234567890",
            "inf",
            "-",
        ] {
            assert!(fast_f64(s.as_bytes()).is_none(), "{s}");
        }
        assert_eq!(fast_f32(b"16777216"), Some(16_777_216.0));
        assert_eq!(fast_f32(b"16777217"), None);
    }

    #[test]
    fn bytes_are_found_like_position() {
        let hay: Vec<u8> = (0..200u8).map(|i| i.wrapping_mul(37)).collect();
        for needle in 0..=255u8 {
            for start in [0, 1, 7, 8, 9, 63] {
                let h = &hay[start..];
                assert_eq!(
                    find_byte(needle, h),
                    h.iter().position(|b| *b == needle),
                    "{needle} from {start}"
                );
            }
        }
        // A match just after a byte one below the needle (the borrow case).
        assert_eq!(find_byte(b'\n', b"\t\n\t\t\t\t\t\t\t\t"), Some(1));
        assert_eq!(find_byte(0x80, &[0x7f, 0x80]), Some(1));
        assert_eq!(find_byte(0, &[1, 1, 1, 1, 1, 1, 1, 1, 0]), Some(8));
    }

    /// Random decimals in the shapes the text dialects write, and around them.
    fn decimal() -> impl Strategy<Value = String> {
        (
            prop_oneof![Just(""), Just("-"), Just("+")],
            "[0-9]{0,20}",
            prop::option::of("[0-9]{0,20}"),
            prop::option::of((
                prop_oneof![Just("e"), Just("E")],
                prop_oneof![Just(""), Just("-"), Just("+")],
                "[0-9]{0,4}",
            )),
        )
            .prop_map(|(sign, int, frac, exp)| {
                let mut s = format!("{sign}{int}");
                if let Some(f) = frac {
                    s.push('.');
                    s.push_str(&f);
                }
                if let Some((e, es, d)) = exp {
                    s.push_str(e);
                    s.push_str(es);
                    s.push_str(&d);
                }
                s
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]

        #[test]
        fn random_decimals_match_the_standard_parser(s in decimal()) {
            same_as_std(&s);
        }

        #[test]
        fn printed_floats_read_back_exactly(v in any::<f64>(), decimals in 0usize..12) {
            same_as_std(&format!("{v}"));
            same_as_std(&format!("{v:e}"));
            same_as_std(&format!("{v:.decimals$}"));
            same_as_std(&format!("{v:.decimals$E}"));
            same_as_std(&format!("{}", v as f32));
        }

        #[test]
        fn arbitrary_bytes_match_the_standard_parser(s in "[-+.eE0-9a-z ]{0,12}") {
            same_as_std(&s);
        }
    }
}
