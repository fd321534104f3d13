//! Every `PyTrak` log fixture: `ok/` files read and their summaries are pinned; `err/` files fail
//! and their rendered diagnostics are pinned (file, line and column, what was expected).
//!
//! Reader options come from the file name: the dot-separated words between the stem and the
//! ending are `strict` or `key=value` (`0004_malformed_row.strict.csv`).

use kokkaku_format_ascension_trakstar_text::AscensionTrakstarTextReader;
use kokkaku_model::{FormatReader, ReadOptions, WriteOptions};
use kokkaku_readkit::testing::{
    fixture_options, read_ok_fixture, render_err_fixture, snapshot_settings,
};

#[test]
fn ok_fixtures_read() {
    insta::glob!(
        "../../../fixtures/ascension-trakstar-text",
        "ok/*",
        |path| {
            let rec = read_ok_fixture(&AscensionTrakstarTextReader, path, &fixture_options(path));
            snapshot_settings(path)
                .bind(|| insta::assert_yaml_snapshot!((rec.summary(), &rec.metadata)));
        }
    );
}

#[test]
fn ok_fixtures_round_trip_through_the_writer() {
    insta::glob!(
        "../../../fixtures/ascension-trakstar-text",
        "ok/*",
        |path| {
            let bytes = std::fs::read(path).unwrap();
            let rec = AscensionTrakstarTextReader
                .read(&bytes, "a", &fixture_options(path))
                .unwrap();
            let wopts = WriteOptions {
                unit: Some(rec.source.unit),
                params: [("precision".to_owned(), "7".to_owned())].into(),
                ..WriteOptions::default()
            };
            let written = AscensionTrakstarTextReader.write(&rec, &wopts).unwrap();
            let mut ropts = ReadOptions::default();
            ropts
                .params
                .insert("units".into(), rec.source.unit.short_name());
            let back = AscensionTrakstarTextReader
                .read(&written, "b", &ropts)
                .unwrap();
            assert_eq!(back.sensors.len(), rec.sensors.len());
            assert_eq!(back.frame_count(), rec.frame_count());
            for (a, b) in rec.sensors.iter().zip(&back.sensors) {
                assert_eq!(a.name, b.name);
                assert_eq!(a.valid, b.valid);
                if a.status.is_some() {
                    assert_eq!(a.status, b.status);
                }
                for ((pa, pb), v) in a.positions.iter().zip(&b.positions).zip(&a.valid) {
                    assert!(!v || (*pa - *pb).length() < 1e-7, "{pa} vs {pb}");
                }
                if let Some(oa) = &a.orientations {
                    let ob = b.orientations.as_ref().unwrap();
                    for ((qa, qb), v) in oa.iter().zip(ob).zip(&a.valid) {
                        assert!(!v || qa.dot(*qb).abs() > 1.0 - 1e-9, "{qa} vs {qb}");
                    }
                }
            }
        }
    );
}

#[test]
fn err_fixtures_fail_with_a_located_diagnostic() {
    insta::glob!(
        "../../../fixtures/ascension-trakstar-text",
        "err/*",
        |path| {
            let text =
                render_err_fixture(&AscensionTrakstarTextReader, path, &fixture_options(path));
            snapshot_settings(path).bind(|| insta::assert_snapshot!(text));
        }
    );
}

#[test]
fn millimetres_and_inches_logs_of_the_same_poses_agree() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/ascension-trakstar-text/ok");
    let read = |name: &str| {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        AscensionTrakstarTextReader
            .read(&bytes, name, &ReadOptions::default())
            .unwrap()
    };
    let inches = read("0002_pytrak_angles_quality.csv");
    let mm = read("0003_pytrak_udp_column_mm_seconds.csv");
    assert_eq!(mm.source.unit, kokkaku_model::LengthUnit::Millimetres);
    assert_eq!(
        (inches.frame_rate, mm.frame_rate),
        (Some(80.0), Some(100.0))
    );
    for (a, b) in inches.sensors.iter().zip(&mm.sensors) {
        assert_eq!(a.name, b.name);
        for f in 0..8 {
            assert!((a.positions[f] - b.positions[f]).length() < 1e-4);
            let (qa, qb) = (
                a.orientations.as_ref().unwrap()[f],
                b.orientations.as_ref().unwrap()[f],
            );
            assert!(qa.dot(qb).abs() > 1.0 - 1e-8);
        }
    }
}
