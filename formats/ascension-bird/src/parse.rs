//! The Bird protocol grammar: 14-bit words sent LS byte first, a phasing bit on the first byte
//! of every record, optional button and group-address bytes; layout detection from the
//! phasing-bit period, and the record stream with resynchronisation.
//!
//! ```text
//! stream  := junk? record*
//! record  := first_word word{n-1} [button] [address]
//! first_word := lsb(bit 7 = 1) msb(bit 7 = 0)     ; the phasing bit marks a record start
//! word    := lsb(bit 7 = 0) msb(bit 7 = 0)        ; value = msb<<9 | lsb<<2, two's complement
//! button  := byte(bit 7 = 0)                      ; 0x00 none, 0x10 left, 0x30 middle, 0x70 right
//! address := byte(1..=126)                        ; group mode: the bird's FBB address
//! ```

use nom::bytes::complete::take;
use nom::error::{ErrorKind, ParseError};
use nom::{IResult, Parser};

/// The largest record: POSITION/MATRIX, 12 words.
pub(crate) const MAX_WORDS: usize = 12;

/// The output modes of the Bird protocol, with their command bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Mode {
    /// 'V': X, Y, Z.
    Position,
    /// 'W': Zang, Yang, Xang.
    Angles,
    /// 'X': 9 matrix elements, column by column.
    Matrix,
    /// 'Y': X, Y, Z, Zang, Yang, Xang.
    PositionAngles,
    /// 'Z': X, Y, Z, then the matrix.
    PositionMatrix,
    /// '\\': q0 (scalar), q1, q2, q3.
    Quaternion,
    /// ']': X, Y, Z, q0..q3.
    PositionQuaternion,
}

impl Mode {
    /// Every mode, in command-byte order.
    pub(crate) const ALL: [Mode; 7] = [
        Mode::Position,
        Mode::Angles,
        Mode::Matrix,
        Mode::PositionAngles,
        Mode::PositionMatrix,
        Mode::Quaternion,
        Mode::PositionQuaternion,
    ];

    /// Words per record.
    pub(crate) fn words(self) -> usize {
        match self {
            Mode::Position | Mode::Angles => 3,
            Mode::Matrix => 9,
            Mode::PositionAngles => 6,
            Mode::PositionMatrix => 12,
            Mode::Quaternion => 4,
            Mode::PositionQuaternion => 7,
        }
    }

    /// `true` when the record starts with X, Y, Z.
    pub(crate) fn has_position(self) -> bool {
        matches!(
            self,
            Mode::Position | Mode::PositionAngles | Mode::PositionMatrix | Mode::PositionQuaternion
        )
    }

    /// `true` when the record carries an orientation.
    pub(crate) fn has_orientation(self) -> bool {
        self != Mode::Position
    }

    /// The manual's name of the mode.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Mode::Position => "POSITION",
            Mode::Angles => "ANGLES",
            Mode::Matrix => "MATRIX",
            Mode::PositionAngles => "POSITION/ANGLES",
            Mode::PositionMatrix => "POSITION/MATRIX",
            Mode::Quaternion => "QUATERNION",
            Mode::PositionQuaternion => "POSITION/QUATERNION",
        }
    }

    /// The `mode=` parameter value naming the mode.
    pub(crate) fn from_param(s: &str) -> Option<Mode> {
        let t = s.trim().to_ascii_lowercase().replace(['/', '_'], "-");
        Some(match t.as_str() {
            "position" | "v" => Mode::Position,
            "angles" | "w" => Mode::Angles,
            "matrix" | "x" => Mode::Matrix,
            "position-angles" | "y" => Mode::PositionAngles,
            "position-matrix" | "z" => Mode::PositionMatrix,
            "quaternion" => Mode::Quaternion,
            "position-quaternion" => Mode::PositionQuaternion,
            _ => return None,
        })
    }

    /// How much an orientation check says about this mode: 2 for a unit-norm or orthonormal
    /// check, 1 for the elevation bound of Euler angles, 0 for none.
    fn strength(self) -> u8 {
        match self {
            Mode::Matrix | Mode::PositionMatrix | Mode::Quaternion | Mode::PositionQuaternion => 2,
            Mode::PositionAngles | Mode::Angles => 1,
            Mode::Position => 0,
        }
    }
}

/// What one record holds: the mode's words and the optional trailing bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Layout {
    /// The output mode.
    pub(crate) mode: Mode,
    /// BUTTON MODE on: one button byte after the words.
    pub(crate) button: bool,
    /// GROUP MODE on: the bird's address byte ends the record.
    pub(crate) group: bool,
}

impl Layout {
    /// Bytes per record.
    pub(crate) fn len(self) -> usize {
        self.mode.words() * 2 + usize::from(self.button) + usize::from(self.group)
    }
}

/// One decoded record.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct RawRecord {
    /// The words, in counts (only the first `mode.words()` are meaningful).
    pub(crate) words: [i16; MAX_WORDS],
    /// The button byte (0 when the layout has none).
    pub(crate) button: u8,
    /// The FBB address (1 when the layout has no group byte).
    pub(crate) address: u8,
}

/// A 14-bit word from its two bytes, LS byte first: value = msb<<9 | lsb<<2 as int16.
///
/// ```text
/// E3 11  ->  0x238C = 9100 counts
/// ```
#[inline]
pub(crate) fn word(lsb: u8, msb: u8) -> i16 {
    let u = (u16::from(msb & 0x7f) << 9) | (u16::from(lsb & 0x7f) << 2);
    u.cast_signed()
}

/// The two bytes of a word (phasing bit clear), the inverse of [`word`] for counts whose low
/// two bits are zero.
#[inline]
pub(crate) fn unword(v: i16) -> [u8; 2] {
    let u = v.cast_unsigned();
    [((u >> 2) & 0x7f) as u8, ((u >> 9) & 0x7f) as u8]
}

/// Where a record failed its phasing check.
#[derive(Debug, PartialEq)]
pub(crate) struct PhaseError<'a> {
    /// The input from the offending byte on.
    pub(crate) rest: &'a [u8],
    /// What the byte should have been.
    pub(crate) expected: &'static str,
}

impl<'a> ParseError<&'a [u8]> for PhaseError<'a> {
    fn from_error_kind(input: &'a [u8], _kind: ErrorKind) -> Self {
        PhaseError {
            rest: input,
            expected: "a complete record",
        }
    }

    fn append(_input: &'a [u8], _kind: ErrorKind, other: Self) -> Self {
        other
    }
}

/// A grammar rule's result.
pub(crate) type PResult<'a, T> = IResult<&'a [u8], T, PhaseError<'a>>;

/// `record := first_word word{n-1} [button] [address]`: one record of `layout`, its phasing
/// bits checked.
pub(crate) fn record(layout: Layout) -> impl Fn(&[u8]) -> PResult<'_, RawRecord> {
    move |input: &[u8]| {
        let (rest, bytes) = take(layout.len()).parse(input)?;
        if bytes[0] & 0x80 == 0 {
            return Err(nom::Err::Error(PhaseError {
                rest: input,
                expected: "a record start (a byte with the phasing bit, bit 7, set)",
            }));
        }
        if let Some(i) = bytes[1..].iter().position(|b| b & 0x80 != 0) {
            return Err(nom::Err::Error(PhaseError {
                rest: &input[i + 1..],
                expected: "a byte inside a record (phasing bit clear); a byte was lost or damaged",
            }));
        }
        let n = layout.mode.words();
        let mut words = [0i16; MAX_WORDS];
        for (w, pair) in words.iter_mut().zip(bytes[..2 * n].chunks_exact(2)) {
            *w = word(pair[0], pair[1]);
        }
        let mut k = 2 * n;
        let mut button = 0;
        if layout.button {
            button = bytes[k];
            k += 1;
        }
        let address = if layout.group { bytes[k] } else { 1 };
        Ok((
            rest,
            RawRecord {
                words,
                button,
                address,
            },
        ))
    }
}

/// [`record`] for a slice of exactly one record, without nom's bookkeeping: `None` when the
/// phasing is wrong.
#[inline]
fn quick(bytes: &[u8], layout: Layout) -> Option<RawRecord> {
    let inner = bytes[1..].iter().fold(0u8, |acc, b| acc | b);
    if bytes[0] & 0x80 == 0 || inner & 0x80 != 0 {
        return None;
    }
    Some(words_of(bytes, layout))
}

/// The words and trailing bytes of one record of `layout` whose phasing is known to be right
/// (at least `layout.len()` bytes).
#[inline]
pub(crate) fn words_of(bytes: &[u8], layout: Layout) -> RawRecord {
    let n = layout.mode.words();
    let mut words = [0i16; MAX_WORDS];
    for (w, pair) in words.iter_mut().zip(bytes[..2 * n].chunks_exact(2)) {
        *w = word(pair[0], pair[1]);
    }
    let k = 2 * n;
    let button = if layout.button { bytes[k] } else { 0 };
    let address = if layout.group {
        bytes[k + usize::from(layout.button)]
    } else {
        1
    };
    RawRecord {
        words,
        button,
        address,
    }
}

/// Values a button byte takes (none, left, middle, right).
fn is_button(b: u8) -> bool {
    matches!(b, 0x00 | 0x10 | 0x30 | 0x70)
}

/// A valid FBB address.
fn is_address(b: u8) -> bool {
    (1..=126).contains(&b)
}

/// What the phasing bits and the record contents say about the layout of a stream.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Detection {
    /// The chosen layout.
    pub(crate) layout: Layout,
    /// Offset of the first phasing byte.
    pub(crate) first: usize,
    /// Gaps between phasing bytes in the sample, and how many equalled the record length.
    pub(crate) gaps: usize,
    /// Gaps equal to the record length.
    pub(crate) regular: usize,
    /// Share of sampled records passing the layout's plausibility checks.
    pub(crate) score: f64,
    /// `true` when another mode had the same record length and the choice was a guess
    /// (POSITION against ANGLES), `false` when a check or a parameter decided.
    pub(crate) guessed: bool,
    /// `true` when a quaternion norm or matrix orthonormality check confirmed the mode.
    pub(crate) confirmed: bool,
}

/// What the caller forces (from `--reader-opt`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Forced {
    /// `mode=`.
    pub(crate) mode: Option<Mode>,
    /// `button=0|1`.
    pub(crate) button: Option<bool>,
    /// `group=0|1`.
    pub(crate) group: Option<bool>,
}

/// Why no layout fits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum DetectError {
    /// No byte has the phasing bit.
    NoPhasing,
    /// Phasing bytes recur with this period, which no layout has.
    Period(usize),
    /// The forced mode does not fit the period.
    ForcedMismatch(usize),
}

/// How often each gap up to 26 bytes occurs between consecutive bytes with bit 7 set after
/// the one at `first`, and how many such gaps there are. Eight bytes at a time: the set high
/// bits of a word, lowest (first byte) first; a test holds it to the byte-by-byte count.
fn gap_histogram(sample: &[u8], first: usize) -> ([usize; 27], usize) {
    let mut hist = [0usize; 27];
    let mut gaps = 0;
    let mut last = first;
    let mut phasing_byte = |i: usize| {
        let g = i - last;
        if g < hist.len() {
            hist[g] += 1;
        }
        gaps += 1;
        last = i;
    };
    let start = first + 1;
    let (words, rest) = sample[start..].as_chunks::<8>();
    for (k, w) in words.iter().enumerate() {
        let mut high = u64::from_le_bytes(*w) & 0x8080_8080_8080_8080;
        while high != 0 {
            phasing_byte(start + 8 * k + high.trailing_zeros() as usize / 8);
            high &= high - 1;
        }
    }
    let at = start + 8 * words.len();
    for (j, b) in rest.iter().enumerate() {
        if b & 0x80 != 0 {
            phasing_byte(at + j);
        }
    }
    (hist, gaps)
}

/// Detects the layout from `sample` (allocation-free, so the sniffer can use it): the most
/// frequent gap between phasing bytes is the record length; modes of that length (plus 0, 1
/// or 2 trailing bytes) are scored on their records' plausibility.
pub(crate) fn detect(sample: &[u8], forced: Forced) -> Result<Detection, DetectError> {
    let first = sample
        .iter()
        .position(|b| b & 0x80 != 0)
        .ok_or(DetectError::NoPhasing)?;
    // Histogram of gaps up to the longest layout (24 words-bytes + 2).
    let (hist, gaps) = gap_histogram(sample, first);
    let period = if gaps == 0 {
        // One record only: a forced mode says how long it should be; otherwise it runs to the
        // end of the sample.
        match forced.mode {
            Some(m) => {
                m.words() * 2
                    + usize::from(forced.button.unwrap_or(false))
                    + usize::from(forced.group.unwrap_or(false))
            }
            None => sample.len() - first,
        }
    } else {
        // Most frequent gap; ties go to the shorter.
        let mut best = 0;
        for g in 1..hist.len() {
            if hist[g] > hist[best] {
                best = g;
            }
        }
        best
    };
    let regular = if gaps == 0 { 0 } else { hist[period.min(26)] };
    let mut best: Option<(Detection, (bool, u8, u32))> = None;
    let mut same_len_unchecked = 0;
    for mode in Mode::ALL {
        if forced.mode.is_some_and(|m| m != mode) {
            continue;
        }
        let base = mode.words() * 2;
        if period < base || period > base + 2 {
            continue;
        }
        let extras = period - base;
        let Some((button, group)) = extras_layout(sample, first, period, base, extras, forced)
        else {
            continue;
        };
        let layout = Layout {
            mode,
            button,
            group,
        };
        let score = plausibility(sample, first, layout);
        let strength = mode.strength();
        if strength < 2 {
            same_len_unchecked += 1;
        }
        let key = (score >= 0.9, strength, (score * 1e6) as u32);
        let det = Detection {
            layout,
            first,
            gaps,
            regular,
            score,
            guessed: false,
            confirmed: strength == 2 && score >= 0.9,
        };
        if best.as_ref().is_none_or(|(_, k)| key > *k) {
            best = Some((det, key));
        }
    }
    let Some((mut det, _)) = best else {
        return Err(if forced.mode.is_some() {
            DetectError::ForcedMismatch(period)
        } else {
            DetectError::Period(period)
        });
    };
    if forced.mode.is_none() && !det.confirmed && same_len_unchecked > 1 {
        det.guessed = true;
    }
    Ok(det)
}

/// Which trailing bytes `extras` (0, 1 or 2) are: button and/or group address.
fn extras_layout(
    sample: &[u8],
    first: usize,
    period: usize,
    base: usize,
    extras: usize,
    forced: Forced,
) -> Option<(bool, bool)> {
    let (button, group) = match extras {
        0 => (false, false),
        2 => (true, true),
        _ => match (forced.button, forced.group) {
            (Some(b), _) => (b, !b),
            (None, Some(g)) => (!g, g),
            (None, None) => {
                // A zero byte is no FBB address, so it can only be a released button; an
                // address byte is anything from 1 to 126.
                let mut all_buttons = true;
                let mut any_zero = false;
                for rec in sample[first..].chunks_exact(period).take(256) {
                    let b = rec[base];
                    all_buttons &= is_button(b);
                    any_zero |= b == 0;
                }
                if all_buttons && any_zero {
                    (true, false)
                } else {
                    (false, true)
                }
            }
        },
    };
    if forced.button.is_some_and(|b| b != button) || forced.group.is_some_and(|g| g != group) {
        return None;
    }
    Some((button, group))
}

/// Share of (non-zero) records in `sample` that pass the checks of `layout`: quaternion norm,
/// matrix orthonormality, Euler elevation within ±90°, button and address bytes in range; for
/// ANGLES also evidence of wrapping angles (positions do not wrap).
fn plausibility(sample: &[u8], first: usize, layout: Layout) -> f64 {
    let parse = record(layout);
    let mut input = &sample[first..];
    let (mut n, mut ok) = (0u32, 0u32);
    // Previous az/roll per address, to see angles wrap between ±180°.
    let mut prev: [Option<[i16; 3]>; 128] = [None; 128];
    let mut wraps = 0u32;
    while n < 256 {
        let Ok((rest, r)) = parse(input) else {
            // A damaged record: step to the next phasing byte.
            match input.iter().skip(1).position(|b| b & 0x80 != 0) {
                Some(i) => {
                    input = &input[i + 1..];
                    continue;
                }
                None => break,
            }
        };
        input = rest;
        let w = &r.words[..layout.mode.words()];
        if w.iter().all(|v| *v == 0) {
            continue; // a zero record says nothing
        }
        n += 1;
        let mut pass = true;
        if layout.button {
            pass &= is_button(r.button);
        }
        if layout.group {
            pass &= is_address(r.address);
        }
        let f = |i: usize| f64::from(w[i]) / 32768.0;
        match layout.mode {
            Mode::Quaternion | Mode::PositionQuaternion => {
                let o = if layout.mode == Mode::Quaternion {
                    0
                } else {
                    3
                };
                let norm =
                    (f(o).powi(2) + f(o + 1).powi(2) + f(o + 2).powi(2) + f(o + 3).powi(2)).sqrt();
                pass &= (norm - 1.0).abs() < 0.05;
            }
            Mode::Matrix | Mode::PositionMatrix => {
                let o = if layout.mode == Mode::Matrix { 0 } else { 3 };
                let c =
                    |j: usize| glam::DVec3::new(f(o + 3 * j), f(o + 3 * j + 1), f(o + 3 * j + 2));
                let (a, b, d) = (c(0), c(1), c(2));
                pass &= (a.length() - 1.0).abs() < 0.05
                    && (b.length() - 1.0).abs() < 0.05
                    && (d.length() - 1.0).abs() < 0.05
                    && a.dot(b).abs() < 0.05
                    && a.dot(d).abs() < 0.05
                    && b.dot(d).abs() < 0.05;
            }
            Mode::PositionAngles | Mode::Angles => {
                let o = if layout.mode == Mode::Angles { 0 } else { 3 };
                // Elevation is within ±90°, i.e. ±16384 counts.
                pass &= (-16384..=16384).contains(&w[o + 1]);
                let slot = &mut prev[usize::from(r.address & 0x7f)];
                if let Some(p) = slot {
                    for k in [0, 2] {
                        if (i32::from(w[o + k]) - i32::from(p[k])).abs() > 32768 {
                            wraps += 1;
                        }
                    }
                }
                *slot = Some([w[o], w[o + 1], w[o + 2]]);
            }
            Mode::Position => {}
        }
        ok += u32::from(pass);
    }
    if n == 0 {
        return 0.5;
    }
    let share = f64::from(ok) / f64::from(n);
    if layout.mode == Mode::Angles && wraps == 0 {
        // Without a wrap, ANGLES is no more likely than POSITION; POSITION wins the tie.
        return share.min(0.5);
    }
    share
}

/// How the record stream was read.
#[derive(Debug, Default, PartialEq)]
pub(crate) struct Stream {
    /// Records in file order.
    pub(crate) records: Vec<RawRecord>,
    /// Bytes skipped while resynchronising (damaged records and leading junk).
    pub(crate) skipped: usize,
    /// Number of resynchronisations.
    pub(crate) resyncs: usize,
    /// Bytes of a last record cut short by the end of the file.
    pub(crate) truncated_tail: usize,
    /// Where that last record starts.
    pub(crate) truncated_at: usize,
    /// Where the first skipped stretch starts, for the note.
    pub(crate) first_skip: Option<usize>,
}

/// A record-stream failure in strict mode (or with nothing readable).
#[derive(Debug, PartialEq, Eq)]
pub(crate) struct StreamError {
    /// Where.
    pub(crate) offset: usize,
    /// `true` when the file ended inside a record.
    pub(crate) truncated: bool,
    /// What was expected there.
    pub(crate) expected: String,
}

/// Reads every record of `input` with `layout`, from the first phasing byte on. A damaged
/// record resynchronises on the next phasing byte (counted), unless `strict`.
pub(crate) fn stream(input: &[u8], layout: Layout, strict: bool) -> Result<Stream, StreamError> {
    let len = layout.len();
    let parse = record(layout);
    let mut out = Stream {
        records: Vec::with_capacity(input.len() / len),
        ..Stream::default()
    };
    let mut pos = input
        .iter()
        .position(|b| b & 0x80 != 0)
        .unwrap_or(input.len());
    if pos > 0 {
        if strict {
            return Err(StreamError {
                offset: 0,
                truncated: false,
                expected: "a record start (phasing bit set) as the first byte".into(),
            });
        }
        out.skipped += pos;
        out.resyncs += 1;
        out.first_skip = Some(0);
    }
    while pos < input.len() {
        // Fast path for the common case, a whole record with its phasing right; anything else
        // goes through the grammar rule, which says what is wrong.
        if let Some(r) = input.get(pos..pos + len).and_then(|b| quick(b, layout)) {
            out.records.push(r);
            pos += len;
            continue;
        }
        let rest = &input[pos..];
        match parse(rest) {
            Ok((_, r)) => {
                out.records.push(r);
                pos += len;
            }
            Err(nom::Err::Error(e) | nom::Err::Failure(e)) => {
                let bad = input.len() - e.rest.len();
                let within = rest.len() >= len;
                let phase =
                    bad > pos || rest[0] & 0x80 == 0 || rest[1..].iter().any(|b| b & 0x80 != 0);
                if !within && !phase {
                    // The file ends inside the last record.
                    if strict {
                        return Err(StreamError {
                            offset: pos,
                            truncated: true,
                            expected: format!(
                                "{len} bytes of a {} record, found {}",
                                layout.mode.name(),
                                rest.len()
                            ),
                        });
                    }
                    out.truncated_tail = rest.len();
                    out.truncated_at = pos;
                    break;
                }
                if strict {
                    return Err(StreamError {
                        offset: bad,
                        truncated: false,
                        expected: e.expected.into(),
                    });
                }
                let next = rest
                    .iter()
                    .skip(1)
                    .position(|b| b & 0x80 != 0)
                    .map_or(rest.len(), |i| i + 1);
                out.skipped += next;
                out.resyncs += 1;
                out.first_skip.get_or_insert(pos);
                pos += next;
            }
            Err(nom::Err::Incomplete(_)) => break,
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gap_histogram_is_the_byte_by_byte_one() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        for len in [1, 2, 9, 16, 17, 63, 64, 65, 200, 1001] {
            for density in [2u64, 7, 13, 40] {
                let bytes: Vec<u8> = (0..len)
                    .map(|_| {
                        x ^= x << 13;
                        x ^= x >> 7;
                        x ^= x << 17;
                        let b = (x >> 32) as u8 & 0x7f;
                        if (x >> 8).is_multiple_of(density) {
                            b | 0x80
                        } else {
                            b
                        }
                    })
                    .collect();
                for first in [0, 1, 5, len / 2, len - 1].into_iter().filter(|f| *f < len) {
                    let mut hist = [0usize; 27];
                    let (mut gaps, mut last) = (0, first);
                    for (i, b) in bytes.iter().enumerate().skip(first + 1) {
                        if b & 0x80 != 0 {
                            if i - last < 27 {
                                hist[i - last] += 1;
                            }
                            gaps += 1;
                            last = i;
                        }
                    }
                    assert_eq!(gap_histogram(&bytes, first), (hist, gaps), "{len} {first}");
                }
            }
        }
    }

    /// The constructed POSITION/ANGLES example of formats.md §2.1.
    const SPEC: [u8; 12] = [
        0xE3, 0x11, 0x0E, 0x77, 0x39, 0x04, 0x00, 0x10, 0x39, 0x7C, 0x00, 0x20,
    ];

    #[test]
    fn word_decodes_the_spec_example() {
        assert_eq!(word(0xE3, 0x11), 9100);
        let x = f64::from(word(0xE3, 0x11)) * 36.0 / 32768.0;
        assert!((x - 9.998).abs() < 1e-3);
        let el = f64::from(word(0x39, 0x7C)) * 180.0 / 32768.0;
        assert!((el + 9.998).abs() < 1e-3);
    }

    #[test]
    fn unword_inverts_word() {
        for v in [-32768i16, -4, 0, 4, 9100, 32764] {
            let [a, b] = unword(v);
            assert_eq!(word(a, b), v);
        }
    }

    #[test]
    fn record_rule_checks_phasing() {
        let layout = Layout {
            mode: Mode::PositionAngles,
            button: false,
            group: false,
        };
        let (rest, r) = record(layout)(&SPEC).unwrap();
        assert!(rest.is_empty());
        assert_eq!(quick(&SPEC, layout), Some(r));
        assert_eq!(r.words[3], 8192); // 45 degrees
        let mut bad = SPEC;
        bad[5] |= 0x80;
        let e = record(layout)(&bad).unwrap_err();
        let nom::Err::Error(e) = e else { panic!() };
        assert_eq!(e.rest.len(), 7);
        assert!(record(layout)(&SPEC[..11]).is_err());
    }

    #[test]
    fn detection_finds_position_angles_and_group_bytes() {
        let mut bytes = Vec::new();
        for i in 0..10u8 {
            bytes.extend_from_slice(&SPEC);
            bytes.push(1 + i % 3);
        }
        let d = detect(&bytes, Forced::default()).unwrap();
        assert_eq!(d.layout.mode, Mode::PositionAngles);
        assert!(d.layout.group && !d.layout.button);
        assert_eq!(d.regular, d.gaps);
    }

    #[test]
    fn forced_mode_must_fit_the_period() {
        let bytes: Vec<u8> = SPEC.iter().chain(SPEC.iter()).copied().collect();
        let forced = Forced {
            mode: Some(Mode::Quaternion),
            ..Forced::default()
        };
        assert_eq!(detect(&bytes, forced), Err(DetectError::ForcedMismatch(12)));
        assert_eq!(
            detect(b"abc", Forced::default()),
            Err(DetectError::NoPhasing)
        );
    }

    #[test]
    fn stream_resynchronises_and_counts() {
        let layout = Layout {
            mode: Mode::PositionAngles,
            button: false,
            group: false,
        };
        let mut bytes = SPEC.to_vec();
        bytes.extend_from_slice(&SPEC[..7]); // a record losing 5 bytes
        bytes.extend_from_slice(&SPEC);
        bytes.extend_from_slice(&SPEC[..4]); // cut short at the end
        let s = stream(&bytes, layout, false).unwrap();
        assert_eq!(s.records.len(), 2);
        assert_eq!((s.skipped, s.resyncs, s.truncated_tail), (7, 1, 4));
        let e = stream(&bytes, layout, true).unwrap_err();
        assert_eq!(e.offset, 19);
    }
}
