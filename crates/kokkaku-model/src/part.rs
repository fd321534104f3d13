//! The 15 body parts, their names as reports and BVH joints spell them, and the body plan.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// A body part a sensor can be strapped to.
///
/// The order of the variants is the order of `labelling.md`'s table (trunk, arms, legs) and is
/// the order in which parts are listed everywhere (reports, BVH joints, snapshots).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[allow(missing_docs)] // the variant names are the documentation
pub enum Part {
    Hips,
    Chest,
    Head,
    LeftUpperArm,
    RightUpperArm,
    LeftForearm,
    RightForearm,
    LeftHand,
    RightHand,
    LeftThigh,
    RightThigh,
    LeftShin,
    RightShin,
    LeftFoot,
    RightFoot,
}

/// The performer's own left or right.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[allow(missing_docs)]
pub enum Side {
    Left,
    Right,
}

/// Arm or leg: the two kinds of limb chain, each with a proximal, middle and distal part.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[allow(missing_docs)]
pub enum Limb {
    Arm,
    Leg,
}

impl Part {
    /// Every part, in canonical order.
    pub const ALL: [Part; 15] = [
        Part::Hips,
        Part::Chest,
        Part::Head,
        Part::LeftUpperArm,
        Part::RightUpperArm,
        Part::LeftForearm,
        Part::RightForearm,
        Part::LeftHand,
        Part::RightHand,
        Part::LeftThigh,
        Part::RightThigh,
        Part::LeftShin,
        Part::RightShin,
        Part::LeftFoot,
        Part::RightFoot,
    ];

    /// The `snake_case` name used in reports, CSV and BVH joints.
    ///
    /// ```
    /// assert_eq!(kokkaku_model::Part::LeftForearm.name(), "left_forearm");
    /// ```
    pub fn name(self) -> &'static str {
        match self {
            Part::Hips => "hips",
            Part::Chest => "chest",
            Part::Head => "head",
            Part::LeftUpperArm => "left_upper_arm",
            Part::RightUpperArm => "right_upper_arm",
            Part::LeftForearm => "left_forearm",
            Part::RightForearm => "right_forearm",
            Part::LeftHand => "left_hand",
            Part::RightHand => "right_hand",
            Part::LeftThigh => "left_thigh",
            Part::RightThigh => "right_thigh",
            Part::LeftShin => "left_shin",
            Part::RightShin => "right_shin",
            Part::LeftFoot => "left_foot",
            Part::RightFoot => "right_foot",
        }
    }

    /// The position of this part in [`Part::ALL`].
    ///
    /// ```
    /// use kokkaku_model::Part;
    /// assert_eq!(Part::ALL[Part::Head.index()], Part::Head);
    /// ```
    pub fn index(self) -> usize {
        self as usize
    }

    /// The side of a limb part; `None` for hips, chest and head.
    ///
    /// ```
    /// use kokkaku_model::{Part, Side};
    /// assert_eq!(Part::RightShin.side(), Some(Side::Right));
    /// assert_eq!(Part::Chest.side(), None);
    /// ```
    pub fn side(self) -> Option<Side> {
        match self {
            Part::Hips | Part::Chest | Part::Head => None,
            Part::LeftUpperArm
            | Part::LeftForearm
            | Part::LeftHand
            | Part::LeftThigh
            | Part::LeftShin
            | Part::LeftFoot => Some(Side::Left),
            _ => Some(Side::Right),
        }
    }

    /// The limb a part belongs to and its place along it (0 proximal, 1 middle, 2 distal).
    ///
    /// ```
    /// use kokkaku_model::{Limb, Part};
    /// assert_eq!(Part::LeftHand.limb(), Some((Limb::Arm, 2)));
    /// assert_eq!(Part::Head.limb(), None);
    /// ```
    pub fn limb(self) -> Option<(Limb, usize)> {
        match self {
            Part::LeftUpperArm | Part::RightUpperArm => Some((Limb::Arm, 0)),
            Part::LeftForearm | Part::RightForearm => Some((Limb::Arm, 1)),
            Part::LeftHand | Part::RightHand => Some((Limb::Arm, 2)),
            Part::LeftThigh | Part::RightThigh => Some((Limb::Leg, 0)),
            Part::LeftShin | Part::RightShin => Some((Limb::Leg, 1)),
            Part::LeftFoot | Part::RightFoot => Some((Limb::Leg, 2)),
            Part::Hips | Part::Chest | Part::Head => None,
        }
    }

    /// The part of the given side, limb and place along the limb (0, 1 or 2).
    ///
    /// ```
    /// use kokkaku_model::{Limb, Part, Side};
    /// assert_eq!(Part::limb_part(Side::Left, Limb::Leg, 1), Some(Part::LeftShin));
    /// ```
    pub fn limb_part(side: Side, limb: Limb, place: usize) -> Option<Part> {
        let part = match (side, limb, place) {
            (Side::Left, Limb::Arm, 0) => Part::LeftUpperArm,
            (Side::Left, Limb::Arm, 1) => Part::LeftForearm,
            (Side::Left, Limb::Arm, 2) => Part::LeftHand,
            (Side::Right, Limb::Arm, 0) => Part::RightUpperArm,
            (Side::Right, Limb::Arm, 1) => Part::RightForearm,
            (Side::Right, Limb::Arm, 2) => Part::RightHand,
            (Side::Left, Limb::Leg, 0) => Part::LeftThigh,
            (Side::Left, Limb::Leg, 1) => Part::LeftShin,
            (Side::Left, Limb::Leg, 2) => Part::LeftFoot,
            (Side::Right, Limb::Leg, 0) => Part::RightThigh,
            (Side::Right, Limb::Leg, 1) => Part::RightShin,
            (Side::Right, Limb::Leg, 2) => Part::RightFoot,
            _ => return None,
        };
        Some(part)
    }

    /// The same part on the other side (trunk parts map to themselves).
    ///
    /// ```
    /// use kokkaku_model::Part;
    /// assert_eq!(Part::LeftHand.mirrored(), Part::RightHand);
    /// assert_eq!(Part::Hips.mirrored(), Part::Hips);
    /// ```
    #[must_use]
    pub fn mirrored(self) -> Part {
        match (self.side(), self.limb()) {
            (Some(side), Some((limb, place))) => {
                let other = match side {
                    Side::Left => Side::Right,
                    Side::Right => Side::Left,
                };
                Part::limb_part(other, limb, place).unwrap_or(self)
            }
            _ => self,
        }
    }

    /// The parent in the full body plan (all 15 parts present); `None` for the root, `hips`.
    ///
    /// ```
    /// use kokkaku_model::Part;
    /// assert_eq!(Part::LeftForearm.full_parent(), Some(Part::LeftUpperArm));
    /// assert_eq!(Part::Hips.full_parent(), None);
    /// ```
    pub fn full_parent(self) -> Option<Part> {
        match (self, self.limb()) {
            (Part::Hips, _) => None,
            (Part::Chest, _) => Some(Part::Hips),
            (Part::Head, _) | (_, Some((Limb::Arm, 0))) => Some(Part::Chest),
            (_, Some((Limb::Leg, 0))) => Some(Part::Hips),
            (_, Some((limb, place))) => Part::limb_part(self.side()?, limb, place - 1),
            (_, None) => None,
        }
    }

    /// The parent among the parts that are present: the nearest present ancestor in the full
    /// body plan (a hand whose forearm is missing hangs off the upper arm).
    ///
    /// ```
    /// use kokkaku_model::Part;
    /// let present = |p: Part| p != Part::LeftForearm;
    /// assert_eq!(Part::LeftHand.parent_among(present), Some(Part::LeftUpperArm));
    /// ```
    pub fn parent_among(self, present: impl Fn(Part) -> bool) -> Option<Part> {
        let mut parent = self.full_parent();
        while let Some(p) = parent {
            if present(p) {
                return Some(p);
            }
            parent = p.full_parent();
        }
        None
    }

    /// Whether a take may lack this part (the paper's preconditions): upper arm or forearm,
    /// thigh or shin. Trunk, head, hands and feet are always present.
    ///
    /// ```
    /// use kokkaku_model::Part;
    /// assert!(Part::RightShin.may_be_missing());
    /// assert!(!Part::RightFoot.may_be_missing());
    /// ```
    pub fn may_be_missing(self) -> bool {
        matches!(self.limb(), Some((_, 0 | 1)))
    }
}

impl fmt::Display for Part {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The error of parsing an unknown part name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown body part `{0}` (expected one of hips, chest, head, left_upper_arm, …)")]
pub struct UnknownPart(pub String);

impl FromStr for Part {
    type Err = UnknownPart;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Part::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| UnknownPart(s.to_owned()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for p in Part::ALL {
            assert_eq!(p.name().parse::<Part>().unwrap(), p);
        }
        assert!("elbow".parse::<Part>().is_err());
    }

    #[test]
    fn every_part_but_hips_has_a_parent_and_the_tree_is_rooted() {
        for p in Part::ALL {
            let mut steps = 0;
            let mut cur = p;
            while let Some(parent) = cur.full_parent() {
                cur = parent;
                steps += 1;
                assert!(steps < 5);
            }
            assert_eq!(cur, Part::Hips);
        }
    }

    #[test]
    fn mirrored_is_an_involution_that_flips_sides() {
        for p in Part::ALL {
            assert_eq!(p.mirrored().mirrored(), p);
            assert_eq!(p.mirrored().limb(), p.limb());
            if p.side().is_some() {
                assert_ne!(p.mirrored().side(), p.side());
            }
        }
    }

    #[test]
    fn eight_parts_may_be_missing() {
        assert_eq!(Part::ALL.iter().filter(|p| p.may_be_missing()).count(), 8);
    }
}
