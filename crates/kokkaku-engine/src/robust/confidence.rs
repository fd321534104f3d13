//! Confidence per label from the decisions' margins.
//!
//! Input: the cheapest plans (best first), the side margins. Output: per sensor a confidence
//! in 0..1: the smaller of the topology margin (how much more the cheapest plan that gives
//! this sensor another role costs, relative to the best plan's cost) and, for limb parts, the
//! side margin of its limb pair.

use kokkaku_model::{Limb, Part};

use super::plan::Plan;
use crate::clean::CleanTake;

/// A relative cost gap of this size gives a confidence of one half.
const HALF_GAP: f64 = 0.05;
/// Below this a label is reported as a low-margin decision.
pub(crate) const LOW: f64 = 0.5;

/// Confidence of each sensor's label under `best`.
pub(crate) fn per_sensor(plans: &[Plan], n: usize, best: &Plan, side: [f64; 2]) -> Vec<f64> {
    let roles = best.roles(n);
    let other_roles: Vec<(f64, Vec<super::plan::Role>)> =
        plans.iter().skip(1).map(|p| (p.cost, p.roles(n))).collect();
    let fallback_gap = plans.last().map_or(f64::INFINITY, |p| p.cost - best.cost);
    let scale = best.cost.max(1e-12);
    (0..n)
        .map(|s| {
            let gap = other_roles.iter().find(|(_, r)| r[s] != roles[s]).map_or(
                if plans.len() > 1 {
                    fallback_gap
                } else {
                    f64::INFINITY
                },
                |(c, _)| c - best.cost,
            );
            let r = (gap / scale).max(0.0);
            let topo = if r.is_infinite() {
                1.0
            } else {
                r / (r + HALF_GAP)
            };
            let side_m = match roles[s].0 {
                3 => side[0],
                4 => side[1],
                _ => 1.0,
            };
            topo.min(side_m)
        })
        .collect()
}

/// Adds a warning for every label below [`LOW`].
pub(crate) fn warn_low(
    parts: &[Option<Part>],
    conf: &[f64],
    take: &CleanTake<'_>,
    warnings: &mut Vec<String>,
) {
    for (i, (p, c)) in parts.iter().zip(conf).enumerate() {
        if let Some(p) = p
            && *c < LOW
        {
            let what = match p.limb() {
                Some((Limb::Arm | Limb::Leg, _)) => "role or side",
                None => "role",
            };
            warnings.push(format!(
                "low margin: sensor `{}` as {p} (confidence {c:.2}, {what})",
                take.recording().sensors[i].name
            ));
        }
    }
}
