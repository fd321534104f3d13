//! No input panics the BirdNet packet reader, and memory stays bounded by the input size: random
//! bytes, mutated fixtures, and random takes that must round-trip through the writer.

use glam::DVec3;
use kokkaku_format_ascension_motionstar::AscensionMotionstarReader;
use kokkaku_model::{FormatReader, ReadOptions, Recording, WriteOptions};
use kokkaku_readkit::contract::HeapBound;
use kokkaku_readkit::testing::{check_read, mutation, random_bytes, random_take};
use proptest::prelude::*;

const FIXTURES: &[&[u8]] = &[
    include_bytes!("../../../fixtures/ascension-motionstar/ok/0001_four_birds_position_angles.msr"),
    include_bytes!(
        "../../../fixtures/ascension-motionstar/ok/0002_count_high_position_quaternion_buttons.msr"
    ),
    include_bytes!(
        "../../../fixtures/ascension-motionstar/ok/0003_commands_dropout_missing_bird.msr"
    ),
    include_bytes!("../../../fixtures/ascension-motionstar/ok/0004_resync_damaged_packet.msr"),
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
    check_read(&AscensionMotionstarReader, bytes, &opts, bound);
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
    fn written_takes_read_back(sensors in 1usize..6, frames in 1usize..30, seed in any::<u64>(), mode in prop::sample::select(vec!["position-angles", "position-matrix", "position-quaternion"]), count_high in any::<bool>()) {
        let rec = take(sensors, frames, seed);
        let nibbles = if count_high { "count-high" } else { "format-high" };
        let wopts = WriteOptions {
            params: [
                ("mode".to_owned(), mode.to_owned()),
                ("scale".to_owned(), "144".to_owned()),
                ("nibbles".to_owned(), nibbles.to_owned()),
            ]
            .into(),
            ..WriteOptions::default()
        };
        let mut ropts = ReadOptions::default();
        ropts.params.insert("scale".into(), "144".into());
        let bytes = AscensionMotionstarReader.write(&rec, &wopts).unwrap();
        let back = AscensionMotionstarReader.read(&bytes, "rt", &ropts).unwrap();
        prop_assert_eq!(back.sensors.len(), sensors);
        prop_assert_eq!(back.frame_count(), frames);
        for (a, b) in rec.sensors.iter().zip(&back.sensors) {
            for f in 0..frames {
                let d = (a.positions[f] - b.positions[f]).length();
                prop_assert!(d < 2e-4, "position off by {} m", d);
                let (qa, qb) = (a.orientations.as_ref().unwrap()[f], b.orientations.as_ref().unwrap()[f]);
                prop_assert!(qa.dot(qb).abs() > 1.0 - 1e-6, "{} vs {}", qa, qb);
            }
        }
    }
}
