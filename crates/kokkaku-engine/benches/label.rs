//! Labelling a 15-sensor, 4,576-frame take (the paper's largest data set's shape): the target
//! is under 1 ms on one core. `cargo bench -p kokkaku-engine --bench label`.
//!
//! Before criterion runs, a best-of-N in-process timing is printed for the whole call and for
//! its two halves (cleaning, then labelling the cleaned take): the best of many runs is the
//! number least disturbed by the other processes of a shared machine. Under `--profile-time`
//! (e.g. `perf record … --bench --profile-time 8 "label robust"`) it is skipped.
// The bench prints its in-process numbers: that is its output.
#![allow(missing_docs, clippy::unwrap_used, clippy::print_stdout)]

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use kokkaku_engine::{Handedness, LabelOptions, Method, clean, label, label_clean};
use kokkaku_synth::{Motion, TakeSpec, generate};

fn take() -> kokkaku_model::Recording {
    let mut s = TakeSpec::new(Motion::Kata, 901);
    s.frames = 4576;
    s.shuffle = true;
    generate(&s).recording
}

/// Best wall time of `runs` calls of `f`.
fn best_of(runs: usize, mut f: impl FnMut()) -> Duration {
    (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .min()
        .unwrap_or_default()
}

fn in_process(rec: &kokkaku_model::Recording, opts: &LabelOptions) {
    const RUNS: usize = 200;
    let total = best_of(RUNS, || {
        black_box(label(black_box(rec), opts).unwrap());
    });
    let cleaning = best_of(RUNS, || {
        black_box(clean(black_box(rec), None, Handedness::Right));
    });
    let mut take = clean(rec, None, Handedness::Right);
    let labelling = best_of(RUNS, || {
        black_box(label_clean(black_box(&mut take), opts));
    });
    // `label` checks the recording's invariants before cleaning.
    let checking = best_of(RUNS, || {
        black_box(black_box(rec).check_invariants().is_ok());
    });
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    println!(
        "label {} 15x4576, best of {RUNS}: total {:.3} ms (invariants {:.3} ms, clean {:.3} ms, label_clean {:.3} ms)",
        opts.method.name(),
        ms(total),
        ms(checking),
        ms(cleaning),
        ms(labelling),
    );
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
criterion_main!(benches);
