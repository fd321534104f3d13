//! No input panics the BVA reader, and memory stays bounded by the input size: random bytes,
//! mutated real files, and random well-formed takes that must round-trip.

use glam::{DQuat, DVec3};
use kokkaku_format_bva::BvaReader;
use kokkaku_model::{FormatReader, ReadOptions, Recording, Sensor, SourceFrame, WriteOptions};
use kokkaku_readkit::contract::HeapBound;
use kokkaku_readkit::testing::{check_read, mutation, random_bytes};
use proptest::prelude::*;

const REAL: &[u8] = include_bytes!("../../../fixtures/bva/ok/0003_spec_two_segments.bva");
const REAL_BIG: &[u8] =
    include_bytes!("../../../fixtures/bva/ok/0002_motionx_cmu_08_01_markers.vpm");

/// A read either fails cleanly or gives a recording whose samples are bounded by the input:
/// every frame needs at least one row of at least 2 bytes per number, so the heap use cannot
/// exceed a small multiple of the input length.
fn check(bytes: &[u8]) {
    let bound = HeapBound {
        per_input_byte: 64,
        slack: 4096,
    };
    check_read(&BvaReader, bytes, &ReadOptions::default(), bound);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn random_bytes_never_panic(bytes in random_bytes()) {
        check(&bytes);
    }

    #[test]
    fn random_text_after_a_header_never_panics(tail in "[ \\t\\r\\n0-9a-zA-Z.:+-]{0,400}") {
        let mut bytes = b"Segment:\tX\nFrames:\t3\nFrame Time:\t0.01\n".to_vec();
        bytes.extend_from_slice(tail.as_bytes());
        check(&bytes);
    }

    #[test]
    fn mutated_real_files_never_panic(damage in mutation(), big in any::<bool>()) {
        check(&damage.apply(if big { &REAL_BIG[..20_000] } else { REAL }));
    }

    #[test]
    fn written_takes_read_back(
        sensors in 1usize..6,
        frames in 1usize..20,
        seed in any::<u64>(),
        inches in any::<bool>(),
    ) {
        let mut rec = Recording::new(SourceFrame::canonical());
        rec.frame_rate = Some(60.0);
        let mut x = seed | 1;
        let mut next = move || { x ^= x << 13; x ^= x >> 7; x ^= x << 17; (x % 20_000) as f64 / 10_000.0 - 1.0 };
        for s in 0..sensors {
            let mut sensor = Sensor::new(format!("S{s}"), frames, true);
            for f in 0..frames {
                sensor.positions[f] = DVec3::new(next(), next() + 1.0, next());
                let axis = DVec3::new(next(), next(), next() + 0.01).normalize();
                sensor.orientations.as_mut().unwrap()[f] = DQuat::from_axis_angle(axis, next() * 3.0);
            }
            rec.sensors.push(sensor);
        }
        let unit = if inches { kokkaku_model::LengthUnit::Inches } else { kokkaku_model::LengthUnit::Metres };
        let opts = WriteOptions { unit: Some(unit), params: [("precision".to_owned(), "7".to_owned())].into(), ..WriteOptions::default() };
        let bytes = BvaReader.write(&rec, &opts).unwrap();
        let back = BvaReader.read(&bytes, "rt", &ReadOptions::default()).unwrap();
        prop_assert_eq!(back.sensors.len(), sensors);
        for (a, b) in rec.sensors.iter().zip(&back.sensors) {
            for f in 0..frames {
                prop_assert!((a.positions[f] - b.positions[f]).length() < 1e-6);
                let (qa, qb) = (a.orientations.as_ref().unwrap()[f], b.orientations.as_ref().unwrap()[f]);
                prop_assert!(qa.dot(qb).abs() > 1.0 - 1e-9);
            }
        }
    }
}

#[test]
fn a_lying_frame_count_does_not_allocate_it() {
    let text = "Segment:\tX\nFrames:\t9000000\nFrame Time:\t0.01\nXTRAN\tYTRAN\tZTRAN\nINCHES\tINCHES\tINCHES\n1 2 3\n";
    let err = BvaReader
        .read(text.as_bytes(), "lie", &ReadOptions::default())
        .unwrap_err();
    assert!(
        err.to_string()
            .contains("declares 9000000 frames but the data end after 1"),
        "{err}"
    );
}
