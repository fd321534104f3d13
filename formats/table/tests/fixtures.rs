//! Every table fixture: `ok/` files read and their summaries are pinned; `err/` files fail and
//! their rendered diagnostics are pinned. A fixture whose name contains `strict` is read with
//! `ReadOptions::strict`; one with a dialect `fixtures/table/dialects/<stem>.yaml` is read with
//! that dialect, as `kokkaku --dialect` passes it.

use std::path::Path;

use kokkaku_format_table::TableReader;
use kokkaku_model::{FormatReader, ReadOptions, WriteOptions};
use kokkaku_readkit::testing::{
    fixture_options, read_ok_fixture, render_err_fixture, render_error, snapshot_settings,
};

/// The options a fixture's name asks for, with its dialect if it has one.
fn options(path: &Path) -> ReadOptions {
    let mut opts = fixture_options(path);
    let stem = path
        .file_stem()
        .unwrap_or_default()
        .to_string_lossy()
        .into_owned();
    let dialect = path
        .parent()
        .and_then(Path::parent)
        .unwrap_or(Path::new("."))
        .join("dialects")
        .join(format!("{stem}.yaml"));
    if let Ok(yaml) = std::fs::read_to_string(&dialect) {
        opts.params.insert("dialect".into(), yaml);
        opts.params.insert(
            "dialect_origin".into(),
            format!("fixtures/table/dialects/{stem}.yaml"),
        );
    }
    opts
}

#[test]
fn ok_fixtures_read() {
    insta::glob!("../../../fixtures/table", "ok/*", |path| {
        let rec = read_ok_fixture(&TableReader, path, &options(path));
        snapshot_settings(path).bind(|| insta::assert_yaml_snapshot!(rec.summary()));
    });
}

#[test]
fn ok_fixtures_round_trip_through_the_writer() {
    insta::glob!("../../../fixtures/table", "ok/*", |path| {
        let bytes = std::fs::read(path).unwrap();
        let rec = TableReader.read(&bytes, "a", &options(path)).unwrap();
        let opts = WriteOptions {
            unit: Some(rec.source.unit),
            params: [("precision".to_owned(), "7".to_owned())].into(),
            ..WriteOptions::default()
        };
        let written = TableReader.write(&rec, &opts).unwrap();
        let back = TableReader
            .read(&written, "b", &ReadOptions::default())
            .unwrap_or_else(|e| panic!("{}", render_error(&e)));
        assert_eq!(back.sensors.len(), rec.sensors.len());
        assert_eq!(back.frame_count(), rec.frame_count());
        assert_eq!(back.source.unit, rec.source.unit);
        for (a, b) in rec.sensors.iter().zip(&back.sensors) {
            assert_eq!(a.name, b.name);
            assert_eq!(a.valid, b.valid, "{}", a.name);
            for (pa, pb) in a.positions.iter().zip(&b.positions) {
                assert!((*pa - *pb).length() < 1e-6, "{pa} vs {pb}");
            }
            if let (Some(qa), Some(qb)) = (&a.orientations, &b.orientations) {
                for (qa, qb) in qa.iter().zip(qb) {
                    assert!(qa.dot(*qb).abs() > 1.0 - 1e-9, "{qa} vs {qb}");
                }
            }
            assert_eq!(a.orientations.is_some(), b.orientations.is_some());
        }
    });
}

#[test]
fn err_fixtures_fail_with_a_located_diagnostic() {
    insta::glob!("../../../fixtures/table", "err/*", |path| {
        let text = render_err_fixture(&TableReader, path, &options(path));
        snapshot_settings(path).bind(|| insta::assert_snapshot!(text));
    });
}

fn read_with(text: &str, params: &[(&str, &str)]) -> kokkaku_model::Recording {
    let opts = ReadOptions {
        params: params
            .iter()
            .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
            .collect(),
        ..ReadOptions::default()
    };
    TableReader
        .read(text.as_bytes(), "t.csv", &opts)
        .unwrap_or_else(|e| panic!("{}", render_error(&e)))
}

#[test]
fn units_given_override_the_guess() {
    let text = "x,y,z\n10,150,0\n12,151,1\n";
    let guessed = read_with(text, &[]);
    assert!(
        guessed.reader_notes[0].starts_with("units guessed from magnitudes: cm"),
        "{:?}",
        guessed.reader_notes
    );
    let given = read_with(text, &[("units", "mm")]);
    assert_eq!(given.source.unit, kokkaku_model::LengthUnit::Millimetres);
    assert!((given.sensors[0].positions[0].y - 0.15).abs() < 1e-12);
    assert!(given.reader_notes.iter().all(|n| !n.contains("guessed")));
}

#[test]
fn a_dialect_without_a_header_maps_columns_by_number() {
    let dialect = "header: false\ndelimiter: whitespace\nunits: in\naxes: tracker\ncolumns:\n  1: sensor\n  2: x\n  3: y\n  4: z\n";
    let rec = read_with(
        "1 10 0 0\n2 0 0 20\n1 11 0 0\n2 0 0 21\n",
        &[("dialect", dialect)],
    );
    assert_eq!(rec.sensors.len(), 2);
    assert_eq!(rec.frame_count(), 2);
    // Tracker frame: x forward is canonical +z, z down is canonical -y.
    let p = rec.sensors[0].positions[1];
    assert!((p.z - 11.0 * 0.0254).abs() < 1e-12, "{p}");
    let p = rec.sensors[1].positions[0];
    assert!((p.y + 20.0 * 0.0254).abs() < 1e-12, "{p}");
    assert_eq!(rec.summary().frame_source, "declared");
}

#[test]
fn duplicates_can_be_kept() {
    let text = "x,y,z\n0.1,1.0,0\n0.1,1.0,0\n0.2,1.0,0\n";
    assert_eq!(read_with(text, &[]).sensors[0].invalid_count(), 1);
    assert_eq!(
        read_with(text, &[("duplicates", "keep")]).sensors[0].invalid_count(),
        0
    );
}

#[test]
fn a_time_column_in_milliseconds_is_recognised_by_its_step() {
    let rec = read_with("time,x,y,z\n0,1,2,3\n4.1667,1,2,4\n8.3333,1,2,5\n", &[]);
    assert_eq!(rec.frame_rate, Some(240.0));
    assert!(
        rec.reader_notes.iter().any(|n| n.contains("milliseconds")),
        "{:?}",
        rec.reader_notes
    );
    let rec = read_with("time_s,x,y,z\n0,1,2,3\n0.5,1,2,4\n1.0,1,2,5\n", &[]);
    assert_eq!(rec.frame_rate, Some(2.0));
}
