//! The kinematic performer: segment lengths from anthropometric proportions of body height,
//! the joint hierarchy, and forward kinematics from a [`Pose`] to segment frames.
//!
//! Body frame at rest (all segment frames aligned with it): right-handed, y up, the performer
//! faces +z, so the performer's left is +x. Proportions of height H follow Drillis & Contini
//! (1966) as tabulated by Winter, *Biomechanics and Motor Control of Human Movement*: shoulder
//! at 0.818 H, elbow 0.630 H, wrist 0.485 H, hand length 0.108 H, hip joint 0.530 H, knee
//! 0.285 H, ankle 0.039 H, chin 0.870 H, foot length 0.152 H.

use glam::{DQuat, DVec3};
use kokkaku_model::{Part, Side};

use crate::pose::{Pose, idx};

/// One segment: where its proximal joint sits in the parent's frame, where it ends in its own
/// frame, and how thick it is (sensors sit on its surface).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// The part this segment carries.
    pub part: Part,
    /// The proximal joint in the parent segment's frame (for the hips: the root, zero).
    pub joint: DVec3,
    /// The distal end (next joint or the tip) in this segment's own frame.
    pub end: DVec3,
    /// Radius of the limb or trunk at this segment, metres: sensors are strapped this far off
    /// the bone axis.
    pub radius: f64,
}

/// A performer of a given height: 15 segments in [`Part::ALL`] order (parents first).
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Standing height, metres.
    pub height: f64,
    /// The segments, indexed by [`Part::index`].
    pub segments: [Segment; 15],
}

/// The name of a part's proximal joint, as the truth files spell it: `hips` (the root),
/// `spine`, `neck`, `left_shoulder`, `left_elbow`, `left_wrist`, `left_hip`, `left_knee`,
/// `left_ankle` and the right ones.
pub fn joint_name(part: Part) -> &'static str {
    match part {
        Part::Hips => "hips",
        Part::Chest => "spine",
        Part::Head => "neck",
        Part::LeftUpperArm => "left_shoulder",
        Part::RightUpperArm => "right_shoulder",
        Part::LeftForearm => "left_elbow",
        Part::RightForearm => "right_elbow",
        Part::LeftHand => "left_wrist",
        Part::RightHand => "right_wrist",
        Part::LeftThigh => "left_hip",
        Part::RightThigh => "right_hip",
        Part::LeftShin => "left_knee",
        Part::RightShin => "right_knee",
        Part::LeftFoot => "left_ankle",
        Part::RightFoot => "right_ankle",
    }
}

/// +1 for the performer's left (+x), −1 for the right.
pub(crate) fn side_sign(part: Part) -> f64 {
    match part.side() {
        Some(Side::Right) => -1.0,
        _ => 1.0,
    }
}

/// World frame of one segment: rotation (segment to world) and the proximal joint's position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentFrame {
    /// Segment to world rotation.
    pub rotation: DQuat,
    /// Proximal joint position, world.
    pub origin: DVec3,
}

impl SegmentFrame {
    /// A point given in the segment's frame, in world coordinates.
    pub fn point(&self, local: DVec3) -> DVec3 {
        self.origin + self.rotation * local
    }
}

impl Body {
    /// The body of a performer `height` metres tall.
    pub fn new(height: f64) -> Self {
        let h = height;
        let seg = |part, joint: DVec3, end: DVec3, radius| Segment {
            part,
            joint: joint * h,
            end: end * h,
            radius,
        };
        // Heights above the floor of the proximal joints, as fractions of H.
        let (root, spine, shoulder, neck) = (0.56, 0.61, 0.818, 0.870);
        let (hip, knee, ankle) = (0.530, 0.285, 0.039);
        let (elbow, wrist) = (0.630, 0.485);
        let arm = |s: f64| {
            [
                (0.12 * s, shoulder - spine, 0.0),
                (0.0, -(shoulder - elbow), 0.0),
                (0.0, -(elbow - wrist), 0.0),
            ]
        };
        let v = |(x, y, z): (f64, f64, f64)| DVec3::new(x, y, z);
        let (la, ra) = (arm(1.0), arm(-1.0));
        let thigh = |s: f64| v((0.05 * s, hip - root, 0.0));
        let down = |l: f64| DVec3::new(0.0, -l, 0.0);
        Body {
            height,
            segments: [
                seg(Part::Hips, DVec3::ZERO, v((0.0, spine - root, -0.01)), 0.10),
                seg(
                    Part::Chest,
                    v((0.0, spine - root, -0.01)),
                    v((0.0, neck - spine, 0.0)),
                    0.10,
                ),
                seg(
                    Part::Head,
                    v((0.0, neck - spine, 0.0)),
                    v((0.0, 1.0 - neck, 0.0)),
                    0.085,
                ),
                seg(Part::LeftUpperArm, v(la[0]), v(la[1]), 0.045),
                seg(Part::RightUpperArm, v(ra[0]), v(ra[1]), 0.045),
                seg(Part::LeftForearm, v(la[1]), v(la[2]), 0.035),
                seg(Part::RightForearm, v(ra[1]), v(ra[2]), 0.035),
                seg(Part::LeftHand, v(la[2]), down(0.108), 0.025),
                seg(Part::RightHand, v(ra[2]), down(0.108), 0.025),
                seg(Part::LeftThigh, thigh(1.0), down(hip - knee), 0.065),
                seg(Part::RightThigh, thigh(-1.0), down(hip - knee), 0.065),
                seg(Part::LeftShin, down(hip - knee), down(knee - ankle), 0.045),
                seg(Part::RightShin, down(hip - knee), down(knee - ankle), 0.045),
                seg(
                    Part::LeftFoot,
                    down(knee - ankle),
                    v((0.0, -ankle + 0.006, 0.11)),
                    0.03,
                ),
                seg(
                    Part::RightFoot,
                    down(knee - ankle),
                    v((0.0, -ankle + 0.006, 0.11)),
                    0.03,
                ),
            ],
        }
    }

    /// The segment of a part.
    pub fn segment(&self, part: Part) -> &Segment {
        &self.segments[part.index()]
    }

    /// Length of a segment from its proximal joint to its end, metres.
    pub fn length(&self, part: Part) -> f64 {
        self.segment(part).end.length()
    }

    /// Forward kinematics with the root (hips joint) at `root`: every segment's world frame.
    pub fn frames_at(&self, pose: &Pose, root: DVec3) -> [SegmentFrame; 15] {
        let mut out = [SegmentFrame {
            rotation: DQuat::IDENTITY,
            origin: root,
        }; 15];
        for part in Part::ALL {
            let local = local_rotation(part, pose);
            let seg = self.segment(part);
            out[part.index()] = match part.full_parent() {
                None => SegmentFrame {
                    rotation: local,
                    origin: root,
                },
                Some(parent) => {
                    let p = out[parent.index()];
                    SegmentFrame {
                        rotation: (p.rotation * local).normalize(),
                        origin: p.point(seg.joint),
                    }
                }
            };
        }
        out
    }

    /// Forward kinematics with the root placed horizontally at (`x`, `z`) of the stage and
    /// vertically so that the lowest body surface touches the floor (y = 0): the feet when
    /// standing, the seat when sitting, the back when lying.
    pub fn frames_on_floor(&self, pose: &Pose, x: f64, z: f64) -> [SegmentFrame; 15] {
        let trial = self.frames_at(pose, DVec3::new(x, 0.0, z));
        let lift = self
            .contacts()
            .iter()
            .map(|(part, local, r)| r - trial[part.index()].point(*local).y)
            .fold(f64::NEG_INFINITY, f64::max);
        self.frames_at(pose, DVec3::new(x, lift, z))
    }

    /// Spheres (segment, centre in its frame, radius) that bound the body from below.
    fn contacts(&self) -> Vec<(Part, DVec3, f64)> {
        let h = self.height;
        let mut c = vec![
            (Part::Hips, DVec3::new(0.0, -0.03 * h, -0.02), 0.07),
            (Part::Hips, DVec3::ZERO, 0.10),
            (Part::Chest, DVec3::new(0.0, 0.12 * h, 0.0), 0.10),
            (Part::Head, DVec3::new(0.0, 0.06 * h, 0.0), 0.09),
        ];
        for part in [Part::LeftFoot, Part::RightFoot] {
            // Heel and toe, 6 mm spheres at the sole.
            let sole = -0.039 * h + 0.006;
            c.push((part, DVec3::new(0.0, sole, -0.03 * h), 0.006));
            c.push((part, DVec3::new(0.0, sole, 0.11 * h), 0.006));
        }
        for part in [Part::LeftShin, Part::RightShin] {
            c.push((part, DVec3::ZERO, 0.05)); // kneeling
        }
        for part in [Part::LeftHand, Part::RightHand] {
            c.push((part, DVec3::new(0.0, -0.05 * h, 0.0), 0.025));
        }
        c
    }
}

/// The rotation of a part's segment relative to its parent, from the pose's joint angles.
///
/// Conventions (degrees; `s` = +1 left, −1 right): hip and shoulder flexion bring the limb
/// forward (a rotation about the body's right axis), knee flexion takes the shin back (about
/// the left axis), elbow flexion brings the hand forward, abduction takes the limb out to its
/// side, positive twist (shoulder, hip, pronation) is internal rotation, trunk flexion
/// bends forward. Every rotation is about the segment's proximal joint, so the joint centres
/// stay fixed in both segments however many axes a joint turns about.
fn local_rotation(part: Part, pose: &Pose) -> DQuat {
    let r = |a: f64| a.to_radians();
    let rx = |a: f64| DQuat::from_rotation_x(r(a));
    let ry = |a: f64| DQuat::from_rotation_y(r(a));
    let rz = |a: f64| DQuat::from_rotation_z(r(a));
    let s = side_sign(part);
    let side = usize::from(s < 0.0);
    let a = |i: usize| pose.v[idx::side(side) + i];
    let v = |i: usize| pose.v[i];
    match part {
        Part::Hips => ry(v(idx::HEADING)) * rx(v(idx::PITCH)) * rz(v(idx::ROLL)),
        Part::Chest => rx(v(idx::SPINE_FLEX)) * rz(v(idx::SPINE_BEND)) * ry(v(idx::SPINE_TWIST)),
        Part::Head => rx(v(idx::NECK_FLEX)) * ry(v(idx::NECK_TWIST)),
        Part::LeftUpperArm | Part::RightUpperArm => {
            ry(-s * a(idx::SH_HORIZ))
                * rz(s * a(idx::SH_ABD))
                * rx(-a(idx::SH_FLEX))
                * ry(-s * a(idx::SH_TWIST))
        }
        Part::LeftForearm | Part::RightForearm => rx(-a(idx::ELBOW)) * ry(-s * a(idx::PRONATION)),
        Part::LeftHand | Part::RightHand => rx(a(idx::WRIST)) * rz(s * a(idx::WRIST_DEV)),
        Part::LeftThigh | Part::RightThigh => {
            rz(s * a(idx::HIP_ABD)) * rx(-a(idx::HIP_FLEX)) * ry(-s * a(idx::HIP_ROT))
        }
        Part::LeftShin | Part::RightShin => rx(a(idx::KNEE)),
        Part::LeftFoot | Part::RightFoot => rx(-a(idx::ANKLE)) * rz(-s * a(idx::ANKLE_INV)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standing_at_rest_the_proportions_hold_and_left_is_plus_x() {
        let body = Body::new(1.75);
        let f = body.frames_on_floor(&Pose::default(), 0.0, 0.0);
        let h = |p: Part| f[p.index()].origin.y / 1.75;
        assert!(
            (h(Part::LeftShin) - 0.285).abs() < 1e-3,
            "{}",
            h(Part::LeftShin)
        );
        assert!((h(Part::LeftFoot) - 0.039).abs() < 1e-3);
        assert!((h(Part::LeftUpperArm) - 0.818).abs() < 1e-3);
        assert!((h(Part::LeftHand) - 0.485).abs() < 1e-3);
        assert!(f[Part::LeftHand.index()].origin.x > 0.1);
        assert!(f[Part::RightHand.index()].origin.x < -0.1);
    }

    #[test]
    fn flexions_go_the_documented_way() {
        let body = Body::new(1.7);
        let mut p = Pose::default();
        p.v[idx::side(0) + idx::KNEE] = 60.0;
        p.v[idx::side(1) + idx::ELBOW] = 90.0;
        p.v[idx::side(0) + idx::HIP_FLEX] = 40.0;
        let f = body.frames_at(&p, DVec3::ZERO);
        let knee = f[Part::LeftShin.index()].origin;
        let ankle = f[Part::LeftFoot.index()].origin;
        let hipj = f[Part::LeftThigh.index()].origin;
        assert!(knee.z > hipj.z + 0.1, "hip flexion brings the knee forward");
        assert!(ankle.z < knee.z - 0.1, "knee flexion takes the ankle back");
        let elbow = f[Part::RightForearm.index()].origin;
        let wrist = f[Part::RightHand.index()].origin;
        assert!(
            wrist.z > elbow.z + 0.2,
            "elbow flexion brings the hand forward"
        );
    }
}
