//! Reads the criterion bench's take (5,000 frames × 15 sensors) `N` times in one mode, for
//! instruction counts and CPU time that other processes' load does not distort:
//! `valgrind --tool=callgrind target/release/examples/motionstar_readloop position-quaternion 4`
//! minus a run of 0 reads, or `perf stat -e task-clock` of 300 reads minus 0; it also
//! prints the best and the median wall time of one read.
//!
//! Usage: `motionstar_readloop MODE READS [fresh]`; `fresh` skips the allocator setting the bench
//! and the CLI make (so every read faults its output in afresh).

#![allow(missing_docs, clippy::print_stdout, reason = "a measuring tool")]

use std::hint::black_box;

use glam::{DQuat, DVec3};
use kokkaku_format_ascension_motionstar::AscensionMotionstarReader;
use kokkaku_model::{FormatReader, ReadOptions, Recording, Sensor, SourceFrame, WriteOptions};

/// The bench's take (`benches/read.rs`).
fn take() -> Recording {
    let mut rec = Recording::new(SourceFrame::canonical());
    for s in 0..15u32 {
        let k = f64::from(s);
        let mut sensor = Sensor::new(format!("{}", s + 1), 5000, true);
        for f in 0..5000 {
            let t = f as f64 / 100.0;
            sensor.positions[f] = DVec3::new(
                0.3 * (t + k).sin(),
                0.1 * k - 0.7,
                0.5 + 0.2 * (t * 0.7).cos(),
            );
            sensor.orientations.as_mut().expect("oriented")[f] =
                DQuat::from_rotation_y(t * 0.3 + k) * DQuat::from_rotation_x(0.2 * t.sin());
        }
        rec.sensors.push(sensor);
    }
    rec
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map_or("position-quaternion", String::as_str);
    let reads: usize = args.get(2).and_then(|n| n.parse().ok()).unwrap_or(1);
    if args.get(3).map(String::as_str) != Some("fresh") {
        // What the bench does before its kept-memory measurement.
        kokkaku_readkit::testing::keep_freed_memory();
    }
    let opts = WriteOptions {
        params: [("mode".to_owned(), mode.to_owned())].into(),
        ..WriteOptions::default()
    };
    let bytes = AscensionMotionstarReader
        .write(&take(), &opts)
        .expect("writes");
    let mut frames = 0;
    let mut times = Vec::with_capacity(reads);
    for _ in 0..reads {
        let start = std::time::Instant::now();
        let rec = AscensionMotionstarReader
            .read(black_box(&bytes), "bench", &ReadOptions::default())
            .expect("reads");
        times.push(start.elapsed().as_secs_f64());
        frames += rec.frame_count();
        drop(black_box(rec));
    }
    // The best read is the one least disturbed by other processes; the median and the mean
    // (what criterion's estimate follows, waits for a core included) for scale.
    let mean = times.iter().sum::<f64>() / reads.max(1) as f64;
    times.sort_by(f64::total_cmp);
    let mib = bytes.len() as f64 / f64::from(1 << 20);
    let (best, median) = (times.first(), times.get(reads / 2));
    println!(
        "{mode}: {} bytes, {reads} reads, {frames} frames",
        bytes.len()
    );
    if let (Some(best), Some(median)) = (best, median) {
        println!(
            "best {:.3} ms ({:.0} MiB/s), median {:.3} ms ({:.0} MiB/s), mean {:.3} ms ({:.0} MiB/s)",
            best * 1e3,
            mib / best,
            median * 1e3,
            mib / median,
            mean * 1e3,
            mib / mean
        );
    }
}
