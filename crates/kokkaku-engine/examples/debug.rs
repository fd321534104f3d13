//! Debug print for one fixture: `cargo run --release -p kokkaku-engine --example debug -- NAME`.
#![allow(clippy::print_stdout, clippy::unwrap_used)]

#[path = "../tests/common/mod.rs"]
mod common;

use kokkaku_engine::{LabelOptions, label};

fn main() {
    let want = std::env::args().nth(1).unwrap_or_default();
    let cases = if let Some(k) = std::env::var("RESEED").ok().and_then(|v| v.parse().ok()) {
        common::reseeded_cases(k)
    } else if std::env::var_os("FULL").is_some() {
        common::full_cases()
    } else {
        common::cases()
    };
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
