//! Frame assembly for the record loop: the rules of readkit's
//! [`Tracks`](kokkaku_readkit::stations::Tracks) — a repeated station starts a frame, a
//! station missing from a frame gets an invalid sample, the sensor and frame limits — kept
//! here so that whole frames can be appended at once.
//!
//! Record by record through `Tracks`, the bookkeeping of one sample (station lookup, frame
//! test, four pushes with their capacity checks, the reach no reader here needs) cost more
//! than decoding it, and each record's square root and division waited on the one before.
//! Once every station of the current frame is in, the records that follow usually repeat the
//! frame's station order; [`Assembly::fast_frames`] decodes as many such frames as come
//! (up to a block), normalises their quaternions in one loop with no dependence between
//! records, and copies each station's samples in one slice. Anything else (a station out of
//! order, a damaged record, the frame limit near) goes record by record through
//! [`Assembly::push`], which is `Tracks::push` to the letter; the test module of `reader`
//! holds the reader equal to the one built on `Tracks`, capacities included.

use glam::{DQuat, DVec3};
use kokkaku_model::Sensor;
use kokkaku_readkit::stations::TrackLimit;

use crate::parse::{Record, WIRE, decode_expecting, head};
use crate::reader::fault;

/// Records one fast block holds at most: every station of a frame (at most 15) times the
/// frames that fit. 240 samples are 21 KB of buffers, within L1 beside the input.
const BLOCK_RECORDS: usize = 240;

/// A quaternion of counts at most half a unit long (a zero one) is no orientation. The
/// reader took `sqrt(|q|²) > 0.5 · 32767` in floats; `|q|²` is an integer, and the roots of
/// 268,419,072 and 268,419,073 lie 7.6e-6 below and 2.3e-5 above 16383.5, far outside
/// rounding, so the test is exactly `|q|² > 268,419,072` in integers.
const SHORTEST_SQUARED: i64 = 268_419_072;

/// The identity as
/// [`orientation_to_canonical`](kokkaku_readkit::stations::orientation_to_canonical) gives
/// it (signed zeros and all).
const CANONICAL_IDENTITY: DQuat = DQuat::from_xyzw(-0.0, -0.0, 0.0, 1.0);

/// One record converted: canonical frame, metres; the quaternion turned to the canonical
/// frame but not yet normalised.
#[derive(Clone, Copy, Debug)]
struct Raw {
    position: DVec3,
    /// In counts, or [`CANONICAL_IDENTITY`] when too short to be an orientation.
    quaternion: DQuat,
    /// The squared length of `quaternion` (exact: a sum of squared 16-bit integers).
    squared: f64,
    /// `false` for a fault status or no orientation.
    valid: bool,
    status: u8,
}

/// A record's position in the canonical frame and metres, its quaternion in the canonical
/// frame in counts: what the reader computed before normalising.
///
/// Normalising after the axis turn gives the same bits as before it (the turn only moves
/// and negates components, and rounding is symmetric), and a quaternion too short to
/// normalise becomes the identity with length 1, which normalising leaves as it is; so the
/// normalisation is one multiplication by `1 / sqrt(squared)` with no branch.
#[inline]
fn raw(r: &Record, per_metre: f64) -> Raw {
    let [x, y, z] = r.position.map(|c| f64::from(c) * per_metre);
    let [qw, qx, qy, qz] = r.quaternion;
    let squared = [qw, qx, qy, qz]
        .map(|c| i64::from(c) * i64::from(c))
        .iter()
        .sum::<i64>();
    let sane = squared > SHORTEST_SQUARED;
    let (quaternion, squared) = if sane {
        let [qw, qx, qy, qz] = [qw, qx, qy, qz].map(f64::from);
        // `orientation_to_canonical`, negating as floats (so that 0 becomes -0 as there).
        (DQuat::from_xyzw(-qy, -qz, qx, qw), squared as f64)
    } else {
        (CANONICAL_IDENTITY, 1.0)
    };
    Raw {
        // The tracker frame turned to the canonical one (`native_to_canonical_axes`).
        position: DVec3::new(-y, -z, x),
        quaternion,
        squared,
        valid: sane && !fault(r.status),
        status: r.status,
    }
}

/// The unit quaternion of a [`Raw`] one: `q · (1 / |q|)`, as glam's `q * q.length().recip()`.
#[inline]
fn normalise(q: DQuat, squared: f64) -> DQuat {
    q * squared.sqrt().recip()
}

/// One station's samples as they accumulate.
struct Track {
    station: u8,
    positions: Vec<DVec3>,
    orientations: Vec<DQuat>,
    valid: Vec<bool>,
    status: Vec<u8>,
    /// The frame of this station's last sample (`usize::MAX` for none yet).
    last_frame: usize,
}

impl Track {
    /// Extends the arrays with invalid samples up to `frames` (`Tracks`' `pad`).
    fn pad(&mut self, frames: usize) {
        if self.positions.len() >= frames {
            return;
        }
        self.positions.resize(frames, DVec3::ZERO);
        self.orientations.resize(frames, DQuat::IDENTITY);
        self.valid.resize(frames, false);
        self.status.resize(frames, 0);
    }

    /// Room for `frames` samples in every array (`Tracks`' `reserve`).
    fn reserve(&mut self, frames: usize) {
        let more = frames.saturating_sub(self.positions.len());
        self.positions.reserve_exact(more);
        self.orientations.reserve_exact(more);
        self.valid.reserve_exact(more);
        self.status.reserve_exact(more);
    }
}

/// The buffers of one fast block, station-major (`k * frames + f` for the `k`-th station of
/// the order in frame `f`), so that each station's samples leave in one copy. Allocated
/// once per read.
struct Block {
    position: [DVec3; BLOCK_RECORDS],
    orientation: [DQuat; BLOCK_RECORDS],
    /// Squared lengths, then their reciprocal square roots.
    scale: [f64; BLOCK_RECORDS],
    valid: [bool; BLOCK_RECORDS],
    status: [u8; BLOCK_RECORDS],
}

/// Samples gathered into frames, the stations sorted at the end.
pub(crate) struct Assembly {
    tracks: Vec<Track>,
    /// Index into `tracks` per station number; `u8::MAX` for none yet.
    index: [u8; 256],
    /// The frame now being filled.
    frame: usize,
    /// `true` once any sample arrived.
    started: bool,
    max_sensors: usize,
    max_frames: usize,
    /// How many records the input can hold at most, for reserving once the stations of the
    /// first frame are known.
    records_hint: usize,
    /// The track of each of the current frame's samples in the order they came, and the
    /// first two logical bytes a record of its station has (`parse::head`).
    order: Vec<(u8, u16)>,
    /// Metres per count.
    per_metre: f64,
    block: Box<Block>,
}

/// What [`Assembly::fast_frames`] did.
pub(crate) struct Fast {
    /// Whole frames appended.
    pub(crate) frames: usize,
    /// Input bytes they took.
    pub(crate) bytes: usize,
    /// Of their records, how many carry a fault status.
    pub(crate) flagged: usize,
    /// `true` when the record after them did not continue the order (or was not good, or
    /// the input ended): it needs the record-by-record path. `false` with frames appended:
    /// the block was full, come back.
    pub(crate) stopped: bool,
}

impl Assembly {
    /// No samples yet; `Tracks::new(max_sensors, max_frames).with_hint(records_hint)`.
    pub(crate) fn new(
        max_sensors: usize,
        max_frames: usize,
        records_hint: usize,
        per_metre: f64,
    ) -> Self {
        Assembly {
            tracks: Vec::new(),
            index: [u8::MAX; 256],
            frame: 0,
            started: false,
            max_sensors: max_sensors.min(255),
            max_frames,
            records_hint,
            order: Vec::new(),
            per_metre,
            block: Box::new(Block {
                position: [DVec3::ZERO; BLOCK_RECORDS],
                orientation: [DQuat::IDENTITY; BLOCK_RECORDS],
                scale: [0.0; BLOCK_RECORDS],
                valid: [false; BLOCK_RECORDS],
                status: [0; BLOCK_RECORDS],
            }),
        }
    }

    /// Adds one good record the way `Tracks::push` adds its sample; returns whether its
    /// status flags a fault.
    pub(crate) fn push(&mut self, r: &Record) -> Result<bool, TrackLimit> {
        let raw = raw(r, self.per_metre);
        let bad = fault(raw.status);
        let slot = self.index[usize::from(r.station)];
        let t = if slot == u8::MAX {
            self.add_station(r.station)?
        } else {
            usize::from(slot)
        };
        if self.tracks[t].last_frame == self.frame {
            self.next_frame();
        }
        if self.frame >= self.max_frames {
            return Err(TrackLimit::Frames);
        }
        self.started = true;
        let frame = self.frame;
        let track = &mut self.tracks[t];
        if track.positions.len() < frame {
            track.pad(frame);
        }
        track.last_frame = frame;
        track.positions.push(raw.position);
        track
            .orientations
            .push(normalise(raw.quaternion, raw.squared));
        track.valid.push(raw.valid);
        track.status.push(raw.status);
        self.order
            .push((t as u8, head(r.station).unwrap_or(u16::MAX)));
        Ok(bad)
    }

    /// A station not seen before: its track, padded to the current frame.
    #[cold]
    #[inline(never)]
    fn add_station(&mut self, station: u8) -> Result<usize, TrackLimit> {
        if self.tracks.len() >= self.max_sensors {
            return Err(TrackLimit::Sensors);
        }
        let mut track = Track {
            station,
            positions: Vec::new(),
            orientations: Vec::new(),
            valid: Vec::new(),
            status: Vec::new(),
            last_frame: usize::MAX,
        };
        track.pad(self.frame);
        self.index[usize::from(station)] = self.tracks.len() as u8;
        self.tracks.push(track);
        Ok(self.tracks.len() - 1)
    }

    /// Starts the next frame; after the first, reserves every track's arrays once from the
    /// records the input can hold.
    fn next_frame(&mut self) {
        self.frame += 1;
        self.order.clear();
        if self.frame == 1 {
            self.reserve();
        }
    }

    /// The reservation `Tracks` makes when its first frame is complete.
    fn reserve(&mut self) {
        reserve(&mut self.tracks, self.records_hint, self.max_frames);
    }

    /// Appends the whole frames at the start of `input` whose good records repeat the
    /// current frame's station order, when every station is in the current frame (up to one
    /// block, and never up to the frame limit: those go record by record). The same samples,
    /// frames and capacities as [`push`](Self::push) on each record.
    #[inline]
    pub(crate) fn fast_frames(&mut self, input: &[u8]) -> Fast {
        let n = self.tracks.len();
        let mut fast = Fast {
            frames: 0,
            bytes: 0,
            flagged: 0,
            stopped: false,
        };
        if n == 0 || self.order.len() != n {
            return fast;
        }
        // The new frames are `frame + 1 ..= frame + frames`, all below the limit.
        let most = (BLOCK_RECORDS / n).min(self.max_frames.saturating_sub(self.frame + 1));
        let per_metre = self.per_metre;
        let block = &mut *self.block;
        let mut wires = input.chunks_exact(WIRE);
        let mut frames = 0;
        let mut flagged = 0;
        // Decode and convert, the quaternions left raw in the orientation buffer.
        'frames: while frames < most {
            let mut in_frame = 0;
            for (k, &(_, head)) in self.order.iter().enumerate() {
                let Some(r) = wires
                    .next()
                    .and_then(|w| w.first_chunk::<WIRE>())
                    .and_then(|w| decode_expecting(w, head))
                else {
                    fast.stopped = true;
                    break 'frames;
                };
                let raw = raw(&r, per_metre);
                let i = k * most + frames;
                in_frame += usize::from(fault(raw.status));
                block.position[i] = raw.position;
                block.orientation[i] = raw.quaternion;
                block.scale[i] = raw.squared;
                block.valid[i] = raw.valid;
                block.status[i] = raw.status;
            }
            // A frame stopped midway is left to the record-by-record path: only whole frames
            // count, and their records' faults.
            frames += 1;
            flagged += in_frame;
        }
        if frames == 0 {
            return fast;
        }
        if self.frame == 0 {
            reserve(&mut self.tracks, self.records_hint, self.max_frames);
        }
        self.frame += frames;
        for (k, &(t, _)) in self.order.iter().enumerate() {
            let at = k * most;
            let span = at..at + frames;
            // Two loops the compiler vectorises: square roots and divisions two at a time,
            // then the products.
            for s in &mut block.scale[span.clone()] {
                *s = s.sqrt().recip();
            }
            for (q, s) in block.orientation[span.clone()]
                .iter_mut()
                .zip(&block.scale[span.clone()])
            {
                *q *= *s;
            }
            let track = &mut self.tracks[usize::from(t)];
            track.last_frame = self.frame;
            extend_like_pushes(&mut track.positions, &block.position[span.clone()]);
            extend_like_pushes(&mut track.orientations, &block.orientation[span.clone()]);
            extend_like_pushes(&mut track.valid, &block.valid[span.clone()]);
            extend_like_pushes(&mut track.status, &block.status[span]);
        }
        fast.frames = frames;
        fast.bytes = frames * n * WIRE;
        fast.flagged = flagged;
        fast
    }

    /// The sensors sorted by station (named by their number), padded to the same length.
    pub(crate) fn finish(self) -> Vec<Sensor> {
        let frames = if self.started { self.frame + 1 } else { 0 };
        let mut tracks = self.tracks;
        tracks.sort_by_key(|t| t.station);
        tracks
            .into_iter()
            .map(|mut t| {
                t.pad(frames);
                Sensor {
                    name: t.station.to_string(),
                    positions: t.positions,
                    orientations: Some(t.orientations),
                    valid: t.valid,
                    status: Some(t.status),
                }
            })
            .collect()
    }
}

/// Room in every track for its share of `records_hint` records (at most `max_frames`).
fn reserve(tracks: &mut [Track], records_hint: usize, max_frames: usize) {
    if records_hint > 0 {
        let per = (records_hint / tracks.len()).min(max_frames) + 1;
        for track in tracks {
            track.reserve(per);
        }
    }
}

/// `v.extend_from_slice(s)`, growing the capacity as pushing one element at a time would
/// (doubling), so that the recording takes the same memory either way.
#[inline]
fn extend_like_pushes<T: Copy>(v: &mut Vec<T>, mut s: &[T]) {
    while v.capacity() - v.len() < s.len() {
        // Full after `capacity - len` more pushes; the next one doubles the capacity.
        let room = v.capacity() - v.len();
        v.extend_from_slice(&s[..room]);
        v.reserve(1);
        s = &s[room..];
    }
    v.extend_from_slice(s);
}
