//! [`AscensionMotionstarReader`]: BirdNet data packets to a [`Recording`] in the canonical
//! frame, one frame per data packet, one sensor per FBB address.

use glam::{DMat3, DQuat, DVec3};
use kokkaku_model::{
    AxisConvention, Confidence, FormatInfo, FormatReader, LengthUnit, ReadError, ReadErrorKind,
    ReadOptions, Recording, Sensor, SourceFrame, WriteError, WriteOptions,
};
use kokkaku_readkit::ascension::{angle_words, matrix_words, quaternion_words};
use kokkaku_readkit::stations::rotate_quat;

use crate::error::{ID, at, file};
use crate::parse::{self, Block, Format, HEADER_LEN, Nibbles};

/// The MotionStar BirdNet packet reader and writer.
pub struct AscensionMotionstarReader;

static INFO: FormatInfo = FormatInfo {
    id: ID,
    name: "Ascension MotionStar (BirdNet packets)",
    description: "Ascension MotionStar over Ethernet: BirdNet v3 packets one after another, \
                  big-endian header, one block per bird",
    extensions: &["msr", "bnp"],
    orientations: true,
};

/// The full-scale ranges of the position words, inches (ERT 144, SRT 36 or 72).
pub(crate) const SCALES: [f64; 3] = [36.0, 72.0, 144.0];

impl FormatReader for AscensionMotionstarReader {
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

/// One data packet: its blocks (a range of the block list) and header fields.
struct FramePacket {
    blocks: std::ops::Range<usize>,
    time: f64,
    error: u8,
    sequence: u16,
}

/// What reading the packet sequence found.
#[derive(Default)]
struct Scan {
    frames: Vec<FramePacket>,
    blocks: Vec<Block>,
    other_packets: usize,
    skipped: usize,
    resyncs: usize,
    truncated_tail: usize,
}

struct Params {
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
        scale,
        inverse,
        rate,
    })
}

fn scan(input: &[u8], origin: &str, strict: bool) -> Result<Scan, ReadError> {
    let mut s = Scan::default();
    let mut pos = 0;
    while pos < input.len() {
        let start = s.blocks.len();
        match parse::packet(&input[pos..], &mut s.blocks) {
            Ok((rest, h)) => {
                if h.is_data() {
                    s.frames.push(FramePacket {
                        blocks: start..s.blocks.len(),
                        time: h.time(),
                        error: h.error,
                        sequence: h.sequence,
                    });
                } else {
                    s.other_packets += 1;
                }
                pos = input.len() - rest.len();
            }
            Err(e) => {
                let (bad, expected) = match e {
                    nom::Err::Error(e) | nom::Err::Failure(e) => {
                        (input.len() - e.rest.len(), e.expected)
                    }
                    nom::Err::Incomplete(_) => (pos, ""),
                };
                // A good header whose packet runs past the end, or a short last header: the
                // file ends inside the last packet.
                let cut = match parse::header(&input[pos..]) {
                    Ok((_, h)) => pos + HEADER_LEN + usize::from(h.size) > input.len(),
                    Err(_) => input.len() - pos < HEADER_LEN && resync(input, pos).is_none(),
                };
                if cut {
                    if strict {
                        return Err(at(
                            ReadErrorKind::Truncated,
                            origin,
                            pos,
                            format!(
                                "the file ends inside a packet: expected a complete packet \
                                 ({} bytes left)",
                                input.len() - pos
                            ),
                        ));
                    }
                    s.truncated_tail = input.len() - pos;
                    break;
                }
                if strict {
                    let expected = if expected.is_empty() {
                        "a BirdNet packet"
                    } else {
                        expected
                    };
                    return Err(at(
                        ReadErrorKind::Syntax,
                        origin,
                        bad,
                        format!("expected {expected}"),
                    )
                    .with_help("without --strict the reader skips to the next packet header"));
                }
                let next = resync(input, pos).unwrap_or(input.len());
                s.skipped += next - pos;
                s.resyncs += 1;
                pos = next;
            }
        }
    }
    Ok(s)
}

/// `once`, `2 times`.
fn times(n: usize) -> String {
    if n == 1 {
        "once".into()
    } else {
        format!("{n} times")
    }
}

/// The next offset after `pos` where a whole packet parses.
fn resync(input: &[u8], pos: usize) -> Option<usize> {
    let mut scratch = Vec::new();
    (pos + 1..input.len().saturating_sub(HEADER_LEN - 1)).find(|&j| {
        // Cheap filter before the full rule: protocol byte and a known type.
        input[j + 10] == parse::PROTOCOL && {
            scratch.clear();
            parse::packet(&input[j..], &mut scratch).is_ok()
        }
    })
}

fn read(input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
    if input.is_empty() {
        return Err(file(
            ReadErrorKind::Empty,
            origin,
            "empty file: expected BirdNet packets",
        ));
    }
    let p = params(opts, origin)?;
    if let Err(nom::Err::Error(e) | nom::Err::Failure(e)) = parse::header(input)
        && input.len() >= HEADER_LEN
        && (opts.strict || resync(input, 0).is_none())
    {
        return Err(at(
            ReadErrorKind::Syntax,
            origin,
            input.len() - e.rest.len(),
            format!("expected a BirdNet packet header: {}", e.expected),
        ));
    }
    let s = scan(input, origin, opts.strict)?;
    if s.frames.is_empty() && s.truncated_tail > 0 {
        return Err(at(
            ReadErrorKind::Truncated,
            origin,
            input.len() - s.truncated_tail,
            format!(
                "the file ends inside a packet: expected a complete data packet, found {} bytes",
                s.truncated_tail
            ),
        ));
    }
    if s.frames.is_empty() {
        return Err(at(
            ReadErrorKind::Truncated,
            origin,
            0,
            "expected a data packet (type 210 or 212), found none complete",
        ));
    }
    if s.skipped * 2 > input.len() {
        return Err(at(
            ReadErrorKind::Syntax,
            origin,
            0,
            format!(
                "{} of {} bytes are not BirdNet packets: expected a packet log",
                s.skipped,
                input.len()
            ),
        ));
    }
    let mut recording = assemble(&s, &p, origin, opts)?;
    if s.resyncs > 0 {
        recording.reader_notes.push(format!(
            "resynchronised {} on a packet header, skipping {} bytes",
            times(s.resyncs),
            s.skipped
        ));
    }
    if s.truncated_tail > 0 {
        recording.reader_notes.push(format!(
            "the last packet is cut short: {} bytes dropped",
            s.truncated_tail
        ));
    }
    if s.other_packets > 0 {
        recording.reader_notes.push(format!(
            "{} command or response packets skipped",
            s.other_packets
        ));
    }
    let gaps = s
        .frames
        .windows(2)
        .filter(|w| w[1].sequence != w[0].sequence.wrapping_add(1))
        .count();
    if gaps > 0 {
        recording.reader_notes.push(format!(
            "the data packets' sequence numbers break {} (packets lost by the logger)",
            times(gaps)
        ));
    }
    Ok(recording)
}

fn assemble(
    s: &Scan,
    p: &Params,
    origin: &str,
    opts: &ReadOptions,
) -> Result<Recording, ReadError> {
    let mut present = [false; 128];
    let mut oriented = [false; 128];
    for b in &s.blocks {
        present[usize::from(b.address)] = true;
        oriented[usize::from(b.address)] |= b.format.has_orientation();
    }
    let addresses: Vec<u8> = (0u8..128).filter(|a| present[usize::from(*a)]).collect();
    let frames = s.frames.len();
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
    if addresses.len() * frames > 2 * s.blocks.len() + 256 {
        return Err(file(
            ReadErrorKind::Inconsistent,
            origin,
            format!(
                "{} blocks of {} bird addresses in {frames} packets: expected every bird in \
                 most packets",
                s.blocks.len(),
                addresses.len()
            ),
        ));
    }
    let scale = p
        .scale
        .map_or_else(|| choose_scale(s), |v| (v, Chosen::Param));
    let mut recording = Recording::new(SourceFrame {
        unit: LengthUnit::Inches,
        axes: AxisConvention::TRACKER_Z_DOWN,
        declared: false,
        description: format!(
            "x forward, y right, z down, inches (Ascension transmitter frame, full scale {} in)",
            scale.0
        ),
    });
    let mut slot = [usize::MAX; 128];
    for (i, a) in addresses.iter().enumerate() {
        slot[usize::from(*a)] = i;
        let mut sensor = Sensor::new(a.to_string(), frames, oriented[usize::from(*a)]);
        sensor.valid.fill(false);
        sensor.status = Some(vec![0; frames]);
        recording.sensors.push(sensor);
    }
    let m = TRACKER_MATRIX;
    let pos_scale = scale.0 / 32768.0 * LengthUnit::Inches.metres();
    // Which formats (by code) and nibble orders were seen, in order of first appearance.
    let mut formats: Vec<Format> = Vec::new();
    let mut orders: Vec<Nibbles> = Vec::new();
    let (mut seen_format, mut seen_order) = ([false; 16], [false; 2]);
    for (f, fp) in s.frames.iter().enumerate() {
        for b in &s.blocks[fp.blocks.clone()] {
            let sensor = &mut recording.sensors[slot[usize::from(b.address)]];
            let (pos, rot, valid) = decode(b, p.inverse);
            sensor.positions[f] = m * pos * pos_scale;
            if let (Some(o), Some(q)) = (sensor.orientations.as_mut(), rot) {
                o[f] = rotate_quat(m, q);
            }
            sensor.valid[f] = valid;
            if let Some(st) = sensor.status.as_mut() {
                st[f] = fp.error;
            }
            let code = usize::from(b.format.code());
            if !seen_format[code] {
                seen_format[code] = true;
                formats.push(b.format);
            }
            let k = usize::from(b.nibbles == Nibbles::CountHigh);
            if b.format != Format::None && !seen_order[k] {
                seen_order[k] = true;
                orders.push(b.nibbles);
            }
        }
    }
    let formats: Vec<&str> = formats.iter().map(|f| f.name()).collect();
    let orders: Vec<&str> = orders
        .iter()
        .map(|o| match o {
            Nibbles::FormatHigh => "format high",
            Nibbles::CountHigh => "count high",
        })
        .collect();
    recording.frame_rate = p.rate.or_else(|| rate(&s.frames));
    let md = &mut recording.metadata;
    md.insert("formats".into(), formats.join(", "));
    md.insert("nibble_order".into(), orders.join(", "));
    md.insert("full_scale_in".into(), scale.0.to_string());
    md.insert("start_time_s".into(), format!("{:.3}", s.frames[0].time));
    scale_note(&mut recording.reader_notes, scale);
    Ok(recording)
}

/// The note saying where the full scale came from.
fn scale_note(notes: &mut Vec<String>, scale: (f64, Chosen)) {
    match scale.1 {
        Chosen::Plausible(span) => notes.push(format!(
            "full scale {} in chosen from plausibility (the sensors span {span:.2} m, a body \
             1-2.5 m tall near the transmitter); --reader-opt scale=36|72|144 overrides",
            scale.0
        )),
        Chosen::Default => notes.push(format!(
            "full scale {} in assumed (too few sensors to judge body size); --reader-opt \
             scale=36|72|144 overrides",
            scale.0
        )),
        Chosen::Param => {}
    }
}

/// Frames per second from the packet times (millisecond resolution): the mean of the
/// intervals up to 1.5 times the median (so lost packets do not slow the rate), snapped to a
/// whole number of hertz within 1 %.
fn rate(frames: &[FramePacket]) -> Option<f64> {
    let mut dts: Vec<f64> = frames
        .windows(2)
        .map(|w| w[1].time - w[0].time)
        .filter(|d| *d > 0.0)
        .collect();
    if dts.is_empty() {
        return None;
    }
    dts.sort_by(f64::total_cmp);
    let median = dts[dts.len() / 2];
    let normal: Vec<f64> = dts.into_iter().filter(|d| *d <= 1.5 * median).collect();
    let r = normal.len() as f64 / normal.iter().sum::<f64>();
    let whole = r.round();
    Some(if whole >= 1.0 && (r - whole).abs() <= 0.01 * whole {
        whole
    } else {
        r
    })
}

/// A block's position (counts), orientation (sensor to transmitter) and validity; a block of
/// zeros, or one with no data, is a dropout.
fn decode(b: &Block, inverse: bool) -> (DVec3, Option<DQuat>, bool) {
    let w = &b.words[..b.format.words()];
    let c = |i: usize| f64::from(w[i]);
    let (pos, o) = if b.format.has_position() {
        (DVec3::new(c(0), c(1), c(2)), 3)
    } else {
        (DVec3::ZERO, 0)
    };
    let mut valid = w.iter().any(|v| *v != 0);
    let rot = match b.format {
        Format::None | Format::Position => None,
        Format::Angles | Format::PositionAngles => Some(angle_words(w, o)),
        Format::Matrix | Format::PositionMatrix => {
            let (q, usable) = matrix_words(w, o, inverse);
            valid &= usable;
            Some(q)
        }
        Format::Quaternion | Format::PositionQuaternion => {
            let (q, usable) = quaternion_words(w, o, inverse);
            valid &= usable;
            Some(q)
        }
    };
    (pos, rot, valid)
}

/// `AxisConvention::TRACKER_Z_DOWN.matrix()` as a constant (a test holds them equal), so that
/// the compiler folds its ones and keeps the products by zero (and the signs of zero they
/// give).
const TRACKER_MATRIX: DMat3 = DMat3::from_cols(
    DVec3::new(0.0, 0.0, 1.0),
    DVec3::new(-1.0, 0.0, 0.0),
    DVec3::new(0.0, -1.0, 0.0),
);

#[derive(Clone, Copy, Debug, PartialEq)]
enum Chosen {
    Param,
    Default,
    Plausible(f64),
}

/// The full scale that makes the take a body near the transmitter: median per-packet extent
/// closest to 1.7 m, sensors beyond 3 m penalised; fewer than three birds: 36 in.
fn choose_scale(s: &Scan) -> (f64, Chosen) {
    // In integer counts, exactly: spans are differences of integers, and the largest norm is
    // the square root of the largest integer square norm (squares and sums exact in f64, the
    // square root monotonic), so no float work per block.
    let mut spans = Vec::new();
    let mut max_square = 0u64;
    let mut birds = [false; 128];
    for fp in &s.frames {
        let (mut lo, mut hi, mut n) = ([i32::MAX; 3], [i32::MIN; 3], 0);
        for b in &s.blocks[fp.blocks.clone()] {
            if !b.format.has_position() || b.words[..3].iter().all(|v| *v == 0) {
                continue;
            }
            let p = [b.words[0], b.words[1], b.words[2]].map(i32::from);
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
            n += 1;
            let square = p
                .iter()
                .map(|&v| (i64::from(v) * i64::from(v)).cast_unsigned())
                .sum();
            max_square = max_square.max(square);
            birds[usize::from(b.address)] = true;
        }
        if n > 1 {
            spans.push(f64::from((0..3).map(|k| hi[k] - lo[k]).fold(0, i32::max)));
        }
    }
    let max_norm = (max_square as f64).sqrt();
    if birds.iter().filter(|b| **b).count() < 3 || spans.is_empty() {
        return (SCALES[0], Chosen::Default);
    }
    spans.sort_by(f64::total_cmp);
    let span = spans[spans.len() / 2];
    let metres = |scale: f64, counts: f64| counts * scale / 32768.0 * LengthUnit::Inches.metres();
    let mut best: Option<(f64, f64, f64)> = None;
    for sc in SCALES {
        let m = metres(sc, span);
        let far = if metres(sc, max_norm) > 3.0 { 0.3 } else { 0.0 };
        let score = (m / 1.7).ln().abs() + far;
        if best.is_none_or(|(_, b, _)| score < b) {
            best = Some((sc, score, m));
        }
    }
    match best {
        Some((sc, score, m)) if score < 1.0 => (sc, Chosen::Plausible(m)),
        _ => (SCALES[0], Chosen::Default),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kokkaku_model::{EulerOrder, quat_from_euler_deg};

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
    fn rate_snaps_to_whole_hertz() {
        let f = |t: f64| FramePacket {
            blocks: 0..0,
            time: t,
            error: 0,
            sequence: 0,
        };
        let frames: Vec<FramePacket> = (0..121).map(|i| f(f64::from(i) * 0.008)).collect();
        assert_eq!(rate(&frames), Some(125.0));
        // 120 Hz at millisecond resolution, one packet lost.
        let ms: Vec<FramePacket> = (0..121)
            .filter(|i| *i != 50)
            .map(|i| f((f64::from(i) / 120.0 * 1000.0).round() / 1000.0))
            .collect();
        assert_eq!(rate(&ms), Some(120.0));
        assert_eq!(rate(&frames[..1]), None);
    }

    #[test]
    fn empty_blocks_are_dropouts() {
        let b = Block {
            address: 1,
            format: Format::None,
            nibbles: Nibbles::FormatHigh,
            words: [0; 12],
            buttons: [0; 2],
        };
        assert!(!decode(&b, true).2);
    }
}
