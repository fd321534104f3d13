//! Every fixture: `ok/` files read and their summaries are pinned; `err/` files fail and
//! their rendered diagnostics are pinned (file, line, column and what was expected). Files
//! whose name contains `strict` are read with `ReadOptions::strict`.

use kokkaku_format_polhemus_fastrak_binary::PolhemusFastrakBinaryReader;
use kokkaku_model::{FormatReader, ReadOptions, WriteOptions};
use kokkaku_readkit::testing::{
    fixture_options, read_ok_fixture, render_err_fixture, snapshot_settings,
};

#[test]
fn ok_fixtures_read() {
    insta::glob!(
        "../../../fixtures/polhemus-fastrak-binary",
        "ok/*",
        |path| {
            let rec = read_ok_fixture(&PolhemusFastrakBinaryReader, path, &fixture_options(path));
            snapshot_settings(path).bind(|| insta::assert_yaml_snapshot!(rec.summary()));
        }
    );
}

#[test]
fn ok_fixtures_round_trip_through_the_writer() {
    insta::glob!(
        "../../../fixtures/polhemus-fastrak-binary",
        "ok/*",
        |path| {
            let bytes = std::fs::read(path).unwrap();
            let rec = PolhemusFastrakBinaryReader
                .read(&bytes, "a", &ReadOptions::default())
                .unwrap();
            let opts = WriteOptions {
                unit: Some(rec.source.unit),
                params: [("list".to_owned(), "2,11,1".to_owned())].into(),
                ..WriteOptions::default()
            };
            let written = PolhemusFastrakBinaryReader.write(&rec, &opts).unwrap();
            let units = if rec.source.unit == kokkaku_model::LengthUnit::Inches {
                "in"
            } else {
                "cm"
            };
            let read_opts = ReadOptions {
                params: [("units".to_owned(), units.to_owned())].into(),
                ..ReadOptions::default()
            };
            let back = PolhemusFastrakBinaryReader
                .read(&written, "b", &read_opts)
                .unwrap();
            assert_eq!(back.sensors.len(), rec.sensors.len());
            assert_eq!(back.frame_count(), rec.frame_count());
            for (a, b) in rec.sensors.iter().zip(&back.sensors) {
                assert_eq!(a.name, b.name);
                assert_eq!(a.valid, b.valid);
                for (pa, pb) in a.positions.iter().zip(&b.positions) {
                    assert!((*pa - *pb).length() < 1e-5, "{pa} vs {pb}");
                }
                if let (Some(oa), Some(ob)) = (&a.orientations, &b.orientations) {
                    for (qa, qb) in oa.iter().zip(ob) {
                        assert!(qa.dot(*qb).abs() > 1.0 - 1e-9, "{qa} vs {qb}");
                    }
                }
            }
        }
    );
}

#[test]
fn err_fixtures_fail_with_a_located_diagnostic() {
    insta::glob!(
        "../../../fixtures/polhemus-fastrak-binary",
        "err/*",
        |path| {
            let text =
                render_err_fixture(&PolhemusFastrakBinaryReader, path, &fixture_options(path));
            snapshot_settings(path).bind(|| insta::assert_snapshot!(text));
        }
    );
}
