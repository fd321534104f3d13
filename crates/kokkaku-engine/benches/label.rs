//! Labelling a 15-sensor, 4,576-frame take (the paper's largest data set's shape): the target
//! is under 1 ms on one core. `cargo bench -p kokkaku-engine --bench label`.
#![allow(missing_docs, clippy::unwrap_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use kokkaku_engine::{LabelOptions, Method, label};
use kokkaku_synth::{Motion, TakeSpec, generate};

fn take() -> kokkaku_model::Recording {
    let mut s = TakeSpec::new(Motion::Kata, 901);
    s.frames = 4576;
    s.shuffle = true;
    generate(&s).recording
}

fn bench(c: &mut Criterion) {
    let rec = take();
    let robust = LabelOptions::default();
    let paper = LabelOptions {
        method: Method::Paper,
        ..LabelOptions::default()
    };
    c.bench_function("label robust 15x4576", |b| {
        b.iter(|| label(&rec, &robust).unwrap());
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
