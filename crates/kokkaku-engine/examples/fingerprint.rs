//! Every decision of the default method on a fixed set of takes, printed exactly (labels,
//! confidences and margins to the bit, warnings, and the estimated skeleton's joints), for
//! A/B checks of a change meant to leave the results alone: run it before and after and
//! `diff` the two outputs.
//!
//! `cargo run --release -p kokkaku-engine --example fingerprint -- [catalogue] [reseed N]
//! [sweep FIRST..END] [bulk FIRST..END] [skeleton] [positions-only] > out.txt` (default: the
//! catalogue, the
//! sweep seeds 5000..5060 and bulk takes 0..12, with skeletons). The bulk takes are the label
//! bench's (`cargo xtask bench bulk`'s specs); the sweep takes the `sweep` example's.
#![allow(clippy::print_stdout, clippy::unwrap_used)]

#[path = "support/bulk_spec.rs"]
mod bulk_spec;
#[path = "../tests/common/mod.rs"]
mod common;
#[path = "support/sweep_spec.rs"]
mod sweep_spec;

use std::ops::Range;

use bulk_spec::bulk_take;
use kokkaku_engine::{LabelOptions, clean, estimate_skeleton, label_clean};
use kokkaku_model::Recording;
use kokkaku_synth::generate;

fn range(arg: Option<&String>) -> Option<Range<u64>> {
    let (a, b) = arg?.split_once("..")?;
    Some(a.parse().ok()?..b.parse().ok()?)
}

fn print(name: &str, rec: &Recording, skeleton: bool) {
    // Every take with its orientations stripped too, for the positional fallback.
    let stripped;
    let rec = if std::env::args().any(|a| a == "positions-only") {
        stripped = common::positions_only(rec);
        &stripped
    } else {
        rec
    };
    let mut take = clean(rec, None, kokkaku_engine::Handedness::Right);
    let o = label_clean(&mut take, &LabelOptions::default());
    println!("== {name}");
    for s in &o.labeling.sensors {
        println!(
            "{} {:?} {:?} ({:016x})",
            s.index,
            s.part,
            s.confidence,
            s.confidence.to_bits()
        );
    }
    println!(
        "up {:?} margin {:?} reflected {}",
        o.labeling.up, o.up_margin, o.reflected
    );
    for w in &o.labeling.warnings {
        println!("warning: {w}");
    }
    if skeleton {
        match estimate_skeleton(&take, &o.labeling) {
            Ok(sk) => println!("skeleton {sk:?}"),
            Err(e) => println!("skeleton error {e}"),
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let skeleton = args.is_empty() || args.iter().any(|a| a == "skeleton");
    let arg_after = |key: &str| {
        args.iter()
            .position(|a| a == key)
            .and_then(|i| args.get(i + 1))
    };
    if args.is_empty() || args.iter().any(|a| a == "catalogue") {
        for c in common::cases() {
            print(&c.name, &c.recording, skeleton);
        }
    }
    if let Some(k) = arg_after("reseed").and_then(|v| v.parse().ok()) {
        for c in common::reseeded_cases(k) {
            print(&c.name, &c.recording, skeleton);
        }
    }
    let sweep = range(arg_after("sweep")).or(args.is_empty().then_some(5000..5060));
    for seed in sweep.into_iter().flatten() {
        let take = generate(&sweep_spec::spec(seed, 600));
        print(&format!("seed {seed}"), &take.recording, skeleton);
    }
    let bulk = range(arg_after("bulk")).or(args.is_empty().then_some(0..12));
    for i in bulk.into_iter().flatten() {
        print(&format!("bulk {i}"), &bulk_take(i as usize), skeleton);
    }
}
