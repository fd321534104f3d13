//! Lines, delimiters and cells of a delimited table, over a file held in memory.
//!
//! Everything here is allocation-free so the sniffer can share it; the reader collects cells
//! into one reused buffer per row.

use kokkaku_readkit::numbers::fast_decimal;
use kokkaku_readkit::text::missing_value_word;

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

/// A data row's cell: its byte offset in the line, its text, and its number when the fast
/// scan read it (`None`: [`value`] decides).
pub(crate) type RowCell<'a> = (usize, &'a str, Option<f64>);

/// The cells of a data row into `out` (cleared first), as [`cells`] cuts them, with the plain
/// numbers already read.
///
/// One pass for the common cell: where a cell starts with a number of the fast form that ends
/// exactly at the delimiter (or the line end), that number is the whole cell — the same text
/// [`cells`] would cut — and its value is bit-identical to what [`value`] would give. Any
/// other cell (blanks, quotes, `NaN`, text) is cut by [`Cells`] itself and left to [`value`].
pub(crate) fn row_cells<'a>(line: &'a str, delimiter: Delimiter, out: &mut Vec<RowCell<'a>>) {
    out.clear();
    let b = line.as_bytes();
    // A delimiter that can be part of a number (a dialect may name any byte) would be read
    // into it: then every cell takes the slow path.
    let fast = match delimiter {
        Delimiter::Byte(d) => !(d.is_ascii_digit() || b"+-.eE".contains(&d)),
        Delimiter::Whitespace => true,
    };
    let mut pos = 0;
    loop {
        let start = match delimiter {
            Delimiter::Whitespace => {
                let mut i = pos;
                while i < b.len() && (b[i] == b' ' || b[i] == b'\t') {
                    i += 1;
                }
                if i >= b.len() {
                    return;
                }
                i
            }
            // A delimited cell's leading blanks and quotes are the slow path's.
            Delimiter::Byte(_) => pos,
        };
        if fast && let Some((v, len)) = kokkaku_readkit::numbers::scan_f64(&b[start..]) {
            let end = start + len;
            let ends_cell = match delimiter {
                Delimiter::Whitespace => end == b.len() || b[end] == b' ' || b[end] == b'\t',
                Delimiter::Byte(d) => end == b.len() || b[end] == d,
            };
            if ends_cell {
                out.push((start, &line[start..end], Some(v)));
                if end == b.len() {
                    return;
                }
                // Past the delimiter; for blanks the next round skips the rest of the run.
                pos = end + usize::from(matches!(delimiter, Delimiter::Byte(_)));
                continue;
            }
        }
        let mut slow = Cells {
            line,
            pos,
            delimiter,
            done: false,
        };
        let Some((at, cell)) = slow.next() else {
            return;
        };
        out.push((at, cell, None));
        if slow.done {
            return;
        }
        pos = slow.pos;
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
            // `NA`, `#N/A`, `-1.#IND00`: written for a value that is not there.
            _ if missing_value_word(t) => Value::Missing,
            _ => Value::Damaged,
        },
    }
}

/// A data cell's value in a table written with decimal commas (European spreadsheets:
/// `;`-separated, `-1,25`): the one comma is the decimal point. A cell with a point as well, or
/// with two commas, is not a number in that locale (`1.234,5` would need a thousands rule no
/// tracker log has); everything else reads as [`value`] reads it.
pub(crate) fn value_decimal_comma(cell: &str) -> Value {
    let t = cell.trim_matches(' ');
    let t = t
        .strip_prefix('"')
        .and_then(|q| q.strip_suffix('"'))
        .map_or(t, str::trim);
    let b = t.as_bytes();
    let Some(at) = b.iter().position(|&c| c == b',') else {
        return value(cell);
    };
    if b.contains(&b'.') || b[at + 1..].contains(&b',') || b.len() > 64 {
        return Value::Damaged;
    }
    // A number is short: swap the comma on the stack, then read as usual.
    let mut buf = [0u8; 64];
    buf[..b.len()].copy_from_slice(b);
    buf[at] = b'.';
    match std::str::from_utf8(&buf[..b.len()]) {
        Ok(s)
            if s.bytes()
                .all(|c| c.is_ascii_digit() || b"+-.eE".contains(&c)) =>
        {
            value(s)
        }
        _ => Value::Damaged,
    }
}

/// A time-of-day cell (`12:03:04.125`, `03:04.5`: hours, minutes, seconds, or minutes and
/// seconds, as loggers stamp rows with the wall clock) in seconds since midnight; `None` for
/// anything else, which is left to [`value`].
pub(crate) fn clock_seconds(cell: &str) -> Option<f64> {
    let t = cell.trim_matches(' ').trim_matches('"');
    if !t.contains(':') || t.len() > 32 {
        return None;
    }
    let parts: Vec<&str> = t.split(':').collect();
    if !(2..=3).contains(&parts.len()) {
        return None;
    }
    let (whole, last) = parts.split_at(parts.len() - 1);
    let mut secs = 0.0;
    for (i, p) in whole.iter().enumerate() {
        let n: u32 = (!p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()))
            .then(|| p.parse().ok())
            .flatten()?;
        // Minutes after hours must be below 60.
        if i > 0 && n >= 60 {
            return None;
        }
        secs = secs * 60.0 + f64::from(n);
    }
    let s = last[0];
    if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit() || b == b'.') {
        return None;
    }
    let v: f64 = s.parse().ok()?;
    (v < 60.0).then_some(secs * 60.0 + v)
}

/// Whether a data row looks written with decimal commas: at least one cell is a number with
/// one comma for its point (`12,5`, `-0,0250`) and no cell is a number with a decimal point.
/// Only asked of tables whose delimiter is not the comma.
pub(crate) fn looks_decimal_comma(line: &str, delimiter: Delimiter) -> bool {
    let (mut comma, mut point) = (0usize, 0usize);
    for (_, cell) in cells(line, delimiter) {
        let t = cell.trim_matches(' ').trim_matches('"');
        if t.contains(',') {
            if matches!(value_decimal_comma(t), Value::Number(_)) {
                comma += 1;
            }
        } else if t.contains('.') && matches!(value(t), Value::Number(v) if v.is_finite()) {
            point += 1;
        }
    }
    comma > 0 && point == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texts(line: &str, d: Delimiter) -> Vec<&str> {
        cells(line, d).map(|c| c.1).collect()
    }

    #[test]
    fn decimal_commas() {
        assert_eq!(value_decimal_comma("-1,25"), Value::Number(-1.25));
        assert_eq!(value_decimal_comma(" \"0,5\" "), Value::Number(0.5));
        assert_eq!(value_decimal_comma("12"), Value::Number(12.0));
        assert_eq!(value_decimal_comma("1,5e2"), Value::Number(150.0));
        assert_eq!(value_decimal_comma(""), Value::Missing);
        assert_eq!(value_decimal_comma("1.234,5"), Value::Damaged);
        assert_eq!(value_decimal_comma("1,2,3"), Value::Damaged);
        assert_eq!(value_decimal_comma("a,b"), Value::Damaged);
        assert_eq!(clock_seconds("12:03:04.125"), Some(43_384.125));
        assert_eq!(clock_seconds(" 03:04.5"), Some(184.5));
        assert_eq!(clock_seconds("1:75:00"), None);
        assert_eq!(clock_seconds("12:03:61"), None);
        assert_eq!(clock_seconds("1.5"), None);
        assert_eq!(clock_seconds("a:b"), None);
        assert_eq!(value("NA"), Value::Missing);
        assert_eq!(value(" -1.#IND00"), Value::Missing);
        assert_eq!(value("#N/A"), Value::Missing);
        let semi = Delimiter::Byte(b';');
        assert!(looks_decimal_comma("0;0,0167;1,50;-2", semi));
        assert!(!looks_decimal_comma("0;0.0167;1,50", semi));
        assert!(!looks_decimal_comma("0;1;2", semi));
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
    fn row_cells_carry_the_plain_numbers() {
        let mut out = Vec::new();
        row_cells("1.5,-2e1, 3,\"4\",x,", Delimiter::Byte(b','), &mut out);
        assert_eq!(
            out,
            [
                (0, "1.5", Some(1.5)),
                (4, "-2e1", Some(-20.0)),
                (9, " 3", None),
                (12, "\"4\"", None),
                (16, "x", None),
                (18, "", None),
            ]
        );
        row_cells("  7\t8 x ", Delimiter::Whitespace, &mut out);
        assert_eq!(
            out,
            [(2, "7", Some(7.0)), (4, "8", Some(8.0)), (6, "x", None)]
        );
        // A delimiter a number could contain leaves every cell to the slow path.
        row_cells("1e2", Delimiter::Byte(b'e'), &mut out);
        assert_eq!(out, [(0, "1", None), (2, "2", None)]);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(4000))]

        /// The fast cutter cuts the cells [`cells`] cuts, and its numbers are [`value`]'s.
        #[test]
        fn row_cells_agree_with_cells_and_value(
            line in "[-+0-9.eE ,;\t\"xa]{0,40}",
            d in proptest::sample::select(vec![Some(b','), Some(b';'), Some(b'\t'), Some(b' '), Some(b'e'), Some(b'.'), None]),
        ) {
            let delimiter = d.map_or(Delimiter::Whitespace, Delimiter::Byte);
            let mut fast = Vec::new();
            row_cells(&line, delimiter, &mut fast);
            let slow: Vec<(usize, &str)> = cells(&line, delimiter).collect();
            let cut: Vec<(usize, &str)> = fast.iter().map(|c| (c.0, c.1)).collect();
            proptest::prop_assert_eq!(&cut, &slow);
            for (_, text, v) in &fast {
                if let Some(v) = v {
                    proptest::prop_assert_eq!(Value::Number(*v), value(text));
                    proptest::prop_assert_eq!(v.to_bits(), text.parse::<f64>().map(f64::to_bits).ok().unwrap_or(!0));
                }
            }
        }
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
