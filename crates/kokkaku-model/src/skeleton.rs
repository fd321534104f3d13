//! The estimated skeleton of a labelled take: where each joint sits in the sensors' own
//! frames, and the forward kinematics that turns sensor poses into joint positions.
//!
//! The engine estimates it (`kokkaku_engine::estimate_skeleton`); the writers (BVH, SVG) read
//! it. Joint definitions, fixed here so that every consumer agrees:
//!
//! - every present part but `hips` has one joint, its proximal joint: `chest` the hips–chest
//!   joint (spine), `head` the neck, upper arm the shoulder, forearm the elbow, hand the
//!   wrist, thigh the hip joint, shin the knee, foot the ankle. Where a segment between a part
//!   and its parent has no sensor (a hand hanging off the upper arm), the joint spans the
//!   missing segment ([`SkeletonJoint::spans_missing`]): it is the child's own joint on its
//!   sensor (the wrist on the hand), held on the parent where it sits on average — the missing
//!   segment's motion moves it about that place;
//! - `hips`, the root, sits at the midpoint of the two legs' joints on the hips sensor;
//! - head, hands and feet (every part without a present child) end in an end site: the
//!   proximal joint mirrored through the sensor (sensors sit about mid-segment, so this is
//!   about the segment's far end).
//!
//! Joint positions ([`Skeleton::world_joints`]) chain from the root: a joint is its parent
//! joint plus the parent sensor's rotation of the constant bone vector in the parent sensor's
//! frame, so bone lengths are constant by construction and a BVH written from these offsets
//! reproduces them exactly.

use glam::{DQuat, DVec3};

use crate::part::Part;

/// One joint: the proximal joint of [`part`](Self::part), between it and its parent.
#[derive(Clone, Debug, PartialEq)]
pub struct SkeletonJoint {
    /// The part whose proximal joint this is (the BVH joint's name).
    pub part: Part,
    /// The parent part among the present parts.
    pub parent: Part,
    /// The parent's sensor (index in the recording).
    pub parent_sensor: usize,
    /// This part's sensor (index in the recording).
    pub sensor: usize,
    /// The joint centre in the parent sensor's frame, metres (positions-only: zero).
    pub parent_offset: DVec3,
    /// The joint centre in this part's sensor frame, metres (positions-only: zero).
    pub child_offset: DVec3,
    /// RMS distance between the joint as each sensor places it, metres (positions-only: RMS
    /// deviation of the sensor-to-sensor distance from its mean; a joint spanning a missing
    /// segment: how far that segment's motion moves the joint about where the parent holds it).
    pub rms: f64,
    /// Frames the fit used.
    pub frames: usize,
    /// Directions along which the take does not determine the joint: 0 for a joint that
    /// moved about every axis, 1 for a hinge (the estimate picks the point of its axis nearest
    /// the parent's proximal joint), 2 or 3 for a pair that barely bent (the centre is a
    /// guess: the point nearest both sensors). For a joint spanning a missing segment, the
    /// directions the bone fit leaves free on the child's sensor.
    pub free_axes: u8,
    /// Missing parts (no sensor) the joint spans, nearest the parent first; empty for a true
    /// joint.
    pub spans_missing: Vec<Part>,
}

/// The skeleton of a labelled take.
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    /// The hips sensor.
    pub root_sensor: usize,
    /// The root joint (`hips`) in the hips sensor's frame, metres.
    pub root_offset: DVec3,
    /// Every present part but the root, parents before children ([`Part::ALL`] order).
    pub joints: Vec<SkeletonJoint>,
    /// Per part without a present child: the end site in its sensor's frame, metres.
    pub end_sites: Vec<(Part, DVec3)>,
    /// `true` when the take has no orientations: joints are the sensor positions.
    pub positions_only: bool,
    /// What the estimate found worth saying (spanned segments, poor fits).
    pub warnings: Vec<String>,
}

/// A sensor's pose at one frame: rotation (sensor to world) and position.
pub type SensorPose = (DQuat, DVec3);

impl Skeleton {
    /// The joint of a part, if the part is present and not the root.
    pub fn joint(&self, part: Part) -> Option<&SkeletonJoint> {
        self.joints.iter().find(|j| j.part == part)
    }

    /// Every present part, root first, parents before children.
    pub fn parts(&self) -> Vec<Part> {
        std::iter::once(Part::Hips)
            .chain(self.joints.iter().map(|j| j.part))
            .collect()
    }

    /// The sensor of a present part.
    pub fn sensor_of(&self, part: Part) -> Option<usize> {
        if part == Part::Hips {
            Some(self.root_sensor)
        } else {
            self.joint(part).map(|j| j.sensor)
        }
    }

    /// The parent of a present part (`None` for the root or an absent part).
    pub fn parent_of(&self, part: Part) -> Option<Part> {
        self.joint(part).map(|j| j.parent)
    }

    /// The children of a present part, in [`Part::ALL`] order.
    pub fn children_of(&self, part: Part) -> Vec<Part> {
        self.joints
            .iter()
            .filter(|j| j.parent == part)
            .map(|j| j.part)
            .collect()
    }

    /// A part's proximal joint in its own sensor's frame (the root offset for `hips`).
    pub fn proximal_offset(&self, part: Part) -> DVec3 {
        if part == Part::Hips {
            self.root_offset
        } else {
            self.joint(part).map_or(DVec3::ZERO, |j| j.child_offset)
        }
    }

    /// The constant bone vector from `joint.parent`'s proximal joint to this joint, in the
    /// parent sensor's frame.
    pub fn bone_in_parent(&self, joint: &SkeletonJoint) -> DVec3 {
        joint.parent_offset - self.proximal_offset(joint.parent)
    }

    /// The world position of every joint ([`parts`](Self::parts) order) given each sensor's
    /// pose at one frame (`pose(sensor index)`), by the chain described in the module doc.
    /// Positions-only skeletons return the sensor positions.
    pub fn world_joints(&self, pose: impl Fn(usize) -> SensorPose) -> Vec<(Part, DVec3)> {
        let mut out: Vec<(Part, DVec3)> = Vec::with_capacity(self.joints.len() + 1);
        let (rh, ph) = pose(self.root_sensor);
        out.push((
            Part::Hips,
            if self.positions_only {
                ph
            } else {
                rh * self.root_offset + ph
            },
        ));
        for j in &self.joints {
            let p = if self.positions_only {
                pose(j.sensor).1
            } else {
                // Parents come first, so the parent's position is already there.
                let parent = out
                    .iter()
                    .find(|(q, _)| *q == j.parent)
                    .map_or(DVec3::ZERO, |(_, x)| *x);
                let (rp, _) = pose(j.parent_sensor);
                parent + rp * self.bone_in_parent(j)
            };
            out.push((j.part, p));
        }
        out
    }

    /// The world position of every end site given the joints from
    /// [`world_joints`](Self::world_joints) at the same frame.
    pub fn world_end_sites(
        &self,
        joints: &[(Part, DVec3)],
        pose: impl Fn(usize) -> SensorPose,
    ) -> Vec<(Part, DVec3)> {
        self.end_sites
            .iter()
            .filter_map(|&(part, end)| {
                let sensor = self.sensor_of(part)?;
                let at = joints.iter().find(|(q, _)| *q == part)?.1;
                let (r, _) = pose(sensor);
                Some((
                    part,
                    if self.positions_only {
                        // No frame to carry a fixed point: continue the bone from the parent.
                        let parent = self
                            .parent_of(part)
                            .and_then(|pp| joints.iter().find(|(q, _)| *q == pp))
                            .map_or(at, |(_, x)| *x);
                        at + (at - parent) * 0.5
                    } else {
                        at + r * (end - self.proximal_offset(part))
                    },
                ))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn joint(part: Part, parent: Part, sensor: usize, parent_sensor: usize) -> SkeletonJoint {
        SkeletonJoint {
            part,
            parent,
            parent_sensor,
            sensor,
            parent_offset: DVec3::new(0.0, 0.5, 0.0),
            child_offset: DVec3::new(0.0, -0.1, 0.0),
            rms: 0.0,
            frames: 1,
            free_axes: 0,
            spans_missing: Vec::new(),
        }
    }

    #[test]
    fn joints_chain_with_constant_bones() {
        let s = Skeleton {
            root_sensor: 0,
            root_offset: DVec3::new(0.0, -0.1, 0.0),
            joints: vec![
                joint(Part::Chest, Part::Hips, 1, 0),
                joint(Part::Head, Part::Chest, 2, 1),
            ],
            end_sites: vec![(Part::Head, DVec3::new(0.0, 0.1, 0.0))],
            positions_only: false,
            warnings: Vec::new(),
        };
        let turn = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
        let pose = |i: usize| match i {
            0 => (DQuat::IDENTITY, DVec3::new(1.0, 0.0, 0.0)),
            _ => (turn, DVec3::ZERO),
        };
        let w = s.world_joints(pose);
        assert_eq!(w[0], (Part::Hips, DVec3::new(1.0, -0.1, 0.0)));
        assert!((w[1].1 - DVec3::new(1.0, 0.5, 0.0)).length() < 1e-12);
        // chest's sensor turned 90° about z: its bone (0, 0.6, 0) points along −x.
        assert!((w[2].1 - DVec3::new(0.4, 0.5, 0.0)).length() < 1e-12);
        let e = s.world_end_sites(&w, pose);
        assert!((e[0].1 - DVec3::new(0.2, 0.5, 0.0)).length() < 1e-12);
    }
}
