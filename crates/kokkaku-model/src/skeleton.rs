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
//! - a joint spanning one missing segment of an oriented take also carries that segment as a
//!   [`VirtualJoint`] (from the two-point fit across it): its proximal joint fixed on the
//!   parent's sensor (the elbow on the upper arm) and the constant distance to the child's own
//!   joint. With [`MissingParts::Virtual`] the chain goes through it: the virtual joint sits
//!   at that point, its segment points at the child's own joint on the child's sensor (a
//!   swing, [`Skeleton::virtual_direction`]), and the child's joint is at the bone length
//!   along it — so the child's joint follows the missing segment's bending, which a joint
//!   fixed on the parent cannot. [`MissingParts::Absent`] (the default, the contract's
//!   "missing parts absent") keeps one joint for two;
//! - `hips`, the root, sits at the midpoint of the two legs' joints on the hips sensor (a
//!   leg whose thigh is missing gives its hip joint, the two-point fit's proximal point);
//! - head, hands and feet (every part without a present child) end in an end site: the
//!   proximal joint mirrored through the sensor (sensors sit about mid-segment, so this is
//!   about the segment's far end).
//!
//! Joint positions ([`Skeleton::world_joints`]) chain from the root: a joint is its parent
//! joint plus the parent sensor's rotation of the constant bone vector in the parent sensor's
//! frame, so bone lengths are constant by construction and a BVH written from these offsets
//! reproduces them exactly ([`Skeleton::world_joints_with`] for the virtual joints).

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
    /// The missing segment as a joint of its own, for a joint spanning exactly one missing
    /// segment in an oriented take (`None` otherwise).
    pub virtual_joint: Option<VirtualJoint>,
}

/// A missing segment as the two-point fit across it sees it: a point on the parent's sensor
/// (the segment's proximal joint) and the child's own joint on the child's sensor
/// ([`SkeletonJoint::child_offset`]) at a constant distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VirtualJoint {
    /// The missing part, whose proximal joint this is (the BVH joint's name: `left_forearm`
    /// for the elbow).
    pub part: Part,
    /// Its proximal joint in the parent sensor's frame, metres.
    pub proximal: DVec3,
    /// The missing segment's length: the fit's constant distance from `proximal` to the
    /// child's own joint, metres.
    pub length: f64,
    /// RMS deviation of that distance over the take, metres (how far from rigid the
    /// two-point model is).
    pub rms: f64,
    /// Directions along which the take leaves `proximal` free on the parent's sensor (after
    /// anchoring a hinge axis, as [`SkeletonJoint::free_axes`] counts them for the child's
    /// joint).
    pub free_axes: u8,
}

/// What joint positions and a BVH make of a segment without a sensor.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MissingParts {
    /// Absent: the child hangs off its nearest present ancestor by one joint (`cli.md`'s
    /// "missing parts absent").
    #[default]
    Absent,
    /// A [`VirtualJoint`] for each missing segment a joint spans, where the skeleton has one
    /// (oriented takes; a positions-only take has nothing to place it by and keeps the
    /// segment absent).
    Virtual,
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

    /// The virtual joint a joint goes through under `missing`: its [`VirtualJoint`] with
    /// [`MissingParts::Virtual`] in an oriented skeleton, else `None`.
    pub fn virtual_of<'a>(
        &self,
        joint: &'a SkeletonJoint,
        missing: MissingParts,
    ) -> Option<&'a VirtualJoint> {
        match missing {
            MissingParts::Virtual if !self.positions_only => joint.virtual_joint.as_ref(),
            _ => None,
        }
    }

    /// Every joint under `missing` with its parent (`None` for the root), in [`Part::ALL`]
    /// order (parents before children): the present parts, and with
    /// [`MissingParts::Virtual`] the virtual joints, each the parent of the joint spanning it.
    pub fn tree(&self, missing: MissingParts) -> Vec<(Part, Option<Part>)> {
        let mut parent: [Option<Option<Part>>; 15] = [None; 15];
        parent[Part::Hips.index()] = Some(None);
        for j in &self.joints {
            if let Some(v) = self.virtual_of(j, missing) {
                parent[v.part.index()] = Some(Some(j.parent));
                parent[j.part.index()] = Some(Some(v.part));
            } else {
                parent[j.part.index()] = Some(Some(j.parent));
            }
        }
        Part::ALL
            .into_iter()
            .filter_map(|p| parent[p.index()].map(|pp| (p, pp)))
            .collect()
    }

    /// The unit direction of a virtual joint's segment at one frame: from its proximal point
    /// on the parent's sensor to the child's own joint on the child's sensor, both as their
    /// sensors carry them (the two points of the fit across the missing segment). Where the
    /// two coincide (a degenerate fit), the direction to where the parent holds the child's
    /// joint on average, then the parent sensor's y.
    pub fn virtual_direction(
        joint: &SkeletonJoint,
        virt: &VirtualJoint,
        parent: SensorPose,
        child: SensorPose,
    ) -> DVec3 {
        let (rp, pp) = parent;
        let (rc, pc) = child;
        let from = rp * virt.proximal + pp;
        let to = rc * joint.child_offset + pc;
        (to - from).try_normalize().unwrap_or_else(|| {
            (rp * (joint.parent_offset - virt.proximal)).normalize_or(rp * DVec3::Y)
        })
    }

    /// The world position of every joint ([`parts`](Self::parts) order) given each sensor's
    /// pose at one frame (`pose(sensor index)`), by the chain described in the module doc.
    /// Positions-only skeletons return the sensor positions.
    pub fn world_joints(&self, pose: impl Fn(usize) -> SensorPose) -> Vec<(Part, DVec3)> {
        self.world_joints_with(MissingParts::Absent, pose)
    }

    /// [`world_joints`](Self::world_joints) under `missing`: every joint of
    /// [`tree`](Self::tree), in its order. With [`MissingParts::Virtual`] a virtual joint sits
    /// at its proximal point, chained from its parent's joint as any joint is, and the joint
    /// spanning it at the segment's length along
    /// [`virtual_direction`](Self::virtual_direction); the subtree below follows from there.
    pub fn world_joints_with(
        &self,
        missing: MissingParts,
        pose: impl Fn(usize) -> SensorPose,
    ) -> Vec<(Part, DVec3)> {
        if missing == MissingParts::Virtual
            && !self.positions_only
            && self.joints.iter().any(|j| j.virtual_joint.is_some())
        {
            return self.world_joints_virtual(pose);
        }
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

    /// [`world_joints_with`](Self::world_joints_with) for an oriented skeleton with virtual
    /// joints.
    fn world_joints_virtual(&self, pose: impl Fn(usize) -> SensorPose) -> Vec<(Part, DVec3)> {
        let mut at: [Option<DVec3>; 15] = [None; 15];
        let (rh, ph) = pose(self.root_sensor);
        at[Part::Hips.index()] = Some(rh * self.root_offset + ph);
        // Parents come first in `joints`; a virtual joint is placed with the joint spanning it.
        for j in &self.joints {
            let parent = at[j.parent.index()].unwrap_or(DVec3::ZERO);
            let (rp, pp) = pose(j.parent_sensor);
            let p = if let Some(v) = &j.virtual_joint {
                let proximal = parent + rp * (v.proximal - self.proximal_offset(j.parent));
                at[v.part.index()] = Some(proximal);
                let dir = Self::virtual_direction(j, v, (rp, pp), pose(j.sensor));
                proximal + dir * v.length
            } else {
                parent + rp * self.bone_in_parent(j)
            };
            at[j.part.index()] = Some(p);
        }
        Part::ALL
            .into_iter()
            .filter_map(|p| at[p.index()].map(|x| (p, x)))
            .collect()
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
            virtual_joint: None,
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

    #[test]
    fn a_virtual_joint_swings_from_the_parent_to_the_childs_joint() {
        // A shin on the hips, the thigh missing: the hip 0.1 m to the left of the hips
        // sensor, the knee 0.2 m above the shin sensor, a 0.4 m thigh between them.
        let mut shin = joint(Part::LeftShin, Part::Hips, 1, 0);
        shin.parent_offset = DVec3::new(0.1, -0.4, 0.0);
        shin.child_offset = DVec3::new(0.0, 0.2, 0.0);
        shin.spans_missing = vec![Part::LeftThigh];
        shin.virtual_joint = Some(VirtualJoint {
            part: Part::LeftThigh,
            proximal: DVec3::new(0.1, 0.0, 0.0),
            length: 0.4,
            rms: 0.0,
            free_axes: 0,
        });
        let s = Skeleton {
            root_sensor: 0,
            root_offset: DVec3::ZERO,
            joints: vec![shin],
            end_sites: vec![(Part::LeftShin, DVec3::new(0.0, -0.2, 0.0))],
            positions_only: false,
            warnings: Vec::new(),
        };
        assert_eq!(
            s.tree(MissingParts::Absent),
            vec![(Part::Hips, None), (Part::LeftShin, Some(Part::Hips))]
        );
        assert_eq!(
            s.tree(MissingParts::Virtual),
            vec![
                (Part::Hips, None),
                (Part::LeftThigh, Some(Part::Hips)),
                (Part::LeftShin, Some(Part::LeftThigh)),
            ]
        );
        // The thigh swung 90° forward (+z), the knee 0.1 m further than the thigh is long:
        // the knee goes along the thigh at its length, not where the shin's sensor puts it.
        let pose = |i: usize| match i {
            0 => (DQuat::IDENTITY, DVec3::ZERO),
            _ => (DQuat::IDENTITY, DVec3::new(0.1, -0.2, 0.5)),
        };
        let w = s.world_joints_with(MissingParts::Virtual, pose);
        assert_eq!(w.len(), 3);
        assert_eq!(w[1].0, Part::LeftThigh);
        assert!((w[1].1 - DVec3::new(0.1, 0.0, 0.0)).length() < 1e-12);
        assert!((w[2].1 - DVec3::new(0.1, 0.0, 0.4)).length() < 1e-12);
        // Absent: the knee held on the hips where the parent offset says.
        let a = s.world_joints_with(MissingParts::Absent, pose);
        assert_eq!(a, s.world_joints(pose));
        assert!((a[1].1 - DVec3::new(0.1, -0.4, 0.0)).length() < 1e-12);
        // A positions-only skeleton has no virtual joints.
        let p = Skeleton {
            positions_only: true,
            ..s.clone()
        };
        assert_eq!(p.tree(MissingParts::Virtual), p.tree(MissingParts::Absent));
    }
}
