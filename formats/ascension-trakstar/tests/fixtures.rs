//! Every ATC3DG record fixture: `ok/` files read and their summaries are pinned; `err/` files fail
//! and their rendered diagnostics are pinned (file, byte offset, what was expected).
//!
//! Reader options come from the file name: the dot-separated words between the stem and the
//! ending are `strict` or `key=value` (`0004_damaged_record.strict.atc`).

use kokkaku_format_ascension_trakstar::AscensionTrakstarReader;
use kokkaku_model::{FormatReader, ReadOptions, WriteOptions};

fn origin(path: &std::path::Path) -> String {
    format!(
        "fixtures/ascension-trakstar/{}",
        path.file_name().unwrap_or_default().to_string_lossy()
    )
}

/// The options a fixture's name asks for.
fn options(path: &std::path::Path) -> ReadOptions {
    let name = path
        .file_name()
        .unwrap_or_default()
        .to_string_lossy()
        .into_owned();
    let parts: Vec<&str> = name.split('.').collect();
    let mut opts = ReadOptions::default();
    for word in &parts[1..parts.len().saturating_sub(1)] {
        if *word == "strict" {
            opts.strict = true;
        } else if let Some((k, v)) = word.split_once('=') {
            opts.params.insert(k.to_owned(), v.to_owned());
        }
    }
    opts
}

#[test]
fn ok_fixtures_read() {
    insta::glob!("../../../fixtures/ascension-trakstar", "ok/*", |path| {
        let bytes = std::fs::read(path).unwrap();
        let rec = AscensionTrakstarReader
            .read(&bytes, &origin(path), &options(path))
            .unwrap_or_else(|e| panic!("{e}"));
        rec.check_invariants().unwrap();
        let suffix = path.file_name().unwrap().to_string_lossy().into_owned();
        insta::with_settings!({ prepend_module_to_snapshot => false, omit_expression => true, snapshot_suffix => suffix }, {
            insta::assert_yaml_snapshot!((rec.summary(), &rec.metadata));
        });
    });
}

#[test]
fn ok_fixtures_round_trip_through_the_writer() {
    insta::glob!("../../../fixtures/ascension-trakstar", "ok/*", |path| {
        let bytes = std::fs::read(path).unwrap();
        let rec = AscensionTrakstarReader
            .read(&bytes, "a", &options(path))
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
        let bytes = std::fs::read(path).unwrap();
        let err = AscensionTrakstarReader
            .read(&bytes, &origin(path), &options(path))
            .expect_err("an err/ fixture must fail");
        let mut rendered = String::new();
        miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
            .with_width(100)
            .render_report(&mut rendered, &err)
            .unwrap();
        let suffix = path.file_name().unwrap().to_string_lossy().into_owned();
        insta::with_settings!({ prepend_module_to_snapshot => false, omit_expression => true, snapshot_suffix => suffix }, {
            insta::assert_snapshot!(format!("{err}\n\n{rendered}"));
        });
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
