//! The reader as it was before the clean-stream fast path, every record through the plan
//! decoder and readkit's `Tracks`: the reference the reader must equal, byte for byte and
//! capacity for capacity, on any input (`reader::tests`). Test-only; kept verbatim apart from
//! taking the layout detection and the option helpers from `reader`, which both share.

use kokkaku_model::{ReadError, ReadErrorKind, ReadOptions, Recording};
use kokkaku_readkit::polhemus::{list_text, plausible_unit, units_option};
use kokkaku_readkit::stations::{Sample, Tracks, orientation_to_canonical};
use nom::Finish;

use crate::error::ID;
use crate::parse::{Plan, header, quick_header, starts_record};
use crate::reader::{bad_option, found, layout};

/// The next offset after `from` where a record starts and the next one follows it (or the
/// input ends there).
fn resync(input: &[u8], from: usize, period: usize) -> Option<usize> {
    (from..input.len()).find(|&at| {
        starts_record(input, at, period)
            && (at + period == input.len() || starts_record(input, at + period, period))
    })
}

#[allow(
    clippy::too_many_lines,
    reason = "one pass over the records with the damage policy inline"
)]
pub(crate) fn read(input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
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
    let mut stretches: Vec<(usize, usize)> = Vec::new();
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
                    stretches.push((at, next));
                    at = next;
                    continue;
                }
                skipped += input.len() - at;
                stretches.push((at, input.len()));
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
        front.push(crate::reader::damage_note(
            resyncs, skipped, &stretches, &first,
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
