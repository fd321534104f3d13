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
const KNOWN_MISSES: &[&str] = &[];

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

/// The long takes (the paper's three data-set shapes, every motion at 5,000 frames with
/// artefacts, the CMU clips in full) are labelled exactly right too.
#[test]
fn default_method_labels_the_long_takes_exactly() {
    let mut failures = Vec::new();
    for c in common::full_cases() {
        let (right, n) = common::score(&c.recording, &c.truth, Method::Robust);
        if right != n {
            failures.push(format!("{} ({right}/{n})", c.name));
        }
    }
    assert!(failures.is_empty(), "labelled wrong: {failures:#?}");
}
