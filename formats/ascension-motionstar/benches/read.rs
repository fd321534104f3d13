//! Read speed on a full-length take: 5,000 frames × 15 sensors, written by this crate's own
//! writer from `kokkaku_readkit::testing::motion_take(BenchMotion::Sway)`
//! (POSITION/QUATERNION, POSITION/ANGLES and POSITION/MATRIX).
//!
//! Before measuring, the bench lets the allocator keep freed memory, as the CLI does before
//! bulk work (`kokkaku_readkit::testing::keep_freed_memory`, the CLI's own in its `bulk`
//! module): glibc otherwise hands the freed top of the heap back to the kernel after every
//! read (its trim threshold follows the largest block freed, here a 160 KB array), and each
//! read then faults its 4 MB of output in afresh, which is the kernel's page clearing, not the
//! reader. The crate README gives numbers both ways.

#![allow(missing_docs)] // criterion's macros generate undocumented items

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kokkaku_format_ascension_motionstar::AscensionMotionstarReader;
use kokkaku_model::{FormatReader, ReadOptions, WriteOptions};
use kokkaku_readkit::testing::{BenchMotion, keep_freed_memory, motion_take};

fn bench(c: &mut Criterion) {
    keep_freed_memory();
    let rec = motion_take(BenchMotion::Sway);
    let mut group = c.benchmark_group("ascension-motionstar");
    for mode in ["position-quaternion", "position-angles", "position-matrix"] {
        let opts = WriteOptions {
            params: [("mode".to_owned(), mode.to_owned())].into(),
            ..WriteOptions::default()
        };
        let bytes = AscensionMotionstarReader
            .write(&rec, &opts)
            .expect("writes");
        group.throughput(Throughput::Bytes(bytes.len() as u64));
        group.bench_function(format!("read {mode}"), |b| {
            b.iter(|| {
                AscensionMotionstarReader
                    .read(black_box(&bytes), "bench", &ReadOptions::default())
                    .expect("reads")
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
