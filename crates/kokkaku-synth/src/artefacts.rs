//! Tracker artefacts applied to a clean recording: position and angle noise, dropout bursts
//! (zero records, frozen repeats), hemisphere flips and slow field-distortion drift.
//!
//! They are applied to the recording only, never to the truth, and every affected sample
//! stays marked valid: a reader cannot tell them, so the engine has to detect them. Each
//! burst is logged as an [`ArtefactEvent`] in the truth, so detectors can be scored.

use std::f64::consts::TAU;

use glam::{DQuat, DVec3};
use kokkaku_model::Recording;
use serde::{Deserialize, Serialize};

use crate::rng::Rng;

/// Which artefacts a take gets and how strong they are. All zero is a clean take.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Artefacts {
    /// Position noise, standard deviation per axis, millimetres (trackers: 1–3 mm).
    pub noise_mm: f64,
    /// Orientation noise, standard deviation of a random small rotation, degrees.
    pub angle_noise_deg: f64,
    /// Number of zero-record bursts (1–4 frames on one sensor each): position zero and
    /// orientation identity in the device frame, as trackers emit on a lost sample.
    pub dropouts: usize,
    /// Number of frozen-repeat bursts (3–12 frames on one sensor each): the last good sample
    /// repeated.
    pub frozen: usize,
    /// Number of hemisphere flips: a run of 5–40 frames of one sensor whose position is
    /// negated about the transmitter (the device frame's origin).
    pub flips: usize,
    /// Field-distortion drift: position error in metres at 1 m from the transmitter, growing
    /// with the square of the range and wandering over 8–20 s; orientations turn by half as
    /// many radians.
    pub drift: f64,
}

impl Artefacts {
    /// A clean take.
    pub fn none() -> Self {
        Artefacts::default()
    }

    /// `true` when no artefact is applied.
    pub fn is_none(&self) -> bool {
        *self == Artefacts::default()
    }

    /// The name parts a fixture name carries for these artefacts (`noise-2mm`, `flips`, …).
    pub fn name_parts(&self) -> Vec<String> {
        let mut v = Vec::new();
        if self.noise_mm > 0.0 {
            v.push(format!("noise-{}mm", self.noise_mm));
        }
        if self.angle_noise_deg > 0.0 {
            v.push(format!("angle-noise-{}deg", self.angle_noise_deg));
        }
        if self.dropouts > 0 {
            v.push("zero-records".to_owned());
        }
        if self.frozen > 0 {
            v.push("frozen".to_owned());
        }
        if self.flips > 0 {
            v.push("flips".to_owned());
        }
        if self.drift > 0.0 {
            v.push(format!("drift-{}cm", self.drift * 100.0));
        }
        v
    }
}

/// What kind of burst an [`ArtefactEvent`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ArtefactKind {
    /// Zero records.
    Zero,
    /// Frozen repeats of the sample before `start`.
    Frozen,
    /// Hemisphere flip (negated position).
    Flip,
}

/// One burst of bad samples on one sensor.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ArtefactEvent {
    /// Kind of burst.
    pub kind: ArtefactKind,
    /// Sensor index in file order.
    pub sensor: usize,
    /// First affected frame.
    pub start: usize,
    /// Number of affected frames.
    pub frames: usize,
}

/// Applies `a` to `rec` (canonical frame, origin at the transmitter) and returns the bursts,
/// sorted.
pub(crate) fn apply(
    rec: &mut Recording,
    a: &Artefacts,
    rate_hz: f64,
    rng: &mut Rng,
) -> Vec<ArtefactEvent> {
    let n = rec.frame_count();
    let ns = rec.sensors.len();
    if n == 0 || ns == 0 {
        return Vec::new();
    }
    if a.drift > 0.0 {
        drift(rec, a.drift, rate_hz, &mut rng.fork("drift"));
    }
    let mut noise = rng.fork("noise");
    for s in &mut rec.sensors {
        for p in &mut s.positions {
            if a.noise_mm > 0.0 {
                *p += noise.normal3() * (a.noise_mm / 1000.0);
            }
        }
        if let Some(o) = &mut s.orientations
            && a.angle_noise_deg > 0.0
        {
            for q in o.iter_mut() {
                let w = noise.normal3() * a.angle_noise_deg.to_radians();
                *q = (DQuat::from_scaled_axis(w) * *q).normalize();
            }
        }
    }
    let mut events = Vec::new();
    let mut bursts = rng.fork("bursts");
    let mut burst = |kind, count: usize, lo: usize, hi: usize, events: &mut Vec<ArtefactEvent>| {
        for _ in 0..count {
            let len = (lo + bursts.below(hi - lo + 1))
                .min(n.saturating_sub(2))
                .max(1);
            // Never at frame 0, so that a frozen burst has a sample to repeat.
            let start = 1 + bursts.below(n.saturating_sub(len + 1).max(1));
            let sensor = bursts.below(ns);
            events.push(ArtefactEvent {
                kind,
                sensor,
                start,
                frames: len.min(n - start),
            });
        }
    };
    burst(ArtefactKind::Flip, a.flips, 5, 40, &mut events);
    burst(ArtefactKind::Frozen, a.frozen, 3, 12, &mut events);
    burst(ArtefactKind::Zero, a.dropouts, 1, 4, &mut events);
    for e in &events {
        let s = &mut rec.sensors[e.sensor];
        for f in e.start..e.start + e.frames {
            match e.kind {
                ArtefactKind::Flip => s.positions[f] = -s.positions[f],
                ArtefactKind::Frozen => {
                    s.positions[f] = s.positions[e.start - 1];
                    if let Some(o) = &mut s.orientations {
                        o[f] = o[e.start - 1];
                    }
                }
                ArtefactKind::Zero => {
                    s.positions[f] = DVec3::ZERO;
                    if let Some(o) = &mut s.orientations {
                        o[f] = DQuat::IDENTITY;
                    }
                }
            }
        }
    }
    events.sort();
    events
}

/// Field distortion: an error field that grows with range from the transmitter and wanders
/// slowly, the same for every sensor at the same place and time.
fn drift(rec: &mut Recording, k: f64, rate_hz: f64, rng: &mut Rng) {
    let periods = [
        rng.range(8.0, 20.0),
        rng.range(8.0, 20.0),
        rng.range(8.0, 20.0),
    ];
    let phases = [rng.unit(), rng.unit(), rng.unit()];
    let field = |t: f64, p: DVec3| {
        let w = |i: usize| (TAU * (t / periods[i] + phases[i])).sin();
        let dir = DVec3::new(0.6 + 0.4 * w(0), 0.5 * w(1), 0.6 * w(2));
        dir * (k * p.length_squared())
    };
    for s in &mut rec.sensors {
        for (f, p) in s.positions.iter_mut().enumerate() {
            let t = f as f64 / rate_hz;
            let e = field(t, *p);
            if let Some(o) = &mut s.orientations {
                o[f] = (DQuat::from_scaled_axis(e * 0.5) * o[f]).normalize();
            }
            *p += e;
        }
    }
}
