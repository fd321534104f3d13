//! Reads the criterion bench's take (5,000 frames × 15 sensors, list 2,11,1) `N` times, for
//! instruction counts and CPU time that other processes' load does not distort:
//! `valgrind --tool=callgrind target/release/examples/fastrak_readloop 4` minus a run of 0
//! reads; it also prints the best, the median and the mean wall time of one read.
//!
//! Usage: `fastrak_readloop READS [fresh]`; `fresh` skips the allocator setting the bench's
//! second measurement and the CLI make (so every read faults its output in afresh).

#![allow(missing_docs, clippy::print_stdout, reason = "a measuring tool")]

use std::hint::black_box;

use glam::{DQuat, DVec3};
use kokkaku_format_polhemus_fastrak_binary::PolhemusFastrakBinaryReader;
use kokkaku_model::{FormatReader, ReadOptions, Recording, Sensor, SourceFrame, WriteOptions};

/// The bench's take (`benches/read.rs`).
fn take() -> Recording {
    let mut rec = Recording::new(SourceFrame::canonical());
    rec.frame_rate = Some(120.0);
    for s in 0..15usize {
        let mut sensor = Sensor::new(format!("S{s}"), 5000, true);
        for f in 0..5000usize {
            let t = f as f64 / 120.0;
            let a = t + s as f64;
            sensor.positions[f] = DVec3::new(0.3 * a.sin(), 0.1 + 0.06 * s as f64, 0.3 * a.cos());
            sensor.orientations.as_mut().expect("oriented")[f] =
                DQuat::from_axis_angle(DVec3::new(0.3, 0.9, 0.1).normalize(), a);
        }
        rec.sensors.push(sensor);
    }
    rec
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let reads: usize = args.get(1).and_then(|n| n.parse().ok()).unwrap_or(1);
    if args.get(2).map(String::as_str) != Some("fresh") {
        // What the bench does before its kept-memory measurement.
        kokkaku_readkit::testing::keep_freed_memory();
    }
    let wopts = WriteOptions {
        params: [("list".to_owned(), "2,11,1".to_owned())].into(),
        ..WriteOptions::default()
    };
    let ropts = ReadOptions {
        params: [("units".to_owned(), "in".to_owned())].into(),
        ..ReadOptions::default()
    };
    let bytes = PolhemusFastrakBinaryReader
        .write(&take(), &wopts)
        .expect("writes");
    let mut frames = 0;
    let mut times = Vec::with_capacity(reads);
    for _ in 0..reads {
        let start = std::time::Instant::now();
        let rec = PolhemusFastrakBinaryReader
            .read(black_box(&bytes), "bench", &ropts)
            .expect("reads");
        times.push(start.elapsed().as_secs_f64());
        frames += rec.frame_count();
        drop(black_box(rec));
    }
    let mean = times.iter().sum::<f64>() / reads.max(1) as f64;
    times.sort_by(f64::total_cmp);
    let mib = bytes.len() as f64 / f64::from(1 << 20);
    println!("{} bytes, {reads} reads, {frames} frames", bytes.len());
    if let (Some(best), Some(median)) = (times.first(), times.get(reads / 2)) {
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
