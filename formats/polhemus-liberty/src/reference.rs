//! The reader as it was before the clean-stream fast path, every record through the plan
//! decoder and readkit's `Tracks`: the reference the reader must equal, byte for byte and
//! capacity for capacity, on any input (`reader::tests`). Test-only; kept verbatim apart from
//! taking the size detection, the resynchronisation and the option helpers from `reader`,
//! which both share.

use kokkaku_model::{ReadError, ReadErrorKind, ReadOptions, Recording};
use kokkaku_readkit::polhemus::{plausible_unit, units_option};
use kokkaku_readkit::stations::{Sample, Tracks, orientation_to_canonical};
use nom::Finish;

use crate::error::ID;
use crate::parse::{
    Item, Plan, detect_list, header, list_text, list_width, parse_list, quick_header,
};
use crate::reader::{SizeMeaning, bad_option, detect_size, header_at, rate_from_stamps, resync};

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
            "expected records starting with a preamble (LY, PA, …), found an empty file",
        ));
    }
    let list = match opts.params.get("list") {
        Some(l) => Some(
            parse_list(l)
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
    let size = match opts.params.get("size").map(String::as_str) {
        Some("payload") => SizeMeaning::Payload,
        Some("record") => SizeMeaning::Record,
        Some(other) => {
            return Err(bad_option(
                origin,
                format!("reader option size={other}: expected `payload` or `record`"),
            ));
        }
        None => detect_size(input),
    };

    let first_total = header_at(input, 0, size).map_or(9, |(_, total)| total);
    let mut tracks =
        Tracks::new(opts.max_sensors, opts.max_frames).with_hint(input.len() / first_total);
    let mut lists: Vec<(u8, usize, Vec<Item>, Plan)> = Vec::new();
    let fixed_plan = list.as_deref().map(Plan::new);
    let mut last_list = [u8::MAX; 256];
    let mut first_preamble = None;
    let mut skipped_bytes = 0usize;
    let mut resyncs = 0usize;
    let mut first_damage = None;
    let mut flagged = 0usize;
    let mut records = 0usize;
    let mut stamps: Vec<u32> = Vec::new();
    let mut stamp_station = None;
    let mut notes = Vec::new();
    let mut at = 0;
    while at < input.len() {
        let parsed = quick_header(&input[at..])
            .map_or_else(|| header(&input[at..]).finish(), |h| Ok((&input[at..], h)));
        let (h, total) = match parsed {
            Ok((_, h)) if at + size.total(h) <= input.len() && size.total(h) > 8 => {
                (h, size.total(h))
            }
            Ok((_, h)) => {
                let total = size.total(h);
                let e = ReadError::binary(
                    ReadErrorKind::Truncated,
                    ID,
                    origin,
                    at,
                    format!(
                        "record of station {} needs {total} bytes, the file ends after {}",
                        h.station,
                        input.len() - at
                    ),
                );
                if opts.strict || records == 0 {
                    return Err(e);
                }
                notes.push(format!(
                    "last record truncated at byte {at}: {} bytes dropped",
                    input.len() - at
                ));
                break;
            }
            Err(e) => {
                let err_at = input.len() - e.rest.len();
                let found = e
                    .rest
                    .iter()
                    .take(4)
                    .map(|b| format!("{b:02x}"))
                    .collect::<Vec<_>>()
                    .join(" ");
                let expected = if e.expected.is_empty() {
                    "a record header"
                } else {
                    e.expected
                };
                let kind = if e.rest.is_empty() {
                    ReadErrorKind::Truncated
                } else {
                    ReadErrorKind::Syntax
                };
                let err = ReadError::binary(
                    kind,
                    ID,
                    origin,
                    err_at,
                    format!(
                        "expected {expected}, found {}",
                        if found.is_empty() {
                            "the end of the file".to_owned()
                        } else {
                            found
                        }
                    ),
                );
                if opts.strict {
                    return Err(err);
                }
                first_damage.get_or_insert(err);
                resyncs += 1;
                if let Some(next) = resync(input, at + 1, size) {
                    skipped_bytes += next - at;
                    at = next;
                    continue;
                }
                skipped_bytes += input.len() - at;
                break;
            }
        };
        let body = &input[at + 8..at + total];
        // The station's last list first: a take repeats it record after record.
        let cached = usize::from(last_list[usize::from(h.station)]);
        let known = if lists
            .get(cached)
            .is_some_and(|(s, len, _, _)| *s == h.station && *len == body.len())
        {
            Some(cached)
        } else {
            lists
                .iter()
                .position(|(s, len, _, _)| *s == h.station && *len == body.len())
        };
        if let Some(i) = known {
            last_list[usize::from(h.station)] = i as u8;
        }
        let (station_list, plan): (&[Item], Plan) = if let (Some(l), Some(p)) = (&list, fixed_plan)
        {
            (l, p)
        } else if let Some(i) = known {
            (&lists[i].2, lists[i].3)
        } else if let Some(l) = detect_list(body) {
            let plan = Plan::new(&l);
            lists.push((h.station, body.len(), l, plan));
            (&lists[lists.len() - 1].2, plan)
        } else {
            let err = ReadError::binary(
                ReadErrorKind::Syntax,
                ID,
                origin,
                at + 8,
                format!(
                    "expected a payload of a known output list (position, quaternion or Euler angles, timestamp, buttons), found {} bytes",
                    body.len()
                ),
            )
            .with_help("name the output list with `--reader-opt list=2,7,8,0`");
            if opts.strict || records == 0 {
                return Err(err);
            }
            first_damage.get_or_insert(err);
            skipped_bytes += total;
            resyncs += 1;
            at += total;
            continue;
        };
        if plan.width() > body.len() {
            let err = ReadError::binary(
                ReadErrorKind::Inconsistent,
                ID,
                origin,
                at + 6,
                format!(
                    "response size {} is shorter than output list {} ({} bytes)",
                    h.size,
                    list_text(station_list),
                    list_width(station_list)
                ),
            );
            if opts.strict || records == 0 {
                return Err(err);
            }
            first_damage.get_or_insert(err);
            skipped_bytes += total;
            resyncs += 1;
            at += total;
            continue;
        }
        let Some(p) = plan.decode(body) else {
            // The width was checked above.
            return Err(ReadError::binary(
                ReadErrorKind::Truncated,
                ID,
                origin,
                at + 8,
                "expected a whole payload",
            ));
        };
        first_preamble.get_or_insert(h.preamble);
        records += 1;
        let ok_error = h.error == 0 || h.error == b' ';
        flagged += usize::from(!ok_error);
        if let Some(t) = p.timestamp
            && *stamp_station.get_or_insert(h.station) == h.station
        {
            stamps.push(t);
        }
        let sample = Sample {
            station: h.station,
            position: p.position,
            orientation: p.orientation.map(orientation_to_canonical),
            status: h.error,
            valid: ok_error && p.sane,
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
        at += total;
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
        None => plausible_unit(tracks.reach(), "the Polhemus default"),
    };
    let mut front = vec![why];
    if size == SizeMeaning::Record {
        front.push("the response size counts the whole record (header included)".into());
    }
    if resyncs > 0 {
        let first = first_damage
            .map(|e| e.location.to_string())
            .unwrap_or_default();
        front.push(format!(
            "resynchronised {resyncs} time(s) on the preamble, skipping {skipped_bytes} bytes; the first fault at {first}"
        ));
    }
    if flagged > 0 {
        front.push(format!(
            "{flagged} record(s) carry an error byte: kept as invalid samples"
        ));
    }
    lists.sort_by_key(|(s, len, _, _)| (*s, *len));
    match lists.as_slice() {
        [] => {}
        [(_, _, first, _), rest @ ..] if rest.iter().all(|(_, _, l, _)| l == first) => {
            front.push(format!(
                "output list {} (detected, every station)",
                list_text(first)
            ));
        }
        _ => {
            for (s, _, l, _) in &lists {
                front.push(format!(
                    "station {s}: output list {} (detected)",
                    list_text(l)
                ));
            }
        }
    }
    front.extend(notes);
    let preamble = first_preamble.unwrap_or(*b"LY");
    let device = match &preamble {
        b"LY" => "LIBERTY",
        b"PA" => "PATRIOT",
        b"LU" => "LIBERTY LATUS",
        b"MM" => "MINUTEMAN",
        b"PL" => "PATRIOT LATUS",
        _ => "FASTRAK (PDI)",
    };
    let mut recording = Recording::new(kokkaku_readkit::polhemus::source_frame(unit, false));
    recording.metadata.insert("device".into(), device.into());
    recording.frame_rate = rate_from_stamps(&stamps);
    if recording.frame_rate.is_some() {
        front.push("frame rate from the timestamps".into());
    } else if &preamble == b"LY" {
        recording.frame_rate = Some(240.0);
        front.push("no timestamps: 240 Hz assumed (the LIBERTY update rate)".into());
    }
    recording.sensors = tracks.finish(unit);
    recording.reader_notes = front;
    Ok(recording)
}
