//! `--method robust`, the default: the paper's structure where it is sound, and the data's
//! strongest evidence where it breaks (`labelling.md`, "What works").
//!
//! Input: a [`CleanTake`] of 11 to 15 sensors. Output: a part per sensor (or `None` where it
//! cannot decide, named in the warnings), a confidence per label from the decisions' margins,
//! the up axis, and whether the take had to be point-reflected.
//!
//! 6-DOF takes: joint-fit residual for every pair on a few hundred spread frames (high-passed
//! too, against field drift, when that fits the body plan clearly better); the exact best body
//! plan ([`plan`]); up axis from the labelled head and feet ([`crate::up`]); left and right
//! from the hinges ([`sides`]). Positions-only takes fall back to positional cues
//! ([`positional`]), and say so.

pub(crate) mod anatomy;
pub(crate) mod confidence;
pub(crate) mod fits;
pub(crate) mod plan;
pub(crate) mod positional;
pub(crate) mod sides;

use glam::DVec3;
use kokkaku_model::{Axis, Part, Side, SignedAxis};

use crate::clean::CleanTake;
use crate::trace::{TraceStep, step};
use crate::up::UpMemo;
use crate::{LabelOptions, MethodResult, UpChoice};
use fits::{FitTable, Samples};
use plan::Plan;

/// Frames sampled for the fits.
pub(crate) const FIT_FRAMES: usize = 120;
/// Fewest valid sampled frames for a labelling worth the name.
const MIN_FRAMES: usize = 30;
/// A plan whose edges fit this much better than the typical pair (mean edge residual over
/// the median residual) is clean enough that high-passing cannot help.
const DRIFT_CHECK: f64 = 0.15;
/// Plans kept for the margins.
const KEEP_PLANS: usize = 6;

pub(crate) fn undecided(n: usize, warnings: Vec<String>, trace: Vec<TraceStep>) -> MethodResult {
    MethodResult {
        parts: vec![None; n],
        confidence: vec![0.0; n],
        warnings,
        trace,
        up: SignedAxis::new(Axis::Y, false),
        up_margin: 0.0,
        reflected: false,
    }
}

// One linear pipeline, step after step, each a few lines with its warning; splitting it
// would only thread the same dozen values through helper signatures.
#[allow(clippy::too_many_lines)]
pub(crate) fn run(take: &CleanTake<'_>, opts: &LabelOptions) -> MethodResult {
    let n = take.sensors();
    let mut warnings = Vec::new();
    let mut trace = Vec::new();
    if !(11..=15).contains(&n) {
        warnings.push(format!(
            "robust: no body plan has {n} sensors; every sensor left undecided"
        ));
        return undecided(n, warnings, trace);
    }
    if !take.has_orientations() {
        warnings.push(
            "positions only: joint fits need orientations; topology from distance rigidity, \
             left/right from the paper's in-front assumption per frame (weaker cues)"
                .into(),
        );
        let mut r = positional::run(take, opts);
        warnings.append(&mut r.warnings);
        r.warnings = warnings;
        return r;
    }
    let frames = take.spread_frames(FIT_FRAMES, 0.8);
    if frames.len() < MIN_FRAMES {
        warnings.push(format!(
            "precondition not met: only {} frames with most sensors valid (need {MIN_FRAMES})",
            frames.len()
        ));
        if frames.len() < 8 {
            return undecided(n, warnings, trace);
        }
    }
    let samples = Samples::new(take, frames.clone());
    let bones = n < 15;
    let fits = FitTable::new(&samples, bones);
    let (joint, skip) = (fits.joint_costs(), fits.skip_costs());
    let mut result = plan::search_fits(n, &joint, &skip, KEEP_PLANS);
    let mut used_fits = fits;
    let mut used_samples = samples;
    // Field drift: fit the fast part of the motion too, and keep it where the body plan fits
    // clearly better that way.
    let window = (take.recording().frame_rate.unwrap_or(60.0) * 0.5 * used_samples.len() as f64
        / take.frames().max(1) as f64)
        .round()
        .max(2.0) as usize;
    let plain_q = result
        .plans
        .first()
        .map_or(f64::INFINITY, |b| quality(b, &joint, n));
    // Drift shows as residuals well above a tracker's noise; a body that hardly moves has
    // nothing left after high-passing, so it is never a candidate.
    let raw_edge = result
        .plans
        .first()
        .map_or(0.0, |b| raw_residual(b, &used_fits));
    if let Some(best) = result
        .plans
        .first()
        .filter(|_| plain_q > DRIFT_CHECK && raw_edge > 0.01 * take.scale())
    {
        let hp = used_samples.high_passed(window);
        let hp_fits = FitTable::new(&hp, bones);
        let hp_result =
            plan::search_fits(n, &hp_fits.joint_costs(), &hp_fits.skip_costs(), KEEP_PLANS);
        if let Some(hp_best) = hp_result.plans.first() {
            // Compare the relative margin of each: cost of the best plan against its typical
            // non-edge residual, so the two scales (high-passed residuals are smaller) agree.
            let q = quality(best, &joint, n);
            let hq = quality(hp_best, &hp_fits.joint_costs(), n);
            if hq < 0.7 * q {
                warnings.push(format!(
                    "field drift suspected: labelled from high-passed signals (plan fit {hq:.3} against {q:.3})"
                ));
                result = hp_result;
                used_fits = hp_fits;
                used_samples = hp;
            }
        }
    }
    if !result.exhaustive {
        warnings.push(
            "robust: plan search budget ran out; the best plan found may not be the best".into(),
        );
    }
    let forced = match opts.up {
        UpChoice::Auto => None,
        UpChoice::Axis(a) => Some(a),
    };
    let all_frames: Vec<usize> = crate::clean::spread_range(take.frames(), 300);
    let feet_of = |p: &Plan| {
        [
            *p.chains[2].sensors.last().unwrap_or(&0),
            *p.chains[3].sensors.last().unwrap_or(&0),
        ]
    };
    let Some(mut best) = result.plans.first().cloned() else {
        warnings.push("robust: no body plan fits; every sensor left undecided".into());
        return undecided(n, warnings, trace);
    };
    // A plan that needs the whole take point-reflected (its head below its feet along the
    // declared up) is as good a fit as the true plan of a reflected take: fits cannot tell
    // them apart. Where the fits barely separate plans (a body that hardly bends), an
    // upright plan of almost the same cost is the likelier reading; prefer it.
    let ups = UpMemo::new(take, &all_frames, forced);
    if ups.get(best.head, feet_of(&best)).up.reflect {
        let (uj, us) = (used_fits.joint_costs(), used_fits.skip_costs());
        let mut forbid = 0u32;
        let mut cur = best.clone();
        // Up to three other heads: the cheapest upright plan near the best's cost.
        for _ in 0..3 {
            forbid |= 1 << cur.head;
            let Some(alt) = plan::search_without_heads(n, &uj, &us, 1, forbid)
                .plans
                .into_iter()
                .next()
            else {
                break;
            };
            if alt.cost > best.cost * 1.1 {
                break;
            }
            if !ups.get(alt.head, feet_of(&alt)).up.reflect {
                warnings.push(format!(
                    "robust: the cheapest plan would be upside down; an upright plan costing {:.1} % more was taken",
                    100.0 * (alt.cost / best.cost - 1.0)
                ));
                best = alt;
                break;
            }
            cur = alt;
        }
    }
    if let Some(alt) = upright_tiebreak(&ups, n, &result.plans, &best) {
        warnings.push(format!(
            "robust: plans within {:.0} % fit alike; the one whose head is highest and feet lowest in upright frames was taken",
            100.0 * (TIE - 1.0)
        ));
        best = alt;
    }
    let (used_joint, used_skip) = (used_fits.joint_costs(), used_fits.skip_costs());
    let mut heights_broken = false;
    match anatomy::height_check(&ups, take, &used_joint, &used_skip, &best) {
        anatomy::HeightCheck::Sound => {}
        anatomy::HeightCheck::Switch(alt, note) => {
            warnings.push(note);
            best = alt;
        }
        anatomy::HeightCheck::Broken(note) => {
            warnings.push(note);
            heights_broken = true;
        }
    }
    let (short_notes, mut doubtful) = order_short_chains(
        &mut best,
        &used_samples,
        &used_fits,
        &used_joint,
        &used_skip,
    );
    warnings.extend(short_notes);
    let (middle_notes, middle_doubtful) = resolve_middles(
        &mut best,
        &used_samples,
        &used_fits,
        &used_joint,
        &used_skip,
    );
    warnings.extend(middle_notes);
    doubtful.extend(middle_doubtful);
    let roles_note = format!("best plan cost {:.4} (fit quality {plain_q:.3})", best.cost);
    let mut parts = vec![None; n];
    parts[best.hips] = Some(Part::Hips);
    parts[best.chest] = Some(Part::Chest);
    parts[best.head] = Some(Part::Head);
    trace.push(step("plan_search", &parts, best.edges(), roles_note));

    // Up axis and hemisphere, from the plan's head and feet.
    let upright = ups.get(best.head, feet_of(&best));
    let up = &upright.up;
    if up.reflect {
        warnings.push(
            "hemisphere: the body is upside down along the declared up; positions point-reflected through the transmitter"
                .into(),
        );
    }
    if forced.is_none() && up.axis != SignedAxis::new(Axis::Y, false) {
        warnings.push(format!(
            "up axis: the data say {} is up, not the declared +y",
            up.axis
        ));
    }
    if up.upright.is_empty() {
        warnings.push("precondition not met: no upright frames".into());
    }
    let pos_sign = if up.reflect { -1.0 } else { 1.0 };
    if !up.upright.is_empty() {
        let heights: Vec<f64> = ups.heights(&upright).iter().map(|h| h * pos_sign).collect();
        warnings.extend(order_rigid_chains(&mut best, &used_joint, &heights));
    }
    let (end_notes, end_doubtful) = doubt_three_chain_ends(&best, &used_samples, &used_joint);
    warnings.extend(end_notes);
    doubtful.extend(end_doubtful);
    let (sides, _left, notes) =
        sides::decide(&used_samples, &used_fits, &best, pos_sign, up.axis.unit());
    warnings.extend(notes.into_iter().map(|s| format!("robust: {s}")));
    apply_sides(
        &best,
        &sides.iter().map(|s| (s.left, s.right)).collect::<Vec<_>>(),
        &mut parts,
    );
    trace.push(step(
        "sides",
        &parts,
        best.edges(),
        format!(
            "arms margin {:.2}, legs margin {:.2}",
            sides[0].margin, sides[1].margin
        ),
    ));
    let side_margin = [sides[0].margin, sides[1].margin];
    let mut confidence = confidence::per_sensor(&result.plans, n, &best, side_margin);
    if heights_broken {
        for c in &mut confidence {
            *c = c.min(anatomy::HEIGHTS_BROKEN);
        }
    }
    for &i in &doubtful {
        confidence[i] = confidence[i].min(DOUBT);
    }
    confidence::warn_low(&parts, &confidence, take, &mut warnings);
    trace.push(step(
        "up",
        &parts,
        best.edges(),
        format!("up {} (margin {:.2}); {}", up.axis, up.margin, up.note),
    ));
    MethodResult {
        parts,
        confidence,
        warnings,
        trace,
        up: up.axis,
        up_margin: up.margin,
        reflected: up.reflect,
    }
}

/// A one-middle chain whose two readings (the middle sensor as the proximal part with the
/// missing segment after it, or as the middle part with the missing segment before it) fit
/// about equally — a joint that never bends makes both fit — is decided by anatomy: the
/// sensor nearer the hub's joint centre than the chain's end is proximal (the paper's step 8,
/// measured from the joint rather than the hub sensor).
///
/// Returns the notes and the sensors of every chain whose readings fit alike relative to
/// their whole cost and whose two cues, fit and distance, disagree: with tracker noise such a
/// chain is a guess either way round, and its labels are capped for review ([`DOUBT`]).
fn resolve_middles(
    plan: &mut Plan,
    s: &Samples,
    fits: &FitTable,
    joint: &[f64],
    skip: &[f64],
) -> (Vec<String>, Vec<usize>) {
    let n = s.n;
    let mut notes = Vec::new();
    let mut doubtful = Vec::new();
    for ci in 0..plan.chains.len() {
        let c = plan.chains[ci].clone();
        let [x, end] = c.sensors[..] else { continue };
        let hub = plan.hub_of(c.limb);
        let prox = joint[hub * n + x] + skip[x * n + end];
        let mid = skip[hub * n + x] + joint[x * n + end];
        if (prox - mid).abs() > 0.2 * prox.min(mid) {
            continue;
        }
        // Whether the fits still decide: alike relative to what the two edges cost above the
        // noise floor. Tracker noise adds about the floor to each edge of either reading,
        // which would otherwise make every reading of a noisy take look alike and hand it to
        // the weaker distance cue.
        let excess = (prox.min(mid) - 2.0 * fits.floor).max(0.0);
        let fits_decide = (prox - mid).abs() > 0.2 * excess;
        let centre = fits.hub_point(hub, x, false);
        // The largest distances over the take: a bent elbow or knee brings the end close to
        // the middle sensor, an extended one shows the segments' lengths.
        let (mut to_hub, mut to_end, mut k) = (0.0f64, 0.0f64, 0usize);
        for f in 0..s.len() {
            if s.ok(f, hub) && s.ok(f, x) && s.ok(f, end) {
                // From the joint and from the hub sensor (the paper's step 8): the joint fit
                // of a hub with a sensor two joints away finds a point between the joints.
                let j = s.r(f, hub) * centre + s.p(f, hub);
                to_hub =
                    to_hub.max(0.5 * (j.distance(s.p(f, x)) + s.p(f, hub).distance(s.p(f, x))));
                to_end = to_end.max(s.p(f, x).distance(s.p(f, end)));
                k += 1;
            }
        }
        if k == 0 {
            continue;
        }
        let place = usize::from(to_hub > to_end);
        if place == c.places[0] {
            continue;
        }
        doubtful.extend([x, end]);
        if fits_decide {
            notes.push(format!(
                "robust: a one-middle chain's fits and distances disagree (at most {to_hub:.3} from the hub, {to_end:.3} from the end); the fits kept, for review"
            ));
        } else {
            plan.chains[ci].places[0] = place;
            notes.push(format!(
                "robust: a one-middle chain's two readings fit alike; its middle sensor placed by distance (at most {to_hub:.3} from the hub, {to_end:.3} from the end)"
            ));
        }
    }
    (notes, doubtful)
}

/// The confidence cap of a chain whose cues disagree ([`resolve_middles`],
/// [`order_short_chains`]): under the bulk review threshold (0.1).
const DOUBT: f64 = 0.05;

/// Whether two sensors keep their relative rotation within about 6° over the sampled frames
/// (a joint between them that never bends; noise of a degree or two stays well inside).
fn rigid(s: &Samples, a: usize, b: usize) -> bool {
    let rel = |f: usize| s.r(f, a).transpose() * s.r(f, b);
    let frames: Vec<usize> = (0..s.len()).filter(|&f| s.ok(f, a) && s.ok(f, b)).collect();
    let Some(&first) = frames.first() else {
        return false;
    };
    let r0 = rel(first);
    frames.iter().all(|&f| {
        // trace(R0ᵀ R) = 1 + 2 cos θ; θ < 0.1 rad ⇔ trace > 1 + 2 cos 0.1.
        let m = r0.transpose() * rel(f);
        m.x_axis.x + m.y_axis.y + m.z_axis.z > 1.0 + 2.0 * 0.1f64.cos()
    })
}

/// A two-sensor chain whose sensors are rigid together (a wrist or ankle that never bends)
/// fits about equally either way round; then the sensor that stays nearer the hub (largest
/// distance over the take, the limb's extended reach) is the middle one, the other the end.
///
/// Where the two orders' fit residuals differ by less than their geometry shares do, the
/// order is the geometry's tie-break alone, and a limb folded back towards the trunk (hands
/// behind the back) brings its end nearer the hub than its middle; such a chain is kept as
/// the fits order it, but returned among the doubtful sensors (capped for review, [`DOUBT`])
/// when the hub-frame movement disagrees with it.
fn order_short_chains(
    plan: &mut Plan,
    s: &Samples,
    fits: &FitTable,
    joint: &[f64],
    skip: &[f64],
) -> (Vec<String>, Vec<usize>) {
    let n = s.n;
    let mut notes = Vec::new();
    let mut doubtful = Vec::new();
    // An edge's fit residual without the geometry share: the joint fit's, or for a skip
    // edge the bone fit's where that is what its cost took.
    let raw_joint = |i: usize| fits.joint[i].rms;
    let raw_skip = |i: usize| match &fits.bone {
        Some(b) if skip[i] < joint[i] => b[i].rms,
        _ => fits.joint[i].rms,
    };
    for ci in 0..plan.chains.len() {
        let hub = plan.hub_of(plan.chains[ci].limb);
        let c = &mut plan.chains[ci];
        let [x, k] = c.sensors[..] else { continue };
        // (cost, residual) of the cheaper reading of the chain in this order.
        let reading = |a: usize, b: usize| {
            let prox = joint[hub * n + a] + skip[a * n + b];
            let mid = skip[hub * n + a] + joint[a * n + b];
            if prox <= mid {
                (prox, raw_joint(hub * n + a) + raw_skip(a * n + b))
            } else {
                (mid, raw_skip(hub * n + a) + raw_joint(a * n + b))
            }
        };
        let ((here, here_raw), (there, there_raw)) = (reading(x, k), reading(k, x));
        if (here - there).abs() > CHAIN_TIE * here.max(there) && !rigid(s, x, k) {
            let geometry_only =
                (here_raw - there_raw).abs() < ((here - here_raw) - (there - there_raw)).abs();
            if geometry_only && spread_in_hub(s, hub, k) < spread_in_hub(s, hub, x) {
                doubtful.extend([x, k]);
                notes.push(format!(
                    "robust: a two-sensor chain is ordered by the fits' geometry alone and its middle moves more in the hub's frame ({:.3} against {:.3}); kept, for review",
                    spread_in_hub(s, hub, x),
                    spread_in_hub(s, hub, k)
                ));
            }
            continue;
        }
        let (sx, sk) = (spread_in_hub(s, hub, x), spread_in_hub(s, hub, k));
        if sk < sx {
            c.sensors.swap(0, 1);
            notes.push(format!(
                "robust: a two-sensor chain fits both ways round; its end is the sensor moving more in the hub's frame ({sx:.3} against {sk:.3})"
            ));
        }
        if sx.max(sk) < SPREAD_TIE * sx.min(sk) {
            doubtful.extend([x, k]);
            notes.push(format!(
                "robust: a two-sensor chain fits both ways round and its sensors move alike in the hub's frame ({:.3} against {:.3}): its order is a guess, kept for review",
                sx.max(sk),
                sx.min(sk)
            ));
        }
    }
    (notes, doubtful)
}

/// Two readings of a limb chain's edges whose costs differ by less than this share of the
/// larger fit alike: the fits do not order the chain ([`order_short_chains`],
/// [`order_rigid_chains`], [`doubt_three_chain_ends`]).
const CHAIN_TIE: f64 = 0.15;

/// A three-sensor chain with its middle and end swapped costs the same but for the root's
/// edge to the middle (the elbow or knee, seen from the forearm or the hand). Where the two
/// readings fit alike and the end moves no more than the middle in the hub's frame
/// ([`SPREAD_TIE`]: a hand or foot, further out, moves more), neither cue orders the chain:
/// its middle and end are returned among the doubtful sensors (capped for review,
/// [`DOUBT`]), with a warning.
fn doubt_three_chain_ends(plan: &Plan, s: &Samples, joint: &[f64]) -> (Vec<String>, Vec<usize>) {
    let n = s.n;
    let mut notes = Vec::new();
    let mut doubtful = Vec::new();
    for c in &plan.chains {
        let [u, w, x] = c.sensors[..] else { continue };
        let hub = plan.hub_of(c.limb);
        let chosen = joint[u * n + w] + joint[w * n + x];
        let swapped = joint[u * n + x] + joint[x * n + w];
        if (swapped - chosen).abs() >= CHAIN_TIE * swapped.max(chosen) {
            continue;
        }
        let (sw, sx) = (spread_in_hub(s, hub, w), spread_in_hub(s, hub, x));
        if sx < SPREAD_TIE * sw {
            doubtful.extend([w, x]);
            notes.push(format!(
                "robust: a three-sensor chain fits about as well with its middle and end swapped (edge costs {chosen:.4} and {swapped:.4}) and its end moves no more than its middle in the hub's frame ({sx:.3} against {sw:.3}): the order is a guess, kept for review"
            ));
        }
    }
    (notes, doubtful)
}

/// How much more the end of a two-sensor chain must move in the hub's frame than its middle
/// for the movement alone to order the chain ([`order_short_chains`]). A hand or foot sits
/// about half as far again from the limb's root joint as a forearm or shin sensor, and turns
/// at one more joint; two sensors within a fifth of each other say nothing. Over the sweeps'
/// chains ordered this way (30000..31000, 60000..61000 with artefacts at 100 and 600 frames,
/// 62000..63000 with artefacts and 63000..64000, 150 frames: 1,100 chains), every wrong order
/// moved less than 17 % apart, against 5 % of the right ones.
const SPREAD_TIE: f64 = 1.2;

/// How far sensor `i` moves in the hub sensor's frame: the root-mean-square distance of its
/// position there from its mean. Every joint between the hub and a sensor adds to it, and a
/// rotation at the hub's joint moves a sensor in proportion to its distance from that joint,
/// so along a limb it grows outwards (the trunk-rigid end is proximal), whether the limb
/// bends or is held rigid.
fn spread_in_hub(s: &Samples, hub: usize, i: usize) -> f64 {
    let rel = |f: usize| s.r(f, hub).transpose() * (s.p(f, i) - s.p(f, hub));
    let frames: Vec<usize> = (0..s.len())
        .filter(|&f| s.ok(f, hub) && s.ok(f, i))
        .collect();
    if frames.is_empty() {
        return 0.0;
    }
    let mean = frames.iter().map(|&f| rel(f)).sum::<DVec3>() / frames.len() as f64;
    (frames
        .iter()
        .map(|&f| rel(f).distance_squared(mean))
        .sum::<f64>()
        / frames.len() as f64)
        .sqrt()
}

/// A three-sensor chain read the other way round costs the same but for its first edge (the
/// hub's joint with the proximal or with the distal sensor). Where those two fit alike — a
/// limb held rigid, arms folded behind the back — the fits cannot order it; in upright
/// frames a hand or foot hangs below its upper arm or thigh, and a raised arm moves, so its
/// fits decide. Returns a warning per chain turned round.
fn order_rigid_chains(plan: &mut Plan, joint: &[f64], heights: &[f64]) -> Vec<String> {
    let n = heights.len();
    let mut notes = Vec::new();
    for ci in 0..plan.chains.len() {
        let hub = plan.hub_of(plan.chains[ci].limb);
        let c = &mut plan.chains[ci];
        let [u, _, k] = c.sensors[..] else { continue };
        let (ju, jk) = (joint[hub * n + u], joint[hub * n + k]);
        if (ju - jk).abs() < CHAIN_TIE * ju.max(jk) && heights[k] > heights[u] {
            c.sensors.reverse();
            notes.push(format!(
                "robust: a rigid limb chain fits both ways round; ordered by height in upright frames (joint costs {ju:.4} and {jk:.4})"
            ));
        }
    }
    notes
}

/// Plans whose cost is within this factor of the best are ties for the fits.
const TIE: f64 = 1.02;

/// Among plans that fit alike (a spine held rigid makes chest and hips interchangeable to the
/// fits), the paper's cue decides: in upright frames the head is the highest sensor and the
/// feet the lowest. Returns the plan to take instead of `best`, if one scores better.
fn upright_tiebreak(ups: &UpMemo<'_, '_>, n: usize, plans: &[Plan], best: &Plan) -> Option<Plan> {
    let ties: Vec<&Plan> = plans.iter().filter(|p| p.cost <= best.cost * TIE).collect();
    if ties.len() < 2 {
        return None;
    }
    let score = |p: &Plan| {
        let feet = [
            *p.chains[2].sensors.last().unwrap_or(&0),
            *p.chains[3].sensors.last().unwrap_or(&0),
        ];
        let upright = ups.get(p.head, feet);
        if upright.up.reflect || upright.up.upright.is_empty() {
            return usize::MAX;
        }
        let h = ups.heights(&upright);
        let above = |s: usize| (0..n).filter(|&o| h[o] > h[s]).count();
        let below = |s: usize| (0..n).filter(|&o| h[o] < h[s]).count();
        above(p.head) + below(feet[0]) + below(feet[1])
    };
    let base = score(best);
    let (alt, s) = ties
        .iter()
        .map(|p| (*p, score(p)))
        .min_by(|a, b| a.1.cmp(&b.1).then(a.0.cost.total_cmp(&b.0.cost)))?;
    (s < base).then(|| alt.clone())
}

/// A plan's mean fit residual per edge, without the geometry share: joint fits on joint
/// edges, bone fits on edges across a missing segment.
fn raw_residual(plan: &Plan, fits: &FitTable) -> f64 {
    let n = fits.n;
    let bone = |p: usize, c: usize| {
        fits.bone.as_ref().map_or(fits.joint[p * n + c].rms, |b| {
            b[p * n + c].rms.min(fits.joint[p * n + c].rms)
        })
    };
    let mut sum =
        fits.joint[plan.hips * n + plan.chest].rms + fits.joint[plan.chest * n + plan.head].rms;
    let mut count = 2;
    for c in &plan.chains {
        let hub = plan.hub_of(c.limb);
        let mut prev = hub;
        for (k, &s) in c.sensors.iter().enumerate() {
            let skip = c.sensors.len() == 2
                && ((k == 0 && c.places[0] == 1) || (k == 1 && c.places[0] == 0));
            sum += if skip {
                bone(prev, s)
            } else {
                fits.joint[prev * n + s].rms
            };
            count += 1;
            prev = s;
        }
    }
    sum / f64::from(count)
}

/// A plan's mean edge residual relative to the median residual of all pairs: small when the
/// plan's edges stand out clearly from the rest.
fn quality(plan: &Plan, joint: &[f64], n: usize) -> f64 {
    let mut all: Vec<f64> = (0..n)
        .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
        .map(|(i, j)| joint[i * n + j])
        .filter(|v| v.is_finite())
        .collect();
    let med = crate::clean::median(&mut all);
    plan.cost / (n - 1) as f64 / med.max(1e-300)
}

/// Writes the limb parts of a plan with the given (left chain, right chain) pairs for arms
/// and legs.
pub(crate) fn apply_sides(plan: &Plan, pairs: &[(usize, usize)], parts: &mut [Option<Part>]) {
    for &(l, r) in pairs {
        for (ci, side) in [(l, Side::Left), (r, Side::Right)] {
            let c = &plan.chains[ci];
            for (s, place) in c.sensors.iter().zip(&c.places) {
                parts[*s] = Part::limb_part(side, c.limb, *place);
            }
        }
    }
}

/// Development diagnostics: true-edge residuals, per-sensor cheapest edges, true plan cost.
pub(crate) fn debug(rec: &kokkaku_model::Recording, truth: &[Part]) -> String {
    use std::fmt::Write;
    let take = crate::clean::clean(rec, None, crate::Handedness::Right);
    if !take.has_orientations() {
        return positional::debug(&take, truth);
    }
    let n = take.sensors();
    let frames = take.spread_frames(FIT_FRAMES, 0.8);
    let s = Samples::new(&take, frames);
    let fits = FitTable::new(&s, n < 15);
    let (j, k) = (fits.joint_costs(), fits.skip_costs());
    let mut out = String::new();
    let present = |p: Part| truth.contains(&p);
    let mut true_cost = 0.0;
    for (c, &pc) in truth.iter().enumerate() {
        let Some(pp) = pc.parent_among(present) else {
            continue;
        };
        let p = truth.iter().position(|&x| x == pp).unwrap_or(0);
        let direct = pc.full_parent() == Some(pp);
        let cost = if direct { j[p * n + c] } else { k[p * n + c] };
        let raw = fits.joint[p * n + c].rms;
        let mut raws: Vec<(f64, usize)> = (0..n)
            .filter(|&u| u != c)
            .map(|u| (fits.joint[u * n + c].rms, u))
            .collect();
        raws.sort_by(|a, b| a.0.total_cmp(&b.0));
        let _ = writeln!(
            out,
            "   raw {raw:.5}; raw cheapest {}",
            raws.iter()
                .take(3)
                .map(|(v, u)| format!("{}:{v:.5}", truth[*u].name()))
                .collect::<Vec<_>>()
                .join(" ")
        );
        true_cost += cost;
        let mut others: Vec<(f64, usize)> = (0..n)
            .filter(|&u| u != c)
            .map(|u| (j[u * n + c].min(k[u * n + c]), u))
            .collect();
        others.sort_by(|a, b| a.0.total_cmp(&b.0));
        let rank = others.iter().position(|(_, u)| *u == p).unwrap_or(99);
        let _ = writeln!(
            out,
            "{:>15} <- {:>15} {} {:.4} rank {rank}  cheapest: {}",
            pc.name(),
            pp.name(),
            if direct { "J" } else { "S" },
            cost,
            others
                .iter()
                .take(3)
                .map(|(v, u)| format!("{}:{v:.4}", truth[*u].name()))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    let al = plan::allowed(n, &j, plan::PARENTS);
    for (c, &pc) in truth.iter().enumerate() {
        if let Some(pp) = pc.parent_among(present) {
            let p = truth.iter().position(|&x| x == pp).unwrap_or(0);
            if al[c] & (1 << p) == 0 {
                let _ = writeln!(out, "NOT ALLOWED: {pc} <- {pp}");
            }
        }
    }
    let r = plan::search_fits(n, &j, &k, KEEP_PLANS);
    let _ = writeln!(
        out,
        "true plan cost {true_cost:.4}, scale {:.3}; search on these costs: {:?} exhaustive {} ({} nodes)",
        take.scale(),
        r.plans.iter().map(|p| p.cost).collect::<Vec<_>>(),
        r.exhaustive,
        r.nodes
    );
    out
}
