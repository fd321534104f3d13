//! [`PolhemusLibertyReader`]: LIBERTY / PATRIOT binary records to a [`Recording`] in the
//! canonical frame, resynchronising on the preamble after damage.

use kokkaku_model::{
    Confidence, FormatInfo, FormatReader, LengthUnit, ReadError, ReadErrorKind, ReadOptions,
    Recording, Sensor, WriteError, WriteOptions,
};
use kokkaku_readkit::polhemus::{plausible_unit, units_option};
use kokkaku_readkit::stations::{Sample, Tracks, orientation_to_canonical};
use nom::Finish;

use crate::error::ID;
use crate::parse::{
    Header, Item, Plan, detect_list, header, list_text, list_width, parse_list, quick_header,
};

/// The Polhemus LIBERTY / PATRIOT binary reader and writer.
pub struct PolhemusLibertyReader;

static INFO: FormatInfo = FormatInfo {
    id: ID,
    name: "Polhemus LIBERTY / PATRIOT binary",
    description: "Polhemus LIBERTY, PATRIOT, LATUS and MINUTEMAN binary records: 8-byte header with a two-letter preamble, little-endian floats",
    extensions: &["bin", "pdi"],
    orientations: true,
};

impl FormatReader for PolhemusLibertyReader {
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

/// Whether the header's size counts the payload only or the whole record.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SizeMeaning {
    Payload,
    Record,
}

impl SizeMeaning {
    /// Bytes of the whole record with this header.
    pub(crate) fn total(self, h: Header) -> usize {
        match self {
            SizeMeaning::Payload => 8 + usize::from(h.size),
            SizeMeaning::Record => usize::from(h.size).max(8),
        }
    }
}

pub(crate) fn bad_option(origin: &str, message: String) -> ReadError {
    ReadError::file(ReadErrorKind::Unsupported, ID, origin, message)
        .with_help("see the reader options in formats/polhemus-liberty/README.md")
}

/// A header at `at` whose record fits the input.
pub(crate) fn header_at(input: &[u8], at: usize, size: SizeMeaning) -> Option<(Header, usize)> {
    let (_, h) = header(input.get(at..)?).ok()?;
    let total = size.total(h);
    (at + total <= input.len() && total > 8).then_some((h, total))
}

/// The next offset after `from` where a record starts whose successor starts right after it
/// (or the input ends): the resynchronisation point.
pub(crate) fn resync(input: &[u8], from: usize, size: SizeMeaning) -> Option<usize> {
    (from..input.len().saturating_sub(7)).find(|&at| {
        header_at(input, at, size).is_some_and(|(_, total)| {
            at + total == input.len() || header_at(input, at + total, size).is_some()
        })
    })
}

/// The size meaning the first record supports: payload-only unless only the whole-record
/// reading lands on the next preamble.
pub(crate) fn detect_size(input: &[u8]) -> SizeMeaning {
    let lands = |m: SizeMeaning| {
        header_at(input, 0, m)
            .is_some_and(|(_, total)| total == input.len() || header(&input[total..]).is_ok())
    };
    if !lands(SizeMeaning::Payload) && lands(SizeMeaning::Record) {
        SizeMeaning::Record
    } else {
        SizeMeaning::Payload
    }
}

/// How the samples came out of the pass.
enum Sensors {
    /// Record by record: the unit still to apply.
    Tracks(Box<Tracks>),
    /// The clean-stream fast path: sorted and padded, the unit applied when `true`.
    Done(Vec<Sensor>, bool),
}

/// What one pass over the records gives the notes and the recording.
struct Pass {
    sensors: Sensors,
    reach: f64,
    flagged: usize,
    resyncs: usize,
    skipped_bytes: usize,
    first_damage: Option<ReadError>,
    notes: Vec<String>,
    /// Each station's detected list: station, payload bytes, list, plan.
    lists: Vec<(u8, usize, Vec<Item>, Plan)>,
    first_preamble: Option<[u8; 2]>,
    stamps: Vec<u32>,
}

/// The general path: record by record through readkit's `Tracks`, resynchronising on the
/// preamble after damage; every fault named.
#[allow(
    clippy::too_many_lines,
    reason = "one pass over the records with the damage policy inline"
)]
fn general(
    input: &[u8],
    origin: &str,
    opts: &ReadOptions,
    list: Option<&[Item]>,
    size: SizeMeaning,
) -> Result<Pass, ReadError> {
    let first_total = header_at(input, 0, size).map_or(9, |(_, total)| total);
    let mut tracks =
        Tracks::new(opts.max_sensors, opts.max_frames).with_hint(input.len() / first_total);
    let mut lists: Vec<(u8, usize, Vec<Item>, Plan)> = Vec::new();
    let fixed_plan = list.map(Plan::new);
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
        let (station_list, plan): (&[Item], Plan) = if let (Some(l), Some(p)) = (list, fixed_plan) {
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

    Ok(Pass {
        reach: tracks.reach(),
        sensors: Sensors::Tracks(Box::new(tracks)),
        flagged,
        resyncs,
        skipped_bytes,
        first_damage,
        notes,
        lists,
        first_preamble,
        stamps,
    })
}

#[allow(
    clippy::too_many_lines,
    reason = "the options, the pass, then the notes in the order they are printed"
)]
fn read(input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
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

    // The unit applied as the samples are stored when it is known, as `Tracks::finish` would.
    let scale = units
        .filter(|u| *u != LengthUnit::Metres)
        .map(LengthUnit::metres);
    let pass = match crate::fast::clean(input, size, list.as_deref(), scale, opts) {
        Some(c) => Pass {
            reach: c.reach,
            flagged: c.flagged,
            sensors: Sensors::Done(c.sensors, scale.is_some()),
            resyncs: 0,
            skipped_bytes: 0,
            first_damage: None,
            notes: Vec::new(),
            lists: c.lists,
            first_preamble: Some(c.preamble),
            stamps: c.stamps,
        },
        None => general(input, origin, opts, list.as_deref(), size)?,
    };
    let Pass {
        sensors,
        reach,
        flagged,
        resyncs,
        skipped_bytes,
        first_damage,
        notes,
        mut lists,
        first_preamble,
        stamps,
    } = pass;
    let (unit, why) = match units {
        Some(u) => (
            u,
            format!("units {} from the reader option", u.short_name()),
        ),
        None => plausible_unit(reach, "the Polhemus default"),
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
    recording.sensors = match sensors {
        Sensors::Tracks(tracks) => tracks.finish(unit),
        Sensors::Done(mut sensors, scaled) => {
            // `Tracks::finish`'s unit pass, where the unit was not known while reading.
            if !scaled && unit != LengthUnit::Metres {
                let m = unit.metres();
                for s in &mut sensors {
                    for p in &mut s.positions {
                        *p *= m;
                    }
                }
            }
            sensors
        }
    };
    recording.reader_notes = front;
    Ok(recording)
}

/// Frames per second from millisecond timestamps: the mean period over the take, snapped to
/// a whole number of hertz within 0.5 %.
pub(crate) fn rate_from_stamps(stamps: &[u32]) -> Option<f64> {
    let (first, last) = (*stamps.first()?, *stamps.last()?);
    let span = f64::from(last.checked_sub(first)?);
    if stamps.len() < 2 || span <= 0.0 {
        return None;
    }
    let rate = (stamps.len() - 1) as f64 * 1000.0 / span;
    let whole = rate.round();
    Some(if (rate - whole).abs() <= 0.005 * rate {
        whole
    } else {
        rate
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse::PREAMBLES;
    use proptest::prelude::*;

    use kokkaku_readkit::testing::read_outcome as outcome;
    use kokkaku_readkit::testing::{
        push_stream_floats, stream_euler, stream_position, stream_quaternion,
    };

    /// The output lists the streams are written with.
    const LISTS: [&str; 7] = ["2,7,8,0", "2,7", "2,4", "2,4,8,10,1", "2", "2,8", "7,2,0,1"];

    /// A stream of records from `seed`: `stations` stations, each with list `list` (with
    /// `irregular`, now and then one station with another list) and in an order
    /// that now and then changes and now and then missing one; preambles now and then
    /// another, error bytes, non-finite numbers, zero and long quaternions, angles beyond a
    /// turn, sizes counting the payload or (`whole`) the record; then damage: bits flipped,
    /// bytes inserted and deleted, the front or the end cut.
    #[allow(
        clippy::too_many_arguments,
        clippy::too_many_lines,
        reason = "a test stream with its knobs, written record by record"
    )]
    fn stream(
        seed: u64,
        list: &str,
        stations: u8,
        frames: usize,
        damage: usize,
        irregular: bool,
        whole: bool,
    ) -> Vec<u8> {
        let mut x = seed | 1;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let items = parse_list(list).unwrap();
        let other = parse_list(LISTS[(next() % LISTS.len() as u64) as usize]).unwrap();
        let odd = (next() % 4 == 0 && irregular).then(|| (next() % u64::from(stations)) as u8 + 1);
        let mut order: Vec<u8> = (1..=stations).collect();
        let (reorder, drop) = (next() % 3 == 0 && irregular, next() % 3 == 0 && irregular);
        let reach = [40.0, 200.0, 900.0][(next() % 3) as usize];
        let mut stamp = (next() % 1000) as u32;
        let mut out = Vec::new();
        for _ in 0..frames {
            if reorder && next() % 16 == 0 {
                let (i, j) = (next() as usize % order.len(), next() as usize % order.len());
                order.swap(i, j);
            }
            stamp += 4 + u32::from(next() % 8 == 0);
            for &station in &order {
                if drop && next() % 32 == 0 {
                    continue;
                }
                let list = if odd == Some(station) { &other } else { &items };
                let preamble = if next() % 64 == 0 {
                    *PREAMBLES[(next() % 6) as usize]
                } else {
                    *b"LY"
                };
                let e = match next() % 24 {
                    0 => b'E',
                    1 => b' ',
                    _ => 0,
                };
                let width = list_width(list) + if whole { 8 } else { 0 };
                out.extend_from_slice(&preamble);
                out.extend_from_slice(&[station, b'P', e, 0]);
                out.extend_from_slice(&(width as u16).to_le_bytes());
                for item in list {
                    let vals: Vec<f32> = match item {
                        Item::Space => {
                            out.push(b' ');
                            continue;
                        }
                        Item::Crlf => {
                            out.extend_from_slice(b"\r\n");
                            continue;
                        }
                        Item::Timestamp => {
                            out.extend_from_slice(&stamp.to_le_bytes());
                            continue;
                        }
                        Item::Buttons => {
                            out.extend_from_slice(&((next() % 3) as u32).to_le_bytes());
                            continue;
                        }
                        Item::Position => stream_position(&mut next, reach),
                        Item::Euler => stream_euler(&mut next),
                        Item::Quaternion => stream_quaternion(&mut next),
                    };
                    push_stream_floats(&mut out, vals, &mut next);
                }
            }
        }
        kokkaku_readkit::testing::damage_stream(&mut out, damage, 50, &mut next);
        out
    }

    /// Every fixture and scene of the dialect (options from the fixture's name), strict and
    /// lenient, reads as the reference reads it.
    #[test]
    fn every_fixture_and_scene_reads_as_before() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        kokkaku_readkit::testing::assert_every_file_reads_as_before(
            &root,
            ID,
            read,
            crate::reference::read,
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        /// The reader and the reader as it was before the fast path give the same recording
        /// or the same error, on streams damaged or not, under every option that changes the
        /// path taken.
        #[test]
        fn the_fast_path_reads_as_before(
            seed in any::<u64>(),
            list in 0usize..LISTS.len(),
            stations in 1u8..=16,
            frames in 0usize..60,
            damage in prop_oneof![Just(0usize), 0usize..6],
            strict in any::<bool>(),
            max_frames in prop_oneof![Just(10_000_000usize), 0usize..50],
            max_sensors in prop_oneof![Just(1024usize), 1usize..17],
            units in 0usize..4,
            give_list in any::<bool>(),
            irregular in any::<bool>(),
            whole in any::<bool>(),
            give_size in any::<bool>(),
        ) {
            let bytes = stream(seed, LISTS[list], stations, frames, damage, irregular, whole);
            let mut opts = ReadOptions { strict, max_frames, max_sensors, ..ReadOptions::default() };
            if let Some(u) = [None, Some("in"), Some("cm"), Some("m")][units] {
                opts.params.insert("units".into(), u.into());
            }
            if give_list {
                opts.params.insert("list".into(), LISTS[list].into());
            }
            if give_size {
                opts.params.insert("size".into(), if whole { "record" } else { "payload" }.into());
            }
            let fast = read(&bytes, "p", &opts);
            let reference = crate::reference::read(&bytes, "p", &opts);
            prop_assert_eq!(outcome(&fast), outcome(&reference));
        }
    }

    #[test]
    fn clean_streams_take_the_fast_path_and_read_the_same() {
        for (seed, list, stations, frames, whole) in [
            (7, "2,7,8,0", 15, 300, false),
            (8, "2,4", 2, 200, true),
            (9, "2", 1, 50, false),
            (10, "2,4,8,10,1", 4, 61, false),
        ] {
            let mut bytes = stream(seed, list, stations, frames, 0, false, whole);
            // A last frame cut after its first station, as a capture stopped mid-frame.
            if stations > 1 {
                let period = bytes.len() / (usize::from(stations) * frames);
                bytes.truncate(bytes.len() - period * (usize::from(stations) - 1));
            }
            // The list given: the random numbers may defeat the detection, and one station
            // may have another list; neither is tested here.
            let mut opts = ReadOptions::default();
            opts.params.insert("list".into(), list.into());
            let size = detect_size(&bytes);
            let items = parse_list(list).unwrap();
            assert!(
                crate::fast::clean(&bytes, size, Some(&items), None, &opts).is_some(),
                "{list}"
            );
            let fast = read(&bytes, "p", &opts);
            assert!(fast.is_ok(), "{list}");
            assert_eq!(
                outcome(&fast),
                outcome(&crate::reference::read(&bytes, "p", &opts))
            );
        }
    }

    #[test]
    fn rates_come_from_timestamps() {
        let stamps: Vec<u32> = (0..241)
            .map(|i| (f64::from(i) * 1000.0 / 240.0).round() as u32)
            .collect();
        assert_eq!(rate_from_stamps(&stamps), Some(240.0));
        assert_eq!(rate_from_stamps(&[5]), None);
        assert_eq!(rate_from_stamps(&[5, 3]), None);
    }
}
