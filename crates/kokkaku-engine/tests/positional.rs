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

#[path = "../examples/support/sweep_spec.rs"]
mod sweep_spec;

/// Unseen takes (sweep seeds, outside the catalogue) stripped of orientations: where the
/// positional fallback gets a label wrong, the label's confidence is under the bulk review
/// threshold (0.1), so `kokkaku convert --review` lists the take. Seeds 9000..9040 hold idle,
/// arms-behind and dance takes the method misses in several ways (a spine read one segment
/// off, hands and upper arms swapped, arms crossed over); the full block is the sweep example's
/// `9000..9120 --positions-only`.
#[test]
fn positions_only_misses_on_unseen_takes_stay_under_review_threshold() {
    let mut over = Vec::new();
    let mut wrong = 0;
    for seed in 9000..9040 {
        let mut take = kokkaku_synth::generate(&sweep_spec::spec(seed, 600));
        for s in &mut take.recording.sensors {
            s.orientations = None;
        }
        let out = kokkaku_engine::label(&take.recording, &kokkaku_engine::LabelOptions::default())
            .unwrap();
        for (l, t) in out.labeling.sensors.iter().zip(&take.truth.parts) {
            if l.part != Some(*t) {
                wrong += 1;
                if l.confidence >= 0.1 {
                    over.push(format!(
                        "seed {seed}: {t} as {:?} ({:.2})",
                        l.part, l.confidence
                    ));
                }
            }
        }
    }
    // The block must exercise the property: some labels are wrong.
    assert!(wrong > 0, "no misses left in the block: pick a harder one");
    assert!(
        over.is_empty(),
        "wrong labels above the review threshold: {over:#?}"
    );
}
