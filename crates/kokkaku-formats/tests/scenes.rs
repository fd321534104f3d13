//! Every generated scene (`fixtures/scenes/<format-id>/<stem>.<ext>`, written by
//! `cargo xtask fixtures`) is read through the registry's probe, its `inspect` summary is
//! pinned, and its truth file parses and matches it sensor for sensor. Snapshots are
//! `scene@<format-id>__<file>.snap`.

use std::path::Path;

use kokkaku_model::{ReadOptions, RecordingSummary};
use serde::Serialize;

/// What a scene snapshot pins: the reader that claimed it, the summary `kokkaku inspect`
/// prints, and the zero records per sensor (dropouts the reader cannot see).
#[derive(Serialize)]
struct Scene {
    format: &'static str,
    summary: RecordingSummary,
    zero_records: Vec<usize>,
}

fn is_take(path: &Path) -> bool {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    !name.ends_with(".truth.yaml") && !name.ends_with(".md") && !name.starts_with('.')
}

#[test]
fn scene() {
    let mut seen = 0;
    insta::glob!("../../../fixtures/scenes", "*/*", |path| {
        if !is_take(path) {
            return;
        }
        seen += 1;
        let dir = path
            .parent()
            .and_then(Path::file_name)
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let origin = format!(
            "fixtures/scenes/{dir}/{}",
            path.file_name().unwrap().to_string_lossy()
        );
        let bytes = std::fs::read(path).unwrap();
        let reader = kokkaku_formats::registry()
            .probe(&bytes, &origin)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            reader.info().id,
            dir,
            "{origin} is claimed by another reader"
        );
        let rec = reader
            .read(&bytes, &origin, &ReadOptions::default())
            .unwrap_or_else(|e| panic!("{e}"));
        rec.check_invariants().unwrap();

        let truth = kokkaku_synth::read_truth(kokkaku_synth::truth_path(path));
        assert_eq!(truth.sensor_count(), rec.sensors.len(), "{origin}");
        for (s, t) in rec.sensors.iter().zip(&truth.sensors) {
            assert_eq!(s.name, t.name, "{origin}");
        }
        assert_eq!(
            truth.info["frames"],
            rec.frame_count().to_string(),
            "{origin}"
        );
        assert_eq!(truth.info["format"], dir, "{origin}");
        let mut parts = truth.parts.clone();
        parts.sort();
        parts.dedup();
        assert_eq!(parts.len(), truth.parts.len(), "{origin}: a part twice");

        let scene = Scene {
            format: reader.info().id,
            summary: rec.summary(),
            zero_records: rec
                .sensors
                .iter()
                .map(|s| {
                    s.positions
                        .iter()
                        .filter(|p| p.length_squared() < 1e-18)
                        .count()
                })
                .collect(),
        };
        // Named after the dialect and the file: two dialects may share an ending.
        let suffix = format!("{dir}__{}", path.file_name().unwrap().to_string_lossy());
        insta::with_settings!({
            prepend_module_to_snapshot => false,
            omit_expression => true,
            snapshot_suffix => suffix,
        }, {
            insta::assert_yaml_snapshot!(scene);
        });
    });
    assert!(seen >= 3, "no scenes found: run `cargo xtask fixtures`");
}
