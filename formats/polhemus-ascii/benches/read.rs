//! Read speed of the FASTRAK / ISOTRAK ASCII reader on a full-length take (5,000 frames × 15 sensors)
//! written by its own writer: `cargo bench -p kokkaku-format-polhemus-ascii`.

#![allow(
    missing_docs,
    reason = "criterion_group! generates an undocumented function"
)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kokkaku_format_polhemus_ascii::PolhemusAsciiReader;
use kokkaku_model::{FormatReader, ReadOptions, WriteOptions};
use kokkaku_readkit::testing::{BenchMotion, motion_take};

fn write_opts() -> WriteOptions {
    WriteOptions {
        params: [("list".to_owned(), "2,11,1".to_owned())].into(),
        ..WriteOptions::default()
    }
}

fn read_opts() -> ReadOptions {
    ReadOptions {
        params: [("units".to_owned(), "in".to_owned())].into(),
        ..ReadOptions::default()
    }
}

fn read(c: &mut Criterion) {
    let bytes = PolhemusAsciiReader
        .write(&motion_take(BenchMotion::Circle), &write_opts())
        .expect("the writer writes the take");
    let opts = read_opts();
    let mut group = c.benchmark_group("read");
    group.throughput(Throughput::Bytes(bytes.len() as u64));
    group.sample_size(20);
    group.bench_function("polhemus-ascii_5000x15", |b| {
        b.iter(|| {
            PolhemusAsciiReader
                .read(std::hint::black_box(&bytes), "bench", &opts)
                .expect("the take reads")
        });
    });
    group.finish();
}

criterion_group!(benches, read);
criterion_main!(benches);
