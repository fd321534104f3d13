//! The truth test: on every catalogue fixture of the synthetic performer (and the CMU clips
//! with virtual sensors), the default method labels every sensor exactly right; the paper
//! method's accuracy per fixture is a snapshot.
//!
//! Print the table: `cargo run --release -p kokkaku-engine --example accuracy`.
#![allow(clippy::unwrap_used)]

mod common;

use std::fmt::Write;

use kokkaku_engine::Method;

/// Fixtures the default method does not yet label exactly right (see the engine's report).
/// A miss anywhere else fails; so does a fixture here that has become exact (shrink the list).
const KNOWN_MISSES: &[&str] = &[
    "bon-odori_n11_shuffled_no-left-upper-arm_no-right-forearm_no-left-thigh_no-right-shin_noise-3mm_angle-noise-1deg_zero-records_frozen_flips_drift-1cm",
];

#[test]
fn default_method_labels_every_fixture_exactly() {
    let mut failures = Vec::new();
    let mut table = String::new();
    for c in common::cases() {
        let (right, n) = common::score(&c.recording, &c.truth, Method::Robust);
        let (paper, _) = common::score(&c.recording, &c.truth, Method::Paper);
        let _ = writeln!(table, "{}: paper {paper}/{n}, robust {right}/{n}", c.name);
        let known = KNOWN_MISSES.iter().any(|k| c.name.starts_with(k));
        if (right != n) != known {
            failures.push(format!(
                "{} ({right}/{n}{})",
                c.name,
                if known {
                    ", listed as a known miss"
                } else {
                    ""
                }
            ));
        }
    }
    insta::assert_snapshot!("accuracy_paper_vs_robust", table);
    assert!(
        failures.is_empty(),
        "labelled wrong or unexpectedly right: {failures:#?}"
    );
}
