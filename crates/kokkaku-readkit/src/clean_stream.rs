//! The Polhemus binary readers' clean-stream conversion (FASTRAK IEEE binary and
//! LIBERTY / PATRIOT): what their fast paths do once a block of one station's records is loaded
//! into a [`Stage`], the same in both — the numbers decoded, each orientation made sane and
//! turned into the canonical frame, validity, reach and flags as `Tracks::push` finds them, the
//! unit and axis turn applied, each sample array extended in place from an iterator of known
//! length — and the [`Track`]s that take the samples, reserved and finished as `Tracks`
//! reserves and finishes them.
//!
//! What differs between the dialects stays in each crate's `fast.rs`: where a record's numbers
//! sit and how its header is checked (`load`), which list a station has, and what the notes
//! need besides. The one difference in the conversion, whether an error byte of 0 is a good
//! one (LIBERTY's) or only a space (FASTRAK's), is the `ZERO_OK` parameter of [`convert`], a
//! constant so that each dialect gets its own copy of the loop without a test per record.
//! Every helper is `#[inline(always)]`: they run once per record, and a call costs more than
//! their work (callgrind on the readers' bench takes).

#![allow(
    clippy::inline_always,
    reason = "the record loops' helpers run once per record, and a call costs more than their work"
)]
#![allow(
    clippy::needless_bitwise_bool,
    reason = "the conditions are cheap and computed anyway: `&` keeps the loops free of branches"
)]

use glam::{DQuat, DVec3};
use kokkaku_model::Sensor;

use crate::rotation::quat_from_euler_zyx_deg;
use crate::stations::orientation_to_canonical;

/// Frames of a block, and records of one station converted together: the stage buffers stay
/// within L1, the block's bytes within L1 or L2.
pub const CHUNK: usize = 64;

/// Orientation kind of [`convert`]: none in the record.
pub const NONE: u8 = 0;
/// Orientation kind of [`convert`]: a quaternion `w, x, y, z`.
pub const QUATERNION: u8 = 1;
/// Orientation kind of [`convert`]: Euler angles `azimuth, elevation, roll` in degrees.
pub const EULER: u8 = 2;

/// `N` little-endian floats at `at` of a record's body, as the decoders read each: one bounds
/// check for the item (`None` past the end, which a body of the plan's width never reaches;
/// the general path would then read the record).
#[inline(always)]
pub fn floats<const N: usize>(body: &[u8], at: usize) -> Option<[f64; N]> {
    let b = body.get(at..at + 4 * N)?;
    let mut out = [0.0; N];
    for (o, w) in out.iter_mut().zip(b.chunks_exact(4)) {
        *o = f64::from(f32::from_le_bytes([w[0], w[1], w[2], w[3]]));
    }
    Some(out)
}

/// Loads one record's numbers into slot `i` of the stage: the position at `position` (zeros
/// without one) and the orientation of kind `K` at `o`, as each dialect's `load` reads them
/// once its header is checked; `None` when the body is too short for them.
#[inline(always)]
pub fn load_numbers<const K: u8>(
    body: &[u8],
    position: Option<usize>,
    o: usize,
    st: &mut Stage,
    i: usize,
) -> Option<()> {
    st.position[i] = match position {
        Some(p) => floats::<3>(body, p)?,
        None => [0.0; 3],
    };
    st.numbers[i] = match K {
        QUATERNION => floats::<4>(body, o)?,
        EULER => {
            let [a, b, c] = floats::<3>(body, o)?;
            [a, b, c, 0.0]
        }
        _ => [0.0; 4],
    };
    Some(())
}

/// `true` when every value is finite: `v · 0` is a zero for a finite value and NaN for an
/// infinite or NaN one, so the sum is zero exactly then (`is_finite` on each, without a
/// compare and branch per value).
///
/// ```
/// use kokkaku_readkit::clean_stream::all_finite;
///
/// assert!(all_finite(&[1.0, -0.0, 1e300]));
/// assert!(!all_finite(&[1.0, f64::NAN]) && !all_finite(&[f64::NEG_INFINITY]));
/// ```
#[inline(always)]
pub fn all_finite(values: &[f64]) -> bool {
    values.iter().fold(0.0, |s, v| s + v * 0.0) == 0.0
}

/// [`sane_orientation`](crate::polhemus::sane_orientation) without a branch: the same
/// operations, the result chosen by a mask.
#[inline(always)]
pub fn sane(q: DQuat) -> (DQuat, bool) {
    let len = q.length();
    let ok = all_finite(&q.to_array()) & (0.5..2.0).contains(&len);
    let unit = q * len.recip();
    (if ok { unit } else { DQuat::IDENTITY }, ok)
}

/// One station's sample arrays as `Tracks` builds them.
#[derive(Debug)]
pub struct Track {
    /// The station's number.
    pub station: u8,
    /// Positions, in the canonical axes.
    pub positions: Vec<DVec3>,
    /// Orientations in the canonical frame, when the records carry them.
    pub orientations: Option<Vec<DQuat>>,
    /// Whether each sample is valid.
    pub valid: Vec<bool>,
    /// Each record's error byte.
    pub status: Vec<u8>,
}

impl Track {
    /// A station's empty track as `Tracks::add_station`, its first push and its reservation
    /// leave it: a capacity of `max(the first push's, per)` in every array.
    #[inline]
    pub fn new(station: u8, oriented: bool, per: usize) -> Track {
        let mut t = Track {
            station,
            positions: Vec::new(),
            orientations: oriented.then(Vec::new),
            valid: Vec::new(),
            status: Vec::new(),
        };
        t.positions.reserve(1);
        t.positions.reserve_exact(per);
        if let Some(o) = t.orientations.as_mut() {
            o.reserve(1);
            o.reserve_exact(per);
        }
        t.valid.reserve(1);
        t.valid.reserve_exact(per);
        t.status.reserve(1);
        t.status.reserve_exact(per);
        t
    }
}

/// The stage buffers of one chunk: what a dialect's `load` fills, [`convert`] reads.
#[derive(Debug)]
pub struct Stage {
    /// Positions as the file gives them.
    pub position: [[f64; 3]; CHUNK],
    /// The orientation's numbers as the file gives them (Euler angles in the first three).
    pub numbers: [[f64; 4]; CHUNK],
    /// Each record's error byte.
    pub error: [u8; CHUNK],
    /// Each record's timestamp, for a dialect whose list has one.
    pub stamp: [u32; CHUNK],
    /// Whether each orientation is sane ([`convert`]'s own).
    pub q_ok: [bool; CHUNK],
}

impl Stage {
    /// Empty stage buffers, on the heap (they are a few KiB).
    #[inline]
    pub fn boxed() -> Box<Stage> {
        Box::new(Stage {
            position: [[0.0; 3]; CHUNK],
            numbers: [[0.0; 4]; CHUNK],
            error: [0; CHUNK],
            stamp: [0; CHUNK],
            q_ok: [false; CHUNK],
        })
    }
}

/// The sums over a take's samples the notes need.
#[derive(Clone, Copy, Debug, Default)]
pub struct Totals {
    /// The largest coordinate magnitude of any valid sample, in file units (`Tracks::reach`).
    pub reach: f64,
    /// Records whose error byte is not a good one.
    pub flagged: usize,
}

/// Converts a loaded chunk of `m` records as the general path converts each record, and
/// appends them to the track: the numbers of orientation kind `K` ([`NONE`], [`QUATERNION`],
/// [`EULER`]) made sane and turned to the canonical frame, `Tracks::push`'s validity (an error
/// byte of a space, or of 0 too when `ZERO_OK`), reach and axis turn, the unit as
/// `Tracks::finish` applies it (`scale` 1 changes nothing). Each array is extended from an
/// iterator of known length, written in place without a capacity test per sample.
#[inline(always)]
pub fn convert<const K: u8, const ZERO_OK: bool>(
    scale: f64,
    m: usize,
    st: &mut Stage,
    t: &mut Track,
    totals: &mut Totals,
) {
    let m = m.min(CHUNK);
    let Stage {
        position,
        numbers,
        error,
        q_ok,
        ..
    } = st;
    if let Some(o) = t.orientations.as_mut() {
        o.extend((0..m).map(|i| {
            let [a, b, c, d] = numbers[i];
            let (q, ok) = match K {
                QUATERNION => sane(DQuat::from_xyzw(b, c, d, a)),
                EULER => sane(quat_from_euler_zyx_deg(a, b, c)),
                _ => (DQuat::IDENTITY, true),
            };
            q_ok[i] = ok;
            orientation_to_canonical(q)
        }));
    } else {
        q_ok[..m].fill(true);
    }
    let mut reach = totals.reach;
    let mut flagged = 0;
    t.valid.extend((0..m).map(|i| {
        let e = error[i];
        let ok_error = (ZERO_OK & (e == 0)) | (e == b' ');
        flagged += usize::from(!ok_error);
        let valid = ok_error & all_finite(&position[i]) & q_ok[i];
        // A valid sample's numbers are finite; an invalid one counts as 0, which never
        // raises the reach (`Tracks::push` skips it).
        let r = if valid {
            DVec3::from_array(position[i]).abs().max_element()
        } else {
            0.0
        };
        reach = if r > reach { r } else { reach };
        valid
    }));
    totals.reach = reach;
    totals.flagged += flagged;
    t.positions.extend(
        position[..m]
            .iter()
            .map(|&[x, y, z]| DVec3::new(-y, -z, x) * scale),
    );
    t.status.extend_from_slice(&error[..m]);
}

/// The tracks as `Tracks::finish` gives them: sorted by station, named by their number, and
/// padded to `frames` (stations missing from a cut last frame).
#[inline]
pub fn finish(mut tracks: Vec<Track>, frames: usize) -> Vec<Sensor> {
    tracks.sort_by_key(|t| t.station);
    tracks
        .into_iter()
        .map(|mut t| {
            if t.positions.len() < frames {
                t.positions.resize(frames, DVec3::ZERO);
                if let Some(o) = t.orientations.as_mut() {
                    o.resize(frames, DQuat::IDENTITY);
                }
                t.valid.resize(frames, false);
                t.status.resize(frames, 0);
            }
            Sensor {
                name: t.station.to_string(),
                positions: t.positions,
                orientations: t.orientations,
                valid: t.valid,
                status: Some(t.status),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::polhemus::sane_orientation;

    #[test]
    fn the_branch_free_sanity_is_sane_orientation() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let special = [
            0.0,
            -0.0,
            0.5,
            1.0,
            2.0,
            -2.0,
            f64::NAN,
            f64::INFINITY,
            1e-300,
        ];
        for _ in 0..20_000 {
            let c: [f64; 4] = std::array::from_fn(|_| match next() % 4 {
                0 => special[(next() % special.len() as u64) as usize],
                _ => (next() % 4001) as f64 / 2000.0 - 1.0,
            });
            let q = DQuat::from_xyzw(c[0], c[1], c[2], c[3]);
            assert_eq!(
                format!("{:?}", sane(q)),
                format!("{:?}", sane_orientation(q))
            );
            assert_eq!(all_finite(&c), c.iter().all(|v| v.is_finite()), "{c:?}");
        }
    }

    #[test]
    fn a_zero_error_byte_is_good_only_where_the_dialect_says() {
        let mut st = Stage::boxed();
        st.position[..3].fill([1.0, 2.0, -3.0]);
        st.error[..3].copy_from_slice(&[b' ', 0, b'E']);
        let mut totals = Totals::default();
        let mut fastrak = Track::new(1, false, 3);
        convert::<NONE, false>(1.0, 3, &mut st, &mut fastrak, &mut totals);
        assert_eq!(fastrak.valid, [true, false, false]);
        assert_eq!(totals.flagged, 2);
        let mut liberty = Track::new(1, false, 3);
        convert::<NONE, true>(1.0, 3, &mut st, &mut liberty, &mut totals);
        assert_eq!(liberty.valid, [true, true, false]);
        assert_eq!(totals.flagged, 3);
        assert_eq!(totals.reach.to_bits(), 3.0f64.to_bits());
        assert_eq!(liberty.positions[0], DVec3::new(-2.0, 3.0, 1.0));
    }
}
