//! [`PolhemusFastrakBinaryReader`]: FASTRAK IEEE binary records to a [`Recording`] in the
//! canonical frame, resynchronising on the record header after damage.

use kokkaku_model::{
    Confidence, FormatInfo, FormatReader, ReadError, ReadErrorKind, ReadOptions, Recording,
    WriteError, WriteOptions,
};
use kokkaku_readkit::polhemus::{list_text, parse_list, plausible_unit, units_option};
use kokkaku_readkit::stations::{Sample, Tracks, orientation_to_canonical};
use nom::Finish;

use crate::error::ID;
use crate::parse::{
    Layout, Plan, detect_layout, header, leading_bodies, period_candidates, quick_header,
    starts_record,
};

/// The Polhemus FASTRAK IEEE binary reader and writer.
pub struct PolhemusFastrakBinaryReader;

static INFO: FormatInfo = FormatInfo {
    id: ID,
    name: "Polhemus FASTRAK IEEE binary",
    description: "Polhemus FASTRAK binary records (format f): `0`, station, error byte, little-endian IEEE floats",
    extensions: &["bin", "fsb"],
    orientations: true,
};

impl FormatReader for PolhemusFastrakBinaryReader {
    fn info(&self) -> &'static FormatInfo {
        &INFO
    }

    fn sniff(&self, head: &[u8]) -> Option<Confidence> {
        crate::sniff::sniff(head)
    }

    fn read(&self, input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
        read(input, origin, opts)
    }

    fn has_writer(&self) -> bool {
        true
    }

    fn write(&self, recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
        crate::writer::write(recording, opts)
    }
}

fn bad_option(origin: &str, message: String) -> ReadError {
    ReadError::file(ReadErrorKind::Unsupported, ID, origin, message)
        .with_help("see the reader options in formats/polhemus-fastrak-binary/README.md")
}

/// The next offset after `from` where a record starts and the next one follows it (or the
/// input ends there).
fn resync(input: &[u8], from: usize, period: usize) -> Option<usize> {
    (from..input.len()).find(|&at| {
        starts_record(input, at, period)
            && (at + period == input.len() || starts_record(input, at + period, period))
    })
}

/// The layout to read with: the `list` option, or one detected from the first records.
fn layout(input: &[u8], origin: &str, opts: &ReadOptions) -> Result<(Layout, bool), ReadError> {
    if let Some(l) = opts.params.get("list") {
        let layout = parse_list(l)
            .and_then(|list| Layout::from_list(&list))
            .map_err(|m| bad_option(origin, format!("reader option list={l}: {m}")))?;
        return Ok((layout, false));
    }
    let help = "name the output list with `--reader-opt list=2,4,1`";
    let candidates = period_candidates(input);
    for &period in &candidates {
        if let Some(l) = detect_layout(&leading_bodies(input, period)) {
            return Ok((l, true));
        }
    }
    let Some(&period) = candidates.first() else {
        let (kind, message, at) = match header(input).finish() {
            Err(e) => (
                ReadErrorKind::Syntax,
                format!("expected {}, found {}", e.expected, found(e.rest)),
                input.len() - e.rest.len(),
            ),
            Ok(_) => (
                ReadErrorKind::Truncated,
                format!(
                    "expected records of `0`, station, error byte and floats repeating at a fixed length, found {} bytes without a second header",
                    input.len()
                ),
                0,
            ),
        };
        let err = ReadError::binary(kind, ID, origin, at, message);
        return Err(if kind == ReadErrorKind::Truncated {
            err.with_help(help)
        } else {
            err
        });
    };
    let (kind, message) = if period == input.len() {
        (
            ReadErrorKind::Truncated,
            format!(
                "the only record is {period} bytes, which fits no known output list; expected a whole record"
            ),
        )
    } else {
        (
            ReadErrorKind::Syntax,
            format!("expected the floats of a known output list, found records of {period} bytes"),
        )
    };
    Err(ReadError::binary(kind, ID, origin, 3, message).with_help(help))
}

/// A few bytes in hex.
fn found(rest: &[u8]) -> String {
    if rest.is_empty() {
        return "the end of the file".into();
    }
    rest.iter()
        .take(4)
        .map(|b| format!("{b:02x}"))
        .collect::<Vec<_>>()
        .join(" ")
}

#[allow(
    clippy::too_many_lines,
    reason = "one pass over the records with the damage policy inline"
)]
fn read(input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
    if input.is_empty() {
        return Err(ReadError::file(
            ReadErrorKind::Empty,
            ID,
            origin,
            "expected records starting with `0`, station, error byte, found an empty file",
        ));
    }
    let units = match opts.params.get("units") {
        Some(u) => Some(units_option(u).ok_or_else(|| {
            bad_option(
                origin,
                format!("reader option units={u}: expected `in` or `cm`"),
            )
        })?),
        None => None,
    };
    let (layout, detected) = layout(input, origin, opts)?;
    let period = 3 + layout.width();
    let plan = Plan::new(&layout);
    let mut tracks = Tracks::new(opts.max_sensors, opts.max_frames).with_hint(input.len() / period);
    let mut notes = Vec::new();
    let mut first_damage: Option<ReadError> = None;
    let mut resyncs = 0usize;
    let mut skipped = 0usize;
    let mut flagged = 0usize;
    let mut records = 0usize;
    let mut at = 0;
    while at < input.len() {
        let rec = &input[at..];
        let parsed = quick_header(rec)
            .map_or_else(|| header(rec).finish(), Ok)
            .and_then(|(body, (station, error))| {
                plan.decode(body)
                    .map(|v| (station, error, v))
                    .map_err(|off| crate::error::RecordError {
                        rest: &body[off..],
                        expected: if off < body.len() {
                            "CR LF"
                        } else {
                            "the rest of the record"
                        },
                    })
            });
        let (station, error, values) = match parsed {
            Ok(x) => x,
            Err(e) => {
                let err_at = input.len() - e.rest.len();
                let truncated = e.rest.is_empty();
                let message = if truncated {
                    format!(
                        "record needs {period} bytes, the file ends after {}",
                        input.len() - at
                    )
                } else {
                    format!("expected {}, found {}", e.expected, found(e.rest))
                };
                let kind = if truncated {
                    ReadErrorKind::Truncated
                } else {
                    ReadErrorKind::Syntax
                };
                let err = ReadError::binary(
                    kind,
                    ID,
                    origin,
                    if truncated { at } else { err_at },
                    message,
                );
                if opts.strict {
                    return Err(err);
                }
                if records == 0 && resync(input, at + 1, period).is_none() {
                    return Err(first_damage.unwrap_or(err));
                }
                if truncated {
                    notes.push(format!(
                        "last record truncated at byte {at}: {} bytes dropped",
                        input.len() - at
                    ));
                    break;
                }
                first_damage.get_or_insert(err);
                resyncs += 1;
                if let Some(next) = resync(input, at + 1, period) {
                    skipped += next - at;
                    at = next;
                    continue;
                }
                skipped += input.len() - at;
                break;
            }
        };
        records += 1;
        flagged += usize::from(error != b' ');
        let sample = Sample {
            station,
            position: values.position,
            orientation: values.orientation.map(orientation_to_canonical),
            status: error,
            valid: error == b' ' && values.sane,
        };
        if let Err(limit) = tracks.push(&sample) {
            let message = limit.message(opts);
            return Err(ReadError::binary(
                ReadErrorKind::Limit,
                ID,
                origin,
                at,
                message,
            ));
        }
        at += period;
    }
    if records == 0 {
        return Err(first_damage.unwrap_or_else(|| {
            ReadError::file(
                ReadErrorKind::Empty,
                ID,
                origin,
                "expected at least one record, found none",
            )
        }));
    }
    let (unit, why) = match units {
        Some(u) => (
            u,
            format!("units {} from the reader option", u.short_name()),
        ),
        None => plausible_unit(tracks.reach(), "the FASTRAK default"),
    };
    let mut front = vec![why];
    if detected {
        front.push(format!(
            "output list {} (detected, {period}-byte records)",
            list_text(&layout.items)
        ));
    }
    if resyncs > 0 {
        let first = first_damage
            .map(|e| e.location.to_string())
            .unwrap_or_default();
        front.push(format!(
            "resynchronised {resyncs} time(s) on the record header, skipping {skipped} bytes; the first fault at {first}"
        ));
    }
    if flagged > 0 {
        front.push(format!(
            "{flagged} record(s) carry an error byte: kept as invalid samples"
        ));
    }
    front.extend(notes);
    let mut recording = Recording::new(kokkaku_readkit::polhemus::source_frame(unit, false));
    recording.frame_rate =
        kokkaku_readkit::polhemus::rate_option(&opts.params).map_err(|m| bad_option(origin, m))?;
    recording.sensors = tracks.finish(unit);
    recording.reader_notes = front;
    Ok(recording)
}
