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

use kokkaku_model::{ReadOptions, Sensor};
use kokkaku_readkit::clean_stream::{
    CHUNK, EULER, NONE, QUATERNION, Stage, Totals, Track, convert, finish, load_numbers,
};

use crate::parse::{Item, MAX_STATION, PREAMBLES, Plan, detect_list, quick_header};
use crate::reader::SizeMeaning;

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
        load_numbers::<K>(body, plan.position, o, st, i)?;
        if let Some(t) = plan.timestamp {
            st.stamp[i] = u32::from_le_bytes(*body.get(t..)?.first_chunk::<4>()?);
        }
        st.error[i] = h[4];
    }
    Some(())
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
            convert::<QUATERNION, true>(scale, m, st, t, totals);
        }
        (None, Some(o)) => {
            load::<EULER>(r, plan, o, from, m, st)?;
            convert::<EULER, true>(scale, m, st, t, totals);
        }
        (None, None) => {
            load::<NONE>(r, plan, 0, from, m, st)?;
            convert::<NONE, true>(scale, m, st, t, totals);
        }
    }
    if let Some(s) = stamps {
        s.extend_from_slice(&st.stamp[..m]);
    }
    Some(())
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
    let mut st = Stage::boxed();
    let mut totals = Totals::default();
    let scale = scale.unwrap_or(1.0);
    let mut tracks: Vec<Track> = order
        .iter()
        .map(|(s, p)| Track::new(*s, p.quaternion.is_some() || p.euler.is_some(), per))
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
