//! The skeleton stage's cost per take: `estimate_skeleton` on 4,000-frame synthetic takes
//! with 15, 13 and 11 sensors (the latter with spanning joints), labelled once, then timed
//! over repeated calls; CPU time of the process (user + system, from `/proc/self/stat`, so a
//! loaded machine inflates it less than the wall clock) and wall time per call.
//!
//! `cargo run --release -p kokkaku-engine --example skeleton_time [-- REPEATS]`
#![allow(clippy::print_stdout, clippy::unwrap_used)]

use kokkaku_engine::{Handedness, LabelOptions, clean, estimate_skeleton, label_clean};
use kokkaku_model::Part;
use kokkaku_synth::{Motion, TakeSpec, generate};

/// User + system CPU seconds of this process so far (clock ticks of 1/100 s).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command's closing parenthesis, from the state: utime and stime are
    // the 12th and 13th.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let field = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (field(11) + field(12)) / 100.0
}

fn main() {
    let repeats: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(200);
    let cases: [(&str, Vec<Part>); 3] = [
        ("15 sensors", vec![]),
        ("13 sensors", vec![Part::LeftForearm, Part::RightThigh]),
        (
            "11 sensors",
            vec![
                Part::LeftUpperArm,
                Part::RightForearm,
                Part::LeftShin,
                Part::RightThigh,
            ],
        ),
    ];
    for (name, missing) in cases {
        let mut spec = TakeSpec::new(Motion::BonOdori, 7);
        spec.frames = 4000;
        spec.shuffle = true;
        spec.missing = missing;
        let take = generate(&spec);
        let mut clean_take = clean(&take.recording, None, Handedness::Right);
        let outcome = label_clean(&mut clean_take, &LabelOptions::default());
        let (c0, w0) = (cpu_seconds(), std::time::Instant::now());
        let mut joints = 0;
        for _ in 0..repeats {
            joints += estimate_skeleton(&clean_take, &outcome.labeling)
                .unwrap()
                .joints
                .len();
        }
        let (cpu, wall) = (cpu_seconds() - c0, w0.elapsed().as_secs_f64());
        println!(
            "{name}, 4000 frames: {:.2} ms CPU, {:.2} ms wall per skeleton ({} joints, {repeats} calls)",
            cpu * 1e3 / repeats as f64,
            wall * 1e3 / repeats as f64,
            joints / repeats
        );
    }
}
