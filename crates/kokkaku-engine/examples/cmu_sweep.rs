//! Real-motion generalisation sweep: virtual sensors strapped to the bones of the CMU clips in
//! `fixtures/sources/cmu/` (the synthetic performer's converter) with mountings, missing
//! segments, start frame, frame rate and artefacts drawn from a seed, shuffled, labelled by
//! the default method and scored against the truth. The committed CMU fixtures are a few of
//! these; this looks at many.
//!
//! `cargo run --release -p kokkaku-engine --example cmu_sweep -- FIRST..END [--positions-only]`
//! prints one line per take that is not exact and the totals, with the review view (wrong
//! labels at or above the bulk review threshold 0.1; exact takes flagged under it).
#![allow(clippy::print_stdout, clippy::unwrap_used)]

use kokkaku_engine::{LabelOptions, label};
use kokkaku_model::Part;
use kokkaku_synth::Artefacts;
use kokkaku_synth::cmu::{CmuSpec, generate};

/// A small deterministic generator (SplitMix64): the sweep must give the same takes on
/// every machine.
struct Mix(u64);

impl Mix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// Limb segments a take may lack (the paper's preconditions, `labelling.md`): per arm the
/// upper arm or the forearm, per leg the thigh or the shin, never both; hands, feet, hips,
/// chest and head always present.
fn missing(r: &mut Mix) -> Vec<Part> {
    use Part::{
        LeftForearm, LeftShin, LeftThigh, LeftUpperArm, RightForearm, RightShin, RightThigh,
        RightUpperArm,
    };
    let limbs = [
        [LeftUpperArm, LeftForearm],
        [RightUpperArm, RightForearm],
        [LeftThigh, LeftShin],
        [RightThigh, RightShin],
    ];
    let count = [0, 0, 2, 4][r.below(4) as usize];
    let mut order: Vec<usize> = (0..4).collect();
    for i in (1..4).rev() {
        order.swap(i, r.below(i as u64 + 1) as usize);
    }
    order[..count]
        .iter()
        .map(|&l| limbs[l][r.below(2) as usize])
        .collect()
}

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
    let sources =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/sources/cmu");
    let clips: Vec<(String, String)> = ["131_01", "131_02", "131_03"]
        .iter()
        .map(|c| {
            let text = std::fs::read_to_string(sources.join(format!("{c}.bvh"))).unwrap();
            ((*c).to_owned(), text)
        })
        .collect();
    let (mut right, mut total, mut exact, mut takes) = (0, 0, 0, 0);
    let (mut wrong_over, mut flagged_right) = (0usize, 0usize);
    for seed in range {
        let mut r = Mix(seed ^ 0xC0FF_EE00);
        let (clip, text) = &clips[r.below(clips.len() as u64) as usize];
        let mut spec = CmuSpec::new(clip, 20_000 + seed);
        spec.step = [1, 2, 4][r.below(3) as usize];
        spec.frames = 120 + r.below(600) as usize;
        spec.start = r.below(300) as usize;
        spec.missing = missing(&mut r);
        spec.shuffle = true;
        if r.below(3) == 0 {
            spec.artefacts = Artefacts {
                dropouts: 2,
                frozen: 2,
                ..Artefacts::none()
            };
        }
        let Ok(mut take) = generate(text, &spec) else {
            continue;
        };
        if positions {
            for s in &mut take.recording.sensors {
                s.orientations = None;
            }
        }
        let o = label(&take.recording, &LabelOptions::default()).unwrap();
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
