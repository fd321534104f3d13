//! [`PolhemusAsciiReader`]: FASTRAK / ISOTRAK / 3SPACE ASCII records to a [`Recording`] in the
//! canonical frame.

use std::borrow::Cow;

use kokkaku_model::{
    Confidence, FormatInfo, FormatReader, LengthUnit, ReadError, ReadErrorKind, ReadOptions,
    Recording, WriteError, WriteOptions,
};
use kokkaku_readkit::polhemus::{list_text, parse_list, plausible_unit, units_option};
use kokkaku_readkit::stations::{Sample, TrackLimit, Tracks, orientation_to_canonical};
use kokkaku_readkit::text::classic_mac_line_ends;
use nom::Finish;

use crate::error::{ID, RecordError};
use crate::parse::{
    BOM, Layout, detect_layout, record_header, station_number, status_record, trim_line_end,
};

/// The Polhemus FASTRAK / ISOTRAK / 3SPACE ASCII reader and writer.
pub struct PolhemusAsciiReader;

static INFO: FormatInfo = FormatInfo {
    id: ID,
    name: "Polhemus FASTRAK / ISOTRAK ASCII",
    description: "Polhemus FASTRAK, ISOTRAK and 3SPACE ASCII records: `0`, station, error byte, fixed-width numbers, CR LF",
    extensions: &["txt", "fst"],
    orientations: true,
};

impl FormatReader for PolhemusAsciiReader {
    fn info(&self) -> &'static FormatInfo {
        &INFO
    }

    fn sniff(&self, head: &[u8]) -> Option<Confidence> {
        crate::sniff::sniff(&classic_mac_line_ends(head))
    }

    fn read(&self, input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
        // A capture saved on a classic Mac ends records with CR alone: read as LF.
        read(&classic_mac_line_ends(input), origin, opts)
    }

    fn has_writer(&self) -> bool {
        true
    }

    fn write(&self, recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
        crate::writer::write(recording, opts)
    }
}

/// A reader option that could not be used.
fn bad_option(origin: &str, message: String) -> ReadError {
    ReadError::file(ReadErrorKind::Unsupported, ID, origin, message)
        .with_help("see the reader options in formats/polhemus-ascii/README.md")
}

/// The first damaged record, and how many there were.
struct Damage {
    count: usize,
    first: Option<ReadError>,
}

impl Damage {
    /// One more damaged record; `strict` makes it the error. The diagnostic is built only
    /// when it is kept (the first, or the error): building one locates it from the start of
    /// the text and copies the text up to it, so building every one made a file of damaged
    /// lines quadratic in its length.
    fn hurt(
        &mut self,
        strict: bool,
        diagnostic: impl FnOnce() -> ReadError,
    ) -> Result<(), ReadError> {
        if strict {
            return Err(built(diagnostic()));
        }
        self.count += 1;
        if self.first.is_none() {
            self.first = Some(built(diagnostic()));
        }
        Ok(())
    }
}

#[cfg(test)]
thread_local! {
    /// Text bytes the diagnostics built on this thread located and copied (a unit test
    /// holds it to the input's length).
    static DIAGNOSTIC_BYTES: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// A diagnostic just built (counted under test).
fn built(e: ReadError) -> ReadError {
    #[cfg(test)]
    if let kokkaku_model::Location::Line { offset, .. } = e.location {
        DIAGNOSTIC_BYTES.with(|b| b.set(b.get() + offset));
    }
    e
}

#[allow(
    clippy::too_many_lines,
    reason = "one pass over the lines, with the damage policy inline; splitting it scatters the state"
)]
fn read(input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
    if input.iter().all(u8::is_ascii_whitespace) {
        return Err(ReadError::file(
            ReadErrorKind::Empty,
            ID,
            origin,
            "expected at least one record (`0`, station, error byte, numbers), found an empty file",
        ));
    }
    let text: Cow<'_, str> = match std::str::from_utf8(input) {
        Ok(t) => Cow::Borrowed(t),
        Err(e) if opts.strict => {
            let at = e.valid_up_to();
            let prefix = std::str::from_utf8(&input[..at]).unwrap_or("");
            return Err(ReadError::text(
                ReadErrorKind::Syntax,
                ID,
                origin,
                prefix,
                at,
                0,
                format!(
                    "byte 0x{:02x} is not text; expected an ASCII record",
                    input[at]
                ),
            ));
        }
        // Line noise: the damaged records fail to parse below and are skipped and counted.
        Err(_) => String::from_utf8_lossy(input),
    };
    let text: &str = &text;
    let list = match opts.params.get("list") {
        Some(l) => Some(
            parse_list(l)
                .and_then(|l| Layout::from_list(&l))
                .map_err(|m| bad_option(origin, format!("reader option list={l}: {m}")))?,
        ),
        None => None,
    };
    let units = match opts.params.get("units") {
        Some(u) => Some(units_option(u).ok_or_else(|| {
            bad_option(
                origin,
                format!("reader option units={u}: expected `in` or `cm`"),
            )
        })?),
        None => None,
    };

    // Records are about as long as the first one.
    let first_line = text
        .as_bytes()
        .split(|b| *b == b'\n')
        .find(|l| l.first() == Some(&b'0'))
        .map_or(1, <[u8]>::len);
    let mut tracks =
        Tracks::new(opts.max_sensors, opts.max_frames).with_hint(text.len() / first_line.max(8));
    // Per station: its layout and the fewest bytes a record of it may have.
    let mut layouts: [Option<(Layout, usize)>; 16] = Default::default();
    let list_needed = list.as_ref().map_or(0, needed_bytes);
    let mut status_units: Option<LengthUnit> = None;
    let mut damage = Damage {
        count: 0,
        first: None,
    };
    let mut records = 0usize;
    let mut flagged = 0usize;
    let bytes = text.as_bytes();
    // A UTF-8 byte order mark (a Windows editor's save) is not part of the first record.
    let mut offset = if bytes.starts_with(BOM) { BOM.len() } else { 0 };
    let strict = opts.strict;
    while offset < bytes.len() {
        let end = memchr_newline(&bytes[offset..]).map_or(bytes.len(), |i| offset + i);
        let line = trim_line_end(&bytes[offset..end]);
        let start = offset;
        offset = end + 1;
        if line.iter().all(|b| *b == b' ' || *b == b'\t') {
            continue;
        }
        if line[0] == b'2' {
            match status_record(line).finish() {
                Ok((_, (_, code))) => {
                    status_units = Some(if code & 2 == 0 {
                        LengthUnit::Inches
                    } else {
                        LengthUnit::Centimetres
                    });
                }
                Err(_) if line.get(2).is_some_and(u8::is_ascii_alphabetic) => {
                    // Another command response: kept out of the samples.
                }
                Err(_) => damage.hurt(strict, || {
                    located(
                        text,
                        origin,
                        start,
                        line,
                        line,
                        "a status record `2`, station, `S`, configuration code",
                    )
                })?,
            }
            continue;
        }
        let (body, (station, error)) = match record_header(line).finish() {
            Ok(x) => x,
            Err(e) => {
                damage.hurt(strict, || syntax(text, origin, start, line, &e))?;
                continue;
            }
        };
        let number = station_number(station).unwrap_or(1);
        let slot = &mut layouts[usize::from(number)];
        let (layout, needed) = match (slot.as_ref(), list.as_ref()) {
            (Some((l, n)), _) => (l, *n),
            (None, Some(l)) => (l, list_needed),
            (None, None) => {
                if let Some(l) = detect_layout(body) {
                    let n = needed_bytes(&l);
                    (&slot.insert((l, n)).0, n)
                } else {
                    damage.hurt(strict, || {
                        located(
                            text,
                            origin,
                            start,
                            line,
                            body,
                            "numbers of a known output list (position, then Euler angles, quaternion or direction cosines)",
                        )
                        .with_help("name the output list with `--reader-opt list=2,4,1`")
                    })?;
                    continue;
                }
            }
        };
        if body.len() < needed {
            let at = start + line.len();
            damage.hurt(strict, || {
                ReadError::text(
                    ReadErrorKind::Truncated,
                    ID,
                    origin,
                    text,
                    at,
                    0,
                    format!(
                        "record ends after {} of {} bytes; expected the rest of output list {}",
                        body.len() + 3,
                        needed + 3,
                        list_text(&layout.items)
                    ),
                )
            })?;
            continue;
        }
        let values = match layout.values(body) {
            Ok(v) => v,
            Err(e) => {
                damage.hurt(strict, || syntax(text, origin, start, line, &e))?;
                continue;
            }
        };
        records += 1;
        let valid = error == b' ' && values.sane;
        flagged += usize::from(error != b' ');
        let sample = Sample {
            station: number,
            position: values.position,
            orientation: values.orientation.map(orientation_to_canonical),
            status: error,
            valid,
        };
        if let Err(limit) = tracks.push(&sample) {
            return Err(limit_error(origin, limit, opts));
        }
    }
    if records == 0 {
        return Err(damage.first.unwrap_or_else(|| {
            ReadError::file(
                ReadErrorKind::Empty,
                ID,
                origin,
                "expected at least one record, found none",
            )
        }));
    }

    let mut notes = Vec::new();
    let (unit, declared) = if let Some(u) = units {
        notes.push(format!("units {} from the reader option", u.short_name()));
        (u, false)
    } else if let Some(u) = status_units {
        notes.push(format!("units {} from the status record", u.short_name()));
        (u, true)
    } else {
        let (u, why) = plausible_unit(tracks.reach(), "the FASTRAK default");
        notes.push(why);
        (u, false)
    };
    if damage.count > 0 {
        let first = damage
            .first
            .map(|e| e.location.to_string())
            .unwrap_or_default();
        notes.push(format!(
            "skipped {} damaged record(s), the first at {first}",
            damage.count
        ));
    }
    if flagged > 0 {
        notes.push(format!(
            "{flagged} record(s) carry an error byte: kept as invalid samples"
        ));
    }
    let detected: Vec<(usize, String)> = layouts
        .iter()
        .enumerate()
        .filter_map(|(n, l)| l.as_ref().map(|(l, _)| (n, list_text(&l.items))))
        .collect();
    match detected.as_slice() {
        [] => {}
        [(_, first), rest @ ..] if rest.iter().all(|(_, l)| l == first) => {
            notes.push(format!("output list {first} (detected, every station)"));
        }
        _ => {
            for (n, l) in &detected {
                notes.push(format!("station {n}: output list {l} (detected)"));
            }
        }
    }
    let mut recording = Recording::new(kokkaku_readkit::polhemus::source_frame(unit, declared));
    recording.frame_rate =
        kokkaku_readkit::polhemus::rate_option(&opts.params).map_err(|m| bad_option(origin, m))?;
    recording.sensors = tracks.finish(unit);
    recording.reader_notes = notes;
    Ok(recording)
}

/// The fewest bytes after the header a record of `layout` may have.
fn needed_bytes(layout: &Layout) -> usize {
    layout.width().saturating_sub(layout_slack(layout))
}

/// Bytes a log may trim off a record's end: trailing space items and the last extended
/// number's blank.
fn layout_slack(layout: &Layout) -> usize {
    let spaces = layout
        .items
        .iter()
        .rev()
        .take_while(|i| matches!(i.item, kokkaku_readkit::polhemus::Item::Space))
        .count();
    let blank = layout.items[..layout.items.len() - spaces]
        .last()
        .is_some_and(|i| i.extended && i.item.values() > 0);
    spaces + usize::from(blank)
}

/// The next LF in `b`.
fn memchr_newline(b: &[u8]) -> Option<usize> {
    kokkaku_readkit::numbers::find_byte(b'\n', b)
}

/// The reader limit that was hit.
fn limit_error(origin: &str, limit: TrackLimit, opts: &ReadOptions) -> ReadError {
    let message = limit.message(opts);
    ReadError::file(ReadErrorKind::Limit, ID, origin, message)
}

/// A syntax error at the point a rule failed.
fn syntax(text: &str, origin: &str, start: usize, line: &[u8], e: &RecordError<'_>) -> ReadError {
    let expected = if e.expected.is_empty() {
        "a record"
    } else {
        e.expected
    };
    let kind = if e.rest.is_empty() {
        ReadErrorKind::Truncated
    } else {
        ReadErrorKind::Syntax
    };
    let at = start + (line.len() - e.rest.len());
    let found = describe(e.rest);
    ReadError::text(
        kind,
        ID,
        origin,
        text,
        at,
        e.rest.len().min(7),
        format!("expected {expected}, found {found}"),
    )
}

/// An error at a stretch of a line.
fn located(
    text: &str,
    origin: &str,
    start: usize,
    line: &[u8],
    part: &[u8],
    expected: &str,
) -> ReadError {
    let at = start + (line.len() - part.len());
    ReadError::text(
        ReadErrorKind::Syntax,
        ID,
        origin,
        text,
        at,
        part.len(),
        format!("expected {expected}, found {}", describe(part)),
    )
}

/// A short quote of what was found.
fn describe(rest: &[u8]) -> String {
    if rest.is_empty() {
        return "the end of the line".into();
    }
    let s: String = String::from_utf8_lossy(&rest[..rest.len().min(12)]).into_owned();
    format!("`{}`", s.trim_end())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `n` damaged records of every kind the lenient reader skips, each after a good frame.
    fn damaged_take(n: usize) -> String {
        let damage = [
            "01   12.00   0.0#\u{7f} @@ 10.00   1.00  -1.00\r\n", // not a number
            "02   12.00   2.00\r\n",                              // cut short
            "0x   12.00   2.00 -15.00  10.00   1.00  -1.00\r\n",  // no station
            "2Q1 broken status\r\n",                              // a status record's shape
        ];
        let mut text = String::new();
        for i in 0..n {
            text.push_str("01   10.00   0.00 -15.00   0.00   1.00  -1.00\r\n");
            text.push_str("02   10.00   2.00 -15.00   0.00   1.00  -1.00\r\n");
            text.push_str(damage[i % damage.len()]);
        }
        text
    }

    /// Work on diagnostics grows with the input, not with its square: over a sweep of sizes,
    /// the text the diagnostics located and copied stays within one input length (every
    /// damaged line built one, and each copied the text before it: 100 times the input at
    /// 800 lines).
    #[test]
    fn damaged_lines_cost_linear_work() {
        for n in [25, 100, 400, 1600] {
            let text = damaged_take(n);
            DIAGNOSTIC_BYTES.with(|b| b.set(0));
            let rec = read(text.as_bytes(), "t", &ReadOptions::default()).unwrap();
            let work = DIAGNOSTIC_BYTES.with(std::cell::Cell::get);
            assert!(
                work <= text.len(),
                "{n} lines: {work} bytes for {}",
                text.len()
            );
            let note = format!("skipped {n} damaged record(s), the first at 3:42");
            assert!(rec.reader_notes.contains(&note), "{:?}", rec.reader_notes);
            assert_eq!(rec.frame_count(), n);
        }
    }

    #[test]
    fn strict_reading_builds_the_first_diagnostic_only() {
        let text = damaged_take(100);
        DIAGNOSTIC_BYTES.with(|b| b.set(0));
        let opts = ReadOptions {
            strict: true,
            ..ReadOptions::default()
        };
        let e = read(text.as_bytes(), "t", &opts).unwrap_err();
        let kokkaku_model::Location::Line { line, offset, .. } = e.location else {
            panic!("{:?}", e.location);
        };
        assert_eq!(line, 3);
        // The error itself, and no other.
        assert_eq!(DIAGNOSTIC_BYTES.with(std::cell::Cell::get), offset);
    }

    #[test]
    fn line_end_variants_read_as_cr_lf() {
        let records = [
            "01   10.25  -5.00   2.50  45.00 -10.00  90.00",
            "02   -3.10  12.00  18.75 170.25  -2.50   0.00",
            "01   10.50  -5.25   2.75  46.00 -10.50  89.00",
            "02   -3.00  12.25  18.50 171.00  -2.00   0.50",
        ];
        let join = |end: &str| records.iter().flat_map(|r| [*r, end]).collect::<String>();
        let opts = ReadOptions::default();
        let want = read(join("\r\n").as_bytes(), "t.txt", &opts).unwrap();
        assert_eq!(want.frame_count(), 2);
        for text in [
            join("\r"),
            join("\r\r\n"),
            format!("\u{feff}{}", join("\r\n")),
        ] {
            let got = PolhemusAsciiReader
                .read(text.as_bytes(), "t.txt", &opts)
                .unwrap();
            assert_eq!(got.sensors.len(), want.sensors.len(), "{text:?}");
            for (g, w) in got.sensors.iter().zip(&want.sensors) {
                assert_eq!(g.positions, w.positions, "{text:?}");
                assert_eq!(g.orientations, w.orientations, "{text:?}");
                assert_eq!(g.valid, w.valid, "{text:?}");
            }
            assert!(PolhemusAsciiReader.sniff(text.as_bytes()).is_some());
        }
    }
}
