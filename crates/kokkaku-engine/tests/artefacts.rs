//! Unseen 6-DOF takes with tracker artefacts (the sweep example's `--artefacts`: noise,
//! zero records, frozen repeats, hemisphere flips, drift drawn from the seed): decisions the
//! noise makes close are still taken by the fits where they separate, and flagged for
//! review where the cues disagree; so are short clean takes' chains the fits order by their
//! geometry share alone.
//!
//! The whole sweep: `cargo run --release -p kokkaku-engine --example sweep -- 60000..62000
//! --artefacts`.
#![allow(clippy::unwrap_used)]

#[path = "../examples/support/sweep_spec.rs"]
mod sweep_spec;

use kokkaku_engine::{LabelOptions, label};

/// Labels of the seed's take (`frames` long, with the seed's artefacts or clean) against the
/// truth: (labels, confidences, truth).
fn labelled_as(
    seed: u64,
    frames: usize,
    artefacts: bool,
) -> Vec<(Option<kokkaku_model::Part>, f64, kokkaku_model::Part)> {
    let take = kokkaku_synth::generate(&sweep_spec::spec_with(seed, frames, artefacts));
    let out = label(&take.recording, &LabelOptions::default()).unwrap();
    out.labeling
        .sensors
        .iter()
        .zip(&take.truth.parts)
        .map(|(l, t)| (l.part, l.confidence, *t))
        .collect()
}

/// [`labelled_as`] for the seed's 600-frame take with artefacts.
fn labelled(seed: u64) -> Vec<(Option<kokkaku_model::Part>, f64, kokkaku_model::Part)> {
    labelled_as(seed, 600, true)
}

/// Every wrong label of the seeds' takes is under the bulk review threshold (0.1), and some
/// label is wrong (else the seeds no longer exercise the cap).
fn wrong_labels_are_flagged(seeds: &[u64], frames: usize, artefacts: bool) {
    let mut wrong = 0;
    for &seed in seeds {
        for (p, c, t) in labelled_as(seed, frames, artefacts) {
            if p != Some(t) {
                wrong += 1;
                assert!(c < 0.1, "seed {seed}: {t} as {p:?} at confidence {c:.2}");
            }
        }
    }
    assert!(
        wrong > 0,
        "every label right: the seeds no longer test the cap"
    );
}

/// Arms folded behind the back with a missing upper arm, 2–3 mm of noise: the two readings of
/// the arm chain (the forearm sensor as forearm or as upper arm) both cost the noise floor on
/// each edge, so they look alike against their whole cost, yet the fits still separate them
/// above the floor; the distance cue, which folded arms mislead, used to decide them.
#[test]
fn noisy_one_middle_chains_are_decided_by_the_fits_above_the_noise_floor() {
    for seed in [60239, 60375, 60903] {
        let wrong: Vec<String> = labelled(seed)
            .iter()
            .filter(|(p, _, t)| *p != Some(*t))
            .map(|(p, c, t)| format!("{t} as {p:?} ({c:.2})"))
            .collect();
        assert!(wrong.is_empty(), "seed {seed}: {wrong:?}");
    }
}

/// Where the fits and the distance cue disagree on a one-middle chain, whichever is taken is
/// a guess: the chain's labels are capped under the bulk review threshold (0.1).
#[test]
fn one_middle_chains_whose_cues_disagree_are_flagged_for_review() {
    wrong_labels_are_flagged(&[60837, 61101, 61583, 61693], 600, true);
}

/// Short takes (150 frames) of arms folded behind the back with the upper arms missing: the
/// [forearm, hand] chain's two orders differ only in the fits' geometry share, which a hand
/// folded towards the trunk misleads; where the hub-frame movement disagrees, the chain is
/// flagged for review.
#[test]
fn short_chains_ordered_by_geometry_alone_are_flagged_when_movement_disagrees() {
    wrong_labels_are_flagged(&[63143, 63527, 63719], 150, false);
}

/// Lying down with both shins missing, noisy: the straight, still legs fit a bone from each
/// thigh to the other leg's foot as well as to its own, and the plan pairs them crosswise.
/// Each chain then crosses the body (its thigh on one side, its foot on the other), which
/// caps the legs' labels for review.
#[test]
fn legs_whose_chains_cross_the_body_are_flagged_for_review() {
    wrong_labels_are_flagged(&[60046, 60502, 61822], 600, true);
}

/// A short idle take whose hinges hardly bend, so that the feet's forward direction decides
/// the sides: its thighs paired crosswise with the feet cross the body in most frames, and
/// the legs' labels are capped for review on that path too.
#[test]
fn crossed_legs_are_flagged_when_the_feet_decide_the_sides() {
    wrong_labels_are_flagged(&[62997], 150, true);
}

/// Short takes with artefacts (100 and 150 frames) whose two-sensor chain fits both ways
/// round and whose two sensors move about as much in the hub's frame: the movement cue, which
/// orders such a chain, says nothing there, and the order taken is a guess; its labels are
/// capped under the bulk review threshold (0.1). Without the cap, one of these was wrong at
/// 0.52 (seed 60929), one at 0.20 (62873).
#[test]
fn two_sensor_chains_whose_sensors_move_alike_are_flagged_for_review() {
    wrong_labels_are_flagged(&[60929, 60401], 100, true);
    wrong_labels_are_flagged(&[62873], 150, true);
}

/// Short takes with artefacts (100 frames) whose three-sensor arm or leg fits about as well
/// with its middle and end swapped, the end moving no more than the middle in the hub's
/// frame: no cue orders the chain, and its middle and end are capped under the bulk review
/// threshold (0.1). Without the cap these were wrong at 0.36 (seed 60913) and 0.19 (64039).
#[test]
fn three_sensor_chains_whose_ends_no_cue_orders_are_flagged_for_review() {
    wrong_labels_are_flagged(&[60913, 64039], 100, true);
}
