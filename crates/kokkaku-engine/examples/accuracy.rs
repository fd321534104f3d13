//! Prints the accuracy table, paper method against the default, per catalogue fixture:
//! `cargo run --release -p kokkaku-engine --example accuracy [-- --positions-only] [-- --full | --reseed N]`.
#![allow(clippy::print_stdout)]

#[path = "../tests/common/mod.rs"]
mod common;

use kokkaku_engine::Method;

fn main() {
    let positions = std::env::args().any(|a| a == "--positions-only");
    println!("| fixture | sensors | paper | robust |");
    println!("|---|---|---|---|");
    let (mut tp, mut tr, mut tn) = (0, 0, 0);
    let args: Vec<String> = std::env::args().collect();
    let reseed = args
        .iter()
        .position(|a| a == "--reseed")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse::<u64>().ok());
    let cases = if let Some(offset) = reseed {
        common::reseeded_cases(offset)
    } else if args.iter().any(|a| a == "--full") {
        common::full_cases()
    } else {
        common::cases()
    };
    for mut c in cases {
        if positions {
            c.recording = common::positions_only(&c.recording);
        }
        let t = std::time::Instant::now();
        let (p, n) = common::score(&c.recording, &c.truth, Method::Paper);
        let (r, _) = common::score(&c.recording, &c.truth, Method::Robust);
        let ms = t.elapsed().as_secs_f64() * 1e3;
        println!("| {} | {n} | {p}/{n} | {r}/{n} | {ms:.0} ms", c.name);
        tp += p;
        tr += r;
        tn += n;
    }
    println!(
        "| all | {tn} | {:.1} % | {:.1} % |",
        100.0 * tp as f64 / tn as f64,
        100.0 * tr as f64 / tn as f64
    );
}
