//! The FASTRAK / ISOTRAK ASCII record grammar, one function per rule.
//!
//! A record is one line: the 3-byte header (`0`, station, error byte), then the items of the
//! station's output list as fixed-width cells, then CR LF. Numbers are 7 characters wide in
//! original precision (`Sxxx.xx`, `Sx.xxxx`) and 13 in extended precision (`Sx.xxxxxESxx `),
//! so two numbers may touch (`  45.00-170.25`): cells are cut by width, never by blanks.

use glam::{DMat3, DQuat, DVec3};
use kokkaku_readkit::polhemus::{Item, ListItem, lists_for_count, sane_orientation};
use kokkaku_readkit::rotation::quat_from_euler_zyx_deg;
use nom::Parser;
use nom::character::complete::{anychar, char as chr, satisfy};
use nom::error::context;

use crate::error::{PResult, RecordError};

/// Width of an original-precision number.
pub(crate) const ORIGINAL: usize = 7;
/// Width of an extended-precision number, its trailing blank included.
pub(crate) const EXTENDED: usize = 13;

/// Powers of ten that are exact in an `f64`.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// `number := blank* [sign blank*] digit* ["." digit*] [("E"|"e") [sign] digit+] blank*`,
/// at least one digit; the whole cell must be consumed.
///
/// Hand-written because it runs for nearly every byte of a file. The result is correctly
/// rounded (one exact integer divided by an exact power of ten) whenever the digits make at
/// most 2⁵³ and the power is within 10²² — always so in the dialect's 7- and 13-character
/// cells. At most 19 bytes.
#[inline]
pub(crate) fn number(cell: &[u8]) -> Option<f64> {
    let n = cell.len();
    let mut i = 0;
    while i < n && cell[i] == b' ' {
        i += 1;
    }
    let mut negative = false;
    if i < n && (cell[i] == b'-' || cell[i] == b'+') {
        negative = cell[i] == b'-';
        i += 1;
        while i < n && cell[i] == b' ' {
            i += 1;
        }
    }
    // A cell holds at most 18 digits, so the mantissa cannot overflow (longer input is no
    // cell of this dialect).
    if n > 19 {
        return None;
    }
    let mut mantissa: u64 = 0;
    let mut digits = 0;
    let mut exp: i32 = 0;
    while i < n && cell[i].is_ascii_digit() {
        mantissa = mantissa * 10 + u64::from(cell[i] - b'0');
        digits += 1;
        i += 1;
    }
    if i < n && cell[i] == b'.' {
        i += 1;
        while i < n && cell[i].is_ascii_digit() {
            mantissa = mantissa * 10 + u64::from(cell[i] - b'0');
            digits += 1;
            exp -= 1;
            i += 1;
        }
    }
    if digits == 0 {
        return None;
    }
    if i < n && (cell[i] == b'E' || cell[i] == b'e') {
        i += 1;
        let mut exp_negative = false;
        if i < n && (cell[i] == b'-' || cell[i] == b'+') {
            exp_negative = cell[i] == b'-';
            i += 1;
        }
        let mut e: i32 = 0;
        let mut exp_digits = 0;
        while i < n && cell[i].is_ascii_digit() && exp_digits < 3 {
            e = e * 10 + i32::from(cell[i] - b'0');
            exp_digits += 1;
            i += 1;
        }
        if exp_digits == 0 {
            return None;
        }
        exp += if exp_negative { -e } else { e };
    }
    while i < n && cell[i] == b' ' {
        i += 1;
    }
    if i != n {
        return None;
    }
    let m = mantissa as f64;
    let v = match usize::try_from(exp.unsigned_abs()) {
        Ok(k) if k < POW10.len() => {
            if exp >= 0 {
                m * POW10[k]
            } else {
                m / POW10[k]
            }
        }
        _ => m * 10f64.powi(exp),
    };
    Some(if negative { -v } else { v })
}

/// A station character: `1`–`9`, then `A`–`F` for 10–15 (`InterSense` Fastrak-compatible
/// units number their stations in hex).
pub(crate) fn station_number(c: u8) -> Option<u8> {
    match c {
        b'1'..=b'9' => Some(c - b'0'),
        b'A'..=b'F' => Some(c - b'A' + 10),
        b'a'..=b'f' => Some(c - b'a' + 10),
        _ => None,
    }
}

/// The station character of a station number (the inverse of [`station_number`]).
pub(crate) fn station_char(n: u8) -> Option<u8> {
    match n {
        1..=9 => Some(b'0' + n),
        10..=15 => Some(b'A' + n - 10),
        _ => None,
    }
}

/// `record_header := "0" station error`, the error byte any character (space = none).
pub(crate) fn record_header(input: &[u8]) -> PResult<'_, (u8, u8)> {
    let station = satisfy(|c| c.is_ascii() && station_number(c as u8).is_some());
    let (rest, (_, s, e)) = (
        context("a record starting with `0`", chr('0')),
        context("a station number 1-9 or A-F", station),
        context("an error byte", anychar),
    )
        .parse(input)?;
    let e = u8::try_from(e).unwrap_or(b'?');
    Ok((rest, (s as u8, e)))
}

/// `status_record := "2" station "S" blank* hex hex hex …`: the 3-hex-digit configuration
/// code, whose bit 1 says centimetres (1) or inches (0). **UNCONFIRMED** beyond the manual's
/// description of the code; see the README.
pub(crate) fn status_record(input: &[u8]) -> PResult<'_, (u8, u16)> {
    let station = satisfy(|c| c.is_ascii() && station_number(c as u8).is_some());
    let hex = || satisfy(|c| c.is_ascii_hexdigit());
    let (rest, (_, s, _, _, a, b, c)) = (
        chr('2'),
        station,
        chr('S'),
        nom::character::complete::space0,
        hex(),
        hex(),
        hex(),
    )
        .parse(input)?;
    let digit = |c: char| c.to_digit(16).unwrap_or(0) as u16;
    Ok((rest, (s as u8, digit(a) << 8 | digit(b) << 4 | digit(c))))
}

/// `cell := number` over exactly `width` bytes.
///
/// Written out rather than as `context("a number", map_opt(take(width), number))`: it runs
/// for every number of a file, and the combinators do not inline across the crate boundary
/// (the text dialects' 200 MB/s budget is about 30 ns per number). The unit tests hold it to
/// the combinator form.
#[inline]
fn cell(width: usize) -> impl Fn(&[u8]) -> PResult<'_, f64> {
    move |input: &[u8]| match input.split_at_checked(width) {
        Some((c, rest)) => {
            number(c)
                .map(|v| (rest, v))
                .ok_or(nom::Err::Error(crate::error::RecordError {
                    rest: input,
                    expected: "a number",
                }))
        }
        None => Err(nom::Err::Error(crate::error::RecordError {
            rest: input,
            expected: "a number",
        })),
    }
}

/// A station's record layout: its output list without the final CR LF.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Layout {
    pub(crate) items: Vec<ListItem>,
    /// The item the orientation comes from ([`Layout::orientation_source`]), found once
    /// rather than per record.
    source: Option<Item>,
}

/// What the numbers of one record say, in the device's frame.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Values {
    pub(crate) position: DVec3,
    pub(crate) orientation: Option<DQuat>,
    /// `false` when a number was not finite or the quaternion was degenerate.
    pub(crate) sane: bool,
}

impl Layout {
    fn new(items: Vec<ListItem>) -> Layout {
        let mut layout = Layout {
            items,
            source: None,
        };
        layout.source = layout.orientation_source();
        layout
    }

    /// The layout of an explicit output list; CR LF may only end it.
    pub(crate) fn from_list(list: &[ListItem]) -> Result<Layout, String> {
        let mut items = list.to_vec();
        while items.last().is_some_and(|i| i.item == Item::Crlf) {
            items.pop();
        }
        if items.iter().any(|i| i.item == Item::Crlf) {
            return Err(
                "a CR LF item inside the output list (records over several lines) is not supported"
                    .into(),
            );
        }
        if !items.iter().any(|i| i.item == Item::Position) {
            return Err("the output list has no position item (2 or 52)".into());
        }
        Ok(Layout::new(items))
    }

    /// Which item gives the orientation: quaternion first, then Euler angles, then the full
    /// attitude matrix.
    fn orientation_source(&self) -> Option<Item> {
        let has = |x: Item| self.items.iter().any(|i| i.item == x);
        if has(Item::Quaternion) {
            Some(Item::Quaternion)
        } else if has(Item::Euler) {
            Some(Item::Euler)
        } else if (0..3).all(|r| has(Item::Cosines(r))) {
            Some(Item::Cosines(0))
        } else {
            None
        }
    }

    /// The record width in bytes after the header (the last extended cell's blank counted).
    pub(crate) fn width(&self) -> usize {
        self.items
            .iter()
            .map(|i| match i.item {
                Item::Space | Item::Stylus => 1,
                Item::Crlf => 2,
                item => item.values() * if i.extended { EXTENDED } else { ORIGINAL },
            })
            .sum()
    }

    /// `record_body := item*` for this layout, then optional trailing blanks.
    ///
    /// The last extended-precision cell may lack its trailing blank (some logs trim lines).
    /// Written without nom's `IResult` around the whole record: the reader calls this once per
    /// record, and moving the wide result about cost as much as the numbers. Fails where and
    /// as the combinator form would (`context("one character", take(1))`, [`cell`]).
    #[inline]
    pub(crate) fn values<'a>(&self, input: &'a [u8]) -> Result<Values, RecordError<'a>> {
        let fail = |at: usize, expected| RecordError {
            rest: &input[at..],
            expected,
        };
        let mut at = 0;
        let mut pos = [0.0; 3];
        let mut euler = [0.0; 3];
        let mut quat = [1.0, 0.0, 0.0, 0.0];
        let mut rows = [[0.0; 3]; 3];
        let last = self.items.len().saturating_sub(1);
        for (k, li) in self.items.iter().enumerate() {
            let width = if li.extended { EXTENDED } else { ORIGINAL };
            match li.item {
                Item::Space | Item::Stylus | Item::Crlf => {
                    if at == input.len() && k == last {
                        break;
                    }
                    if at == input.len() {
                        return Err(fail(at, "one character"));
                    }
                    at += 1;
                }
                item => {
                    let n = item.values();
                    let mut vals = [0.0; 4];
                    for (j, v) in vals.iter_mut().take(n).enumerate() {
                        let left = input.len() - at;
                        let w = if k == last && j + 1 == n && li.extended && left == width - 1 {
                            width - 1
                        } else {
                            width
                        };
                        let Ok((_, x)) = cell(w)(&input[at..]) else {
                            return Err(fail(at, "a number"));
                        };
                        *v = x;
                        at += w;
                    }
                    match item {
                        Item::Position => pos = [vals[0], vals[1], vals[2]],
                        Item::Euler => euler = [vals[0], vals[1], vals[2]],
                        Item::Quaternion => quat = vals,
                        Item::Cosines(r) => rows[usize::from(r)] = [vals[0], vals[1], vals[2]],
                        _ => {}
                    }
                }
            }
        }
        if let Some(i) = input[at..].iter().position(|b| *b != b' ') {
            return Err(fail(at + i, "the end of the record"));
        }
        let position = DVec3::from_array(pos);
        let orientation = match self.source {
            Some(Item::Quaternion) => Some(DQuat::from_xyzw(quat[1], quat[2], quat[3], quat[0])),
            Some(Item::Euler) => Some(quat_from_euler_zyx_deg(euler[0], euler[1], euler[2])),
            Some(_) => {
                let m = DMat3::from_cols_array_2d(&rows).transpose();
                Some(DQuat::from_mat3(&m))
            }
            None => None,
        };
        let mut sane = position.is_finite();
        let orientation = orientation.map(|q| {
            let (q, ok) = sane_orientation(q);
            sane &= ok;
            q
        });
        Ok(Values {
            position,
            orientation,
            sane,
        })
    }
}

/// Cuts a record body into cells by the shape of each number (where its `.` and `E` are),
/// calling `f` per cell; `false` if some stretch is no cell. Allocation-free, so the sniffer
/// can use it.
pub(crate) fn scan(body: &[u8], mut f: impl FnMut(Token)) -> bool {
    let mut at = 0;
    while at < body.len() {
        let rest = &body[at..];
        let ext = rest
            .get(..EXTENDED)
            .or_else(|| (rest.len() == EXTENDED - 1).then_some(rest));
        if let Some(w) = ext
            && w[2] == b'.'
            && (w[8] == b'E' || w[8] == b'e')
            && number(w).is_some()
        {
            f(Token::Number {
                extended: true,
                decimals: 5,
            });
            at += w.len();
            continue;
        }
        if let Some(w) = rest.get(..ORIGINAL) {
            let decimals = match (w[4], w[2]) {
                (b'.', _) => Some(2),
                (_, b'.') => Some(4),
                _ => None,
            };
            if let Some(decimals) = decimals
                && number(w).is_some()
            {
                f(Token::Number {
                    extended: false,
                    decimals,
                });
                at += ORIGINAL;
                continue;
            }
        }
        match rest[0] {
            b' ' => f(Token::Space),
            b'0' | b'1' if rest.len() == 1 || rest[1] == b' ' => f(Token::Stylus),
            _ => return false,
        }
        at += 1;
    }
    true
}

/// What one stretch of a record looks like, for guessing the output list.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Token {
    Space,
    Stylus,
    Number { extended: bool, decimals: u8 },
}

/// The cells of a record body, see [`scan`].
fn tokens(body: &[u8]) -> Option<Vec<Token>> {
    let mut out = Vec::new();
    scan(body, |t| out.push(t)).then_some(out)
}

/// A UTF-8 byte order mark, which a Windows editor may put before the first record.
pub(crate) const BOM: &[u8] = b"\xef\xbb\xbf";

/// A line without its line end: the LF is already cut, and any CRs before it go too (a
/// capture program writing CR LF records through a text-mode file on Windows makes CR CR LF;
/// a CR is never part of a record's body).
pub(crate) fn trim_line_end(line: &[u8]) -> &[u8] {
    let mut end = line.len();
    while end > 0 && line[end - 1] == b'\r' {
        end -= 1;
    }
    &line[..end]
}

/// Trailing blanks removed.
pub(crate) fn trim_end(body: &[u8]) -> &[u8] {
    &body[..body.len() - body.iter().rev().take_while(|b| **b == b' ').count()]
}

/// Guesses a station's layout from one record body: the cells' widths give the precision,
/// their count and decimals the items (see [`lists_for_count`]). Trailing blanks are taken as
/// trimmed-off space items.
pub(crate) fn detect_layout(body: &[u8]) -> Option<Layout> {
    let trimmed = trim_end(body);
    let toks = tokens(trimmed)?;
    let count = toks
        .iter()
        .filter(|t| matches!(t, Token::Number { .. }))
        .count();
    lists_for_count(count)
        .iter()
        .find_map(|candidate| fit(&toks, candidate))
}

/// The layout that places `plan`'s items on `toks`, if the numbers' shapes fit them.
fn fit(toks: &[Token], plan: &[Item]) -> Option<Layout> {
    let mut items = Vec::new();
    let mut plan = plan.iter();
    let mut k = 0;
    while k < toks.len() {
        match toks[k] {
            Token::Space => items.push(ListItem {
                item: Item::Space,
                extended: false,
            }),
            Token::Stylus => items.push(ListItem {
                item: Item::Stylus,
                extended: false,
            }),
            Token::Number { extended, .. } => {
                let item = *plan.next()?;
                // Direction cosines and quaternions print four decimals, the rest two.
                let want = if matches!(item, Item::Quaternion | Item::Cosines(_)) {
                    4
                } else {
                    2
                };
                for t in toks.get(k..k + item.values())? {
                    match *t {
                        Token::Number {
                            extended: e,
                            decimals,
                        } if e == extended && (e || decimals == want) => {}
                        _ => return None,
                    }
                }
                items.push(ListItem { item, extended });
                k += item.values();
                continue;
            }
        }
        k += 1;
    }
    plan.next().is_none().then(|| Layout::new(items))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nom::bytes::complete::take;
    use nom::combinator::map_opt;

    #[test]
    fn numbers_parse_in_every_shape() {
        assert_eq!(number(b"  10.25"), Some(10.25));
        assert_eq!(number(b" -5.00 "), Some(-5.0));
        assert_eq!(number(b"-  1.50"), Some(-1.5));
        assert_eq!(number(b"-0.6018"), Some(-0.6018));
        assert_eq!(number(b" 1.02500E+01 "), Some(10.25));
        assert_eq!(number(b"-2.50000E-01"), Some(-0.25));
        assert_eq!(number(b"   "), None);
        assert_eq!(number(b" 1.0x"), None);
        assert_eq!(number(b"1.0E"), None);
    }

    #[test]
    fn the_cell_rule_is_the_combinator_form() {
        let reference = |w: usize, i: &'static [u8]| {
            context("a number", map_opt(take(w), number))
                .parse(i)
                .map_err(|_: nom::Err<crate::error::RecordError<'_>>| ())
        };
        for (w, i) in [
            (7usize, &b"  10.25rest"[..]),
            (7, b"  10.2"),
            (7, b"  ab.25"),
            (13, b" 1.02500E+01 x"),
            (13, b" 1.02500E+01"),
        ] {
            assert_eq!(cell(w)(i).map_err(|_| ()), reference(w, i), "{i:?}");
        }
        assert_eq!(number(b"12345678901234567890"), None);
    }

    #[test]
    fn headers_and_status_records() {
        assert_eq!(record_header(b"01 x"), Ok((&b"x"[..], (b'1', b' '))));
        assert_eq!(record_header(b"0AE"), Ok((&b""[..], (b'A', b'E'))));
        assert!(record_header(b"11 ").is_err());
        assert!(record_header(b"0G ").is_err());
        assert_eq!(status_record(b"21S3F2 x").map(|r| r.1), Ok((b'1', 0x3F2)));
        assert!(status_record(b"21S ZZ").is_err());
    }

    #[test]
    fn stations_number_in_hex() {
        for n in 1..=15 {
            assert_eq!(station_number(station_char(n).unwrap()), Some(n));
        }
        assert_eq!(station_number(b'0'), None);
    }

    #[test]
    fn touching_numbers_are_cut_by_width() {
        let layout = detect_layout(b"  10.25  -5.00   2.50  45.00-170.25  90.00").unwrap();
        assert_eq!(kokkaku_readkit::polhemus::list_text(&layout.items), "2,4");
        let v = layout
            .values(b"  10.25  -5.00   2.50  45.00-170.25  90.00")
            .unwrap();
        assert_eq!(v.position, DVec3::new(10.25, -5.0, 2.5));
    }

    #[test]
    fn layouts_are_detected_from_shapes() {
        let l = detect_layout(b"  10.25  -5.00   2.50 1.0000 0.0000 0.0000 0.0000").unwrap();
        assert_eq!(kokkaku_readkit::polhemus::list_text(&l.items), "2,11");
        let l = detect_layout(b"  10.25  -5.00   2.50   45.00 -10.00  90.00").unwrap();
        assert_eq!(kokkaku_readkit::polhemus::list_text(&l.items), "2,0,4");
        let l = detect_layout(b" 1.02500E+01 -5.00000E+00  2.50000E+00 ").unwrap();
        assert_eq!(kokkaku_readkit::polhemus::list_text(&l.items), "52");
        assert!(detect_layout(b"  10.25  -5.00").is_none());
        assert!(detect_layout(b"  1.0000 0.0000 0.0000").is_none());
    }

    #[test]
    fn bodies_fail_where_the_fault_is() {
        let l = Layout::from_list(&kokkaku_readkit::polhemus::parse_list("2").unwrap()).unwrap();
        let e = l.values(b"   1.00  abcde   3.00").unwrap_err();
        assert_eq!(e.rest.len(), 14);
        assert_eq!(e.expected, "a number");
        let e = l.values(b"   1.00   2.00   3.00 x").unwrap_err();
        assert_eq!((e.rest, e.expected), (&b"x"[..], "the end of the record"));
        assert!(l.values(b"   1.00   2.00   3.00  ").is_ok());
        let l = Layout::from_list(&kokkaku_readkit::polhemus::parse_list("2,0").unwrap()).unwrap();
        let e = l.values(b"   1.00   2.00").unwrap_err();
        assert_eq!((e.rest.len(), e.expected), (0, "a number"));
    }
}
