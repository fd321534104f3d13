//! Read throughput on a full-length take: 5,000 frames × 15 sensors, written by this crate's
//! own writer from a simple synthetic recording (`cargo bench -p kokkaku-format-bva`).

#![allow(missing_docs)] // criterion's macros generate undocumented items

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{DQuat, DVec3};
use kokkaku_format_bva::BvaReader;
use kokkaku_model::{FormatReader, ReadOptions, Recording, Sensor, SourceFrame, WriteOptions};

/// 15 sensors swinging on circles and turning, 5,000 frames at 120 Hz.
fn take() -> Recording {
    let frames = 5000;
    let mut rec = Recording::new(SourceFrame::canonical());
    rec.frame_rate = Some(120.0);
    for s in 0..15u32 {
        let mut sensor = Sensor::new(format!("S{}", s + 1), frames, true);
        for f in 0..frames {
            let t = f as f64 / 120.0 + f64::from(s);
            sensor.positions[f] =
                DVec3::new(0.3 * t.sin(), 1.0 + 0.05 * f64::from(s), 0.3 * t.cos());
            if let Some(o) = sensor.orientations.as_mut() {
                o[f] = DQuat::from_rotation_y(t) * DQuat::from_rotation_x(0.5 * t);
            }
        }
        rec.sensors.push(sensor);
    }
    rec
}

fn read(c: &mut Criterion) {
    let bytes = BvaReader
        .write(&take(), &WriteOptions::default())
        .expect("the writer takes a simple recording");
    let mut group = c.benchmark_group("bva-read");
    group.throughput(Throughput::Bytes(bytes.len() as u64));
    group.sample_size(20);
    group.bench_function("5000x15", |b| {
        b.iter(|| {
            BvaReader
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
