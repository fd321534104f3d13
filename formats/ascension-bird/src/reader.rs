//! [`AscensionBirdReader`]: Bird protocol records to a [`Recording`] in the canonical frame.

use std::fmt::Write as _;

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
    read_with(input, origin, opts, true)
}

/// [`read`], with the fast path for clean streams allowed or not (the tests compare both).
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
    if let Some((mut recording, tail)) = read_clean(input, &det, &p, opts).filter(|_| fast) {
        let stream = parse::Stream {
            truncated_tail: tail,
            truncated_at: input.len() - tail,
            ..parse::Stream::default()
        };
        notes(&mut recording, &det, &stream, &p);
        return Ok(recording);
    }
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
            || {
                let n = mode.words();
                choose_scale(records.iter().zip(&frame_of).map(|(r, f)| {
                    let zero = r.words[..n].iter().all(|v| *v == 0);
                    let words = [r.words[0], r.words[1], r.words[2]];
                    ((!zero).then_some(words), r.address, *f)
                }))
            },
            |s| (s, Chosen::Param),
        )
    } else {
        (SCALES[0], Chosen::Param)
    };
    let mut slot = [usize::MAX; 128];
    let mut recording = recording_for(scale.0);
    for (i, a) in addresses.iter().enumerate() {
        slot[usize::from(*a)] = i;
        let mut s = Sensor::new(a.to_string(), frames, mode.has_orientation());
        s.valid.fill(false);
        if layout.button {
            s.status = Some(vec![0; frames]);
        }
        recording.sensors.push(s);
    }
    let m = TRACKER_MATRIX;
    let pos_scale = scale.0 / 32768.0 * LengthUnit::Inches.metres();
    for (r, f) in records.iter().zip(&frame_of) {
        let s = &mut recording.sensors[slot[usize::from(r.address & 0x7f)]];
        let f = *f as usize;
        let (pos, rot, valid) = decode(&r.words[..mode.words()], mode, p.inverse);
        s.positions[f] = m * pos * pos_scale;
        if let (Some(o), Some(q)) = (s.orientations.as_mut(), rot) {
            o[f] = rotate_quat(m, q);
        }
        s.valid[f] = valid;
        if let Some(st) = s.status.as_mut() {
            st[f] = r.button;
        }
    }
    describe(&mut recording, layout, scale, p.rate);
    Ok(recording)
}

/// `AxisConvention::TRACKER_Z_DOWN.matrix()` as a constant (a test holds them equal), so that
/// the compiler folds its ones and drops nothing else: the products by zero stay, and with
/// them the signs of zero the general product gives.
const TRACKER_MATRIX: DMat3 = DMat3::from_cols(
    DVec3::new(0.0, 0.0, 1.0),
    DVec3::new(-1.0, 0.0, 0.0),
    DVec3::new(0.0, -1.0, 0.0),
);

/// An empty recording in the Ascension transmitter frame at full scale `scale` inches.
fn recording_for(scale: f64) -> Recording {
    Recording::new(SourceFrame {
        unit: LengthUnit::Inches,
        axes: AxisConvention::TRACKER_Z_DOWN,
        declared: false,
        description: format!(
            "x forward, y right, z down, inches (Ascension transmitter frame, full scale {scale} in)"
        ),
    })
}

/// The metadata and the scale note every reading ends with.
fn describe(recording: &mut Recording, layout: Layout, scale: (f64, Chosen), rate: Option<f64>) {
    let mode = layout.mode;
    recording.frame_rate = rate;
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
}

/// The fast path for the common file, an undamaged stream of regular frames: no byte before
/// the first record, every phasing bit where the record length puts it and nowhere else, at
/// most a last record cut short, and (group mode) the same birds in the same order in every
/// frame. Decodes straight from the bytes into the sensors' arrays in one pass, with no
/// record list, no frame index per record and no pre-filled arrays; the pass also checks the
/// phasing bits and addresses and gathers the full-scale choice's statistics. Gives exactly
/// what the general path gives (a test compares them); `None` sends anything else to the
/// general path, which also reports the errors. Returns the recording and the bytes of a
/// cut-short last record.
fn read_clean(
    input: &[u8],
    det: &parse::Detection,
    p: &Params,
    opts: &ReadOptions,
) -> Option<(Recording, usize)> {
    let layout = det.layout;
    let len = layout.len();
    let n = input.len() / len;
    let tail = input.len() % len;
    if det.first != 0 || n == 0 || (tail > 0 && opts.strict) {
        return None;
    }
    // The cut-short tail starts with a phasing bit and has no other; the whole records'
    // bits and addresses are checked by the decoding pass.
    if tail > 0 {
        let t = &input[n * len..];
        if t[0] & 0x80 == 0 || t[1..].iter().any(|b| b & 0x80 != 0) {
            return None;
        }
    }
    let cycle = bird_cycle(input, layout);
    let birds = cycle.len();
    let frames = n.div_ceil(birds);
    if frames > opts.max_frames || birds > opts.max_sensors {
        return None;
    }
    let mode = layout.mode;
    let records = &input[..n * len];
    // Without a scale option the choice needs every frame, which the decoding pass gathers
    // as it goes: the positions are written at the scale the first batch of frames would
    // choose, and decoded again in the rare take whose whole choice differs.
    let choose = mode.has_position() && p.scale.is_none();
    let guess = match p.scale {
        _ if !mode.has_position() => (SCALES[0], Chosen::Param),
        Some(s) => (s, Chosen::Param),
        None => {
            let prefix = &records[..records.len().min(BATCH * len * birds)];
            pick_scale(match mode.words() {
                6 => clean_scale_stats::<6>(prefix, len, &cycle),
                7 => clean_scale_stats::<7>(prefix, len, &cycle),
                12 => clean_scale_stats::<12>(prefix, len, &cycle),
                _ => clean_scale_stats::<3>(prefix, len, &cycle),
            })
        }
    };
    // Sensors sorted by address; `slot[j]` is the sensor of the j-th bird of a frame.
    let mut order: Vec<usize> = (0..birds).collect();
    order.sort_by_key(|&j| cycle[j]);
    let mut slot = vec![0; birds];
    for (rank, &j) in order.iter().enumerate() {
        slot[j] = rank;
    }
    let fill = |scale: f64, stats: Option<&mut ScaleStats>| {
        let mut sensors: Vec<Sensor> = order
            .iter()
            .map(|&j| Sensor {
                name: cycle[j].to_string(),
                positions: Vec::with_capacity(frames),
                orientations: mode.has_orientation().then(|| Vec::with_capacity(frames)),
                valid: Vec::with_capacity(frames),
                status: layout.button.then(|| Vec::with_capacity(frames)),
            })
            .collect();
        let fill = Fill {
            layout,
            pos_scale: scale / 32768.0 * LengthUnit::Inches.metres(),
            inverse: p.inverse,
            cycle: &cycle,
        };
        // One loop per record length, so that the word decoding unrolls.
        let s = &mut sensors;
        let clean = match mode.words() {
            3 => fill.run::<3>(records, &slot, s, stats),
            4 => fill.run::<4>(records, &slot, s, stats),
            6 => fill.run::<6>(records, &slot, s, stats),
            7 => fill.run::<7>(records, &slot, s, stats),
            9 => fill.run::<9>(records, &slot, s, stats),
            _ => fill.run::<12>(records, &slot, s, stats),
        };
        clean.then_some(sensors)
    };
    let mut stats = ScaleStats::default();
    let mut sensors = fill(guess.0, choose.then_some(&mut stats))?;
    let scale = if choose {
        let chosen = pick_scale(stats);
        // The scales are the exact constants of SCALES.
        if chosen.0.to_bits() != guess.0.to_bits() {
            sensors = fill(chosen.0, None)?;
        }
        chosen
    } else {
        guess
    };
    // Birds missing from a last, incomplete frame: what the general path leaves there.
    for s in &mut sensors {
        s.positions.resize(frames, DVec3::ZERO);
        if let Some(o) = s.orientations.as_mut() {
            o.resize(frames, DQuat::IDENTITY);
        }
        s.valid.resize(frames, false);
        if let Some(st) = s.status.as_mut() {
            st.resize(frames, 0);
        }
    }
    let mut recording = recording_for(scale.0);
    recording.sensors = sensors;
    describe(&mut recording, layout, scale, p.rate);
    Some((recording, tail))
}

/// [`choose_scale`]'s statistics over the whole records of `W` words of a clean stream
/// (`cycle` the birds of every frame), straight from the bytes, a batch of frames at a time:
/// each frame's span of the non-zero records' position counts, the largest square norm, and
/// how many birds have a non-zero record. The fast path's first guess of the scale, from the
/// first batch of frames (the decoding pass gathers the whole take's).
fn clean_scale_stats<const W: usize>(records: &[u8], len: usize, cycle: &[u8]) -> ScaleStats {
    let mut stats = ScaleStats::default();
    let mut seen = vec![false; cycle.len()];
    let frame = len * cycle.len();
    let mut batch = Batch::<3>::default();
    let mut bounds = FrameBounds::default();
    let mut live = [0i16; BATCH];
    for chunk in records.chunks(BATCH * frame) {
        // The last frame may be incomplete: its birds have one record fewer.
        let frames = chunk.len().div_ceil(frame);
        for (j, seen) in seen.iter_mut().enumerate() {
            let Some(bytes) = chunk.get(j * len..) else {
                break;
            };
            let n = (bytes.len() / len).div_ceil(cycle.len()).min(frames);
            batch.start(n);
            for (f, r) in bytes.chunks(frame).take(n).enumerate() {
                // A zero record (every word's 14 bits zero) says nothing about the body.
                let (w, nonzero, _) = words_of::<W>(r);
                for (i, v) in w.into_iter().take(3).enumerate() {
                    batch.words[i][f] = v;
                }
                live[f] = -i16::from(nonzero);
            }
            *seen |= batch.add_bounds(&live, &mut bounds);
        }
        bounds.finish(frames, &mut stats.spans);
    }
    stats.max_square = bounds.top;
    let mut addresses = [false; 128];
    for (a, seen) in cycle.iter().zip(&seen) {
        addresses[usize::from(a & 0x7f)] |= *seen;
    }
    stats.birds = addresses.iter().filter(|b| **b).count();
    stats
}

/// The square norm of position counts, exact in 32 bits (at most 3 · 2³⁰).
#[inline]
fn square(q: [i16; 3]) -> u32 {
    q.iter()
        .map(|&v| (i32::from(v) * i32::from(v)).cast_unsigned())
        .sum()
}

/// The first `W` words of a record, whether any of them is non-zero, and whether its
/// phasing is right: [`lanes_of`] with each lane made its word ([`word_of_lane`]).
#[inline(always)]
#[allow(
    clippy::inline_always,
    reason = "the scale guess decodes a record per iteration; a call would cost more than the decoding"
)]
fn words_of<const W: usize>(r: &[u8]) -> ([i16; W], bool, u64) {
    let (lanes, nonzero, phasing) = lanes_of::<W>(r);
    (lanes.map(word_of_lane), nonzero, phasing)
}

/// A word's two bytes as a little-endian lane (`lsb | msb << 8`) to the word,
/// `(msb & 0x7f) << 9 | (lsb & 0x7f) << 2`: no carry crosses from one byte's bits to the
/// other's, so it is the same on 16-bit lanes of any width of register.
#[inline(always)]
#[allow(
    clippy::inline_always,
    reason = "a few bit operations the batch loops vectorise; a call would cost more"
)]
fn word_of_lane(lane: u16) -> i16 {
    (((lane & 0x7f00) << 1) | ((lane & 0x007f) << 2)).cast_signed()
}

/// The first `W` word lanes of a record (each word's bytes as `lsb | msb << 8`, for
/// [`word_of_lane`]), whether any word is non-zero, and whether its phasing is right (`0`;
/// other bits set where the first byte lacks its phasing bit or a later word byte has one),
/// from word-sized loads within the words' bytes: eight bytes (four words) at a time, the
/// last load overlapping the one before, or two overlapping four-byte loads for a 3-word
/// record; only the first load holds the first byte. The lanes are made words later, a
/// batch at a time in a loop that vectorises. A test holds [`words_of`] to [`parse::word`]
/// and to a byte-by-byte look at the bits.
#[inline(always)]
#[allow(
    clippy::inline_always,
    reason = "the clean-stream loops decode a record per iteration; a call would cost more than the decoding"
)]
fn lanes_of<const W: usize>(r: &[u8]) -> ([u16; W], bool, u64) {
    const HIGH: u64 = 0x8080_8080_8080_8080;
    let b = &r[..2 * W];
    let mut out = [0u16; W];
    let mut any = 0u64;
    let mut phasing = 0u64;
    if 2 * W >= 8 {
        for k in (0..W).step_by(4) {
            let at = (2 * k).min(2 * W - 8);
            let mut lanes = [0u8; 8];
            lanes.copy_from_slice(&b[at..at + 8]);
            let x = u64::from_le_bytes(lanes);
            any |= x;
            phasing |= (x & HIGH) ^ u64::from(at == 0) << 7;
            for (j, w) in out[at / 2..at / 2 + 4].iter_mut().enumerate() {
                *w = (x >> (16 * j)) as u16;
            }
        }
    } else {
        for at in [0, 2 * W - 4] {
            let mut lanes = [0u8; 4];
            lanes.copy_from_slice(&b[at..at + 4]);
            let x = u32::from_le_bytes(lanes);
            any |= u64::from(x);
            phasing |= u64::from((x & 0x8080_8080) ^ u32::from(at == 0) << 7);
            for (j, w) in out[at / 2..at / 2 + 2].iter_mut().enumerate() {
                *w = (x >> (16 * j)) as u16;
            }
        }
    }
    (out, any & 0x7f7f_7f7f_7f7f_7f7f != 0, phasing)
}

/// The birds of the first frame in stream order (until an address repeats; `[1]` without
/// group mode). Whether every frame has the same birds in the same order is for the
/// decoding pass ([`Fill::run`]) to check.
fn bird_cycle(input: &[u8], layout: Layout) -> Vec<u8> {
    if !layout.group {
        return vec![1];
    }
    let len = layout.len();
    let address_at = len - 1;
    let mut seen = [false; 128];
    input
        .chunks_exact(len)
        .map(|r| r[address_at] & 0x7f)
        .take_while(|a| !std::mem::replace(&mut seen[usize::from(*a)], true))
        .collect()
}

/// What the clean-stream pass needs, and the pass.
///
/// The records are taken a chunk of [`BATCH`] frames at a time, and within a chunk one bird
/// at a time: its words are decoded into a small array, and readkit's batch decoders append
/// each field with `Vec::extend` over an iterator of known length (one reservation, no
/// capacity check per sample, no intermediate struct per record). The values are those of
/// [`decode`] bit for bit (readkit's tests hold the batch decoders to the per-record ones).
/// The same pass checks what makes the stream clean (phasing bits, button bytes, the bird
/// cycle) and gathers the full-scale choice's statistics, so the input is read once.
struct Fill<'a> {
    layout: Layout,
    pos_scale: f64,
    inverse: bool,
    /// The birds' addresses in frame order ([`bird_cycle`]).
    cycle: &'a [u8],
}

impl Fill<'_> {
    /// Decodes the `records` (whole records of `W` words, frame after frame, the last frame
    /// perhaps incomplete) into `sensors` (reserved; `slot[j]` the sensor of the j-th bird),
    /// and with `stats` gathers [`choose_scale`]'s statistics. `false` when a record breaks
    /// the clean-stream rules (a phasing bit missing or out of place, a button byte with bit
    /// 7, an address out of the cycle): the general path must read the stream.
    fn run<const W: usize>(
        &self,
        records: &[u8],
        slot: &[usize],
        sensors: &mut [Sensor],
        mut stats: Option<&mut ScaleStats>,
    ) -> bool {
        let len = self.layout.len();
        let frame = len * slot.len();
        let whole = records.len() / frame * frame;
        let mut batch = Batch::<W>::default();
        let mut bounds = FrameBounds::default();
        let mut seen = vec![false; slot.len()];
        let want = stats.is_some();
        let mut bad = 0;
        for chunk in records[..whole].chunks(BATCH * frame) {
            let frames = chunk.len() / frame;
            for (j, &s) in slot.iter().enumerate() {
                let bytes = &chunk[j * len..];
                let live = self.bird(
                    bytes,
                    frame,
                    frames,
                    j,
                    &mut sensors[s],
                    &mut batch,
                    &mut bad,
                );
                if want {
                    seen[j] |= batch.add_bounds(&live, &mut bounds);
                }
            }
            if let Some(stats) = stats.as_deref_mut() {
                bounds.finish(frames, &mut stats.spans);
            }
        }
        // A last, incomplete frame: its birds get one sample each.
        let rest = &records[whole..];
        for (j, &s) in slot.iter().enumerate().take(rest.len() / len) {
            let bytes = &rest[j * len..];
            let live = self.bird(bytes, frame, 1, j, &mut sensors[s], &mut batch, &mut bad);
            if want {
                seen[j] |= batch.add_bounds(&live, &mut bounds);
            }
        }
        if let Some(stats) = stats {
            bounds.finish(1, &mut stats.spans);
            stats.max_square = bounds.top;
            stats.birds = seen.iter().filter(|b| **b).count();
        }
        bad == 0
    }

    /// Appends `frames` samples (at most [`BATCH`]) to `s`, the `j`-th bird of each frame,
    /// from the records at `bytes`, `stride` bytes apart (the first at the start of
    /// `bytes`), through `batch`. Sets bits of `bad` where a record breaks the clean-stream
    /// rules, and returns the records' live masks (non-zero records) for the statistics.
    #[inline(always)]
    #[allow(
        clippy::inline_always,
        clippy::too_many_arguments,
        reason = "inlined into each record length's loop so that the mode checks fold"
    )]
    fn bird<const W: usize>(
        &self,
        bytes: &[u8],
        stride: usize,
        frames: usize,
        j: usize,
        s: &mut Sensor,
        batch: &mut Batch<W>,
        bad: &mut u64,
    ) -> [i16; BATCH] {
        let layout = self.layout;
        let mode = layout.mode;
        let address = self.cycle[j];
        batch.start(frames);
        let frames = batch.len();
        let mut live = [0i16; BATCH];
        let mut buttons = [0u8; BATCH];
        // One record loop per layout of the trailing bytes, so that no record tests which
        // of them the layout has.
        let (l, b) = (&mut live, &mut buttons);
        *bad |= match (layout.button, layout.group) {
            (false, false) => load::<W, false, false>(bytes, stride, address, batch, l, b),
            (true, false) => load::<W, true, false>(bytes, stride, address, batch, l, b),
            (false, true) => load::<W, false, true>(bytes, stride, address, batch, l, b),
            (true, true) => load::<W, true, true>(bytes, stride, address, batch, l, b),
        };
        for w in &mut batch.words {
            for v in &mut w[..frames] {
                *v = word_of_lane(v.cast_unsigned());
            }
        }
        if mode.has_position() {
            batch.extend_positions(&mut s.positions, self.pos_scale);
        } else {
            // What the general path computes for a record without position words.
            let origin = TRACKER_MATRIX * DVec3::ZERO * self.pos_scale;
            s.positions.extend(std::iter::repeat_n(origin, frames));
        }
        let at = if mode.has_position() { 3 } else { 0 };
        let kind = match mode {
            Mode::Position => None,
            Mode::Angles | Mode::PositionAngles => Some(OrientationWords::Angles),
            Mode::Matrix | Mode::PositionMatrix => Some(OrientationWords::Matrix),
            Mode::Quaternion | Mode::PositionQuaternion => Some(OrientationWords::Quaternion),
        };
        if let (Some(kind), Some(o)) = (kind, s.orientations.as_mut()) {
            batch.extend_orientations(kind, o, at, self.inverse);
        }
        batch.extend_valid_live(&live, &mut s.valid);
        if let Some(st) = s.status.as_mut() {
            st.extend_from_slice(&buttons[..frames]);
        }
        live
    }
}

/// [`Fill::bird`]'s record loop for records of `W` words, with a button byte when `BUTTON`
/// and an address byte when `GROUP`: the batch's `batch.len()` records at `bytes`, `stride`
/// bytes apart, into `batch`'s words as lanes (for [`word_of_lane`]), their live masks and
/// button bytes. Returns bits set where a record breaks the clean-stream rules (its phasing,
/// bit 7 of its button byte, an address other than `address`).
#[inline(always)]
#[allow(
    clippy::inline_always,
    reason = "the loop's body is a few loads and stores per record; a call per batch is fine, but the layout's constants must fold"
)]
fn load<const W: usize, const BUTTON: bool, const GROUP: bool>(
    bytes: &[u8],
    stride: usize,
    address: u8,
    batch: &mut Batch<W>,
    live: &mut [i16; BATCH],
    buttons: &mut [u8; BATCH],
) -> u64 {
    let len = 2 * W + usize::from(BUTTON) + usize::from(GROUP);
    let mut wrong = 0u64;
    for f in 0..batch.len() {
        // Indexed rather than through `chunks`, whose bookkeeping cost more per record
        // than one bounds check.
        let r = &bytes[f * stride..f * stride + len];
        let (w, nonzero, phasing) = lanes_of::<W>(r);
        for (i, v) in w.into_iter().enumerate() {
            batch.words[i][f] = v.cast_signed();
        }
        live[f] = -i16::from(nonzero);
        wrong |= phasing;
        if BUTTON {
            buttons[f] = r[2 * W];
            wrong |= u64::from(r[2 * W] & 0x80);
        }
        if GROUP {
            wrong |= u64::from(r[len - 1] ^ address);
        }
    }
    wrong
}

/// A record's position (inches / full scale × 32768, i.e. counts), orientation (sensor to
/// transmitter) and validity. A record of zeros is Ascension's dropout.
#[inline(always)]
#[allow(
    clippy::inline_always,
    reason = "two call sites; the clean-stream loop needs it inlined to drop the mode match"
)]
fn decode(w: &[i16], mode: Mode, inverse: bool) -> (DVec3, Option<DQuat>, bool) {
    let zero = w.iter().all(|v| *v == 0);
    let c = |i: usize| f64::from(w[i]);
    let (pos, o) = if mode.has_position() {
        (DVec3::new(c(0), c(1), c(2)), 3)
    } else {
        (DVec3::ZERO, 0)
    };
    let mut valid = !zero;
    let rot = match mode {
        Mode::Position => None,
        Mode::Angles | Mode::PositionAngles => Some(angle_words(w, o)),
        Mode::Matrix | Mode::PositionMatrix => {
            let (q, usable) = matrix_words(w, o, inverse);
            valid &= usable;
            Some(q)
        }
        Mode::Quaternion | Mode::PositionQuaternion => {
            let (q, usable) = quaternion_words(w, o, inverse);
            valid &= usable;
            Some(q)
        }
    };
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
///
/// `records` gives each record's position words (`None` for a zero record), bird address and
/// frame.
fn choose_scale(records: impl Iterator<Item = (Option<[i16; 3]>, u8, u32)>) -> (f64, Chosen) {
    let mut stats = ScaleStats::default();
    let mut birds = [false; 128];
    let (mut lo, mut hi) = ([i32::MAX; 3], [i32::MIN; 3]);
    let mut current = u32::MAX;
    let mut count = 0;
    let span = |lo: [i32; 3], hi: [i32; 3]| (0..3).map(|k| hi[k] - lo[k]).fold(0, i32::max);
    for (words, address, f) in records {
        let Some(w) = words else {
            continue;
        };
        if f != current {
            if count > 1 {
                stats.spans.push(span(lo, hi));
            }
            (lo, hi, count, current) = ([i32::MAX; 3], [i32::MIN; 3], 0, f);
        }
        let p = [i32::from(w[0]), i32::from(w[1]), i32::from(w[2])];
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
        count += 1;
        stats.max_square = stats.max_square.max(u64::from(square(w)));
        birds[usize::from(address & 0x7f)] = true;
    }
    if count > 1 {
        stats.spans.push(span(lo, hi));
    }
    stats.birds = birds.iter().filter(|b| **b).count();
    pick_scale(stats)
}

/// What the full-scale choice needs of a take, in integer counts: each frame's span (the
/// largest extent over the axes of its non-zero records, for frames with two or more), the
/// largest integer square norm, and how many birds have a non-zero record.
#[derive(Default)]
struct ScaleStats {
    spans: Vec<i32>,
    max_square: u64,
    birds: usize,
}

/// [`choose_scale`] from the statistics. Exact in integer counts: the spans are differences
/// of integers, and the largest norm is the square root of the largest integer square norm
/// (the squares and their sum are exact in f64, and the square root is monotonic), so no
/// float work per record; the median is selected, not sorted for.
fn pick_scale(mut stats: ScaleStats) -> (f64, Chosen) {
    let max_norm = (stats.max_square as f64).sqrt();
    if stats.birds < 3 || stats.spans.is_empty() {
        return (SCALES[0], Chosen::Default);
    }
    let mid = stats.spans.len() / 2;
    let span = f64::from(*stats.spans.select_nth_unstable(mid).1);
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
            "resynchronised {} on the phasing bit, skipping {} bytes, the first at byte {}",
            if stream.resyncs == 1 {
                "once".to_owned()
            } else {
                format!("{} times", stream.resyncs)
            },
            stream.skipped,
            stream.first_skip.unwrap_or(0)
        ));
    }
    if stream.truncated_tail > 0 {
        recording.reader_notes.push(format!(
            "the last record is cut short at byte {}: {} bytes dropped",
            stream.truncated_at, stream.truncated_tail
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DMat3;
    use kokkaku_model::{EulerOrder, quat_from_euler_deg};
    use kokkaku_readkit::testing::{ascension_take, sized_take};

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
        assert!(!decode(&r.words[..6], Mode::PositionAngles, true).2);
        let mut r2 = r;
        r2.words[3] = 32764;
        let (_, q, valid) = decode(&r2.words[..7], Mode::PositionQuaternion, true);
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
        let (_, q, _) = decode(&rec.words[..9], Mode::Matrix, true);
        let x = q.unwrap() * DVec3::X;
        assert!((x - DVec3::Y).length() < 1e-3, "{x}");
    }

    #[test]
    fn the_constant_matrix_is_the_tracker_frame() {
        assert_eq!(TRACKER_MATRIX, AxisConvention::TRACKER_Z_DOWN.matrix());
    }

    /// A take of `n` sensors whose motion covers the angle range, with a zero record.

    #[test]
    fn the_clean_stream_path_reads_what_the_general_path_reads() {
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
            for (button, group, sensors) in
                [("0", "0", 1), ("1", "0", 1), ("0", "1", 4), ("1", "1", 5)]
            {
                let opts = WriteOptions {
                    params: [
                        ("mode".to_owned(), mode.to_owned()),
                        ("button".to_owned(), button.to_owned()),
                        ("group".to_owned(), group.to_owned()),
                    ]
                    .into(),
                    ..WriteOptions::default()
                };
                let rec = ascension_take(sensors, 40, 7 + k as u64);
                let Ok(mut bytes) = crate::writer::write(&rec, &opts) else {
                    continue;
                };
                // A dropout (zero record) in the middle, then whole, cut-short and
                // incomplete-frame variants.
                let len = bytes.len() / (40 * sensors);
                bytes[len * 3] = 0x80;
                for b in &mut bytes[len * 3 + 1..len * 4 - usize::from(group == "1")] {
                    *b = 0;
                }
                let read_opts = ReadOptions {
                    params: [("mode".to_owned(), mode.to_owned())].into(),
                    ..ReadOptions::default()
                };
                for cut in [0, len / 2, len + 1] {
                    let input = &bytes[..bytes.len() - cut];
                    let p = params(&read_opts, "t").expect("options");
                    let det = parse::detect(input, p.forced).expect("detects");
                    assert!(
                        read_clean(input, &det, &p, &read_opts).is_some(),
                        "{mode} {button} {group} cut {cut}: the fast path declined"
                    );
                    let fast = read_with(input, "t", &read_opts, true).expect("reads");
                    let general = read_with(input, "t", &read_opts, false).expect("reads");
                    assert_eq!(fast, general, "{mode} {button} {group} cut {cut}");
                    assert!(fast.sensors.iter().any(|s| s.valid.contains(&false)));
                    cases += 1;
                }
            }
        }
        assert!(cases >= 60, "{cases}");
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
                let clean = params(&opts, "f").ok().and_then(|p| {
                    let det = parse::detect(&bytes[..bytes.len().min(DETECT_LEN)], p.forced);
                    read_clean(bytes, &det.ok()?, &p, &opts)
                });
                fast_taken += usize::from(clean.is_some());
            }
        }
        assert!(files.len() >= 10, "{} files", files.len());
        assert!(fast_taken >= 6, "the fast path read {fast_taken} files");
    }

    /// A take whose first `BATCH` frames are a body `near` metres across and whose later
    /// frames are `far` across, so that the fast path's first guess of the full scale is not
    /// the whole take's choice.
    fn two_sized_take(near: f64, far: f64) -> Recording {
        sized_take(5, 300, 11, (near, far), BATCH)
    }

    #[test]
    fn a_first_guess_of_the_scale_that_the_whole_take_overturns_is_decoded_again() {
        use kokkaku_model::WriteOptions;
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
            let read_opts = ReadOptions {
                params: [("mode".to_owned(), mode.to_owned())].into(),
                ..ReadOptions::default()
            };
            let p = params(&read_opts, "t").expect("options");
            let det = parse::detect(&bytes, p.forced).expect("detects");
            // The guess from the first batch of frames, as `read_clean` makes it.
            let len = det.layout.len();
            let cycle = bird_cycle(&bytes, det.layout);
            let prefix = &bytes[..BATCH * len * cycle.len()];
            let guess = pick_scale(match det.layout.mode.words() {
                6 => clean_scale_stats::<6>(prefix, len, &cycle),
                7 => clean_scale_stats::<7>(prefix, len, &cycle),
                12 => clean_scale_stats::<12>(prefix, len, &cycle),
                _ => clean_scale_stats::<3>(prefix, len, &cycle),
            });
            let fast = read_with(&bytes, "t", &read_opts, true).expect("reads");
            let general = read_with(&bytes, "t", &read_opts, false).expect("reads");
            let chosen: f64 = general.metadata["full_scale_in"].parse().expect("a scale");
            assert_ne!(
                guess.0.to_bits(),
                chosen.to_bits(),
                "{mode}: the take does not overturn the guess"
            );
            assert!(read_clean(&bytes, &det, &p, &read_opts).is_some(), "{mode}");
            assert_eq!(fast, general, "{mode}");
        }
    }

    #[test]
    fn the_integer_scale_choice_is_the_float_one() {
        // The float statistics the integer ones replace, on random records of 3-8 birds at
        // every size class.
        let mut x = 0x1234_5678_9abc_def1u64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for case in 0..300 {
            let birds = 3 + (case % 6) as u8;
            let reach = [500i64, 4000, 12000, 32767][case % 4];
            let recs: Vec<(Option<[i16; 3]>, u8, u32)> = (0..200u32)
                .map(|i| {
                    let mut w = || (next() % (2 * reach.cast_unsigned() + 1)).cast_signed() - reach;
                    let p = [w() as i16, w() as i16, w() as i16];
                    let zero = next().is_multiple_of(17);
                    (
                        (!zero).then_some(p),
                        1 + (i % u32::from(birds)) as u8,
                        i / u32::from(birds),
                    )
                })
                .collect();
            let mut spans = Vec::new();
            let mut max_norm = 0.0f64;
            let (mut lo, mut hi) = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN));
            let (mut current, mut count) = (u32::MAX, 0);
            for (w, _, f) in &recs {
                let Some(w) = w else { continue };
                if *f != current {
                    if count > 1 {
                        spans.push((hi - lo).max_element());
                    }
                    (lo, hi, count, current) =
                        (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN), 0, *f);
                }
                let p = DVec3::new(f64::from(w[0]), f64::from(w[1]), f64::from(w[2]));
                lo = lo.min(p);
                hi = hi.max(p);
                count += 1;
                max_norm = max_norm.max(p.length());
            }
            if count > 1 {
                spans.push((hi - lo).max_element());
            }
            spans.sort_by(f64::total_cmp);
            let span = spans[spans.len() / 2];
            let metres = |scale: f64, counts: f64| counts * scale / 32768.0 * 0.0254;
            let mut best: Option<(f64, f64)> = None;
            for s in SCALES {
                let far = if metres(s, max_norm) > 3.0 { 0.3 } else { 0.0 };
                let score = (metres(s, span) / 1.7).ln().abs() + far;
                if best.is_none_or(|(_, b)| score < b) {
                    best = Some((s, score));
                }
            }
            let want = match best {
                Some((s, score)) if score < 1.0 => (s, Chosen::Plausible(metres(s, span))),
                _ => (SCALES[0], Chosen::Default),
            };
            assert_eq!(choose_scale(recs.into_iter()), want, "case {case}");
        }
    }

    #[test]
    fn record_words_are_the_grammars_words() {
        fn check<const W: usize>(r: &[u8]) {
            let (w, nonzero, phasing) = words_of::<W>(r);
            let want: Vec<i16> = r[..2 * W]
                .chunks(2)
                .map(|p| parse::word(p[0], p[1]))
                .collect();
            assert_eq!(w.to_vec(), want, "{r:02x?}");
            assert_eq!(nonzero, want.iter().any(|v| *v != 0), "{r:02x?}");
            let right = r[0] & 0x80 != 0 && r[1..2 * W].iter().all(|b| b & 0x80 == 0);
            assert_eq!(phasing == 0, right, "{r:02x?}");
        }
        let mut x = 0x2545_f491_4f6c_dd1du64;
        for case in 0..5000 {
            let r: Vec<u8> = (0..24)
                .map(|i| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    // Zero words now and then, the phasing bit on the first byte, and now
                    // and then a stray one elsewhere.
                    let b = if (x >> 20).is_multiple_of(5) {
                        0
                    } else {
                        (x >> 32) as u8 & 0x7f
                    };
                    let stray = i > 0 && (x >> 40).is_multiple_of(37);
                    if (i == 0 && case % 2 == 0) || stray {
                        b | 0x80
                    } else {
                        b
                    }
                })
                .collect();
            check::<3>(&r);
            check::<4>(&r);
            check::<6>(&r);
            check::<7>(&r);
            check::<9>(&r);
            check::<12>(&r);
            check::<3>(&[0x80, 0, 0, 0, 0, 0]);
        }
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
            a in proptest::sample::select(vec!["0", "1"]),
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
                    ("button".to_owned(), a.to_owned()),
                    ("group".to_owned(), b.to_owned()),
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
