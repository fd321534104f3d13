//! [`PolhemusFastrakBinaryReader`]: FASTRAK IEEE binary records to a [`Recording`] in the
//! canonical frame, resynchronising on the record header after damage.

use kokkaku_model::Sensor;
use kokkaku_model::{
    Confidence, FormatInfo, FormatReader, LengthUnit, ReadError, ReadErrorKind, ReadOptions,
    Recording, WriteError, WriteOptions,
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

pub(crate) fn bad_option(origin: &str, message: String) -> ReadError {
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
pub(crate) fn layout(
    input: &[u8],
    origin: &str,
    opts: &ReadOptions,
) -> Result<(Layout, bool), ReadError> {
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
    // Damage among the first records hides the layout from the scan above; the undamaged
    // rest of the stream still shows it.
    if let Some(l) = crate::parse::detect_past_damage(input) {
        return Ok((l, true));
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

/// Most skipped stretches a note names one by one; the rest are counted.
const NAMED_STRETCHES: usize = 8;

/// The resync note: how often and how much, every skipped stretch by its byte offsets (the
/// first [`NAMED_STRETCHES`], then how many more), and where the first fault was.
pub(crate) fn damage_note(
    resyncs: usize,
    skipped: usize,
    stretches: &[(usize, usize)],
    first: &str,
) -> String {
    let mut named: Vec<String> = stretches
        .iter()
        .take(NAMED_STRETCHES)
        .map(|(a, b)| format!("{a}..{b}"))
        .collect();
    if stretches.len() > NAMED_STRETCHES {
        named.push(format!("{} more", stretches.len() - NAMED_STRETCHES));
    }
    format!(
        "resynchronised {resyncs} time(s) on the record header, skipping {skipped} bytes (bytes {}); the first fault at {first}",
        named.join(", ")
    )
}

/// A few bytes in hex.
pub(crate) fn found(rest: &[u8]) -> String {
    if rest.is_empty() {
        return "the end of the file".into();
    }
    rest.iter()
        .take(4)
        .map(|b| format!("{b:02x}"))
        .collect::<Vec<_>>()
        .join(" ")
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
    skipped: usize,
    /// The skipped stretches, `(first byte, the byte reading went on at)`.
    stretches: Vec<(usize, usize)>,
    first_damage: Option<ReadError>,
    notes: Vec<String>,
}

/// The general path: record by record through readkit's `Tracks`, resynchronising on the
/// record header after damage; every fault named.
#[allow(
    clippy::too_many_lines,
    reason = "one pass over the records with the damage policy inline"
)]
fn general(
    input: &[u8],
    origin: &str,
    opts: &ReadOptions,
    plan: &Plan,
    period: usize,
) -> Result<Pass, ReadError> {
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
    Ok(Pass {
        reach: tracks.reach(),
        sensors: Sensors::Tracks(Box::new(tracks)),
        flagged,
        resyncs,
        skipped,
        stretches,
        first_damage,
        notes,
    })
}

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
    // The unit applied as the samples are stored when it is known, as `Tracks::finish` would.
    let scale = units
        .filter(|u| *u != LengthUnit::Metres)
        .map(LengthUnit::metres);
    let pass = match crate::fast::clean(input, &plan, period, scale, opts) {
        Some(c) => Pass {
            reach: c.reach,
            flagged: c.flagged,
            sensors: Sensors::Done(c.sensors, scale.is_some()),
            resyncs: 0,
            skipped: 0,
            stretches: Vec::new(),
            first_damage: None,
            notes: Vec::new(),
        },
        None => general(input, origin, opts, &plan, period)?,
    };
    let Pass {
        sensors,
        reach,
        flagged,
        resyncs,
        skipped,
        stretches,
        first_damage,
        notes,
    } = pass;
    let (unit, why) = match units {
        Some(u) => (
            u,
            format!("units {} from the reader option", u.short_name()),
        ),
        None => plausible_unit(reach, "the FASTRAK default"),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse::station_char;
    use kokkaku_readkit::polhemus::Item;
    use proptest::prelude::*;

    use kokkaku_readkit::testing::read_outcome as outcome;
    use kokkaku_readkit::testing::{
        push_stream_floats, stream_euler, stream_position, stream_quaternion, stream_unit,
    };

    /// The output lists the streams are written with.
    const LISTS: [&str; 7] = [
        "2,4,1",
        "2,11,1",
        "2,11",
        "2,0,4,1",
        "2,5,6,7,1",
        "2",
        "52,61,16",
    ];

    /// A stream of records from `seed` in output list `list`: `stations` stations, with
    /// `irregular` (or by chance) in an order that now and then changes and now and then
    /// missing one; error bytes,
    /// lowercase station letters, non-finite numbers, zero and long quaternions, angles
    /// beyond a turn; then damage: bits flipped, bytes inserted and deleted, the front or
    /// the end cut.
    fn stream(
        seed: u64,
        list: &str,
        stations: u8,
        frames: usize,
        damage: usize,
        irregular: bool,
    ) -> Vec<u8> {
        let mut x = seed | 1;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let items = parse_list(list).unwrap();
        let mut order: Vec<u8> = (1..=stations).collect();
        let (reorder, drop) = (next() % 3 == 0 && irregular, next() % 3 == 0 && irregular);
        let reach = [40.0, 200.0, 900.0][(next() % 3) as usize];
        let mut out = Vec::new();
        for _ in 0..frames {
            if reorder && next() % 16 == 0 {
                let (i, j) = (next() as usize % order.len(), next() as usize % order.len());
                order.swap(i, j);
            }
            for &station in &order {
                if drop && next() % 32 == 0 {
                    continue;
                }
                let mut s = station_char(station).unwrap_or(b'1');
                if next() % 8 == 0 {
                    s = s.to_ascii_lowercase();
                }
                let e = match next() % 24 {
                    0 => b'E',
                    1 => b'3',
                    _ => b' ',
                };
                out.extend_from_slice(&[b'0', s, e]);
                for li in &items {
                    let vals: Vec<f32> = match li.item {
                        Item::Space => {
                            out.push(b' ');
                            continue;
                        }
                        Item::Crlf => {
                            out.extend_from_slice(b"\r\n");
                            continue;
                        }
                        Item::Stylus => {
                            out.push(b'0' + (next() % 2) as u8);
                            continue;
                        }
                        Item::Position | Item::Relative => stream_position(&mut next, reach),
                        Item::Euler => stream_euler(&mut next),
                        Item::Cosines(_) => (0..3).map(|_| stream_unit(&mut next)).collect(),
                        Item::Quaternion => stream_quaternion(&mut next),
                    };
                    push_stream_floats(&mut out, vals, &mut next);
                }
            }
        }
        kokkaku_readkit::testing::damage_stream(&mut out, damage, 40, &mut next);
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
            stations in 1u8..=15,
            frames in 0usize..60,
            damage in prop_oneof![Just(0usize), 0usize..6],
            strict in any::<bool>(),
            max_frames in prop_oneof![Just(10_000_000usize), 0usize..50],
            max_sensors in prop_oneof![Just(1024usize), 1usize..16],
            units in 0usize..4,
            give_list in any::<bool>(),
            irregular in any::<bool>(),
        ) {
            let bytes = stream(seed, LISTS[list], stations, frames, damage, irregular);
            let mut opts = ReadOptions { strict, max_frames, max_sensors, ..ReadOptions::default() };
            if let Some(u) = [None, Some("in"), Some("cm"), Some("m")][units] {
                opts.params.insert("units".into(), u.into());
            }
            if give_list {
                opts.params.insert("list".into(), LISTS[list].into());
            }
            let fast = read(&bytes, "p", &opts);
            let reference = crate::reference::read(&bytes, "p", &opts);
            prop_assert_eq!(outcome(&fast), outcome(&reference));
        }
    }

    #[test]
    fn clean_streams_take_the_fast_path_and_read_the_same() {
        for (seed, list, stations, frames) in [
            (7, "2,11,1", 15, 300),
            (8, "2,4,1", 2, 200),
            (9, "2", 1, 50),
            (10, "2,0,4,1", 4, 61),
        ] {
            let mut bytes = stream(seed, list, stations, frames, 0, false);
            // A last frame cut after its first station, as a capture stopped mid-frame.
            if stations > 1 {
                let period = bytes.len() / (usize::from(stations) * frames);
                bytes.truncate(bytes.len() - period * (usize::from(stations) - 1));
            }
            // The list given: the random numbers may defeat the detection, which is not tested here.
            let mut opts = ReadOptions::default();
            opts.params.insert("list".into(), list.into());
            let (layout, _) = layout(&bytes, "p", &opts).unwrap();
            let plan = Plan::new(&layout);
            assert!(
                crate::fast::clean(&bytes, &plan, 3 + layout.width(), None, &opts).is_some(),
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
}
