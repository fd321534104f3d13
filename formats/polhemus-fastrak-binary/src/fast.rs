//! The clean-stream fast path: a take whose records all follow each other at the layout's period
//! from the first byte to the last, every frame in the first frame's station order (the last frame
//! may stop early), is read a block of frames at a time, station after station within the block,
//! straight into the sample arrays.
//!
//! Record by record through readkit's `Tracks`, the bookkeeping of one sample (station lookup,
//! frame test, limit test, padding test, the unit applied in a second pass over the positions) cost
//! about as much as decoding it, and the decoder's walk over the layout's optional places cost more
//! than the numbers. A clean stream needs none of it: where each station's records sit is known
//! from the first frame, so the stream is read in blocks of [`CHUNK`] frames, each station's
//! records of the block in two stages — the bytes checked and the numbers loaded into arrays, then
//! the conversion (orientation, sanity, unit, axes) without branches, each sample array extended in
//! place from an iterator of known length — into arrays reserved exactly as `Tracks` reserves them.
//! The block's bytes stay in the cache while its stations take their records in turn (a whole
//! station at a time strode through the input and waited on memory). Anything else (damage, a cut
//! record, a station out of order, a limit, a matrix list) makes [`clean`] give up, and the reader
//! takes the general path, which names every fault; a property test (`reader::tests`) holds the
//! reader equal to the one before this path (`reference.rs`), capacities included.

#![allow(
    clippy::inline_always,
    reason = "the record loops' helpers run once per record; with `#[inline]` alone, 0.23M more instructions a read (callgrind, the bench's take)"
)]
#![allow(
    clippy::needless_bitwise_bool,
    reason = "the conditions are cheap and computed anyway: `&` keeps the loops free of branches"
)]

use kokkaku_model::{ReadOptions, Sensor};
use kokkaku_readkit::clean_stream::{
    CHUNK, EULER, NONE, QUATERNION, Stage, Totals, Track, convert, finish, load_numbers,
};

use crate::parse::{Orientation, Places, Plan, error_byte, station_number};

/// What a clean stream reads as: the sensors sorted by station, positions in the canonical
/// axes (in metres when the unit was known, else in file units), and what the notes count.
pub(crate) struct Clean {
    pub(crate) sensors: Vec<Sensor>,
    /// The largest coordinate magnitude of any valid sample, in file units (`Tracks::reach`).
    pub(crate) reach: f64,
    /// Records whose error byte is not a space.
    pub(crate) flagged: usize,
}

/// Station number per station character, 0 for a byte that is none (`station_number`).
static STATIONS: [u8; 256] = {
    let mut t = [0u8; 256];
    let mut c = 0;
    while c < 256 {
        t[c] = match c as u8 {
            b @ b'1'..=b'9' => b - b'0',
            b @ b'A'..=b'F' => b - b'A' + 10,
            b @ b'a'..=b'f' => b - b'a' + 10,
            _ => 0,
        };
        c += 1;
    }
    t
};

/// Where one station's records are.
struct Records<'a> {
    input: &'a [u8],
    period: usize,
    first: usize,
    stride: usize,
    count: usize,
    station: u8,
}

/// Loads records `from..from + m` of a station into the stage, the orientation numbers of
/// kind `K` at `o`; `None` for one that is not a good record of the station (`quick_header`
/// and `Plan::decode` would not take it).
#[inline(always)]
fn load<const K: u8>(
    r: &Records<'_>,
    places: &Places,
    o: usize,
    from: usize,
    m: usize,
    st: &mut Stage,
) -> Option<()> {
    for i in 0..m {
        let at = r.first + (from + i) * r.stride;
        let [b'0', s, e, body @ ..] = r.input.get(at..at + r.period)? else {
            return None;
        };
        if STATIONS[usize::from(*s)] != r.station || !error_byte(*e) {
            return None;
        }
        for &c in &places.crlf {
            if body.get(c..c + 2) != Some(b"\r\n") {
                return None;
            }
        }
        load_numbers::<K>(body, places.position, o, st, i)?;
        st.error[i] = *e;
    }
    Some(())
}

/// Reads a station's records `from..` (at most [`CHUNK`]) into its track.
fn chunk(
    r: &Records<'_>,
    places: &Places,
    scale: f64,
    from: usize,
    st: &mut Stage,
    t: &mut Track,
    totals: &mut Totals,
) -> Option<()> {
    let m = r.count.saturating_sub(from).min(CHUNK);
    match places.orientation {
        Orientation::Quaternion(o) => {
            load::<QUATERNION>(r, places, o, from, m, st)?;
            convert::<QUATERNION, false>(scale, m, st, t, totals);
        }
        Orientation::Euler(o) => {
            load::<EULER>(r, places, o, from, m, st)?;
            convert::<EULER, false>(scale, m, st, t, totals);
        }
        Orientation::None => {
            load::<NONE>(r, places, 0, from, m, st)?;
            convert::<NONE, false>(scale, m, st, t, totals);
        }
    }
    Some(())
}

/// Reads `input` as a clean stream of `period`-byte records decoded by `plan`, the positions
/// multiplied by `scale` when given; `None` when the stream is not clean, a reader limit
/// would be reached or the list is a matrix one (the general path then reads it, and says
/// what it met).
pub(crate) fn clean(
    input: &[u8],
    plan: &Plan,
    period: usize,
    scale: Option<f64>,
    opts: &ReadOptions,
) -> Option<Clean> {
    if period <= 3 || !input.len().is_multiple_of(period) {
        return None;
    }
    let places = plan.places()?;
    let records = input.len() / period;
    // The first frame: the records up to the first repeated station.
    let mut seen = [false; 256];
    let mut order = Vec::new();
    for r in 0..records {
        let rec = &input[r * period..];
        let station = station_number(rec[1]).filter(|_| rec[0] == b'0')?;
        if seen[usize::from(station)] {
            break;
        }
        seen[usize::from(station)] = true;
        order.push(station);
    }
    let n = order.len();
    // A single frame is left to the general path (`Tracks` reserves nothing then).
    if records <= n || n > opts.max_sensors.min(255) {
        return None;
    }
    let (full, rem) = (records / n, records % n);
    let frames = full + usize::from(rem > 0);
    if frames > opts.max_frames {
        return None;
    }
    // What `Tracks::with_hint(records)` reserves for each station when the first frame ends.
    let per = full.min(opts.max_frames) + 1;
    let mut st = Stage::boxed();
    let mut totals = Totals::default();
    let oriented = places.orientation != Orientation::None;
    let mut tracks: Vec<Track> = order
        .iter()
        .map(|&s| Track::new(s, oriented, per))
        .collect();
    let records_of = |k: usize| Records {
        input,
        period,
        first: k * period,
        stride: n * period,
        count: full + usize::from(k < rem),
        station: order[k],
    };
    let scale = scale.unwrap_or(1.0);
    // A block of frames at a time, station after station within it: the block's bytes
    // (about 32 KB for 15 stations) stay in the cache while each station takes its records,
    // where a whole station at a time strode through the input and waited on memory.
    let mut from = 0;
    while from < frames {
        for (k, t) in tracks.iter_mut().enumerate() {
            chunk(
                &records_of(k),
                &places,
                scale,
                from,
                &mut st,
                t,
                &mut totals,
            )?;
        }
        from += CHUNK;
    }
    let sensors = finish(tracks, frames);
    Some(Clean {
        sensors,
        reach: totals.reach,
        flagged: totals.flagged,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn station_characters_number_as_the_rule_does() {
        for c in 0..=255u8 {
            assert_eq!(
                STATIONS[usize::from(c)],
                station_number(c).unwrap_or(0),
                "{c}"
            );
        }
    }
}
