//! The reader as it was before the lean two-pass read (commit df9c704): every record parsed
//! into a vector first, then placed, then written. The reference the reader must equal, byte
//! for byte, on any input (`reader::tests`). Test-only, kept verbatim.

#![allow(clippy::pedantic, dead_code)]

use kokkaku_model::{
    AxisConvention, LengthUnit, ReadError, ReadErrorKind, ReadOptions, Recording, Sensor,
    SourceFrame,
};
use kokkaku_readkit::rotation::quat_from_euler_zyx_deg;
use kokkaku_readkit::stations::rotate_quat;

use crate::error::{at, file};
use crate::parse::{self, PACKED, PADDED, Record};

struct Params {
    unit: Option<LengthUnit>,
    sensors: Option<usize>,
    stride: Option<usize>,
    rate: Option<f64>,
}

fn params(opts: &ReadOptions, origin: &str) -> Result<Params, ReadError> {
    let bad = |key: &str, v: &str, expected: &str| {
        file(
            ReadErrorKind::Unsupported,
            origin,
            format!("reader option {key}={v}: expected {expected}"),
        )
    };
    let get = |k: &str| opts.params.get(k).map(|v| v.trim());
    let unit = match get("units") {
        None => None,
        Some("in" | "inches") => Some(LengthUnit::Inches),
        Some("mm" | "metric") => Some(LengthUnit::Millimetres),
        Some(v) => return Err(bad("units", v, "in or mm")),
    };
    let sensors = match get("sensors") {
        None => None,
        Some(v) => match v.parse::<usize>() {
            Ok(n) if n >= 1 && n <= opts.max_sensors => Some(n),
            _ => return Err(bad("sensors", v, "the number of sensors interleaved")),
        },
    };
    let stride = match get("record") {
        None => None,
        Some("58") => Some(PACKED),
        Some("64") => Some(PADDED),
        Some(v) => return Err(bad("record", v, "58 (packed) or 64 (padded)")),
    };
    let rate = match get("rate") {
        None => None,
        Some(v) => match v.parse::<f64>() {
            Ok(r) if r.is_finite() && r > 0.0 => Some(r),
            _ => return Err(bad("rate", v, "a frame rate in hertz")),
        },
    };
    Ok(Params {
        unit,
        sensors,
        stride,
        rate,
    })
}

/// The records read, each with a flag for "first after a resynchronisation".
struct Scan {
    records: Vec<(Record, bool)>,
    skipped: usize,
    resyncs: usize,
    tail: usize,
    /// Where the cut last record starts.
    tail_at: usize,
    /// Where the first skipped stretch starts, for the note.
    first_skip: Option<usize>,
}

fn scan(input: &[u8], stride: usize, origin: &str, strict: bool) -> Result<Scan, ReadError> {
    let parse = parse::record(stride);
    let ok_at = |j: usize| parse(&input[j..]).ok().is_some_and(|(_, r)| r.plausible());
    let mut s = Scan {
        records: Vec::with_capacity(input.len() / stride),
        skipped: 0,
        resyncs: 0,
        tail: 0,
        tail_at: 0,
        first_skip: None,
    };
    let mut pos = 0;
    let mut after_resync = false;
    while pos + stride <= input.len() {
        // Fast path: a whole plausible record.
        if let Some(r) = parse::quick(&input[pos..pos + stride]).filter(Record::plausible) {
            s.records.push((r, after_resync));
            after_resync = false;
            pos += stride;
            continue;
        }
        let Ok((_, r)) = parse(&input[pos..]) else {
            break;
        };
        if r.plausible() {
            s.records.push((r, after_resync));
            after_resync = false;
            pos += stride;
            continue;
        }
        if strict {
            return Err(at(
                ReadErrorKind::Syntax,
                origin,
                pos,
                format!(
                    "expected a plausible {stride}-byte record (finite numbers, positions within \
                     5000, angles within ±180°, a time from 0 s): record {} is not",
                    s.records.len()
                ),
            )
            .with_help("without --strict the reader skips to the next plausible record"));
        }
        // The next offset where this record and the following one are plausible.
        let next = (pos + 1..=input.len() - stride)
            .find(|&j| ok_at(j) && (j + 2 * stride > input.len() || ok_at(j + stride)))
            .unwrap_or(input.len());
        s.skipped += next - pos;
        s.resyncs += 1;
        s.first_skip.get_or_insert(pos);
        after_resync = true;
        pos = next;
    }
    if pos < input.len() {
        if strict {
            return Err(at(
                ReadErrorKind::Truncated,
                origin,
                pos,
                format!(
                    "the file ends inside a record: expected {stride} bytes, found {}",
                    input.len() - pos
                ),
            ));
        }
        s.tail = input.len() - pos;
        s.tail_at = pos;
    }
    Ok(s)
}

/// The record stride: given, or the one whose records are plausible.
fn stride(input: &[u8], origin: &str, given: Option<usize>) -> Result<usize, ReadError> {
    if input.len() < PACKED {
        return Err(at(
            ReadErrorKind::Truncated,
            origin,
            0,
            format!(
                "the file ends inside the first record: expected {PACKED} or {PADDED} bytes, \
                 found {}",
                input.len()
            ),
        ));
    }
    let stride = match given {
        Some(s) => s,
        None => {
            parse::detect(&input[..input.len().min(64 * PADDED)], input.len()).ok_or_else(|| {
                at(
                    ReadErrorKind::Syntax,
                    origin,
                    0,
                    "expected DOUBLE_POSITION_ANGLES_TIME_Q records: neither 58- nor 64-byte \
                     records are plausible (finite, positions within 5000, angles within ±180°)",
                )
            })?
        }
    };
    Ok(stride)
}

pub(crate) fn read(input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
    if input.is_empty() {
        return Err(file(
            ReadErrorKind::Empty,
            origin,
            "empty file: expected ATC3DG records",
        ));
    }
    let p = params(opts, origin)?;
    let stride = stride(input, origin, p.stride)?;
    let s = scan(input, stride, origin, opts.strict)?;
    if s.records.is_empty() {
        return Err(at(
            ReadErrorKind::Syntax,
            origin,
            0,
            "expected a plausible record, found none",
        ));
    }
    if s.skipped * 2 > input.len() {
        return Err(at(
            ReadErrorKind::Syntax,
            origin,
            0,
            format!(
                "{} of {} bytes are not plausible records: expected an ATC3DG record dump",
                s.skipped,
                input.len()
            ),
        ));
    }
    let (n, shared) = sensor_count(&s.records, p.sensors, opts.max_sensors);
    if n > s.records.len() {
        return Err(file(
            ReadErrorKind::Inconsistent,
            origin,
            format!("{n} sensors but only {} records", s.records.len()),
        ));
    }
    let placed = place(&s.records, n, shared);
    let frames = placed.last().map_or(0, |(f, _)| f + 1);
    if frames > opts.max_frames {
        return Err(file(
            ReadErrorKind::Limit,
            origin,
            format!("{frames} frames exceed the reader limit"),
        ));
    }
    let (unit, unit_note) = choose_unit(&s, p.unit);
    let axes = AxisConvention::TRACKER_Z_DOWN;
    let mut recording = Recording::new(SourceFrame {
        unit,
        axes,
        declared: p.unit.is_some(),
        description: format!(
            "x forward, y right, z down, {} (Ascension transmitter frame)",
            unit.short_name()
        ),
    });
    for i in 0..n {
        let mut sensor = Sensor::new(i.to_string(), frames, true);
        sensor.valid.fill(false);
        sensor.status = Some(vec![0; frames]);
        recording.sensors.push(sensor);
    }
    let m = TRACKER_MATRIX;
    let scale = unit.metres();
    let mut times = Vec::with_capacity(frames);
    for ((r, _), (f, i)) in s.records.iter().zip(&placed) {
        let sensor = &mut recording.sensors[*i];
        let [x, y, z, a, e, roll] = r.values;
        sensor.positions[*f] = m * glam::DVec3::new(x, y, z) * scale;
        if let Some(o) = sensor.orientations.as_mut() {
            o[*f] = rotate_quat(m, quat_from_euler_zyx_deg(a, e, roll));
        }
        sensor.valid[*f] = !r.is_zero();
        if let Some(st) = sensor.status.as_mut() {
            st[*f] = r.quality.min(255) as u8;
        }
        if times.len() == *f {
            times.push(r.time);
        }
    }
    recording.frame_rate = p.rate.or_else(|| rate(&times));
    recording
        .metadata
        .insert("record_bytes".into(), stride.to_string());
    recording
        .metadata
        .insert("start_time_s".into(), format!("{:.3}", times[0]));
    notes(
        &mut recording.reader_notes,
        &s,
        n,
        shared,
        p.sensors.is_some(),
        unit_note,
    );
    Ok(recording)
}

/// `AxisConvention::TRACKER_Z_DOWN.matrix()` as a constant (a test holds them equal), so that
/// the compiler folds its ones and keeps the products by zero (and the signs of zero they
/// give).
const TRACKER_MATRIX: glam::DMat3 = glam::DMat3::from_cols(
    glam::DVec3::new(0.0, 0.0, 1.0),
    glam::DVec3::new(-1.0, 0.0, 0.0),
    glam::DVec3::new(0.0, -1.0, 0.0),
);

/// Records of one frame carry the very same time stamp (the driver copies it), so the
/// comparison is exact.
fn same_time(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

/// The length unit: the option, else millimetres when positions exceed 200 (5 m in inches),
/// else the ATC3DG default, inches; with the note saying which.
fn choose_unit(s: &Scan, given: Option<LengthUnit>) -> (LengthUnit, Option<String>) {
    if let Some(u) = given {
        return (u, None);
    }
    let max = s
        .records
        .iter()
        .flat_map(|(r, _)| r.values[..3].iter().map(|v| v.abs()))
        .fold(0.0f64, f64::max);
    if max > 200.0 {
        (
            LengthUnit::Millimetres,
            Some(format!(
                "millimetres chosen from plausibility (positions reach {max:.0}, over 5 m in \
                 inches); --reader-opt units=in|mm overrides"
            )),
        )
    } else {
        (
            LengthUnit::Inches,
            Some(
                "inches assumed (the ATC3DG default, METRIC off); --reader-opt units=in|mm \
                 overrides"
                    .to_owned(),
            ),
        )
    }
}

fn notes(
    notes: &mut Vec<String>,
    s: &Scan,
    n: usize,
    shared: bool,
    sensors_given: bool,
    unit_note: Option<String>,
) {
    if let Some(u) = unit_note {
        notes.push(u);
    }
    if !sensors_given {
        notes.push(if shared {
            format!("{n} sensors interleaved (records sharing a time stamp); --reader-opt sensors=N overrides")
        } else {
            "one sensor (no two records share a time stamp); --reader-opt sensors=N overrides"
                .to_owned()
        });
    }
    if s.resyncs > 0 {
        notes.push(format!(
            "resynchronised {} on a plausible record, skipping {} bytes, the first at byte {}",
            if s.resyncs == 1 {
                "once".to_owned()
            } else {
                format!("{} times", s.resyncs)
            },
            s.skipped,
            s.first_skip.unwrap_or(0)
        ));
    }
    if s.tail > 0 {
        notes.push(format!(
            "the last record is cut short at byte {}: {} bytes dropped",
            s.tail_at, s.tail
        ));
    }
}

/// The number of sensors (given, or the run of records sharing the first time stamp) and
/// whether the records of a frame share their time stamp.
fn sensor_count(records: &[(Record, bool)], given: Option<usize>, max: usize) -> (usize, bool) {
    if let Some(n) = given {
        return (n, shares_times(records, n));
    }
    let first = records[0].0.time;
    let run = records
        .iter()
        .take_while(|(r, _)| same_time(r.time, first))
        .count();
    (run.min(max), run > 1)
}

/// `true` when the first `n` records share their time stamp (sensors read together).
fn shares_times(records: &[(Record, bool)], n: usize) -> bool {
    n > 1
        && records.len() >= n
        && records[..n]
            .iter()
            .all(|(r, _)| same_time(r.time, records[0].0.time))
}

/// Frame and sensor of every record. With shared time stamps a frame is a run of one time
/// stamp (at most `n` records); in a short run the records lost to a resynchronisation were
/// where it happened, so the records after it fill the last sensors. Without shared times,
/// every `n` records are a frame.
fn place(records: &[(Record, bool)], n: usize, shared: bool) -> Vec<(usize, usize)> {
    let mut out = Vec::with_capacity(records.len());
    if !shared {
        for i in 0..records.len() {
            out.push((i / n, i % n));
        }
        return out;
    }
    let mut frame = 0usize;
    let mut i = 0;
    while i < records.len() {
        let t = records[i].0.time;
        let mut k = 1;
        while i + k < records.len() && k < n && same_time(records[i + k].0.time, t) {
            k += 1;
        }
        // Records lost to a resynchronisation sat where the marker is: those before it are
        // the first sensors, those from it on the last.
        let split = records[i..i + k].iter().position(|(_, resync)| *resync);
        for j in 0..k {
            let sensor = match split {
                Some(p) if j >= p => n - (k - j),
                _ => j,
            };
            out.push((frame, sensor));
        }
        frame += 1;
        i += k;
    }
    out
}

/// Frames per second from the frame times: the median interval, snapped to whole hertz
/// within 1 %.
fn rate(times: &[f64]) -> Option<f64> {
    let mut dts: Vec<f64> = times
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .collect();
    if dts.is_empty() {
        return None;
    }
    dts.sort_by(f64::total_cmp);
    let r = 1.0 / dts[dts.len() / 2];
    let whole = r.round();
    Some(if whole >= 1.0 && (r - whole).abs() <= 0.01 * whole {
        whole
    } else {
        r
    })
}
