//! Every BirdNet fixture: `ok/` files read and their summaries are pinned; `err/` files fail
//! and their rendered diagnostics are pinned (file, byte offset, what was expected).
//!
//! Reader options come from the file name: the dot-separated words between the stem and the
//! ending are `strict` or `key=value` (`0004_damaged_packet.strict.msr`).

use kokkaku_format_ascension_motionstar::AscensionMotionstarReader;
use kokkaku_model::{FormatReader, ReadOptions, WriteOptions};
use kokkaku_readkit::testing::{
    fixture_options, read_ok_fixture, render_err_fixture, snapshot_settings,
};

#[test]
fn ok_fixtures_read() {
    insta::glob!("../../../fixtures/ascension-motionstar", "ok/*", |path| {
        let rec = read_ok_fixture(&AscensionMotionstarReader, path, &fixture_options(path));
        snapshot_settings(path)
            .bind(|| insta::assert_yaml_snapshot!((rec.summary(), &rec.metadata)));
    });
}

#[test]
fn ok_fixtures_round_trip_through_the_writer() {
    insta::glob!("../../../fixtures/ascension-motionstar", "ok/*", |path| {
        let bytes = std::fs::read(path).unwrap();
        let rec = AscensionMotionstarReader
            .read(&bytes, "a", &fixture_options(path))
            .unwrap();
        let mode = rec.metadata["formats"]
            .split(", ")
            .find(|f| *f != "none")
            .unwrap()
            .to_owned();
        let scale = rec.metadata["full_scale_in"].clone();
        let nibbles = rec.metadata["nibble_order"].replace(' ', "-");
        let wopts = WriteOptions {
            params: [
                ("mode".to_owned(), mode),
                ("scale".to_owned(), scale.clone()),
                ("nibbles".to_owned(), nibbles),
            ]
            .into(),
            ..WriteOptions::default()
        };
        let written = AscensionMotionstarReader.write(&rec, &wopts).unwrap();
        let mut ropts = ReadOptions::default();
        ropts.params.insert("scale".into(), scale);
        let back = AscensionMotionstarReader
            .read(&written, "b", &ropts)
            .unwrap();
        assert_eq!(back.sensors.len(), rec.sensors.len());
        assert_eq!(back.frame_count(), rec.frame_count());
        if let (Some(a), Some(b)) = (rec.frame_rate, back.frame_rate) {
            assert!((a - b).abs() < 0.5, "{a} vs {b}");
        }
        for (a, b) in rec.sensors.iter().zip(&back.sensors) {
            assert_eq!(a.name, b.name);
            assert_eq!(a.valid, b.valid);
            for ((pa, pb), v) in a.positions.iter().zip(&b.positions).zip(&a.valid) {
                assert!(!v || (*pa - *pb).length() < 1e-4, "{pa} vs {pb}");
            }
            if let (Some(oa), Some(ob)) = (&a.orientations, &b.orientations) {
                for ((qa, qb), v) in oa.iter().zip(ob).zip(&a.valid) {
                    assert!(!v || qa.dot(*qb).abs() > 1.0 - 1e-6, "{qa} vs {qb}");
                }
            }
        }
    });
}

#[test]
fn err_fixtures_fail_with_a_located_diagnostic() {
    insta::glob!("../../../fixtures/ascension-motionstar", "err/*", |path| {
        let text = render_err_fixture(&AscensionMotionstarReader, path, &fixture_options(path));
        snapshot_settings(path).bind(|| insta::assert_snapshot!(text));
    });
}

#[test]
fn both_nibble_orders_and_formats_give_the_same_take() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/ascension-motionstar/ok");
    let read = |name: &str, scale: &str| {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        let mut opts = ReadOptions::default();
        opts.params.insert("scale".into(), scale.into());
        AscensionMotionstarReader.read(&bytes, name, &opts).unwrap()
    };
    let angles = read("0001_four_birds_position_angles.msr", "72");
    let quat = read("0002_count_high_position_quaternion_buttons.msr", "144");
    for (a, q) in angles.sensors.iter().zip(&quat.sensors) {
        for f in 0..12 {
            let (qa, qq) = (
                a.orientations.as_ref().unwrap()[f],
                q.orientations.as_ref().unwrap()[f],
            );
            assert!(
                qa.dot(qq).abs() > 1.0 - 1e-6,
                "{} frame {f}: {qa} vs {qq}",
                a.name
            );
            assert!((a.positions[f] - q.positions[f]).length() < 1e-3);
        }
    }
}
