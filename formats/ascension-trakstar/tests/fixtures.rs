//! Every ATC3DG record fixture: `ok/` files read and their summaries are pinned; `err/` files fail
//! and their rendered diagnostics are pinned (file, byte offset, what was expected).
//!
//! Reader options come from the file name: the dot-separated words between the stem and the
//! ending are `strict` or `key=value` (`0004_damaged_record.strict.atc`).

use kokkaku_format_ascension_trakstar::AscensionTrakstarReader;
use kokkaku_model::{FormatReader, ReadOptions, WriteOptions};
use kokkaku_readkit::testing::{
    fixture_options, read_ok_fixture, render_err_fixture, snapshot_settings,
};

#[test]
fn ok_fixtures_read() {
    insta::glob!("../../../fixtures/ascension-trakstar", "ok/*", |path| {
        let rec = read_ok_fixture(&AscensionTrakstarReader, path, &fixture_options(path));
        snapshot_settings(path)
            .bind(|| insta::assert_yaml_snapshot!((rec.summary(), &rec.metadata)));
    });
}

#[test]
fn ok_fixtures_round_trip_through_the_writer() {
    insta::glob!("../../../fixtures/ascension-trakstar", "ok/*", |path| {
        let bytes = std::fs::read(path).unwrap();
        let rec = AscensionTrakstarReader
            .read(&bytes, "a", &fixture_options(path))
            .unwrap();
        let wopts = WriteOptions {
            unit: Some(rec.source.unit),
            params: [("record".to_owned(), rec.metadata["record_bytes"].clone())].into(),
            ..WriteOptions::default()
        };
        let written = AscensionTrakstarReader.write(&rec, &wopts).unwrap();
        let mut ropts = ReadOptions::default();
        ropts
            .params
            .insert("units".into(), rec.source.unit.short_name());
        let back = AscensionTrakstarReader.read(&written, "b", &ropts).unwrap();
        assert_eq!(back.sensors.len(), rec.sensors.len());
        assert_eq!(back.frame_count(), rec.frame_count());
        for (a, b) in rec.sensors.iter().zip(&back.sensors) {
            assert_eq!(a.name, b.name);
            assert_eq!(a.valid, b.valid);
            assert_eq!(a.status, b.status);
            for ((pa, pb), v) in a.positions.iter().zip(&b.positions).zip(&a.valid) {
                assert!(!v || (*pa - *pb).length() < 1e-9, "{pa} vs {pb}");
            }
            for ((qa, qb), v) in a
                .orientations
                .as_ref()
                .unwrap()
                .iter()
                .zip(b.orientations.as_ref().unwrap())
                .zip(&a.valid)
            {
                assert!(!v || qa.dot(*qb).abs() > 1.0 - 1e-9, "{qa} vs {qb}");
            }
        }
    });
}

#[test]
fn err_fixtures_fail_with_a_located_diagnostic() {
    insta::glob!("../../../fixtures/ascension-trakstar", "err/*", |path| {
        let text = render_err_fixture(&AscensionTrakstarReader, path, &fixture_options(path));
        snapshot_settings(path).bind(|| insta::assert_snapshot!(text));
    });
}

#[test]
fn packed_millimetres_and_padded_inches_give_the_same_take() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/ascension-trakstar/ok");
    let read = |name: &str| {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        AscensionTrakstarReader
            .read(&bytes, name, &ReadOptions::default())
            .unwrap()
    };
    let inches = read("0001_four_sensors_padded.atc");
    let mm = read("0002_two_sensors_packed_mm.atc");
    assert_eq!(mm.source.unit, kokkaku_model::LengthUnit::Millimetres);
    for (a, b) in inches.sensors.iter().zip(&mm.sensors) {
        for f in 0..10 {
            assert!((a.positions[f] - b.positions[f]).length() < 1e-9);
            let (qa, qb) = (
                a.orientations.as_ref().unwrap()[f],
                b.orientations.as_ref().unwrap()[f],
            );
            assert!(qa.dot(qb).abs() > 1.0 - 1e-12);
        }
    }
}
