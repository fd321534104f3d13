//! Every Bird protocol fixture: `ok/` files read and their summaries are pinned; `err/` files
//! fail and their rendered diagnostics are pinned (file, byte offset, what was expected).
//!
//! Reader options come from the file name: the dot-separated words between the stem and the
//! ending are `strict` or `key=value` (`0004_damaged_record.strict.fob`,
//! `0005_angles.mode=angles.fob`).

use kokkaku_format_ascension_bird::AscensionBirdReader;
use kokkaku_model::{FormatReader, ReadOptions, WriteOptions};
use kokkaku_readkit::testing::{
    fixture_options, read_ok_fixture, render_err_fixture, snapshot_settings,
};

#[test]
fn ok_fixtures_read() {
    insta::glob!("../../../fixtures/ascension-bird", "ok/*", |path| {
        let rec = read_ok_fixture(&AscensionBirdReader, path, &fixture_options(path));
        snapshot_settings(path)
            .bind(|| insta::assert_yaml_snapshot!((rec.summary(), &rec.metadata)));
    });
}

#[test]
fn ok_fixtures_round_trip_through_the_writer() {
    insta::glob!("../../../fixtures/ascension-bird", "ok/*", |path| {
        let bytes = std::fs::read(path).unwrap();
        let opts = fixture_options(path);
        let rec = AscensionBirdReader.read(&bytes, "a", &opts).unwrap();
        let mode = rec.metadata["mode"].to_lowercase().replace('/', "-");
        let scale = rec.metadata["full_scale_in"].clone();
        let wopts = WriteOptions {
            params: [
                ("mode".to_owned(), mode.clone()),
                ("scale".to_owned(), scale.clone()),
                ("button".to_owned(), rec.metadata["button_mode"].clone()),
                ("group".to_owned(), rec.metadata["group_mode"].clone()),
            ]
            .into(),
            ..WriteOptions::default()
        };
        let written = AscensionBirdReader.write(&rec, &wopts).unwrap();
        let mut ropts = ReadOptions::default();
        ropts.params.insert("mode".into(), mode);
        ropts.params.insert("scale".into(), scale);
        let back = AscensionBirdReader.read(&written, "b", &ropts).unwrap();
        assert_eq!(back.sensors.len(), rec.sensors.len());
        assert_eq!(back.frame_count(), rec.frame_count());
        for (a, b) in rec.sensors.iter().zip(&back.sensors) {
            assert_eq!(a.name, b.name);
            assert_eq!(a.valid, b.valid);
            for ((pa, pb), v) in a.positions.iter().zip(&b.positions).zip(&a.valid) {
                assert!(!v || (*pa - *pb).length() < 1e-3, "{pa} vs {pb}");
            }
            if let (Some(oa), Some(ob)) = (&a.orientations, &b.orientations) {
                for ((qa, qb), v) in oa.iter().zip(ob).zip(&a.valid) {
                    assert!(!v || qa.dot(*qb).abs() > 1.0 - 1e-5, "{qa} vs {qb}");
                }
            }
        }
    });
}

#[test]
fn err_fixtures_fail_with_a_located_diagnostic() {
    insta::glob!("../../../fixtures/ascension-bird", "err/*", |path| {
        let text = render_err_fixture(&AscensionBirdReader, path, &fixture_options(path));
        snapshot_settings(path).bind(|| insta::assert_snapshot!(text));
    });
}

#[test]
fn the_lenient_read_of_the_damaged_stream_matches_the_strict_failure() {
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/ascension-bird");
    let ok = std::fs::read(dir.join("ok/0007_resync_damaged_record.fob")).unwrap();
    let rec = AscensionBirdReader
        .read(&ok, "a", &ReadOptions::default())
        .unwrap();
    assert!(rec.reader_notes.iter().any(|n| n.contains("skipping")));
    let strict = ReadOptions {
        strict: true,
        ..ReadOptions::default()
    };
    assert!(AscensionBirdReader.read(&ok, "a", &strict).is_err());
}

#[test]
fn angles_matrix_and_quaternion_fixtures_give_the_same_orientations() {
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/ascension-bird/ok");
    let read = |name: &str, opts: ReadOptions| {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        AscensionBirdReader.read(&bytes, name, &opts).unwrap()
    };
    let mut scale = ReadOptions::default();
    scale.params.insert("scale".into(), "144".into());
    let angles = read("0008_position_angles_scale_option.scale=144.fob", scale);
    let quat = read("0002_group_position_quaternion.fob", ReadOptions::default());
    let matrix = read(
        "0003_position_matrix_button_group.fob",
        ReadOptions::default(),
    );
    let by_name = |r: &kokkaku_model::Recording, n: &str| {
        r.sensors.iter().find(|s| s.name == n).unwrap().clone()
    };
    for (other, birds) in [
        (&quat, &["1", "2", "3", "4"][..]),
        (&matrix, &["1", "2", "4"][..]),
    ] {
        for b in birds {
            let (a, o) = (by_name(&angles, b), by_name(other, b));
            for f in 0..10 {
                let qa = a.orientations.as_ref().unwrap()[f];
                let qo = o.orientations.as_ref().unwrap()[f];
                assert!(
                    qa.dot(qo).abs() > 1.0 - 1e-5,
                    "bird {b} frame {f}: {qa} vs {qo}"
                );
                assert!((a.positions[f] - o.positions[f]).length() < 2e-3);
            }
        }
    }
}
