//! A take as read from a file: per sensor a time series of position, orientation and validity,
//! all in the canonical frame (right-handed, y up, metres).

use std::collections::BTreeMap;

use glam::{DQuat, DVec3};

use crate::frame::{AxisConvention, LengthUnit};

/// One sensor (station, bird, segment, marker) of a take.
#[derive(Clone, Debug, PartialEq)]
pub struct Sensor {
    /// The sensor's name or station id exactly as the file gives it (`S1`, `2`, `RFWT`).
    pub name: String,
    /// Position per frame, canonical frame, metres. Invalid samples hold whatever the file had
    /// (converted), so nothing is lost; consult [`valid`](Self::valid) before using one.
    pub positions: Vec<DVec3>,
    /// Orientation per frame (sensor frame to canonical frame, unit quaternion) where the
    /// dialect has one; `None` for positions-only dialects.
    pub orientations: Option<Vec<DQuat>>,
    /// Per-frame validity: `false` for a dropout the reader could see (an error byte, a zero
    /// record, a missing cell). The engine adds its own cleaning on top.
    pub valid: Vec<bool>,
    /// The device's raw status byte per frame where the dialect has one (Polhemus error byte,
    /// Ascension quality), kept so that no information is dropped.
    pub status: Option<Vec<u8>>,
}

impl Sensor {
    /// A sensor with `frames` samples at the origin, identity orientation where `oriented`,
    /// all valid: a starting point that readers fill in.
    ///
    /// ```
    /// let s = kokkaku_model::Sensor::new("S1", 3, true);
    /// assert_eq!(s.positions.len(), 3);
    /// assert!(s.orientations.is_some());
    /// ```
    pub fn new(name: impl Into<String>, frames: usize, oriented: bool) -> Self {
        Sensor {
            name: name.into(),
            positions: vec![DVec3::ZERO; frames],
            orientations: oriented.then(|| vec![DQuat::IDENTITY; frames]),
            valid: vec![true; frames],
            status: None,
        }
    }

    /// Number of frames this sensor holds.
    pub fn frames(&self) -> usize {
        self.positions.len()
    }

    /// Number of samples marked invalid.
    ///
    /// ```
    /// let mut s = kokkaku_model::Sensor::new("S1", 4, false);
    /// s.valid[2] = false;
    /// assert_eq!(s.invalid_count(), 1);
    /// ```
    pub fn invalid_count(&self) -> usize {
        self.valid.iter().filter(|v| !**v).count()
    }
}

/// The smallest squared length of a quaternion whose length is within `1e-6` of one, as
/// `(q.length() - 1.0).abs() <= 1e-6` computes it in `f64`: `sqrt` and the subtraction are
/// correctly rounded and monotone, so the lengths accepted are exactly the squared lengths from
/// this bound to [`UNIT_LENGTH_SQUARED_MAX`] (the test `squared_bounds_match_the_length_test`
/// walks the ulps around both).
const UNIT_LENGTH_SQUARED_MIN: f64 = f64::from_bits(0x3fef_fffb_ce42_3b03);
/// The largest squared length whose length is within `1e-6` of one (see
/// [`UNIT_LENGTH_SQUARED_MIN`]).
const UNIT_LENGTH_SQUARED_MAX: f64 = f64::from_bits(0x3ff0_0002_18df_05ae);

/// `true` where `(q.length() - 1.0).abs() > 1e-6` is `false`, without the square root.
#[inline]
fn unit_enough(q: DQuat) -> bool {
    unit_length_squared(q.length_squared())
}

/// `true` where `(l2.sqrt() - 1.0).abs() > 1e-6` is `false`: a NaN passes, as it passes that
/// test.
#[inline]
fn unit_length_squared(l2: f64) -> bool {
    l2.is_nan() || (UNIT_LENGTH_SQUARED_MIN..=UNIT_LENGTH_SQUARED_MAX).contains(&l2)
}

/// `DVec3::is_finite` without the short circuit, so that a loop over samples has no branch.
#[inline]
fn finite(p: DVec3) -> bool {
    p.x.is_finite() & p.y.is_finite() & p.z.is_finite()
}

impl Sensor {
    /// Whether a valid sample's position keeps the invariants of
    /// [`Recording::check_invariants`]: finite. Branch-free, for callers that test samples
    /// they read anyway (see [`Recording::is_shaped`]).
    #[inline]
    pub fn sound_position(p: DVec3) -> bool {
        finite(p)
    }

    /// Whether a valid sample's orientation keeps the invariants: a unit quaternion within
    /// `1e-6` in length (a NaN passes this test, as it always has; its position may not).
    #[inline]
    pub fn sound_orientation(q: DQuat) -> bool {
        unit_enough(q)
    }

    /// `true` when every channel holds `n` samples.
    fn shaped(&self, n: usize) -> bool {
        self.positions.len() == n
            && self.valid.len() == n
            && self.status.as_ref().is_none_or(|st| st.len() == n)
            && self.orientations.as_ref().is_none_or(|o| o.len() == n)
    }

    /// `true` when every channel holds `n` samples and every valid sample is sound (finite
    /// position, unit orientation): one pass over the samples, no early exit, no branch.
    fn plainly_sound(&self, n: usize) -> bool {
        if !self.shaped(n) {
            return false;
        }
        let bad = match &self.orientations {
            Some(o) => self
                .positions
                .iter()
                .zip(o)
                .zip(&self.valid)
                .fold(false, |bad, ((p, q), v)| {
                    bad | (*v & !(finite(*p) & unit_enough(*q)))
                }),
            None => self
                .positions
                .iter()
                .zip(&self.valid)
                .fold(false, |bad, (p, v)| bad | (*v & !finite(*p))),
        };
        !bad
    }

    /// The invariants of [`Recording::check_invariants`] for this sensor, one after the other:
    /// the first violation, described.
    fn first_violation(&self, n: usize) -> Result<(), String> {
        if self.positions.len() != n || self.valid.len() != n {
            return Err(format!(
                "sensor `{}` has {} frames, not {n}",
                self.name,
                self.frames()
            ));
        }
        if let Some(o) = &self.orientations {
            if o.len() != n {
                return Err(format!(
                    "sensor `{}` has {} orientations",
                    self.name,
                    o.len()
                ));
            }
            if let Some(i) = o
                .iter()
                .zip(&self.valid)
                .position(|(q, v)| *v && !unit_enough(*q))
            {
                return Err(format!(
                    "sensor `{}` frame {i}: orientation not unit",
                    self.name
                ));
            }
        }
        if let Some(st) = &self.status
            && st.len() != n
        {
            return Err(format!(
                "sensor `{}` has {} status bytes",
                self.name,
                st.len()
            ));
        }
        if let Some(i) = self
            .positions
            .iter()
            .zip(&self.valid)
            .position(|(p, v)| *v && !p.is_finite())
        {
            return Err(format!(
                "sensor `{}` frame {i}: valid but not finite",
                self.name
            ));
        }
        Ok(())
    }
}

/// What a reader converted from on the way to the canonical frame.
#[derive(Clone, Debug, PartialEq)]
pub struct SourceFrame {
    /// The file's length unit.
    pub unit: LengthUnit,
    /// How the file's axes lie in the canonical frame.
    pub axes: AxisConvention,
    /// `true` when the file itself says (a units line, a header); `false` when the reader
    /// assumed its dialect's convention (trackers' native frame, say).
    pub declared: bool,
    /// A human description of the source frame, e.g. `x forward, y right, z down (Polhemus
    /// source frame)`.
    pub description: String,
}

impl SourceFrame {
    /// Already canonical: metres, right-handed, y up.
    ///
    /// ```
    /// let f = kokkaku_model::SourceFrame::canonical();
    /// assert_eq!(f.unit, kokkaku_model::LengthUnit::Metres);
    /// ```
    pub fn canonical() -> Self {
        SourceFrame {
            unit: LengthUnit::Metres,
            axes: AxisConvention::Y_UP,
            declared: false,
            description: "right-handed, y up".into(),
        }
    }
}

/// A whole take: sensors × frames in the canonical frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// The sensors in file order.
    pub sensors: Vec<Sensor>,
    /// Frames per second, if the file says or implies it.
    pub frame_rate: Option<f64>,
    /// What the reader converted from.
    pub source: SourceFrame,
    /// Free metadata from the file (header keys, comments), sorted by key.
    pub metadata: BTreeMap<String, String>,
    /// What the reader repaired or skipped without failing (a resynchronised binary stream, a
    /// short last row), one line each; the CLI reports them as warnings.
    pub reader_notes: Vec<String>,
}

impl Recording {
    /// An empty recording in the given source frame.
    pub fn new(source: SourceFrame) -> Self {
        Recording {
            sensors: Vec::new(),
            frame_rate: None,
            source,
            metadata: BTreeMap::new(),
            reader_notes: Vec::new(),
        }
    }

    /// Number of frames (the longest sensor's; readers keep them equal).
    ///
    /// ```
    /// use kokkaku_model::{Recording, Sensor, SourceFrame};
    /// let mut r = Recording::new(SourceFrame::canonical());
    /// r.sensors.push(Sensor::new("a", 10, false));
    /// assert_eq!(r.frame_count(), 10);
    /// ```
    pub fn frame_count(&self) -> usize {
        self.sensors.iter().map(Sensor::frames).max().unwrap_or(0)
    }

    /// `true` when every sensor carries orientations (a 6-DOF take).
    pub fn has_orientations(&self) -> bool {
        !self.sensors.is_empty() && self.sensors.iter().all(|s| s.orientations.is_some())
    }

    /// Checks the invariants readers promise: every sensor has the same number of frames in
    /// every channel, orientations are unit quaternions, positions are finite where valid.
    /// Returns a description of the first violation.
    pub fn check_invariants(&self) -> Result<(), String> {
        let n = self.frame_count();
        for s in &self.sensors {
            // One branch-free pass over the samples decides whether the sensor is sound; only
            // a sensor that is not goes through the step-by-step check that names the first
            // violation, so the message is the same as ever.
            if !s.plainly_sound(n) {
                s.first_violation(n)?;
            }
        }
        Ok(())
    }

    /// `true` when every channel of every sensor holds [`frame_count`](Self::frame_count)
    /// samples: the part of [`check_invariants`](Self::check_invariants) that does not read
    /// the samples. A caller that reads every valid sample anyway can test it with
    /// [`Sensor::sound_position`] and [`Sensor::sound_orientation`] and call `check_invariants` only when one fails, for the
    /// message.
    pub fn is_shaped(&self) -> bool {
        let n = self.frame_count();
        self.sensors.iter().all(|s| s.shaped(n))
    }

    /// Bytes of heap memory the sample arrays take (for the memory budget).
    pub fn heap_bytes(&self) -> usize {
        self.sensors
            .iter()
            .map(|s| {
                s.positions.capacity() * size_of::<DVec3>()
                    + s.orientations
                        .as_ref()
                        .map_or(0, |o| o.capacity() * size_of::<DQuat>())
                    + s.valid.capacity()
                    + s.status.as_ref().map_or(0, Vec::capacity)
                    + s.name.capacity()
            })
            .sum()
    }
}

/// The frame rate a printed frame period stands for.
///
/// Files print the period rounded (`0.008333` for 120 Hz); the rate is snapped to the whole
/// number of hertz whose period prints the same at the same number of decimals, so 120 Hz
/// reads back as 120, not 120.0048. Otherwise the plain reciprocal.
///
/// ```
/// use kokkaku_model::rate_from_period_text;
/// assert_eq!(rate_from_period_text("0.008333"), Some(120.0));
/// assert_eq!(rate_from_period_text("0.00833333"), Some(120.0));
/// assert_eq!(rate_from_period_text("0.0125"), Some(80.0));
/// assert_eq!(rate_from_period_text("0.0123456"), Some(1.0 / 0.0123456));
/// assert_eq!(rate_from_period_text("0"), None);
/// ```
pub fn rate_from_period_text(period: &str) -> Option<f64> {
    let t = period.trim();
    let seconds: f64 = t.parse().ok()?;
    if !(seconds.is_finite() && seconds > 0.0) {
        return None;
    }
    let decimals = t
        .split_once('.')
        .map_or(0, |(_, d)| d.bytes().take_while(u8::is_ascii_digit).count());
    let half_ulp = 0.5 * 10f64.powi(-i32::try_from(decimals).unwrap_or(i32::MAX)) + 1e-15;
    let whole = (1.0 / seconds).round();
    if whole >= 1.0 && (1.0 / whole - seconds).abs() <= half_ulp {
        Some(whole)
    } else {
        Some(1.0 / seconds)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fifteen_sensors_five_thousand_frames_fit_well_under_ten_megabytes() {
        let mut r = Recording::new(SourceFrame::canonical());
        for i in 0..15 {
            let mut s = Sensor::new(format!("S{i}"), 5000, true);
            s.status = Some(vec![0; 5000]);
            r.sensors.push(s);
        }
        assert!(r.check_invariants().is_ok());
        let bytes = r.heap_bytes();
        assert!(bytes < 5_000_000, "{bytes} bytes");
    }

    #[test]
    fn squared_bounds_match_the_length_test() {
        // `!((l2.sqrt() - 1.0).abs() > 1e-6)`, the test as it was.
        let by_length = |l2: f64| {
            (l2.sqrt() - 1.0).abs().partial_cmp(&1e-6) != Some(std::cmp::Ordering::Greater)
        };
        for bound in [UNIT_LENGTH_SQUARED_MIN, UNIT_LENGTH_SQUARED_MAX] {
            let bits = bound.to_bits();
            for l2 in (bits - 1_000_000..bits + 1_000_000).map(f64::from_bits) {
                assert_eq!(unit_length_squared(l2), by_length(l2), "{l2:e}");
            }
        }
        let edges = [0.0, 0.5, 1.0, 2.0, f64::MAX, f64::INFINITY, f64::NAN];
        for l2 in edges {
            assert_eq!(unit_length_squared(l2), by_length(l2), "{l2:e}");
        }
        assert!(!unit_length_squared(UNIT_LENGTH_SQUARED_MIN.next_down()));
        assert!(unit_length_squared(UNIT_LENGTH_SQUARED_MIN));
        assert!(unit_length_squared(UNIT_LENGTH_SQUARED_MAX));
        assert!(!unit_length_squared(UNIT_LENGTH_SQUARED_MAX.next_up()));
        assert!(unit_enough(DQuat::from_xyzw(0.5, 0.5, 0.5, 0.5)));
        assert!(!unit_enough(DQuat::from_xyzw(0.5, 0.5, 0.5, 0.501)));
    }

    #[test]
    fn invariants_name_the_first_violation() {
        let mut r = Recording::new(SourceFrame::canonical());
        r.sensors.push(Sensor::new("a", 4, true));
        r.sensors.push(Sensor::new("b", 4, true));
        r.sensors.push(Sensor::new("c", 4, false));
        assert!(r.check_invariants().is_ok());
        r.sensors[2].positions[3].y = f64::INFINITY;
        assert_eq!(
            r.check_invariants().unwrap_err(),
            "sensor `c` frame 3: valid but not finite"
        );
        r.sensors[2].valid[3] = false;
        assert!(r.check_invariants().is_ok());
        r.sensors[1].positions[1].x = f64::NAN;
        r.sensors[1].orientations.as_mut().unwrap()[2] = DQuat::from_xyzw(0.0, 0.0, 0.0, 1.1);
        assert_eq!(
            r.check_invariants().unwrap_err(),
            "sensor `b` frame 2: orientation not unit"
        );
        r.sensors[1].status = Some(vec![0; 3]);
        assert_eq!(
            r.check_invariants().unwrap_err(),
            "sensor `b` frame 2: orientation not unit"
        );
        r.sensors[1].orientations.as_mut().unwrap()[2] = DQuat::IDENTITY;
        assert_eq!(
            r.check_invariants().unwrap_err(),
            "sensor `b` has 3 status bytes"
        );
        r.sensors[1].status = None;
        assert_eq!(
            r.check_invariants().unwrap_err(),
            "sensor `b` frame 1: valid but not finite"
        );
        r.sensors[0].orientations.as_mut().unwrap().pop();
        assert_eq!(
            r.check_invariants().unwrap_err(),
            "sensor `a` has 3 orientations"
        );
    }

    #[test]
    fn invariants_catch_ragged_sensors() {
        let mut r = Recording::new(SourceFrame::canonical());
        r.sensors.push(Sensor::new("a", 3, true));
        r.sensors.push(Sensor::new("b", 2, true));
        assert!(r.check_invariants().unwrap_err().contains("`b`"));
        assert!(!r.is_shaped());
    }

    #[test]
    fn shape_and_sample_tests_make_up_the_invariants() {
        let mut r = Recording::new(SourceFrame::canonical());
        r.sensors.push(Sensor::new("a", 4, true));
        r.sensors.push(Sensor::new("b", 4, false));
        assert!(r.is_shaped());
        r.sensors[0].status = Some(vec![0; 3]);
        assert!(!r.is_shaped() && r.check_invariants().is_err());
        r.sensors[0].status = None;
        r.sensors[0]
            .orientations
            .as_mut()
            .unwrap()
            .push(DQuat::IDENTITY);
        assert!(!r.is_shaped() && r.check_invariants().is_err());
        r.sensors[0].orientations.as_mut().unwrap().pop();
        assert!(r.is_shaped());
        assert!(Sensor::sound_orientation(DQuat::from_xyzw(
            0.5, 0.5, 0.5, 0.5
        )));
        let long = DQuat::from_xyzw(0.5, 0.5, 0.5, 0.501);
        assert!(!Sensor::sound_orientation(long));
        assert!(!Sensor::sound_position(DVec3::new(0.0, f64::NAN, 0.0)));
        assert!(!Sensor::sound_position(DVec3::new(f64::INFINITY, 0.0, 0.0)));
        assert!(Sensor::sound_position(DVec3::ONE));
    }
}
