//! Every TRC fixture: `ok/` files read and their summaries are pinned; `err/` files fail and
//! their rendered diagnostics are pinned (file, line, column and what was expected). A fixture
//! whose name contains `strict` is read with `ReadOptions::strict`.

use kokkaku_format_trc::TrcReader;
use kokkaku_model::{FormatReader, ReadOptions, WriteOptions};
use kokkaku_readkit::testing::{
    fixture_options, read_ok_fixture, render_err_fixture, snapshot_settings,
};

#[test]
fn ok_fixtures_read() {
    insta::glob!("../../../fixtures/trc", "ok/*", |path| {
        let rec = read_ok_fixture(&TrcReader, path, &fixture_options(path));
        snapshot_settings(path).bind(|| insta::assert_yaml_snapshot!(rec.summary()));
    });
}

#[test]
fn ok_fixtures_round_trip_through_the_writer() {
    insta::glob!("../../../fixtures/trc", "ok/*", |path| {
        let bytes = std::fs::read(path).unwrap();
        let rec = TrcReader.read(&bytes, "a", &fixture_options(path)).unwrap();
        let opts = WriteOptions {
            unit: Some(rec.source.unit),
            params: [("precision".to_owned(), "6".to_owned())].into(),
            ..WriteOptions::default()
        };
        let written = TrcReader.write(&rec, &opts).unwrap();
        let back = TrcReader
            .read(&written, "b", &ReadOptions::default())
            .unwrap();
        assert_eq!(back.sensors.len(), rec.sensors.len());
        assert_eq!(back.frame_count(), rec.frame_count());
        for (a, b) in rec.sensors.iter().zip(&back.sensors) {
            assert_eq!(a.name, b.name);
            assert_eq!(a.valid, b.valid);
            for ((pa, pb), v) in a.positions.iter().zip(&b.positions).zip(&a.valid) {
                assert!(!*v || (*pa - *pb).length() < 1e-6, "{pa} vs {pb}");
            }
        }
    });
}

#[test]
fn err_fixtures_fail_with_a_located_diagnostic() {
    insta::glob!("../../../fixtures/trc", "err/*", |path| {
        let text = render_err_fixture(&TrcReader, path, &fixture_options(path));
        snapshot_settings(path).bind(|| insta::assert_snapshot!(text));
    });
}

#[test]
fn the_up_option_declares_another_axis() {
    let bytes = std::fs::read("../../fixtures/trc/ok/0001_spec_example.trc").unwrap();
    let opts = ReadOptions {
        params: [("up".to_owned(), "z".to_owned())].into(),
        ..ReadOptions::default()
    };
    let rec = TrcReader.read(&bytes, "a", &opts).unwrap();
    let s = rec.summary();
    assert_eq!((s.up.as_str(), s.frame_source), ("+z", "declared"));
    // File (120.5, 950.2, 35.1) mm with z up: canonical y is the file's z.
    let p = rec.sensors[0].positions[0];
    assert!(
        (p.y - 0.0351).abs() < 1e-9 && (p.z + 0.9502).abs() < 1e-9,
        "{p}"
    );
    let bad = ReadOptions {
        params: [("up".to_owned(), "w".to_owned())].into(),
        ..ReadOptions::default()
    };
    assert!(
        TrcReader
            .read(&bytes, "a", &bad)
            .unwrap_err()
            .to_string()
            .contains("up=`w`")
    );
}

#[test]
fn the_units_option_overrides_the_header() {
    let bytes = std::fs::read("../../fixtures/trc/ok/0001_spec_example.trc").unwrap();
    let opts = ReadOptions {
        params: [("units".to_owned(), "cm".to_owned())].into(),
        ..ReadOptions::default()
    };
    let rec = TrcReader.read(&bytes, "a", &opts).unwrap();
    assert!((rec.sensors[0].positions[0].x - 1.205).abs() < 1e-9);
    assert!(rec.reader_notes[0].contains("header says `mm`"));
}
