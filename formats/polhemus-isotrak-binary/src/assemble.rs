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
use kokkaku_readkit::stations::{TrackLimit, orientation_to_canonical};

use crate::parse::{Record, WIRE, decode};
use crate::reader::fault;

/// Records one fast block holds at most: every station of a frame (at most 15) times the
/// frames that fit. 240 samples are 21 KB of buffers, within L1 beside the input.
const BLOCK_RECORDS: usize = 240;

/// A quaternion of counts shorter than this (half a unit; a zero one) is no orientation.
const SHORTEST: f64 = 0.5 * 32767.0;

/// One record converted: canonical frame, metres, the raw quaternion not yet normalised.
#[derive(Clone, Copy, Debug)]
struct Raw {
    position: DVec3,
    /// `(q1, q2, q3, q0)` in counts.
    quaternion: DQuat,
    status: u8,
}

/// A record's position in the canonical frame and metres, and its quaternion in counts:
/// what the reader did before normalising.
#[inline]
fn raw(r: &Record, per_metre: f64) -> Raw {
    let [x, y, z] = r.position.map(|c| f64::from(c) * per_metre);
    let [w, qx, qy, qz] = r.quaternion.map(f64::from);
    Raw {
        // The tracker frame turned to the canonical one (`native_to_canonical_axes`).
        position: DVec3::new(-y, -z, x),
        quaternion: DQuat::from_xyzw(qx, qy, qz, w),
        status: r.status,
    }
}

/// The canonical orientation of a raw quaternion and whether it is one: normalised when at
/// least half a unit long, else the identity. Written without a branch on the length, so
/// that a loop of them overlaps its square roots and divisions.
#[inline]
fn normalise(q: DQuat) -> (DQuat, bool) {
    let len = q.length();
    let sane = len > SHORTEST;
    let q = if sane {
        q * len.recip()
    } else {
        DQuat::IDENTITY
    };
    (orientation_to_canonical(q), sane)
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
    /// `(track, station)` of the current frame's samples in the order they came.
    order: Vec<(u8, u8)>,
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
                valid: [false; BLOCK_RECORDS],
                status: [0; BLOCK_RECORDS],
            }),
        }
    }

    /// Adds one good record the way `Tracks::push` adds its sample; returns whether its
    /// status flags a fault.
    pub(crate) fn push(&mut self, r: &Record) -> Result<bool, TrackLimit> {
        let raw = raw(r, self.per_metre);
        let (orientation, sane) = normalise(raw.quaternion);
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
        track.orientations.push(orientation);
        track.valid.push(!bad && sane);
        track.status.push(raw.status);
        self.order.push((t as u8, r.station));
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
            for (k, &(_, station)) in self.order.iter().enumerate() {
                let Some(r) = wires.next().and_then(decode) else {
                    fast.stopped = true;
                    break 'frames;
                };
                if r.station != station {
                    fast.stopped = true;
                    break 'frames;
                }
                let raw = raw(&r, per_metre);
                let i = k * most + frames;
                let bad = fault(raw.status);
                in_frame += usize::from(bad);
                block.position[i] = raw.position;
                block.orientation[i] = raw.quaternion;
                block.valid[i] = !bad;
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
            for (q, valid) in block.orientation[span.clone()]
                .iter_mut()
                .zip(&mut block.valid[span.clone()])
            {
                let (o, sane) = normalise(*q);
                *q = o;
                *valid &= sane;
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
