//! Generalisation sweep over unseen seeds: one synthetic take per seed (the motion, sensor
//! count 15/13/11, missing segments, height, rate, heading all drawn from the seed; 600
//! frames, shuffled), labelled by the default method and scored against the truth.
//!
//! `cargo run --release -p kokkaku-engine --example sweep -- FIRST..END [--positions-only]
//! [--frames N] [--artefacts] [--verbose]` prints one line per take that is not exact and the
//! totals. `--artefacts` spoils each take with tracker artefacts drawn from the seed
//! (`sweep_spec::artefacts`: noise, zero records, frozen repeats, hemisphere flips, drift),
//! named in the take's line; without it every seed's take is the clean one. The
//! committed catalogue uses seeds 101–115 and 9xx; sweep elsewhere (e.g. `5000..5120`).
#![allow(clippy::print_stdout, clippy::unwrap_used)]

#[path = "support/sweep_spec.rs"]
mod sweep_spec;

use kokkaku_engine::{LabelOptions, label};
use kokkaku_synth::generate;
use sweep_spec::{describe, spec_with};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let range = args
        .iter()
        .find_map(|a| {
            let (a, b) = a.split_once("..")?;
            Some(a.parse::<u64>().ok()?..b.parse::<u64>().ok()?)
        })
        .unwrap_or(5000..5120);
    let positions = args.iter().any(|a| a == "--positions-only");
    let verbose = args.iter().any(|a| a == "--verbose");
    let with_artefacts = args.iter().any(|a| a == "--artefacts");
    // Development: the per-chain statistics of `debug_fits` for every take, one line a chain.
    let chains = args.iter().any(|a| a == "--chains");
    // Development: for every exact take flagged for review, its labels under the threshold.
    let flags = args.iter().any(|a| a == "--flags");
    let frames = args
        .iter()
        .position(|a| a == "--frames")
        .and_then(|i| args.get(i + 1)?.parse().ok())
        .unwrap_or(600);
    let (mut right, mut total, mut exact, mut takes) = (0, 0, 0, 0);
    // The review threshold's view (`kokkaku convert --review` flags a take whose lowest
    // confidence is below 0.1): wrong labels above it, and wrong takes it would not flag.
    let (mut wrong_conf_max, mut wrong_over, mut unflagged, mut flagged_right) =
        (0.0f64, 0usize, 0usize, 0usize);
    for seed in range {
        let s = spec_with(seed, frames, with_artefacts);
        let mut take = generate(&s);
        if positions {
            for sensor in &mut take.recording.sensors {
                sensor.orientations = None;
            }
        }
        let o = label(&take.recording, &LabelOptions::default()).unwrap();
        if chains {
            for l in kokkaku_engine::debug_fits(&take.recording, &take.truth.parts)
                .lines()
                .filter(|l| l.starts_with("CHAIN"))
            {
                println!("{seed} {:?} {l}", s.motion);
            }
        }
        let mut r = 0;
        let mut wrong = Vec::new();
        for (l, t) in o.labeling.sensors.iter().zip(&take.truth.parts) {
            if l.part == Some(*t) {
                r += 1;
            } else {
                wrong_conf_max = wrong_conf_max.max(l.confidence);
                wrong_over += usize::from(l.confidence >= 0.1);
                wrong.push(format!(
                    "{}→{} ({:.2})",
                    t.name(),
                    l.part.map_or("-", |p| p.name()),
                    l.confidence
                ));
            }
        }
        let n = take.truth.parts.len();
        right += r;
        total += n;
        takes += 1;
        exact += usize::from(r == n);
        let lowest = o
            .labeling
            .sensors
            .iter()
            .map(|l| l.confidence)
            .fold(1.0f64, f64::min);
        unflagged += usize::from(r != n && lowest >= 0.1);
        flagged_right += usize::from(r == n && lowest < 0.1);
        if flags && r == n && lowest < 0.1 {
            let low: Vec<String> = o
                .labeling
                .sensors
                .iter()
                .filter(|l| l.confidence < 0.1)
                .map(|l| format!("{} ({:.2})", l.part.map_or("-", |p| p.name()), l.confidence))
                .collect();
            println!("flagged {seed} {:?} n{n}: {}", s.motion, low.join(" "));
        }
        if r != n || verbose {
            println!(
                "seed {seed} {:?} n{n} missing {:?} rate {} heading {:.0}{}: {r}/{n} lowest {lowest:.2} {}",
                s.motion,
                s.missing.iter().map(|p| p.name()).collect::<Vec<_>>(),
                s.rate_hz,
                s.heading_deg,
                describe(&s.artefacts),
                wrong.join(" ")
            );
        }
    }
    println!(
        "sensors {right}/{total} ({:.1} %), takes exact {exact}/{takes}; wrong labels with confidence ≥ 0.1: {wrong_over} (highest {wrong_conf_max:.2}); wrong takes not flagged for review: {unflagged}; exact takes flagged: {flagged_right}",
        100.0 * right as f64 / total.max(1) as f64
    );
}
