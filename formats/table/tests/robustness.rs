//! No input panics the table reader, and memory stays bounded by the input size: random bytes,
//! mutated fixtures, random dialects, and random takes that must round-trip.

use glam::{DQuat, DVec3};
use kokkaku_format_table::TableReader;
use kokkaku_model::{
    FormatReader, LengthUnit, ReadOptions, Recording, Sensor, SourceFrame, WriteOptions,
};
use kokkaku_readkit::contract::HeapBound;
use kokkaku_readkit::testing::{check_read, mutation, random_bytes};
use proptest::prelude::*;
use std::fmt::Write as _;

const WIDE: &[u8] =
    include_bytes!("../../../fixtures/table/ok/0003_liberty_lab_log_duplicates.csv");
const LONG: &[u8] =
    include_bytes!("../../../fixtures/table/ok/0004_long_frame_sensor_quaternions.csv");
const DIALECT: &str =
    include_str!("../../../fixtures/table/dialects/0008_dialect_heading_pitch_bank.yaml");

/// A read either fails cleanly or gives a recording bounded by the input size.
fn check(bytes: &[u8], opts: &ReadOptions) {
    let bound = HeapBound {
        per_input_byte: 128,
        slack: 1 << 18,
    };
    check_read(&TableReader, bytes, opts, bound);
}

fn lenient_or_strict(strict: bool) -> ReadOptions {
    ReadOptions {
        strict,
        ..ReadOptions::default()
    }
}

fn take(sensors: usize, frames: usize, seed: u64, oriented: bool) -> Recording {
    let mut rec = Recording::new(SourceFrame::canonical());
    rec.frame_rate = Some(240.0);
    let mut x = seed | 1;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x % 20_000) as f64 / 10_000.0 - 1.0
    };
    for s in 0..sensors {
        let mut sensor = Sensor::new(format!("S{s}"), frames, oriented);
        for f in 0..frames {
            sensor.positions[f] = DVec3::new(next(), next() + 1.0, next());
            if let Some(o) = sensor.orientations.as_mut() {
                let axis = DVec3::new(next(), next(), next() + 0.01).normalize();
                o[f] = DQuat::from_axis_angle(axis, next() * 3.0);
            }
            sensor.valid[f] = next() > -0.9;
        }
        rec.sensors.push(sensor);
    }
    rec
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn random_bytes_never_panic(bytes in random_bytes(), strict in any::<bool>()) {
        check(&bytes, &lenient_or_strict(strict));
    }

    #[test]
    fn random_rows_after_a_header_never_panic(
        tail in "[ ,;\\t\\r\\n0-9a-z.\"#+-]{0,600}",
        long in any::<bool>(),
        strict in any::<bool>(),
    ) {
        let mut bytes = if long { b"frame,sensor,x,y,z,qw,qx,qy,qz\n".to_vec() } else { b"t,S1_x,S1_y,S1_z,S2_x,S2_y,S2_z,S2_az,S2_el,S2_ro\n".to_vec() };
        bytes.extend_from_slice(tail.as_bytes());
        check(&bytes, &lenient_or_strict(strict));
    }

    #[test]
    fn mutated_fixtures_never_panic(damage in mutation(), long in any::<bool>(), strict in any::<bool>()) {
        check(&damage.apply(if long { LONG } else { WIDE }), &lenient_or_strict(strict));
    }

    #[test]
    fn mutated_dialects_never_panic(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), "[ :#\"'a-z0-9.\\n]"), 1..8),
    ) {
        let mut yaml = DIALECT.to_owned();
        for (at, s) in &edits {
            let mut i = at.index(yaml.len());
            while !yaml.is_char_boundary(i) {
                i -= 1;
            }
            yaml.insert_str(i, s);
        }
        let opts = ReadOptions { params: [("dialect".to_owned(), yaml)].into(), ..ReadOptions::default() };
        check(include_bytes!("../../../fixtures/table/ok/0008_dialect_heading_pitch_bank.csv"), &opts);
    }

    #[test]
    fn written_takes_read_back(
        sensors in 1usize..6,
        frames in 0usize..25,
        seed in any::<u64>(),
        oriented in any::<bool>(),
        inches in any::<bool>(),
    ) {
        let rec = take(sensors, frames, seed, oriented);
        let unit = if inches { LengthUnit::Inches } else { LengthUnit::Metres };
        let opts = WriteOptions { unit: Some(unit), params: [("precision".to_owned(), "8".to_owned())].into(), ..WriteOptions::default() };
        let bytes = TableReader.write(&rec, &opts).unwrap();
        let back = TableReader.read(&bytes, "rt", &lenient_or_strict(true)).unwrap();
        prop_assert_eq!(back.sensors.len(), sensors);
        prop_assert_eq!(back.frame_count(), frames);
        prop_assert_eq!(back.source.unit, unit);
        for (a, b) in rec.sensors.iter().zip(&back.sensors) {
            prop_assert_eq!(&a.name, &b.name);
            prop_assert_eq!(&a.valid, &b.valid);
            for f in 0..frames {
                prop_assert!((a.positions[f] - b.positions[f]).length() < 1e-6);
                if let (Some(qa), Some(qb)) = (&a.orientations, &b.orientations) {
                    prop_assert!(qa[f].dot(qb[f]).abs() > 1.0 - 1e-9);
                }
            }
            prop_assert_eq!(a.orientations.is_some(), b.orientations.is_some());
        }
    }
}

#[test]
fn a_sparse_long_table_is_refused_not_allocated() {
    // Many sensors once, then many frames of one sensor: frames × sensors would dwarf the rows.
    let mut text = String::from("frame,sensor,x,y,z\n");
    for s in 0..1000 {
        let _ = writeln!(text, "0,{s},1,2,3");
    }
    for f in 1..3000 {
        let _ = writeln!(text, "{f},0,1,2,3");
    }
    let err = TableReader
        .read(text.as_bytes(), "sparse", &ReadOptions::default())
        .unwrap_err();
    assert!(err.to_string().contains("too sparse"), "{err}");
}
