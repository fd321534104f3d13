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
