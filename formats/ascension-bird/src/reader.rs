//! [`AscensionBirdReader`]: Bird protocol records to a [`Recording`] in the canonical frame.

use std::fmt::Write as _;

use glam::{DQuat, DVec3};
use kokkaku_model::{
    AxisConvention, Confidence, FormatInfo, FormatReader, LengthUnit, ReadError, ReadErrorKind,
    ReadOptions, Recording, Sensor, SourceFrame, WriteError, WriteOptions,
};
use kokkaku_readkit::ascension::{OrientationWords, orientation};
use kokkaku_readkit::stations::rotate_quat;

use crate::error::{ID, at, file};
use crate::parse::{self, DetectError, Forced, Layout, Mode, RawRecord};

/// The Flock of Birds / pcBIRD / serial MotionStar "Bird protocol" reader and writer.
pub struct AscensionBirdReader;

static INFO: FormatInfo = FormatInfo {
    id: ID,
    name: "Ascension Flock of Birds (RS-232 Bird protocol)",
    description: "Ascension Flock of Birds / pcBIRD / serial MotionStar: 14-bit binary records \
                  with phasing bits, any output mode, group and button bytes",
    extensions: &["fob", "bird", "bin"],
    orientations: true,
};

/// The full-scale ranges of the position words, inches.
pub(crate) const SCALES: [f64; 3] = [36.0, 72.0, 144.0];

impl FormatReader for AscensionBirdReader {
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

/// The reader's settings from `--reader-opt`.
struct Params {
    forced: Forced,
    scale: Option<f64>,
    inverse: bool,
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
    let flag = |key: &str| -> Result<Option<bool>, ReadError> {
        match opts.params.get(key).map(String::as_str) {
            None => Ok(None),
            Some("1" | "on" | "true" | "yes") => Ok(Some(true)),
            Some("0" | "off" | "false" | "no") => Ok(Some(false)),
            Some(v) => Err(bad(key, v, "0 or 1")),
        }
    };
    let mode = match opts.params.get("mode") {
        None => None,
        Some(v) => Some(Mode::from_param(v).ok_or_else(|| {
            bad(
                "mode",
                v,
                "position, angles, matrix, position-angles, position-matrix, quaternion or \
                 position-quaternion",
            )
        })?),
    };
    let scale = match opts.params.get("scale") {
        None => None,
        Some(v) => match v.trim().parse::<f64>() {
            Ok(s) if SCALES.contains(&s) => Some(s),
            _ => return Err(bad("scale", v, "36, 72 or 144 (inches)")),
        },
    };
    let inverse = match opts.params.get("orientation").map(String::as_str) {
        None | Some("inverse") => true,
        Some("direct") => false,
        Some(v) => return Err(bad("orientation", v, "inverse or direct")),
    };
    let rate = match opts.params.get("rate") {
        None => None,
        Some(v) => match v.trim().parse::<f64>() {
            Ok(r) if r.is_finite() && r > 0.0 => Some(r),
            _ => return Err(bad("rate", v, "a frame rate in hertz")),
        },
    };
    Ok(Params {
        forced: Forced {
            mode,
            button: flag("button")?,
            group: flag("group")?,
        },
        scale,
        inverse,
        rate,
    })
}

/// How much of the file layout detection looks at.
const DETECT_LEN: usize = 64 * 1024;

fn read(input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
    if input.is_empty() {
        return Err(file(
            ReadErrorKind::Empty,
            origin,
            "empty file: expected Bird protocol records",
        ));
    }
    let p = params(opts, origin)?;
    let det = parse::detect(&input[..input.len().min(DETECT_LEN)], p.forced).map_err(|e| match e
    {
        DetectError::NoPhasing => at(
            ReadErrorKind::Syntax,
            origin,
            0,
            "no byte has the phasing bit (bit 7) set: expected Bird protocol records",
        ),
        DetectError::Period(n) => at(
            ReadErrorKind::Syntax,
            origin,
            0,
            format!(
                "phasing bits recur every {n} bytes: expected a Bird record length (6, 8, 12, 14, \
                 18 or 24 bytes, plus a button and a group-address byte)"
            ),
        ),
        DetectError::ForcedMismatch(n) => at(
            ReadErrorKind::Inconsistent,
            origin,
            0,
            format!(
                "phasing bits recur every {n} bytes, which does not fit the mode given by \
                 --reader-opt"
            ),
        ),
    })?;
    let layout = det.layout;
    let stream = parse::stream(input, layout, opts.strict).map_err(|e| {
        let kind = if e.truncated {
            ReadErrorKind::Truncated
        } else {
            ReadErrorKind::Syntax
        };
        at(kind, origin, e.offset, format!("expected {}", e.expected))
            .with_help("without --strict the reader resynchronises on the next phasing bit")
    })?;
    if stream.records.is_empty() {
        return Err(at(
            ReadErrorKind::Truncated,
            origin,
            det.first,
            format!(
                "the file ends inside the first record: expected {} bytes of a {} record",
                layout.len(),
                layout.mode.name()
            ),
        ));
    }
    if stream.skipped * 2 > input.len() {
        return Err(at(
            ReadErrorKind::Syntax,
            origin,
            det.first,
            format!(
                "{} of {} bytes break the {}-byte record pattern: expected Bird protocol records",
                stream.skipped,
                input.len(),
                layout.len()
            ),
        ));
    }
    let mut recording = assemble(&stream.records, layout, &p, origin, opts)?;
    notes(&mut recording, &det, &stream, &p);
    Ok(recording)
}

/// Frame index of every record, and the sensors' addresses sorted.
fn frames_of(records: &[RawRecord], group: bool) -> (Vec<u32>, Vec<u8>, usize) {
    let mut frame_of = Vec::with_capacity(records.len());
    let mut seen = [false; 128];
    let mut present = [false; 128];
    let mut frame = 0u32;
    let mut started = false;
    for r in records {
        let a = usize::from(r.address & 0x7f);
        if group {
            if seen[a] {
                seen = [false; 128];
                frame += 1;
            }
            seen[a] = true;
        } else if started {
            frame += 1;
        }
        started = true;
        present[a] = true;
        frame_of.push(frame);
    }
    let addresses: Vec<u8> = (0u8..128).filter(|a| present[usize::from(*a)]).collect();
    let frames = if records.is_empty() {
        0
    } else {
        frame as usize + 1
    };
    (frame_of, addresses, frames)
}

fn assemble(
    records: &[RawRecord],
    layout: Layout,
    p: &Params,
    origin: &str,
    opts: &ReadOptions,
) -> Result<Recording, ReadError> {
    let (frame_of, addresses, frames) = frames_of(records, layout.group);
    if frames > opts.max_frames || addresses.len() > opts.max_sensors {
        return Err(file(
            ReadErrorKind::Limit,
            origin,
            format!(
                "{frames} frames of {} birds exceed the reader limits",
                addresses.len()
            ),
        ));
    }
    if addresses.len() * frames > 2 * records.len() + 256 {
        return Err(file(
            ReadErrorKind::Inconsistent,
            origin,
            format!(
                "{} records of {} bird addresses do not make regular frames: expected every bird \
                 once per frame",
                records.len(),
                addresses.len()
            ),
        ));
    }
    let mode = layout.mode;
    let scale = if mode.has_position() {
        p.scale.map_or_else(
            || choose_scale(records, &frame_of, mode),
            |s| (s, Chosen::Param),
        )
    } else {
        (SCALES[0], Chosen::Param)
    };
    let mut slot = [usize::MAX; 128];
    let mut recording = Recording::new(SourceFrame {
        unit: LengthUnit::Inches,
        axes: AxisConvention::TRACKER_Z_DOWN,
        declared: false,
        description: format!(
            "x forward, y right, z down, inches (Ascension transmitter frame, full scale {} in)",
            scale.0
        ),
    });
    for (i, a) in addresses.iter().enumerate() {
        slot[usize::from(*a)] = i;
        let mut s = Sensor::new(a.to_string(), frames, mode.has_orientation());
        s.valid.fill(false);
        if layout.button {
            s.status = Some(vec![0; frames]);
        }
        recording.sensors.push(s);
    }
    let axes = AxisConvention::TRACKER_Z_DOWN;
    let m = axes.matrix();
    let pos_scale = scale.0 / 32768.0 * LengthUnit::Inches.metres();
    for (r, f) in records.iter().zip(&frame_of) {
        let s = &mut recording.sensors[slot[usize::from(r.address & 0x7f)]];
        let f = *f as usize;
        let (pos, rot, valid) = decode(r, mode, p.inverse);
        s.positions[f] = m * pos * pos_scale;
        if let (Some(o), Some(q)) = (s.orientations.as_mut(), rot) {
            o[f] = rotate_quat(m, q);
        }
        s.valid[f] = valid;
        if let Some(st) = s.status.as_mut() {
            st[f] = r.button;
        }
    }
    recording.frame_rate = p.rate;
    recording
        .metadata
        .insert("mode".into(), mode.name().to_owned());
    recording
        .metadata
        .insert("record_bytes".into(), layout.len().to_string());
    recording
        .metadata
        .insert("full_scale_in".into(), scale.0.to_string());
    recording
        .metadata
        .insert("button_mode".into(), layout.button.to_string());
    recording
        .metadata
        .insert("group_mode".into(), layout.group.to_string());
    if let Chosen::Plausible(span) = scale.1 {
        recording.reader_notes.push(format!(
            "full scale {} in chosen from plausibility (the sensors span {span:.2} m, a body \
             1-2.5 m tall near the transmitter); --reader-opt scale=36|72|144 overrides",
            scale.0
        ));
    } else if scale.1 == Chosen::Default {
        recording.reader_notes.push(format!(
            "full scale {} in assumed (the factory default; too few sensors to judge body \
             size); --reader-opt scale=36|72|144 overrides",
            scale.0
        ));
    }
    Ok(recording)
}

/// A record's position (inches / full scale × 32768, i.e. counts), orientation (sensor to
/// transmitter) and validity. A record of zeros is Ascension's dropout.
#[inline]
fn decode(r: &RawRecord, mode: Mode, inverse: bool) -> (DVec3, Option<DQuat>, bool) {
    let w = &r.words;
    let n = mode.words();
    let zero = w[..n].iter().all(|v| *v == 0);
    let c = |i: usize| f64::from(w[i]);
    let (pos, o) = if mode.has_position() {
        (DVec3::new(c(0), c(1), c(2)), 3)
    } else {
        (DVec3::ZERO, 0)
    };
    let mut valid = !zero;
    let kind = match mode {
        Mode::Position => None,
        Mode::Angles | Mode::PositionAngles => Some(OrientationWords::Angles),
        Mode::Matrix | Mode::PositionMatrix => Some(OrientationWords::Matrix),
        Mode::Quaternion | Mode::PositionQuaternion => Some(OrientationWords::Quaternion),
    };
    let rot = kind.map(|kind| {
        let (q, usable) = orientation(kind, w, o, inverse);
        valid &= usable;
        q
    });
    (pos, rot, valid)
}

/// Where the full scale came from.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Chosen {
    Param,
    Default,
    /// From body size: the span in metres at the chosen scale.
    Plausible(f64),
}

/// The full scale that makes the take look like a body near the transmitter: the median
/// per-frame extent of the sensors closest to 1.7 m (a body 1–2.5 m tall), sensors farther than
/// 3 m penalised. With fewer than three birds the factory default, 36 in.
fn choose_scale(records: &[RawRecord], frame_of: &[u32], mode: Mode) -> (f64, Chosen) {
    debug_assert!(mode.has_position());
    let mut spans: Vec<f64> = Vec::new();
    let mut max_norm = 0.0f64;
    let mut birds = [false; 128];
    let (mut lo, mut hi) = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN));
    let mut current = u32::MAX;
    let mut count = 0;
    let n = mode.words();
    for (r, f) in records.iter().zip(frame_of) {
        if r.words[..n].iter().all(|v| *v == 0) {
            continue;
        }
        if *f != current {
            if count > 1 {
                spans.push((hi - lo).max_element());
            }
            (lo, hi, count, current) = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN), 0, *f);
        }
        let p = DVec3::new(
            f64::from(r.words[0]),
            f64::from(r.words[1]),
            f64::from(r.words[2]),
        );
        lo = lo.min(p);
        hi = hi.max(p);
        count += 1;
        max_norm = max_norm.max(p.length());
        birds[usize::from(r.address & 0x7f)] = true;
    }
    if count > 1 {
        spans.push((hi - lo).max_element());
    }
    let bird_count = birds.iter().filter(|b| **b).count();
    if bird_count < 3 || spans.is_empty() {
        return (SCALES[0], Chosen::Default);
    }
    spans.sort_by(f64::total_cmp);
    let span = spans[spans.len() / 2];
    let metres = |scale: f64, counts: f64| counts * scale / 32768.0 * LengthUnit::Inches.metres();
    let mut best: Option<(f64, f64, f64)> = None;
    for s in SCALES {
        let m = metres(s, span);
        // Sensors farther than 3 m from the transmitter are unlikely, not impossible (a walk
        // leaves the range): a penalty, not an exclusion.
        let far = if metres(s, max_norm) > 3.0 { 0.3 } else { 0.0 };
        let score = (m / 1.7).ln().abs() + far;
        if best.is_none_or(|(_, b, _)| score < b) {
            best = Some((s, score, m));
        }
    }
    match best {
        Some((s, score, m)) if score < 1.0 => (s, Chosen::Plausible(m)),
        _ => (SCALES[0], Chosen::Default),
    }
}

fn notes(recording: &mut Recording, det: &parse::Detection, stream: &parse::Stream, p: &Params) {
    let layout = det.layout;
    let extras = match (layout.button, layout.group) {
        (false, false) => "no button or group-address byte",
        (true, false) => "a button byte",
        (false, true) => "a group-address byte",
        (true, true) => "a button and a group-address byte",
    };
    let how = if p.forced.mode.is_some() {
        "mode from --reader-opt"
    } else if det.confirmed {
        "detected from the phasing-bit period and confirmed by the orientation words"
    } else {
        "detected from the phasing-bit period"
    };
    let mut line = format!(
        "records: {}, {} bytes with {extras} ({how})",
        layout.mode.name(),
        layout.len()
    );
    if det.guessed {
        let other = if layout.mode == Mode::Angles {
            "POSITION"
        } else {
            "ANGLES"
        };
        let _ = write!(
            line,
            "; {other} records have the same length, --reader-opt mode={} if these are {other}",
            other.to_ascii_lowercase()
        );
    }
    recording.reader_notes.push(line);
    if stream.resyncs > 0 {
        recording.reader_notes.push(format!(
            "resynchronised {} on the phasing bit, skipping {} bytes",
            if stream.resyncs == 1 {
                "once".to_owned()
            } else {
                format!("{} times", stream.resyncs)
            },
            stream.skipped
        ));
    }
    if stream.truncated_tail > 0 {
        recording.reader_notes.push(format!(
            "the last record is cut short: {} bytes dropped",
            stream.truncated_tail
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DMat3;
    use kokkaku_model::{EulerOrder, quat_from_euler_deg};

    #[test]
    fn fast_quaternion_axis_change_matches_the_model() {
        let q = quat_from_euler_deg(EulerOrder::Zyx, 30.0, -20.0, 75.0);
        let c = AxisConvention::TRACKER_Z_DOWN;
        let a = rotate_quat(c.matrix(), q);
        let b = c.rotation_to_canonical(q);
        assert!(a.dot(b).abs() > 1.0 - 1e-12, "{a} vs {b}");
    }

    #[test]
    fn zero_records_are_dropouts() {
        let r = RawRecord {
            words: [0; 12],
            button: 0,
            address: 1,
        };
        assert!(!decode(&r, Mode::PositionAngles, true).2);
        let mut r2 = r;
        r2.words[3] = 32764;
        let (_, q, valid) = decode(&r2, Mode::PositionQuaternion, true);
        assert!(valid);
        assert!(q.unwrap().angle_between(DQuat::IDENTITY) < 1e-3);
    }

    #[test]
    fn matrix_words_are_the_transposed_orientation() {
        // Rz(90): sensor x points along source y. Column-major words of Rᵀ.
        let r = DMat3::from_quat(quat_from_euler_deg(EulerOrder::Zyx, 90.0, 0.0, 0.0));
        let a = r.transpose();
        let mut rec = RawRecord {
            words: [0; 12],
            button: 0,
            address: 1,
        };
        for (i, v) in a.to_cols_array().iter().enumerate() {
            rec.words[i] = (v * 32764.0).round() as i16;
        }
        let (_, q, _) = decode(&rec, Mode::Matrix, true);
        let x = q.unwrap() * DVec3::X;
        assert!((x - DVec3::Y).length() < 1e-3, "{x}");
    }
}
