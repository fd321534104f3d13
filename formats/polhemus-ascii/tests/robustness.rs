//! No input panics the FASTRAK / ISOTRAK ASCII reader and memory stays bounded by the input size:
//! random bytes, mutated fixtures, and random takes that must round-trip through the writer.

use glam::{DQuat, DVec3};
use kokkaku_format_polhemus_ascii::PolhemusAsciiReader;
use kokkaku_model::{FormatReader, ReadOptions, Recording, Sensor, SourceFrame, WriteOptions};
use proptest::prelude::*;

const REAL: &[u8] = include_bytes!(
    "../../../fixtures/polhemus-ascii/ok/0002_cybergarage_list_2_0_4_1_touching.txt"
);

/// A read either fails cleanly or gives a recording within the invariants whose samples are
/// bounded by the input: every record is at least a few bytes, and a record can add at most
/// one frame to each of (at most 16) stations.
fn check(bytes: &[u8], strict: bool) {
    let opts = ReadOptions {
        strict,
        ..ReadOptions::default()
    };
    match PolhemusAsciiReader.read(bytes, "fuzz", &opts) {
        Ok(rec) => {
            assert!(
                rec.check_invariants().is_ok(),
                "{:?}",
                rec.check_invariants()
            );
            assert!(
                rec.heap_bytes() <= 128 * bytes.len() + 65_536,
                "{} bytes from {}",
                rec.heap_bytes(),
                bytes.len()
            );
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}

/// A random take with `sensors` × `frames` samples around a body-sized volume.
fn take(sensors: usize, frames: usize, seed: u64) -> Recording {
    let mut rec = Recording::new(SourceFrame::canonical());
    let mut x = seed | 1;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x % 20_000) as f64 / 10_000.0 - 1.0
    };
    for s in 0..sensors {
        let mut sensor = Sensor::new(format!("S{s}"), frames, true);
        for f in 0..frames {
            sensor.positions[f] = DVec3::new(next() * 0.6, next() * 0.9, next() * 0.6);
            let axis = DVec3::new(next(), next(), next() + 0.01).normalize();
            sensor.orientations.as_mut().expect("oriented")[f] =
                DQuat::from_axis_angle(axis, next() * 3.0);
        }
        rec.sensors.push(sensor);
    }
    rec
}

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

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..2048), strict in any::<bool>()) {
        check(&bytes, strict);
    }

    #[test]
    fn mutated_fixtures_never_panic(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..16),
        cut in any::<prop::sample::Index>(),
        strict in any::<bool>(),
    ) {
        let mut bytes = REAL.to_vec();
        for (at, b) in &edits {
            let i = at.index(bytes.len());
            bytes[i] = *b;
        }
        let keep = cut.index(bytes.len() + 1);
        bytes.truncate(keep.max(bytes.len() / 2));
        check(&bytes, strict);
    }

    #[test]
    fn written_takes_read_back(sensors in 1usize..16, frames in 1usize..20, seed in any::<u64>()) {
        let rec = take(sensors, frames, seed);
        let bytes = PolhemusAsciiReader.write(&rec, &write_opts()).unwrap();
        let back = PolhemusAsciiReader.read(&bytes, "rt", &read_opts()).unwrap();
        prop_assert_eq!(back.sensors.len(), sensors);
        prop_assert_eq!(back.frame_count(), frames);
        for (a, b) in rec.sensors.iter().zip(&back.sensors) {
            for f in 0..frames {
                prop_assert!(b.valid[f]);
                prop_assert!((a.positions[f] - b.positions[f]).length() < 1e-3, "{} vs {}", a.positions[f], b.positions[f]);
                let (qa, qb) = (a.orientations.as_ref().unwrap()[f], b.orientations.as_ref().unwrap()[f]);
                prop_assert!(qa.dot(qb).abs() > 1.0 - 1e-6, "{} vs {}", qa, qb);
            }
        }
    }
}
