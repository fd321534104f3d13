//! No input panics the Bird protocol reader, and memory stays bounded by the input size: random
//! bytes, mutated fixtures, and random takes that must round-trip through the writer.

use glam::DVec3;
use kokkaku_format_ascension_bird::AscensionBirdReader;
use kokkaku_model::{FormatReader, ReadOptions, Recording, WriteOptions};
use kokkaku_readkit::contract::HeapBound;
use kokkaku_readkit::testing::{check_read, mutation, random_bytes, random_take};
use proptest::prelude::*;

const FIXTURES: &[&[u8]] = &[
    include_bytes!("../../../fixtures/ascension-bird/ok/0002_group_position_quaternion.fob"),
    include_bytes!("../../../fixtures/ascension-bird/ok/0003_position_matrix_button_group.fob"),
    include_bytes!("../../../fixtures/ascension-bird/ok/0007_resync_damaged_record.fob"),
    include_bytes!("../../../fixtures/ascension-bird/ok/0001_spec_position_angles.fob"),
];

/// A read either fails cleanly or gives a recording that keeps the invariants and whose heap
/// use is bounded by a multiple of the input length (never by a declared count).
fn check(bytes: &[u8], strict: bool) {
    let opts = ReadOptions {
        strict,
        ..ReadOptions::default()
    };
    let bound = HeapBound {
        per_input_byte: 64,
        slack: 65_536,
    };
    check_read(&AscensionBirdReader, bytes, &opts, bound);
}

/// A take of `sensors` × `frames` with positions within a metre or so of the transmitter and
/// random orientations; names `1`, `2`, … as the dialect numbers them.
fn take(sensors: usize, frames: usize, seed: u64) -> Recording {
    let mut rec = random_take(
        sensors,
        frames,
        seed,
        |s| (s + 1).to_string(),
        DVec3::new(1.0, 0.9, 0.9),
        DVec3::new(0.0, 0.0, 0.1),
    );
    rec.frame_rate = Some(100.0);
    rec
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn random_bytes_never_panic(bytes in random_bytes(), strict in any::<bool>()) {
        check(&bytes, strict);
    }

    #[test]
    fn mutated_fixtures_never_panic(which in any::<prop::sample::Index>(), damage in mutation(), strict in any::<bool>()) {
        check(&damage.apply(FIXTURES[which.index(FIXTURES.len())]), strict);
    }

    #[test]
    fn written_takes_read_back(sensors in 1usize..6, frames in 1usize..30, seed in any::<u64>(), mode in prop::sample::select(vec!["position-angles", "position-matrix", "position-quaternion"])) {
        let rec = take(sensors, frames, seed);
        let wopts = WriteOptions {
            params: [("mode".to_owned(), mode.to_owned()), ("scale".to_owned(), "144".to_owned())].into(),
            ..WriteOptions::default()
        };
        let mut ropts = ReadOptions::default();
        ropts.params.insert("scale".into(), "144".into());
        let bytes = AscensionBirdReader.write(&rec, &wopts).unwrap();
        let back = AscensionBirdReader.read(&bytes, "rt", &ropts).unwrap();
        prop_assert_eq!(back.sensors.len(), sensors);
        prop_assert_eq!(back.frame_count(), frames);
        for (a, b) in rec.sensors.iter().zip(&back.sensors) {
            for f in 0..frames {
                let d = (a.positions[f] - b.positions[f]).length();
                prop_assert!(d < 1e-3, "position off by {} m", d);
                let (qa, qb) = (a.orientations.as_ref().unwrap()[f], b.orientations.as_ref().unwrap()[f]);
                prop_assert!(qa.dot(qb).abs() > 1.0 - 1e-5, "{} vs {}", qa, qb);
            }
        }
    }
}
