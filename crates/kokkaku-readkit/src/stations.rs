//! Frame assembly for interleaved multi-station streams: records arrive station after station,
//! and a frame is complete when a station repeats. Stations missing from a frame get invalid
//! samples, so no record is dropped and every sensor has the same number of frames.
//!
//! Samples are given in the magnetic trackers' native frame (x forward, y right, z down:
//! [`AxisConvention::TRACKER_Z_DOWN`](kokkaku_model::AxisConvention::TRACKER_Z_DOWN)); the
//! assembler turns positions to the canonical frame as they arrive and applies the length unit
//! in [`Tracks::finish`]. Orientations are stored as given: convert them with
//! [`orientation_to_canonical`] when building the [`Sample`].
//!
//! ```
//! use glam::{DQuat, DVec3};
//! use kokkaku_model::LengthUnit;
//! use kokkaku_readkit::stations::{Sample, Tracks};
//!
//! let mut tracks = Tracks::new(16, 1000);
//! for (station, x) in [(1, 1.0), (2, 2.0), (1, 3.0)] {
//!     let position = DVec3::new(x, 0.0, 0.0);
//!     let s = Sample { station, position, orientation: None, status: b' ', valid: true };
//!     tracks.push(&s).unwrap();
//! }
//! assert_eq!(tracks.frames(), 2);
//! let sensors = tracks.finish(LengthUnit::Metres);
//! assert_eq!(sensors[1].valid, [true, false]);
//! assert_eq!(sensors[0].positions[1], DVec3::new(0.0, 0.0, 3.0));
//! ```

use glam::{DMat3, DQuat, DVec3};
use kokkaku_model::{LengthUnit, ReadOptions, Sensor};

/// One record of one station, in the device's native frame and units.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// Station number as the device numbers it.
    pub station: u8,
    /// Position in native axes and units.
    pub position: DVec3,
    /// Orientation sensor → native frame, if the record carries one.
    pub orientation: Option<DQuat>,
    /// The raw status or error byte.
    pub status: u8,
    /// `false` when the device flagged the sample or it is not a number.
    pub valid: bool,
}

/// A station's samples as they accumulate.
struct Track {
    station: u8,
    sensor: Sensor,
    /// The frame of this station's last sample.
    last_frame: usize,
}

/// Collects samples into frames.
pub struct Tracks {
    list: Vec<Track>,
    /// Index into `list` per station number; `u8::MAX` for none yet.
    index: [u8; 256],
    /// The frame now being filled.
    frame: usize,
    /// `true` once any sample arrived.
    started: bool,
    /// How many sensors may appear.
    max_sensors: usize,
    /// How many frames may appear.
    max_frames: usize,
    /// How many records the input can hold at most, for reserving once the stations of the
    /// first frame are known (bounded by the input, never by a header).
    records_hint: usize,
    /// The largest coordinate magnitude of any valid sample, for unit plausibility.
    reach: f64,
}

/// Why a sample could not be added.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrackLimit {
    /// More stations than the reader limit allows.
    Sensors,
    /// More frames than the reader limit allows.
    Frames,
}

impl TrackLimit {
    /// What was exceeded, as a read error says it: `more than 16 stations`.
    ///
    /// ```
    /// use kokkaku_model::ReadOptions;
    /// use kokkaku_readkit::stations::TrackLimit;
    ///
    /// let opts = ReadOptions { max_sensors: 4, ..ReadOptions::default() };
    /// assert_eq!(TrackLimit::Sensors.message(&opts), "more than 4 stations");
    /// ```
    pub fn message(self, opts: &ReadOptions) -> String {
        match self {
            TrackLimit::Sensors => format!("more than {} stations", opts.max_sensors),
            TrackLimit::Frames => format!("more than {} frames", opts.max_frames),
        }
    }
}

impl Tracks {
    /// No samples yet.
    pub fn new(max_sensors: usize, max_frames: usize) -> Self {
        Tracks {
            list: Vec::new(),
            index: [u8::MAX; 256],
            frame: 0,
            started: false,
            max_sensors: max_sensors.min(255),
            max_frames,
            records_hint: 0,
            reach: 0.0,
        }
    }

    /// The same, reserving room for about `records` records in all once the first frame is
    /// complete (so that the sample arrays grow once instead of doubling).
    #[must_use]
    pub fn with_hint(mut self, records: usize) -> Self {
        self.records_hint = records;
        self
    }

    /// Adds one record; a station already present in the current frame starts a new frame.
    ///
    /// Inlined into the readers' record loops: the common case (a known station, the arrays
    /// reserved) is a few compares and four pushes; new stations and frames go out of line.
    #[inline]
    pub fn push(&mut self, s: &Sample) -> Result<(), TrackLimit> {
        let slot = self.index[usize::from(s.station)];
        let t = if slot == u8::MAX {
            self.add_station(s)?
        } else {
            usize::from(slot)
        };
        if self.list[t].last_frame == self.frame {
            self.next_frame();
        }
        if self.frame >= self.max_frames {
            return Err(TrackLimit::Frames);
        }
        self.started = true;
        let frame = self.frame;
        if s.valid {
            let r = s.position.abs().max_element();
            if r > self.reach && r.is_finite() {
                self.reach = r;
            }
        }
        let track = &mut self.list[t];
        if track.sensor.positions.len() < frame {
            pad(&mut track.sensor, frame);
        }
        track.last_frame = frame;
        let sensor = &mut track.sensor;
        // Axes are turned now, the unit applied in `finish` once it is known.
        sensor.positions.push(native_to_canonical_axes(s.position));
        if let Some(o) = sensor.orientations.as_mut() {
            o.push(s.orientation.unwrap_or(DQuat::IDENTITY));
        }
        sensor.valid.push(s.valid);
        if let Some(st) = sensor.status.as_mut() {
            st.push(s.status);
        }
        Ok(())
    }

    /// A station not seen before: its track, padded to the current frame.
    #[cold]
    #[inline(never)]
    fn add_station(&mut self, s: &Sample) -> Result<usize, TrackLimit> {
        if self.list.len() >= self.max_sensors {
            return Err(TrackLimit::Sensors);
        }
        let mut sensor = Sensor {
            name: s.station.to_string(),
            positions: Vec::new(),
            orientations: s.orientation.map(|_| Vec::new()),
            valid: Vec::new(),
            status: Some(Vec::new()),
        };
        pad(&mut sensor, self.frame);
        self.index[usize::from(s.station)] = self.list.len() as u8;
        self.list.push(Track {
            station: s.station,
            sensor,
            last_frame: usize::MAX,
        });
        Ok(self.list.len() - 1)
    }

    /// Starts the next frame; after the first, reserves every track's arrays once from the
    /// records the input can hold.
    #[inline(never)]
    fn next_frame(&mut self) {
        self.frame += 1;
        if self.frame == 1 && self.records_hint > 0 {
            let per = (self.records_hint / self.list.len()).min(self.max_frames) + 1;
            for track in &mut self.list {
                reserve(&mut track.sensor, per);
            }
        }
    }

    /// Number of frames so far.
    pub fn frames(&self) -> usize {
        if self.started { self.frame + 1 } else { 0 }
    }

    /// The largest coordinate magnitude of any valid sample so far, in file units.
    pub fn reach(&self) -> f64 {
        self.reach
    }

    /// The sensors sorted by station (named by their number), padded to the same length,
    /// converted from the native frame (`TRACKER_Z_DOWN`) in `unit` to the canonical frame.
    pub fn finish(self, unit: LengthUnit) -> Vec<Sensor> {
        let frames = self.frames();
        let mut tracks = self.list;
        tracks.sort_by_key(|t| t.station);
        tracks
            .into_iter()
            .map(|t| {
                let mut s = t.sensor;
                pad(&mut s, frames);
                let m = unit.metres();
                if unit != LengthUnit::Metres {
                    for p in &mut s.positions {
                        *p *= m;
                    }
                }
                s
            })
            .collect()
    }
}

/// Room for `frames` samples in every array of a sensor.
fn reserve(sensor: &mut Sensor, frames: usize) {
    let more = frames.saturating_sub(sensor.positions.len());
    sensor.positions.reserve_exact(more);
    if let Some(o) = sensor.orientations.as_mut() {
        o.reserve_exact(more);
    }
    sensor.valid.reserve_exact(more);
    if let Some(st) = sensor.status.as_mut() {
        st.reserve_exact(more);
    }
}

/// Extends a sensor with invalid samples up to `frames`.
fn pad(sensor: &mut Sensor, frames: usize) {
    let n = sensor.positions.len();
    if n >= frames {
        return;
    }
    sensor.positions.resize(frames, DVec3::ZERO);
    if let Some(o) = sensor.orientations.as_mut() {
        o.resize(frames, DQuat::IDENTITY);
    }
    sensor.valid.resize(frames, false);
    if let Some(st) = sensor.status.as_mut() {
        st.resize(frames, 0);
    }
}

/// A native (x forward, y right, z down) position in units of `metres_per_unit` as a
/// canonical one: `TRACKER_Z_DOWN.position_to_canonical` written out, since it runs once per
/// sample (the test below holds them equal).
///
/// ```
/// use glam::DVec3;
/// use kokkaku_readkit::stations::position_to_canonical;
///
/// let p = position_to_canonical(DVec3::new(1.0, 2.0, 3.0), 0.01);
/// assert!((p - DVec3::new(-0.02, -0.03, 0.01)).length() < 1e-15);
/// ```
#[inline]
pub fn position_to_canonical(p: DVec3, metres_per_unit: f64) -> DVec3 {
    native_to_canonical_axes(p) * metres_per_unit
}

/// The axis turn of [`position_to_canonical`], without the unit.
#[inline]
pub fn native_to_canonical_axes(p: DVec3) -> DVec3 {
    // images: x → +z, y → −x, z → −y
    DVec3::new(-p.y, -p.z, p.x)
}

/// A native (x forward, y right, z down) orientation as a canonical one.
///
/// `TRACKER_Z_DOWN` is a proper rotation, so conjugating by it rotates the quaternion's vector
/// part and keeps its scalar: the same as `rotation_to_canonical`, without a matrix round trip
/// (this runs once per record).
#[inline]
pub fn orientation_to_canonical(q: DQuat) -> DQuat {
    // images: x → +z, y → −x, z → −y
    DQuat::from_xyzw(-q.y, -q.z, q.x, q.w)
}

/// The inverse of [`orientation_to_canonical`].
#[inline]
pub fn orientation_from_canonical(q: DQuat) -> DQuat {
    DQuat::from_xyzw(q.z, -q.x, -q.y, q.w)
}

/// `M·R·Mᵀ` as a quaternion for a proper signed permutation `M` (a right-handed tracker
/// frame): the vector part turns with `M`, the scalar stays. The same as
/// [`AxisConvention::rotation_to_canonical`](kokkaku_model::AxisConvention::rotation_to_canonical)
/// with `M = convention.matrix()`, without the matrix round trip.
///
/// ```
/// use glam::{DMat3, DQuat};
/// use kokkaku_readkit::stations::rotate_quat;
///
/// let q = DQuat::from_rotation_x(0.5);
/// assert!(rotate_quat(DMat3::IDENTITY, q).abs_diff_eq(q, 1e-15));
/// ```
#[inline]
pub fn rotate_quat(m: DMat3, q: DQuat) -> DQuat {
    let v = m * DVec3::new(q.x, q.y, q.z);
    DQuat::from_xyzw(v.x, v.y, v.z, q.w)
}

/// The station number a writer gives each sensor: its name when the names are stations
/// `1..=max` in ascending order, otherwise `1, 2, …` in order. Kept only in ascending order
/// because readers sort by station, and the sensors must come back in the order written.
/// `who` names what numbers the stations in the error (`a record`, `LIBERTY`).
///
/// ```
/// use kokkaku_model::{Recording, Sensor, SourceFrame};
/// use kokkaku_readkit::stations::station_numbers;
///
/// let mut rec = Recording::new(SourceFrame::canonical());
/// for name in ["2", "5"] {
///     rec.sensors.push(Sensor::new(name, 1, false));
/// }
/// assert_eq!(station_numbers(&rec, 15, "a record").unwrap(), [2, 5]);
/// rec.sensors.swap(0, 1);
/// assert_eq!(station_numbers(&rec, 15, "a record").unwrap(), [1, 2]);
/// ```
pub fn station_numbers(
    recording: &kokkaku_model::Recording,
    max: u8,
    who: &str,
) -> Result<Vec<u8>, String> {
    let n = recording.sensors.len();
    if n > usize::from(max) {
        return Err(format!("{n} sensors; {who} numbers at most {max} stations"));
    }
    let named: Vec<Option<u8>> = recording
        .sensors
        .iter()
        .map(|s| {
            s.name
                .trim()
                .parse::<u8>()
                .ok()
                .filter(|s| (1..=max).contains(s))
        })
        .collect();
    let ascending = named
        .windows(2)
        .all(|w| matches!(w, [Some(a), Some(b)] if a < b));
    Ok(if ascending && named.iter().all(Option::is_some) {
        named.into_iter().flatten().collect()
    } else {
        (1..=n as u8).collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use kokkaku_model::{AxisConvention, EulerOrder, quat_from_euler_deg};

    fn sample(station: u8, x: f64) -> Sample {
        Sample {
            station,
            position: DVec3::new(x, 0.0, 0.0),
            orientation: Some(DQuat::IDENTITY),
            status: b' ',
            valid: true,
        }
    }

    #[test]
    fn a_repeated_station_starts_a_frame_and_gaps_are_invalid() {
        let mut t = Tracks::new(16, 100);
        for (st, x) in [(1, 1.0), (2, 2.0), (1, 3.0), (1, 5.0), (2, 6.0)] {
            t.push(&sample(st, x)).unwrap();
        }
        assert_eq!(t.frames(), 3);
        let s = t.finish(LengthUnit::Metres);
        assert_eq!(s.len(), 2);
        assert_eq!(s[1].valid, vec![true, false, true]);
        assert_eq!(s[0].positions[2], DVec3::new(0.0, 0.0, 5.0));
    }

    #[test]
    fn limits_hold() {
        let mut t = Tracks::new(1, 2);
        t.push(&sample(1, 0.0)).unwrap();
        assert_eq!(t.push(&sample(2, 0.0)), Err(TrackLimit::Sensors));
        t.push(&sample(1, 0.0)).unwrap();
        assert_eq!(t.push(&sample(1, 0.0)), Err(TrackLimit::Frames));
    }

    #[test]
    fn fast_position_conversion_matches_the_model() {
        let p = DVec3::new(1.5, -2.25, 3.0);
        for unit in [LengthUnit::Inches, LengthUnit::Centimetres] {
            let a = position_to_canonical(p, unit.metres());
            let b = AxisConvention::TRACKER_Z_DOWN.position_to_canonical(p, unit);
            assert!((a - b).length() < 1e-15, "{a} vs {b}");
        }
    }

    #[test]
    fn fast_orientation_conversion_matches_the_model() {
        let q = quat_from_euler_deg(EulerOrder::Zyx, 30.0, -20.0, 75.0);
        let a = orientation_to_canonical(q);
        let b = AxisConvention::TRACKER_Z_DOWN.rotation_to_canonical(q);
        assert!(a.dot(b).abs() > 1.0 - 1e-12, "{a} vs {b}");
        assert!(orientation_from_canonical(a).dot(q).abs() > 1.0 - 1e-12);
    }
}
