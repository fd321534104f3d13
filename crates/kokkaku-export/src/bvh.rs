//! The BVH writer (`shared/spec/cli.md`, output layout `bvh`).
//!
//! - Joints are named by part; `hips` is the root with 6 channels (`Xposition Yposition
//!   Zposition Zrotation Xrotation Yrotation`), every other joint has 3 (`Zrotation Xrotation
//!   Yrotation`: R = Rz·Rx·Ry). Missing parts are absent; a part hangs off its nearest
//!   present ancestor. Head, hands and feet end in an `End Site`.
//! - The root's OFFSET is `0 0 0`; its position channels carry the absolute hips joint
//!   position (tools disagree on whether a root offset adds to them).
//! - y up (the labelled up turned to `+y`), right-handed, centimetres by default.
//! - Rest pose: the pose at the reference frame (the first frame where every skeleton sensor
//!   is valid). A segment's world rotation is its sensor's orientation times a constant rest
//!   alignment (the inverse of that orientation at the reference frame), so every rotation is
//!   the identity there and the OFFSETs are the bones as they lay in that frame. A joint's
//!   local rotation is its parent segment's world rotation⁻¹ · its own.
//! - OFFSETs come from the estimated joint centres, constant bones by construction, so the
//!   written file's forward kinematics reproduces [`Skeleton::world_joints`] exactly (up to
//!   the printed digits).
//! - Positions-only takes: rotations are derived from the bone directions — swing only
//!   (shortest arc) for a segment with one child, a two-vector frame (first child, and the
//!   left-minus-right pair of the others) for hips and chest; offsets are the bones at the
//!   reference frame, so joints follow the sensors' directions at constant bone lengths.
//! - One BVH frame per input frame; `Frame Time` from the input's rate (1/30 s when the file
//!   has none, with a warning from the caller); dropouts hold the last valid sample.

use std::fmt::Write as _;

use glam::{DQuat, DVec3};
use kokkaku_model::{Part, Recording, SensorPose, SignedAxis, Skeleton};

use crate::motion::{MotionText, PoseStream, fmt_num};

/// Length unit of a BVH file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BvhUnit {
    /// Centimetres (the default: what most tools assume).
    #[default]
    Centimetres,
    /// Metres.
    Metres,
    /// Inches.
    Inches,
}

impl BvhUnit {
    /// File units per metre.
    pub fn per_metre(self) -> f64 {
        match self {
            BvhUnit::Centimetres => 100.0,
            BvhUnit::Metres => 1.0,
            BvhUnit::Inches => 1.0 / 0.0254,
        }
    }
}

/// How to write a BVH file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BvhOptions {
    /// Length unit.
    pub unit: BvhUnit,
    /// The recording's axis that labelling took as up; turned to `+y`.
    pub up: SignedAxis,
}

/// The frame time written when the recording has no rate.
pub const DEFAULT_FRAME_TIME: f64 = 1.0 / 30.0;

/// Decimals of OFFSETs and positions (file units) and of angles (degrees): 1e-6 cm and
/// 1e-6° keep the written skeleton within a micrometre of the estimate. The motion section's
/// numbers are written by [`MotionText::num6`], which has this fixed.
const DECIMALS: usize = 6;

/// The joints of a skeleton in BVH order (depth first, children in [`Part::ALL`] order).
pub fn joint_order(skeleton: &Skeleton) -> Vec<Part> {
    fn visit(s: &Skeleton, p: Part, out: &mut Vec<Part>) {
        out.push(p);
        for c in s.children_of(p) {
            visit(s, c, out);
        }
    }
    let mut out = Vec::new();
    visit(skeleton, Part::Hips, &mut out);
    out
}

/// The first frame where every skeleton sensor is valid (0 if none is).
fn reference_frame(recording: &Recording, skeleton: &Skeleton) -> usize {
    let sensors: Vec<usize> = skeleton
        .parts()
        .into_iter()
        .filter_map(|p| skeleton.sensor_of(p))
        .collect();
    (0..recording.frame_count())
        .find(|&t| sensors.iter().all(|&s| recording.sensors[s].valid[t]))
        .unwrap_or(0)
}

/// Writes the BVH text of a labelled take: `recording` as cleaned for the labelling (see
/// `kokkaku_engine::cleaned_recording`), its estimated `skeleton`.
pub fn write_bvh(recording: &Recording, skeleton: &Skeleton, opts: &BvhOptions) -> String {
    let bytes = write_bvh_bytes(recording, skeleton, opts);
    // Valid UTF-8 by construction (ASCII numbers after a UTF-8 header); the lossy arm is
    // never taken.
    String::from_utf8(bytes).unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned())
}

/// [`write_bvh`] as bytes, for a caller that writes them to a file: the text is ASCII after a
/// UTF-8 header, and checking megabytes of it again only to make a `String` is wasted work.
pub fn write_bvh_bytes(recording: &Recording, skeleton: &Skeleton, opts: &BvhOptions) -> Vec<u8> {
    let mut poses = PoseStream::new(recording, opts.up);
    let t_ref = reference_frame(recording, skeleton);
    let scale = opts.unit.per_metre();
    let order = joint_order(skeleton);
    let mut rig = if skeleton.positions_only {
        positions_only_rig(skeleton, &poses, t_ref)
    } else {
        oriented_rig(skeleton, &poses, t_ref)
    };
    // Each joint's parent, looked up once rather than per frame.
    let parents: Vec<Option<usize>> = order
        .iter()
        .map(|&p| skeleton.parent_of(p).map(Part::index))
        .collect();

    let mut head = String::with_capacity(4096);
    head.push_str("HIERARCHY\n");
    write_joint(
        &mut head,
        skeleton,
        Part::Hips,
        0,
        &rig.offsets,
        &rig.ends,
        scale,
    );
    let frame_time = recording
        .frame_rate
        .filter(|r| r.is_finite() && *r > 0.0)
        .map_or(DEFAULT_FRAME_TIME, |r| 1.0 / r);
    let frames = poses.frames();
    let _ = writeln!(head, "MOTION\nFrames: {frames}");
    let _ = writeln!(head, "Frame Time: {}", fmt_num(frame_time, 8));

    // The motion section as bytes (every number is ASCII), about ten bytes a channel: one
    // allocation for the whole file.
    let channels = 3 + 3 * order.len();
    let mut out = MotionText::new(head.into_bytes(), frames * channels * 11);
    let mut w = [DQuat::IDENTITY; 15];
    // One frame's channels, written as one line; the angles stay there for the next frame's
    // unwrapping.
    let mut line = [0.0; 3 + 3 * 15];
    let line = &mut line[..channels];
    let mut t = 0;
    while let Some(pose) = poses.next() {
        (rig.rotations)(pose, &mut w);
        // The root joint as `Skeleton::world_joints` places it (the other joints follow from
        // the offsets and rotations; only the root's position is written).
        let (rh, ph) = pose[skeleton.root_sensor];
        let root = if skeleton.positions_only {
            ph
        } else {
            rh * skeleton.root_offset + ph
        } * scale;
        line[..3].copy_from_slice(&[root.x, root.y, root.z]);
        for (k, &part) in order.iter().enumerate() {
            let local = match parents[k] {
                None => w[part.index()],
                Some(parent) => w[parent].inverse() * w[part.index()],
            };
            let (z, x, y) = zxy_deg(local.normalize());
            // Keep each channel continuous from frame to frame (the same rotation, ±360°).
            let slots = &mut line[3 + 3 * k..6 + 3 * k];
            for (slot, a) in slots.iter_mut().zip([z, x, y]) {
                *slot = unwrap_deg(a, *slot, t > 0);
            }
        }
        out.line6(line);
        t += 1;
    }
    out.into_bytes()
}

/// `EulerOrder::Zxy.angles_deg(q)` to the bit, for the one order BVH writes: glam's
/// `DQuat::to_euler(ZXY)` builds the whole rotation matrix and picks its elements by an
/// order chosen at run time; this builds only the five elements the order reads, with the
/// same expressions, and the same `atan2`s (tested equal on random and gimbal-locked
/// rotations).
fn zxy_deg(q: DQuat) -> (f64, f64, f64) {
    // DMat3::from_quat, the elements used: c0 = column 0 and so on.
    let x2 = q.x + q.x;
    let y2 = q.y + q.y;
    let z2 = q.z + q.z;
    let xx = q.x * x2;
    let xy = q.x * y2;
    let xz = q.x * z2;
    let yy = q.y * y2;
    let yz = q.y * z2;
    let zz = q.z * z2;
    let wx = q.w * x2;
    let wy = q.w * y2;
    let wz = q.w * z2;
    let c0x = 1.0 - (yy + zz);
    let c0y = xy + wz;
    let c0z = xz - wy;
    let c1x = xy - wz;
    let c1y = 1.0 - (xx + zz);
    let c1z = yz + wx;
    let c2z = 1.0 - (xx + yy);
    // glam's Shoemake extraction for ZXY (i = z, j = x, k = y; even parity, so negated).
    let cy = (c2z * c2z + c0z * c0z).sqrt();
    let (a, b, c) = if cy > 16.0 * f64::EPSILON {
        (c1x.atan2(c1y), (-c1z).atan2(cy), c0z.atan2(c2z))
    } else {
        ((-c0y).atan2(c0x), (-c1z).atan2(cy), 0.0)
    };
    ((-a).to_degrees(), (-b).to_degrees(), (-c).to_degrees())
}

/// `a` shifted by whole turns to lie within 180° of `prev`.
fn unwrap_deg(a: f64, prev: f64, has_prev: bool) -> f64 {
    if !has_prev {
        return a;
    }
    a + 360.0 * round_half_away((prev - a) / 360.0)
}

/// `v.round()` to the bit (half away from zero, the sign of a zero kept) without the library
/// call `f64::round` is on a target without SSE4.1: truncating through an integer is exact
/// below 2⁵², and the remainder `v − trunc(v)` is exact too.
fn round_half_away(v: f64) -> f64 {
    if v.is_nan() || v.abs() >= 4_503_599_627_370_496.0 {
        // Already an integer, infinite or NaN.
        return v.round();
    }
    let t = (v as i64 as f64).copysign(v);
    let d = v - t;
    if d >= 0.5 {
        t + 1.0
    } else if d <= -0.5 {
        t - 1.0
    } else {
        t
    }
}

/// What the motion section is drawn from: offsets (in the parent segment's rest frame,
/// metres), end sites, and the segments' world rotations at a frame from the sensors' poses
/// there (indexed by [`Part::index`], written into the array handed in so that no frame
/// allocates).
struct Rig<'a> {
    offsets: [DVec3; 15],
    ends: [Option<DVec3>; 15],
    rotations: Box<SegmentRotations<'a>>,
}

/// Fills the segments' world rotations at a frame.
type SegmentRotations<'a> = dyn FnMut(&[SensorPose], &mut [DQuat; 15]) + 'a;

/// The rig of a 6-DOF take.
fn oriented_rig<'a>(skeleton: &'a Skeleton, poses: &PoseStream<'_>, t_ref: usize) -> Rig<'a> {
    // (segment, sensor, rest alignment) of every present part, found once.
    let segments: Vec<(usize, usize, DQuat)> = skeleton
        .parts()
        .into_iter()
        .filter_map(|part| {
            let s = skeleton.sensor_of(part)?;
            Some((part.index(), s, poses.at(s, t_ref).0.inverse()))
        })
        .collect();
    let mut offsets = [DVec3::ZERO; 15];
    for j in &skeleton.joints {
        // W_p⁻¹·(joint − parent joint) = R_p(t_ref)·bone: constant over the take.
        offsets[j.part.index()] = poses.at(j.parent_sensor, t_ref).0 * skeleton.bone_in_parent(j);
    }
    let mut ends = [None; 15];
    for &(part, end) in &skeleton.end_sites {
        if let Some(s) = skeleton.sensor_of(part) {
            ends[part.index()] =
                Some(poses.at(s, t_ref).0 * (end - skeleton.proximal_offset(part)));
        }
    }
    Rig {
        offsets,
        ends,
        rotations: Box::new(move |pose, w| {
            for &(seg, s, rest) in &segments {
                w[seg] = (pose[s].0 * rest).normalize();
            }
        }),
    }
}

/// The rig of a positions-only take (see the module doc).
fn positions_only_rig<'a>(skeleton: &'a Skeleton, poses: &PoseStream<'_>, t_ref: usize) -> Rig<'a> {
    let joints_at = |pose: &dyn Fn(usize) -> SensorPose| -> [DVec3; 15] {
        let mut p = [DVec3::ZERO; 15];
        for (part, x) in skeleton.world_joints(pose) {
            p[part.index()] = x;
        }
        p
    };
    let rest_pos = joints_at(&|i| poses.at(i, t_ref));
    let mut offsets = [DVec3::ZERO; 15];
    for j in &skeleton.joints {
        offsets[j.part.index()] = rest_pos[j.part.index()] - rest_pos[j.parent.index()];
    }
    let mut ends = [None; 15];
    for &(part, _) in &skeleton.end_sites {
        let bone = skeleton.parent_of(part).map_or(DVec3::Y * 0.1, |p| {
            rest_pos[part.index()] - rest_pos[p.index()]
        });
        ends[part.index()] = Some(bone * 0.5);
    }
    let sk = skeleton;
    let rots = move |pose: &[SensorPose], w: &mut [DQuat; 15]| {
        *w = [DQuat::IDENTITY; 15];
        let cur = joints_at(&|i| pose[i]);
        for part in sk.parts() {
            let children = sk.children_of(part);
            let rest_v = |c: Part| rest_pos[c.index()] - rest_pos[part.index()];
            let cur_v = |c: Part| cur[c.index()] - cur[part.index()];
            w[part.index()] = match children.as_slice() {
                [] => sk.parent_of(part).map_or(DQuat::IDENTITY, |p| w[p.index()]),
                [c] => DQuat::from_rotation_arc(
                    rest_v(*c).normalize_or(DVec3::Y),
                    cur_v(*c).normalize_or(DVec3::Y),
                ),
                [first, rest @ ..] => {
                    let lateral = |v: &dyn Fn(Part) -> DVec3| {
                        let l: DVec3 = rest
                            .iter()
                            .filter(|c| c.side() == Some(kokkaku_model::Side::Left))
                            .map(|c| v(*c))
                            .sum();
                        let r: DVec3 = rest
                            .iter()
                            .filter(|c| c.side() == Some(kokkaku_model::Side::Right))
                            .map(|c| v(*c))
                            .sum();
                        l - r
                    };
                    let f0 = triad(rest_v(*first), lateral(&rest_v));
                    let f1 = triad(cur_v(*first), lateral(&cur_v));
                    (f1 * f0.inverse()).normalize()
                }
            };
        }
    };
    Rig {
        offsets,
        ends,
        rotations: Box::new(rots),
    }
}

/// The rotation of the orthonormal frame whose y is `a` and whose x lies in the plane of `a`
/// and `b`.
fn triad(a: DVec3, b: DVec3) -> DQuat {
    let y = a.normalize_or(DVec3::Y);
    let z = b.cross(y).normalize_or(y.any_orthonormal_vector());
    let x = y.cross(z);
    DQuat::from_mat3(&glam::DMat3::from_cols(x, y, z)).normalize()
}

fn write_joint(
    out: &mut String,
    skeleton: &Skeleton,
    part: Part,
    depth: usize,
    offsets: &[DVec3; 15],
    ends: &[Option<DVec3>; 15],
    scale: f64,
) {
    let ind = "\t".repeat(depth);
    let v = |x: DVec3| {
        let x = x * scale;
        format!(
            "{} {} {}",
            fmt_num(x.x, DECIMALS),
            fmt_num(x.y, DECIMALS),
            fmt_num(x.z, DECIMALS)
        )
    };
    if part == Part::Hips {
        let _ = writeln!(out, "{ind}ROOT hips\n{ind}{{");
        let _ = writeln!(out, "{ind}\tOFFSET 0.000000 0.000000 0.000000");
        let _ = writeln!(
            out,
            "{ind}\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
        );
    } else {
        let _ = writeln!(out, "{ind}JOINT {}\n{ind}{{", part.name());
        let _ = writeln!(out, "{ind}\tOFFSET {}", v(offsets[part.index()]));
        let _ = writeln!(out, "{ind}\tCHANNELS 3 Zrotation Xrotation Yrotation");
    }
    for c in skeleton.children_of(part) {
        write_joint(out, skeleton, c, depth + 1, offsets, ends, scale);
    }
    if let Some(end) = ends[part.index()] {
        let _ = writeln!(
            out,
            "{ind}\tEnd Site\n{ind}\t{{\n{ind}\t\tOFFSET {}\n{ind}\t}}",
            v(end)
        );
    }
    let _ = writeln!(out, "{ind}}}");
}

#[cfg(test)]
mod tests {
    use super::*;
    use kokkaku_model::EulerOrder;

    #[test]
    fn round_half_away_is_round_to_the_bit() {
        let mut state = 5u64;
        let mut values = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -2.5,
            0.499_999_999_999_999_94,
            -0.499_999_999_999_999_94,
            4_503_599_627_370_495.5,
            -4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            9.0e15,
            f64::MAX,
            f64::MIN_POSITIVE,
            -f64::from_bits(1),
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for i in 0..200_000 {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            values.push(match i % 3 {
                0 => f64::from_bits(z),
                // Half-turn counts of unwrapped angles, halves and near-halves among them.
                1 => (z % 4001) as f64 / 2.0 - 1000.0,
                _ => (z as f64 / u64::MAX as f64 - 0.5) * 20.0,
            });
        }
        for v in values {
            assert_eq!(round_half_away(v).to_bits(), v.round().to_bits(), "{v:e}");
        }
        assert!(round_half_away(f64::NAN).is_nan());
    }

    #[test]
    fn zxy_angles_match_the_model_to_the_bit() {
        let mut state = 11u64;
        let mut next = || {
            // SplitMix64.
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            (z ^ (z >> 31)) as f64 / u64::MAX as f64 * 2.0 - 1.0
        };
        let mut rotations: Vec<DQuat> = (0..100_000)
            .map(|_| DQuat::from_xyzw(next(), next(), next(), next()).normalize())
            .collect();
        // Gimbal lock (x = ±90°) exactly and nearly, and the identity.
        for a in [-1.3, -0.2, 0.0, 0.7, 2.9] {
            for half_pi in [
                std::f64::consts::FRAC_PI_2,
                -std::f64::consts::FRAC_PI_2,
                std::f64::consts::FRAC_PI_2 - 1e-9,
            ] {
                rotations.push(
                    (DQuat::from_rotation_z(a)
                        * DQuat::from_rotation_x(half_pi)
                        * DQuat::from_rotation_y(0.4 - a))
                    .normalize(),
                );
            }
        }
        rotations.push(DQuat::IDENTITY);
        rotations.push(DQuat::from_xyzw(0.0, 0.0, 0.0, -1.0));
        for q in rotations {
            let ours = zxy_deg(q);
            let model = EulerOrder::Zxy.angles_deg(q);
            assert_eq!(
                (ours.0.to_bits(), ours.1.to_bits(), ours.2.to_bits()),
                (model.0.to_bits(), model.1.to_bits(), model.2.to_bits()),
                "{q:?}: {ours:?} vs {model:?}"
            );
        }
    }
}
