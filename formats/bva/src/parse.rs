//! The BVA grammar, one function per rule, over a file held in memory.
//!
//! The file is read line by line (LF or CR LF); header lines are parsed with nom rules, data
//! rows with a tight tokeniser because they are nearly all of the bytes.

use kokkaku_model::{LengthUnit, ReadError, ReadErrorKind, ReadOptions};
use kokkaku_readkit::numbers::{scan_f64, shorten};
use kokkaku_readkit::text::missing_value_word;
use nom::Parser;
use nom::branch::alt;
use nom::bytes::complete::{tag_no_case, take_till1};
use nom::character::complete::{space0, space1, u64 as dec_u64};
use nom::combinator::{all_consuming, consumed, cut, map_res, rest};
use nom::error::context;
use nom::multi::separated_list1;
use nom::number::complete::double;
use nom::sequence::{preceded, terminated};

use crate::error::{BvaError, ID, PResult, syntax};

/// A column of a segment block.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Channel {
    XTran,
    YTran,
    ZTran,
    XRot,
    YRot,
    ZRot,
    XScale,
    YScale,
    ZScale,
}

impl Channel {
    fn from_word(word: &str) -> Option<Channel> {
        const WORDS: [(&str, Channel); 9] = [
            ("XTRAN", Channel::XTran),
            ("YTRAN", Channel::YTran),
            ("ZTRAN", Channel::ZTran),
            ("XROT", Channel::XRot),
            ("YROT", Channel::YRot),
            ("ZROT", Channel::ZRot),
            ("XSCALE", Channel::XScale),
            ("YSCALE", Channel::YScale),
            ("ZSCALE", Channel::ZScale),
        ];
        WORDS
            .iter()
            .find(|(w, _)| w.eq_ignore_ascii_case(word))
            .map(|(_, c)| *c)
    }

    /// The word the writer uses.
    pub(crate) fn word(self) -> &'static str {
        match self {
            Channel::XTran => "XTRAN",
            Channel::YTran => "YTRAN",
            Channel::ZTran => "ZTRAN",
            Channel::XRot => "XROT",
            Channel::YRot => "YROT",
            Channel::ZRot => "ZROT",
            Channel::XScale => "XSCALE",
            Channel::YScale => "YSCALE",
            Channel::ZScale => "ZSCALE",
        }
    }
}

/// A unit word of the units line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum UnitWord {
    Length(LengthUnit),
    Degrees,
    Radians,
    Percent,
}

impl UnitWord {
    fn from_word(word: &str) -> Option<UnitWord> {
        let w = word.to_ascii_uppercase();
        let unit = match w.as_str() {
            "INCHES" | "INCH" | "IN" => UnitWord::Length(LengthUnit::Inches),
            "CENTIMETERS" | "CENTIMETRES" | "CENTIMETER" | "CENTIMETRE" | "CM" => {
                UnitWord::Length(LengthUnit::Centimetres)
            }
            "MILLIMETERS" | "MILLIMETRES" | "MILLIMETER" | "MILLIMETRE" | "MM" => {
                UnitWord::Length(LengthUnit::Millimetres)
            }
            "METERS" | "METRES" | "METER" | "METRE" | "M" => UnitWord::Length(LengthUnit::Metres),
            "FEET" | "FOOT" | "FT" => UnitWord::Length(LengthUnit::Feet),
            "DEGREES" | "DEGREE" | "DEG" => UnitWord::Degrees,
            "RADIANS" | "RADIAN" | "RAD" => UnitWord::Radians,
            "PERCENT" | "%" => UnitWord::Percent,
            _ => return None,
        };
        Some(unit)
    }
}

/// One segment block as written, before any conversion.
#[derive(Debug)]
pub(crate) struct SegmentBlock {
    pub(crate) name: String,
    /// Byte offset of the `Frames:` line, for count mismatches.
    pub(crate) frames_line: usize,
    pub(crate) frame_time: f64,
    /// Frames per second the printed frame time stands for.
    pub(crate) frame_rate: Option<f64>,
    pub(crate) channels: Vec<Channel>,
    pub(crate) units: Vec<UnitWord>,
    /// `false` when the file had no units line and the defaults were assumed.
    pub(crate) units_declared: bool,
    /// Row-major values, `frames × channels.len()`.
    pub(crate) values: Vec<f64>,
}

impl SegmentBlock {
    pub(crate) fn frames(&self) -> usize {
        self.values.len() / self.channels.len().max(1)
    }
}

/// A line of the file: its byte offset and its text without the line ending.
#[derive(Clone, Copy)]
struct Line<'a> {
    offset: usize,
    text: &'a str,
}

/// Walks a text line by line.
struct Lines<'a> {
    text: &'a str,
    pos: usize,
}

impl<'a> Lines<'a> {
    fn next_line(&mut self) -> Option<Line<'a>> {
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

    fn peek_line(&self) -> Option<Line<'a>> {
        Lines {
            text: self.text,
            pos: self.pos,
        }
        .next_line()
    }

    /// Skips blank lines; the next line, if any, is not blank.
    fn skip_blank(&mut self) {
        while let Some(l) = self.peek_line() {
            if !l.text.trim().is_empty() {
                break;
            }
            self.next_line();
        }
    }
}

/// `segment_line := "Segment:" ws* name` — the name is the rest of the line, trimmed.
///
/// ```text
/// Segment:    steve:LSHO
/// ```
fn segment_line(input: &str) -> PResult<'_, &str> {
    preceded(
        (tag_no_case("Segment:"), space0),
        context("a segment name", cut(map_res(rest, non_empty_trimmed))),
    )
    .parse(input)
}

fn non_empty_trimmed(s: &str) -> Result<&str, ()> {
    let t = s.trim();
    if t.is_empty() { Err(()) } else { Ok(t) }
}

/// `frames_line := "Frames:" ws* count ws*`
fn frames_line(input: &str) -> PResult<'_, u64> {
    preceded(
        (tag_no_case("Frames:"), space0),
        context(
            "a frame count (a whole number)",
            cut(terminated(dec_u64, space0)),
        ),
    )
    .parse(input)
}

/// `frame_time_line := ("Frame Time:" | "Frames Time:") ws* seconds ws*` — the `DataShop` readme
/// spells it the second way.
fn frame_time_line(input: &str) -> PResult<'_, (f64, &str)> {
    preceded(
        (
            alt((tag_no_case("Frame Time:"), tag_no_case("Frames Time:"))),
            space0,
        ),
        context(
            "a frame time in seconds",
            cut(terminated(
                consumed(double).map(|(text, v)| (v, text)),
                space0,
            )),
        ),
    )
    .parse(input)
}

/// A whitespace-separated list of words on one line.
fn words(input: &str) -> PResult<'_, Vec<&str>> {
    preceded(
        space0,
        terminated(
            separated_list1(space1, take_till1(|c: char| c == ' ' || c == '\t')),
            space0,
        ),
    )
    .parse(input)
}

/// Parses a whole file into segment blocks.
pub(crate) fn file(
    text: &str,
    origin: &str,
    opts: &ReadOptions,
) -> Result<Vec<SegmentBlock>, ReadError> {
    // A UTF-8 byte order mark (a Windows editor's save) is not part of the first line.
    let pos = if text.starts_with('\u{feff}') { 3 } else { 0 };
    let mut lines = Lines { text, pos };
    lines.skip_blank();
    if lines.peek_line().is_none() {
        return Err(ReadError::file(
            ReadErrorKind::Empty,
            ID,
            origin,
            "the file is empty (expected a `Segment:` line)",
        ));
    }
    let mut blocks = Vec::new();
    while let Some(line) = lines.next_line() {
        if blocks.len() >= opts.max_sensors {
            return Err(ReadError::text(
                ReadErrorKind::Limit,
                ID,
                origin,
                text,
                line.offset,
                line.text.len(),
                format!("more than {} segments", opts.max_sensors),
            ));
        }
        blocks.push(segment_block(&mut lines, line, text, origin, opts)?);
        lines.skip_blank();
    }
    Ok(blocks)
}

/// Runs a one-line rule over the whole line, turning a failure into a diagnostic.
fn line_rule<'a, T>(
    rule: impl Fn(&'a str) -> PResult<'a, T>,
    line: Line<'a>,
    expected: &'static str,
    text: &str,
    origin: &str,
) -> Result<T, ReadError> {
    match all_consuming(rule).parse(line.text) {
        Ok((_, v)) => Ok(v),
        Err(nom::Err::Error(e) | nom::Err::Failure(e)) => {
            Err(rule_error(&e, line, expected, text, origin))
        }
        Err(nom::Err::Incomplete(_)) => Err(syntax(origin, text, line.offset, 0, expected)),
    }
}

fn rule_error(
    e: &BvaError<'_>,
    line: Line<'_>,
    expected: &'static str,
    text: &str,
    origin: &str,
) -> ReadError {
    let column = line.text.len() - e.rest.len();
    let what = if e.expected.is_empty() {
        expected
    } else {
        e.expected
    };
    let found = e.rest.split([' ', '\t']).next().unwrap_or("");
    let message = if found.is_empty() {
        format!("expected {what}, found the end of the line")
    } else {
        format!("expected {what}, found `{}`", shorten(found))
    };
    syntax(origin, text, line.offset + column, found.len(), message)
}

/// The next header line, or a truncation error naming what was expected.
fn header_line<'a>(
    lines: &mut Lines<'a>,
    text: &str,
    origin: &str,
    expected: &str,
) -> Result<Line<'a>, ReadError> {
    lines.next_line().ok_or_else(|| {
        ReadError::text(
            ReadErrorKind::Truncated,
            ID,
            origin,
            text,
            text.len(),
            0,
            format!("the file ends where {expected} was expected"),
        )
    })
}

/// `segment_block := segment_line frames_line frame_time_line channels_line units_line? row*`
fn segment_block(
    lines: &mut Lines<'_>,
    first: Line<'_>,
    text: &str,
    origin: &str,
    opts: &ReadOptions,
) -> Result<SegmentBlock, ReadError> {
    let name = line_rule(segment_line, first, "a `Segment:` line", text, origin)?.to_owned();

    let frames_at = header_line(lines, text, origin, "a `Frames:` line")?;
    let declared = line_rule(frames_line, frames_at, "a `Frames:` line", text, origin)?;
    let declared = usize::try_from(declared).unwrap_or(usize::MAX);
    if declared > opts.max_frames {
        return Err(ReadError::text(
            ReadErrorKind::Limit,
            ID,
            origin,
            text,
            frames_at.offset,
            frames_at.text.len(),
            format!(
                "segment `{name}` declares {declared} frames, more than the limit of {}",
                opts.max_frames
            ),
        ));
    }

    let time_at = header_line(lines, text, origin, "a `Frame Time:` line")?;
    let (frame_time, frame_time_text) = line_rule(
        frame_time_line,
        time_at,
        "a `Frame Time:` line",
        text,
        origin,
    )?;
    let frame_rate = kokkaku_model::rate_from_period_text(frame_time_text);

    let channels_at = header_line(lines, text, origin, "the channel names line")?;
    let channels = channels_line(channels_at, text, origin)?;

    // The units line is optional in practice: a file may go straight to numbers.
    let (units, units_declared) = match lines.peek_line() {
        Some(l) if starts_like_number(l.text) => (default_units(&channels), false),
        Some(_) => {
            let units_at = header_line(lines, text, origin, "the units line")?;
            (units_line(units_at, &channels, text, origin)?, true)
        }
        None => {
            return Err(ReadError::text(
                ReadErrorKind::Truncated,
                ID,
                origin,
                text,
                text.len(),
                0,
                "the file ends where the units line was expected",
            ));
        }
    };

    let rows = Rows {
        name: &name,
        declared,
        width: channels.len(),
        frames_at,
    };
    let values = rows.read(lines, text, origin)?;
    Ok(SegmentBlock {
        name,
        frames_line: frames_at.offset,
        frame_time,
        frame_rate,
        channels,
        units,
        units_declared,
        values,
    })
}

/// `channels_line := channel (ws channel)*`, each channel once, the three translations required.
///
/// ```text
/// XTRAN    YTRAN    ZTRAN    XROT    YROT    ZROT    XSCALE    YSCALE    ZSCALE
/// ```
fn channels_line(line: Line<'_>, text: &str, origin: &str) -> Result<Vec<Channel>, ReadError> {
    let names = line_rule(
        words,
        line,
        "channel names (XTRAN YTRAN ZTRAN …)",
        text,
        origin,
    )?;
    let mut channels = Vec::with_capacity(names.len());
    for word in names {
        let col = word.as_ptr() as usize - line.text.as_ptr() as usize;
        let fault = |message: String| syntax(origin, text, line.offset + col, word.len(), message);
        match Channel::from_word(word) {
            None => {
                return Err(fault(format!(
                    "expected a channel name (XTRAN, YROT, ZSCALE, …), found `{}`",
                    shorten(word)
                )));
            }
            Some(ch) if channels.contains(&ch) => {
                return Err(fault(format!("channel `{word}` appears twice")));
            }
            Some(ch) => channels.push(ch),
        }
    }
    for needed in [Channel::XTran, Channel::YTran, Channel::ZTran] {
        if !channels.contains(&needed) {
            return Err(syntax(
                origin,
                text,
                line.offset,
                line.text.len(),
                format!(
                    "expected a `{}` channel among the channel names",
                    needed.word()
                ),
            ));
        }
    }
    Ok(channels)
}

/// The data rows of one segment block: exactly `declared` rows of `width` numbers.
struct Rows<'n, 'a> {
    name: &'n str,
    declared: usize,
    width: usize,
    frames_at: Line<'a>,
}

impl Rows<'_, '_> {
    fn read(&self, lines: &mut Lines<'_>, text: &str, origin: &str) -> Result<Vec<f64>, ReadError> {
        let (name, declared, width) = (self.name, self.declared, self.width);
        // Never trust the declared count for the allocation: a header may lie.
        let remaining = text.len().saturating_sub(lines.pos) / (2 * width).max(1) + 1;
        let mut values = Vec::with_capacity(declared.min(remaining) * width);
        for row in 0..declared {
            if let Some(used) = fast_row(&text.as_bytes()[lines.pos..], width, &mut values) {
                lines.pos += used;
                continue;
            }
            let Some(line) = lines.peek_line().filter(|l| !l.text.trim().is_empty()) else {
                let (kind, at) = match lines.peek_line() {
                    None => (ReadErrorKind::Truncated, text.len()),
                    Some(l) => (ReadErrorKind::Syntax, l.offset),
                };
                return Err(ReadError::text(
                    kind,
                    ID,
                    origin,
                    text,
                    at,
                    0,
                    format!(
                        "segment `{name}` declares {declared} frames but the data end after {row}"
                    ),
                ));
            };
            if segment_line(line.text.trim_start()).is_ok() {
                return Err(self.mismatch(text, origin, &format!("has {row} rows")));
            }
            lines.next_line();
            data_row(line, width, &mut values, text, origin)?;
        }
        if let Some(extra) = lines.peek_line()
            && starts_like_number(extra.text)
        {
            return Err(ReadError::text(
                ReadErrorKind::Inconsistent,
                ID,
                origin,
                text,
                extra.offset,
                extra.text.len(),
                format!("segment `{name}` declares {declared} frames but has more rows"),
            ));
        }
        Ok(values)
    }

    fn mismatch(&self, text: &str, origin: &str, what: &str) -> ReadError {
        ReadError::text(
            ReadErrorKind::Inconsistent,
            ID,
            origin,
            text,
            self.frames_at.offset,
            self.frames_at.text.len(),
            format!(
                "segment `{}` declares {} frames but {what}",
                self.name, self.declared
            ),
        )
    }
}

fn starts_like_number(line: &str) -> bool {
    line.trim_start()
        .bytes()
        .next()
        .is_some_and(|b| b.is_ascii_digit() || b == b'-' || b == b'+' || b == b'.')
}

fn default_units(channels: &[Channel]) -> Vec<UnitWord> {
    channels
        .iter()
        .map(|c| match c {
            Channel::XTran | Channel::YTran | Channel::ZTran => {
                UnitWord::Length(LengthUnit::Inches)
            }
            Channel::XRot | Channel::YRot | Channel::ZRot => UnitWord::Degrees,
            Channel::XScale | Channel::YScale | Channel::ZScale => UnitWord::Percent,
        })
        .collect()
}

/// `units_line := unit_word (ws unit_word)*`, one per channel.
///
/// ```text
/// INCHES    INCHES    INCHES    DEGREES    DEGREES    DEGREES    PERCENT    PERCENT    PERCENT
/// ```
fn units_line(
    line: Line<'_>,
    channels: &[Channel],
    text: &str,
    origin: &str,
) -> Result<Vec<UnitWord>, ReadError> {
    let found = line_rule(
        words,
        line,
        "unit words (INCHES, DEGREES, PERCENT, …)",
        text,
        origin,
    )?;
    if found.len() != channels.len() {
        return Err(syntax(
            origin,
            text,
            line.offset,
            line.text.len(),
            format!(
                "expected {} unit words, one per channel, found {}",
                channels.len(),
                found.len()
            ),
        ));
    }
    let mut units = Vec::with_capacity(found.len());
    for (word, channel) in found.iter().zip(channels) {
        let col = word.as_ptr() as usize - line.text.as_ptr() as usize;
        let unit = UnitWord::from_word(word);
        let fits = matches!(
            (unit, channel),
            (
                Some(UnitWord::Length(_)),
                Channel::XTran | Channel::YTran | Channel::ZTran
            ) | (
                Some(UnitWord::Degrees | UnitWord::Radians),
                Channel::XRot | Channel::YRot | Channel::ZRot
            ) | (
                Some(UnitWord::Percent),
                Channel::XScale | Channel::YScale | Channel::ZScale
            )
        );
        match unit {
            Some(u) if fits => units.push(u),
            _ => {
                return Err(syntax(
                    origin,
                    text,
                    line.offset + col,
                    word.len(),
                    format!(
                        "expected a unit for channel {}, found `{}`",
                        channel.word(),
                        shorten(word)
                    ),
                ));
            }
        }
    }
    Ok(units)
}

/// The fast path of a data row, for the rows nearly every file is made of: `width` numbers of
/// the plain form between blanks, then the line end. Appends them to `out` and returns the
/// bytes taken, the line ending included; `None` (and `out` as it was) for anything else,
/// which then goes through the line rules and [`data_row`], so errors and their positions are
/// theirs.
///
/// Each number is scanned where it stands and must end at a blank or the line end: then it is
/// exactly the token [`data_row`] would cut, and the value bit-identical to its `str::parse`.
#[inline]
fn fast_row(b: &[u8], width: usize, out: &mut Vec<f64>) -> Option<usize> {
    let before = out.len();
    let mut i = 0;
    let blank = |c: u8| c == b' ' || c == b'\t';
    for _ in 0..width {
        while i < b.len() && blank(b[i]) {
            i += 1;
        }
        let Some((v, len)) = scan_f64(&b[i..]) else {
            out.truncate(before);
            return None;
        };
        i += len;
        if i < b.len() && !blank(b[i]) && b[i] != b'\r' && b[i] != b'\n' {
            out.truncate(before);
            return None;
        }
        out.push(v);
    }
    while i < b.len() && blank(b[i]) {
        i += 1;
    }
    match &b[i..] {
        [] | [b'\r'] => Some(b.len()),
        [b'\n', ..] => Some(i + 1),
        [b'\r', b'\n', ..] => Some(i + 2),
        _ => {
            out.truncate(before);
            None
        }
    }
}

/// `row := number (ws number)*` with exactly one number per channel.
///
/// The grammar of a row, for the rows [`fast_row`] leaves: a hand tokeniser and the standard
/// library's float parser.
fn data_row(
    line: Line<'_>,
    width: usize,
    out: &mut Vec<f64>,
    text: &str,
    origin: &str,
) -> Result<(), ReadError> {
    let bytes = line.text.as_bytes();
    let mut i = 0;
    let mut count = 0;
    loop {
        while i < bytes.len() && (bytes[i] == b' ' || bytes[i] == b'\t') {
            i += 1;
        }
        if i >= bytes.len() {
            break;
        }
        let start = i;
        while i < bytes.len() && bytes[i] != b' ' && bytes[i] != b'\t' {
            i += 1;
        }
        let token = &line.text[start..i];
        if count == width {
            return Err(syntax(
                origin,
                text,
                line.offset + start,
                token.len(),
                format!("expected {width} numbers in this row, found more"),
            ));
        }
        // `-1.#IND00`, `NA`: a value that is not there, like `NaN` (the sample is invalid).
        let Ok(v) = token.parse::<f64>().or(if missing_value_word(token) {
            Ok(f64::NAN)
        } else {
            Err(())
        }) else {
            return Err(syntax(
                origin,
                text,
                line.offset + start,
                token.len(),
                format!("expected a number, found `{}`", shorten(token)),
            ));
        };
        out.push(v);
        count += 1;
    }
    if count < width {
        return Err(syntax(
            origin,
            text,
            line.offset + line.text.len(),
            0,
            format!("expected {width} numbers in this row, found {count}"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_rules() {
        assert_eq!(
            segment_line("Segment:\tsteve:LSHO "),
            Ok(("", "steve:LSHO"))
        );
        assert!(segment_line("Segment:   ").is_err());
        assert_eq!(frames_line("Frames:\t277"), Ok(("", 277)));
        assert!(frames_line("Frames: x").is_err());
        assert_eq!(
            frame_time_line("Frame Time:\t0.125"),
            Ok(("", (0.125, "0.125")))
        );
        assert_eq!(frame_time_line("Frames Time: 0.5"), Ok(("", (0.5, "0.5"))));
        assert_eq!(
            words("XTRAN\tYTRAN  ZTRAN"),
            Ok(("", vec!["XTRAN", "YTRAN", "ZTRAN"]))
        );
    }

    #[test]
    fn unit_words() {
        assert_eq!(
            UnitWord::from_word("centimeters"),
            Some(UnitWord::Length(LengthUnit::Centimetres))
        );
        assert_eq!(UnitWord::from_word("PERCENT"), Some(UnitWord::Percent));
        assert_eq!(UnitWord::from_word("furlongs"), None);
    }

    #[test]
    fn the_fast_row_takes_plain_rows_and_leaves_the_rest() {
        let mut out = vec![9.0];
        assert_eq!(fast_row(b" 1.5\t-2 3e1 \r\nnext", 3, &mut out), Some(14));
        assert_eq!(out, [9.0, 1.5, -2.0, 30.0]);
        for row in [
            &b"1 2"[..],
            b"1 2 3 4",
            b"1 2 x",
            b"1 2 nan",
            b"1,2,3",
            b"",
            b"1 2 3\r4",
        ] {
            assert_eq!(fast_row(row, 3, &mut out), None, "{row:?}");
            assert_eq!(out.len(), 4, "left as it was");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(4000))]

        /// Whatever the fast path takes, the row grammar reads the same numbers.
        #[test]
        fn the_fast_row_agrees_with_the_grammar(
            width in 3usize..6,
            cells in proptest::collection::vec(
                proptest::prop_oneof![
                    8 => proptest::sample::select(vec!["0", "1.5", "-2.25", "3e2", "+4.", ".5", "100"]),
                    1 => proptest::sample::select(vec![
                        "nan", "", "x", "12345678901234567890", "1e400", "1e", "\r", "1\r", "1,5",
                    ]),
                ],
                0..7,
            ),
            gaps in proptest::collection::vec(proptest::sample::select(vec![" ", "\t", "  ", " \t"]), 7),
            ending in proptest::sample::select(vec!["", "\n", "\r\n", "\r", " \n", "\nmore"]),
        ) {
            let mut line = String::new();
            for (c, g) in cells.iter().zip(&gaps) {
                line.push_str(g);
                line.push_str(c);
            }
            let text = format!("{line}{ending}");
            let mut fast = Vec::new();
            let plain = ["0", "1.5", "-2.25", "3e2", "+4.", ".5", "100"];
            let taken = fast_row(text.as_bytes(), width, &mut fast);
            if cells.len() == width && cells.iter().all(|c| plain.contains(c)) {
                proptest::prop_assert!(taken.is_some(), "{text:?}");
            }
            if let Some(used) = taken {
                let raw = text.split_inclusive('\n').next().unwrap_or("");
                proptest::prop_assert_eq!(used, raw.len());
                let body = raw.strip_suffix('\n').unwrap_or(raw);
                let body = body.strip_suffix('\r').unwrap_or(body);
                let mut slow = Vec::new();
                let read = data_row(Line { offset: 0, text: body }, width, &mut slow, body, "t");
                proptest::prop_assert!(read.is_ok(), "{text:?}");
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                proptest::prop_assert_eq!(bits(&fast), bits(&slow));
            } else {
                proptest::prop_assert!(fast.is_empty());
            }
        }
    }

    #[test]
    fn rows_take_tabs_and_spaces() {
        let text = "1 2\t3";
        let mut out = Vec::new();
        data_row(Line { offset: 0, text }, 3, &mut out, text, "t").unwrap();
        assert_eq!(out, [1.0, 2.0, 3.0]);
        let e = data_row(Line { offset: 0, text }, 4, &mut out, text, "t").unwrap_err();
        assert!(
            e.to_string()
                .contains("expected 4 numbers in this row, found 3")
        );
    }
}
