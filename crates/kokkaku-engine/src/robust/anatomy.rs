//! The body plan's height check: in upright frames nothing but a raised forearm or hand is
//! clearly above the head, and nothing but a leg is clearly below a foot (or a shin, where
//! the foot is missing).
//!
//! The joint fits alone cannot always tell two limb chains apart: a spine held still makes
//! every point fixed in the hips' frame nearly fixed in the chest's too, so a leg hung from
//! the chest fits almost as well as an arm, and a head or an upper arm whose chain ends at the
//! chest are interchangeable. Their costs then differ by a few per cent either way, noise
//! decides, and the cheapest plan may put a foot at the height of the hands. Heights say at
//! once which reading is the body: this check looks, among plans that fit nearly as well, for
//! the cheapest that breaks no height order, and takes it instead.
//!
//! Only clear breaks count (by more than [`MARGIN`] of the body's size, on the mean over the
//! plan's own upright frames), and only those no posture explains: hands and forearms may be
//! raised above the head, a foot may be lifted above the other leg.

use kokkaku_model::Limb;

use super::plan::{self, Plan};
use crate::clean::CleanTake;
use crate::up::UpMemo;

/// A height order counts as broken beyond this fraction of the take's body size (the median
/// distance of a sensor from the body's centre, about a quarter of the stature): about 9 cm
/// on an adult, more than a tracker's error and less than a segment's length.
const MARGIN: f64 = 0.2;
/// Plans costing up to this factor of the best are considered: wider than the tie band of
/// the upright tie-break, because a still spine can cost the true plan tens of per cent.
const BAND: f64 = 1.5;
/// Plans searched for an alternative: the kept plans rarely reach the band's edge.
const WIDE_KEEP: usize = 64;

/// Clear breaks of the height order in `plan`'s own upright frames among `frames`; `None`
/// where the plan has no upright frames.
fn breaks(ups: &UpMemo<'_, '_>, take: &CleanTake<'_>, plan: &Plan) -> Option<usize> {
    let n = take.sensors();
    let leg_end = |c: usize| {
        let ch = &plan.chains[c];
        ch.sensors
            .last()
            .zip(ch.places.last())
            .filter(|&(_, &place)| place >= 1)
            .map(|(&s, _)| s)
    };
    let feet = [leg_end(2), leg_end(3)];
    // The up decision needs two feet; a leg without a foot or shin lends the other's.
    let [Some(f0), Some(f1)] = [feet[0].or(feet[1]), feet[1].or(feet[0])] else {
        return None;
    };
    let upright = ups.get(plan.head, [f0, f1]);
    if upright.up.upright.is_empty() {
        return None;
    }
    let sign = if upright.up.reflect { -1.0 } else { 1.0 };
    let h: Vec<f64> = ups.heights(&upright).iter().map(|v| v * sign).collect();
    let margin = MARGIN * take.scale();
    // Which sensors may rise above the head (forearms and hands), and which may be below a
    // foot (the legs).
    let mut may_rise = vec![false; n];
    let mut leg = vec![false; n];
    for c in &plan.chains {
        for (&s, &place) in c.sensors.iter().zip(&c.places) {
            match c.limb {
                Limb::Arm => may_rise[s] = place >= 1,
                Limb::Leg => leg[s] = true,
            }
        }
    }
    let above_head = (0..n)
        .filter(|&o| o != plan.head && !may_rise[o] && h[o] > h[plan.head] + margin)
        .count();
    let below_feet: usize = feet
        .iter()
        .flatten()
        .map(|&f| (0..n).filter(|&o| !leg[o] && h[o] < h[f] - margin).count())
        .sum();
    Some(above_head + below_feet)
}

/// What the height check found.
pub(crate) enum HeightCheck {
    /// The best plan breaks no height order (or has no upright frames to judge by).
    Sound,
    /// It does, and this plan within [`BAND`] of its cost does not: take it.
    Switch(Plan, String),
    /// It does, and nothing within the band is better: keep it, flagged for review.
    Broken(String),
}

/// The most confidence a label gets when the chosen plan breaks the height order: under the
/// bulk review threshold (0.1), as the positional path's cap.
pub(crate) const HEIGHTS_BROKEN: f64 = 0.05;

/// Checks `best` against the height order and, where it breaks it, looks for the cheapest
/// plan within [`BAND`] of its cost that does not.
pub(crate) fn height_check(
    ups: &UpMemo<'_, '_>,
    take: &CleanTake<'_>,
    joint: &[f64],
    skip: &[f64],
    best: &Plan,
) -> HeightCheck {
    let Some(own) = breaks(ups, take, best).filter(|&b| b > 0) else {
        return HeightCheck::Sound;
    };
    let n = take.sensors();
    let wide = plan::search_fits(n, joint, skip, WIDE_KEEP);
    let alt = wide
        .plans
        .iter()
        .take_while(|p| p.cost <= best.cost * BAND)
        .find(|p| breaks(ups, take, p) == Some(0));
    match alt {
        Some(alt) => HeightCheck::Switch(
            alt.clone(),
            format!(
                "robust: the best-fitting plan breaks the height order in its upright frames \
                 ({own} sensors above the head or below a foot); a plan costing {:.1} % more keeps it and was taken",
                100.0 * (alt.cost / best.cost - 1.0)
            ),
        ),
        None => HeightCheck::Broken(format!(
            "robust: the plan breaks the height order in its upright frames ({own} sensors above \
             the head or below a foot) and no plan within {:.0} % of its cost keeps it; every label capped at {HEIGHTS_BROKEN}",
            100.0 * (BAND - 1.0)
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Handedness;
    use crate::clean::clean;
    use kokkaku_model::{Part, Side};
    use kokkaku_synth::{Motion, TakeSpec, generate};

    /// The true plan of a take whose sensors carry `truth`.
    fn true_plan(truth: &[Part]) -> Plan {
        let at = |p: Part| truth.iter().position(|&x| x == p);
        let chain = |side: Side, limb: Limb| {
            let sensors: Vec<usize> = (0..3)
                .filter_map(|place| Part::limb_part(side, limb, place).and_then(at))
                .collect();
            plan::Chain {
                limb,
                places: (0..sensors.len()).collect(),
                sensors,
            }
        };
        Plan {
            cost: 0.0,
            hips: at(Part::Hips).unwrap_or(0),
            chest: at(Part::Chest).unwrap_or(0),
            head: at(Part::Head).unwrap_or(0),
            chains: vec![
                chain(Side::Left, Limb::Arm),
                chain(Side::Right, Limb::Arm),
                chain(Side::Left, Limb::Leg),
                chain(Side::Right, Limb::Leg),
            ],
        }
    }

    #[test]
    fn the_true_plan_keeps_the_height_order_and_swapped_ones_break_it() {
        for motion in [Motion::WalkCircle, Motion::BonOdori, Motion::Kata] {
            let mut spec = TakeSpec::new(motion, 77);
            spec.shuffle = true;
            let take = generate(&spec);
            let clean = clean(&take.recording, None, Handedness::Right);
            let frames = crate::clean::spread_range(clean.frames(), 300);
            let truth = true_plan(&take.truth.parts);
            let ups = UpMemo::new(&clean, &frames, None);
            assert_eq!(breaks(&ups, &clean, &truth), Some(0), "{motion:?}");

            // A leg hung from the chest and an arm from the hips: a foot at hand height.
            let mut limbs = truth.clone();
            let (arm, leg) = (
                limbs.chains[0].sensors.clone(),
                limbs.chains[2].sensors.clone(),
            );
            limbs.chains[0].sensors = leg;
            limbs.chains[2].sensors = arm;
            assert!(breaks(&ups, &clean, &limbs) > Some(0), "{motion:?}");

            // The hips sensor read as the head, the head as the hips.
            let mut spine = truth.clone();
            (spine.hips, spine.head) = (truth.head, truth.hips);
            assert!(breaks(&ups, &clean, &spine) > Some(0), "{motion:?}");
        }
    }
}
