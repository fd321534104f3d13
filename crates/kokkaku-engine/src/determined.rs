//! Which joint positions a take pins down, and why not where it does not.
//!
//! The joint fit (O'Brien et al. 2000) finds a joint only in the directions the motion turns
//! the two segments about each other; a wrist that never bends leaves its joint anywhere on a
//! line. The skeleton still places such joints (anchored to a neighbour, or at the point
//! nearest both sensors) and flags them with `free_axes`; this module turns those flags into a
//! yes/no with the reason, for reports and for tests that compare joints with a truth. Where
//! joints are placed depends on what the export makes of a missing segment
//! ([`MissingParts`]): [`undetermined_in`] answers for either.

use kokkaku_model::{MissingParts, Part, Skeleton, SkeletonJoint, VirtualJoint};

/// Why the take leaves `part`'s world position undetermined, or `None` where it determines it.
///
/// A joint spanning one missing segment (oriented take) is placed by the two-point fit: its
/// own joint on its sensor, held on the parent at its mean position there (see
/// `skeleton.rs`). It is undetermined when the fit leaves that joint free on its sensor
/// (`free_axes`), or when the missing segment's motion moves it by `residual_limit_m` or more
/// RMS about where the parent holds it (its residual: one joint cannot stand for two). A
/// joint spanning two missing segments, or any in a positions-only take, is undetermined.
/// Another joint is undetermined when its fit residual is at least `residual_limit_m` (no
/// single joint fits: the CMU spine is several), when it has free directions no anchor fixes (two or more; one on a
/// shoulder or hip, which the engine does not anchor — the head and the elbows, wrists, knees
/// and ankles are anchored), or when a joint above it is undetermined (world positions chain
/// from the parent's). The root has no joint of its own: it is the midpoint of the legs' hip
/// joints, determined where each is (a shin on the hips gives its hip by the missing-bone fit).
pub fn undetermined(skeleton: &Skeleton, part: Part, residual_limit_m: f64) -> Option<String> {
    undetermined_in(skeleton, part, residual_limit_m, MissingParts::Absent)
}

/// [`undetermined`] for the joints as `missing` places them: with [`MissingParts::Virtual`] a
/// joint spanning a missing segment goes through the segment's virtual joint (see
/// `kokkaku_model::Skeleton::world_joints_with`), so the missing segment's motion no longer
/// moves it about a fixed place; it and the virtual joint are undetermined where the take
/// leaves either point of the two-point fit free (on the child's sensor the child's own
/// joint, on the parent's the segment's proximal joint), where the distance between them
/// varies by `residual_limit_m` RMS or more (no rigid segment between them), or below an
/// undetermined joint. A virtual part is a valid `part` here; a part neither present nor
/// virtual is undetermined.
pub fn undetermined_in(
    skeleton: &Skeleton,
    part: Part,
    residual_limit_m: f64,
    missing: MissingParts,
) -> Option<String> {
    // A virtual joint: the missing part of a joint spanning it.
    if let Some((j, v)) = skeleton.joints.iter().find_map(|j| {
        skeleton
            .virtual_of(j, missing)
            .filter(|v| v.part == part)
            .map(|v| (j, v))
    }) {
        if v.free_axes > 0 {
            return Some(format!(
                "virtual {part}: the take leaves its joint free along {} axes on {}'s sensor",
                v.free_axes, j.parent
            ));
        }
        return virtual_bone(j, v, residual_limit_m).or_else(|| {
            (j.parent != Part::Hips)
                .then(|| undetermined_in(skeleton, j.parent, residual_limit_m, missing))
                .flatten()
                .map(|why| format!("below {why}"))
        });
    }
    let Some(j) = skeleton.joint(part) else {
        if part != Part::Hips {
            return Some(format!("{part} is not in the skeleton"));
        }
        return skeleton
            .children_of(Part::Hips)
            .into_iter()
            .filter(|c| c.side().is_some())
            .filter_map(|c| skeleton.joint(c))
            .find_map(|j| {
                if j.spans_missing.is_empty() {
                    return undetermined_in(skeleton, j.part, residual_limit_m, missing);
                }
                // A shin on the hips gives its hip joint by the two-point fit's point there,
                // which is the virtual thigh's joint: judged as that joint is. (Missing parts
                // absent keeps the answer it always gave, for the callers that pin it.)
                skeleton
                    .virtual_of(j, missing)
                    .filter(|v| v.free_axes > 0)
                    .map(|v| {
                        format!(
                            "{}'s hip joint across the missing {} is free along {} axes on the hips sensor",
                            j.part, v.part, v.free_axes
                        )
                    })
            })
            .map(|why| format!("root from the legs: {why}"));
    };
    if let Some(v) = skeleton.virtual_of(j, missing) {
        if j.free_axes > 0 {
            return Some(format!(
                "{part} below the virtual {}: the take leaves its joint free along {} axes on its sensor",
                v.part, j.free_axes
            ));
        }
        return virtual_bone(j, v, residual_limit_m).or_else(|| {
            undetermined_in(skeleton, v.part, residual_limit_m, missing)
                .map(|why| format!("below {why}"))
        });
    }
    if !j.spans_missing.is_empty() {
        let names = j
            .spans_missing
            .iter()
            .map(|p| p.name())
            .collect::<Vec<_>>()
            .join(", ");
        if j.spans_missing.len() > 1 || skeleton.positions_only {
            return Some(format!("{part} spans the missing {names}"));
        }
        if j.free_axes > 0 {
            return Some(format!(
                "{part} spans the missing {names}: the take leaves its joint free along {} axes on its sensor",
                j.free_axes
            ));
        }
        if j.rms >= residual_limit_m {
            return Some(format!(
                "{part} spans the missing {names}: its joint is determined on its sensor, but held on {} it moves {:.1} mm RMS with the missing {names}",
                j.parent,
                j.rms * 1e3
            ));
        }
    } else if j.rms >= residual_limit_m {
        return Some(format!(
            "{part} fits with a {:.1} mm residual: no single joint",
            j.rms * 1e3
        ));
    }
    let anchored = part == Part::Head || matches!(part.limb(), Some((_, 1 | 2)));
    if j.free_axes >= 2 || (j.free_axes == 1 && !anchored) {
        return Some(format!(
            "{part} has {} free axes: the take leaves its joint's standard error along them over 2 cm",
            j.free_axes
        ));
    }
    if j.parent == Part::Hips {
        None
    } else {
        undetermined_in(skeleton, j.parent, residual_limit_m, missing)
            .map(|why| format!("below {why}"))
    }
}

/// Why a virtual joint's segment is no rigid bone: the distance between the fit's two points
/// varies by `residual_limit_m` RMS or more.
fn virtual_bone(j: &SkeletonJoint, v: &VirtualJoint, residual_limit_m: f64) -> Option<String> {
    (v.rms >= residual_limit_m).then(|| {
        format!(
            "virtual {}: the distance from {}'s point to {}'s joint varies by {:.1} mm RMS",
            v.part,
            j.parent,
            j.part,
            v.rms * 1e3
        )
    })
}
