//! Which joint positions a take pins down, and why not where it does not.
//!
//! The joint fit (O'Brien et al. 2000) finds a joint only in the directions the motion turns
//! the two segments about each other; a wrist that never bends leaves its joint anywhere on a
//! line. The skeleton still places such joints (anchored to a neighbour, or at the point
//! nearest both sensors) and flags them with `free_axes`; this module turns those flags into a
//! yes/no with the reason, for reports and for tests that compare joints with a truth.

use kokkaku_model::{Part, Skeleton};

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
    let Some(j) = skeleton.joint(part) else {
        return skeleton
            .children_of(Part::Hips)
            .into_iter()
            .filter(|c| c.side().is_some())
            .filter(|c| {
                skeleton
                    .joint(*c)
                    .is_some_and(|j| j.spans_missing.is_empty())
            })
            .find_map(|c| undetermined(skeleton, c, residual_limit_m))
            .map(|why| format!("root from the legs: {why}"));
    };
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
            "{part} has {} free axes: the take turns it about the others by less than the floor (±1°, or 25 times the angle noise)",
            j.free_axes
        ));
    }
    if j.parent == Part::Hips {
        None
    } else {
        undetermined(skeleton, j.parent, residual_limit_m).map(|why| format!("below {why}"))
    }
}
