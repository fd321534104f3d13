//! Read speed of the FASTRAK IEEE binary reader on a full-length take (5,000 frames × 15 sensors)
//! written by its own writer: `cargo bench -p kokkaku-format-polhemus-fastrak-binary`.
//!
//! Two measurements of the same read, in this order:
//!
//! - `polhemus-fastrak-binary_5000x15`: as a one-off program sees it. Each read's 4.4 MB recording
//!   is freed, glibc returns it to the kernel, and the next read faults every page of its output in
//!   again.
//! - `polhemus-fastrak-binary_5000x15_kept`: after `kokkaku_readkit::testing::keep_freed_memory`,
//!   the trick `kokkaku convert` plays before bulk work: freed memory stays in the process and the
//!   reads reuse it. This is the reader's own cost. It changes the allocator for the rest of this
//!   process, hence it runs second.

#![allow(
    missing_docs,
    reason = "criterion_group! generates an undocumented function"
)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kokkaku_format_polhemus_fastrak_binary::PolhemusFastrakBinaryReader;
use kokkaku_model::{FormatReader, ReadOptions, WriteOptions};
use kokkaku_readkit::testing::{BenchMotion, keep_freed_memory, motion_take};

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
    let bytes = PolhemusFastrakBinaryReader
        .write(&motion_take(BenchMotion::Circle), &write_opts())
        .expect("the writer writes the take");
    let opts = read_opts();
    let mut group = c.benchmark_group("read");
    group.throughput(Throughput::Bytes(bytes.len() as u64));
    group.sample_size(20);
    group.bench_function("polhemus-fastrak-binary_5000x15", |b| {
        b.iter(|| {
            PolhemusFastrakBinaryReader
                .read(std::hint::black_box(&bytes), "bench", &opts)
                .expect("the take reads")
        });
    });
    keep_freed_memory();
    group.bench_function("polhemus-fastrak-binary_5000x15_kept", |b| {
        b.iter(|| {
            PolhemusFastrakBinaryReader
                .read(std::hint::black_box(&bytes), "bench", &opts)
                .expect("the take reads")
        });
    });
    group.finish();
}

criterion_group!(benches, read);
criterion_main!(benches);
