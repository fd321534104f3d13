//! Every fixture: `ok/` files read and their summaries are pinned; `err/` files fail and
//! their rendered diagnostics are pinned (file, line, column and what was expected). Files
//! whose name contains `strict` are read with `ReadOptions::strict`.

use kokkaku_format_polhemus_isotrak_binary::PolhemusIsotrakBinaryReader;
use kokkaku_model::{FormatReader, ReadOptions, WriteOptions};

fn origin(path: &std::path::Path) -> String {
    format!(
        "fixtures/polhemus-isotrak-binary/{}",
        path.file_name().unwrap_or_default().to_string_lossy()
    )
}

fn options(path: &std::path::Path) -> ReadOptions {
    ReadOptions {
        strict: path.to_string_lossy().contains("strict"),
        ..ReadOptions::default()
    }
}

#[test]
fn ok_fixtures_read() {
    insta::glob!(
        "../../../fixtures/polhemus-isotrak-binary",
        "ok/*",
        |path| {
            let bytes = std::fs::read(path).unwrap();
            let rec = PolhemusIsotrakBinaryReader
                .read(&bytes, &origin(path), &options(path))
                .unwrap_or_else(|e| panic!("{e}"));
            rec.check_invariants().unwrap();
            let suffix = path.file_name().unwrap().to_string_lossy().into_owned();
            insta::with_settings!({ prepend_module_to_snapshot => false, omit_expression => true, snapshot_suffix => suffix }, {
                insta::assert_yaml_snapshot!(rec.summary());
            });
        }
    );
}

#[test]
fn ok_fixtures_round_trip_through_the_writer() {
    insta::glob!(
        "../../../fixtures/polhemus-isotrak-binary",
        "ok/*",
        |path| {
            let bytes = std::fs::read(path).unwrap();
            let rec = PolhemusIsotrakBinaryReader
                .read(&bytes, "a", &ReadOptions::default())
                .unwrap();
            let opts = WriteOptions {
                unit: Some(rec.source.unit),
                ..WriteOptions::default()
            };
            let written = PolhemusIsotrakBinaryReader.write(&rec, &opts).unwrap();
            let back = PolhemusIsotrakBinaryReader
                .read(&written, "b", &ReadOptions::default())
                .unwrap();
            assert_eq!(back.sensors.len(), rec.sensors.len());
            assert_eq!(back.frame_count(), rec.frame_count());
            for (a, b) in rec.sensors.iter().zip(&back.sensors) {
                assert_eq!(a.name, b.name);
                assert_eq!(a.valid, b.valid);
                for (pa, pb) in a.positions.iter().zip(&b.positions) {
                    // one count is 0.05 mm
                    assert!((*pa - *pb).length() < 1e-4, "{pa} vs {pb}");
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
        "../../../fixtures/polhemus-isotrak-binary",
        "err/*",
        |path| {
            let bytes = std::fs::read(path).unwrap();
            let err = PolhemusIsotrakBinaryReader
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
        }
    );
}
