//! Read throughput on a full-length take: 5,000 frames × 15 sensors, written by this crate's
//! own writer from the test kit's synthetic recording (`cargo bench -p kokkaku-format-table`).

#![allow(missing_docs)] // criterion's macros generate undocumented items

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kokkaku_format_table::TableReader;
use kokkaku_model::{FormatReader, ReadOptions, WriteOptions};
use kokkaku_readkit::testing::bench_take;

fn read(c: &mut Criterion) {
    let bytes = TableReader
        .write(&bench_take(true), &WriteOptions::default())
        .expect("the writer takes a simple recording");
    let mut group = c.benchmark_group("table-read");
    group.throughput(Throughput::Bytes(bytes.len() as u64));
    group.sample_size(20);
    group.bench_function("5000x15", |b| {
        b.iter(|| {
            TableReader
                .read(
                    std::hint::black_box(&bytes),
                    "bench",
                    &ReadOptions::default(),
                )
                .expect("the bench take reads")
        });
    });
    group.finish();
}

criterion_group!(benches, read);
criterion_main!(benches);
