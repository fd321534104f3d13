//! Positions-only takes (dialects without orientations): every catalogue fixture with its
//! orientations stripped is labelled exactly right by the positional fallback.
//!
//! Print the table: `cargo run --release -p kokkaku-engine --example accuracy -- --positions-only`.
#![allow(clippy::unwrap_used)]

mod common;

use kokkaku_engine::Method;

#[test]
fn positions_only_catalogue_is_labelled_exactly() {
    let (mut right, mut total) = (0, 0);
    let mut table = Vec::new();
    for c in common::cases() {
        let rec = common::positions_only(&c.recording);
        let (r, n) = common::score(&rec, &c.truth, Method::Robust);
        table.push(format!("{}: {r}/{n}", c.name));
        right += r;
        total += n;
    }
    assert_eq!(
        right, total,
        "positions-only: {right}/{total} sensors right: {table:#?}"
    );
}

/// The catalogue's upright takes with orientations stripped: the plans rigidity ranks near
/// the true one but the height cues reject by far (the legs read as arms, hands for feet and
/// the chest and hips swapped; the chest read as the head) no longer hold every label under
/// the bulk review threshold (0.1), so a good share of the exact takes pass the review
/// unseen. Before the graded heights none of them did: every rival the heights rejected left
/// its labels at 0.09, however clearly.
#[test]
fn positions_only_exact_takes_pass_review_where_heights_reject_the_rivals_clearly() {
    let (mut exact, mut passed) = (0, Vec::new());
    for c in common::cases() {
        let rec = common::positions_only(&c.recording);
        let out = kokkaku_engine::label(&rec, &kokkaku_engine::LabelOptions::default()).unwrap();
        let right = out
            .labeling
            .sensors
            .iter()
            .zip(&c.truth)
            .all(|(l, t)| l.part == Some(*t));
        if !right {
            continue;
        }
        exact += 1;
        let lowest = out
            .labeling
            .sensors
            .iter()
            .map(|l| l.confidence)
            .fold(1.0f64, f64::min);
        if lowest >= 0.1 {
            passed.push(c.name.clone());
        }
    }
    assert!(exact > 0, "no exact positions-only take in the catalogue");
    assert!(
        4 * passed.len() >= exact,
        "only {} of {exact} exact takes pass the review: {passed:?}",
        passed.len()
    );
}

#[path = "../examples/support/sweep_spec.rs"]
mod sweep_spec;

/// Wrong labels over a block of takes, and those of them at or above the bulk review
/// threshold (0.1).
#[derive(Default)]
struct Misses {
    wrong: usize,
    over: Vec<String>,
}

impl Misses {
    fn count(
        &mut self,
        seed: u64,
        out: &kokkaku_engine::LabelOutcome,
        truth: &[kokkaku_model::Part],
    ) {
        for (l, t) in out.labeling.sensors.iter().zip(truth) {
            if l.part != Some(*t) {
                self.wrong += 1;
                if l.confidence >= 0.1 {
                    self.over.push(format!(
                        "seed {seed}: {t} as {:?} ({:.2})",
                        l.part, l.confidence
                    ));
                }
            }
        }
    }

    /// Every wrong label is under the threshold, and the block has some (else it no longer
    /// exercises the property).
    fn assert_flagged(&self) {
        assert!(
            self.wrong > 0,
            "no misses left in the block: pick a harder one"
        );
        assert!(
            self.over.is_empty(),
            "wrong labels above the review threshold: {:#?}",
            self.over
        );
    }
}

/// Unseen takes (sweep seeds, outside the catalogue) stripped of orientations: where the
/// positional fallback gets a label wrong, the label's confidence is under the bulk review
/// threshold (0.1), so `kokkaku convert --review` lists the take. Seeds 9000..9040 hold idle,
/// arms-behind and dance takes the method misses in several ways (a spine read one segment
/// off, hands and upper arms swapped, arms crossed over); the full block is the sweep example's
/// `9000..9120 --positions-only`.
#[test]
fn positions_only_misses_on_unseen_takes_stay_under_review_threshold() {
    let mut misses = Misses::default();
    for seed in 9000..9040 {
        let take = kokkaku_synth::generate(&sweep_spec::spec(seed, 600));
        let rec = common::positions_only(&take.recording);
        let out = kokkaku_engine::label(&rec, &kokkaku_engine::LabelOptions::default()).unwrap();
        misses.count(seed, &out, &take.truth.parts);
    }
    misses.assert_flagged();
}

/// Arms folded behind the back never stretch, so the end of a two-sensor arm chain does not
/// reach farthest from the chest; the order then rests on the cues that hold folded too (the
/// end's distance to the chest varies most, and it moves most in the trunk's frame). On the
/// arms-behind takes of seeds 5000..5120 with orientations stripped (the block had six takes
/// with a hand and an upper arm or forearm swapped), every sensor labelled a hand or a foot
/// is one, and every true hand and foot is labelled as one.
#[test]
fn positions_only_two_sensor_chains_end_in_the_hand_on_arms_behind_takes() {
    let ends = |p: Option<kokkaku_model::Part>| {
        p.and_then(kokkaku_model::Part::limb)
            .is_some_and(|l| l.1 == 2)
    };
    let mut misplaced = Vec::new();
    for seed in 5000..5120 {
        let spec = sweep_spec::spec(seed, 600);
        if spec.motion != kokkaku_synth::Motion::ArmsBehind {
            continue;
        }
        let mut take = kokkaku_synth::generate(&spec);
        for s in &mut take.recording.sensors {
            s.orientations = None;
        }
        let out = kokkaku_engine::label(&take.recording, &kokkaku_engine::LabelOptions::default())
            .unwrap();
        for (l, t) in out.labeling.sensors.iter().zip(&take.truth.parts) {
            if ends(l.part) != ends(Some(*t)) {
                misplaced.push(format!("seed {seed}: {t} as {:?}", l.part));
            }
        }
    }
    assert!(misplaced.is_empty(), "chain ends misplaced: {misplaced:#?}");
}

#[path = "../examples/support/cmu_spec.rs"]
mod cmu_spec;

/// Where an arm or leg lacks a segment, its middle sensor is the upper arm (thigh) or the
/// forearm (shin). Reach alone (a forearm reaches farther from the chest than from the hand)
/// needs a limb that stretches: on the CMU clips (seeds 7000..7100 of the `cmu_sweep`
/// example) and on arms-behind takes (sweep seeds 40000..40400) it put 17 of their 212 middle
/// sensors in the wrong place. With the rigidity across the wrist (ankle) and the arm's
/// length against the trunk's, at most one in twenty-five is misplaced (5),
/// and every one that is stays under the bulk review threshold (0.1).
#[test]
fn positions_only_middle_sensors_of_short_limbs_are_placed_on_folded_and_real_motion() {
    let sources =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/sources/cmu");
    let clips: Vec<String> = cmu_spec::CLIPS
        .iter()
        .map(|c| std::fs::read_to_string(sources.join(format!("{c}.bvh"))).unwrap())
        .collect();
    let mut takes: Vec<(String, kokkaku_model::Recording, Vec<kokkaku_model::Part>)> = Vec::new();
    for seed in 7000..7100 {
        let (clip, spec) = cmu_spec::spec(seed);
        if let Ok(t) = kokkaku_synth::cmu::generate(&clips[clip], &spec) {
            takes.push((format!("cmu {seed}"), t.recording, t.truth.parts));
        }
    }
    for seed in 40000..40400 {
        let spec = sweep_spec::spec(seed, 600);
        if spec.motion == kokkaku_synth::Motion::ArmsBehind && !spec.missing.is_empty() {
            let t = kokkaku_synth::generate(&spec);
            takes.push((format!("sweep {seed}"), t.recording, t.truth.parts));
        }
    }
    let (mut middles, mut misplaced, mut over) = (0usize, Vec::new(), Vec::new());
    for (name, rec, truth) in &takes {
        let rec = common::positions_only(rec);
        let out = kokkaku_engine::label(&rec, &kokkaku_engine::LabelOptions::default()).unwrap();
        for (l, &t) in out.labeling.sensors.iter().zip(truth) {
            // A middle sensor: its limb lacks the other of upper arm and forearm (thigh, shin).
            let Some((side, limb, place)) = t.side().zip(t.limb()).map(|(s, (l, p))| (s, l, p))
            else {
                continue;
            };
            let other = kokkaku_model::Part::limb_part(side, limb, 1 - place.min(1));
            if place == 2 || other.is_some_and(|o| truth.contains(&o)) {
                continue;
            }
            middles += 1;
            if l.part != Some(t)
                && l.part.and_then(kokkaku_model::Part::limb) == Some((limb, 1 - place))
            {
                misplaced.push(format!("{name}: {t} as {:?} ({:.2})", l.part, l.confidence));
                if l.confidence >= 0.1 {
                    over.push(misplaced[misplaced.len() - 1].clone());
                }
            }
        }
    }
    assert!(middles > 100, "too few middle sensors checked: {middles}");
    assert!(
        misplaced.len() * 25 <= middles,
        "{} of {middles} middle sensors misplaced: {misplaced:#?}",
        misplaced.len()
    );
    assert!(
        over.is_empty(),
        "misplaced above the review threshold: {over:#?}"
    );
}

/// Lying down and arms folded behind the back with a segment missing in one arm and one leg
/// (13 sensors) are where distance rigidity ranks a wrong plan a few per cent cheaper than the
/// true one, and the height cues pass both: a spine read one segment along (a thigh as the
/// hips, the hips as the chest), a leg's sensors shifted. On those takes of sweep seeds
/// 40000..41000 (two had wrong labels at 0.12 and 0.17 while the rivals' cost gaps were
/// scored against the tie band) and 90000..91000 (one at 0.10 with the gaps against twice the
/// band), every wrong label stays under the bulk review threshold.
#[test]
fn positions_only_spine_and_limb_shifts_stay_under_review_threshold() {
    let mut misses = Misses::default();
    for seed in (40000..41000).chain(90000..91000) {
        let spec = sweep_spec::spec(seed, 600);
        let hard = matches!(
            spec.motion,
            kokkaku_synth::Motion::LieDown | kokkaku_synth::Motion::ArmsBehind
        );
        if !hard || spec.missing.len() != 2 {
            continue;
        }
        let take = kokkaku_synth::generate(&spec);
        let rec = common::positions_only(&take.recording);
        let out = kokkaku_engine::label(&rec, &kokkaku_engine::LabelOptions::default()).unwrap();
        misses.count(seed, &out, &take.truth.parts);
    }
    misses.assert_flagged();
}

/// Positions-only takes with their sensors permuted get the permuted labels and the same
/// confidences, to the bit (the graded height breaks are summed in order of size, not of
/// sensor index): the report's bytes do not depend on the file's sensor order.
#[test]
fn positions_only_sensor_order_changes_no_label_or_confidence() {
    for seed in 9000..9006 {
        let take = kokkaku_synth::generate(&sweep_spec::spec(seed, 600));
        let rec = common::positions_only(&take.recording);
        let n = rec.sensors.len();
        // Reversed, then rotated by the seed: every sensor moves.
        let perm: Vec<usize> = (0..n)
            .rev()
            .cycle()
            .skip(seed as usize % n)
            .take(n)
            .collect();
        let mut shuffled = rec.clone();
        shuffled.sensors = perm.iter().map(|&i| rec.sensors[i].clone()).collect();
        let opts = kokkaku_engine::LabelOptions::default();
        let base = kokkaku_engine::label(&rec, &opts).unwrap();
        let got = kokkaku_engine::label(&shuffled, &opts).unwrap();
        for (k, &i) in perm.iter().enumerate() {
            let (a, b) = (&got.labeling.sensors[k], &base.labeling.sensors[i]);
            assert_eq!(a.part, b.part, "seed {seed}: sensor {i}");
            assert_eq!(
                a.confidence.to_bits(),
                b.confidence.to_bits(),
                "seed {seed}: sensor {i}: {} against {}",
                a.confidence,
                b.confidence
            );
        }
    }
}
