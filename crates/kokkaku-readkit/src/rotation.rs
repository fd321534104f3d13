//! Fast Euler-angle → quaternion conversion for long takes.
//!
//! The trackers give azimuth, elevation, roll (Polhemus) or Zang, Yang, Xang (Ascension) in
//! degrees, composed as R = Rz(a)·Ry(b)·Rx(c) (`EulerOrder::Zyx`). Converting them with
//! [`quat_from_euler_deg`] costs three calls into libm's
//! `sincos` per sample, which dominated the binary readers. Here the half angles are reduced
//! exactly in degrees (a multiple of 90° is an integer, so `h - 90·k` has no rounding error),
//! turned to radians once, and evaluated with the fdlibm kernels for |x| ≤ π/4, whose error is
//! below one unit in the last place. The quaternion then differs from the libm one by a few
//! units of 1e-16 — the devices resolve 180°/2¹⁵ ≈ 1e-4 rad, twelve orders coarser — and the
//! loop has no calls or data-dependent branches, so it runs several times faster.
//!
//! Angles that arrive as 16-bit words of 180° full scale (Ascension's Bird protocol and
//! BirdNet) take only 65,536 values, so [`CountAngles`] looks their half-angle sines and
//! cosines up in a table built once with libm: the quaternion is then bit for bit the one
//! `quat_from_euler_deg` gives, at the cost of six loads.
//!
//! ```
//! use kokkaku_model::{EulerOrder, quat_from_euler_deg};
//! use kokkaku_readkit::rotation::{euler_zyx_deg_to_quats, quat_from_euler_zyx_deg};
//!
//! let q = quat_from_euler_zyx_deg(45.0, -10.0, 90.0);
//! assert!(q.abs_diff_eq(quat_from_euler_deg(EulerOrder::Zyx, 45.0, -10.0, 90.0), 1e-15));
//! let mut out = Vec::new();
//! euler_zyx_deg_to_quats(&[[45.0, -10.0, 90.0], [0.0; 3]], &mut out);
//! assert_eq!(out, [q, glam::DQuat::IDENTITY]);
//! ```

#![allow(
    clippy::excessive_precision,
    reason = "the fdlibm kernel coefficients as published, so they can be checked against the source"
)]

use std::sync::OnceLock;

use glam::DQuat;
use kokkaku_model::{EulerOrder, quat_from_euler_deg};

/// Half angles beyond this many degrees take the libm path: the exact reduction below needs
/// `|h / 90|` well inside 2⁵¹, and no device reports such angles (a file that does is damaged,
/// and then gets exactly what the model's conversion gives).
const FAST_LIMIT_DEG: f64 = 1.0e12;

/// 1.5 · 2⁵²: adding and subtracting it rounds a double of magnitude below 2⁵¹ to the nearest
/// integer (ties to even) without a call to `round`, and leaves that integer's low bits in the
/// sum's mantissa.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// The fdlibm `__kernel_sin` coefficients (|x| ≤ π/4, error below 2⁻⁵⁸).
const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

/// The fdlibm `__kernel_cos` coefficients (|x| ≤ π/4).
const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// sin and cos of an angle in degrees with |deg| ≤ [`FAST_LIMIT_DEG`] (larger or NaN: see
/// [`sin_cos_deg`]).
#[inline]
fn sin_cos_deg_reduced(deg: f64) -> (f64, f64) {
    // k = round(deg / 90); the sum's low mantissa bits are k mod 4 (2⁵¹ is a multiple of 4,
    // so this holds for negative k too).
    let shifted = deg * (1.0 / 90.0) + ROUNDER;
    let quadrant = shifted.to_bits();
    let k = shifted - ROUNDER;
    // Exact: deg and 90·k are both multiples of ulp(deg) and the difference is smaller.
    let r = (deg - 90.0 * k) * (std::f64::consts::PI / 180.0);
    let z = r * r;
    let v = z * r;
    let sr = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    let s0 = r + v * (S1 + z * sr);
    let cr = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let c0 = w + (((1.0 - w) - hz) + z * cr);
    // Quadrant k: (sin, cos) = (s0, c0), (c0, −s0), (−s0, −c0), (−c0, s0).
    // Selected with bit masks, not a branch: the quadrant of real angles is unpredictable.
    let odd = 0u64.wrapping_sub(quadrant & 1);
    let (s0, c0) = (s0.to_bits(), c0.to_bits());
    let swap = (s0 ^ c0) & odd;
    let sign_s = (quadrant & 2) << 62;
    let sign_c = (quadrant.wrapping_add(1) & 2) << 62;
    (
        f64::from_bits(s0 ^ swap ^ sign_s),
        f64::from_bits(c0 ^ swap ^ sign_c),
    )
}

/// sin and cos of an angle in degrees, within an ulp or two of `deg.to_radians().sin_cos()`
/// (closer for large angles, whose reduction here is exact).
///
/// ```
/// let (s, c) = kokkaku_readkit::rotation::sin_cos_deg(30.0);
/// assert!((s - 0.5).abs() < 2e-16 && (c - 0.75f64.sqrt()).abs() < 2e-16);
/// ```
#[inline]
pub fn sin_cos_deg(deg: f64) -> (f64, f64) {
    if deg.abs() <= FAST_LIMIT_DEG {
        sin_cos_deg_reduced(deg)
    } else {
        deg.to_radians().sin_cos()
    }
}

/// The quaternion of R = Rz(a)·Ry(b)·Rx(c), angles in degrees: what
/// `quat_from_euler_deg(EulerOrder::Zyx, a, b, c)` gives, to a few units of 1e-16, composed in
/// the same order of operations as glam.
#[inline]
pub fn quat_from_euler_zyx_deg(a: f64, b: f64, c: f64) -> DQuat {
    let (ha, hb, hc) = (0.5 * a, 0.5 * b, 0.5 * c);
    if !(ha.abs() <= FAST_LIMIT_DEG && hb.abs() <= FAST_LIMIT_DEG && hc.abs() <= FAST_LIMIT_DEG) {
        return quat_from_euler_deg(EulerOrder::Zyx, a, b, c);
    }
    let (sa, ca) = sin_cos_deg_reduced(ha);
    let (sb, cb) = sin_cos_deg_reduced(hb);
    let (sc, cc) = sin_cos_deg_reduced(hc);
    compose(sa, ca, sb, cb, sc, cc)
}

/// The half-angle sines and cosines composed: qz(a)·qy(b)·qx(c).
#[inline]
pub(crate) fn compose(sa: f64, ca: f64, sb: f64, cb: f64, sc: f64, cc: f64) -> DQuat {
    let c_c = ca * cc;
    let c_s = ca * sc;
    let s_c = sa * cc;
    let s_s = sa * sc;
    DQuat::from_xyzw(
        cb * c_s - sb * s_c,
        cb * s_s + sb * c_c,
        cb * s_c - sb * c_s,
        cb * c_c + sb * s_s,
    )
}

/// Appends the quaternion of every `[a, b, c]` (degrees, R = Rz(a)·Ry(b)·Rx(c)) to `out`: the
/// batch form of [`quat_from_euler_zyx_deg`] for readers that collect a take's angles first.
/// The sines and cosines are taken in blocks over a flat buffer, a loop with no branches that
/// the compiler can vectorise.
pub fn euler_zyx_deg_to_quats(angles: &[[f64; 3]], out: &mut Vec<DQuat>) {
    const BLOCK: usize = 64;
    out.reserve(angles.len());
    let mut sin = [0.0f64; 3 * BLOCK];
    let mut cos = [0.0f64; 3 * BLOCK];
    for block in angles.chunks(BLOCK) {
        let flat = block.as_flattened();
        if !flat.iter().all(|d| (0.5 * d).abs() <= FAST_LIMIT_DEG) {
            out.extend(
                block
                    .iter()
                    .map(|&[a, b, c]| quat_from_euler_zyx_deg(a, b, c)),
            );
            continue;
        }
        for ((d, s), c) in flat.iter().zip(&mut sin).zip(&mut cos) {
            (*s, *c) = sin_cos_deg_reduced(0.5 * d);
        }
        out.extend(
            sin.chunks_exact(3)
                .zip(cos.chunks_exact(3))
                .take(block.len())
                .map(|(s, c)| compose(s[0], c[0], s[1], c[1], s[2], c[2])),
        );
    }
}

/// Half-angle sines and cosines of every 16-bit angle word (180° full scale, two's
/// complement: count · 180 / 32768 degrees), for [`CountAngles::quat_zyx`].
pub struct CountAngles {
    /// `[sin, cos]` of half the angle, at [`CountAngles::index`] of the word's bits. A fixed
    /// length, so that a `u16` index needs no bounds check.
    half: Box<[[f64; 2]; 1 << 16]>,
}

impl CountAngles {
    /// The table, built on first use (65,536 libm calls, about a millisecond) and shared.
    pub fn get() -> &'static CountAngles {
        static TABLE: OnceLock<CountAngles> = OnceLock::new();
        TABLE.get_or_init(|| {
            let half: Box<[[f64; 2]]> = (0..=u16::MAX)
                .map(|at| {
                    // The same expression as quat_from_euler_deg, so the bits agree.
                    let bits = at.rotate_left(2);
                    let deg = f64::from(bits.cast_signed()) * 180.0 / 32768.0;
                    let (s, c) = (deg.to_radians() * 0.5).sin_cos();
                    [s, c]
                })
                .collect();
            CountAngles {
                half: half
                    .try_into()
                    .unwrap_or_else(|_| unreachable!("65,536 entries")),
            }
        })
    }

    /// Where a word's entry is: its bits turned right by two. The Bird protocol's 14-bit
    /// words (low two bits zero) then share the first quarter of the table, 256 KiB that a
    /// core's cache holds, instead of one 64-byte line per word spread over 1 MiB.
    #[inline]
    fn index(count: i16) -> usize {
        usize::from(count.cast_unsigned().rotate_right(2))
    }

    /// `[sin, cos]` of half the angle of word `count`: what [`CountAngles::quat_zyx`]
    /// composes, for callers that compose a batch at a time.
    #[inline]
    pub(crate) fn half(&self, count: i16) -> [f64; 2] {
        self.half[Self::index(count)]
    }

    /// The degrees a word means.
    pub fn degrees(count: i16) -> f64 {
        f64::from(count) * 180.0 / 32768.0
    }

    /// The quaternion of R = Rz(a)·Ry(b)·Rx(c) for angle words `a`, `b`, `c`: exactly
    /// `quat_from_euler_deg(EulerOrder::Zyx, degrees(a), degrees(b), degrees(c))`.
    ///
    /// ```
    /// use kokkaku_model::{EulerOrder, quat_from_euler_deg};
    /// use kokkaku_readkit::rotation::CountAngles;
    ///
    /// let d = CountAngles::degrees;
    /// let q = CountAngles::get().quat_zyx(8192, -1820, 16384);
    /// assert_eq!(q, quat_from_euler_deg(EulerOrder::Zyx, d(8192), d(-1820), d(16384)));
    /// ```
    #[inline]
    pub fn quat_zyx(&self, a: i16, b: i16, c: i16) -> DQuat {
        let [sa, ca] = self.half[Self::index(a)];
        let [sb, cb] = self.half[Self::index(b)];
        let [sc, cc] = self.half[Self::index(c)];
        compose(sa, ca, sb, cb, sc, cc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Largest difference from libm over `angles`, in units of the error libm's own argument
    /// carries: `d.to_radians()` is rounded to half an ulp of |x|, which moves sin and cos by
    /// as much, while the reduction here is exact. So the unit is 1.11e-16 · (1 + |x|).
    fn worst(angles: impl Iterator<Item = f64>) -> f64 {
        let mut w = 0.0f64;
        for d in angles {
            let (s, c) = sin_cos_deg(d);
            let x = d.to_radians();
            let (s0, c0) = x.sin_cos();
            let unit = f64::EPSILON / 2.0 * (1.0 + x.abs());
            w = w.max((s - s0).abs() / unit).max((c - c0).abs() / unit);
        }
        w
    }

    #[test]
    fn sin_cos_match_libm_over_every_14_and_16_bit_count() {
        // Every angle a 16-bit word can give (180° full scale), and their halves.
        let counts = (-32768..32768).map(|c| f64::from(c) * 180.0 / 32768.0);
        let w = worst(counts.clone());
        assert!(w < 2.0, "{w}");
        let w = worst(counts.map(|d| 0.5 * d));
        assert!(w < 2.0, "{w}");
    }

    #[test]
    fn sin_cos_match_libm_on_floats_far_out_and_at_the_quadrant_edges() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        // Angles as f32 floats give them, up to ±720°, and large ones.
        let floats: Vec<f64> = (0..200_000)
            .map(|_| f64::from(((next() - 0.5) * 1440.0) as f32))
            .collect();
        let w = worst(floats.into_iter());
        assert!(w < 2.0, "{w}");
        let far: Vec<f64> = (0..20_000).map(|_| (next() - 0.5) * 2e5).collect();
        let w = worst(far.into_iter());
        assert!(w < 2.0, "{w}");
        let edges = (-16..=16).flat_map(|k| {
            let e = 45.0 * f64::from(k);
            [e, e.next_up(), e.next_down()]
        });
        let w = worst(edges);
        assert!(w < 2.0, "{w}");
        // Exact values where they exist.
        assert_eq!(sin_cos_deg(90.0), (1.0, 0.0));
        assert_eq!(sin_cos_deg(-180.0), (-0.0, -1.0));
        assert_eq!(sin_cos_deg(0.0), (0.0, 1.0));
    }

    #[test]
    fn huge_and_non_finite_angles_take_the_libm_path() {
        for d in [1e13, -3e300, f64::INFINITY, f64::NAN] {
            let (s, c) = sin_cos_deg(d);
            let (s0, c0) = d.to_radians().sin_cos();
            assert_eq!((s.to_bits(), c.to_bits()), (s0.to_bits(), c0.to_bits()));
        }
        let q = quat_from_euler_zyx_deg(f64::NAN, 0.0, 0.0);
        assert!(q.is_nan());
        let mut out = Vec::new();
        euler_zyx_deg_to_quats(&[[1e30, 0.0, 0.0], [10.0, 20.0, 30.0]], &mut out);
        assert_eq!(out[0], quat_from_euler_deg(EulerOrder::Zyx, 1e30, 0.0, 0.0));
        assert_eq!(out[1], quat_from_euler_zyx_deg(10.0, 20.0, 30.0));
    }

    #[test]
    fn quaternions_match_the_model_over_the_full_angle_range() {
        // A grid over azimuth and roll in ±180°, elevation in ±90°, stepping by odd counts so
        // that many quadrant combinations occur, and the batch agrees with the single form.
        let mut angles = Vec::new();
        for a in (-32768..32768).step_by(331) {
            for b in (-16384..=16384).step_by(677) {
                for c in (-32768..32768).step_by(1013) {
                    let d = |v: i32| f64::from(v) * 180.0 / 32768.0;
                    angles.push([d(a), d(b), d(c)]);
                }
            }
        }
        let mut out = Vec::new();
        euler_zyx_deg_to_quats(&angles, &mut out);
        assert_eq!(out.len(), angles.len());
        let mut w = 0.0f64;
        for (&[a, b, c], q) in angles.iter().zip(&out) {
            let q0 = quat_from_euler_deg(EulerOrder::Zyx, a, b, c);
            w = w.max(
                (glam::DVec4::from(*q) - glam::DVec4::from(q0))
                    .abs()
                    .max_element(),
            );
            assert_eq!(*q, quat_from_euler_zyx_deg(a, b, c));
        }
        // Device resolution is 180°/2¹⁵ ≈ 1e-4 rad; the difference is twelve orders below.
        assert!(w < 1e-15, "worst component difference {w:e}");
    }

    #[test]
    fn count_angles_are_bit_for_bit_the_models() {
        let t = CountAngles::get();
        let d = CountAngles::degrees;
        // Every word on each axis, and a spread of triples.
        for k in i16::MIN..=i16::MAX {
            for (a, b, c) in [(k, 0, 0), (0, k, 0), (0, 0, k), (k, k.wrapping_mul(7), !k)] {
                let q0 = quat_from_euler_deg(EulerOrder::Zyx, d(a), d(b), d(c));
                let q = t.quat_zyx(a, b, c);
                assert_eq!(
                    (q.x.to_bits(), q.y.to_bits(), q.z.to_bits(), q.w.to_bits()),
                    (
                        q0.x.to_bits(),
                        q0.y.to_bits(),
                        q0.z.to_bits(),
                        q0.w.to_bits()
                    ),
                    "{a} {b} {c}"
                );
            }
        }
    }
}
