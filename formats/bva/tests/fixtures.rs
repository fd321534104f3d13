//! Every BVA fixture: `ok/` files read and their summaries are pinned; `err/` files fail and
//! their rendered diagnostics are pinned (file, line, column and what was expected).

use kokkaku_format_bva::BvaReader;
use kokkaku_model::{FormatReader, ReadOptions, WriteOptions};
use kokkaku_readkit::testing::{read_ok_fixture, render_err_fixture, snapshot_settings};

#[test]
fn ok_fixtures_read() {
    insta::glob!("../../../fixtures/bva", "ok/*", |path| {
        let rec = read_ok_fixture(&BvaReader, path, &ReadOptions::default());
        snapshot_settings(path).bind(|| insta::assert_yaml_snapshot!(rec.summary()));
    });
}

#[test]
fn ok_fixtures_round_trip_through_the_writer() {
    insta::glob!("../../../fixtures/bva", "ok/*", |path| {
        let bytes = std::fs::read(path).unwrap();
        let rec = BvaReader
            .read(&bytes, "a", &ReadOptions::default())
            .unwrap();
        let opts = WriteOptions {
            unit: Some(rec.source.unit),
            params: [("precision".to_owned(), "6".to_owned())].into(),
            ..WriteOptions::default()
        };
        let written = BvaReader.write(&rec, &opts).unwrap();
        let back = BvaReader
            .read(&written, "b", &ReadOptions::default())
            .unwrap();
        assert_eq!(back.sensors.len(), rec.sensors.len());
        assert_eq!(back.frame_count(), rec.frame_count());
        for (a, b) in rec.sensors.iter().zip(&back.sensors) {
            assert_eq!(a.name, b.name);
            for (pa, pb) in a.positions.iter().zip(&b.positions) {
                assert!((*pa - *pb).length() < 1e-5, "{pa} vs {pb}");
            }
            for (qa, qb) in a
                .orientations
                .as_ref()
                .unwrap()
                .iter()
                .zip(b.orientations.as_ref().unwrap())
            {
                assert!(qa.dot(*qb).abs() > 1.0 - 1e-9, "{qa} vs {qb}");
            }
        }
    });
}

#[test]
fn err_fixtures_fail_with_a_located_diagnostic() {
    insta::glob!("../../../fixtures/bva", "err/*", |path| {
        let text = render_err_fixture(&BvaReader, path, &ReadOptions::default());
        snapshot_settings(path).bind(|| insta::assert_snapshot!(text));
    });
}
