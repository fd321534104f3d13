//! The positions-only fallback (dialects without orientations).
//!
//! Input: a [`CleanTake`] without orientations, 11 to 15 sensors. Output: the best body plan
//! under distance rigidity and reach (cost of an edge: the 5–95 % range of the two sensors'
//! distance plus a fifth of its 95th percentile), chosen among the near-cheapest by the
//! paper's height cues in upright frames (head highest, feet lowest, chest above hips; upright
//! readings before point-reflected ones), the end of a two-sensor chain the one reaching
//! farther from its hub, the middle sensor of a one-middle chain placed by reach (an upper
//! arm reaches less far from the chest than from the hand, a forearm the other way: the
//! paper's step 8 at full stretch), left and right by a per-frame vote of the paper's step 7
//! in the performer's facing frame (forward: where the hands and feet are, on average, from
//! the hips in that frame). All weaker than the joint fits; the caller warns.

use glam::DVec3;
use kokkaku_model::{Axis, Part, SignedAxis};

use super::plan::{self, Plan};
use super::{apply_sides, confidence, undecided};
use crate::clean::{CleanTake, spread};
use crate::stats::{mean_heights, pair_distances};
use crate::trace::step;
use crate::up::decide_up;
use crate::{LabelOptions, MethodResult, UpChoice};

/// Weight of the reach (the largest distance, 95th percentile) in an edge's cost, against the
/// distance's range (the rigidity, weight 1).
const REACH: f64 = 0.2;
/// Frames the distance quantiles are taken over.
const DIST_FRAMES: usize = 400;

/// Quantiles of the distance between two sensors over the valid frames of a spread sample.
#[derive(Clone, Copy, Debug, Default)]
struct Dist {
    /// 5th percentile.
    lo: f64,
    /// 95th percentile: how far apart the two get (the reach).
    hi: f64,
    /// Frames with both valid.
    count: usize,
}

/// Distance quantiles of every pair, `i * n + j` (symmetric).
fn distances(take: &CleanTake<'_>, frames: &[usize]) -> Vec<Dist> {
    let n = take.sensors();
    let mut out = vec![Dist::default(); n * n];
    let mut buf = Vec::with_capacity(frames.len());
    for i in 0..n {
        for j in i + 1..n {
            pair_distances(take, i, j, frames, &mut buf);
            if buf.is_empty() {
                continue;
            }
            buf.sort_by(f64::total_cmp);
            let q = |f: f64| buf[((buf.len() - 1) as f64 * f).round() as usize];
            let d = Dist {
                lo: q(0.05),
                hi: q(0.95),
                count: buf.len(),
            };
            out[i * n + j] = d;
            out[j * n + i] = d;
        }
    }
    out
}

/// Edge costs, `i * n + j`: the range of the two sensors' distance (rigidity: sensors on
/// neighbouring segments keep their distance best) plus a share of their reach (nearness: a
/// joint bounds how far apart its two sensors can get, whatever the pose, where a median
/// depends on the pose the take dwells in). The 5–95 % range ignores what cleaning missed, and
/// unlike a median deviation it sees a joint that bends only now and then.
fn edge_costs(dist: &[Dist]) -> Vec<f64> {
    dist.iter()
        .map(|d| {
            if d.count > 0 {
                (d.hi - d.lo) + REACH * d.hi
            } else {
                f64::INFINITY
            }
        })
        .collect()
}

pub(crate) fn run(take: &CleanTake<'_>, opts: &LabelOptions) -> MethodResult {
    let n = take.sensors();
    let mut warnings = Vec::new();
    let dist = distances(
        take,
        &spread(&(0..take.frames()).collect::<Vec<_>>(), DIST_FRAMES),
    );
    let cost = edge_costs(&dist);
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
    let (mut best, ties, key) = upright_choice(take, &result.plans, first.cost, &frames, forced);
    for ci in 0..best.chains.len() {
        let hub = if ci < 2 { best.chest } else { best.hips };
        let reach = |a: usize, b: usize| dist[a * n + b].hi;
        // A two-sensor chain's end is the hand or foot: the one reaching farther from the hub
        // (a stretched limb shows it). Rigidity cannot tell the ends apart (the chain's two
        // edges cost the same either way round).
        if let [x, k] = best.chains[ci].sensors[..]
            && reach(hub, x) > reach(hub, k)
        {
            best.chains[ci].sensors.swap(0, 1);
        }
        // The middle sensor of a one-middle chain: an upper arm (thigh) when it reaches less
        // far from the hub than from the hand (foot), a forearm (shin) otherwise (the paper's
        // step 8, measured at full stretch). Rigidity misleads here: a shoulder that swings
        // moves an upper-arm sensor against the chest more than a still elbow against the hand.
        if let [x, k] = best.chains[ci].sensors[..] {
            best.chains[ci].places[0] = usize::from(reach(hub, x) > reach(x, k));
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
    if up.upright.len() >= MIN_UPRIGHT {
        warnings.extend(uncross(take, &mut best, &cost, &up.upright));
    }
    let (pairs, margins) = vote_sides(take, &best, up.axis.unit(), sign, &frames);
    apply_sides(&best, &pairs, &mut parts);
    trace.push(step(
        "sides",
        &parts,
        best.edges(),
        format!("margins {margins:?}"),
    ));
    let mut conf = confidence::per_sensor(&result.plans, n, &best, margins);
    // Against a plan the height cues did not tell apart from the chosen one, only rigidity
    // decided, and the search keeps plans up to `POS_TIE` apart because rigidity ranks them
    // alike: such a rival's cost gap is measured against that band, not against the 6-DOF
    // scale (a plan a few per cent dearer is as good as level).
    let roles = best.roles(n);
    for (s, c) in conf.iter_mut().enumerate() {
        let gap = ties
            .iter()
            .filter(|p| p.roles(n)[s] != roles[s])
            .map(|p| ((p.cost - best.cost) / best.cost.max(1e-12)).max(0.0))
            .fold(f64::INFINITY, f64::min);
        if gap.is_finite() {
            *c = c.min(gap / (gap + (POS_TIE - 1.0)));
        }
    }
    // The chosen plan breaks a height cue in its own upright frames (a sensor above its head or
    // below a foot, or the chest below the hips; one foot below the other is every plan's
    // lot), or no frame is upright at all: the cheapest plans that rigidity offered all read
    // the body wrongly somewhere (or nothing checked them), and the true plan may lie beyond
    // the plans kept. No label of it deserves to pass the bulk review unseen.
    if key.1 > 1 {
        for c in &mut conf {
            *c = c.min(HEIGHTS_BROKEN);
        }
    }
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

/// Fewest upright frames for the limbs' pairing to be checked in them.
const MIN_UPRIGHT: usize = 30;

/// Two chains of a pair whose tails were swapped (thigh of one leg, shin and foot of the other)
/// cost rigidity alike where the knees bend together (squatting, sitting) and the thighs or
/// shins keep their distance to each other: then the upright frames decide, where each limb
/// hangs on its own side and a limb's sensors are nearer each other than across the body.
/// Swaps the tails where that pairing is nearer and its rigidity cost within the tie band.
fn uncross(take: &CleanTake<'_>, plan: &mut Plan, cost: &[f64], upright: &[usize]) -> Vec<String> {
    let n = take.sensors();
    let mean_dist = |a: usize, b: usize| {
        let (mut s, mut c) = (0.0, 0usize);
        for &t in upright {
            if take.valid(a, t) && take.valid(b, t) {
                s += take.position(a, t).distance(take.position(b, t));
                c += 1;
            }
        }
        if c == 0 { f64::INFINITY } else { s / c as f64 }
    };
    let mut notes = Vec::new();
    for (a, b) in [(0usize, 1usize), (2, 3)] {
        let (ca, cb) = (plan.chains[a].clone(), plan.chains[b].clone());
        if ca.places != cb.places {
            continue;
        }
        for k in 1..ca.sensors.len() {
            let (pa, pb) = (ca.sensors[k - 1], cb.sensors[k - 1]);
            let (xa, xb) = (ca.sensors[k], cb.sensors[k]);
            let now = cost[pa * n + xa] + cost[pb * n + xb];
            let swapped = cost[pa * n + xb] + cost[pb * n + xa];
            let near_now = mean_dist(pa, xa) + mean_dist(pb, xb);
            let near_swapped = mean_dist(pa, xb) + mean_dist(pb, xa);
            if swapped <= now * POS_TIE && near_swapped < near_now {
                let (ta, tb) = (ca.sensors[k..].to_vec(), cb.sensors[k..].to_vec());
                plan.chains[a].sensors.truncate(k);
                plan.chains[a].sensors.extend(tb);
                plan.chains[b].sensors.truncate(k);
                plan.chains[b].sensors.extend(ta);
                plan.cost += swapped - now;
                notes.push(format!(
                    "positions only: two limbs' tails swapped: nearer each other's proximal sensors in upright frames ({near_swapped:.3} against {near_now:.3}), rigidity alike"
                ));
                break;
            }
        }
    }
    notes
}

/// Plans kept from the rigidity search: distance rigidity alone often ranks the true plan a
/// few places down (a body held still is rigid everywhere), so heights choose among more.
const POS_PLANS: usize = 192;
/// The most confidence a label gets when the chosen plan breaks a height cue: under the bulk
/// review threshold (0.1), as the side vote's cap where its cues disagree.
const HEIGHTS_BROKEN: f64 = 0.05;
/// Plans whose cost is within this factor of the best compete on heights.
const POS_TIE: f64 = 1.25;

/// Among the plans that fit rigidity alike, the one whose head is highest and feet lowest in
/// its own upright frames (the paper's height cues, steps 2 and 6, from upright frames only),
/// upright readings before point-reflected ones; cost breaks ties.
fn upright_choice(
    take: &CleanTake<'_>,
    plans: &[Plan],
    best_cost: f64,
    frames: &[usize],
    forced: Option<SignedAxis>,
) -> (Plan, Vec<Plan>, (bool, usize)) {
    let n = take.sensors();
    let score = |p: &Plan| {
        let feet = [
            *p.chains[2].sensors.last().unwrap_or(&0),
            *p.chains[3].sensors.last().unwrap_or(&0),
        ];
        let up = decide_up(take, p.head, feet, frames, forced);
        if up.upright.is_empty() {
            return (true, usize::MAX);
        }
        let h = mean_heights(
            take,
            up.axis.unit() * if up.reflect { -1.0 } else { 1.0 },
            Some(&up.upright),
        );
        let above = |s: usize| (0..n).filter(|&o| h[o] > h[s]).count();
        let below = |s: usize| (0..n).filter(|&o| h[o] < h[s]).count();
        // A plan read upside down (head and feet swapped, the take point-reflected) fits
        // distances exactly as well as the upright one of a reflected take, and a still body
        // offers such plans in plenty: an upright reading among the ties is the likelier one
        // (as for 6-DOF takes).
        (
            up.reflect,
            above(p.head) + below(feet[0]) + below(feet[1]) + usize::from(h[p.chest] < h[p.hips]),
        )
    };
    let scored: Vec<(&Plan, (bool, usize))> = plans
        .iter()
        .filter(|p| p.cost <= best_cost * POS_TIE)
        .map(|p| (p, score(p)))
        .collect();
    let Some((chosen, key)) = scored
        .iter()
        .min_by(|a, b| a.1.cmp(&b.1).then(a.0.cost.total_cmp(&b.0.cost)))
        .map(|(p, k)| ((*p).clone(), *k))
    else {
        return (plans[0].clone(), Vec::new(), (true, usize::MAX));
    };
    // The rivals the heights scored level with the chosen plan: rigidity alone chose.
    let ties = scored
        .iter()
        .filter(|(p, k)| *k == key && p.cost > chosen.cost)
        .map(|(p, _)| (*p).clone())
        .collect();
    (chosen, ties, key)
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

/// Development diagnostics: the true edges' costs and ranks, the true plan's cost against the
/// search's.
pub(crate) fn debug(take: &CleanTake<'_>, truth: &[Part]) -> String {
    use std::fmt::Write;
    let n = take.sensors();
    let dist = distances(
        take,
        &spread(&(0..take.frames()).collect::<Vec<_>>(), DIST_FRAMES),
    );
    let cost = edge_costs(&dist);
    let present = |p: Part| truth.contains(&p);
    let mut out = String::new();
    let mut true_cost = 0.0;
    for (c, &pc) in truth.iter().enumerate() {
        let Some(pp) = pc.parent_among(present) else {
            continue;
        };
        let p = truth.iter().position(|&x| x == pp).unwrap_or(0);
        let d = dist[p * n + c];
        true_cost += cost[p * n + c];
        let mut others: Vec<(f64, usize)> = (0..n)
            .filter(|&u| u != c)
            .map(|u| (cost[u * n + c], u))
            .collect();
        others.sort_by(|a, b| a.0.total_cmp(&b.0));
        let rank = others.iter().position(|(_, u)| *u == p).unwrap_or(99);
        let _ = writeln!(
            out,
            "{:>15} <- {:>15} cost {:.4} (distance {:.3}..{:.3}) rank {rank}  cheapest: {}",
            pc.name(),
            pp.name(),
            cost[p * n + c],
            d.lo,
            d.hi,
            others
                .iter()
                .take(3)
                .map(|(v, u)| format!("{}:{v:.4}", truth[*u].name()))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    let r = plan::search(n, &cost, &cost, POS_PLANS);
    let _ = writeln!(
        out,
        "true plan cost {true_cost:.4}; search: {} plans, best {:?}, exhaustive {}",
        r.plans.len(),
        r.plans.iter().take(5).map(|p| p.cost).collect::<Vec<_>>(),
        r.exhaustive
    );
    out
}
