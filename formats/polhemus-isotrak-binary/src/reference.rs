//! The reader as it was before the block fast path (commit df9c704), every record through
//! the grammar rules: the reference the fast reader must equal, byte for byte, on any input
//! (`reader::tests`). Test-only; kept verbatim apart from taking the rules instead of the
//! fast decoder that unit tests hold equal to them.

use glam::{DQuat, DVec3};
use kokkaku_model::{
    AxisConvention, LengthUnit, ReadError, ReadErrorKind, ReadOptions, Recording, SourceFrame,
};
use kokkaku_readkit::stations::{Sample, Tracks, orientation_to_canonical};
use nom::Finish;

use crate::error::ID;
use crate::parse::{WIRE, logical_record, unpack, wire_record};
use crate::reader::Device;

fn bad_option(origin: &str, message: String) -> ReadError {
    ReadError::file(ReadErrorKind::Unsupported, ID, origin, message)
        .with_help("see the reader options in formats/polhemus-isotrak-binary/README.md")
}

fn next_sync(input: &[u8], from: usize) -> Option<usize> {
    input
        .get(from..)?
        .iter()
        .position(|b| b & 0x80 != 0)
        .map(|i| from + i)
}

fn fault(status: u8) -> bool {
    status.is_ascii_alphabetic()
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
            "expected 20-byte records starting with a sync byte, found an empty file",
        ));
    }
    let device = match opts
        .params
        .get("device")
        .map(|d| d.trim().to_ascii_lowercase())
    {
        None => Device::Isotrak2,
        Some(d) if d == "isotrak2" || d == "isotrak" => Device::Isotrak2,
        Some(d) if d == "3space" => Device::Space3,
        Some(d) => {
            return Err(bad_option(
                origin,
                format!("reader option device={d}: expected `isotrak2` or `3space`"),
            ));
        }
    };
    let (unit, per_count) = device.scale();
    let per_metre = per_count * unit.metres();
    let mut tracks = Tracks::new(opts.max_sensors, opts.max_frames).with_hint(input.len() / WIRE);
    let mut notes = Vec::new();
    let mut first_damage: Option<ReadError> = None;
    let mut resyncs = 0usize;
    let mut skipped = 0usize;
    let mut flagged = 0usize;
    let mut records = 0usize;
    let mut at = 0;
    if !opts.strict && input[0] & 0x80 == 0 {
        // A serial capture may start in the middle of a record.
        if let Some(first) = next_sync(input, 0) {
            notes.push(format!(
                "skipped {first} bytes before the first sync byte (the capture starts mid-record)"
            ));
            at = first;
        }
    }
    while at < input.len() {
        let parsed = (|| {
            let (_, wire) = wire_record(&input[at..]).finish()?;
            let logical = unpack(wire);
            logical_record(&logical)
                .finish()
                .map(|(_, r)| r)
                .map_err(|e| crate::error::RecordError {
                    // Point at the wire record's start: the logical bytes have no offset.
                    rest: &input[at..],
                    expected: e.expected,
                })
        })();
        let record = match parsed {
            Ok(r) => r,
            Err(e) => {
                let err_at = input.len() - e.rest.len();
                let remaining = input.len() - at;
                let truncated = remaining < WIRE
                    && input[at] & 0x80 != 0
                    && input[at + 1..].iter().all(|b| b & 0x80 == 0);
                let err = if truncated {
                    ReadError::binary(
                        ReadErrorKind::Truncated,
                        ID,
                        origin,
                        at,
                        format!("record needs {WIRE} bytes, the file ends after {remaining}"),
                    )
                } else {
                    let found = input
                        .get(err_at)
                        .map_or("the end of the file".to_owned(), |b| format!("0x{b:02x}"));
                    let expected = if e.expected.is_empty() {
                        "a record"
                    } else {
                        e.expected
                    };
                    ReadError::binary(
                        ReadErrorKind::Syntax,
                        ID,
                        origin,
                        err_at,
                        format!("expected {expected}, found {found}"),
                    )
                };
                if opts.strict {
                    return Err(err);
                }
                if records == 0 && next_sync(input, at + 1).is_none() {
                    return Err(first_damage.unwrap_or(err));
                }
                if truncated {
                    notes.push(format!(
                        "last record truncated at byte {at}: {remaining} bytes dropped"
                    ));
                    break;
                }
                first_damage.get_or_insert(err);
                resyncs += 1;
                if let Some(next) = next_sync(input, at + 1) {
                    skipped += next - at;
                    at = next;
                    continue;
                }
                skipped += remaining;
                break;
            }
        };
        records += 1;
        let bad = fault(record.status);
        flagged += usize::from(bad);
        // Straight to metres: the unit is fixed by the device, so no pass over the positions
        // is left for `finish`.
        let p = record.position.map(|c| f64::from(c) * per_metre);
        // Components are counts / 32767; normalising makes the scale moot, so the counts are
        // normalised directly (the tracker does not normalise, vrpn's 3SPACE driver says). A
        // quaternion shorter than half a unit (a zero one) is no orientation at all.
        let [w, x, y, z] = record.quaternion.map(f64::from);
        let q = DQuat::from_xyzw(x, y, z, w);
        let len = q.length();
        let (q, sane) = if len > 0.5 * 32767.0 {
            (q * len.recip(), true)
        } else {
            (DQuat::IDENTITY, false)
        };
        let sample = Sample {
            station: record.station,
            position: DVec3::from_array(p),
            orientation: Some(orientation_to_canonical(q)),
            status: record.status,
            valid: !bad && sane,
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
        at += WIRE;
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
    let mut front = vec![match device {
        Device::Isotrak2 => "counts scaled as ISOTRAK II metric: 166.32 cm / 32767 (`--reader-opt device=3space` for 65.48 in / 32768)".to_owned(),
        Device::Space3 => "counts scaled as 3SPACE: 65.48 in / 32768".to_owned(),
    }];
    if resyncs > 0 {
        let first = first_damage
            .map(|e| e.location.to_string())
            .unwrap_or_default();
        front.push(format!(
            "resynchronised {resyncs} time(s) on the sync bit, skipping {skipped} bytes; the first fault at {first}"
        ));
    }
    if flagged > 0 {
        front.push(format!(
            "{flagged} record(s) carry a fault status: kept as invalid samples"
        ));
    }
    front.extend(notes);
    let mut recording = Recording::new(SourceFrame {
        unit,
        axes: AxisConvention::TRACKER_Z_DOWN,
        declared: false,
        description: "x forward, y right, z down (Polhemus source frame)".into(),
    });
    if let Some(r) = opts.params.get("rate") {
        recording.frame_rate = Some(
            r.trim()
                .parse::<f64>()
                .ok()
                .filter(|r| r.is_finite() && *r > 0.0)
                .ok_or_else(|| {
                    bad_option(origin, format!("reader option rate={r}: expected hertz"))
                })?,
        );
    }
    recording.sensors = tracks.finish(LengthUnit::Metres);
    recording.reader_notes = front;
    Ok(recording)
}
