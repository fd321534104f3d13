//! Labelling a 15-sensor, 4,576-frame take (the paper's largest data set's shape): the target
//! is under 1 ms on one core. `cargo bench -p kokkaku-engine --bench label`.
//!
//! Before criterion runs, a best-of-N and median in-process timing is printed for the whole
//! call and for its two halves (cleaning, then labelling the cleaned take): the best of many
//! runs is the number least disturbed by the other processes of a shared machine. Under
//! `--profile-time` (e.g. `perf record … --bench --profile-time 8 "label robust"`) it is
//! skipped. Three takes of the bulk collection (`cargo xtask bench bulk`: 15, 13 and 11
//! sensors, missing segments, 3,000–4,600 frames) are timed beside it, as their labelling
//! costs more than the bench take's.
//!
//! `KOKKAKU_LABEL_ONCE=bench` (or `bulk0`, `bulk1`, `bulk2`) labels that one take once and
//! exits, for instruction counts that other processes cannot disturb:
//! `KOKKAKU_LABEL_ONCE=bench valgrind --tool=callgrind --toggle-collect='kokkaku_engine::label'
//! target/release/deps/label-…`.
// The bench prints its in-process numbers: that is its output.
#![allow(missing_docs, clippy::unwrap_used, clippy::print_stdout)]

#[path = "../examples/support/bulk_spec.rs"]
mod bulk_spec;

use std::hint::black_box;
use std::time::{Duration, Instant};

use bulk_spec::bulk_take;
use criterion::{Criterion, criterion_group};
use kokkaku_engine::{Handedness, LabelOptions, Method, clean, label, label_clean};
use kokkaku_synth::{Motion, TakeSpec, generate};

fn take() -> kokkaku_model::Recording {
    let mut s = TakeSpec::new(Motion::Kata, 901);
    s.frames = 4576;
    s.shuffle = true;
    generate(&s).recording
}

/// Best and median wall time of `runs` calls of `f`: the best is the run least disturbed by
/// the machine's other work, the median what a run typically takes (criterion's mean lies
/// between them and above, with the slow outliers in it).
fn best_of(runs: usize, mut f: impl FnMut()) -> (Duration, Duration) {
    let mut times: Vec<Duration> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .collect();
    times.sort_unstable();
    (
        times.first().copied().unwrap_or_default(),
        times.get(runs / 2).copied().unwrap_or_default(),
    )
}

fn in_process(rec: &kokkaku_model::Recording, opts: &LabelOptions) {
    const RUNS: usize = 200;
    let total = best_of(RUNS, || {
        black_box(label(black_box(rec), opts).unwrap());
    });
    let cleaning = best_of(RUNS, || {
        black_box(clean(black_box(rec), None, Handedness::Right));
    });
    // A fresh copy of the cleaned take each run, made beforehand: labelling keeps what it
    // computed of it (the floor spreads), which a second labelling of one copy would not
    // pay for.
    let take = clean(rec, None, Handedness::Right);
    let mut copies: Vec<_> = (0..RUNS).map(|_| take.clone()).collect();
    let labelling = best_of(RUNS, || {
        let mut copy = copies.pop().unwrap();
        black_box(label_clean(black_box(&mut copy), opts));
    });
    // `label` tests the samples' invariants as cleaning reads them; the check on its own is
    // what a caller of `clean` alone pays for it.
    let checking = best_of(RUNS, || {
        black_box(black_box(rec).check_invariants().is_ok());
    });
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    println!(
        "label {} 15x4576, best / median of {RUNS}: total {:.3} / {:.3} ms (clean {:.3} / {:.3} ms, label_clean {:.3} / {:.3} ms; check_invariants alone {:.3} ms, in clean within label)",
        opts.method.name(),
        ms(total.0),
        ms(total.1),
        ms(cleaning.0),
        ms(cleaning.1),
        ms(labelling.0),
        ms(labelling.1),
        ms(checking.0),
    );
}

/// Best-of-N totals of three bulk takes.
fn in_process_bulk(opts: &LabelOptions) {
    const RUNS: usize = 50;
    for i in 0..3 {
        let rec = bulk_take(i);
        let (total, _) = best_of(RUNS, || {
            black_box(label(black_box(&rec), opts).unwrap());
        });
        println!(
            "label {} bulk take {i} ({}x{}), best of {RUNS}: total {:.3} ms",
            opts.method.name(),
            rec.sensors.len(),
            rec.sensors.first().map_or(0, kokkaku_model::Sensor::frames),
            total.as_secs_f64() * 1e3,
        );
    }
}

fn bench(c: &mut Criterion) {
    let rec = take();
    let robust = LabelOptions::default();
    let paper = LabelOptions {
        method: Method::Paper,
        ..LabelOptions::default()
    };
    // Under a profiler (`--profile-time`) only the criterion loop runs, so the profile is
    // of the benchmark asked for alone.
    if !std::env::args().any(|a| a == "--profile-time") {
        in_process(&rec, &robust);
        in_process(&rec, &paper);
        in_process_bulk(&robust);
    }
    c.bench_function("label robust 15x4576", |b| {
        b.iter(|| label(&rec, &robust).unwrap());
    });
    c.bench_function("clean 15x4576", |b| {
        b.iter(|| clean(&rec, None, Handedness::Right));
    });
    c.bench_function("label paper 15x4576", |b| {
        b.iter(|| label(&rec, &paper).unwrap());
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}

fn main() {
    // One labelling and out, for an instruction count of exactly that call.
    if let Ok(which) = std::env::var("KOKKAKU_LABEL_ONCE") {
        let rec = match which.strip_prefix("bulk") {
            Some(i) => bulk_take(i.parse().unwrap()),
            None => take(),
        };
        let o = label(&rec, &LabelOptions::default()).unwrap();
        println!("{} labelled", o.labeling.sensors.len());
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
