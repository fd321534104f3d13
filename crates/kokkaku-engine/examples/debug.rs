//! Debug print for one fixture: `cargo run --release -p kokkaku-engine --example debug -- NAME`
//! (`RESEED=K` or `FULL=1` for the other case sets, `SEED=S` for the take of sweep seed `S`,
//! `POS=1` to strip the orientations first; with `SEED`, `ARTEFACTS=1` for the seed's
//! artefacts as `sweep --artefacts` draws them and `FRAMES=N` for its length, 600 unless told).
#![allow(clippy::print_stdout, clippy::unwrap_used)]

#[path = "../tests/common/mod.rs"]
mod common;
#[path = "support/sweep_spec.rs"]
mod sweep_spec;

use kokkaku_engine::{LabelOptions, label};

fn main() {
    let want = std::env::args().nth(1).unwrap_or_default();
    let mut cases = if let Some(seed) = std::env::var("SEED").ok().and_then(|v| v.parse().ok()) {
        let frames = std::env::var("FRAMES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(600);
        let s = sweep_spec::spec_with(seed, frames, std::env::var_os("ARTEFACTS").is_some());
        println!("{}", sweep_spec::describe(&s.artefacts));
        let take = kokkaku_synth::generate(&s);
        vec![common::Case {
            name: format!("seed {seed}"),
            recording: take.recording,
            truth: take.truth.parts,
        }]
    } else if let Some(k) = std::env::var("RESEED").ok().and_then(|v| v.parse().ok()) {
        common::reseeded_cases(k)
    } else if std::env::var_os("FULL").is_some() {
        common::full_cases()
    } else {
        common::cases()
    };
    if std::env::var_os("POS").is_some() {
        for c in &mut cases {
            c.recording = common::positions_only(&c.recording);
        }
    }
    for c in cases {
        if !c.name.contains(&want) {
            continue;
        }
        println!("== {}", c.name);
        let t = std::time::Instant::now();
        let o = label(
            &c.recording,
            &LabelOptions {
                trace: true,
                ..LabelOptions::default()
            },
        )
        .unwrap();
        println!("{:.1} ms", t.elapsed().as_secs_f64() * 1e3);
        for (s, t) in o.labeling.sensors.iter().zip(&c.truth) {
            let mark = if s.part == Some(*t) { "  " } else { "XX" };
            println!(
                "{mark} {:2} {:>16} truth {:>16} conf {:.2}",
                s.index,
                s.part.map_or("-", |p| p.name()),
                t.name(),
                s.confidence
            );
        }
        for (i, c) in o.cleaning.iter().enumerate() {
            println!("clean {i}: {c:?}");
        }
        for w in &o.labeling.warnings {
            println!("warn: {w}");
        }
        for st in o.trace.unwrap() {
            println!("trace {}: {}", st.name, st.note);
        }
        let dbg = kokkaku_engine::debug_fits(&c.recording, &c.truth);
        println!("{dbg}");
        if !want.is_empty() {
            break;
        }
    }
}
