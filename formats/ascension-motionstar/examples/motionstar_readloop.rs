//! Reads the criterion bench's take (5,000 frames × 15 sensors) `N` times in one mode, for
//! instruction counts and CPU time that other processes' load does not distort:
//! `valgrind --tool=callgrind target/release/examples/motionstar_readloop position-quaternion 4`
//! minus a run of 0 reads, or `perf stat -e task-clock` of 300 reads minus 0; it also
//! prints the best, the median and the mean wall time of one read.
//!
//! Usage: `motionstar_readloop MODE READS [fresh]`; `fresh` skips the allocator setting the bench
//! and the CLI make (so every read faults its output in afresh).

#![allow(missing_docs, clippy::print_stdout, reason = "a measuring tool")]

use kokkaku_format_ascension_motionstar::AscensionMotionstarReader;
use kokkaku_model::{FormatReader, ReadOptions, WriteOptions};
use kokkaku_readkit::testing::{BenchMotion, motion_take, read_loop, read_loop_setup};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mode = args.first().map_or("position-quaternion", String::as_str);
    let reads = read_loop_setup(args.get(1..).unwrap_or_default());
    let opts = WriteOptions {
        params: [("mode".to_owned(), mode.to_owned())].into(),
        ..WriteOptions::default()
    };
    let bytes = AscensionMotionstarReader
        .write(&motion_take(BenchMotion::Sway), &opts)
        .expect("writes");
    // The bench's take (`benches/read.rs`), read as its loop reads it.
    let times = read_loop(
        &AscensionMotionstarReader,
        &bytes,
        &ReadOptions::default(),
        reads,
    );
    println!("{mode}: {times}");
}
