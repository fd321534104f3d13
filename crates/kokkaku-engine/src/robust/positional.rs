//! The positions-only fallback (dialects without orientations).
//!
//! Input: a [`CleanTake`] without orientations, 11 to 15 sensors. Output: the best body plan
//! under distance rigidity and reach (cost of an edge: the 5–95 % range of the two sensors'
//! distance plus a fifth of its 95th percentile; across a missing segment the reach counts
//! half), chosen among the near-cheapest by the paper's height cues in upright frames (head
//! highest, feet lowest, chest above hips; upright readings before point-reflected ones; one
//! up axis for every rival), the end of a two-sensor chain the sensor farther out along the
//! limb by reach, rigidity to the hub and spread in the trunk's frame together, the middle
//! sensor of a one-middle chain placed by reach (an upper arm reaches less far from the chest
//! than from the hand, a forearm the other way: the paper's step 8 at full stretch), by the
//! rigidity across the wrist or ankle, and for arms by the pair's length against the trunk's
//! (an arm held folded never stretches), left and
//! right by a per-frame vote of the paper's step 7 in the performer's facing frame (forward:
//! where the hands and feet are, on average, from the hips in that frame; the arms by their
//! proximal sensors). Confidence: per label the nearest rival plan giving it another role (a
//! rival the heights scored level by its rigidity gap; one the heights rejected by how far
//! its mean heights break their cues, graded by the body's height span: under the review
//! threshold where they reject it narrowly), the margins of the chain order and middle, the
//! side vote. All weaker than the joint fits; the caller warns.

use glam::DVec3;
use kokkaku_model::{Axis, Part, SignedAxis};

use super::plan::{self, Plan};
use super::{apply_sides, confidence, undecided};
use crate::clean::{CleanTake, spread_range};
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

/// Costs of edges across a missing segment, `i * n + j`: the same rigidity, and the reach
/// counted per segment spanned (half of it: the two sensors sit a whole segment further
/// apart than neighbours do). A full reach would make every skip edge dear for its length
/// alone, and let a short, still pair (a hand hanging by the hips) take a missing segment's
/// place: the spine then shifts a segment along to make room.
fn skip_costs(dist: &[Dist]) -> Vec<f64> {
    dist.iter()
        .map(|d| {
            if d.count > 0 {
                (d.hi - d.lo) + 0.5 * REACH * d.hi
            } else {
                f64::INFINITY
            }
        })
        .collect()
}

pub(crate) fn run(take: &CleanTake<'_>, opts: &LabelOptions) -> MethodResult {
    let n = take.sensors();
    let mut warnings = Vec::new();
    let dist = distances(take, &spread_range(take.frames(), DIST_FRAMES));
    let cost = edge_costs(&dist);
    let skip = skip_costs(&dist);
    let result = plan::search(n, &cost, &skip, POS_PLANS);
    let Some(first) = result.plans.first() else {
        warnings.push("positions only: no body plan fits".into());
        return undecided(n, warnings, Vec::new());
    };
    let forced = match opts.up {
        UpChoice::Auto => None,
        UpChoice::Axis(a) => Some(a),
    };
    let frames = spread_range(take.frames(), 600);
    let (mut best, rivals, score) =
        upright_choice(take, &result.plans, first.cost, &frames, forced);
    let key = score.0;
    // How clearly each chain's order and middle showed (log ratios; infinite where the plan
    // itself decided: a chain of three).
    let mut order_margin = [f64::INFINITY; 4];
    let mut place_margin = [f64::INFINITY; 4];
    for ci in 0..best.chains.len() {
        let hub = if ci < 2 { best.chest } else { best.hips };
        // A two-sensor chain's end is the hand or foot: the one farther out along the limb.
        if let [x, k] = best.chains[ci].sensors[..] {
            let out = outwardness(take, &best, &dist, hub, x, k, &frames);
            if out < 0.0 {
                best.chains[ci].sensors.swap(0, 1);
            }
            order_margin[ci] = out.abs();
        }
        // The middle sensor of a one-middle chain: a forearm (shin) when `middle_cue` says
        // it sits nearer the hand (foot) than the hub does, an upper arm (thigh) otherwise.
        if let [x, k] = best.chains[ci].sensors[..] {
            let m = middle_cue(&dist, n, &best, hub, x, k);
            best.chains[ci].places[0] = usize::from(m > 0.0);
            place_margin[ci] = m.abs();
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
    let mut conf = confidence_of(n, &best, &rivals, score, &result.plans, margins);
    for (ci, c) in best.chains.iter().enumerate() {
        for (k, &s) in c.sensors.iter().enumerate() {
            conf[s] = conf[s].min(margin_confidence(order_margin[ci], ORDER_NOISE));
            if k == 0 {
                let noise = [PLACE_NOISE_ARM, PLACE_NOISE_LEG][ci / 2];
                conf[s] = conf[s].min(margin_confidence(place_margin[ci], noise));
            }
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
    // Legs only: hands clap, cross and grasp the other forearm (arms folded behind the
    // back), so a hand is often nearer the other arm than its own.
    for (a, b) in [(2usize, 3usize)] {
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
/// Relative rigidity cost gap at which a rival plan that reads the trunk otherwise (another
/// hips, chest or head) leaves a label confidence one half: over twice the tie band, since
/// distance rigidity alone ranks the true trunk a few per cent dearer than a wrong one at times
/// (a spine read one segment along, a thigh as the hips, where the heights pass both, and the
/// limbs then hang from the wrong hubs). Over the seed sweeps (40000..41000, 70000..71000,
/// 90000..91000) such true trunks were up to 5.6 % dearer; a gap of 6.6 % still leaves the
/// labels under the review threshold (0.1). A rival with the same trunk is scored against
/// the band.
const RIVAL_GAP: f64 = 0.6;

/// Inverse of the step a relative cost gap is rounded to before it scores a label.
const GAP_QUANTUM: f64 = 1e9;

/// A plan's height score: read upside down (point-reflected), and how many height cues it
/// breaks in its upright frames. Lower is better.
type HeightKey = (bool, usize);

/// How far a plan's mean heights in its upright frames break the height cues, in shares of
/// the body's height span there (the highest sensor's mean height less the lowest's): the
/// graded form of [`HeightKey`]'s count, to weigh how clearly the heights reject a rival.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct HeightBreaks {
    /// Sensors outside the arms above the head, the hips above the chest, and along a leg of
    /// three sensors one above the sensor before it (a shin above its thigh, a foot above its
    /// shin): heights no upright body shows on average (a leg or the trunk above the head,
    /// the trunk upside down, a leg read foot first). Hands and arms reach above the head
    /// (arms raised), so they are left out.
    trunk: f64,
    /// Sensors below either foot (the other foot aside): a foot raised in a kick, kneeling or
    /// a leg drawn up lifts it above a shin or a hand at times, so this weighs less.
    feet: f64,
}

/// A plan's height score for choosing ([`HeightKey`]) and its graded breaks (`None` where no
/// frame is upright: nothing to weigh).
type HeightScore = (HeightKey, Option<HeightBreaks>);

/// Summed log ratio of the chain-order cues ([`outwardness`]) at or below which the three
/// could be noise (a ratio of about 1.3 all told, or the cues disagreeing).
const ORDER_NOISE: f64 = 0.25;
/// Margins of [`middle_cue`] at or below which an arm's middle sensor could be either: arms
/// fold and stay folded (behind the back, a guard held), and over the seed sweeps
/// (40000..41000, 70000..71000, the CMU sweep) arm cues were wrong by up to 0.55, so a
/// label that close passes the bulk review threshold (0.1) only above that.
const PLACE_NOISE_ARM: f64 = 0.5;
/// The same for a leg's middle sensor: legs stand straight at some time in a take, the reach
/// shows, and the cue was never wrong in those sweeps (smallest margins about 0.1).
const PLACE_NOISE_LEG: f64 = 0.1;
/// The confidence of a label the height cues alone decided against a rival that rigidity
/// ranks alike or better, where the heights reject it only narrowly ([`heights_margin`]):
/// under the bulk review threshold (0.1). A height score is a count of cues broken in upright
/// frames, blind to how clearly; over the seed sweeps, rivals it rejected by one cue or by
/// several were both, at times, the true plan.
const HEIGHTS_DECIDED: f64 = 0.09;

/// Graded height break, in shares of the body's height span, at which a rival plan the
/// height cues rejected leaves a label confidence one half ([`HeightBreaks`], the chosen
/// plan's breaks subtracted). A leg read as an arm (hands for feet, chest and hips swapped)
/// breaks them by one to six spans, the chest read as the head (and the head as the chest) by
/// about a tenth; a break of 0.056 span (about 10 cm: a chest sensor that far above the head
/// on average over the upright frames) reaches the bulk review threshold (0.1). No true plan
/// broke the trunk's cues at all over the seed sweeps (40000..41000, 70000..71000, the CMU
/// sweep 7400..7800).
const HEIGHTS_HALF: f64 = 0.5;
/// Weight of the feet's breaks against the trunk's in that grading: over the same sweeps the
/// one true plan the height cues rejected (a lying-down take, its foot above other sensors
/// while the body knelt upright) broke the feet's cue by 0.52 span and the trunk's not at
/// all; at this weight its labels stay under the review threshold (0.1, here 0.094).
const FEET_WEIGHT: f64 = 0.1;

/// Confidence of a decision from its margin `m` over the noise floor `noise`: zero at or
/// under the floor, one half a floor above it.
fn margin_confidence(m: f64, noise: f64) -> f64 {
    if m.is_infinite() {
        return 1.0;
    }
    let over = (m - noise).max(0.0);
    over / (over + noise)
}

/// Kind, place (9 for either end of a two-sensor chain) and the chain's sensors as a bit set.
type CoarseRole = (u8, usize, u32);

/// A sensor's role for the topology's confidence: trunk parts by kind; limb sensors by kind
/// and the set of their chain's sensors, and within a chain of three by place (the plan's
/// cost orders it). A two-sensor chain's order and middle are decided and scored apart.
fn coarse_roles(plan: &Plan, n: usize) -> Vec<CoarseRole> {
    let mut r = vec![(255, 0, 0); n];
    r[plan.hips] = (0, 0, 0);
    r[plan.chest] = (1, 0, 0);
    r[plan.head] = (2, 0, 0);
    for c in &plan.chains {
        let kind = if c.limb == kokkaku_model::Limb::Arm {
            3
        } else {
            4
        };
        let mask = c.sensors.iter().fold(0u32, |m, &s| m | (1 << s));
        for (&s, &p) in c.sensors.iter().zip(&c.places) {
            r[s] = (kind, if c.sensors.len() == 3 { p } else { 9 }, mask);
        }
    }
    r
}

/// Per sensor, the confidence of its role in `best` against the plans that give it another:
/// a rival the height cues scored level is measured by its rigidity cost gap against
/// [`RIVAL_GAP`] if it reads the trunk otherwise, else against the tie band (only rigidity
/// decided); a rival they scored worse was rejected by heights, worth [`HEIGHTS_DECIDED`]
/// unless rigidity ranks it clearly dearer or the heights reject it clearly
/// ([`heights_margin`]); a plan beyond the band by its gap on the same scales (at least a
/// third). Limb labels are capped by their pair's side margin.
fn confidence_of(
    n: usize,
    best: &Plan,
    rivals: &[(Plan, HeightScore)],
    score: HeightScore,
    all: &[Plan],
    side: [f64; 2],
) -> Vec<f64> {
    let key = score.0;
    let roles = coarse_roles(best, n);
    let trunk = |p: &Plan| [p.hips, p.chest, p.head];
    let by_gap = |p: &Plan| {
        let g = ((p.cost - best.cost) / best.cost.max(1e-12)).max(0.0);
        // A plan's cost sums its edges in the order the search met them, which follows the
        // sensors' order in the file: the last bits of a gap are noise. Rounded to a step of
        // 1e-9, the confidence has the same bits whatever that order.
        let g = (g * GAP_QUANTUM).round() / GAP_QUANTUM;
        let scale = if trunk(p) == trunk(best) {
            POS_TIE - 1.0
        } else {
            RIVAL_GAP
        };
        g / (g + scale)
    };
    let mut conf = vec![1.0f64; n];
    let band_cost = all.first().map_or(best.cost, |p| p.cost) * POS_TIE;
    let outside = all.iter().filter(|p| p.cost > band_cost);
    let rival_roles: Vec<(f64, Vec<CoarseRole>)> = rivals
        .iter()
        .map(|(p, (k, breaks))| {
            let c = if *k == key {
                by_gap(p)
            } else {
                HEIGHTS_DECIDED
                    .max(by_gap(p))
                    .max(heights_margin(score.1, *breaks))
            };
            (c, coarse_roles(p, n))
        })
        .chain(outside.map(|p| (by_gap(p), coarse_roles(p, n))))
        .collect();
    for (s, c) in conf.iter_mut().enumerate() {
        for (rc, r) in &rival_roles {
            if r[s] != roles[s] {
                *c = c.min(*rc);
            }
        }
        *c = c.min(match roles[s].0 {
            3 => side[0],
            4 => side[1],
            _ => 1.0,
        });
    }
    conf
}

/// Confidence that the heights reject a rival with graded breaks `rival` for the chosen plan's
/// `chosen`: the rival's excess breaks (the feet's at [`FEET_WEIGHT`]) against
/// [`HEIGHTS_HALF`]; nothing where either plan has no upright frame to weigh.
fn heights_margin(chosen: Option<HeightBreaks>, rival: Option<HeightBreaks>) -> f64 {
    let (Some(c), Some(r)) = (chosen, rival) else {
        return 0.0;
    };
    let excess = ((r.trunk - c.trunk) + FEET_WEIGHT * (r.feet - c.feet)).max(0.0);
    if !excess.is_finite() {
        return 0.0;
    }
    excess / (excess + HEIGHTS_HALF)
}

/// Among the plans that fit rigidity alike, the one whose head is highest and feet lowest in
/// its own upright frames (the paper's height cues, steps 2 and 6, from upright frames only),
/// upright readings before point-reflected ones; cost breaks ties.
fn upright_choice(
    take: &CleanTake<'_>,
    plans: &[Plan],
    best_cost: f64,
    frames: &[usize],
    forced: Option<SignedAxis>,
) -> (Plan, Vec<(Plan, HeightScore)>, HeightScore) {
    let n = take.sensors();
    let feet_of = |p: &Plan| {
        [
            *p.chains[2].sensors.last().unwrap_or(&0),
            *p.chains[3].sensors.last().unwrap_or(&0),
        ]
    };
    // One up axis for every rival: the take has one, and a plan allowed its own finds an
    // axis where it looks upright in a few frames (hands for feet under raised arms reads a
    // horizontal axis as up). The reading most of the near-cheapest plans agree on names it
    // (they share most of their head and feet; the single cheapest can be any odd plan of a
    // still body); each plan then only says which way along it its head points.
    let tied: Vec<&Plan> = plans
        .iter()
        .filter(|p| p.cost <= best_cost * POS_TIE)
        .collect();
    let common = forced.or_else(|| {
        let axes: Vec<SignedAxis> = tied
            .iter()
            .map(|p| decide_up(take, p.head, feet_of(p), frames, None).axis)
            .collect();
        // Most plans' reading; the declared +y, then the cheaper plan's, break ties.
        let count = |a: SignedAxis| axes.iter().filter(|&&b| b == a).count();
        let plus_y = SignedAxis::new(Axis::Y, false);
        axes.iter()
            .copied()
            .enumerate()
            .max_by(|(i, a), (j, b)| {
                count(*a)
                    .cmp(&count(*b))
                    .then((*a == plus_y).cmp(&(*b == plus_y)))
                    .then(j.cmp(i))
            })
            .map(|(_, a)| a)
    });
    let score = |p: &Plan| {
        let feet = feet_of(p);
        let up = decide_up(take, p.head, feet, frames, common);
        if up.upright.is_empty() {
            return ((true, usize::MAX), None);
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
            (
                up.reflect,
                above(p.head)
                    + below(feet[0])
                    + below(feet[1])
                    + usize::from(h[p.chest] < h[p.hips]),
            ),
            Some(height_breaks(&h, p, feet)),
        )
    };
    let scored: Vec<(&Plan, HeightScore)> = tied.iter().map(|&p| (p, score(p))).collect();
    let Some((chosen, chosen_score)) = scored
        .iter()
        .min_by(|a, b| a.1.0.cmp(&b.1.0).then(a.0.cost.total_cmp(&b.0.cost)))
        .map(|(p, k)| ((*p).clone(), *k))
    else {
        return (plans[0].clone(), Vec::new(), ((true, usize::MAX), None));
    };
    // Every other plan of the band, with its height score: the rivals of the chosen plan.
    let rivals = scored
        .iter()
        .filter(|(p, _)| **p != chosen)
        .map(|(p, k)| ((*p).clone(), *k))
        .collect();
    (chosen, rivals, chosen_score)
}

/// [`HeightBreaks`] of plan `p` (feet `feet`) from mean heights `h` in its upright frames:
/// per cue the summed amounts by which sensors stand where its count would score a break.
/// Sensors without a valid height are left out.
fn height_breaks(h: &[f64], p: &Plan, feet: [usize; 2]) -> HeightBreaks {
    let valid = || h.iter().copied().enumerate().filter(|(_, x)| x.is_finite());
    let (lo, hi) = valid().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, x)| {
        (lo.min(x), hi.max(x))
    });
    let span = hi - lo;
    if span.is_nan() || span <= 1e-9 {
        return HeightBreaks::default();
    }
    // A missing height breaks nothing: NaN compares false.
    let over = |a: f64, b: f64| if a > b { a - b } else { 0.0 };
    // Hands and arms reach above the head (arms raised), legs and the trunk do not.
    let arm = |s: usize| p.chains[..2].iter().any(|c| c.sensors.contains(&s));
    let mut trunk = vec![over(h[p.hips], h[p.chest])];
    let mut low = Vec::new();
    for (o, x) in valid() {
        if !arm(o) {
            trunk.push(over(x, h[p.head]));
        }
        if !feet.contains(&o) {
            low.extend([over(h[feet[0]], x), over(h[feet[1]], x)]);
        }
    }
    // A two-sensor leg's order is decided later, by reach (`outwardness`): only a leg of
    // three has its order in the plan.
    for c in &p.chains[2..] {
        if let [thigh, shin, foot] = c.sensors[..] {
            trunk.extend([over(h[shin], h[thigh]), over(h[foot], h[shin])]);
        }
    }
    // Summed in order of size, not of sensor index or limb: the same bits whatever the
    // sensors' order in the file.
    let sum = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.into_iter().sum::<f64>()
    };
    HeightBreaks {
        trunk: sum(trunk) / span,
        feet: sum(low) / span,
    }
}

/// Weight of the rigidity term in [`middle_cue`], against the reach term's 1: a small share,
/// a tie-breaker where the reaches are alike, since a swinging shoulder (hip) moves a
/// proximal sensor against the hub by as much as a bending elbow (knee) moves it against the end.
const MIDDLE_RIGID_WEIGHT: f64 = 0.1;
/// Ratio of the middle-to-end distance range to the hub-to-middle range at which the rigidity
/// term of [`middle_cue`] is neutral: a forearm (shin) sensor keeps its distance to the hand
/// (foot) to within a few millimetres (one short lever across the wrist or ankle), a fifth or
/// less of what the missing segment's two joints let its distance to the hub vary.
const MIDDLE_RIGID_RATIO: f64 = 0.2;
/// An upper-arm-to-hand distance at full stretch spans half an upper arm and the forearm, a
/// forearm-to-hand one half a forearm and the hand: this share of the trunk sensors' span
/// (hips to chest to head, the body's own scale) lies between the two at any elbow angle.
const ARM_SPAN: f64 = 0.45;

/// Which of the two places the middle sensor `x` of a one-middle chain from `hub` to the end
/// `k` holds, as a sum of log ratios: positive for the forearm (shin), negative for the upper
/// arm (thigh); its size is the margin. The terms:
/// - reach (the paper's step 8, measured at full stretch): a forearm reaches farther from the
///   hub than from the hand, an upper arm the other way;
/// - rigidity ([`MIDDLE_RIGID_RATIO`]): only the wrist (ankle) lies between a forearm (shin)
///   and the end, the elbow (knee) and the wrist between an upper arm (thigh) and the end;
/// - arms only, the pair's length against the body's scale ([`ARM_SPAN`]): an arm that
///   never stretches (folded behind the back, a guard held) shows no reach, but its upper
///   arm stays a forearm's length from the hand. Legs stand straight in some frames in
///   every take, and reach alone decides them.
fn middle_cue(dist: &[Dist], n: usize, plan: &Plan, hub: usize, x: usize, k: usize) -> f64 {
    let ratio = |a: f64, b: f64| (a.max(1e-9) / b.max(1e-9)).ln();
    let range = |a: usize, b: usize| dist[a * n + b].hi - dist[a * n + b].lo;
    let reach = |a: usize, b: usize| dist[a * n + b].hi;
    let mut m = ratio(reach(hub, x), reach(x, k))
        + MIDDLE_RIGID_WEIGHT * ratio(MIDDLE_RIGID_RATIO * range(hub, x), range(x, k));
    if hub == plan.chest {
        let span = reach(plan.hips, plan.chest) + reach(plan.chest, plan.head);
        m += ratio(ARM_SPAN * span, reach(x, k));
    }
    m
}

/// How much farther out along its limb sensor `k` sits than sensor `x` (both of one chain
/// from `hub`), as the sum of three log ratios, `k`'s measure over `x`'s; positive when `k` is
/// the end. Each measure grows outwards along a limb for its own reason, and each fails
/// where another holds:
/// - reach, the 95th percentile of the distance from the hub: a stretched limb puts its end
///   farthest (never shown by a limb that stays folded, arms behind the back);
/// - rigidity, the 5–95 % range of that distance: every joint between the hub and a sensor
///   adds to it (weak where the two sensors move as one, a shin and a foot);
/// - spread in the trunk's frame ([`trunk_spread`]): a rotation at the limb's root moves a
///   sensor in proportion to its distance from the joint, so the end moves most, folded or
///   not (weak where the trunk's three sensors are nearly in line and the frame's roll is
///   loose).
fn outwardness(
    take: &CleanTake<'_>,
    plan: &Plan,
    dist: &[Dist],
    hub: usize,
    x: usize,
    k: usize,
    frames: &[usize],
) -> f64 {
    let n = take.sensors();
    let ratio = |a: f64, b: f64| (a.max(1e-9) / b.max(1e-9)).ln();
    let (dx, dk) = (dist[hub * n + x], dist[hub * n + k]);
    let trunk = [plan.hips, plan.chest, plan.head];
    ratio(dk.hi, dx.hi)
        + ratio(dk.hi - dk.lo, dx.hi - dx.lo)
        + ratio(
            trunk_spread(take, trunk, k, frames),
            trunk_spread(take, trunk, x, frames),
        )
}

/// Root-mean-square spread of sensor `s` about its mean position in the trunk's frame
/// (origin the chest sensor, axes from the hips to the head and towards the chest sensor's
/// side of that line): how much it moves against the trunk, whatever the trunk does in the
/// room. Frames where the three trunk sensors are exactly in line are skipped.
fn trunk_spread(take: &CleanTake<'_>, trunk: [usize; 3], s: usize, frames: &[usize]) -> f64 {
    let [hips, chest, head] = trunk;
    let mut local = Vec::with_capacity(frames.len());
    for &t in frames {
        if ![hips, chest, head, s].iter().all(|&i| take.valid(i, t)) {
            continue;
        }
        let (h, c, e) = (
            take.position(hips, t),
            take.position(chest, t),
            take.position(head, t),
        );
        let e1 = (e - h).normalize_or_zero();
        let side = c - h;
        let e2 = (side - e1 * side.dot(e1)).normalize_or_zero();
        if e1 == DVec3::ZERO || e2 == DVec3::ZERO {
            continue;
        }
        let d = take.position(s, t) - c;
        local.push(DVec3::new(d.dot(e1), d.dot(e2), d.dot(e1.cross(e2))));
    }
    if local.is_empty() {
        return 0.0;
    }
    let mean = local.iter().copied().sum::<DVec3>() / local.len() as f64;
    (local.iter().map(|p| p.distance_squared(mean)).sum::<f64>() / local.len() as f64).sqrt()
}

/// Per frame, in the facing frame: forward from the hips to the mean of the extremities
/// (horizontal), left = up × forward; the arms vote by their proximal sensors, the legs by
/// their sensors' mean position.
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
            // An arm by its proximal sensor alone: hands (and forearms) clap, cross and
            // reach over to the other side, an upper arm (or a forearm hanging from the
            // shoulder where the upper arm is missing) stays on its own. A leg by all of it.
            let mean = |c: usize| {
                let s = &plan.chains[c].sensors;
                let s = if k == 0 { &s[..1] } else { &s[..] };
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
    let dist = distances(take, &spread_range(take.frames(), DIST_FRAMES));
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
    debug_chains(take, truth, &dist, &mut out);
    let r = plan::search(n, &cost, &skip_costs(&dist), POS_PLANS);
    let _ = writeln!(
        out,
        "true plan cost {true_cost:.4}; search: {} plans, best {:?}, exhaustive {}",
        r.plans.len(),
        r.plans.iter().take(5).map(|p| p.cost).collect::<Vec<_>>(),
        r.exhaustive
    );
    out
}

/// Development diagnostics, one `CHAIN` line per true limb: per sensor, its distance range
/// and reach from the hub, its motion against the trunk (the distance ranges to hips, chest
/// and head, summed), its [`trunk_spread`] and its mean height in the truth's upright frames;
/// for a two-sensor chain, the pair's reach and range.
fn debug_chains(take: &CleanTake<'_>, truth: &[Part], dist: &[Dist], out: &mut String) {
    use kokkaku_model::{Limb, Side};
    use std::fmt::Write;
    let n = take.sensors();
    let find = |p: Part| truth.iter().position(|&x| x == p);
    let (Some(h), Some(c), Some(e)) = (find(Part::Hips), find(Part::Chest), find(Part::Head))
    else {
        return;
    };
    let feet = [
        find(Part::LeftFoot).unwrap_or(0),
        find(Part::RightFoot).unwrap_or(0),
    ];
    let frames = spread_range(take.frames(), 600);
    let up = decide_up(take, e, feet, &frames, None);
    let sign = if up.reflect { -1.0 } else { 1.0 };
    let heights = mean_heights(take, up.axis.unit() * sign, Some(&up.upright));
    let range = |a: usize, b: usize| dist[a * n + b].hi - dist[a * n + b].lo;
    for side in [Side::Left, Side::Right] {
        for limb in [Limb::Arm, Limb::Leg] {
            let hub = if limb == Limb::Arm { c } else { h };
            let ids: Vec<(usize, usize)> = (0..3)
                .filter_map(|place| Some((place, find(Part::limb_part(side, limb, place)?)?)))
                .collect();
            let mut line: Vec<String> = ids
                .iter()
                .map(|&(place, s)| {
                    format!(
                        "{place}: range {:.4} reach {:.3} trunk {:.4} height {:.3} spread {:.4}",
                        range(hub, s),
                        dist[hub * n + s].hi,
                        range(h, s) + range(c, s) + range(e, s),
                        heights[s],
                        trunk_spread(take, [h, c, e], s, &frames)
                    )
                })
                .collect();
            if let [(_, x), (_, k)] = ids[..] {
                line.push(format!(
                    "pair reach {:.3} range {:.4} trunk {:.3}",
                    dist[x * n + k].hi,
                    range(x, k),
                    dist[h * n + c].hi + dist[c * n + e].hi
                ));
            }
            let _ = writeln!(
                out,
                "CHAIN{} {side:?} {limb:?} {}",
                ids.len(),
                line.join(" | ")
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kokkaku_model::Limb;

    /// A plan of 11 sensors from its trunk and its chains (two arms, then two legs).
    fn plan(trunk: [usize; 3], chains: [&[usize]; 4]) -> Plan {
        Plan {
            cost: 1.0,
            hips: trunk[0],
            chest: trunk[1],
            head: trunk[2],
            chains: chains
                .iter()
                .enumerate()
                .map(|(i, s)| plan::Chain {
                    limb: if i < 2 { Limb::Arm } else { Limb::Leg },
                    sensors: s.to_vec(),
                    places: (0..s.len()).collect(),
                })
                .collect(),
        }
    }

    /// Mean heights (metres) of an upright body: hips, chest, head, two arms of upper arm and
    /// hand, two legs of thigh and foot.
    const UPRIGHT: [f64; 11] = [
        1.0, 1.35, 1.65, 1.3, 0.85, 1.3, 0.85, 0.75, 0.05, 0.75, 0.05,
    ];

    fn breaks(p: &Plan) -> HeightBreaks {
        let feet = [
            *p.chains[2].sensors.last().unwrap(),
            *p.chains[3].sensors.last().unwrap(),
        ];
        height_breaks(&UPRIGHT, p, feet)
    }

    /// The graded heights tell a rival they reject clearly (the legs read as arms, the chest
    /// as the head) from one they reject narrowly: the first no longer holds a label under the
    /// bulk review threshold (0.1), the second still does, and a rival without upright frames
    /// is not weighed at all.
    #[test]
    fn graded_heights_weigh_how_clearly_a_rival_breaks_the_cues() {
        let truth = plan([0, 1, 2], [&[3, 4], &[5, 6], &[7, 8], &[9, 10]]);
        let t = breaks(&truth);
        assert_eq!(
            t,
            HeightBreaks::default(),
            "the upright truth breaks nothing"
        );
        // Legs as arms, hands as feet, the chest and hips swapped.
        let limbs = plan([1, 0, 2], [&[7, 8], &[9, 10], &[3, 4], &[5, 6]]);
        let l = breaks(&limbs);
        assert!(l.trunk > 0.0 && l.feet > 0.0, "{l:?}");
        assert!(heights_margin(Some(t), Some(l)) >= 0.1, "{l:?}");
        // The chest read as the head: the head stands 0.3 m above it.
        let neck = plan([0, 2, 1], [&[3, 4], &[5, 6], &[7, 8], &[9, 10]]);
        let k = breaks(&neck);
        assert!(heights_margin(Some(t), Some(k)) >= 0.1, "{k:?}");
        // Neither is weighed against the plan itself, nor the truth against them.
        assert!(heights_margin(Some(l), Some(l)).abs() < 1e-12);
        assert!(heights_margin(Some(l), Some(t)).abs() < 1e-12);
        // A rival that breaks only the feet's cue by half the span (a foot lifted while
        // kneeling) is rejected narrowly: its labels stay for review.
        let feet_only = HeightBreaks {
            trunk: 0.0,
            feet: 0.52,
        };
        let m = heights_margin(Some(t), Some(feet_only));
        assert!(m > 0.0 && m < 0.1, "{m}");
        // A hand above the head breaks nothing: arms are raised at times.
        let mut raised = UPRIGHT;
        raised[4] = 1.9;
        let feet = [8, 10];
        assert!(height_breaks(&raised, &truth, feet).trunk.abs() < 1e-12);
        // Nothing to weigh without upright frames.
        assert!(heights_margin(Some(t), None).abs() < 1e-12);
        assert!(heights_margin(None, Some(l)).abs() < 1e-12);
    }
}
