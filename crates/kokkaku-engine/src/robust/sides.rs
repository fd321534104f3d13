//! Left and right from the sense of the hinges (6-DOF takes).
//!
//! Input: the subsampled frames, the pair fits, the chosen plan, and the sign of the positions
//! (−1 when the take is point-reflected). Output: for each pair of chains (arms, legs), which
//! one is left, with a margin in 0..1.
//!
//! Why it works whatever the performer does: a knee flexes by a positive rotation about the
//! body's left axis (the ankle goes back), an elbow by a positive rotation about the right axis
//! (the hand comes forward); of the two senses of a hinge's axis, flexion is the one whose
//! rotation shortens the limb. The flexion axis is fixed in the proximal sensor's frame, so
//! it can be carried into the hips' frame in every frame and averaged (a vote over frames).
//! The four limbs' estimates are combined, each weighted by how clearly its sense showed, how
//! far it turned and how much its limb shortened; then the chain whose sensors lie further
//! along the left axis in the hub's frame (mean over frames; thighs with thighs, feet with
//! feet; never hands, which clap and cross) is left. Across a missing segment the same holds
//! (shoulder and elbow flex the same way; for a leg only the knee shortens it, which the
//! correlation picks up). Where the hinges hardly bend (idle standing), the feet's forward
//! reach gives forward frame by frame instead, and left = up × forward decides by vote.
//! Legs whose upper sensors and feet disagree on which is left (each chain crossing the
//! body: a thigh paired with the other leg's foot) have their margin capped for review.

use glam::{DMat3, DQuat, DVec3};
use kokkaku_model::Limb;

use super::fits::{FitTable, Samples};
use super::plan::{Chain, Plan};
use crate::linalg::sym_eigen3;

/// The side decision for one pair of chains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SideDecision {
    /// Index in `plan.chains` of the left chain.
    pub(crate) left: usize,
    /// Index of the right chain.
    pub(crate) right: usize,
    /// 0..1.
    pub(crate) margin: f64,
}

/// Hinge evidence of one chain.
struct Hinge {
    /// The body's left axis as this limb sees it, in the hips' frame (unit or zero).
    left_in_hips: DVec3,
    /// 0..1: how clearly the flexion sense showed and how steady the axis was.
    weight: f64,
}

/// The proximal and distal sensors of the chain's hinge, and the end of the limb length.
fn hinge_pair(chain: &Chain, hub: usize) -> (usize, usize, usize) {
    let end = chain.sensors[chain.sensors.len() - 1];
    match chain.sensors[..] {
        [u, f, _] => (u, f, end),
        [x, _] if chain.places[0] == 0 => (x, end, end),
        [x, _] => (hub, x, end),
        _ => (hub, end, end),
    }
}

fn rot_vec(m: DMat3) -> DVec3 {
    let (axis, angle) = DQuat::from_mat3(&m).normalize().to_axis_angle();
    let a = if angle > std::f64::consts::PI {
        angle - 2.0 * std::f64::consts::PI
    } else {
        angle
    };
    axis * a
}

fn hinge(s: &Samples, fits: &FitTable, plan: &Plan, chain: &Chain) -> Hinge {
    let hub = plan.hub_of(chain.limb);
    let (p, d, end) = hinge_pair(chain, hub);
    let first_skip = chain.places[0] == 1;
    let hub_pt = fits.hub_point(hub, chain.sensors[0], first_skip);
    let hips = plan.hips;
    let ok = |k: usize| [p, d, end, hub, hips].iter().all(|&i| s.ok(k, i));
    let len = |k: usize| (s.r(k, hub) * hub_pt + s.p(k, hub)).distance(s.p(k, end));
    // One entry per sampled frame at most: room for all at once.
    let mut omegas: Vec<(DVec3, f64)> = Vec::with_capacity(s.len());
    let mut scatter = DMat3::ZERO;
    let (mut lmin, mut lmax) = (f64::INFINITY, 0.0f64);
    let rel = |k: usize| s.r(k, p).transpose() * s.r(k, d);
    // Each frame's relative rotation and limb length serve as the later frame of one pair
    // and the earlier of the next: made once and carried (the same values), as is whether
    // the frame is valid.
    let mut carried: Option<(usize, DMat3, f64)> = None;
    let mut ok_k = s.len() > 0 && ok(0);
    for k in 0..s.len().saturating_sub(1) {
        let ok_next = ok(k + 1);
        if !(ok_k && ok_next) {
            ok_k = ok_next;
            continue;
        }
        ok_k = ok_next;
        let (rel0, l) = match carried {
            Some((j, r, l)) if j == k => (r, l),
            _ => (rel(k), len(k)),
        };
        let (rel1, l1) = (rel(k + 1), len(k + 1));
        carried = Some((k + 1, rel1, l1));
        let w = rot_vec(rel1 * rel0.transpose());
        let dl = l1 - l;
        scatter += DMat3::from_cols(w * w.x, w * w.y, w * w.z);
        omegas.push((w, dl));
        lmin = lmin.min(l);
        lmax = lmax.max(l);
    }
    if omegas.len() < 4 {
        return Hinge {
            left_in_hips: DVec3::ZERO,
            weight: 0.0,
        };
    }
    let (vals, vecs) = sym_eigen3(scatter);
    let mut axis = vecs[0];
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (w, dl) in &omegas {
        let x = w.dot(axis);
        sxy += x * dl;
        sxx += x * x;
        syy += dl * dl;
    }
    if sxy > 0.0 {
        // Flexion shortens the limb: the positive sense is the one that correlates negatively.
        axis = -axis;
    }
    let corr = sxy.abs() / (sxx * syy).sqrt().max(1e-300);
    // A hinge that hardly turns (idle standing) proves nothing, however well its few
    // degrees correlate: weigh by how far it turns over the take, one radian for full weight.
    let travel: f64 = omegas.iter().map(|(w, _)| w.dot(axis).abs()).sum();
    let travel = (travel / HINGE_TRAVEL).min(1.0);
    // Near full extension the limb's length hardly changes and its change says nothing
    // about the sense of flexion (straight is its maximum either way): the limb must
    // shorten noticeably somewhere in the take.
    let shortening = if lmax > 0.0 {
        (lmax - lmin) / lmax
    } else {
        0.0
    };
    let travel = travel * (shortening / HINGE_SHORTENING).min(1.0);
    // How much of the relative rotation is about one axis (a hinge: all of it).
    let planar = if vals[0] > 0.0 {
        (vals[0] - vals[1]) / vals[0]
    } else {
        0.0
    };
    // Carry the flexion axis into the hips' frame in every valid frame and average.
    let (mut sum, mut c) = (DVec3::ZERO, 0usize);
    for k in 0..s.len() {
        if s.ok(k, p) && s.ok(k, hips) {
            sum += s.r(k, hips).transpose() * (s.r(k, p) * axis);
            c += 1;
        }
    }
    if c == 0 {
        return Hinge {
            left_in_hips: DVec3::ZERO,
            weight: 0.0,
        };
    }
    let mean = sum / c as f64;
    let steady = mean.length();
    let flex = mean.normalize_or_zero();
    let left = if chain.limb == Limb::Leg { flex } else { -flex };
    Hinge {
        left_in_hips: left,
        weight: corr * steady * planar.sqrt() * travel,
    }
}

/// Total turn of a hinge over the sampled frames (radians) for it to count fully.
const HINGE_TRAVEL: f64 = 1.0;

/// Relative shortening of a limb over the take for its hinge to count fully.
const HINGE_SHORTENING: f64 = 0.05;

/// Below this hinge strength the feet decide left and right.
const WEAK_HINGES: f64 = 0.4;

/// Below this hinge strength the feet are consulted too, and a disagreement caps the margin.
const DOUBT_HINGES: f64 = 1.0;

/// The side margin where the hinges and the feet disagree: below the review threshold.
const CONTESTED: f64 = 0.05;

/// Left and right where the hinges say too little: a foot reaches forward of the hips (the
/// foot runs forward from the ankle, and the ankle stands under the hip; measured from the
/// hips sensor, not from the sensor above the foot, whose own mounting off the shin's or
/// thigh's axis is as large as the foot's reach), so per frame forward is the horizontal mean
/// of the feet's reach, left = up × forward, and
/// each pair of chains votes by its first sensors (arms) or the mean of its sensors (legs).
///
/// Also says whether, in most frames, the legs' upper sensors (thighs with thighs, shins
/// with shins) and feet disagree on which leg is left ([`legs_cross`], frame by frame).
fn by_feet(s: &Samples, plan: &Plan, sign: f64, up: DVec3) -> Option<(Vec<SideDecision>, bool)> {
    let flat = |v: DVec3| v - up * v.dot(up);
    let legs = [&plan.chains[2], &plan.chains[3]];
    let mut votes = [[0usize; 2]; 2];
    let same = legs[0].places[0] == legs[1].places[0];
    let (mut crossing, mut counted) = (0usize, 0usize);
    for k in 0..s.len() {
        let all_ok = plan
            .chains
            .iter()
            .all(|c| c.sensors.iter().all(|&i| s.ok(k, i)));
        if !all_ok {
            continue;
        }
        let fwd: DVec3 = legs
            .iter()
            .map(|c| {
                let foot = c.sensors[c.sensors.len() - 1];
                flat(s.p(k, foot) - s.p(k, plan.hips)) * sign
            })
            .sum();
        let left = up.cross(fwd);
        if left.length_squared() == 0.0 {
            continue;
        }
        if same {
            let across = |i: usize, j: usize| (s.p(k, i) - s.p(k, j)).dot(left) * sign;
            let end = |c: &Chain| c.sensors[c.sensors.len() - 1];
            let upper = across(legs[0].sensors[0], legs[1].sensors[0]);
            crossing += usize::from(upper * across(end(legs[0]), end(legs[1])) < 0.0);
            counted += 1;
        }
        for (pair, (a, b)) in [(0usize, 1usize), (2, 3)].into_iter().enumerate() {
            let point = |c: usize| {
                let ch = &plan.chains[c];
                let ids: &[usize] = if ch.limb == Limb::Arm {
                    &ch.sensors[..1]
                } else {
                    &ch.sensors
                };
                ids.iter().map(|&i| s.p(k, i)).sum::<DVec3>() * sign / ids.len() as f64
            };
            let d = (point(a) - point(b)).dot(left);
            votes[pair][usize::from(d <= 0.0)] += 1;
        }
    }
    let mut out = Vec::new();
    for (pair, (a, b)) in [(0usize, 1usize), (2, 3)].into_iter().enumerate() {
        let [va, vb] = votes[pair];
        let total = va + vb;
        if total == 0 {
            return None;
        }
        let (left, right) = if va >= vb { (a, b) } else { (b, a) };
        out.push(SideDecision {
            left,
            right,
            // A vote with one cue only: never fully confident.
            margin: 0.8 * va.abs_diff(vb) as f64 / total as f64,
        });
    }
    Some((out, 2 * crossing > counted))
}

/// The mean position of sensor `i` in the hub's frame.
fn mean_in_hub(s: &Samples, hub: usize, i: usize) -> DVec3 {
    let (mut sum, mut c) = (DVec3::ZERO, 0usize);
    for k in 0..s.len() {
        if s.ok(k, hub) && s.ok(k, i) {
            sum += s.r(k, hub).transpose() * (s.p(k, i) - s.p(k, hub));
            c += 1;
        }
    }
    if c == 0 { DVec3::ZERO } else { sum / c as f64 }
}

/// Whether the legs' upper sensors (thighs with thighs, shins with shins) and their feet
/// disagree on which leg is further along the left axis `left` (hips' frame): each chain
/// crosses from one side of the body to the other, which legs that keep to their sides
/// never do on average. The plan has then probably paired each upper sensor with the other
/// leg's foot (a still, straight leg fits a noisy bone either way), and every leg label is a
/// guess.
fn legs_cross(s: &Samples, plan: &Plan, left: DVec3, pos_sign: f64) -> bool {
    let (ca, cb) = (&plan.chains[2], &plan.chains[3]);
    if ca.places[0] != cb.places[0] {
        return false;
    }
    let lateral = |i: usize| (mean_in_hub(s, plan.hips, i) * pos_sign).dot(left);
    let end = |c: &Chain| *c.sensors.last().unwrap_or(&plan.hips);
    let upper = lateral(ca.sensors[0]) - lateral(cb.sensors[0]);
    let feet = lateral(end(ca)) - lateral(end(cb));
    upper * feet < 0.0
}

/// Caps the legs' side margin at [`CONTESTED`] where [`legs_cross`], once the sides are
/// taken (so that it never changes which is taken); returns the note.
fn cap_crossed_legs(
    s: &Samples,
    plan: &Plan,
    left: DVec3,
    pos_sign: f64,
    out: &mut [SideDecision],
) -> Option<String> {
    let legs = out.get_mut(1)?;
    if !legs_cross(s, plan, left, pos_sign) {
        return None;
    }
    legs.margin = legs.margin.min(CONTESTED);
    Some(CROSSED.into())
}

/// The note of legs whose chains cross the body.
const CROSSED: &str = "the legs' upper sensors and feet disagree on which leg is left (each chain crosses the body); confidence capped";

/// Decides left and right for the arms and the legs of a plan.
pub(crate) fn decide(
    s: &Samples,
    fits: &FitTable,
    plan: &Plan,
    pos_sign: f64,
    up: DVec3,
) -> (Vec<SideDecision>, DVec3, Vec<String>) {
    let mut notes = Vec::new();
    let hinges: Vec<Hinge> = plan
        .chains
        .iter()
        .map(|c| hinge(s, fits, plan, c))
        .collect();
    let mut total = DVec3::ZERO;
    for h in &hinges {
        total += h.left_in_hips * h.weight;
    }
    let left_h = total.normalize_or_zero();
    // Agreement of the limbs with the combined axis, weighted.
    let wsum: f64 = hinges.iter().map(|h| h.weight).sum();
    let agree = if wsum > 0.0 {
        total.length() / wsum
    } else {
        0.0
    };
    for (k, h) in hinges.iter().enumerate() {
        if h.weight > 0.0 && h.left_in_hips.dot(left_h) < 0.0 {
            notes.push(format!(
                "hinge of chain {k} disagrees with the other limbs on the left axis (weight {:.2} of {wsum:.2})",
                h.weight
            ));
        }
    }
    // The left axis in the chest's frame, averaged over frames.
    let (mut lc, mut cnt) = (DVec3::ZERO, 0usize);
    for k in 0..s.len() {
        if s.ok(k, plan.hips) && s.ok(k, plan.chest) {
            lc += s.r(k, plan.chest).transpose() * (s.r(k, plan.hips) * left_h);
            cnt += 1;
        }
    }
    let left_c = if cnt > 0 {
        lc.normalize_or_zero()
    } else {
        left_h
    };
    let strength = (wsum.min(1.0) * agree).clamp(0.0, 1.0);
    if strength < WEAK_HINGES {
        // The joints hardly bend (idle standing): the feet point forward instead.
        if let Some((mut v, crossed)) = by_feet(s, plan, pos_sign, up) {
            notes.push(format!(
                "the hinges hardly bend (strength {strength:.2}): left and right from the feet's forward direction, frame by frame"
            ));
            if crossed {
                v[1].margin = v[1].margin.min(CONTESTED);
                notes.push(CROSSED.into());
            }
            return (v, left_h, notes);
        }
    }
    let mut out = Vec::new();
    for (a, b) in [(0usize, 1usize), (2, 3)] {
        let (ca, cb) = (&plan.chains[a], &plan.chains[b]);
        let (hub, axis) = if ca.limb == Limb::Arm {
            (plan.chest, left_c)
        } else {
            (plan.hips, left_h)
        };
        // Compare like with like, by the sensors' mean positions in the hub's frame (a joint
        // centre is a worse guide: a hip or shoulder that mostly flexes leaves its centre
        // undetermined along exactly the left-right axis). Legs add their feet, which keep to
        // their sides; a thigh is compared with a thigh only (with a shin it differs along
        // the leg by far more than across it). Hands are left out: they clap and cross.
        let same = ca.places[0] == cb.places[0];
        let end = |c: &Chain| *c.sensors.last().unwrap_or(&hub);
        let (mut ja, mut jb) = (DVec3::ZERO, DVec3::ZERO);
        if same || ca.limb == Limb::Arm {
            ja += mean_in_hub(s, hub, ca.sensors[0]);
            jb += mean_in_hub(s, hub, cb.sensors[0]);
        }
        if ca.limb == Limb::Leg {
            ja += mean_in_hub(s, hub, end(ca));
            jb += mean_in_hub(s, hub, end(cb));
        }
        let (ja, jb) = (ja * pos_sign, jb * pos_sign);
        let diff = ja - jb;
        let d = diff.dot(axis);
        let cos = d.abs() / diff.length().max(1e-300);
        let (left, right) = if d > 0.0 { (a, b) } else { (b, a) };
        out.push(SideDecision {
            left,
            right,
            margin: (cos * 1.5).min(1.0) * strength.sqrt(),
        });
    }
    // Hinges that only just bend enough (a still body whose joints fidget: the limb's length
    // changes more with the wrist or ankle than with the elbow or knee) can read the flexion
    // sense backwards, consistently. Where the feet's forward direction says the other side,
    // two independent cues disagree: the one with the clearer margin answers, and the
    // answer is marked a guess.
    if strength < DOUBT_HINGES
        && let Some((feet, _)) = by_feet(s, plan, pos_sign, up)
    {
        for (o, f) in out.iter_mut().zip(&feet) {
            if o.left != f.left && f.margin > 0.0 {
                if f.margin > o.margin {
                    (o.left, o.right) = (f.left, f.right);
                }
                o.margin = o.margin.min(CONTESTED);
                notes.push(format!(
                    "hinges (strength {strength:.2}) and the feet's forward direction disagree on left and right; the clearer taken, confidence capped"
                ));
            }
        }
    }
    notes.extend(cap_crossed_legs(s, plan, left_h, pos_sign, &mut out));
    (out, left_h, notes)
}
