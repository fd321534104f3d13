//! No input panics the FASTRAK IEEE binary reader and memory stays bounded by the input size:
//! random bytes, mutated fixtures, and random takes that must round-trip through the writer.

use glam::DVec3;
use kokkaku_format_polhemus_fastrak_binary::PolhemusFastrakBinaryReader;
use kokkaku_model::{FormatReader, ReadOptions, Recording, WriteOptions};
use kokkaku_readkit::contract::HeapBound;
use kokkaku_readkit::testing::{check_read, mutation, random_bytes, random_take};
use proptest::prelude::*;

const REAL: &[u8] =
    include_bytes!("../../../fixtures/polhemus-fastrak-binary/ok/0002_two_stations_2_4_1.bin");

/// A read either fails cleanly or gives a recording within the invariants whose samples are
/// bounded by the input: every record is at least a few bytes, and a record can add at most
/// one frame to each of (at most 16) stations.
fn check(bytes: &[u8], strict: bool) {
    let opts = ReadOptions {
        strict,
        ..ReadOptions::default()
    };
    let bound = HeapBound {
        per_input_byte: 128,
        slack: 65_536,
    };
    check_read(&PolhemusFastrakBinaryReader, bytes, &opts, bound);
}

/// A random take with `sensors` × `frames` samples around a body-sized volume.
fn take(sensors: usize, frames: usize, seed: u64) -> Recording {
    random_take(
        sensors,
        frames,
        seed,
        |s| format!("S{s}"),
        DVec3::new(0.6, 0.9, 0.6),
        DVec3::ZERO,
    )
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
    fn random_bytes_never_panic(bytes in random_bytes(), strict in any::<bool>()) {
        check(&bytes, strict);
    }

    #[test]
    fn mutated_fixtures_never_panic(damage in mutation(), strict in any::<bool>()) {
        check(&damage.apply(REAL), strict);
    }

    #[test]
    fn written_takes_read_back(sensors in 1usize..16, frames in 1usize..20, seed in any::<u64>()) {
        let rec = take(sensors, frames, seed);
        let bytes = PolhemusFastrakBinaryReader.write(&rec, &write_opts()).unwrap();
        let back = PolhemusFastrakBinaryReader.read(&bytes, "rt", &read_opts()).unwrap();
        prop_assert_eq!(back.sensors.len(), sensors);
        prop_assert_eq!(back.frame_count(), frames);
        for (a, b) in rec.sensors.iter().zip(&back.sensors) {
            for f in 0..frames {
                prop_assert!(b.valid[f]);
                prop_assert!((a.positions[f] - b.positions[f]).length() < 1e-5, "{} vs {}", a.positions[f], b.positions[f]);
                let (qa, qb) = (a.orientations.as_ref().unwrap()[f], b.orientations.as_ref().unwrap()[f]);
                prop_assert!(qa.dot(qb).abs() > 1.0 - 1e-9, "{} vs {}", qa, qb);
            }
        }
    }
}

/// A scene take damaged as an archive damages it: a zeroed stretch at the start, among the
/// first records, in the middle, at the end, or deleted (the stream shifts). Read without
/// the list: the layout is found from the undamaged records, the take keeps every frame but
/// the damaged ones' samples, and the note names the skipped bytes; strict mode fails with
/// the byte offset of the first fault.
#[test]
fn damage_anywhere_costs_only_the_damaged_records() {
    let scene = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/scenes/polhemus-fastrak-binary/kata_n15_shuffled_z-down_in.bin"
    ))
    .unwrap();
    let clean = PolhemusFastrakBinaryReader
        .read(&scene, "clean", &ReadOptions::default())
        .unwrap();
    let samples = |r: &Recording| -> usize {
        r.sensors
            .iter()
            .map(|s| s.valid.iter().filter(|v| **v).count())
            .sum()
    };
    let n = scene.len();
    for (what, from, to, delete) in [
        ("front", 0, 40, false),
        ("first records", 100, 140, false),
        ("middle", n / 2, n / 2 + 40, false),
        ("end", n - 60, n - 20, false),
        ("deleted", 100, 140, true),
    ] {
        let mut bytes = scene.clone();
        if delete {
            bytes.drain(from..to);
        } else {
            bytes[from..to].fill(0);
        }
        let rec = PolhemusFastrakBinaryReader
            .read(&bytes, what, &ReadOptions::default())
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        assert_eq!(rec.sensors.len(), clean.sensors.len(), "{what}");
        assert_eq!(rec.frame_count(), clean.frame_count(), "{what}");
        // 40 bytes touch at most three 29-byte records.
        let lost = samples(&clean) - samples(&rec);
        assert!((1..=3).contains(&lost), "{what}: {lost} samples lost");
        let note = rec
            .reader_notes
            .iter()
            .find(|n| n.starts_with("resynchronised"))
            .unwrap_or_else(|| panic!("{what}: no resync note in {:?}", rec.reader_notes));
        assert!(note.contains("(bytes "), "{what}: {note}");
        let strict = ReadOptions {
            strict: true,
            ..ReadOptions::default()
        };
        let err = PolhemusFastrakBinaryReader
            .read(&bytes, what, &strict)
            .unwrap_err()
            .to_string();
        assert!(err.contains("byte "), "{what}: {err}");
    }
}
