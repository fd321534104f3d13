//! Positions-only takes (dialects without orientations): every catalogue fixture with its
//! orientations stripped is labelled by the positional fallback; the share of sensors it
//! labels exactly right may not fall below what the method reaches now.
//!
//! Print the table: `cargo run --release -p kokkaku-engine --example accuracy -- --positions-only`.
#![allow(clippy::unwrap_used)]

mod common;

use kokkaku_engine::Method;

/// Share of sensors labelled exactly right over the catalogue, orientations stripped (98.3 %
/// since edges cost their distance's range and reach, up from 87.8 % and 68.8 % before; not
/// yet 100 %: arms folded behind the back, rigid against the chest, remain).
const FLOOR: f64 = 0.98;

#[test]
fn positions_only_catalogue_accuracy_holds() {
    let (mut right, mut total) = (0, 0);
    let mut table = Vec::new();
    for c in common::cases() {
        let rec = common::positions_only(&c.recording);
        let (r, n) = common::score(&rec, &c.truth, Method::Robust);
        table.push(format!("{}: {r}/{n}", c.name));
        right += r;
        total += n;
    }
    let acc = right as f64 / total.max(1) as f64;
    assert!(
        acc >= FLOOR,
        "positions-only accuracy {:.1} % below {:.1} %: {table:#?}",
        100.0 * acc,
        100.0 * FLOOR
    );
}
