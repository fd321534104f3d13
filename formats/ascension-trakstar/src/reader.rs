//! [`AscensionTrakstarReader`]: ATC3DG binary records to a [`Recording`] in the canonical
//! frame, sensors interleaved frame by frame.

use glam::{DQuat, DVec3};
use kokkaku_model::{
    AxisConvention, Confidence, FormatInfo, FormatReader, LengthUnit, ReadError, ReadErrorKind,
    ReadOptions, Recording, Sensor, SourceFrame, WriteError, WriteOptions,
};
use kokkaku_readkit::rotation::euler_zyx_deg_to_quats;
use kokkaku_readkit::stations::rotate_quat;

use crate::error::{ID, at, file};
use crate::parse::{self, PACKED, PADDED, Record};

/// The trakSTAR / driveBAY binary record reader and writer.
pub struct AscensionTrakstarReader;

static INFO: FormatInfo = FormatInfo {
    id: ID,
    name: "Ascension trakSTAR / driveBAY (ATC3DG binary records)",
    description: "Ascension 3D Guidance trakSTAR / driveBAY: binary dumps of ATC3DG \
                  DOUBLE_POSITION_ANGLES_TIME_Q records, sensors interleaved",
    extensions: &["atc", "bin", "dat"],
    orientations: true,
};

impl FormatReader for AscensionTrakstarReader {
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

/// The records found: each one's offset in the input, with a flag for "first after a
/// resynchronisation". Only offsets are kept: the records are read again from the input
/// when they are written out, which costs less than writing and reading back a copy of the
/// whole take (its 72 bytes a record were a sixth of the read).
struct Scan {
    records: Vec<(usize, bool)>,
    /// Each record's time stamp, for the placement.
    times: Vec<f64>,
    skipped: usize,
    resyncs: usize,
    tail: usize,
    /// Where the cut last record starts.
    tail_at: usize,
    /// Where the first skipped stretch starts, for the note.
    first_skip: Option<usize>,
    /// The largest coordinate magnitude of any record, for the unit.
    reach: f64,
}

/// The record at `offset`, one the scan found (so at least [`PACKED`] bytes are there).
#[inline]
fn record_at(input: &[u8], offset: usize) -> Record {
    input
        .get(offset..)
        .and_then(parse::quick)
        .unwrap_or(Record {
            values: [0.0; 6],
            time: 0.0,
            quality: 0,
        })
}

fn scan(input: &[u8], stride: usize, origin: &str, strict: bool) -> Result<Scan, ReadError> {
    let parse = parse::record(stride);
    let ok_at = |j: usize| parse(&input[j..]).ok().is_some_and(|(_, r)| r.plausible());
    let mut s = Scan {
        records: Vec::with_capacity(input.len() / stride),
        times: Vec::with_capacity(input.len() / stride),
        skipped: 0,
        resyncs: 0,
        tail: 0,
        tail_at: 0,
        first_skip: None,
        reach: 0.0,
    };
    let mut reach = 0.0f64;
    let mut pos = 0;
    let mut after_resync = false;
    while pos + stride <= input.len() {
        // Fast path: a whole plausible record.
        let r = match parse::quick(&input[pos..pos + stride]).filter(Record::plausible) {
            Some(r) => r,
            None => match parse(&input[pos..]) {
                Ok((_, r)) if r.plausible() => r,
                Ok(_) => {
                    if strict {
                        return Err(at(
                            ReadErrorKind::Syntax,
                            origin,
                            pos,
                            format!(
                                "expected a plausible {stride}-byte record (finite numbers, \
                                 positions within 5000, angles within ±180°, a time from 0 s): \
                                 record {} is not",
                                s.records.len()
                            ),
                        )
                        .with_help(
                            "without --strict the reader skips to the next plausible record",
                        ));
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
                    continue;
                }
                Err(_) => break,
            },
        };
        // The unit's plausibility: max is exact, so the order of the records is moot, and
        // plausible coordinates are finite, so a plain comparison does (no NaN handling).
        for v in &r.values[..3] {
            let v = v.abs();
            reach = if v > reach { v } else { reach };
        }
        s.records.push((pos, after_resync));
        s.times.push(r.time);
        after_resync = false;
        pos += stride;
    }
    s.reach = reach;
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

fn read(input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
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
    let (n, shared) = sensor_count(&s.times, p.sensors, opts.max_sensors);
    if n == 0 {
        // Only `ReadOptions::max_sensors = 0` gives none; placing records would divide by it.
        return Err(file(
            ReadErrorKind::Limit,
            origin,
            "more than 0 sensors: the reader limit allows none",
        ));
    }
    if n > s.records.len() {
        return Err(file(
            ReadErrorKind::Inconsistent,
            origin,
            format!("{n} sensors but only {} records", s.records.len()),
        ));
    }
    // The frames and each one's time (its first record's) from the placement alone, so that
    // the arrays are sized before any record is written; and whether every sensor gets every
    // frame in order (the usual case): then the arrays are filled by pushing, not written
    // over defaults.
    let mut times = Vec::new();
    let mut next = vec![0usize; n];
    let mut in_order = true;
    place(&s.records, &s.times, n, shared, |k, f, i| {
        if times.len() == f {
            times.push(s.times[k]);
        }
        in_order &= next[i] == f;
        next[i] = f + 1;
    });
    let frames = times.len();
    let dense = in_order && next.iter().all(|c| *c == frames);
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
    recording.sensors = sensors(input, &s, n, shared, frames, dense, unit.metres());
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

/// The `n` sensors of `frames` frames with every record of the scan in its place (`dense`:
/// each sensor gets every frame in order), positions scaled by `scale`.
fn sensors(
    input: &[u8],
    s: &Scan,
    n: usize,
    shared: bool,
    frames: usize,
    dense: bool,
    scale: f64,
) -> Vec<Sensor> {
    let mut sensors = Vec::new();
    for i in 0..n {
        sensors.push(if dense {
            // The same capacity as the defaults below: exactly `frames`.
            Sensor {
                name: i.to_string(),
                positions: Vec::with_capacity(frames),
                orientations: Some(Vec::with_capacity(frames)),
                valid: Vec::with_capacity(frames),
                status: Some(Vec::with_capacity(frames)),
            }
        } else {
            Sensor {
                name: i.to_string(),
                positions: vec![DVec3::ZERO; frames],
                orientations: Some(vec![DQuat::IDENTITY; frames]),
                valid: vec![false; frames],
                status: Some(vec![0; frames]),
            }
        });
    }
    let mut batch = Batch::new(scale, dense);
    place(&s.records, &s.times, n, shared, |k, f, i| {
        batch.add(s.records[k].0, f, i);
        if batch.records.len() == BATCH {
            batch.write(input, &mut sensors);
        }
    });
    batch.write(input, &mut sensors);
    sensors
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
    let max = s.reach;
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
fn sensor_count(times: &[f64], given: Option<usize>, max: usize) -> (usize, bool) {
    if let Some(n) = given {
        return (n, shares_times(times, n));
    }
    let first = times[0];
    let run = times.iter().take_while(|t| same_time(**t, first)).count();
    (run.min(max), run > 1)
}

/// `true` when the first `n` records share their time stamp (sensors read together).
fn shares_times(times: &[f64], n: usize) -> bool {
    n > 1 && times.len() >= n && times[..n].iter().all(|t| same_time(*t, times[0]))
}

/// Calls `visit(record, frame, sensor)` for every record, in order. With shared time stamps
/// a frame is a run of one time stamp (at most `n` records); in a short run the records lost
/// to a resynchronisation were where it happened, so the records after it fill the last
/// sensors. Without shared times, every `n` records are a frame. `n` is at least 1.
#[inline]
fn place(
    records: &[(usize, bool)],
    times: &[f64],
    n: usize,
    shared: bool,
    mut visit: impl FnMut(usize, usize, usize),
) {
    if !shared {
        for k in 0..records.len() {
            visit(k, k / n, k % n);
        }
        return;
    }
    let mut frame = 0usize;
    let mut i = 0;
    while i < records.len() {
        let t = times[i];
        let mut k = 1;
        while i + k < times.len() && k < n && same_time(times[i + k], t) {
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
            visit(i + j, frame, sensor);
        }
        frame += 1;
        i += k;
    }
}

/// Records converted a batch at a time: readkit's batch Euler conversion takes the sines and
/// cosines of a whole batch in one loop the compiler vectorises (the same bits as one record
/// at a time).
const BATCH: usize = 64;

/// The records of one batch, where each goes, and the buffers of the conversion.
struct Batch {
    /// Offset, frame, sensor.
    records: Vec<(usize, usize, usize)>,
    angles: Vec<[f64; 3]>,
    quats: Vec<DQuat>,
    /// Metres per file unit.
    scale: f64,
    /// Every sensor's samples come in frame order with none missing: pushed, not placed.
    dense: bool,
}

impl Batch {
    fn new(scale: f64, dense: bool) -> Self {
        Batch {
            records: Vec::with_capacity(BATCH),
            angles: Vec::with_capacity(BATCH),
            quats: Vec::with_capacity(BATCH),
            scale,
            dense,
        }
    }

    /// One more record (its offset), for frame `f` of sensor `i`.
    #[inline]
    fn add(&mut self, offset: usize, f: usize, i: usize) {
        self.records.push((offset, f, i));
    }

    /// Converts the batch into the sensors' arrays and empties it: positions, validity and
    /// status as each record is read, orientations after the batch conversion.
    fn write(&mut self, input: &[u8], sensors: &mut [Sensor]) {
        let m = TRACKER_MATRIX;
        self.angles.clear();
        for (offset, f, i) in &self.records {
            let r = record_at(input, *offset);
            let [x, y, z, a, e, roll] = r.values;
            self.angles.push([a, e, roll]);
            let sensor = &mut sensors[*i];
            let position = m * DVec3::new(x, y, z) * self.scale;
            let valid = !r.is_zero();
            let status = r.quality.min(255) as u8;
            if self.dense {
                sensor.positions.push(position);
                sensor.valid.push(valid);
                if let Some(st) = sensor.status.as_mut() {
                    st.push(status);
                }
            } else {
                sensor.positions[*f] = position;
                sensor.valid[*f] = valid;
                if let Some(st) = sensor.status.as_mut() {
                    st[*f] = status;
                }
            }
        }
        self.quats.clear();
        euler_zyx_deg_to_quats(&self.angles, &mut self.quats);
        for ((_, f, i), q) in self.records.iter().zip(&self.quats) {
            if let Some(o) = sensors[*i].orientations.as_mut() {
                let orientation = rotate_quat(m, *q);
                if self.dense {
                    o.push(orientation);
                } else {
                    o[*f] = orientation;
                }
            }
        }
        self.records.clear();
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use kokkaku_model::{EulerOrder, quat_from_euler_deg};
    use proptest::prelude::*;

    use kokkaku_readkit::testing::read_outcome as outcome;

    /// A dump from `seed`: `sensors` sensors × `frames` frames of `stride`-byte records,
    /// shared or own time stamps, dropouts (all zero), positions in inches or millimetres,
    /// angles anywhere in range (a few just outside); then damage: bytes flipped, inserted,
    /// deleted, the end cut.
    fn dump(seed: u64, sensors: usize, frames: usize, stride: usize, damage: usize) -> Vec<u8> {
        let mut x = seed | 1;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let mut unit = move || (next() >> 11) as f64 / (1u64 << 53) as f64;
        let scale = if unit() < 0.3 { 800.0 } else { 30.0 };
        let shared = unit() < 0.8;
        let mut out = Vec::new();
        let mut t = 1.0e9 * unit();
        for _ in 0..frames {
            for _ in 0..sensors {
                let mut v = [
                    scale * (unit() - 0.5),
                    scale * (unit() - 0.5),
                    scale * (unit() - 0.5),
                    360.0 * (unit() - 0.5),
                    180.0 * (unit() - 0.5),
                    360.0 * (unit() - 0.5),
                ];
                if unit() < 0.05 {
                    v = [0.0; 6];
                }
                if unit() < 0.02 {
                    v[3] = 180.0005;
                }
                if unit() < 0.1 {
                    v[4] = [-0.0, 90.0, -90.0][(unit() * 3.0) as usize % 3];
                }
                if !shared {
                    t += 0.001;
                }
                for f in v.into_iter().chain([t]) {
                    out.extend_from_slice(&f.to_le_bytes());
                }
                out.extend_from_slice(&((unit() * 300.0) as u16).to_le_bytes());
                out.extend(std::iter::repeat_n(0u8, stride - PACKED));
            }
            t += 0.01;
        }
        for _ in 0..damage {
            if out.is_empty() {
                break;
            }
            let at = (unit() * out.len() as f64) as usize % out.len();
            match (unit() * 4.0) as u32 {
                0 => out[at] ^= 0xff,
                1 => out.insert(at, (unit() * 256.0) as u8),
                2 => {
                    out.remove(at);
                }
                _ => out.truncate(out.len() - ((unit() * 70.0) as usize).min(out.len())),
            }
        }
        out
    }

    /// Every fixture and scene of the dialect (options from the fixture's name), strict and
    /// lenient, reads as the reference reads it.
    #[test]
    fn every_fixture_and_scene_reads_as_before() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let files = kokkaku_readkit::testing::dialect_files(&root, "ascension-trakstar");
        for (path, bytes, opts) in &files {
            for strict in [false, true] {
                let opts = ReadOptions {
                    strict,
                    ..opts.clone()
                };
                let now = read(bytes, "f", &opts);
                let before = crate::reference::read(bytes, "f", &opts);
                assert_eq!(outcome(&now), outcome(&before), "{}", path.display());
            }
        }
        assert!(files.len() >= 10, "{} files", files.len());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        /// The reader and the one that parsed every record into a vector first (as it was)
        /// give the same recording or the same error, on dumps damaged or not, under the
        /// options that change the path taken.
        #[test]
        fn the_lean_read_is_the_old_read(
            seed in any::<u64>(),
            sensors in 1usize..17,
            frames in 0usize..90,
            stride in prop_oneof![Just(PACKED), Just(PADDED)],
            damage in prop_oneof![Just(0usize), 0usize..5],
            strict in any::<bool>(),
            given in prop_oneof![Just(None), Just(Some("58")), Just(Some("64"))],
            sensors_opt in prop_oneof![Just(None), (1usize..17).prop_map(Some)],
            max_frames in prop_oneof![Just(10_000_000usize), 0usize..60],
            max_sensors in prop_oneof![Just(1024usize), 1usize..16],
        ) {
            let bytes = dump(seed, sensors, frames, stride, damage);
            let mut opts = ReadOptions { strict, max_frames, max_sensors, ..ReadOptions::default() };
            if let Some(r) = given {
                opts.params.insert("record".into(), r.into());
            }
            if let Some(n) = sensors_opt.filter(|n| *n <= max_sensors) {
                opts.params.insert("sensors".into(), n.to_string());
            }
            let lean = read(&bytes, "p", &opts);
            let old = crate::reference::read(&bytes, "p", &opts);
            prop_assert_eq!(outcome(&lean), outcome(&old));
        }
    }

    #[test]
    fn long_dumps_read_as_before() {
        // More than a batch, both strides, shared stamps or not.
        for seed in 1..9 {
            for stride in [PACKED, PADDED] {
                let bytes = dump(seed, 15, 40, stride, 0);
                let opts = ReadOptions::default();
                let lean = read(&bytes, "p", &opts);
                assert!(lean.is_ok(), "{lean:?}");
                assert_eq!(
                    outcome(&lean),
                    outcome(&crate::reference::read(&bytes, "p", &opts))
                );
            }
        }
    }

    #[test]
    fn frames_follow_time_stamps_and_resyncs_fill_the_last_sensors() {
        let recs = [
            (1.0, false),
            (1.0, false),
            (1.0, false),
            (2.0, true), // the first of frame 2 was lost: these are sensors 1 and 2
            (2.0, false),
            (3.0, false),
            (3.0, true), // sensor 1 of frame 3 was lost
            (4.0, false),
        ];
        let records: Vec<(usize, bool)> = recs.iter().map(|(_, r)| (0, *r)).collect();
        let times: Vec<f64> = recs.iter().map(|(t, _)| *t).collect();
        let mut p = Vec::new();
        place(&records, &times, 3, true, |k, f, i| p.push((k, f, i)));
        assert_eq!(p.len(), 8);
        assert!(p.iter().enumerate().all(|(j, (k, ..))| j == *k));
        let at = |j: usize| (p[j].1, p[j].2);
        assert_eq!(at(3), (1, 1));
        assert_eq!(at(4), (1, 2));
        assert_eq!(at(5), (2, 0));
        assert_eq!(at(6), (2, 2));
        assert_eq!(at(7), (3, 0));
    }

    #[test]
    fn the_constant_matrix_is_the_tracker_frame() {
        assert_eq!(TRACKER_MATRIX, AxisConvention::TRACKER_Z_DOWN.matrix());
    }

    #[test]
    fn fast_quaternion_axis_change_matches_the_model() {
        let q = quat_from_euler_deg(EulerOrder::Zyx, 30.0, -20.0, 75.0);
        let c = AxisConvention::TRACKER_Z_DOWN;
        assert!(
            rotate_quat(c.matrix(), q)
                .dot(c.rotation_to_canonical(q))
                .abs()
                > 1.0 - 1e-12
        );
    }

    #[test]
    fn rate_uses_the_median_interval() {
        let t: Vec<f64> = (0..50).map(|i| f64::from(i) / 80.0).collect();
        assert_eq!(rate(&t), Some(80.0));
        assert_eq!(rate(&t[..1]), None);
    }
}
