//! [`AscensionMotionstarReader`]: BirdNet data packets to a [`Recording`] in the canonical
//! frame, one frame per data packet, one sensor per FBB address.

use glam::{DMat3, DQuat, DVec3};
use kokkaku_model::{
    AxisConvention, Confidence, FormatInfo, FormatReader, LengthUnit, ReadError, ReadErrorKind,
    ReadOptions, Recording, Sensor, SourceFrame, WriteError, WriteOptions,
};
use kokkaku_readkit::ascension::{
    BATCH, Batch, FrameBounds, OrientationWords, angle_words, matrix_words, quaternion_words,
};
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
    /// Where the cut last packet starts.
    truncated_at: usize,
    /// Where the first skipped stretch starts, for the note.
    first_skip: Option<usize>,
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
                    s.truncated_at = pos;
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
                s.first_skip.get_or_insert(pos);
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
    read_with(input, origin, opts, true)
}

/// [`read`], with the fast path for clean logs allowed or not (the tests compare both).
fn read_with(
    input: &[u8],
    origin: &str,
    opts: &ReadOptions,
    fast: bool,
) -> Result<Recording, ReadError> {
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
    if let Some((mut recording, s)) = read_clean(input, &p, opts).filter(|_| fast) {
        notes(&mut recording, &s);
        return Ok(recording);
    }
    read_general(input, origin, opts, &p)
}

/// The general path: the packet scan with resynchronisation, then the frames assembled from
/// the block list; every error is reported here.
fn read_general(
    input: &[u8],
    origin: &str,
    opts: &ReadOptions,
    p: &Params,
) -> Result<Recording, ReadError> {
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
    let mut recording = assemble(&s, p, origin, opts)?;
    notes(&mut recording, &s);
    Ok(recording)
}

/// The notes every reading ends with: what the scan skipped, cut or found lost.
fn notes(recording: &mut Recording, s: &Scan) {
    if s.resyncs > 0 {
        recording.reader_notes.push(format!(
            "resynchronised {} on a packet header, skipping {} bytes, the first at byte {}",
            times(s.resyncs),
            s.skipped,
            s.first_skip.unwrap_or(0)
        ));
    }
    if s.truncated_tail > 0 {
        recording.reader_notes.push(format!(
            "the last packet is cut short at byte {}: {} bytes dropped",
            s.truncated_at, s.truncated_tail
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
    let mut recording = recording_for(scale.0);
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
    describe(&mut recording, &formats, &orders, scale, p.rate, &s.frames);
    Ok(recording)
}

/// An empty recording in the Ascension transmitter frame at full scale `scale` inches.
fn recording_for(scale: f64) -> Recording {
    Recording::new(SourceFrame {
        unit: LengthUnit::Inches,
        axes: AxisConvention::TRACKER_Z_DOWN,
        declared: false,
        description: format!(
            "x forward, y right, z down, inches (Ascension transmitter frame, full scale {scale} \
             in)"
        ),
    })
}

/// The metadata and the scale note: the formats and nibble orders seen (in order of first
/// appearance), the full scale, the start time and the frame rate.
fn describe(
    recording: &mut Recording,
    formats: &[Format],
    orders: &[Nibbles],
    scale: (f64, Chosen),
    rate_param: Option<f64>,
    frames: &[FramePacket],
) {
    let formats: Vec<&str> = formats.iter().map(|f| f.name()).collect();
    let orders: Vec<&str> = orders
        .iter()
        .map(|o| match o {
            Nibbles::FormatHigh => "format high",
            Nibbles::CountHigh => "count high",
        })
        .collect();
    recording.frame_rate = rate_param.or_else(|| rate(frames));
    let md = &mut recording.metadata;
    md.insert("formats".into(), formats.join(", "));
    md.insert("nibble_order".into(), orders.join(", "));
    md.insert("full_scale_in".into(), scale.0.to_string());
    md.insert("start_time_s".into(), format!("{:.3}", frames[0].time));
    scale_note(&mut recording.reader_notes, scale);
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
    // Unstable is the stable order here: values equal under `total_cmp` are the same bits.
    dts.sort_unstable_by(f64::total_cmp);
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
    let mut stats = ScaleStats::default();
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
            stats.max_square = stats.max_square.max(square);
            birds[usize::from(b.address)] = true;
        }
        if n > 1 {
            stats
                .spans
                .push((0..3).map(|k| hi[k] - lo[k]).fold(0, i32::max));
        }
    }
    stats.birds = birds.iter().filter(|b| **b).count();
    pick_scale(stats)
}

/// What the full-scale choice needs of a take, in integer counts: each packet's span (the
/// largest extent over the axes of its non-zero positioned blocks, for packets with two or
/// more), the largest integer square norm, and how many birds have such a block.
#[derive(Default)]
struct ScaleStats {
    spans: Vec<i32>,
    max_square: u64,
    birds: usize,
}

/// [`choose_scale`] from the statistics. Exact in integer counts: spans are differences of
/// integers, and the largest norm is the square root of the largest integer square norm
/// (squares and sums exact in f64, the square root monotonic), so no float work per block;
/// the median is selected, not sorted for.
fn pick_scale(mut stats: ScaleStats) -> (f64, Chosen) {
    let max_norm = (stats.max_square as f64).sqrt();
    if stats.birds < 3 || stats.spans.is_empty() {
        return (SCALES[0], Chosen::Default);
    }
    let mid = stats.spans.len() / 2;
    let span = f64::from(*stats.spans.select_nth_unstable(mid).1);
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

/// One bird's block in every packet of a clean log: where it starts and what it holds.
struct BirdBlock {
    /// Offset of the block's address byte from the packet start.
    at: usize,
    address: u8,
    format: Format,
}

/// The layout of a log whose packets are all like its first: the first packet's blocks, each
/// bird's block, the packet length, the number of whole packets and the bytes after them.
struct CleanLog {
    blocks: Vec<Block>,
    birds: Vec<BirdBlock>,
    len: usize,
    n: usize,
    tail: usize,
}

/// The first packet's layout, when the fast path can take the log: a data packet with blocks,
/// no address twice, within the limits, and the bytes after the whole packets a last packet
/// cut short as the scan sees it (fewer bytes than a header, or a header whose packet runs
/// past the end; anything else there is for the general path).
fn clean_layout(input: &[u8], opts: &ReadOptions) -> Option<CleanLog> {
    let mut blocks = Vec::new();
    let (_, first) = parse::packet(input, &mut blocks).ok()?;
    let len = HEADER_LEN + usize::from(first.size);
    if !first.is_data() || blocks.is_empty() {
        return None;
    }
    let mut seen = [false; 128];
    let mut birds = Vec::with_capacity(blocks.len());
    let mut at = HEADER_LEN;
    for b in &blocks {
        if std::mem::replace(&mut seen[usize::from(b.address)], true) {
            return None;
        }
        birds.push(BirdBlock {
            at,
            address: b.address,
            format: b.format,
        });
        at += 2 + 2 * b.format.words() + if input[at] & 0x80 != 0 { 2 } else { 0 };
    }
    let n = input.len() / len;
    let tail = input.len() % len;
    if n > opts.max_frames || birds.len() > opts.max_sensors || (tail > 0 && opts.strict) {
        return None;
    }
    if tail >= HEADER_LEN {
        let (_, h) = parse::header(&input[n * len..]).ok()?;
        if HEADER_LEN + usize::from(h.size) <= tail {
            return None;
        }
    }
    Some(CleanLog {
        blocks,
        birds,
        len,
        n,
        tail,
    })
}

/// Every whole packet's header fields, when each has the first packet's type class (data),
/// protocol and size, and every block's address and format bytes as in the first packet: the
/// grammar then reads each packet as it read the first.
fn clean_frames(input: &[u8], log: &CleanLog) -> Option<Vec<FramePacket>> {
    // Each block's address and format bytes as one 16-bit value; a packet's differences are
    // gathered with `|` over all its blocks, no branch per block (a log that breaks the
    // pattern anywhere leaves the fast path whichever block it is).
    let pair = |p: &[u8], at: usize| u16::from_ne_bytes([p[at], p[at + 1]]);
    let template: Vec<(usize, u16)> = log
        .birds
        .iter()
        .map(|b| (b.at, pair(input, b.at)))
        .collect();
    let size = input[14..16].to_owned();
    let birds = log.birds.len();
    let mut frames = Vec::with_capacity(log.n);
    for (k, packet) in input.chunks_exact(log.len).enumerate() {
        let same = matches!(packet[8], parse::DATA_MULTI | parse::DATA_SINGLE)
            && packet[10] == parse::PROTOCOL
            && packet[14..16] == size[..]
            && template
                .iter()
                .fold(0, |acc, &(at, b)| acc | (pair(packet, at) ^ b))
                == 0;
        if !same {
            return None;
        }
        let h = data_header(packet);
        frames.push(FramePacket {
            blocks: k * birds..(k + 1) * birds,
            time: h.time(),
            error: h.error,
            sequence: h.sequence,
        });
    }
    Some(frames)
}

/// The header of a packet whose type byte is a data type (210 or 212) and whose protocol
/// byte is 3: all that the header rule checks, so its fields are read straight from their
/// bytes (big-endian, in `parse::Header`'s order). A test holds it to the rule.
fn data_header(packet: &[u8]) -> parse::Header {
    let be16 = |at: usize| u16::from_be_bytes([packet[at], packet[at + 1]]);
    parse::Header {
        sequence: be16(0),
        milliseconds: be16(2),
        seconds: u32::from_be_bytes([packet[4], packet[5], packet[6], packet[7]]),
        kind: packet[8],
        xtype: packet[9],
        protocol: packet[10],
        error: packet[11],
        ext_error: be16(12),
        size: be16(14),
    }
}

/// The fast path for the common log, packets all alike: data packets (type 210 or 212) of
/// one size, each with the same birds' blocks in the same order, address and format bytes
/// equal, no address twice, and at most a last packet cut short. Decodes straight from the
/// bytes into the sensors' arrays, a batch of packets per bird (no block list, no pre-filled
/// arrays), with exactly the values the general path gives (a test compares them); `None`
/// sends anything else to the general path, which also reports the errors. Returns the
/// recording (without the scan's notes) and what the scan would have found.
fn read_clean(input: &[u8], p: &Params, opts: &ReadOptions) -> Option<(Recording, Scan)> {
    let log = clean_layout(input, opts)?;
    let frames = clean_frames(input, &log)?;
    let CleanLog {
        blocks,
        birds,
        len,
        n,
        tail,
    } = log;
    let packets = &input[..n * len];
    // Without a scale option the choice needs every packet, which the decoding pass gathers
    // as it goes: the positions are written at the scale the first batch of packets would
    // choose, and decoded again in the rare log whose whole choice differs.
    let guess = p.scale.map_or_else(
        || {
            pick_scale(clean_scale_stats(
                &packets[..len * n.min(BATCH)],
                len,
                &birds,
            ))
        },
        |v| (v, Chosen::Param),
    );
    let mut order: Vec<usize> = (0..birds.len()).collect();
    order.sort_by_key(|&j| birds[j].address);
    let status: Vec<u8> = frames.iter().map(|f| f.error).collect();
    let fill = |scale: f64, stats: Option<&mut ScaleStats>| {
        let columns = Columns {
            packets,
            stride: len,
            birds: &birds,
            pos_scale: scale / 32768.0 * LengthUnit::Inches.metres(),
            inverse: p.inverse,
        };
        columns.fill(&order, &status, stats)
    };
    let choose = p.scale.is_none();
    let mut stats = ScaleStats::default();
    let mut sensors = fill(guess.0, choose.then_some(&mut stats));
    let scale = if choose {
        let chosen = pick_scale(stats);
        // The scales are the exact constants of SCALES.
        if chosen.0.to_bits() != guess.0.to_bits() {
            sensors = fill(chosen.0, None);
        }
        chosen
    } else {
        guess
    };
    let mut recording = recording_for(scale.0);
    recording.sensors = sensors;
    // Formats and nibble orders in order of first appearance: every packet has the first's
    // blocks.
    let mut formats: Vec<Format> = Vec::new();
    let mut orders: Vec<Nibbles> = Vec::new();
    for b in &blocks {
        if !formats.contains(&b.format) {
            formats.push(b.format);
        }
        if b.format != Format::None && !orders.contains(&b.nibbles) {
            orders.push(b.nibbles);
        }
    }
    describe(&mut recording, &formats, &orders, scale, p.rate, &frames);
    let scan = Scan {
        frames,
        truncated_tail: tail,
        truncated_at: input.len() - tail,
        ..Scan::default()
    };
    Some((recording, scan))
}

/// The big-endian words of a block, `W` of them from the start of `r`.
#[inline(always)]
#[allow(
    clippy::inline_always,
    reason = "the clean-log loops decode a block per iteration; a call would cost more than the decoding"
)]
fn words_of<const W: usize>(r: &[u8]) -> [i16; W] {
    let b = &r[..2 * W];
    std::array::from_fn(|k| i16::from_be_bytes([b[2 * k], b[2 * k + 1]]))
}

/// The birds' blocks in the packets of a clean log (`stride` bytes each), decoded a batch of
/// [`BATCH`] packets at a time and, within a batch, one bird at a time, so that the batch's
/// bytes stay in the first cache level while every bird takes its blocks from them.
struct Columns<'a> {
    packets: &'a [u8],
    stride: usize,
    birds: &'a [BirdBlock],
    pos_scale: f64,
    inverse: bool,
}

/// One [`Batch`] for each block length, so that birds of different formats in one log each
/// decode through their own (a batch holds its words across its stages).
#[derive(Default)]
struct Batches {
    b3: Batch<3>,
    b4: Batch<4>,
    b6: Batch<6>,
    b7: Batch<7>,
    b9: Batch<9>,
    b12: Batch<12>,
}

impl Columns<'_> {
    /// The sensors in address order (`order`), each bird's samples decoded from its blocks
    /// with exactly the values of [`decode`] (readkit's batch decoders), `status` the
    /// packets' error bytes; with `stats`, [`choose_scale`]'s statistics gathered on the way.
    fn fill(
        &self,
        order: &[usize],
        status: &[u8],
        mut stats: Option<&mut ScaleStats>,
    ) -> Vec<Sensor> {
        let n = self.packets.len() / self.stride;
        let mut sensors: Vec<Sensor> = order
            .iter()
            .map(|&j| Sensor {
                name: self.birds[j].address.to_string(),
                positions: Vec::with_capacity(n),
                orientations: self.birds[j]
                    .format
                    .has_orientation()
                    .then(|| Vec::with_capacity(n)),
                valid: Vec::with_capacity(n),
                status: Some(status.to_vec()),
            })
            .collect();
        let mut slot = vec![0; self.birds.len()];
        for (rank, &j) in order.iter().enumerate() {
            slot[j] = rank;
        }
        let mut batches = Box::<Batches>::default();
        let mut bounds = FrameBounds::default();
        let mut seen = vec![false; self.birds.len()];
        let want = stats.is_some();
        for chunk in self.packets.chunks(BATCH * self.stride) {
            let frames = chunk.len() / self.stride;
            for (j, bird) in self.birds.iter().enumerate() {
                let s = &mut sensors[slot[j]];
                let bytes = &chunk[bird.at + 2..];
                let count = want && bird.format.has_position();
                let b = &mut *batches;
                let f = bird.format;
                seen[j] |= match f.words() {
                    0 => {
                        // No data: what the general path computes for a block without words.
                        let origin = TRACKER_MATRIX * DVec3::ZERO * self.pos_scale;
                        s.positions.extend(std::iter::repeat_n(origin, frames));
                        s.valid.extend(std::iter::repeat_n(false, frames));
                        false
                    }
                    3 => self.bird(&mut b.b3, bytes, frames, f, s, count.then_some(&mut bounds)),
                    4 => self.bird(&mut b.b4, bytes, frames, f, s, count.then_some(&mut bounds)),
                    6 => self.bird(&mut b.b6, bytes, frames, f, s, count.then_some(&mut bounds)),
                    7 => self.bird(&mut b.b7, bytes, frames, f, s, count.then_some(&mut bounds)),
                    9 => self.bird(&mut b.b9, bytes, frames, f, s, count.then_some(&mut bounds)),
                    _ => self.bird(
                        &mut b.b12,
                        bytes,
                        frames,
                        f,
                        s,
                        count.then_some(&mut bounds),
                    ),
                };
            }
            if let Some(stats) = stats.as_deref_mut() {
                bounds.finish(frames, &mut stats.spans);
            }
        }
        if let Some(stats) = stats {
            stats.max_square = bounds.top;
            stats.birds = seen.iter().filter(|s| **s).count();
        }
        sensors
    }

    /// Appends `frames` samples (at most [`BATCH`]) of a bird of `format` to `s` from its
    /// blocks' words at `bytes`, a packet apart, through `batch`; with `bounds`, adds the
    /// batch's positions to the full-scale statistics and says whether one was non-zero.
    #[inline(always)]
    #[allow(
        clippy::inline_always,
        reason = "inlined into each block length's arm so that the format checks fold"
    )]
    fn bird<const W: usize>(
        &self,
        batch: &mut Batch<W>,
        bytes: &[u8],
        frames: usize,
        format: Format,
        s: &mut Sensor,
        bounds: Option<&mut FrameBounds>,
    ) -> bool {
        batch.start(frames);
        let frames = batch.len();
        for f in 0..frames {
            // Indexed rather than through `chunks`, whose bookkeeping cost more per block
            // than one bounds check.
            let at = f * self.stride;
            for (i, v) in words_of::<W>(&bytes[at..at + 2 * W])
                .into_iter()
                .enumerate()
            {
                batch.words[i][f] = v;
            }
        }
        if format.has_position() {
            batch.extend_positions(&mut s.positions, self.pos_scale);
        } else {
            let origin = TRACKER_MATRIX * DVec3::ZERO * self.pos_scale;
            s.positions.extend(std::iter::repeat_n(origin, frames));
        }
        let at = if format.has_position() { 3 } else { 0 };
        let kind = match format {
            Format::None | Format::Position => None,
            Format::Angles | Format::PositionAngles => Some(OrientationWords::Angles),
            Format::Matrix | Format::PositionMatrix => Some(OrientationWords::Matrix),
            Format::Quaternion | Format::PositionQuaternion => Some(OrientationWords::Quaternion),
        };
        if let (Some(kind), Some(o)) = (kind, s.orientations.as_mut()) {
            batch.extend_orientations(kind, o, at, self.inverse);
        }
        batch.extend_valid(&mut s.valid);
        bounds.is_some_and(|b| {
            // A block counts when its position words are not all zero.
            let mut live = [0; BATCH];
            batch.live(3, &mut live);
            batch.add_bounds(&live, b)
        })
    }
}

/// [`choose_scale`]'s statistics over the `packets` of a clean log (`len` bytes each, `birds`
/// their blocks), a batch of packets at a time: the fast path's first guess of the scale, from
/// the first batch of packets (the decoding pass gathers the whole log's).
fn clean_scale_stats(packets: &[u8], len: usize, birds: &[BirdBlock]) -> ScaleStats {
    let mut stats = ScaleStats::default();
    let mut seen = vec![false; birds.len()];
    let mut batch = Batch::<3>::default();
    let mut bounds = FrameBounds::default();
    let mut live = [0i16; BATCH];
    for chunk in packets.chunks(BATCH * len) {
        let frames = chunk.len() / len;
        for (bird, seen) in birds.iter().zip(seen.iter_mut()) {
            if !bird.format.has_position() {
                continue;
            }
            batch.start(frames);
            for (f, r) in chunk[bird.at + 2..].chunks(len).take(frames).enumerate() {
                for (i, v) in words_of::<3>(r).into_iter().enumerate() {
                    batch.words[i][f] = v;
                }
            }
            batch.live(3, &mut live);
            *seen |= batch.add_bounds(&live, &mut bounds);
        }
        bounds.finish(frames, &mut stats.spans);
    }
    stats.max_square = bounds.top;
    stats.birds = seen.iter().filter(|s| **s).count();
    stats
}

#[cfg(test)]
mod tests {
    use super::*;
    use kokkaku_model::{EulerOrder, quat_from_euler_deg};
    use kokkaku_readkit::testing::{ascension_take, sized_take};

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

    /// A take of `n` sensors named `2`, `5`, … with random positions and orientations.

    #[test]
    fn the_clean_log_path_reads_what_the_general_path_reads() {
        use kokkaku_model::WriteOptions;
        let mut cases = 0;
        for (k, mode) in [
            "position",
            "angles",
            "matrix",
            "position-angles",
            "position-matrix",
            "quaternion",
            "position-quaternion",
        ]
        .into_iter()
        .enumerate()
        {
            for (nibbles, buttons, sensors) in [
                ("format-high", "0", 1),
                ("count-high", "1", 3),
                ("format-high", "1", 4),
                ("count-high", "0", 5),
            ] {
                let opts = WriteOptions {
                    params: [
                        ("mode".to_owned(), mode.to_owned()),
                        ("nibbles".to_owned(), nibbles.to_owned()),
                        ("buttons".to_owned(), buttons.to_owned()),
                    ]
                    .into(),
                    ..WriteOptions::default()
                };
                let mut rec = ascension_take(sensors, 70, 11 + k as u64);
                rec.sensors[0].valid[3] = false; // a zero block
                let bytes = crate::writer::write(&rec, &opts).expect("writes");
                let len = bytes.len() / 70;
                for cut in [0, 5, len - 3] {
                    let input = &bytes[..bytes.len() - cut];
                    let read_opts = ReadOptions::default();
                    let p = params(&read_opts, "t").expect("options");
                    assert!(
                        read_clean(input, &p, &read_opts).is_some(),
                        "{mode} {nibbles} {buttons} cut {cut}: the fast path declined"
                    );
                    let fast = read_with(input, "t", &read_opts, true).expect("reads");
                    let general = read_with(input, "t", &read_opts, false).expect("reads");
                    assert_eq!(fast, general, "{mode} {nibbles} {buttons} cut {cut}");
                    assert!(fast.sensors[0].valid.contains(&false));
                    cases += 1;
                }
            }
        }
        assert_eq!(cases, 84);
    }

    /// Every fixture and scene of the dialect (options from its name), strict and lenient:
    /// the fast path gives what the general path gives, and takes the scenes.
    #[test]
    fn every_fixture_and_scene_reads_the_same_both_ways() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let files = kokkaku_readkit::testing::dialect_files(&root, ID);
        let mut fast_taken = 0;
        for (path, bytes, opts) in &files {
            for strict in [false, true] {
                let opts = ReadOptions {
                    strict,
                    ..opts.clone()
                };
                let fast = outcome(read_with(bytes, "f", &opts, true));
                let general = outcome(read_with(bytes, "f", &opts, false));
                assert_eq!(fast, general, "{}", path.display());
                let clean = params(&opts, "f")
                    .ok()
                    .and_then(|p| read_clean(bytes, &p, &opts));
                fast_taken += usize::from(clean.is_some());
            }
        }
        assert!(files.len() >= 10, "{} files", files.len());
        assert!(fast_taken >= 6, "the fast path read {fast_taken} files");
    }

    /// A log of `frames` packets whose blocks are those of `a`'s, then `b`'s with their
    /// addresses moved up by 40, then a no-data block of bird 100: birds of three formats in
    /// every packet.
    fn mixed_log(a: &str, b: &str, frames: usize) -> Vec<u8> {
        let write = |mode: &str, seed: u64| {
            let opts = WriteOptions {
                params: [("mode".to_owned(), mode.to_owned())].into(),
                ..WriteOptions::default()
            };
            let mut rec = ascension_take(3, frames, seed);
            rec.sensors[1].valid[frames / 2] = false;
            crate::writer::write(&rec, &opts).expect("writes")
        };
        let (x, y) = (write(a, 3), write(b, 4));
        let (lx, ly) = (x.len() / frames, y.len() / frames);
        let block = 2 + 2 * Format::from_name(b).expect("a mode").words();
        let mut out = Vec::new();
        for k in 0..frames {
            let (px, py) = (&x[k * lx..(k + 1) * lx], &y[k * ly..(k + 1) * ly]);
            let size = (lx - HEADER_LEN + ly - HEADER_LEN + 2) as u16;
            out.extend_from_slice(&px[..14]);
            out.extend_from_slice(&size.to_be_bytes());
            out.extend_from_slice(&px[HEADER_LEN..]);
            let mut blocks = py[HEADER_LEN..].to_vec();
            for at in (0..blocks.len()).step_by(block) {
                blocks[at] += 40;
            }
            out.extend_from_slice(&blocks);
            out.extend_from_slice(&[100, 0]);
        }
        out
    }

    #[test]
    fn a_log_of_birds_in_different_formats_reads_the_same_both_ways() {
        for (a, b) in [
            ("position-quaternion", "position-angles"),
            ("position-matrix", "position"),
            ("quaternion", "matrix"),
            ("angles", "position-quaternion"),
        ] {
            let bytes = mixed_log(a, b, 150);
            let opts = ReadOptions::default();
            let p = params(&opts, "t").expect("options");
            let clean = read_clean(&bytes, &p, &opts);
            assert!(clean.is_some(), "{a} {b}: the fast path declined");
            let fast = read_with(&bytes, "t", &opts, true).expect("reads");
            let general = read_with(&bytes, "t", &opts, false).expect("reads");
            assert_eq!(fast.sensors.len(), 7, "{a} {b}");
            assert_eq!(fast, general, "{a} {b}");
        }
    }

    /// A take whose first `BATCH` frames are a body `near` metres across and whose later
    /// frames are `far` across, so that the fast path's first guess of the full scale is not
    /// the whole take's choice.
    fn two_sized_take(near: f64, far: f64) -> Recording {
        sized_take(5, 300, 11, (near, far), BATCH)
    }

    #[test]
    fn a_first_guess_of_the_scale_that_the_whole_take_overturns_is_decoded_again() {
        for (near, far, mode) in [
            (0.4, 1.7, "position-quaternion"),
            (1.7, 0.4, "position-angles"),
            (0.45, 1.6, "position"),
            (0.4, 1.7, "position-matrix"),
        ] {
            let opts = WriteOptions {
                params: [
                    ("mode".to_owned(), mode.to_owned()),
                    ("scale".to_owned(), "36".to_owned()),
                ]
                .into(),
                ..WriteOptions::default()
            };
            let bytes = crate::writer::write(&two_sized_take(near, far), &opts).expect("writes");
            let read_opts = ReadOptions::default();
            let p = params(&read_opts, "t").expect("options");
            // The guess from the first batch of packets, as `read_clean` makes it.
            let log = clean_layout(&bytes, &read_opts).expect("a clean log");
            let guess = pick_scale(clean_scale_stats(
                &bytes[..BATCH * log.len],
                log.len,
                &log.birds,
            ));
            let fast = read_with(&bytes, "t", &read_opts, true).expect("reads");
            let general = read_with(&bytes, "t", &read_opts, false).expect("reads");
            let chosen: f64 = general.metadata["full_scale_in"].parse().expect("a scale");
            assert_ne!(
                guess.0.to_bits(),
                chosen.to_bits(),
                "{mode}: the take does not overturn the guess"
            );
            assert!(read_clean(&bytes, &p, &read_opts).is_some(), "{mode}");
            assert_eq!(fast, general, "{mode}");
        }
    }

    #[test]
    fn data_headers_are_read_as_the_rule_reads_them() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for case in 0..2000 {
            let mut h: Vec<u8> = (0..16)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    (x >> 24) as u8
                })
                .collect();
            h[8] = if case % 2 == 0 {
                parse::DATA_MULTI
            } else {
                parse::DATA_SINGLE
            };
            h[10] = parse::PROTOCOL;
            let (_, want) = parse::header(&h).expect("a data header");
            assert_eq!(data_header(&h), want, "{h:02x?}");
        }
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

    /// One read's outcome, comparable: the recording, or the error's kind and message.
    fn outcome(r: Result<Recording, ReadError>) -> Result<Recording, String> {
        r.map_err(|e| format!("{:?} {e} {:?}", e.kind, e.help))
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(200))]

        /// Random valid streams of every mode, then damaged (bytes overwritten, a run cut
        /// out, junk put in, the end cut off): the fast path gives what the general path
        /// gives, recording or error, strict or not.
        #[test]
        fn the_fast_path_is_the_general_path_on_damaged_streams(
            sensors in 1usize..6,
            frames in 1usize..90,
            seed in proptest::prelude::any::<u64>(),
            mode in proptest::sample::select(vec![
                "position", "angles", "matrix", "position-angles", "position-matrix",
                "quaternion", "position-quaternion",
            ]),
            a in proptest::sample::select(vec!["format-high", "count-high"]),
            b in proptest::sample::select(vec!["0", "1"]),
            edits in proptest::collection::vec(
                (proptest::prelude::any::<proptest::sample::Index>(), proptest::prelude::any::<u8>()),
                0..4,
            ),
            cut_out in proptest::option::of((proptest::prelude::any::<proptest::sample::Index>(), 1usize..30)),
            junk in proptest::option::of((proptest::prelude::any::<proptest::sample::Index>(), proptest::collection::vec(proptest::prelude::any::<u8>(), 1..20))),
            cut in proptest::prelude::any::<proptest::sample::Index>(),
            strict in proptest::prelude::any::<bool>(),
        ) {
            let wopts = kokkaku_model::WriteOptions {
                params: [
                    ("mode".to_owned(), mode.to_owned()),
                    ("nibbles".to_owned(), a.to_owned()),
                    ("buttons".to_owned(), b.to_owned()),
                ]
                .into(),
                ..kokkaku_model::WriteOptions::default()
            };
            let mut rec = ascension_take(sensors, frames, seed);
            rec.sensors[0].valid[frames / 2] = false;
            let Ok(mut bytes) = crate::writer::write(&rec, &wopts) else {
                return Ok(());
            };
            for (at, v) in &edits {
                let i = at.index(bytes.len());
                bytes[i] = *v;
            }
            if let Some((at, n)) = cut_out {
                let i = at.index(bytes.len());
                bytes.drain(i..(i + n).min(bytes.len()));
            }
            if let Some((at, j)) = &junk {
                let i = at.index(bytes.len() + 1);
                bytes.splice(i..i, j.iter().copied());
            }
            let keep = cut.index(bytes.len() + 1).max(bytes.len() * 3 / 4);
            bytes.truncate(keep);
            let opts = ReadOptions { strict, ..ReadOptions::default() };
            let fast = outcome(read_with(&bytes, "t", &opts, true));
            let general = outcome(read_with(&bytes, "t", &opts, false));
            proptest::prop_assert_eq!(fast, general);
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(40))]

        /// Long takes whose body changes size after a random frame, in every positioned mode,
        /// with a dropout: the fast path, its first guess of the full scale and its second
        /// decoding where the whole take overturns it, gives what the general path gives.
        #[test]
        fn the_fast_path_is_the_general_path_on_takes_that_change_size(
            sensors in 3usize..7,
            frames in 65usize..260,
            seed in proptest::prelude::any::<u64>(),
            near in 0.2f64..2.0,
            far in 0.2f64..2.0,
            switch in 1usize..130,
            mode in proptest::sample::select(vec![
                "position", "position-angles", "position-matrix", "position-quaternion",
            ]),
        ) {
            let mut rec = sized_take(sensors, frames, seed, (near, far), switch);
            rec.sensors[0].valid[frames / 3] = false;
            let wopts = kokkaku_model::WriteOptions {
                params: [("mode".to_owned(), mode.to_owned())].into(),
                ..kokkaku_model::WriteOptions::default()
            };
            let Ok(bytes) = crate::writer::write(&rec, &wopts) else {
                return Ok(());
            };
            let opts = ReadOptions::default();
            let fast = outcome(read_with(&bytes, "t", &opts, true));
            let general = outcome(read_with(&bytes, "t", &opts, false));
            proptest::prop_assert_eq!(fast, general);
        }
    }
}
