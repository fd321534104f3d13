//! Per-frame sensor poses ready for writing: gaps filled, turned so that the labelled up is
//! `+y`, and number formatting shared by every writer.

use glam::{DQuat, DVec3};
use kokkaku_model::{Recording, SensorPose, SignedAxis};

/// Every sensor's pose at every frame, in the output frame (y up, metres).
#[derive(Clone, Debug)]
pub struct Poses {
    /// `poses[sensor][frame]`.
    pub poses: Vec<Vec<SensorPose>>,
    /// Frames.
    pub frames: usize,
}

/// The rotation taking the labelled up axis to `+y` (identity for `+y`).
pub fn up_rotation(up: SignedAxis) -> DQuat {
    DQuat::from_rotation_arc(up.unit(), DVec3::Y)
}

impl Poses {
    /// The poses of a recording, turned by [`up_rotation`]. A dropout sample takes the nearest
    /// valid sample before it (after it at the start), so that every frame can be written; a
    /// sensor with no valid sample at all keeps what the file had. Positions-only sensors get
    /// the identity rotation.
    pub fn new(recording: &Recording, up: SignedAxis) -> Self {
        let u = up_rotation(up);
        let frames = recording.frame_count();
        let poses = recording
            .sensors
            .iter()
            .map(|s| {
                let raw = |t: usize| {
                    let q = s
                        .orientations
                        .as_ref()
                        .map_or(DQuat::IDENTITY, |o| o[t].normalize());
                    ((u * q).normalize(), u * s.positions[t])
                };
                let mut out: Vec<SensorPose> = Vec::with_capacity(frames);
                let first_valid = s.valid.iter().position(|v| *v);
                for t in 0..frames {
                    let pick = if s.valid[t] {
                        t
                    } else if t > 0 && first_valid.is_some_and(|f| f < t) {
                        // The previous frame already holds the last valid sample.
                        out.push(out[t - 1]);
                        continue;
                    } else {
                        first_valid.unwrap_or(t)
                    };
                    out.push(raw(pick));
                }
                out
            })
            .collect();
        Poses { poses, frames }
    }

    /// The pose of `sensor` at `frame`.
    pub fn at(&self, sensor: usize, frame: usize) -> SensorPose {
        self.poses[sensor][frame]
    }
}

/// Frames whose rotations and angles the BVH writer computes together, a stage at a time
/// over [`Lanes`].
pub(crate) const BLOCK: usize = 32;

/// Quaternions (or vectors, `w` unused) of [`BLOCK`] frames, one array per component: loops
/// over them are what the compiler vectorises.
#[derive(Clone, Copy)]
pub(crate) struct Lanes {
    pub(crate) x: [f64; BLOCK],
    pub(crate) y: [f64; BLOCK],
    pub(crate) z: [f64; BLOCK],
    pub(crate) w: [f64; BLOCK],
}

impl Lanes {
    pub(crate) const IDENTITY: Lanes = Lanes {
        x: [0.0; BLOCK],
        y: [0.0; BLOCK],
        z: [0.0; BLOCK],
        w: [1.0; BLOCK],
    };

    /// Lane `i` as a quaternion.
    pub(crate) fn get(&self, i: usize) -> DQuat {
        DQuat::from_xyzw(self.x[i], self.y[i], self.z[i], self.w[i])
    }

    /// Sets lane `i`.
    pub(crate) fn set(&mut self, i: usize, q: DQuat) {
        (self.x[i], self.y[i], self.z[i], self.w[i]) = (q.x, q.y, q.z, q.w);
    }
}

/// The poses [`Poses`] holds, computed frame by frame instead of stored: the BVH writer needs
/// each frame once, in order, and a stored take is megabytes of fresh memory per file.
pub(crate) struct PoseStream<'a> {
    recording: &'a Recording,
    u: DQuat,
    /// `u` is the identity (the labelled up is `+y`, as in nearly every take).
    identity: bool,
    first_valid: Vec<Option<usize>>,
    /// Every sensor's pose at the frame last returned.
    current: Vec<SensorPose>,
    /// The frame [`next`](Self::next) returns.
    t: usize,
    frames: usize,
}

impl<'a> PoseStream<'a> {
    pub(crate) fn new(recording: &'a Recording, up: SignedAxis) -> Self {
        let u = up_rotation(up);
        PoseStream {
            recording,
            u,
            identity: u.to_array().map(f64::to_bits)
                == DQuat::IDENTITY.to_array().map(f64::to_bits),
            first_valid: recording
                .sensors
                .iter()
                .map(|s| s.valid.iter().position(|v| *v))
                .collect(),
            current: vec![(DQuat::IDENTITY, DVec3::ZERO); recording.sensors.len()],
            t: 0,
            frames: recording.frame_count(),
        }
    }

    /// Frames of the take.
    pub(crate) fn frames(&self) -> usize {
        self.frames
    }

    /// Sample `t` of `sensor` as [`Poses::new`] turns it.
    ///
    /// Turning by the identity is skipped where it changes no bit: glam's products with
    /// `(0, 0, 0, 1)` add only signed zeros to each component (`1·x + 0·w + 0·z − 0·y`), which
    /// leave a finite nonzero component as it is; a zero component (whose sign the zeros could
    /// flip), or anything not finite, goes through the product.
    pub(crate) fn raw(&self, sensor: usize, t: usize) -> SensorPose {
        let s = &self.recording.sensors[sensor];
        let q = s
            .orientations
            .as_ref()
            .map_or(DQuat::IDENTITY, |o| o[t].normalize());
        let p = s.positions[t];
        let turned_q = if self.identity && nonzero_finite(&q.to_array()) {
            q
        } else {
            self.u * q
        };
        let turned_p = if self.identity && nonzero_finite(&p.to_array()) {
            p
        } else {
            self.u * p
        };
        (turned_q.normalize(), turned_p)
    }

    /// The sample [`at`](Self::at) reads for each of the frames `t0..t0 + picks.len()` of
    /// `sensor`, into `picks`, with `last` the sensor's last valid frame before `t0` (updated):
    /// the frame itself when valid, else the last valid one before it, else the first valid
    /// one, else the frame (a sensor never valid keeps what the file had).
    pub(crate) fn picks(
        &self,
        sensor: usize,
        t0: usize,
        last: &mut Option<usize>,
        picks: &mut [usize],
    ) {
        let valid = &self.recording.sensors[sensor].valid[t0..t0 + picks.len()];
        let first = self.first_valid[sensor];
        for (i, (pick, &v)) in picks.iter_mut().zip(valid).enumerate() {
            let t = t0 + i;
            if v {
                *last = Some(t);
            }
            *pick = last.or(first).unwrap_or(t);
        }
    }

    /// The orientations [`raw`](Self::raw) gives for `sensor` at the samples `picks`, a
    /// component per array (the first `picks.len()` lanes of `q`; the others hold anything): the same operations in the same order, run over all the samples
    /// stage by stage so that the compiler vectorises them (each lane's result is the scalar
    /// one to the bit: IEEE operations do not depend on their neighbours). The identity turn
    /// is skipped per sample exactly where `raw` skips it.
    pub(crate) fn orientations(&self, sensor: usize, picks: &[usize], q: &mut Lanes) {
        let n = picks.len();
        let (qx, qy, qz, qw) = (&mut q.x[..n], &mut q.y[..n], &mut q.z[..n], &mut q.w[..n]);
        if let Some(o) = self.recording.sensors[sensor].orientations.as_ref() {
            for (i, &pick) in picks.iter().enumerate() {
                let r = o[pick];
                (qx[i], qy[i], qz[i], qw[i]) = (r.x, r.y, r.z, r.w);
            }
        } else {
            qx.fill(0.0);
            qy.fill(0.0);
            qz.fill(0.0);
            qw.fill(1.0);
        }
        let (ux, uy, uz, uw) = (self.u.x, self.u.y, self.u.z, self.u.w);
        let identity = self.identity;
        // Every lane, the ones past `n` too (whatever they hold, only floats are computed):
        // a loop of a constant count over whole arrays has no bounds checks to stop the
        // vectorisation.
        let (qx, qy, qz, qw) = (&mut q.x, &mut q.y, &mut q.z, &mut q.w);
        // The samples normalised, and whether the identity turn can be skipped for every
        // lane, the usual case: then the turn is not computed at all.
        let mut skip_all = identity;
        for i in 0..BLOCK {
            let (x, y, z, w) = normalize4(qx[i], qy[i], qz[i], qw[i]);
            (qx[i], qy[i], qz[i], qw[i]) = (x, y, z, w);
            skip_all &= nonzero_finite4(x, y, z, w);
        }
        if skip_all {
            for i in 0..BLOCK {
                (qx[i], qy[i], qz[i], qw[i]) = normalize4(qx[i], qy[i], qz[i], qw[i]);
            }
            return;
        }
        for i in 0..BLOCK {
            let (x, y, z, w) = (qx[i], qy[i], qz[i], qw[i]);
            let turned = mul4((ux, uy, uz, uw), (x, y, z, w));
            let keep = identity & nonzero_finite4(x, y, z, w);
            let (x, y, z, w) = normalize4(
                if keep { x } else { turned.0 },
                if keep { y } else { turned.1 },
                if keep { z } else { turned.2 },
                if keep { w } else { turned.3 },
            );
            (qx[i], qy[i], qz[i], qw[i]) = (x, y, z, w);
        }
    }

    /// `Poses::new(..).at(sensor, t)`, for any frame: a dropout holds the last valid sample
    /// before it (the first valid one at the start).
    pub(crate) fn at(&self, sensor: usize, t: usize) -> SensorPose {
        let valid = &self.recording.sensors[sensor].valid;
        let pick = if valid[t] {
            t
        } else {
            valid[..t]
                .iter()
                .rposition(|v| *v)
                .or(self.first_valid[sensor])
                .unwrap_or(t)
        };
        self.raw(sensor, pick)
    }

    /// Every sensor's pose at the next frame (0, 1, 2, …; `None` after the last), the same
    /// values as [`at`](Self::at).
    pub(crate) fn next(&mut self) -> Option<&[SensorPose]> {
        let t = self.t;
        if t >= self.frames {
            return None;
        }
        for i in 0..self.current.len() {
            let valid = self.recording.sensors[i].valid[t];
            let first = self.first_valid[i];
            if valid {
                self.current[i] = self.raw(i, t);
            } else if t > 0 && first.is_some_and(|f| f < t) {
                // The previous frame holds the last valid sample: keep it.
            } else {
                self.current[i] = self.raw(i, first.unwrap_or(t));
            }
        }
        self.t += 1;
        Some(&self.current)
    }
}

/// `DQuat::normalize` on components: `q · (1 / √(x² + y² + z² + w²))`, summed in glam's order.
#[inline]
pub(crate) fn normalize4(x: f64, y: f64, z: f64, w: f64) -> (f64, f64, f64, f64) {
    let r = 1.0 / (x * x + y * y + z * z + w * w).sqrt();
    (x * r, y * r, z * r, w * r)
}

/// `a * b` of `DQuat`s (glam's `mul_quat`, the same expressions) on `(x, y, z, w)` components.
#[inline]
pub(crate) fn mul4(
    (x0, y0, z0, w0): (f64, f64, f64, f64),
    (x1, y1, z1, w1): (f64, f64, f64, f64),
) -> (f64, f64, f64, f64) {
    (
        w0 * x1 + x0 * w1 + y0 * z1 - z0 * y1,
        w0 * y1 - x0 * z1 + y0 * w1 + z0 * x1,
        w0 * z1 + x0 * y1 - y0 * x1 + z0 * w1,
        w0 * w1 - x0 * x1 - y0 * y1 - z0 * z1,
    )
}

/// [`nonzero_finite`] of four components by comparisons, which vectorise (the same answer: a
/// NaN fails `<`, a zero of either sign fails `!=`).
#[inline]
#[expect(
    clippy::needless_bitwise_bool,
    reason = "`&` of booleans is branch-free, so the loops vectorise"
)]
fn nonzero_finite4(x: f64, y: f64, z: f64, w: f64) -> bool {
    (x != 0.0)
        & (y != 0.0)
        & (z != 0.0)
        & (w != 0.0)
        & (x.abs() < f64::INFINITY)
        & (y.abs() < f64::INFINITY)
        & (z.abs() < f64::INFINITY)
        & (w.abs() < f64::INFINITY)
}

/// Every component finite and not zero.
#[inline]
fn nonzero_finite(v: &[f64]) -> bool {
    // On the magnitude's bits: `m − 1` wraps for a zero and is at least `∞ − 1` for an
    // infinity or NaN, one subtraction and compare per component, no branch.
    const INF: u64 = 0x7ff0_0000_0000_0000;
    v.iter().fold(true, |ok, x| {
        ok & ((x.to_bits() & !(1 << 63)).wrapping_sub(1) < INF - 1)
    })
}

/// `x` with `decimals` decimals, never `-0`: deterministic text for every writer.
///
/// ```
/// assert_eq!(kokkaku_export::fmt_num(-0.00001, 3), "0.000");
/// assert_eq!(kokkaku_export::fmt_num(1.23456, 2), "1.23");
/// ```
pub fn fmt_num(x: f64, decimals: usize) -> String {
    let mut s = String::new();
    push_num(&mut s, x, decimals);
    s
}

/// Appends `x` with `decimals` decimals to `out`, never `-0`, without allocating: the motion
/// sections of BVH and CSV are millions of numbers.
///
/// The text is exactly what `format!("{x:.decimals$}")` gives (the correctly rounded
/// decimal, ties to even), minus the sign of a negative zero; `fixed` computes it with
/// integer arithmetic for the numbers motion files hold, the standard formatter the rest.
///
/// ```
/// let mut s = String::from("x=");
/// kokkaku_export::push_num(&mut s, -0.00001, 3);
/// assert_eq!(s, "x=0.000");
/// ```
pub fn push_num(out: &mut String, x: f64, decimals: usize) {
    use std::fmt::Write as _;
    let mut buf = [0u8; FIXED_MAX];
    if let Some(start) = fixed(x, decimals, &mut buf) {
        // Only ASCII digits, '-' and '.' were written.
        out.push_str(std::str::from_utf8(&buf[start..]).unwrap_or_default());
        return;
    }
    let start = out.len();
    let _ = write!(out, "{x:.decimals$}");
    if out.as_bytes().get(start) == Some(&b'-')
        && out.as_bytes()[start + 1..]
            .iter()
            .all(|b| *b == b'0' || *b == b'.')
    {
        out.remove(start);
    }
}

/// Bytes [`MotionText::line6`] may touch past the end of a number's text in its scratch
/// buffer: its fast path writes a number and the space after it straight into a window this
/// long, whatever the number's length (at most 19 bytes: sign, 10 integer digits, then the
/// point and 6 decimals as one eight-byte store, whose last byte the space overwrites), so
/// that no number checks its length twice.
const WINDOW: usize = 24;

/// Text built of many short numbers: each chunk of a line's numbers is written with plain
/// stores into a scratch buffer on the stack, kept longer than any chunk's text, then
/// appended to the text in one copy. So no number checks room or capacity, or calls a
/// `memcpy` of its own (the BVH motion section is 200,000 numbers a take), and the text is
/// never zeroed in advance (a take's is megabytes).
pub(crate) struct MotionText {
    buf: Vec<u8>,
    /// Zeroed once, not per line.
    scratch: [u8; SCRATCH],
}

/// Bytes of [`MotionText`]'s scratch buffer: [`LINE_CHUNK`] numbers of at most 19 bytes each
/// (see [`WINDOW`]) and the window past the last.
const SCRATCH: usize = LINE_CHUNK * 19 + WINDOW;

impl MotionText {
    /// Text starting with `head`, with room for about `expected` more bytes.
    pub(crate) fn new(head: Vec<u8>, expected: usize) -> Self {
        let mut buf = head;
        buf.reserve(expected);
        MotionText {
            buf,
            scratch: [0; SCRATCH],
        }
    }

    /// Appends one line: `values` with 6 decimals (the text of [`push_num`]), separated by
    /// spaces, and a newline.
    ///
    /// In two passes over up to [`LINE_CHUNK`] numbers at a time: first the floating-point
    /// part, [`millionths_by_float`], for all of them (each number's millionths and whether
    /// the float rounding is sure), a loop without branches that vectorises; then the digits,
    /// number by number, each followed by a space (the line's last one is turned into the
    /// newline).
    pub(crate) fn line6(&mut self, values: &[f64]) {
        if values.is_empty() {
            self.buf.push(b'\n');
            return;
        }
        let scratch = &mut self.scratch;
        for chunk in values.chunks(LINE_CHUNK) {
            let mut millionths = [0u64; LINE_CHUNK];
            let mut sure = [false; LINE_CHUNK];
            for ((x, n), ok) in chunk.iter().zip(&mut millionths).zip(&mut sure) {
                (*n, *ok) = millionths_by_float(*x);
            }
            let mut len = 0;
            for ((&x, &n), &ok) in chunk.iter().zip(&millionths).zip(&sure) {
                // Always there: a chunk's numbers take at most `SCRATCH − WINDOW` bytes.
                if let Some(window) = scratch.get_mut(len..len + WINDOW)
                    && let Ok(window) = <&mut [u8; WINDOW]>::try_from(window)
                {
                    let n = if ok { Some(n) } else { exact_millionths(x) };
                    if let Some(n) = n {
                        let k = digits6(n, x.is_sign_negative(), window);
                        window[k] = b' ';
                        len += k + 1;
                        continue;
                    }
                }
                // Out of the fast range: what is in the scratch buffer first, then the
                // standard formatter's text.
                self.buf.extend_from_slice(&scratch[..len]);
                len = 0;
                num6_slow(&mut self.buf, x);
            }
            self.buf.extend_from_slice(&scratch[..len]);
        }
        if let Some(last) = self.buf.last_mut() {
            *last = b'\n';
        }
    }

    /// The text.
    pub(crate) fn into_bytes(self) -> Vec<u8> {
        self.buf
    }
}

/// Appends `x` with 6 decimals by [`push_num`], and a space: the numbers outside the fast
/// range of [`MotionText::line6`].
#[cold]
fn num6_slow(buf: &mut Vec<u8>, x: f64) {
    let mut s = String::new();
    push_num(&mut s, x, 6);
    buf.extend_from_slice(s.as_bytes());
    buf.push(b' ');
}

/// Numbers [`MotionText::line6`] takes through its float pass at a time (a BVH line's 48
/// channels).
const LINE_CHUNK: usize = 48;

/// `x` with 6 decimals (the text of [`push_num`]) from the start of `out` when `|x| < 2³¹`:
/// returns the length, or `None` (NaN, infinities, huge numbers: the standard formatter's).
#[inline]
fn fast6(x: f64, out: &mut [u8; WINDOW]) -> Option<usize> {
    let (n, sure) = millionths_by_float(x);
    let n = if sure { n } else { exact_millionths(x)? };
    Some(digits6(n, x.is_sign_negative(), out))
}

/// Bytes of a [`Row`]'s buffer.
const ROW: usize = 8 * 19 + WINDOW;

/// A run of short cells (numbers with 6 decimals, separators) written with plain stores into
/// a buffer on the stack and appended to the text in one copy: the labelled CSV's rows are
/// seven numbers each, and appending each number's bytes, checked as UTF-8, was most of the
/// writer's time.
pub(crate) struct Row {
    buf: [u8; ROW],
    len: usize,
}

impl Row {
    pub(crate) fn new() -> Self {
        Row {
            buf: [0; ROW],
            len: 0,
        }
    }

    /// Appends `x` with 6 decimals, the text of [`push_num`]; `out` takes what the buffer
    /// holds when it is full or `x` is outside the fast range.
    pub(crate) fn num6(&mut self, x: f64, out: &mut Vec<u8>) {
        if self.len + WINDOW > ROW {
            self.flush(out);
        }
        if let Some(window) = self.buf.get_mut(self.len..self.len + WINDOW)
            && let Ok(window) = <&mut [u8; WINDOW]>::try_from(window)
            && let Some(k) = fast6(x, window)
        {
            self.len += k;
            return;
        }
        self.flush(out);
        let mut s = String::new();
        push_num(&mut s, x, 6);
        out.extend_from_slice(s.as_bytes());
    }

    /// Appends one byte.
    pub(crate) fn byte(&mut self, b: u8, out: &mut Vec<u8>) {
        if self.len == ROW {
            self.flush(out);
        }
        if let Some(slot) = self.buf.get_mut(self.len) {
            *slot = b;
            self.len += 1;
        }
    }

    /// Appends what the buffer holds to `out`, and empties it.
    pub(crate) fn flush(&mut self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.buf[..self.len]);
        self.len = 0;
    }
}

/// Appends the decimal digits of `v` to `out`.
pub(crate) fn push_uint(out: &mut Vec<u8>, mut v: usize) {
    let mut digits = [0u8; 20];
    let mut i = digits.len();
    loop {
        i -= 1;
        digits[i] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    out.extend_from_slice(&digits[i..]);
}

/// `|x|·10⁶` rounded to an integer in floating point, and whether that is surely the exact
/// product's rounding (half to even, as in [`fixed`]) with `|x| < 2³¹`; without a branch, so
/// that a loop of it vectorises.
///
/// `y = |x|·10⁶` rounded is within `|y|·2⁻⁵³` of the exact product, so when `y` is further
/// than that from the midpoint between two integers, the integer nearest `y` (`+ 2⁵² − 2⁵²`
/// rounds to it) is the nearest to the exact product too. Only a number within about 10⁻⁷
/// of a tie at the sixth decimal (and every exact tie) is not sure, and takes the exact
/// integer arithmetic of [`exact6`]; [`digits6`] then writes the millionths.
#[inline]
fn millionths_by_float(x: f64) -> (u64, bool) {
    /// 2⁵²: below it, `a + 2⁵² − 2⁵²` is `a` rounded to an integer, ties to even.
    const ROUND: f64 = 4_503_599_627_370_496.0;
    let a = x.abs();
    // |y| < 2³¹·10⁶ < 2⁵¹ when it counts: the rounding trick and the conversion are exact.
    let y = a * 1e6;
    let shifted = y + ROUND;
    let r = shifted - ROUND;
    // y − r is exact (r is y's nearest integer); y·2⁻⁵⁰ is four times the product's error.
    // NaN fails the range test.
    let sure = (a < 2_147_483_648.0) & ((y - r).abs() < 0.5 - y * (1.0 / 1_125_899_906_842_624.0));
    // 2⁵² + r: its fraction bits are r (meaningless when not sure).
    (shifted.to_bits().wrapping_sub(ROUND.to_bits()), sure)
}

/// [`exact6`] of `|x|` within its range (|x| < 2³¹, not NaN), else `None`.
#[cold]
fn exact_millionths(x: f64) -> Option<u64> {
    let a = x.abs();
    (a < 2_147_483_648.0).then(|| exact6(a))
}

/// Millionths `n` (below 2³¹·10⁶) as the six-decimal text of a number of sign `negative`,
/// from the start of `out`; returns the length. What the general formatter leaves to run time
/// is fixed: the decimals are two digit triples stored with the point in one eight-byte
/// word, an integer part under 1000 (every angle and most positions) is one table word
/// holding its digits without leading zeros and their count, and the sign is always written
/// and overwritten by the first digit when there is none (no `-0`: `n = 0` has no sign).
#[inline]
fn digits6(n: u64, negative: bool, out: &mut [u8; WINDOW]) -> usize {
    const POW: u64 = 1_000_000;
    let int = (n / POW) as u32;
    let frac = (n % POW) as u32;
    let sign = usize::from(negative && n != 0);
    out[0] = b'-';
    let digits = if int < 1000 {
        // The digits in the low three bytes (the fourth, their count, is overwritten by the
        // point).
        let word = TRIMMED[int as usize];
        out[sign..sign + 4].copy_from_slice(&word.to_le_bytes());
        (word >> 24) as usize
    } else {
        let d = int.ilog10() as usize + 1;
        let mut i = sign + d;
        let mut v = int;
        while v >= 100 {
            let pair = (v % 100) as usize * 2;
            v /= 100;
            i -= 2;
            out[i..i + 2].copy_from_slice(&PAIRS[pair..pair + 2]);
        }
        if v >= 10 {
            let pair = v as usize * 2;
            out[i - 2..i].copy_from_slice(&PAIRS[pair..pair + 2]);
        } else {
            out[i - 1] = b'0' + v as u8;
        }
        d
    };
    let p = sign + digits;
    // The point and the six decimals in one store (its eighth byte lies past the number, for
    // the next one to overwrite).
    let low = u64::from(b'.')
        | u64::from(TRIPLES[(frac / 1000) as usize]) << 8
        | u64::from(TRIPLES[(frac % 1000) as usize]) << 32;
    out[p..p + 8].copy_from_slice(&low.to_le_bytes());
    p + 7
}

/// `a·10⁶` rounded half to even, exactly, for `0 ≤ a < 2³¹`: `a = m·2^−shift`, so the
/// product is the integer `m·10⁶` shifted right, and the bits shifted out round it (`+ half −
/// 1 + odd` carries into the result exactly when they are above half, or half and the result
/// is odd).
#[cold]
fn exact6(a: f64) -> u64 {
    let bits = a.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as u32;
    if biased < 1023 - 21 {
        // a < 2⁻²¹ < 0.5·10⁻⁶ (zeros and subnormals too): rounds to zero.
        return 0;
    }
    let m = (bits & ((1u64 << 52) - 1)) | (1u64 << 52);
    // shift in 22..=73 for 2⁻²¹ ≤ a < 2³¹; the product is below 2⁷³.
    let shift = 1075 - biased;
    let product = u128::from(m) * 1_000_000;
    let odd = (product >> shift) & 1;
    let half = 1u128 << (shift - 1);
    // Below 2³¹·10⁶ + 1 < 2⁵¹.
    ((product + half - 1 + odd) >> shift) as u64
}

/// Room for the longest [`fixed`] text: sign, 10 integer digits, point, 9 decimals.
const FIXED_MAX: usize = 24;

/// Two ASCII digits for each of 0..100.
const PAIRS: &[u8; 200] = b"0001020304050607080910111213141516171819\
2021222324252627282930313233343536373839\
4041424344454647484950515253545556575859\
6061626364656667686970717273747576777879\
8081828384858687888990919293949596979899";

/// The three ASCII digits of each of 0..1000, zero-padded, as the low three bytes of a
/// little-endian word (the fourth is zero).
const TRIPLES: [u32; 1000] = {
    let mut t = [0u32; 1000];
    let mut i = 0;
    while i < 1000 {
        let (h, d, u) = ((i / 100) as u32, (i / 10 % 10) as u32, (i % 10) as u32);
        t[i] = (b'0' as u32 + h) | (b'0' as u32 + d) << 8 | (b'0' as u32 + u) << 16;
        i += 1;
    }
    t
};

/// Each of 0..1000 in ASCII without leading zeros, in the low bytes of a little-endian word,
/// and its number of digits in the high byte.
const TRIMMED: [u32; 1000] = {
    let mut t = [0u32; 1000];
    let mut i = 0;
    while i < 1000 {
        let d = if i >= 100 {
            3
        } else if i >= 10 {
            2
        } else {
            1
        };
        t[i] = TRIPLES[i] >> ((3 - d) * 8) | (d as u32) << 24;
        i += 1;
    }
    t
};

/// Powers of ten up to 10⁹.
const POW10: [u64; 10] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
    1_000_000_000,
];

/// `x` with `decimals` decimals at the end of `buf`, returning where the text starts, or
/// `None` outside the fast range (not finite, |x| ≥ 2³², more than 9 decimals) where the
/// standard formatter is used.
///
/// Exact: `x = m·2^e` with `m < 2⁵³`, so `x·10^d = m·10^d·2^e` is an integer below 2⁸³
/// shifted right by `−e` bits; the bits shifted out decide the rounding (above half up, a tie
/// to the even neighbour, as the standard formatter does). No floating-point step rounds.
fn fixed(x: f64, decimals: usize, buf: &mut [u8; FIXED_MAX]) -> Option<usize> {
    let &pow = POW10.get(decimals)?;
    let bits = x.to_bits();
    let negative = bits >> 63 == 1;
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1u64 << 52) - 1);
    // |x| < 2³² ⇔ biased exponent < 1023 + 32; this also leaves out infinities and NaN.
    if biased >= 1023 + 32 {
        return None;
    }
    let (m, e) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1u64 << 52), biased - 1075)
    };
    // e < 0 here: m < 2⁵³ and |x| < 2³² give e ≤ 31 − 52.
    let shift = e.unsigned_abs();
    let product = u128::from(m) * u128::from(pow);
    let n: u64 = if shift >= 128 {
        // product < 2⁸³: the value is below one half in its last place.
        0
    } else {
        let q = product >> shift;
        let rest = product & ((1u128 << shift) - 1);
        let half = 1u128 << (shift - 1);
        let up = rest > half || (rest == half && q & 1 == 1);
        // q < 2³²·10⁹ < 2⁶³.
        (q + u128::from(up)) as u64
    };
    // The writers' usual 6 decimals divide by a constant (a multiply), the rest by a variable.
    let (mut int, mut frac) = if decimals == 6 {
        (n / 1_000_000, n % 1_000_000)
    } else {
        (n / pow, n % pow)
    };
    // Right to left: the decimals (exactly `decimals` digits), the point, the integer part.
    let mut i = FIXED_MAX;
    let mut left = decimals;
    while left >= 2 {
        let pair = (frac % 100) as usize * 2;
        frac /= 100;
        i -= 2;
        buf[i..i + 2].copy_from_slice(&PAIRS[pair..pair + 2]);
        left -= 2;
    }
    if left == 1 {
        i -= 1;
        buf[i] = b'0' + (frac % 10) as u8;
    }
    if decimals > 0 {
        i -= 1;
        buf[i] = b'.';
    }
    while int >= 100 {
        let pair = (int % 100) as usize * 2;
        int /= 100;
        i -= 2;
        buf[i..i + 2].copy_from_slice(&PAIRS[pair..pair + 2]);
    }
    if int >= 10 {
        let pair = int as usize * 2;
        i -= 2;
        buf[i..i + 2].copy_from_slice(&PAIRS[pair..pair + 2]);
    } else {
        i -= 1;
        buf[i] = b'0' + int as u8;
    }
    if negative && n != 0 {
        i -= 1;
        buf[i] = b'-';
    }
    Some(i)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What `push_num` promises: the standard formatter's text without a negative zero.
    fn reference(x: f64, decimals: usize) -> String {
        let s = format!("{x:.decimals$}");
        match s.strip_prefix('-') {
            Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_owned(),
            _ => s,
        }
    }

    fn check(x: f64, decimals: usize) {
        if decimals == 6 {
            check6(&[x]);
        }
        assert_eq!(
            fmt_num(x, decimals),
            reference(x, decimals),
            "{x:e} ({:#x}) at {decimals}",
            x.to_bits()
        );
    }

    /// `MotionText` with `xs` as one line, separated by spaces, against the reference.
    fn check6(xs: &[f64]) {
        let mut text = MotionText::new(b"x".to_vec(), 0);
        text.line6(xs);
        text.line6(&[]);
        let mut want = String::from("x");
        for (k, &x) in xs.iter().enumerate() {
            if k > 0 {
                want.push(' ');
            }
            want.push_str(&reference(x, 6));
        }
        want.push_str("\n\n");
        // A `Row` of the same numbers, comma-separated (small buffers flushed often).
        let mut row = Row::new();
        let mut csv = b"x".to_vec();
        for (k, &x) in xs.iter().enumerate() {
            if k > 0 {
                row.byte(b',', &mut csv);
            }
            row.num6(x, &mut csv);
        }
        row.byte(b'\n', &mut csv);
        row.byte(b'\n', &mut csv);
        row.flush(&mut csv);
        assert_eq!(String::from_utf8_lossy(&csv), want.replace(' ', ","));
        let got = text.into_bytes();
        assert_eq!(
            String::from_utf8_lossy(&got),
            want,
            "{:?}",
            xs.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
    }

    #[test]
    fn motion_text_matches_the_standard_formatter_and_grows() {
        let mut state = 3;
        for i in 0..100_000 {
            let r = next(&mut state);
            let x = match i % 5 {
                0 => f64::from_bits(r),
                // Angles and centimetres.
                1 => (r as f64 / u64::MAX as f64 - 0.5) * 720.0,
                // Every integer-part length, up to past the fast range (2³¹).
                2 => (r as f64 / u64::MAX as f64 - 0.5) * 10f64.powi(i % 23 - 6),
                // Ties and near-ties at the sixth decimal.
                3 => ((r % 2_000_001) as f64 - 1e6) / 1e6 + 5e-7 * ((r >> 40) % 3) as f64,
                _ => f64::from((r as u32).cast_signed()) / 1024.0,
            };
            check6(&[x]);
        }
        // The edges of each path, alone and in long lines (the room made per line, a long
        // fallback number in the middle of one, a buffer that starts without room).
        let edges = [
            0.0,
            -0.0,
            4.9e-7,
            -4.9e-7,
            5e-7,
            -5e-7,
            4.768_371_582_031_25e-7,
            -4.768_371_582_031_25e-7,
            0.999_999_5,
            9.999_999_5,
            99.999_999_5,
            999.999_999_5,
            -999.999_999_4,
            1000.0,
            2_147_483_647.999_999,
            2_147_483_648.0,
            -2_147_483_648.0,
            f64::MAX,
            f64::MIN,
            f64::NAN,
            f64::INFINITY,
            f64::from_bits(1),
        ];
        for &x in &edges {
            check6(&[x]);
        }
        check6(&edges.repeat(40));
    }

    #[test]
    fn the_pose_stream_gives_what_poses_stores() {
        use kokkaku_model::{Axis, Sensor, SourceFrame};
        let frames = 9;
        let mut rec = Recording::new(SourceFrame::canonical());
        // Valid everywhere; gaps at the start, middle and end; never valid.
        let masks: [&[usize]; 4] = [
            &[],
            &[0, 1, 4, 5, 8],
            &[3, 7, 8],
            &[0, 1, 2, 3, 4, 5, 6, 7, 8],
        ];
        for (k, gaps) in masks.iter().enumerate() {
            let mut s = Sensor::new(format!("s{k}"), frames, true);
            for t in 0..frames {
                let a = (t * 7 + k * 3) as f64 * 0.1;
                s.positions[t] = DVec3::new(a, -a * 0.5, 1.0 + a * a);
                s.orientations.as_mut().unwrap()[t] =
                    DQuat::from_rotation_y(a) * DQuat::from_rotation_x(0.3 * a) * 2.0;
                s.valid[t] = !gaps.contains(&t);
            }
            rec.sensors.push(s);
        }
        let up = SignedAxis::new(Axis::Z, true);
        let stored = Poses::new(&rec, up);
        let mut stream = PoseStream::new(&rec, up);
        assert_eq!(stream.frames(), frames);
        for t in 0..frames {
            for i in 0..rec.sensors.len() {
                assert_eq!(stream.at(i, t), stored.at(i, t), "at({i}, {t})");
            }
            let now = stream.next().expect("a frame").to_vec();
            for (i, pose) in now.iter().enumerate() {
                assert_eq!(*pose, stored.at(i, t), "next() at sensor {i}, frame {t}");
            }
        }
        assert!(stream.next().is_none());
    }

    #[test]
    fn the_identity_turn_skipped_changes_no_bit() {
        use kokkaku_model::{Axis, Sensor, SourceFrame};
        let frames = 8;
        let mut rec = Recording::new(SourceFrame::canonical());
        // Components of every sign, zeros of both signs (whose sign the product may change).
        let quats = [
            DQuat::from_xyzw(0.1, -0.2, 0.3, 0.9),
            DQuat::from_xyzw(0.0, -0.0, 0.6, 0.8),
            DQuat::from_xyzw(-0.0, 0.0, -0.0, -1.0),
            DQuat::from_xyzw(-0.5, 0.5, -0.5, 0.5),
        ];
        let points = [
            DVec3::new(1.0, -2.0, 3.5),
            DVec3::new(0.0, -0.0, 1.0),
            DVec3::new(-0.0, 0.25, -1e-300),
            DVec3::new(f64::MIN_POSITIVE, -7.0, 0.0),
        ];
        for k in 0..2 {
            let mut s = Sensor::new(format!("s{k}"), frames, k == 0);
            for t in 0..frames {
                s.positions[t] = points[(t + k) % points.len()];
                if let Some(o) = s.orientations.as_mut() {
                    o[t] = quats[t % quats.len()];
                }
            }
            rec.sensors.push(s);
        }
        let up = SignedAxis::new(Axis::Y, false);
        let u = up_rotation(up);
        let stream = PoseStream::new(&rec, up);
        assert!(stream.identity);
        let bits = |(q, p): SensorPose| {
            (
                q.to_array().map(f64::to_bits),
                p.to_array().map(f64::to_bits),
            )
        };
        for (i, s) in rec.sensors.iter().enumerate() {
            for t in 0..frames {
                let q = s
                    .orientations
                    .as_ref()
                    .map_or(DQuat::IDENTITY, |o| o[t].normalize());
                let full = ((u * q).normalize(), u * s.positions[t]);
                assert_eq!(bits(stream.at(i, t)), bits(full), "sensor {i}, frame {t}");
            }
        }
        // The zero-signed cases really are ones the product changes, so the test could fail.
        let z = DQuat::from_xyzw(-0.0, 0.0, -0.0, -1.0);
        assert_ne!(
            (u * z).to_array().map(f64::to_bits),
            z.to_array().map(f64::to_bits)
        );
    }

    #[test]
    fn batched_orientations_are_raw_to_the_bit() {
        use kokkaku_model::{Axis, Sensor, SourceFrame};
        let frames = 3 * BLOCK + 5;
        let mut state = 13;
        let mut rec = Recording::new(SourceFrame::canonical());
        for k in 0..4 {
            // Orientations of any scale, signed zeros, a NaN and an infinity now and then;
            // gaps at the start, in the middle, never valid; one sensor without orientations.
            let mut s = Sensor::new(format!("s{k}"), frames, k != 3);
            for t in 0..frames {
                let r = next(&mut state);
                let c = |b: u64| ((r >> b) & 0xff) as f64 / 64.0 - 2.0;
                let q = match r % 17 {
                    0 => DQuat::from_xyzw(0.0, -0.0, c(8), c(16)),
                    1 => DQuat::from_xyzw(f64::NAN, c(8), c(16), 1.0),
                    2 => DQuat::from_xyzw(c(8), f64::INFINITY, c(16), 1.0),
                    3 => DQuat::from_xyzw(-0.0, -0.0, -0.0, -1.0),
                    _ => DQuat::from_xyzw(c(8), c(16), c(24), c(32)),
                };
                if let Some(o) = s.orientations.as_mut() {
                    o[t] = q;
                }
                s.positions[t] = DVec3::new(c(40), c(48), c(56));
                s.valid[t] = match k {
                    0 => t > 40 && !r.is_multiple_of(5),
                    1 => !r.is_multiple_of(3),
                    2 => false,
                    _ => t % 7 != 0,
                };
            }
            rec.sensors.push(s);
        }
        let bits = |q: DQuat| q.to_array().map(f64::to_bits);
        for up in [
            SignedAxis::new(Axis::Y, true),
            SignedAxis::new(Axis::Z, true),
            SignedAxis::new(Axis::X, false),
        ] {
            let stream = PoseStream::new(&rec, up);
            for sensor in 0..rec.sensors.len() {
                let mut last = None;
                let mut t0 = 0;
                while t0 < frames {
                    let n = BLOCK.min(frames - t0);
                    let mut picks = [0; BLOCK];
                    stream.picks(sensor, t0, &mut last, &mut picks[..n]);
                    let mut q = Lanes::IDENTITY;
                    stream.orientations(sensor, &picks[..n], &mut q);
                    for (i, &pick) in picks[..n].iter().enumerate() {
                        let want = stream.at(sensor, t0 + i);
                        let raw = stream.raw(sensor, pick);
                        assert_eq!(bits(raw.0), bits(want.0), "{sensor} at {}", t0 + i);
                        assert_eq!(
                            raw.1.to_array().map(f64::to_bits),
                            want.1.to_array().map(f64::to_bits)
                        );
                        assert_eq!(bits(q.get(i)), bits(want.0), "{sensor} at {}", t0 + i);
                    }
                    t0 += n;
                }
            }
        }
    }

    proptest::proptest! {
        /// The six-decimal fast paths (a BVH line, a CSV row) print what the standard
        /// formatter prints, on any numbers: every bit pattern, and motion-sized ones.
        #[test]
        fn fast_six_decimals_are_the_standard_formatters(
            bits in proptest::collection::vec(proptest::num::u64::ANY, 0..60),
            small in proptest::collection::vec(-4000.0f64..4000.0, 0..60),
        ) {
            let mut xs: Vec<f64> = bits.into_iter().map(f64::from_bits).collect();
            xs.extend(small);
            check6(&xs);
        }
    }

    #[test]
    fn push_uint_is_display() {
        for v in [0, 1, 9, 10, 99, 100, 4575, 65_536, usize::MAX] {
            let mut out = b"=".to_vec();
            push_uint(&mut out, v);
            assert_eq!(String::from_utf8_lossy(&out), format!("={v}"));
        }
    }

    /// `SplitMix64`, for reproducible random bit patterns.
    fn next(state: &mut u64) -> u64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    #[test]
    fn fixed_matches_the_standard_formatter_on_random_numbers() {
        let mut state = 7;
        for i in 0..200_000 {
            let r = next(&mut state);
            let x = match i % 4 {
                // Any bit pattern: huge, tiny, subnormal, NaN, infinite.
                0 => f64::from_bits(r),
                // Typical motion numbers: ±1000 with every mantissa.
                1 => (r as f64 / u64::MAX as f64 - 0.5) * 2000.0,
                // Near 2³², the edge of the fast range.
                2 => (r >> 11) as f64 / (1u64 << 53) as f64 * 8.0e9,
                // Small, near the last printed place.
                _ => (r as f64 / u64::MAX as f64 - 0.5) * 1e-5,
            };
            check(x, (r % 11) as usize);
        }
    }

    #[test]
    fn fixed_rounds_ties_to_even_like_the_standard_formatter() {
        // k/2^7 has seven binary places: at 6 decimals, odd multiples of 2^-7·… tie exactly.
        for k in -3000i32..3000 {
            for shift in [1, 2, 3, 7, 10, 20] {
                let x = f64::from(k) / f64::from(1u32 << shift);
                for d in 0..=9 {
                    check(x, d);
                }
            }
        }
        for x in [
            0.5,
            1.5,
            2.5,
            -0.5,
            -2.5,
            0.007_812_5,
            0.023_437_5,
            1e-7,
            -1e-7,
            5e-7,
            -5e-7,
        ] {
            for d in 0..=9 {
                check(x, d);
            }
        }
    }

    #[test]
    fn fixed_handles_the_edges() {
        for x in [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            f64::from_bits(1),
            4_294_967_295.999_999_5,
            4_294_967_296.0,
            -4_294_967_296.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MAX,
            0.999_999_5,
            9.999_999_5,
            99.999_999_9,
        ] {
            for d in 0..=12 {
                check(x, d);
            }
        }
        assert_eq!(fmt_num(-0.0, 6), "0.000000");
        assert_eq!(fmt_num(-1.5, 0), "-2");
        assert_eq!(fmt_num(123.456_789_4, 6), "123.456789");
    }
}
