//! The positions-only fallback (dialects without orientations).
//!
//! Input: a [`CleanTake`] without orientations, 11 to 15 sensors. Output: the best body plan
//! under distance rigidity (cost of an edge: the standard deviation of the two sensors'
//! distance), chosen among the near-cheapest by the paper's height cues in upright frames (head
//! highest, feet lowest, chest above hips), the end of a two-sensor chain the one farther from
//! its hub, the middle sensor of a one-middle chain placed by rigidity (an upper arm keeps
//! its distance to the chest better than to the hand, a forearm the other way), left and right
//! by a per-frame vote of the paper's step 7 in the performer's facing frame (forward: where
//! the hands and feet are, on average, from the hips in that frame). All weaker than the
//! joint fits; the caller warns.

use glam::DVec3;
use kokkaku_model::{Axis, Part, SignedAxis};

use super::plan::{self, Plan};
use super::{apply_sides, confidence, undecided};
use crate::clean::{CleanTake, spread};
use crate::stats::{mean_heights, pair_stats};
use crate::trace::step;
use crate::up::decide_up;
use crate::{LabelOptions, MethodResult, UpChoice};

/// Weight of the mean distance in an edge's cost.
const NEARNESS: f64 = 0.1;

pub(crate) fn run(take: &CleanTake<'_>, opts: &LabelOptions) -> MethodResult {
    let n = take.sensors();
    let mut warnings = Vec::new();
    let stats = pair_stats(take);
    let mut cost = vec![f64::INFINITY; n * n];
    for i in 0..n {
        for j in 0..n {
            if i != j {
                let s = stats.get(i, j);
                // MAD is robust to what cleaning missed; 1.4826 makes it a standard deviation.
                let sd = (1.4826 * s.mad).max(s.var.sqrt() * 0.25);
                // Rigidity first, nearness second: neighbouring segments' sensors keep their
                // distance best and are near (the paper's two cues in one cost).
                if s.count > 0 && sd.is_finite() {
                    cost[i * n + j] = sd + NEARNESS * s.median;
                }
            }
        }
    }
    let result = plan::search(n, &cost, &cost, POS_PLANS);
    let Some(first) = result.plans.first() else {
        warnings.push("positions only: no body plan fits".into());
        return undecided(n, warnings, Vec::new());
    };
    let forced = match opts.up {
        UpChoice::Auto => None,
        UpChoice::Axis(a) => Some(a),
    };
    let frames = spread(&(0..take.frames()).collect::<Vec<_>>(), 600);
    let mut best = upright_choice(take, &result.plans, first.cost, &frames, forced);
    for ci in 0..best.chains.len() {
        let hub = if ci < 2 { best.chest } else { best.hips };
        // A two-sensor chain's end is the hand or foot: the one farther from the hub. Rigidity
        // cannot tell the ends apart (the chain's two edges cost the same either way round).
        if let [x, k] = best.chains[ci].sensors[..]
            && stats.get(hub, x).median > stats.get(hub, k).median
        {
            best.chains[ci].sensors.swap(0, 1);
        }
        // Place the middle by rigidity: an upper arm (thigh) keeps its distance to the hub
        // better than to the hand (foot), a forearm (shin) the other way.
        if let [x, k] = best.chains[ci].sensors[..] {
            best.chains[ci].places[0] = usize::from(cost[hub * n + x] > cost[x * n + k]);
        }
    }
    let mut parts = vec![None; n];
    parts[best.hips] = Some(Part::Hips);
    parts[best.chest] = Some(Part::Chest);
    parts[best.head] = Some(Part::Head);
    let mut trace = vec![step(
        "plan_search",
        &parts,
        best.edges(),
        format!("best plan cost {:.4}", best.cost),
    )];
    let feet = [
        *best.chains[2].sensors.last().unwrap_or(&0),
        *best.chains[3].sensors.last().unwrap_or(&0),
    ];
    let up = decide_up(take, best.head, feet, &frames, forced);
    if up.reflect {
        warnings.push(
            "hemisphere: the body is upside down along the declared up; positions point-reflected"
                .into(),
        );
    }
    if forced.is_none() && up.axis != SignedAxis::new(Axis::Y, false) {
        warnings.push(format!(
            "up axis: the data say {} is up, not the declared +y",
            up.axis
        ));
    }
    let sign = if up.reflect { -1.0 } else { 1.0 };
    let (pairs, margins) = vote_sides(take, &best, up.axis.unit(), sign, &frames);
    apply_sides(&best, &pairs, &mut parts);
    trace.push(step(
        "sides",
        &parts,
        best.edges(),
        format!("margins {margins:?}"),
    ));
    let conf = confidence::per_sensor(&result.plans, n, &best, margins);
    confidence::warn_low(&parts, &conf, take, &mut warnings);
    MethodResult {
        parts,
        confidence: conf,
        warnings,
        trace,
        up: up.axis,
        up_margin: up.margin,
        reflected: up.reflect,
    }
}

/// Plans kept from the rigidity search: distance rigidity alone often ranks the true plan a
/// few places down (a body held still is rigid everywhere), so heights choose among more.
const POS_PLANS: usize = 192;
/// Plans whose cost is within this factor of the best compete on heights.
const POS_TIE: f64 = 1.25;

/// Among the plans that fit rigidity alike, the one whose head is highest and feet lowest in
/// its own upright frames (the paper's height cues, steps 2 and 6, from upright frames only);
/// cost breaks ties.
fn upright_choice(
    take: &CleanTake<'_>,
    plans: &[Plan],
    best_cost: f64,
    frames: &[usize],
    forced: Option<SignedAxis>,
) -> Plan {
    let n = take.sensors();
    let score = |p: &Plan| {
        let feet = [
            *p.chains[2].sensors.last().unwrap_or(&0),
            *p.chains[3].sensors.last().unwrap_or(&0),
        ];
        let up = decide_up(take, p.head, feet, frames, forced);
        if up.upright.is_empty() {
            return usize::MAX;
        }
        let h = mean_heights(
            take,
            up.axis.unit() * if up.reflect { -1.0 } else { 1.0 },
            Some(&up.upright),
        );
        let above = |s: usize| (0..n).filter(|&o| h[o] > h[s]).count();
        let below = |s: usize| (0..n).filter(|&o| h[o] < h[s]).count();
        above(p.head) + below(feet[0]) + below(feet[1]) + usize::from(h[p.chest] < h[p.hips])
    };
    plans
        .iter()
        .filter(|p| p.cost <= best_cost * POS_TIE)
        .map(|p| (p, score(p)))
        .min_by(|a, b| a.1.cmp(&b.1).then(a.0.cost.total_cmp(&b.0.cost)))
        .map_or_else(|| plans[0].clone(), |(p, _)| p.clone())
}

/// Per frame, in the facing frame: forward from the hips to the mean of the extremities
/// (horizontal), left = up × forward; each chain pair votes by its sensors' mean position.
fn vote_sides(
    take: &CleanTake<'_>,
    plan: &Plan,
    up: DVec3,
    sign: f64,
    frames: &[usize],
) -> (Vec<(usize, usize)>, [f64; 2]) {
    let flat = |v: DVec3| v - up * v.dot(up);
    let ends: Vec<usize> = plan
        .chains
        .iter()
        .filter_map(|c| c.sensors.last().copied())
        .collect();
    let mut out = Vec::new();
    let mut margins = [0.0; 2];
    for (k, (a, b)) in [(0usize, 1usize), (2, 3)].into_iter().enumerate() {
        let (mut va, mut vb) = (0usize, 0usize);
        for &t in frames {
            let all = std::iter::once(plan.hips)
                .chain(ends.iter().copied())
                .chain(plan.chains[a].sensors.iter().copied())
                .chain(plan.chains[b].sensors.iter().copied())
                .all(|i| take.valid(i, t));
            if !all {
                continue;
            }
            let hips = take.position(plan.hips, t) * sign;
            let fwd = flat(
                ends.iter()
                    .map(|&e| take.position(e, t) * sign - hips)
                    .sum::<DVec3>(),
            );
            let left = up.cross(fwd);
            let mean = |c: usize| {
                let s = &plan.chains[c].sensors;
                s.iter().map(|&i| take.position(i, t) * sign).sum::<DVec3>() / s.len() as f64
            };
            if (mean(a) - mean(b)).dot(left) > 0.0 {
                va += 1;
            } else {
                vb += 1;
            }
        }
        let total = (va + vb).max(1) as f64;
        margins[k] = (va.abs_diff(vb)) as f64 / total;
        out.push(if va >= vb { (a, b) } else { (b, a) });
    }
    (out, margins)
}
