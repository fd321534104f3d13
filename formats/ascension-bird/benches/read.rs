//! Read speed on a full-length take: 5,000 frames × 15 sensors, written by this crate's own
//! writer from a simple synthetic recording (POSITION/QUATERNION, POSITION/ANGLES and
//! POSITION/MATRIX).
//!
//! Before measuring, the bench lets the allocator keep freed memory, as the CLI does before
//! bulk work (`kokkaku_readkit::testing::keep_freed_memory`, the CLI's own in its `bulk` module): glibc otherwise hands
//! the freed top of the heap back to the kernel after every read (its trim threshold follows
//! the largest block freed, here a 160 KB array), and each read then faults its 4 MB of output
//! in afresh, which is the kernel's page clearing, not the reader. The crate README gives
//! numbers both ways.

#![allow(missing_docs)] // criterion's macros generate undocumented items

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{DQuat, DVec3};
use kokkaku_format_ascension_bird::AscensionBirdReader;
use kokkaku_model::{FormatReader, ReadOptions, Recording, Sensor, SourceFrame, WriteOptions};
use kokkaku_readkit::testing::keep_freed_memory;

fn take() -> Recording {
    let mut rec = Recording::new(SourceFrame::canonical());
    for s in 0..15u32 {
        let k = f64::from(s);
        let mut sensor = Sensor::new(format!("{}", s + 1), 5000, true);
        for f in 0..5000 {
            let t = f as f64 / 100.0;
            sensor.positions[f] = DVec3::new(
                0.3 * (t + k).sin(),
                0.1 * k - 0.7,
                0.5 + 0.2 * (t * 0.7).cos(),
            );
            sensor.orientations.as_mut().expect("oriented")[f] =
                DQuat::from_rotation_y(t * 0.3 + k) * DQuat::from_rotation_x(0.2 * t.sin());
        }
        rec.sensors.push(sensor);
    }
    rec
}

fn bench(c: &mut Criterion) {
    keep_freed_memory();
    let rec = take();
    let mut group = c.benchmark_group("ascension-bird");
    for mode in ["position-quaternion", "position-angles", "position-matrix"] {
        let opts = WriteOptions {
            params: [("mode".to_owned(), mode.to_owned())].into(),
            ..WriteOptions::default()
        };
        let bytes = AscensionBirdReader.write(&rec, &opts).expect("writes");
        group.throughput(Throughput::Bytes(bytes.len() as u64));
        group.bench_function(format!("read {mode}"), |b| {
            b.iter(|| {
                AscensionBirdReader
                    .read(black_box(&bytes), "bench", &ReadOptions::default())
                    .expect("reads")
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
