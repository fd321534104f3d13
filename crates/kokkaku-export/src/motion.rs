//! Per-frame sensor poses ready for writing: gaps filled, turned so that the labelled up is
//! `+y`, and number formatting shared by every writer.

use glam::{DQuat, DVec3};
use kokkaku_model::{Recording, SensorPose, SignedAxis};

/// Every sensor's pose at every frame, in the output frame (y up, metres).
#[derive(Clone, Debug)]
pub struct Poses {
    /// `poses[sensor][frame]`.
    pub poses: Vec<Vec<SensorPose>>,
    /// Frames.
    pub frames: usize,
}

/// The rotation taking the labelled up axis to `+y` (identity for `+y`).
pub fn up_rotation(up: SignedAxis) -> DQuat {
    DQuat::from_rotation_arc(up.unit(), DVec3::Y)
}

impl Poses {
    /// The poses of a recording, turned by [`up_rotation`]. A dropout sample takes the nearest
    /// valid sample before it (after it at the start), so that every frame can be written; a
    /// sensor with no valid sample at all keeps what the file had. Positions-only sensors get
    /// the identity rotation.
    pub fn new(recording: &Recording, up: SignedAxis) -> Self {
        let u = up_rotation(up);
        let frames = recording.frame_count();
        let poses = recording
            .sensors
            .iter()
            .map(|s| {
                let raw = |t: usize| {
                    let q = s
                        .orientations
                        .as_ref()
                        .map_or(DQuat::IDENTITY, |o| o[t].normalize());
                    ((u * q).normalize(), u * s.positions[t])
                };
                let mut out: Vec<SensorPose> = Vec::with_capacity(frames);
                let first_valid = s.valid.iter().position(|v| *v);
                for t in 0..frames {
                    let pick = if s.valid[t] {
                        t
                    } else if t > 0 && first_valid.is_some_and(|f| f < t) {
                        // The previous frame already holds the last valid sample.
                        out.push(out[t - 1]);
                        continue;
                    } else {
                        first_valid.unwrap_or(t)
                    };
                    out.push(raw(pick));
                }
                out
            })
            .collect();
        Poses { poses, frames }
    }

    /// The pose of `sensor` at `frame`.
    pub fn at(&self, sensor: usize, frame: usize) -> SensorPose {
        self.poses[sensor][frame]
    }
}

/// `x` with `decimals` decimals, never `-0`: deterministic text for every writer.
///
/// ```
/// assert_eq!(kokkaku_export::fmt_num(-0.00001, 3), "0.000");
/// assert_eq!(kokkaku_export::fmt_num(1.23456, 2), "1.23");
/// ```
pub fn fmt_num(x: f64, decimals: usize) -> String {
    let mut s = String::new();
    push_num(&mut s, x, decimals);
    s
}

/// Appends `x` with `decimals` decimals to `out`, never `-0`, without allocating: the motion
/// sections of BVH and CSV are millions of numbers.
///
/// ```
/// let mut s = String::from("x=");
/// kokkaku_export::push_num(&mut s, -0.00001, 3);
/// assert_eq!(s, "x=0.000");
/// ```
pub fn push_num(out: &mut String, x: f64, decimals: usize) {
    use std::fmt::Write as _;
    let start = out.len();
    let _ = write!(out, "{x:.decimals$}");
    if out.as_bytes().get(start) == Some(&b'-')
        && out.as_bytes()[start + 1..]
            .iter()
            .all(|b| *b == b'0' || *b == b'.')
    {
        out.remove(start);
    }
}
