//! One generated take: the performer placed in front of the transmitter, sensors strapped to
//! its segments, sampled frame by frame, then shuffled, named and spoiled by artefacts.

use std::collections::BTreeMap;

use glam::{DQuat, DVec3};
use kokkaku_model::{Part, Recording, Sensor, SourceFrame};

use crate::artefacts::{self, Artefacts};
use crate::body::{Body, SegmentFrame, joint_name};
use crate::motion::{Motion, Script};
use crate::pose::idx;
use crate::rng::Rng;
use crate::truth::{SensorTruth, Truth};

/// What to generate.
#[derive(Clone, Debug, PartialEq)]
pub struct TakeSpec {
    /// The motion.
    pub motion: Motion,
    /// The performer's standing height, metres (1.45–1.90 in the catalogue).
    pub height_m: f64,
    /// Frames per second.
    pub rate_hz: f64,
    /// Number of frames.
    pub frames: usize,
    /// Seed of everything random: style of the motion, mountings, shuffling, names, artefacts.
    pub seed: u64,
    /// Parts without a sensor (the paper's preconditions: per arm the upper arm or the
    /// forearm, per leg the thigh or the shin).
    pub missing: Vec<Part>,
    /// Shuffle the sensor order (never leaving it in body-plan order).
    pub shuffle: bool,
    /// Name the sensors like device channels with gaps (`ch03`, `ch07`, …) instead of
    /// `S1..Sn`.
    pub anonymous: bool,
    /// Tracker artefacts applied to the recording (never to the truth).
    pub artefacts: Artefacts,
    /// The performer's heading at the start, degrees about up: 0 faces +z (away from the
    /// transmitter where the performer stands in front of it, at +z), 180 faces −z (towards
    /// it).
    pub heading_deg: f64,
    /// Where the stage centre (the origin of the motion's paths) stands relative to the
    /// transmitter, canonical (x, z), metres; `None` for the motion's
    /// [`placement`](Motion::placement).
    pub stage_m: Option<(f64, f64)>,
    /// Height of the transmitter above the floor, metres.
    pub transmitter_height_m: f64,
}

impl TakeSpec {
    /// A clean 15-sensor take of `motion`: 1.70 m, 60 Hz, 300 frames, facing the transmitter.
    pub fn new(motion: Motion, seed: u64) -> Self {
        TakeSpec {
            motion,
            height_m: 1.70,
            rate_hz: 60.0,
            frames: 300,
            seed,
            missing: Vec::new(),
            shuffle: false,
            anonymous: false,
            artefacts: Artefacts::none(),
            heading_deg: 180.0,
            stage_m: None,
            transmitter_height_m: 0.9,
        }
    }

    /// The parts that carry a sensor, in body-plan order.
    pub fn present(&self) -> Vec<Part> {
        Part::ALL
            .into_iter()
            .filter(|p| !self.missing.contains(p))
            .collect()
    }
}

/// How one sensor is strapped to its segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mounting {
    /// The segment.
    pub part: Part,
    /// The sensor's position in the segment's frame: part-way along it and off its axis.
    pub offset: DVec3,
    /// The sensor's own rotation relative to the segment (sensor to segment).
    pub rotation: DQuat,
}

impl Mounting {
    /// A point given in the segment's frame, in the sensor's frame.
    pub fn to_sensor(&self, segment_point: DVec3) -> DVec3 {
        self.rotation.inverse() * (segment_point - self.offset)
    }
}

/// A generated take: the recording and its truth.
#[derive(Clone, Debug, PartialEq)]
pub struct Take {
    /// Canonical frame (right-handed, y up, metres, origin at the transmitter), orientations
    /// present, every sample marked valid (artefacts included: a reader cannot tell them).
    pub recording: Recording,
    /// The right answer.
    pub truth: Truth,
}

/// Straps a sensor to each present part of `body` (see [`mount`]).
fn mountings(body: &Body, parts: &[Part], rng: &mut Rng) -> Vec<Mounting> {
    parts
        .iter()
        .map(|&part| {
            let seg = body.segment(part);
            mount(part, seg.end, seg.radius, rng)
        })
        .collect()
}

/// Straps a sensor to a segment whose bone runs from its frame's origin to `end`: 30–70 %
/// of the way along, on the surface `radius` (±20 %) off the axis (the trunk's on the back,
/// or for the chest on the back or the front; the segment frame's −z is back), with a
/// uniformly random mounting rotation.
pub(crate) fn mount(part: Part, end: DVec3, radius: f64, rng: &mut Rng) -> Mounting {
    let axis = end.normalize_or(DVec3::Y);
    let along = end * rng.range(0.3, 0.7);
    // A basis across the axis: e1 points back (−z) where the axis allows.
    let e1 = (DVec3::NEG_Z - axis * axis.dot(DVec3::NEG_Z)).normalize_or(DVec3::X);
    let e2 = axis.cross(e1);
    let angle = match part {
        Part::Hips | Part::Head => rng.range(-60.0_f64, 60.0).to_radians(),
        Part::Chest => {
            let front = if rng.unit() < 0.5 { 180.0 } else { 0.0 };
            (front + rng.range(-50.0, 50.0)).to_radians()
        }
        _ => rng.range(0.0, std::f64::consts::TAU),
    };
    let r = radius * rng.range(0.9, 1.2);
    let offset = along + (e1 * angle.cos() + e2 * angle.sin()) * r;
    Mounting {
        part,
        offset,
        rotation: rng.rotation(),
    }
}

/// Device channel names with gaps, ascending in file order.
fn channel_names(n: usize, rng: &mut Rng) -> Vec<String> {
    let mut ids: Vec<usize> = (1..=32).collect();
    rng.shuffle(&mut ids);
    let mut chosen = ids[..n.min(32)].to_vec();
    chosen.sort_unstable();
    chosen.iter().map(|i| format!("ch{i:02}")).collect()
}

/// A permutation of `0..n` that is not the identity (for n > 1).
pub(crate) fn shuffled_order(n: usize, rng: &mut Rng) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    rng.shuffle(&mut order);
    if n > 1 && order.iter().enumerate().all(|(i, &j)| i == j) {
        order.rotate_left(1);
    }
    order
}

/// The joints of a part's segment in its own frame: its proximal joint (the origin) and the
/// proximal joints of its children.
pub(crate) fn segment_joints(body: &Body, part: Part) -> Vec<(Part, DVec3)> {
    let mut v = vec![(part, DVec3::ZERO)];
    for child in Part::ALL {
        if child.full_parent() == Some(part) {
            v.push((child, body.segment(child).joint));
        }
    }
    v
}

/// Generates a take.
pub fn generate(spec: &TakeSpec) -> Take {
    let root_rng = Rng::new(spec.seed);
    let body = Body::new(spec.height_m);
    let n = spec.frames;
    let duration = n as f64 / spec.rate_hz;
    let script = Script::new(spec.motion, duration, &mut root_rng.fork("motion"));
    let parts = spec.present();
    let mounts = mountings(&body, &parts, &mut root_rng.fork("mountings"));

    // The stage centre in the canonical frame (the transmitter is the origin), on the floor.
    let (sx, sz) = spec.stage_m.unwrap_or(spec.motion.placement());
    let stage = DVec3::new(sx, -spec.transmitter_height_m, sz);
    let turn = DQuat::from_rotation_y(spec.heading_deg.to_radians());

    let mut positions = vec![Vec::with_capacity(n); parts.len()];
    let mut orientations = vec![Vec::with_capacity(n); parts.len()];
    let mut joints: BTreeMap<String, Vec<DVec3>> = BTreeMap::new();
    for i in 0..n {
        let t = i as f64 / spec.rate_hz;
        let mut pose = script.pose(t);
        let xz = turn * DVec3::new(pose.v[idx::ROOT_X], 0.0, pose.v[idx::ROOT_Z]);
        pose.v[idx::HEADING] += spec.heading_deg;
        let frames: [SegmentFrame; 15] =
            body.frames_on_floor(&pose, xz.x, xz.z)
                .map(|f| SegmentFrame {
                    rotation: f.rotation,
                    origin: f.origin + stage,
                });
        for part in Part::ALL {
            joints
                .entry(joint_name(part).to_owned())
                .or_default()
                .push(frames[part.index()].origin);
        }
        for (k, m) in mounts.iter().enumerate() {
            let f = frames[m.part.index()];
            positions[k].push(f.point(m.offset));
            orientations[k].push((f.rotation * m.rotation).normalize());
        }
    }

    let mut info = BTreeMap::new();
    info.insert("source".to_owned(), "synthetic".to_owned());
    info.insert("motion".to_owned(), spec.motion.slug().to_owned());
    info.insert("seed".to_owned(), spec.seed.to_string());
    info.insert("height_m".to_owned(), format!("{:.3}", spec.height_m));
    info.insert("rate_hz".to_owned(), format!("{}", spec.rate_hz));
    info.insert("frames".to_owned(), n.to_string());
    info.insert("heading_deg".to_owned(), format!("{}", spec.heading_deg));
    let joints_local = mounts
        .iter()
        .map(|m| {
            segment_joints(&body, m.part)
                .into_iter()
                .map(|(p, x)| (joint_name(p).to_owned(), m.to_sensor(x)))
                .collect()
        })
        .collect();
    finish(
        Tracks {
            parts,
            positions,
            orientations,
            joints_local,
            joints,
            floor_y: -spec.transmitter_height_m,
            rate_hz: spec.rate_hz,
        },
        &Finish {
            shuffle: spec.shuffle,
            anonymous: spec.anonymous,
            artefacts: &spec.artefacts,
        },
        &root_rng,
        info,
    )
}

/// Clean sensor tracks in body-plan order, before shuffling, naming and artefacts.
pub(crate) struct Tracks {
    pub parts: Vec<Part>,
    pub positions: Vec<Vec<DVec3>>,
    pub orientations: Vec<Vec<DQuat>>,
    pub joints_local: Vec<BTreeMap<String, DVec3>>,
    pub joints: BTreeMap<String, Vec<DVec3>>,
    pub floor_y: f64,
    pub rate_hz: f64,
}

/// How clean tracks become a take's file order, names and artefacts.
pub(crate) struct Finish<'a> {
    pub shuffle: bool,
    pub anonymous: bool,
    pub artefacts: &'a Artefacts,
}

/// Shuffles, names and spoils clean tracks, and writes the truth beside them.
pub(crate) fn finish(
    tracks: Tracks,
    how: &Finish<'_>,
    root_rng: &Rng,
    info: BTreeMap<String, String>,
) -> Take {
    let n = tracks.positions.first().map_or(0, Vec::len);
    let count = tracks.parts.len();
    let order = if how.shuffle {
        shuffled_order(count, &mut root_rng.fork("shuffle"))
    } else {
        (0..count).collect()
    };
    let names: Vec<String> = if how.anonymous {
        channel_names(count, &mut root_rng.fork("names"))
    } else {
        (1..=count).map(|i| format!("S{i}")).collect()
    };
    let mut rec = Recording::new(SourceFrame {
        description: "kokkaku-synth: right-handed, y up, metres, origin at the transmitter"
            .to_owned(),
        ..SourceFrame::canonical()
    });
    rec.frame_rate = Some(tracks.rate_hz);
    let mut sensors_truth = Vec::with_capacity(count);
    for (name, &k) in names.iter().zip(&order) {
        rec.sensors.push(Sensor {
            name: name.clone(),
            positions: tracks.positions[k].clone(),
            orientations: Some(tracks.orientations[k].clone()),
            valid: vec![true; n],
            status: None,
        });
        sensors_truth.push(SensorTruth {
            name: name.clone(),
            part: tracks.parts[k],
            joints_local: tracks.joints_local[k].clone(),
        });
    }
    let events = artefacts::apply(
        &mut rec,
        how.artefacts,
        tracks.rate_hz,
        &mut root_rng.fork("artefacts"),
    );
    let truth = Truth {
        parts: sensors_truth.iter().map(|s| s.part).collect(),
        sensors: sensors_truth,
        joint_frames: (0..n).collect(),
        joints: tracks.joints,
        floor_y: tracks.floor_y,
        artefacts: events,
        info,
    };
    Take {
        recording: rec,
        truth,
    }
}
