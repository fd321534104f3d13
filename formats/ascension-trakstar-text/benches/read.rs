//! Read speed on a full-length take: 5,000 frames × 15 sensors, written by this crate's own
//! writer from a simple synthetic recording (4 decimals).

#![allow(missing_docs)] // criterion's macros generate undocumented items

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{DQuat, DVec3};
use kokkaku_format_ascension_trakstar_text::AscensionTrakstarTextReader;
use kokkaku_model::{FormatReader, ReadOptions, Recording, Sensor, SourceFrame, WriteOptions};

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
    let rec = take();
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
