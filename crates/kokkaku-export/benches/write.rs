//! Writing the BVH (and the labelled CSV) of a 15-sensor, 4,576-frame take, the largest of the
//! bulk benchmark's shapes: the BVH export was a third of a take's conversion in
//! `cargo xtask bench bulk`. `cargo bench -p kokkaku-export --bench write`.
//!
//! Before criterion runs, in-process timings of N calls are printed, the best wall time and
//! the mean thread CPU time (the numbers least disturbed by the other processes of a shared
//! machine); under
//! `--profile-time` it is skipped, so a profile is of the benchmark asked for alone. For a
//! count that other load does not move, run the `KOKKAKU_BENCH_ONCE=1` mode under callgrind:
//! one BVH and one CSV written, no criterion (`valgrind --tool=callgrind
//! --toggle-collect=kokkaku_export::bvh::write_bvh target/release/deps/write-* --bench`;
//! `kokkaku_export::csv::write_csv` for the CSV).
// The bench prints its in-process numbers: that is its output.
#![allow(missing_docs, clippy::unwrap_used, clippy::print_stdout)]

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use kokkaku_engine::{
    Handedness, LabelOptions, clean, cleaned_recording, estimate_skeleton, label_clean,
};
use kokkaku_export::{BvhOptions, BvhUnit, write_bvh, write_csv};
use kokkaku_model::{Labeling, Recording, Skeleton};
use kokkaku_synth::{Motion, TakeSpec, generate};

/// The take as `kokkaku convert` hands it to the writers: cleaned, labelled, fitted.
fn fitted() -> (Recording, Labeling, Skeleton) {
    let mut s = TakeSpec::new(Motion::Kata, 901);
    s.frames = 4576;
    s.shuffle = true;
    let rec = generate(&s).recording;
    let mut take = clean(&rec, None, Handedness::Right);
    let outcome = label_clean(&mut take, &LabelOptions::default());
    let skeleton = estimate_skeleton(&take, &outcome.labeling).unwrap();
    (cleaned_recording(&take), outcome.labeling, skeleton)
}

/// This thread's CPU time so far (Linux `/proc/thread-self/schedstat`, nanoseconds on a
/// CPU), or `None` elsewhere: unlike the wall time, other processes' load barely moves it.
fn thread_cpu() -> Option<Duration> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = text.split_whitespace().next()?.parse().ok()?;
    Some(Duration::from_nanos(ns))
}

/// Best wall time and mean thread CPU time of `runs` calls of `f`. The mean, not the best:
/// the kernel brings a thread's CPU time up to date only at a tick or a context switch, so a
/// call of a few milliseconds often reads as none at all; over all the calls the ticks even
/// out.
fn best_of(runs: usize, mut f: impl FnMut()) -> (Duration, Option<Duration>) {
    let mut wall = Duration::MAX;
    let c0 = thread_cpu();
    for _ in 0..runs {
        let t = Instant::now();
        f();
        wall = wall.min(t.elapsed());
    }
    let cpu = match (c0, thread_cpu()) {
        (Some(a), Some(b)) => Some(b.saturating_sub(a) / runs.max(1) as u32),
        _ => None,
    };
    (wall, cpu)
}

/// As `kokkaku convert` on a collection does (`bulk::keep_freed_memory`): one large block
/// allocated and freed raises glibc's mmap threshold, so each output's buffer reuses freed
/// memory instead of faulting fresh pages in, as it does in the bulk run.
fn keep_freed_memory() {
    let block: Vec<u8> = Vec::with_capacity(31 << 20);
    drop(black_box(block));
}

fn bench(c: &mut Criterion) {
    let (rec, labeling, skeleton) = fitted();
    keep_freed_memory();
    let opts = BvhOptions {
        unit: BvhUnit::Centimetres,
        up: labeling.up,
        missing: kokkaku_export::MissingParts::Absent,
    };
    if std::env::var_os("KOKKAKU_BENCH_ONCE").is_some() {
        black_box(write_bvh(black_box(&rec), &skeleton, &opts));
        black_box(write_csv(black_box(&rec), &labeling, labeling.up));
        return;
    }
    if !std::env::args().any(|a| a == "--profile-time") {
        const RUNS: usize = 40;
        let bvh = best_of(RUNS, || {
            black_box(write_bvh(black_box(&rec), &skeleton, &opts));
        });
        let csv = best_of(RUNS / 4, || {
            black_box(write_csv(black_box(&rec), &labeling, labeling.up));
        });
        let ms = |d: Option<Duration>| d.map_or(f64::NAN, |d| d.as_secs_f64() * 1e3);
        println!(
            "write 15x4576: bvh {:.3} ms best wall, {:.3} ms mean thread CPU over {RUNS} runs ({} bytes); csv {:.3} ms best wall, {:.3} ms mean CPU over {} runs",
            ms(Some(bvh.0)),
            ms(bvh.1),
            write_bvh(&rec, &skeleton, &opts).len(),
            ms(Some(csv.0)),
            ms(csv.1),
            RUNS / 4,
        );
    }
    c.bench_function("write_bvh 15x4576", |b| {
        b.iter(|| write_bvh(black_box(&rec), &skeleton, &opts));
    });
    c.bench_function("write_csv 15x4576", |b| {
        b.iter(|| write_csv(black_box(&rec), &labeling, labeling.up));
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(Duration::from_secs(5));
    targets = bench
}
criterion_main!(benches);
