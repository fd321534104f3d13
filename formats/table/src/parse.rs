//! Lines, delimiters and cells of a delimited table, over a file held in memory.
//!
//! Everything here is allocation-free so the sniffer can share it; the reader collects cells
//! into one reused buffer per row.

use crate::dialect::Delimiter;

/// A line of the file: its byte offset and its text without the line ending.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Line<'a> {
    pub(crate) offset: usize,
    pub(crate) text: &'a str,
}

/// Walks a text line by line (LF or CR LF).
#[derive(Clone)]
pub(crate) struct Lines<'a> {
    text: &'a str,
    pub(crate) pos: usize,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(text: &'a str) -> Self {
        // A UTF-8 byte order mark is not part of the first line.
        let pos = if text.starts_with('\u{feff}') { 3 } else { 0 };
        Lines { text, pos }
    }

    /// `true` when nothing but blanks is left.
    pub(crate) fn at_end(&self) -> bool {
        self.text[self.pos.min(self.text.len())..].trim().is_empty()
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = Line<'a>;

    fn next(&mut self) -> Option<Line<'a>> {
        if self.pos >= self.text.len() {
            return None;
        }
        let rest = &self.text[self.pos..];
        let (body, advance) = match rest.find('\n') {
            Some(i) => (&rest[..i], i + 1),
            None => (rest, rest.len()),
        };
        let line = Line {
            offset: self.pos,
            text: body.strip_suffix('\r').unwrap_or(body),
        };
        self.pos += advance;
        Some(line)
    }
}

/// The delimiter a header line uses: comma, else TAB, else semicolon, else pipe, else runs of
/// blanks.
pub(crate) fn detect_delimiter(line: &str) -> Delimiter {
    for d in [b',', b'\t', b';', b'|'] {
        if line.as_bytes().contains(&d) {
            return Delimiter::Byte(d);
        }
    }
    Delimiter::Whitespace
}

/// The cells of a line, with their byte offsets in the line. With a delimiter byte, each one
/// ends a cell (so two in a row make an empty cell) and a cell may be `"quoted"`; with
/// [`Delimiter::Whitespace`], runs of blanks separate cells.
pub(crate) struct Cells<'a> {
    line: &'a str,
    pos: usize,
    delimiter: Delimiter,
    done: bool,
}

/// The cells of `line`.
pub(crate) fn cells(line: &str, delimiter: Delimiter) -> Cells<'_> {
    Cells {
        line,
        pos: 0,
        delimiter,
        done: false,
    }
}

impl<'a> Iterator for Cells<'a> {
    type Item = (usize, &'a str);

    fn next(&mut self) -> Option<(usize, &'a str)> {
        if self.done {
            return None;
        }
        let b = self.line.as_bytes();
        match self.delimiter {
            Delimiter::Whitespace => {
                let mut i = self.pos;
                while i < b.len() && (b[i] == b' ' || b[i] == b'\t') {
                    i += 1;
                }
                if i >= b.len() {
                    self.done = true;
                    return None;
                }
                let start = i;
                while i < b.len() && b[i] != b' ' && b[i] != b'\t' {
                    i += 1;
                }
                self.pos = i;
                Some((start, &self.line[start..i]))
            }
            Delimiter::Byte(d) => {
                let start = self.pos;
                let mut i = start;
                while i < b.len() && b[i] == b' ' {
                    i += 1;
                }
                if i < b.len() && b[i] == b'"' {
                    // A quoted cell runs to its closing quote (`""` is a quote inside).
                    i += 1;
                    while i < b.len() {
                        if b[i] == b'"' {
                            if b.get(i + 1) == Some(&b'"') {
                                i += 2;
                                continue;
                            }
                            i += 1;
                            break;
                        }
                        i += 1;
                    }
                }
                while i < b.len() && b[i] != d {
                    i += 1;
                }
                if i >= b.len() {
                    self.done = true;
                } else {
                    self.pos = i + 1;
                }
                Some((start, &self.line[start..i.min(b.len())]))
            }
        }
    }
}

/// What a data cell holds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Value {
    Number(f64),
    /// Empty or `NaN`: nothing measured.
    Missing,
    /// Not a number.
    Damaged,
}

/// A data cell's value (blanks and quotes around it ignored).
#[inline]
pub(crate) fn value(cell: &str) -> Value {
    // Nearly every cell is a plain number without blanks: try that first.
    if let Some(v) = fast_decimal(cell) {
        return Value::Number(v);
    }
    let mut t = cell.trim_matches(' ');
    if t.len() >= 2 && t.starts_with('"') && t.ends_with('"') {
        t = t[1..t.len() - 1].trim();
    }
    if t.is_empty() {
        return Value::Missing;
    }
    if let Some(v) = fast_decimal(t) {
        return Value::Number(v);
    }
    match t.parse::<f64>() {
        Ok(v) if v.is_nan() => Value::Missing,
        Ok(v) => Value::Number(v),
        Err(_) => match t {
            "true" | "TRUE" | "True" => Value::Number(1.0),
            "false" | "FALSE" | "False" => Value::Number(0.0),
            _ => Value::Damaged,
        },
    }
}

/// Powers of ten that are exact in an `f64`.
const POW10: [f64; 16] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
];

/// A plain decimal (`-12.345`) the fast way, or `None` for anything else (exponents, long
/// mantissas, `NaN`), which the standard parser then takes.
///
/// With at most 15 digits the mantissa and the power of ten are exact, so one division is
/// correctly rounded: the result is bit-identical to `str::parse::<f64>`.
#[inline]
pub(crate) fn fast_decimal(s: &str) -> Option<f64> {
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

    fn texts(line: &str, d: Delimiter) -> Vec<&str> {
        cells(line, d).map(|c| c.1).collect()
    }

    #[test]
    fn cells_by_delimiter() {
        assert_eq!(texts("a,,b", Delimiter::Byte(b',')), ["a", "", "b"]);
        assert_eq!(
            texts("\"x, y\",z", Delimiter::Byte(b',')),
            ["\"x, y\"", "z"]
        );
        assert_eq!(texts("  a \t b  ", Delimiter::Whitespace), ["a", "b"]);
        assert_eq!(texts("", Delimiter::Byte(b',')), [""]);
        assert_eq!(cells("a;b", Delimiter::Byte(b';')).nth(1), Some((2, "b")));
    }

    #[test]
    fn delimiters() {
        assert_eq!(detect_delimiter("a,b\tc"), Delimiter::Byte(b','));
        assert_eq!(detect_delimiter("a\tb"), Delimiter::Byte(b'\t'));
        assert_eq!(detect_delimiter("a b"), Delimiter::Whitespace);
    }

    #[test]
    fn values() {
        assert_eq!(value(" 1.5"), Value::Number(1.5));
        assert_eq!(value("\"2\""), Value::Number(2.0));
        assert_eq!(value(""), Value::Missing);
        assert_eq!(value("nan"), Value::Missing);
        assert_eq!(value("abc"), Value::Damaged);
    }

    #[test]
    fn lines_strip_cr_and_bom() {
        let v: Vec<&str> = Lines::new("\u{feff}a\r\nb\n").map(|l| l.text).collect();
        assert_eq!(v, ["a", "b"]);
    }
}
