//! Reads the criterion bench's take (5,000 frames × 15 sensors, the default list 2,7,8,0) `N` times, for
//! instruction counts and CPU time that other processes' load does not distort:
//! `valgrind --tool=callgrind target/release/examples/liberty_readloop 4` minus a run of 0
//! reads; it also prints the best, the median and the mean wall time of one read.
//!
//! Usage: `liberty_readloop READS [fresh]`; `fresh` skips the allocator setting the bench's
//! second measurement and the CLI make (so every read faults its output in afresh).

#![allow(missing_docs, clippy::print_stdout, reason = "a measuring tool")]

use kokkaku_format_polhemus_liberty::PolhemusLibertyReader;
use kokkaku_model::{FormatReader, ReadOptions, WriteOptions};
use kokkaku_readkit::testing::{BenchMotion, motion_take, read_loop, read_loop_setup};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let reads = read_loop_setup(&args);
    let wopts = WriteOptions::default();
    let ropts = ReadOptions {
        params: [("units".to_owned(), "in".to_owned())].into(),
        ..ReadOptions::default()
    };
    let bytes = PolhemusLibertyReader
        .write(&motion_take(BenchMotion::Circle), &wopts)
        .expect("writes");
    // The bench's take (`benches/read.rs`), read as its loop reads it.
    println!(
        "{}",
        read_loop(&PolhemusLibertyReader, &bytes, &ropts, reads)
    );
}
