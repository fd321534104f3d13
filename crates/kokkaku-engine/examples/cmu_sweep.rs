//! Real-motion generalisation sweep: virtual sensors strapped to the bones of the CMU clips in
//! `fixtures/sources/cmu/` (the synthetic performer's converter) with mountings, missing
//! segments, start frame, frame rate and artefacts drawn from a seed, shuffled, labelled by
//! the default method and scored against the truth. The committed CMU fixtures are a few of
//! these; this looks at many.
//!
//! `cargo run --release -p kokkaku-engine --example cmu_sweep -- FIRST..END [--positions-only]
//! [--chains]`
//! prints one line per take that is not exact and the totals, with the review view (wrong
//! labels at or above the bulk review threshold 0.1; exact takes flagged under it).
#![allow(clippy::print_stdout, clippy::unwrap_used)]

#[path = "support/cmu_spec.rs"]
mod cmu_spec;

use cmu_spec::{CLIPS, spec};
use kokkaku_engine::{LabelOptions, label};
use kokkaku_synth::cmu::generate;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let range = args
        .iter()
        .find_map(|a| {
            let (a, b) = a.split_once("..")?;
            Some(a.parse::<u64>().ok()?..b.parse::<u64>().ok()?)
        })
        .unwrap_or(0..60);
    let positions = args.iter().any(|a| a == "--positions-only");
    // Development: the per-chain statistics of `debug_fits` for every take, one line a chain.
    let chains = args.iter().any(|a| a == "--chains");
    let sources =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/sources/cmu");
    let clips: Vec<(String, String)> = CLIPS
        .iter()
        .map(|c| {
            let text = std::fs::read_to_string(sources.join(format!("{c}.bvh"))).unwrap();
            ((*c).to_owned(), text)
        })
        .collect();
    let (mut right, mut total, mut exact, mut takes) = (0, 0, 0, 0);
    let (mut wrong_over, mut flagged_right) = (0usize, 0usize);
    for seed in range {
        let (clip_index, spec) = spec(seed);
        let (clip, text) = &clips[clip_index];
        let Ok(mut take) = generate(text, &spec) else {
            continue;
        };
        if positions {
            for s in &mut take.recording.sensors {
                s.orientations = None;
            }
        }
        let o = label(&take.recording, &LabelOptions::default()).unwrap();
        if chains {
            for l in kokkaku_engine::debug_fits(&take.recording, &take.truth.parts)
                .lines()
                .filter(|l| l.starts_with("CHAIN"))
            {
                println!("{seed} {clip} {l}");
            }
        }
        let n = take.truth.parts.len();
        let mut wrong = Vec::new();
        for (l, t) in o.labeling.sensors.iter().zip(&take.truth.parts) {
            if l.part != Some(*t) {
                wrong_over += usize::from(l.confidence >= 0.1);
                wrong.push(format!(
                    "{}→{} ({:.2})",
                    t.name(),
                    l.part.map_or("-", |p| p.name()),
                    l.confidence
                ));
            }
        }
        let lowest = o
            .labeling
            .sensors
            .iter()
            .map(|s| s.confidence)
            .fold(1.0f64, f64::min);
        right += n - wrong.len();
        total += n;
        takes += 1;
        exact += usize::from(wrong.is_empty());
        flagged_right += usize::from(wrong.is_empty() && lowest < 0.1);
        if !wrong.is_empty() {
            println!(
                "seed {seed} {clip} n{n} step {} frames {} start {} missing {:?}: {}/{n} {}",
                spec.step,
                spec.frames,
                spec.start,
                spec.missing.iter().map(|p| p.name()).collect::<Vec<_>>(),
                n - wrong.len(),
                wrong.join(" ")
            );
        }
    }
    println!(
        "sensors {right}/{total} ({:.1} %), takes exact {exact}/{takes}; wrong labels with confidence ≥ 0.1: {wrong_over}; exact takes flagged: {flagged_right}",
        100.0 * right as f64 / total.max(1) as f64
    );
}
