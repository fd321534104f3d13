//! The ATC3DG `DOUBLE_POSITION_ANGLES_TIME_Q_RECORD` grammar: records of seven little-endian
//! doubles and a `u16` quality, 58 bytes packed or 64 with the C struct's padding; the stride
//! is detected from the records' plausibility.
//!
//! ```text
//! file   := record*
//! record := x:f64 y:f64 z:f64 a:f64 e:f64 r:f64 time:f64 quality:u16 pad{0 | 6}
//! ```

use nom::Parser;
use nom::bytes::complete::take;
use nom::number::complete::{le_f64, le_u16};

/// Bytes of a packed record.
pub(crate) const PACKED: usize = 58;
/// Bytes of a record with the C struct's padding (`sizeof` on every common ABI).
pub(crate) const PADDED: usize = 64;

/// One record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Record {
    /// x, y, z (inches or mm), azimuth, elevation, roll (degrees).
    pub(crate) values: [f64; 6],
    /// Seconds (host time).
    pub(crate) time: f64,
    /// The ATC3DG quality number.
    pub(crate) quality: u16,
}

impl Record {
    /// Position and angles all zero: the tracker's "no data".
    pub(crate) fn is_zero(&self) -> bool {
        self.values.iter().all(|v| *v == 0.0)
    }

    /// Plausible as a tracker record: finite, positions within 5 m even in millimetres,
    /// angles within ±180° (elevation ±90°), a time that is not negative nor beyond year 2286.
    ///
    /// Written as seven comparisons joined without short cuts (one branch in the scan, not
    /// ten): a bound on `abs` is false for NaN and infinities, so it says "finite" too.
    #[inline]
    #[allow(
        clippy::needless_bitwise_bool,
        reason = "every comparison is cheap; branches on each were the cost"
    )]
    pub(crate) fn plausible(&self) -> bool {
        let [x, y, z, a, e, r] = self.values;
        (x.abs() <= 5000.0)
            & (y.abs() <= 5000.0)
            & (z.abs() <= 5000.0)
            & (a.abs() <= 180.001)
            & (e.abs() <= 90.001)
            & (r.abs() <= 180.001)
            & (self.time >= 0.0)
            & (self.time < 1e10)
    }
}

/// A rule's result (nom's default error: the records have no text to point into).
pub(crate) type PResult<'a, T> = nom::IResult<&'a [u8], T>;

/// `record := x y z a e r time quality pad`, for a stride of [`PACKED`] or [`PADDED`].
pub(crate) fn record(stride: usize) -> impl Fn(&[u8]) -> PResult<'_, Record> {
    move |input: &[u8]| {
        let (rest, (x, y, z, a, e, r, time, quality)) = (
            le_f64, le_f64, le_f64, le_f64, le_f64, le_f64, le_f64, le_u16,
        )
            .parse(input)?;
        let (rest, _pad) = take(stride - PACKED).parse(rest)?;
        Ok((
            rest,
            Record {
                values: [x, y, z, a, e, r],
                time,
                quality,
            },
        ))
    }
}

/// [`record`] on a slice of at least [`PACKED`] bytes, without nom's bookkeeping (the hot
/// loop of the reader).
#[inline]
pub(crate) fn quick(bytes: &[u8]) -> Option<Record> {
    let b: &[u8; PACKED] = bytes.get(..PACKED)?.try_into().ok()?;
    let f = |i: usize| {
        let mut w = [0u8; 8];
        w.copy_from_slice(&b[8 * i..8 * i + 8]);
        f64::from_le_bytes(w)
    };
    Some(Record {
        values: [f(0), f(1), f(2), f(3), f(4), f(5)],
        time: f(6),
        quality: u16::from_le_bytes([b[56], b[57]]),
    })
}

/// How many of the first records (at most 64) in `sample` are plausible with `stride`, with
/// times that never go backwards, and how many were looked at. Allocation-free.
pub(crate) fn score(sample: &[u8], stride: usize) -> (usize, usize) {
    let parse = record(stride);
    let (mut n, mut ok) = (0, 0);
    let mut last = f64::MIN;
    let mut input = sample;
    while n < 64 {
        let Ok((rest, r)) = parse(input) else { break };
        n += 1;
        if r.plausible() && (r.is_zero() || r.time >= last) {
            ok += 1;
            if !r.is_zero() {
                last = r.time;
            }
        }
        input = rest;
    }
    (ok, n)
}

/// The stride whose records are all plausible; the padded one when both are (a file that is
/// a whole number of both), `None` when neither.
pub(crate) fn detect(sample: &[u8], total_len: usize) -> Option<usize> {
    let mut best = None;
    let mut best_key = (false, 0usize, false);
    for stride in [PADDED, PACKED] {
        let (ok, n) = score(sample, stride);
        if n == 0 {
            continue;
        }
        // All plausible wins; then more plausible; then a file length that is a multiple.
        let key = (ok == n, ok * 1000 / n, total_len.is_multiple_of(stride));
        if ok * 10 >= n * 9 && key > best_key {
            best = Some(stride);
            best_key = key;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(values: [f64; 7], quality: u16, pad: usize) -> Vec<u8> {
        let mut b: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        b.extend_from_slice(&quality.to_le_bytes());
        b.extend(std::iter::repeat_n(0u8, pad));
        b
    }

    #[test]
    fn record_reads_doubles_and_quality() {
        let b = rec([1.0, -2.0, 3.0, 45.0, -10.0, 90.0, 1.5e9], 7, 6);
        let (rest, r) = record(PADDED)(&b).unwrap();
        assert!(rest.is_empty());
        assert_eq!(quick(&b), Some(r));
        assert!((r.values[3] - 45.0).abs() < 1e-12);
        assert!((r.time - 1.5e9).abs() < 1e-3 && r.quality == 7);
        assert!(r.plausible() && !r.is_zero());
        assert!(record(PADDED)(&b[..60]).is_err());
    }

    #[test]
    fn plausibility_is_the_finite_and_bounded_rule() {
        let rule = |r: &Record| {
            let [x, y, z, a, e, rr] = r.values;
            [x, y, z].iter().all(|v| v.is_finite() && v.abs() <= 5000.0)
                && a.is_finite()
                && a.abs() <= 180.001
                && e.is_finite()
                && e.abs() <= 90.001
                && rr.is_finite()
                && rr.abs() <= 180.001
                && r.time.is_finite()
                && (0.0..1e10).contains(&r.time)
        };
        let specials = [
            0.0,
            -0.0,
            1.0,
            -90.001,
            90.001,
            90.0011,
            180.001,
            -180.0011,
            5000.0,
            -5000.0001,
            1e10,
            -1e-300,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..50_000 {
            let mut pick = || {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                if x.is_multiple_of(3) {
                    f64::from_bits(x)
                } else {
                    specials[(x >> 20) as usize % specials.len()]
                }
            };
            let r = Record {
                values: [pick(), pick(), pick(), pick(), pick(), pick()],
                time: pick(),
                quality: 0,
            };
            assert_eq!(r.plausible(), rule(&r), "{r:?}");
        }
    }

    #[test]
    fn detection_tells_the_strides_apart() {
        let mut packed = Vec::new();
        let mut padded = Vec::new();
        for i in 0..10 {
            let t = 100.0 + f64::from(i) * 0.01;
            packed.extend(rec([1.0, 2.0, 3.0, 10.0, 20.0, 30.0, t], 1, 0));
            padded.extend(rec([1.0, 2.0, 3.0, 10.0, 20.0, 30.0, t], 1, 6));
        }
        assert_eq!(detect(&packed, packed.len()), Some(PACKED));
        assert_eq!(detect(&padded, padded.len()), Some(PADDED));
        assert_eq!(
            detect(
                b"hello world, this is text and not doubles at all, no no no",
                58
            ),
            None
        );
    }
}
