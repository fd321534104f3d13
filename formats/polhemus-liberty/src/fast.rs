//! The clean-stream fast path: a take whose records all have the first record's length and follow
//! each other from the first byte to the last, every frame in the first frame's station order (the
//! last frame may stop early), each station's list readable, is read a block of frames at a time,
//! station after station within the block, straight into the sample arrays.
//!
//! Record by record through readkit's `Tracks`, the bookkeeping of one sample (station lookup,
//! frame test, limit test, padding test, the unit applied in a second pass over the positions) and
//! of one record (the station's list looked up, the header through the general checks) cost about
//! as much as decoding it. A clean stream needs none of it: where each station's records sit is
//! known from the first frame, so the stream is read in blocks of [`CHUNK`] frames, each station's
//! records of the block in two stages — the headers checked and the numbers loaded into arrays,
//! then the conversion (orientation, sanity, unit, axes) without branches, each sample array
//! extended in place from an iterator of known length — into arrays reserved exactly as `Tracks`
//! reserves them. The block's bytes stay in the cache while its stations take their records in turn
//! (a whole station at a time strode through the input and waited on memory). Anything else
//! (damage, a cut record, a station out of order, a record of another length, a list that is not
//! found or does not fit, a limit) makes [`clean`] give up, and the reader takes the general path,
//! which names every fault; a property test (`reader::tests`) holds the reader equal to the one
//! before this path (`reference.rs`), capacities included.

#![allow(
    clippy::inline_always,
    reason = "the record loops' helpers run once per record, and a call costs more than their work"
)]
#![allow(
    clippy::needless_bitwise_bool,
    reason = "the conditions are cheap and computed anyway: `&` keeps the loops free of branches"
)]

use glam::{DQuat, DVec3};
use kokkaku_model::{ReadOptions, Sensor};
use kokkaku_readkit::rotation::quat_from_euler_zyx_deg;
use kokkaku_readkit::stations::orientation_to_canonical;

use crate::parse::{Item, MAX_STATION, PREAMBLES, Plan, detect_list, quick_header};
use crate::reader::SizeMeaning;

/// Frames of a block, and records of one station converted together: the stage buffers stay
/// within L1, the block's bytes within L1 or L2.
const CHUNK: usize = 64;

/// What a clean stream reads as: the sensors sorted by station, positions in the canonical
/// axes (in metres when the unit was known, else in file units), and what the notes need.
pub(crate) struct Clean {
    pub(crate) sensors: Vec<Sensor>,
    /// The largest coordinate magnitude of any valid sample, in file units (`Tracks::reach`).
    pub(crate) reach: f64,
    /// Records whose error byte is neither 0 nor a space.
    pub(crate) flagged: usize,
    /// The detected lists, in the order the general path detects them (none with the
    /// `list` option).
    pub(crate) lists: Vec<(u8, usize, Vec<Item>, Plan)>,
    /// The first record's preamble.
    pub(crate) preamble: [u8; 2],
    /// The timestamps of the first station whose list has them.
    pub(crate) stamps: Vec<u32>,
}

/// `N` little-endian floats at `at` of a payload, as `Plan::decode` reads each: one bounds
/// check for the item (`None` past the end, which a payload of the plan's width never
/// reaches).
#[inline(always)]
fn floats<const N: usize>(body: &[u8], at: usize) -> Option<[f64; N]> {
    let b = body.get(at..at + 4 * N)?;
    let mut out = [0.0; N];
    for (o, w) in out.iter_mut().zip(b.chunks_exact(4)) {
        *o = f64::from(f32::from_le_bytes([w[0], w[1], w[2], w[3]]));
    }
    Some(out)
}

/// `true` when every value is finite: `v · 0` is a zero for a finite value and NaN for an
/// infinite or NaN one, so the sum is zero exactly then (`is_finite` on each, without a
/// compare and branch per value).
#[inline(always)]
fn all_finite(values: &[f64]) -> bool {
    values.iter().fold(0.0, |s, v| s + v * 0.0) == 0.0
}

/// `sane_orientation` without a branch: the same operations, the result chosen by a mask.
#[inline(always)]
fn sane(q: DQuat) -> (DQuat, bool) {
    let len = q.length();
    let ok = all_finite(&q.to_array()) & (0.5..2.0).contains(&len);
    let unit = q * len.recip();
    (if ok { unit } else { DQuat::IDENTITY }, ok)
}

/// The orientation kinds as constants, so that each gets its own copy of the loops.
const NONE: u8 = 0;
const QUATERNION: u8 = 1;
const EULER: u8 = 2;

/// One station's sample arrays as `Tracks` builds them.
struct Track {
    station: u8,
    positions: Vec<DVec3>,
    orientations: Option<Vec<DQuat>>,
    valid: Vec<bool>,
    status: Vec<u8>,
}

/// The stage buffers of one chunk.
struct Stage {
    /// Loaded: positions and the orientation's numbers as the file gives them.
    position: [[f64; 3]; CHUNK],
    numbers: [[f64; 4]; CHUNK],
    error: [u8; CHUNK],
    stamp: [u32; CHUNK],
    /// Whether each orientation is sane.
    q_ok: [bool; CHUNK],
}

/// The sums over a take's samples the notes need.
struct Totals {
    reach: f64,
    flagged: usize,
}

/// Where one station's records are, and what a good one's header says.
struct Records<'a> {
    input: &'a [u8],
    period: usize,
    first: usize,
    stride: usize,
    count: usize,
    station: u8,
    size: [u8; 2],
}

/// Loads records `from..from + m` of a station into the stage, its orientation numbers of
/// kind `K` at `o`; `None` for one that is not a good record of the station's length.
#[inline(always)]
fn load<const K: u8>(
    r: &Records<'_>,
    plan: &Plan,
    o: usize,
    from: usize,
    m: usize,
    st: &mut Stage,
) -> Option<()> {
    for i in 0..m {
        let at = r.first + (from + i) * r.stride;
        let rec = r.input.get(at..at + r.period)?;
        let (h, body) = rec.split_first_chunk::<8>()?;
        // `quick_header`, the station and the size the same as the first record's.
        if !PREAMBLES.contains(&&[h[0], h[1]]) || h[2] != r.station || [h[6], h[7]] != r.size {
            return None;
        }
        st.position[i] = match plan.position {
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
        if let Some(t) = plan.timestamp {
            st.stamp[i] = u32::from_le_bytes(*body.get(t..)?.first_chunk::<4>()?);
        }
        st.error[i] = h[4];
    }
    Some(())
}

/// Converts a loaded chunk of `m` records as the general path converts each record, and
/// appends them to the track: `Plan::decode`, the sample's orientation turned to the
/// canonical frame, `Tracks::push`'s reach and axis turn, the unit as `Tracks::finish` applies
/// it (`scale` 1 changes nothing). Each array is extended from an iterator of known length,
/// written in place without a capacity test per sample.
#[inline(always)]
fn convert<const K: u8>(scale: f64, m: usize, st: &mut Stage, t: &mut Track, totals: &mut Totals) {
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
        let ok_error = (e == 0) | (e == b' ');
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

/// A station's empty track as `Tracks::add_station`, its first push and its reservation
/// leave it: a capacity of `max(the first push's, per)` in every array.
fn track(station: u8, oriented: bool, per: usize) -> Track {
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

/// Reads a station's records `from..` (at most [`CHUNK`]) into its track, and their
/// timestamps into `stamps` if given.
#[allow(
    clippy::too_many_arguments,
    reason = "the state of the pass, borrowed apart"
)]
fn chunk(
    r: &Records<'_>,
    plan: &Plan,
    scale: f64,
    from: usize,
    st: &mut Stage,
    t: &mut Track,
    totals: &mut Totals,
    stamps: Option<&mut Vec<u32>>,
) -> Option<()> {
    let m = r.count.saturating_sub(from).min(CHUNK);
    match (plan.quaternion, plan.euler) {
        (Some(o), _) => {
            load::<QUATERNION>(r, plan, o, from, m, st)?;
            convert::<QUATERNION>(scale, m, st, t, totals);
        }
        (None, Some(o)) => {
            load::<EULER>(r, plan, o, from, m, st)?;
            convert::<EULER>(scale, m, st, t, totals);
        }
        (None, None) => {
            load::<NONE>(r, plan, 0, from, m, st)?;
            convert::<NONE>(scale, m, st, t, totals);
        }
    }
    if let Some(s) = stamps {
        s.extend_from_slice(&st.stamp[..m]);
    }
    Some(())
}

/// The tracks as `Tracks::finish` gives them: sorted by station, named by their number, and
/// padded to `frames` (stations missing from a cut last frame).
fn finish(mut tracks: Vec<Track>, frames: usize) -> Vec<Sensor> {
    tracks.sort_by_key(|t| t.station);
    tracks
        .into_iter()
        .map(|mut t| {
            // `Tracks::finish`'s padding of stations missing from a cut last frame.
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

/// Reads `input` as a clean stream, sizes meaning `size`, with the `list` option's list or
/// each station's detected one, the positions multiplied by `scale` when given; `None` when
/// the stream is not clean or a reader limit would be reached (the general path then reads
/// it, and says what it met).
pub(crate) fn clean(
    input: &[u8],
    size: SizeMeaning,
    list: Option<&[Item]>,
    scale: Option<f64>,
    opts: &ReadOptions,
) -> Option<Clean> {
    let h0 = quick_header(input)?;
    let period = size.total(h0);
    if period <= 8 || !input.len().is_multiple_of(period) {
        return None;
    }
    let records = input.len() / period;
    // The first frame: the records up to the first repeated station, each with its plan.
    let mut seen = [false; 256];
    let mut order: Vec<(u8, Plan)> = Vec::new();
    let mut lists = Vec::new();
    for r in 0..records {
        let at = r * period;
        let h = quick_header(&input[at..]).filter(|h| h.size == h0.size)?;
        if seen[usize::from(h.station)] {
            break;
        }
        seen[usize::from(h.station)] = true;
        let body = &input[at + 8..at + period];
        let plan = if let Some(l) = list {
            Plan::new(l)
        } else {
            let l = detect_list(body)?;
            let plan = Plan::new(&l);
            lists.push((h.station, body.len(), l, plan));
            plan
        };
        if plan.width() > body.len() {
            return None;
        }
        order.push((h.station, plan));
    }
    let n = order.len();
    // A single frame is left to the general path (`Tracks` reserves nothing then).
    if records <= n || n > opts.max_sensors.min(255) || n > usize::from(MAX_STATION) {
        return None;
    }
    let (full, rem) = (records / n, records % n);
    let frames = full + usize::from(rem > 0);
    if frames > opts.max_frames {
        return None;
    }
    // What `Tracks::with_hint(records)` reserves for each station when the first frame ends.
    let per = full.min(opts.max_frames) + 1;
    // The general path keeps the timestamps of the first record's station that has them.
    let stamped = order.iter().position(|(_, p)| p.timestamp.is_some());
    let mut stamps = Vec::new();
    let mut st = Box::new(Stage {
        position: [[0.0; 3]; CHUNK],
        numbers: [[0.0; 4]; CHUNK],
        error: [0; CHUNK],
        stamp: [0; CHUNK],
        q_ok: [false; CHUNK],
    });
    let mut totals = Totals {
        reach: 0.0,
        flagged: 0,
    };
    let scale = scale.unwrap_or(1.0);
    let mut tracks: Vec<Track> = order
        .iter()
        .map(|(s, p)| track(*s, p.quaternion.is_some() || p.euler.is_some(), per))
        .collect();
    let records_of = |k: usize| Records {
        input,
        period,
        first: k * period,
        stride: n * period,
        count: full + usize::from(k < rem),
        station: order[k].0,
        size: h0.size.to_le_bytes(),
    };
    // A block of frames at a time, station after station within it: the block's bytes
    // (about 40 KB for 15 stations) stay in the cache while each station takes its records,
    // where a whole station at a time strode through the input and waited on memory.
    let mut from = 0;
    while from < frames {
        for (k, t) in tracks.iter_mut().enumerate() {
            let stamps = (stamped == Some(k)).then_some(&mut stamps);
            let plan = &order[k].1;
            chunk(
                &records_of(k),
                plan,
                scale,
                from,
                &mut st,
                t,
                &mut totals,
                stamps,
            )?;
        }
        from += CHUNK;
    }
    let sensors = finish(tracks, frames);
    Some(Clean {
        sensors,
        reach: totals.reach,
        flagged: totals.flagged,
        lists,
        preamble: h0.preamble,
        stamps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use kokkaku_readkit::polhemus::sane_orientation;

    #[test]
    fn the_branch_free_sanity_is_readkits() {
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
}
