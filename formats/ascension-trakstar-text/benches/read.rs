//! Read speed on a full-length take: 5,000 frames × 15 sensors, written by this crate's own
//! writer from a simple synthetic recording (4 decimals).

#![allow(missing_docs)] // criterion's macros generate undocumented items

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kokkaku_format_ascension_trakstar_text::AscensionTrakstarTextReader;
use kokkaku_model::{FormatReader, ReadOptions, WriteOptions};
use kokkaku_readkit::testing::{BenchMotion, motion_take};

fn bench(c: &mut Criterion) {
    let rec = motion_take(BenchMotion::Sway);
    let mut group = c.benchmark_group("ascension-trakstar-text");
    for precision in ["4", "6"] {
        let opts = WriteOptions {
            params: [("precision".to_owned(), precision.to_owned())].into(),
            ..WriteOptions::default()
        };
        let bytes = AscensionTrakstarTextReader
            .write(&rec, &opts)
            .expect("writes");
        group.throughput(Throughput::Bytes(bytes.len() as u64));
        group.bench_function(format!("read precision {precision}"), |b| {
            b.iter(|| {
                AscensionTrakstarTextReader
                    .read(black_box(&bytes), "bench", &ReadOptions::default())
                    .expect("reads")
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
