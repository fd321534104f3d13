//! No input panics the TRC reader, and memory stays bounded by the input size: random bytes,
//! mutated fixtures, and random takes that must round-trip through the writer.

use glam::DVec3;
use kokkaku_format_trc::TrcReader;
use kokkaku_model::{
    FormatReader, LengthUnit, ReadOptions, Recording, Sensor, SourceFrame, WriteOptions,
};
use kokkaku_readkit::contract::HeapBound;
use kokkaku_readkit::testing::{check_read, mutation, random_bytes};
use proptest::prelude::*;
use std::fmt::Write as _;

const REAL: &[u8] = include_bytes!("../../../fixtures/trc/ok/0001_spec_example.trc");
const CRLF: &[u8] = include_bytes!("../../../fixtures/trc/ok/0002_crlf_no_blank_line_cm.trc");

/// A read either fails cleanly or gives a recording whose samples are bounded by the input:
/// every sample needs at least three cells of a byte each.
fn check(bytes: &[u8], strict: bool) {
    let opts = ReadOptions {
        strict,
        ..ReadOptions::default()
    };
    let bound = HeapBound {
        per_input_byte: 64,
        slack: 4096,
    };
    check_read(&TrcReader, bytes, &opts, bound);
}

fn take(markers: usize, frames: usize, seed: u64) -> Recording {
    let mut rec = Recording::new(SourceFrame::canonical());
    rec.frame_rate = Some(120.0);
    let mut x = seed | 1;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x % 20_000) as f64 / 10_000.0 - 1.0
    };
    for m in 0..markers {
        let mut s = Sensor::new(format!("M{m}"), frames, false);
        for f in 0..frames {
            s.positions[f] = DVec3::new(next(), next() + 1.0, next());
            s.valid[f] = next() > -0.8;
            if !s.valid[f] {
                s.positions[f] = DVec3::ZERO;
            }
        }
        rec.sensors.push(s);
    }
    rec
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn random_bytes_never_panic(bytes in random_bytes(), strict in any::<bool>()) {
        check(&bytes, strict);
    }

    #[test]
    fn random_text_after_a_header_never_panics(tail in "[ \\t\\r\\n0-9a-zA-Z.#:+-]{0,600}", strict in any::<bool>()) {
        let mut bytes = b"PathFileType\t4\t(X/Y/Z)\tf.trc\nDataRate\tNumFrames\tNumMarkers\tUnits\n60\t3\t2\tmm\nFrame#\tTime\tA\t\t\tB\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n".to_vec();
        bytes.extend_from_slice(tail.as_bytes());
        check(&bytes, strict);
    }

    #[test]
    fn mutated_fixtures_never_panic(damage in mutation(), crlf in any::<bool>(), strict in any::<bool>()) {
        check(&damage.apply(if crlf { CRLF } else { REAL }), strict);
    }

    #[test]
    fn written_takes_read_back(markers in 1usize..8, frames in 0usize..30, seed in any::<u64>(), mm in any::<bool>()) {
        let rec = take(markers, frames, seed);
        let unit = if mm { LengthUnit::Millimetres } else { LengthUnit::Inches };
        let opts = WriteOptions { unit: Some(unit), params: [("precision".to_owned(), "7".to_owned())].into(), ..WriteOptions::default() };
        let bytes = TrcReader.write(&rec, &opts).unwrap();
        let back = TrcReader.read(&bytes, "rt", &ReadOptions { strict: true, ..ReadOptions::default() }).unwrap();
        prop_assert_eq!(back.sensors.len(), markers);
        prop_assert_eq!(back.frame_count(), frames);
        prop_assert_eq!(back.frame_rate, Some(120.0));
        for (a, b) in rec.sensors.iter().zip(&back.sensors) {
            prop_assert_eq!(&a.name, &b.name);
            prop_assert_eq!(&a.valid, &b.valid);
            for f in 0..frames {
                if a.valid[f] {
                    prop_assert!((a.positions[f] - b.positions[f]).length() < 1e-6);
                }
            }
        }
    }
}

#[test]
fn a_lying_frame_count_does_not_allocate_it() {
    let text = "PathFileType\t4\nDataRate\tNumFrames\tNumMarkers\tUnits\n60\t999999999\t1\tmm\nFrame#\tTime\tA\n\t\tX1\tY1\tZ1\n1\t0\t1\t2\t3\n";
    let rec = TrcReader
        .read(text.as_bytes(), "lie", &ReadOptions::default())
        .unwrap();
    assert_eq!(rec.frame_count(), 1);
    assert!(rec.heap_bytes() < 4096, "{}", rec.heap_bytes());
    assert!(
        rec.reader_notes[0].contains("NumFrames 999999999"),
        "{:?}",
        rec.reader_notes
    );
}

#[test]
fn many_names_with_few_rows_stay_small() {
    // A wide names line and many short rows: padding stops at the bytes read so far.
    let mut text = String::from("PathFileType\t4\nDataRate\n60\nFrame#\tTime");
    for i in 0..300 {
        let _ = write!(text, "\tM{i}\t\t");
    }
    text.push_str("\n\t");
    for i in 1..=300 {
        let _ = write!(text, "\tX{i}\tY{i}\tZ{i}");
    }
    text.push('\n');
    for f in 0..2000 {
        let _ = writeln!(text, "{f}\t0");
    }
    let err = TrcReader
        .read(text.as_bytes(), "wide", &ReadOptions::default())
        .unwrap_err();
    assert!(err.to_string().contains("expected 902 cells"), "{err}");
}
