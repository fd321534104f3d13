//! What the Ascension binary dialects (the RS-232 Bird protocol, BirdNet packets) share: the
//! orientation words of a record and what they mean.

use crate::rotation::{CountAngles, compose};
use glam::{DMat3, DQuat, DVec3};

/// How a record carries its orientation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrientationWords {
    /// Azimuth, elevation, roll: three words of 180° full scale.
    Angles,
    /// The rotation matrix column by column: nine words of full scale 1.
    Matrix,
    /// q0 (scalar), q1, q2, q3: four words of full scale 1.
    Quaternion,
}

/// The orientation (sensor to transmitter) in `words[at..]`, and whether it is usable: a
/// matrix or quaternion too short to normalise gives the identity and `false`. Matrix and
/// quaternion words give the transmitter-to-sensor rotation, turned around when `inverse`.
///
/// ```
/// use glam::DQuat;
/// use kokkaku_readkit::ascension::{OrientationWords, orientation};
///
/// let words = [0, 0, 0, 32767, 0, 0, 0];
/// let (q, ok) = orientation(OrientationWords::Quaternion, &words, 3, true);
/// assert!(ok && q.abs_diff_eq(DQuat::IDENTITY, 1e-12));
/// assert!(!orientation(OrientationWords::Quaternion, &[0; 4], 0, true).1);
/// ```
#[inline]
pub fn orientation(
    kind: OrientationWords,
    words: &[i16],
    at: usize,
    inverse: bool,
) -> (DQuat, bool) {
    match kind {
        OrientationWords::Angles => (angle_words(words, at), true),
        OrientationWords::Matrix => matrix_words(words, at, inverse),
        OrientationWords::Quaternion => quaternion_words(words, at, inverse),
    }
}

/// [`orientation`] of azimuth, elevation, roll words (always usable): a table lookup, bit
/// for bit the model's conversion of the words' degrees. Small, so that record loops inline
/// it.
#[inline]
pub fn angle_words(words: &[i16], at: usize) -> DQuat {
    CountAngles::get().quat_zyx(words[at], words[at + 1], words[at + 2])
}

/// [`orientation`] of nine matrix words, column by column.
#[inline]
pub fn matrix_words(words: &[i16], at: usize, inverse: bool) -> (DQuat, bool) {
    let units: [f64; 9] = std::array::from_fn(|i| f64::from(words[at + i]) / 32768.0);
    matrix_units(&units, inverse)
}

/// [`matrix_words`] of the words already scaled to units (`word / 32768`).
#[inline(always)]
#[allow(
    clippy::inline_always,
    reason = "the batch loop calls it per record; as a call it stalled on its argument's loads"
)]
fn matrix_units(units: &[f64; 9], inverse: bool) -> (DQuat, bool) {
    let col = |j: usize| DVec3::new(units[3 * j], units[3 * j + 1], units[3 * j + 2]);
    let a = DMat3::from_cols(col(0), col(1), col(2));
    let q = DQuat::from_mat3(&if inverse { a.transpose() } else { a });
    if q.is_finite() && q.length() > 0.5 {
        (q.normalize(), true)
    } else {
        (DQuat::IDENTITY, false)
    }
}

/// [`orientation`] of four quaternion words, q0 (scalar) first.
#[inline]
pub fn quaternion_words(words: &[i16], at: usize, inverse: bool) -> (DQuat, bool) {
    let unit = |i: usize| f64::from(words[i]) / 32768.0;
    let q = DQuat::from_xyzw(unit(at + 1), unit(at + 2), unit(at + 3), unit(at));
    if q.length() > 0.5 {
        let q = q.normalize();
        (if inverse { q.conjugate() } else { q }, true)
    } else {
        (DQuat::IDENTITY, false)
    }
}

/// Frames a [`Batch`] holds: 64, so that a batch of the longest record (12 words) and its
/// scratch take about 3 KiB, well inside the first cache level.
pub const BATCH: usize = 64;

/// `Z_DOWN * DVec3::new(x, y, z)` for position counts, where `Z_DOWN` is
/// `AxisConvention::TRACKER_Z_DOWN.matrix()` with every zero +0 (the constant the Ascension
/// readers multiply by): bit for bit, signs of zero included, without the nine products. The
/// matrix only permutes and negates, and a sum of products by zero and one exact value is
/// that value, or, when every term is zero, −0 exactly when every term is −0.
///
/// ```
/// use glam::{DMat3, DVec3};
/// use kokkaku_readkit::ascension::z_down_counts;
///
/// let z_down = DMat3::from_cols(DVec3::Z, DVec3::NEG_X, DVec3::NEG_Y);
/// let p = z_down * DVec3::new(-3.0, 0.0, -2.0);
/// assert_eq!(z_down_counts(-3, 0, -2).to_array().map(f64::to_bits), p.to_array().map(f64::to_bits));
/// ```
#[inline]
pub fn z_down_counts(x: i16, y: i16, z: i16) -> DVec3 {
    // x' = 0·x − y + 0·z, y' = 0·x + 0·y − z, z' = x + 0·y + 0·z; 0·v is −0 for v < 0, and
    // −y is −0 for y = 0 (the conversion of 0 is +0, then negated).
    let sign = |negative_zero: bool| u64::from(negative_zero) << 63;
    let nx = f64::from(-i32::from(y)).to_bits() | sign(y == 0 && x < 0 && z < 0);
    let ny = f64::from(-i32::from(z)).to_bits() | sign(z == 0 && x < 0 && y < 0);
    DVec3::new(f64::from_bits(nx), f64::from_bits(ny), f64::from(x))
}

/// One sensor's records of up to [`BATCH`] frames, decoded by the dialect's reader word by
/// word (`words[i][f]`: word `i` of frame `f`), and turned into the sensor's samples in the
/// canonical frame by stages that each run over the whole batch: loops with no branch per
/// record, which the compiler vectorises (the quaternions' square roots and divisions
/// among them). Every value is bit for bit what [`orientation`] and
/// `Z_DOWN * counts * scale` give per record (a test holds them equal).
pub struct Batch<const W: usize> {
    /// The words, word by word, for frames `0..len`.
    pub words: [[i16; BATCH]; W],
    /// Frames in the batch (at most [`BATCH`]).
    len: usize,
    /// Whether each record's orientation was usable (from [`Batch::extend_orientations`]).
    usable: [bool; BATCH],
    length: [f64; BATCH],
    recip: [f64; BATCH],
    /// A quaternion's x, y, z, w per frame, between the stages.
    quat: [[f64; BATCH]; 4],
    /// A matrix's nine words in units, word by word.
    units: [[f64; BATCH]; 9],
}

impl<const W: usize> Default for Batch<W> {
    fn default() -> Self {
        Batch {
            words: [[0; BATCH]; W],
            len: 0,
            usable: [true; BATCH],
            length: [0.0; BATCH],
            recip: [0.0; BATCH],
            quat: [[0.0; BATCH]; 4],
            units: [[0.0; BATCH]; 9],
        }
    }
}

impl<const W: usize> Batch<W> {
    /// Starts a batch of `len` frames (at most [`BATCH`]) whose words the caller fills in;
    /// every orientation counts as usable until [`Batch::extend_orientations`] says.
    #[inline]
    pub fn start(&mut self, len: usize) {
        self.len = len.min(BATCH);
        self.usable = [true; BATCH];
    }

    /// Frames in the batch.
    #[inline]
    pub fn len(&self) -> usize {
        self.len
    }

    /// `true` for a batch of no frames.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Appends the positions (position words first) at `scale` metres per count:
    /// `Z_DOWN * counts * scale` (see [`z_down_counts`]), bit for bit.
    #[inline]
    pub fn extend_positions(&self, out: &mut Vec<DVec3>, scale: f64) {
        let n = self.len;
        let [x, y, z] = [0, 1, 2].map(|i| &self.words[i.min(W - 1)][..n]);
        out.extend((0..n).map(|f| z_down_counts(x[f], y[f], z[f]) * scale));
    }

    /// Appends the orientations (sensor to canonical: `rotate_quat(Z_DOWN, _)` of what
    /// [`orientation`] gives) of orientation words of `kind` starting at word `at`, and notes
    /// which were usable for [`Batch::extend_valid`].
    #[allow(
        clippy::too_many_lines,
        reason = "the three kinds' stages share the batch's scratch arrays and its words"
    )]
    pub fn extend_orientations(
        &mut self,
        kind: OrientationWords,
        out: &mut Vec<DQuat>,
        at: usize,
        inverse: bool,
    ) {
        let n = self.len;
        let word = |i: usize| &self.words[(at + i).min(W - 1)][..n];
        match kind {
            OrientationWords::Angles => {
                // What `CountAngles::quat_zyx` and `rotate_quat` compute, in two stages over
                // the batch: the table's half-angle sines and cosines into six arrays (loads),
                // then their composition and the turn into the canonical frame written
                // straight into `out`. Composing into four arrays first, in a loop that
                // vectorised, and then interleaving them cost more: the arrays' stores and
                // loads outweighed the two-wide products.
                let t = CountAngles::get();
                let (a, b, c) = (word(0), word(1), word(2));
                let [sa, ca, sb, cb] = &mut self.quat;
                let (sc, cc) = (&mut self.length, &mut self.recip);
                for f in 0..n {
                    [sa[f], ca[f]] = t.half(a[f]);
                    [sb[f], cb[f]] = t.half(b[f]);
                    [sc[f], cc[f]] = t.half(c[f]);
                }
                let (sa, ca, sb, cb) = (&sa[..n], &ca[..n], &sb[..n], &cb[..n]);
                let (sc, cc) = (&sc[..n], &cc[..n]);
                out.extend(
                    (0..n).map(|f| z_down_quat(compose(sa[f], ca[f], sb[f], cb[f], sc[f], cc[f]))),
                );
            }
            OrientationWords::Matrix => {
                // What `matrix_units` and `rotate_quat` compute, in loops over arrays with
                // no branch per record, so that they vectorise: the nine words to units;
                // glam's `from_rotation_axes` with its four cases chosen by masks (each
                // case's own expressions, so the same bits); the usability test and the
                // normalisation; the turn into the canonical frame; then one loop that only
                // interleaves.
                let m = &mut self.units;
                for (i, dst) in m.iter_mut().enumerate() {
                    for (d, v) in dst[..n].iter_mut().zip(word(i)) {
                        *d = f64::from(*v) / 32768.0;
                    }
                }
                // Element k of the j-th axis handed to `from_rotation_axes`: word k of column
                // j, or of the transpose (word j of column k).
                let e = |j: usize, k: usize| {
                    let i = if inverse { 3 * k + j } else { 3 * j + k };
                    &m[i][..n]
                };
                let (m00, m01, m02) = (e(0, 0), e(0, 1), e(0, 2));
                let (m10, m11, m12) = (e(1, 0), e(1, 1), e(1, 2));
                let (m20, m21, m22) = (e(2, 0), e(2, 1), e(2, 2));
                let [qx, qy, qz, qw] = &mut self.quat;
                let (qx, qy, qz, qw) = (&mut qx[..n], &mut qy[..n], &mut qz[..n], &mut qw[..n]);
                let four = &mut self.length[..n];
                let inv = &mut self.recip[..n];
                let mask = |c: bool| 0u64.wrapping_sub(u64::from(c));
                let pick =
                    |c: u64, a: f64, b: f64| f64::from_bits((a.to_bits() & c) | (b.to_bits() & !c));
                for f in 0..n {
                    // `m22 <= 0`: x² + y² ≥ z² + w²; then x² ≥ y² (`dif10 <= 0`), else
                    // z² ≥ w² (`sum10 <= 0`) picks the first of the pair.
                    let upper = mask(m22[f] <= 0.0);
                    let (dif10, omm22) = (m11[f] - m00[f], 1.0 - m22[f]);
                    let (sum10, opm22) = (m11[f] + m00[f], 1.0 + m22[f]);
                    let first = mask(pick(upper, dif10, sum10) <= 0.0);
                    let (base, d) = (pick(upper, omm22, opm22), pick(upper, dif10, sum10));
                    four[f] = pick(first, base - d, base + d);
                }
                for (v, q) in inv.iter_mut().zip(four.iter()) {
                    *v = 0.5 / q.sqrt();
                }
                for f in 0..n {
                    let upper = mask(m22[f] <= 0.0);
                    let first = mask(pick(upper, m11[f] - m00[f], m11[f] + m00[f]) <= 0.0);
                    let (p01, n01) = (m01[f] + m10[f], m01[f] - m10[f]);
                    let (p02, n02) = (m02[f] + m20[f], m20[f] - m02[f]);
                    let (p12, n12) = (m12[f] + m21[f], m12[f] - m21[f]);
                    let fs = four[f];
                    // The cases' components: x² (four, p01, p02, n12), y² (p01, four, p12,
                    // n02), z² (p02, p12, four, n01), w² (n12, n02, n01, four).
                    let case = |x: f64, y: f64, z: f64, w: f64| {
                        pick(upper, pick(first, x, y), pick(first, z, w))
                    };
                    let r = inv[f];
                    qx[f] = case(fs, p01, p02, n12) * r;
                    qy[f] = case(p01, fs, p12, n02) * r;
                    qz[f] = case(p02, p12, fs, n01) * r;
                    qw[f] = case(n12, n02, n01, fs) * r;
                }
                // `q.is_finite() && q.length() > 0.5`, then `q.normalize()`: the product by
                // the length's reciprocal; the identity where unusable.
                for f in 0..n {
                    let (a, b, c, d) = (qx[f], qy[f], qz[f], qw[f]);
                    four[f] = ((a * a) + (b * b) + (c * c) + (d * d)).sqrt();
                }
                for (r, l) in inv.iter_mut().zip(four.iter()) {
                    *r = l.recip();
                }
                let (x, y, z) = (Z_DOWN.x_axis, Z_DOWN.y_axis, Z_DOWN.z_axis);
                let usable = &mut self.usable[..n];
                for f in 0..n {
                    let (a, b, c, d) = (qx[f], qy[f], qz[f], qw[f]);
                    let finite = a.is_finite() & b.is_finite() & c.is_finite() & d.is_finite();
                    // `&`, not `&&`: a branch here kept the loop from vectorising.
                    #[allow(clippy::needless_bitwise_bool, reason = "no branch")]
                    let ok = finite & (four[f] > 0.5);
                    usable[f] = ok;
                    let keep = mask(ok);
                    let r = inv[f];
                    let (a, b, c) = (
                        pick(keep, a * r, 0.0),
                        pick(keep, b * r, 0.0),
                        pick(keep, c * r, 0.0),
                    );
                    qw[f] = pick(keep, d * r, 1.0);
                    // `DMat3::mul_vec3`'s order of operations.
                    qx[f] = x.x * a + y.x * b + z.x * c;
                    qy[f] = x.y * a + y.y * b + z.y * c;
                    qz[f] = x.z * a + y.z * b + z.z * c;
                }
                let (qx, qy, qz, qw) = (&*qx, &*qy, &*qz, &*qw);
                out.extend((0..n).map(|f| DQuat::from_xyzw(qx[f], qy[f], qz[f], qw[f])));
            }
            OrientationWords::Quaternion => {
                // What `quaternion_words` and `rotate_quat` compute, a stage at a time over
                // the batch, each a loop over arrays: the unit components, the length and
                // its reciprocal (`DQuat::normalize` multiplies by it), the normalised,
                // perhaps conjugated quaternion (the identity where unusable), the turn into
                // the canonical frame; then one loop that only interleaves.
                let (q0, q1, q2, q3) = (word(0), word(1), word(2), word(3));
                let [qx, qy, qz, qw] = &mut self.quat;
                let (qx, qy, qz, qw) = (&mut qx[..n], &mut qy[..n], &mut qz[..n], &mut qw[..n]);
                let u = |v: i16| f64::from(v) / 32768.0;
                for f in 0..n {
                    (qx[f], qy[f], qz[f], qw[f]) = (u(q1[f]), u(q2[f]), u(q3[f]), u(q0[f]));
                }
                let length = &mut self.length[..n];
                let recip = &mut self.recip[..n];
                for f in 0..n {
                    // `DVec4::dot`'s order of operations.
                    let square =
                        (qx[f] * qx[f]) + (qy[f] * qy[f]) + (qz[f] * qz[f]) + (qw[f] * qw[f]);
                    length[f] = square.sqrt();
                }
                for (r, l) in recip.iter_mut().zip(length.iter()) {
                    *r = l.recip();
                }
                for (ok, l) in self.usable[..n].iter_mut().zip(length.iter()) {
                    *ok = *l > 0.5;
                }
                // The conjugate negates x, y and z: a product by −r is the product by r
                // negated, bit for bit (IEEE rounding is symmetric). Unusable records get
                // the identity through masks, not branches, so that the loop vectorises;
                // then the turn into the canonical frame.
                let sign = if inverse { -1.0 } else { 1.0 };
                let (x, y, z) = (Z_DOWN.x_axis, Z_DOWN.y_axis, Z_DOWN.z_axis);
                for f in 0..n {
                    let keep = 0u64.wrapping_sub(u64::from(length[f] > 0.5));
                    let pick = |v: f64, or: f64| {
                        f64::from_bits((v.to_bits() & keep) | (or.to_bits() & !keep))
                    };
                    let (r, rs) = (recip[f], recip[f] * sign);
                    let (a, b, c) = (
                        pick(qx[f] * rs, 0.0),
                        pick(qy[f] * rs, 0.0),
                        pick(qz[f] * rs, 0.0),
                    );
                    qw[f] = pick(qw[f] * r, 1.0);
                    // `DMat3::mul_vec3`'s order of operations.
                    qx[f] = x.x * a + y.x * b + z.x * c;
                    qy[f] = x.y * a + y.y * b + z.y * c;
                    qz[f] = x.z * a + y.z * b + z.z * c;
                }
                let (qx, qy, qz, qw) = (&*qx, &*qy, &*qz, &*qw);
                out.extend((0..n).map(|f| DQuat::from_xyzw(qx[f], qy[f], qz[f], qw[f])));
            }
        }
    }

    /// Appends each record's validity: some word non-zero (a record of zeros is Ascension's
    /// dropout) and its orientation usable.
    #[inline]
    pub fn extend_valid(&self, out: &mut Vec<bool>) {
        let n = self.len;
        let mut any = [0i16; BATCH];
        for w in &self.words {
            for (a, v) in any[..n].iter_mut().zip(&w[..n]) {
                *a |= *v;
            }
        }
        out.extend(
            any[..n]
                .iter()
                .zip(&self.usable[..n])
                .map(|(a, ok)| *a != 0 && *ok),
        );
    }

    /// [`Batch::extend_valid`] for a caller that already has each record's mask of non-zero
    /// words (−1 where some word is non-zero, 0 where all are zero, as [`Batch::live`] gives
    /// for every word): appends `live && usable` without looking at the words again.
    #[inline]
    pub fn extend_valid_live(&self, live: &[i16; BATCH], out: &mut Vec<bool>) {
        let n = self.len;
        out.extend(
            live[..n]
                .iter()
                .zip(&self.usable[..n])
                .map(|(a, ok)| *a != 0 && *ok),
        );
    }

    /// A mask per record, −1 where its first `words` words are not all zero (a record the
    /// full-scale choice counts), 0 where they are, into `live`.
    #[inline]
    pub fn live(&self, words: usize, live: &mut [i16; BATCH]) {
        let n = self.len;
        let live = &mut live[..n];
        live.fill(0);
        for w in self.words.iter().take(words) {
            for (a, v) in live.iter_mut().zip(&w[..n]) {
                *a |= *v;
            }
        }
        for a in live.iter_mut() {
            *a = -i16::from(*a != 0);
        }
    }

    /// Adds the batch's position counts (the first three words) of the records whose `live`
    /// mask is −1 (see [`Batch::live`]) to the per-frame `bounds` of the full-scale choice;
    /// `true` when some record was live. Masks, not branches or `bool`s, so that the loops
    /// vectorise.
    pub fn add_bounds(&self, live: &[i16; BATCH], bounds: &mut FrameBounds) -> bool {
        let n = self.len;
        let live = &live[..n];
        for k in 0..3 {
            let w = &self.words[k.min(W - 1)][..n];
            let lo = &mut bounds.lo[k][..n];
            for ((l, v), m) in lo.iter_mut().zip(w).zip(live) {
                *l = (*l).min((v & m) | (i16::MAX & !m));
            }
            let hi = &mut bounds.hi[k][..n];
            for ((h, v), m) in hi.iter_mut().zip(w).zip(live) {
                *h = (*h).max((v & m) | (i16::MIN & !m));
            }
        }
        for (c, m) in bounds.count[..n].iter_mut().zip(live) {
            *c = c.wrapping_sub(m.cast_unsigned());
        }
        let [x, y, z] = [0, 1, 2].map(|k| &self.words[k.min(W - 1)][..n]);
        let mut top = 0u32;
        for f in 0..n {
            // Exact in 32 bits: at most 3 · 2³⁰.
            let square = [x[f], y[f], z[f]]
                .iter()
                .map(|&v| (i32::from(v) * i32::from(v)).cast_unsigned())
                .sum::<u32>();
            top = top.max(square & i32::from(live[f]).cast_unsigned());
        }
        bounds.top = bounds.top.max(u64::from(top));
        live.iter().fold(0, |acc, m| acc | m) != 0
    }
}

/// The full-scale choice's statistics of up to [`BATCH`] frames, gathered bird by bird with
/// [`Batch::add_bounds`]: each frame's bounds of its records' position counts and how many
/// records it has, and the largest square norm.
pub struct FrameBounds {
    lo: [[i16; BATCH]; 3],
    hi: [[i16; BATCH]; 3],
    count: [u16; BATCH],
    /// The largest integer square norm so far (exact: at most 3 · 2³⁰).
    pub top: u64,
}

impl Default for FrameBounds {
    fn default() -> Self {
        FrameBounds {
            lo: [[i16::MAX; BATCH]; 3],
            hi: [[i16::MIN; BATCH]; 3],
            count: [0; BATCH],
            top: 0,
        }
    }
}

impl FrameBounds {
    /// Appends the span (the largest extent over the axes) of each of the first `frames`
    /// frames that has two records or more, and clears the bounds for the next batch (the
    /// largest square norm stays).
    pub fn finish(&mut self, frames: usize, spans: &mut Vec<i32>) {
        for f in 0..frames.min(BATCH) {
            if self.count[f] > 1 {
                let extent = |k: usize| i32::from(self.hi[k][f]) - i32::from(self.lo[k][f]);
                spans.push(extent(0).max(extent(1)).max(extent(2)));
            }
        }
        let top = self.top;
        *self = FrameBounds {
            top,
            ..FrameBounds::default()
        };
    }
}

/// `rotate_quat(Z_DOWN, q)`: the vector part turned into the canonical frame.
#[inline]
fn z_down_quat(q: DQuat) -> DQuat {
    crate::stations::rotate_quat(Z_DOWN, q)
}

/// `AxisConvention::TRACKER_Z_DOWN.matrix()` as a constant with +0 for every zero (a test
/// holds them equal as numbers), what the Ascension readers have always multiplied by: the
/// compiler folds its ones and keeps the products by zero (and the signs of zero they give).
const Z_DOWN: DMat3 = DMat3::from_cols(
    DVec3::new(0.0, 0.0, 1.0),
    DVec3::new(-1.0, 0.0, 0.0),
    DVec3::new(0.0, -1.0, 0.0),
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stations::rotate_quat;
    use kokkaku_model::AxisConvention;

    fn bits3(v: DVec3) -> [u64; 3] {
        v.to_array().map(f64::to_bits)
    }

    fn bits4(q: DQuat) -> [u64; 4] {
        q.to_array().map(f64::to_bits)
    }

    #[test]
    fn the_constant_is_the_tracker_frame() {
        assert_eq!(Z_DOWN, AxisConvention::TRACKER_Z_DOWN.matrix());
    }

    #[test]
    fn z_down_counts_is_the_matrix_product_bit_for_bit() {
        let m = Z_DOWN;
        let values = [i16::MIN, -9100, -4, -1, 0, 1, 4, 8192, i16::MAX];
        for x in values {
            for y in values {
                for z in values {
                    let want = m * DVec3::new(f64::from(x), f64::from(y), f64::from(z));
                    assert_eq!(bits3(z_down_counts(x, y, z)), bits3(want), "{x} {y} {z}");
                }
            }
        }
    }

    /// Random records of 12 words with zero records, zero words and unusable orientations
    /// mixed in.
    fn records(seed: u64) -> Vec<[i16; 12]> {
        let mut x = seed | 1;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        (0..3 * BATCH + 5)
            .map(|i| {
                let kind = next() % 8;
                std::array::from_fn(|k| match kind {
                    0 => 0,
                    1 if k % 3 == 0 => 0,
                    2 => (next() % 200) as i16 - 100,
                    _ if i % 11 == 0 && k > 2 => 0,
                    _ => next() as i16,
                })
            })
            .collect()
    }

    fn batch(chunk: &[[i16; 12]]) -> Batch<12> {
        let mut b = Batch::<12>::default();
        b.start(chunk.len());
        for (f, w) in chunk.iter().enumerate() {
            for (word, v) in b.words.iter_mut().zip(w) {
                word[f] = *v;
            }
        }
        b
    }

    #[test]
    fn the_batch_decoders_are_the_per_record_ones_bit_for_bit() {
        let m = Z_DOWN;
        for seed in 1..20u64 {
            let recs = records(seed);
            for chunk in recs.chunks(BATCH) {
                let mut b = batch(chunk);
                let mut positions = Vec::new();
                b.extend_positions(&mut positions, 0.001);
                for (p, w) in positions.iter().zip(chunk) {
                    let c = |i: usize| f64::from(w[i]);
                    let want = m * DVec3::new(c(0), c(1), c(2)) * 0.001;
                    assert_eq!(bits3(*p), bits3(want));
                }
                for (kind, at) in [
                    (OrientationWords::Angles, 3),
                    (OrientationWords::Matrix, 3),
                    (OrientationWords::Quaternion, 3),
                    (OrientationWords::Quaternion, 0),
                ] {
                    for inverse in [false, true] {
                        let mut out = Vec::new();
                        b.start(chunk.len());
                        b.extend_orientations(kind, &mut out, at, inverse);
                        assert_eq!(out.len(), chunk.len());
                        let mut valid = Vec::new();
                        b.extend_valid(&mut valid);
                        let (mut live, mut from_live) = ([0; BATCH], Vec::new());
                        b.live(12, &mut live);
                        b.extend_valid_live(&live, &mut from_live);
                        assert_eq!(from_live, valid);
                        for (i, w) in chunk.iter().enumerate() {
                            let (q, ok) = orientation(kind, w, at, inverse);
                            assert_eq!(bits4(out[i]), bits4(rotate_quat(m, q)), "{kind:?} {w:?}");
                            assert_eq!(valid[i], ok && w.iter().any(|v| *v != 0));
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn frame_bounds_are_the_per_frame_extents_of_the_live_records() {
        // Four birds of 60 frames; bird k's records are live when its first `words` words
        // are not all zero.
        for words in [3, 7] {
            let birds: Vec<Vec<[i16; 12]>> =
                (0..4).map(|k| records(100 + k)[..60].to_vec()).collect();
            let mut bounds = FrameBounds::default();
            let mut spans = Vec::new();
            let mut seen = [false; 4];
            for (k, recs) in birds.iter().enumerate() {
                let b = batch(recs);
                let mut live = [0; BATCH];
                b.live(words, &mut live);
                seen[k] = b.add_bounds(&live, &mut bounds);
            }
            bounds.finish(60, &mut spans);
            let live = |w: &[i16; 12]| w[..words].iter().any(|v| *v != 0);
            let mut want = Vec::new();
            let mut top = 0u64;
            for f in 0..60 {
                let (mut lo, mut hi, mut n) = ([i32::MAX; 3], [i32::MIN; 3], 0);
                for recs in &birds {
                    let w = &recs[f];
                    if !live(w) {
                        continue;
                    }
                    n += 1;
                    for k in 0..3 {
                        lo[k] = lo[k].min(i32::from(w[k]));
                        hi[k] = hi[k].max(i32::from(w[k]));
                    }
                    let sq: i64 = w[..3].iter().map(|&v| i64::from(v) * i64::from(v)).sum();
                    top = top.max(sq.cast_unsigned());
                }
                if n > 1 {
                    want.push((0..3).map(|k| hi[k] - lo[k]).max().unwrap_or(0));
                }
            }
            assert_eq!(spans, want);
            assert_eq!(bounds.top, top);
            for (k, recs) in birds.iter().enumerate() {
                assert_eq!(seen[k], recs.iter().any(live));
            }
        }
    }
}
