//! The command-line contract of `shared/spec/cli.md`: commands, exit codes, report keys.

use crate::support::{kokkaku, stderr, stdout, yaml_file};

#[test]
fn formats_lists_every_reader_with_its_endings() {
    let o = kokkaku(&["formats"]);
    assert!(o.status.success());
    let out = stdout(&o);
    let bva = out
        .lines()
        .find(|l| l.starts_with("bva "))
        .expect("bva listed");
    assert!(bva.contains(".bva") && bva.contains(".vpm"), "{bva}");
    let yaml: serde_yaml::Value =
        serde_yaml::from_str(&stdout(&kokkaku(&["formats", "--yaml"]))).unwrap();
    let ids: Vec<&str> = yaml
        .as_sequence()
        .unwrap()
        .iter()
        .map(|f| f["id"].as_str().unwrap())
        .collect();
    let mut sorted = ids.clone();
    sorted.sort_unstable();
    assert_eq!(ids, sorted, "formats are listed sorted by id");
    assert_eq!(ids.len(), out.lines().count());
}

#[test]
fn inspect_reads_both_real_vpm_files_right() {
    for (file, sensors, frames) in [
        ("fixtures/bva/ok/0001_motionx_one_segment.vpm", 1, 2400),
        (
            "fixtures/bva/ok/0002_motionx_cmu_08_01_markers.vpm",
            41,
            277,
        ),
    ] {
        let o = kokkaku(&["inspect", file, "--yaml"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let y: serde_yaml::Value = serde_yaml::from_str(&stdout(&o)).unwrap();
        assert_eq!(y["format"].as_str(), Some("bva"));
        assert_eq!(y["sensor_count"].as_u64(), Some(sensors));
        assert_eq!(y["frames"].as_u64(), Some(frames));
        assert_eq!(y["frame_rate_hz"].as_f64(), Some(120.0));
        assert_eq!(y["unit"].as_str(), Some("in"));
        let human = stdout(&kokkaku(&["inspect", file]));
        assert!(
            human.contains(&format!("{sensors} sensors × {frames} frames at 120 Hz")),
            "{human}"
        );
    }
}

#[test]
fn a_bad_file_exits_2_naming_file_line_and_column() {
    let o = kokkaku(&["inspect", "fixtures/bva/err/0003_text_in_number.bva"]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.contains("fixtures/bva/err/0003_text_in_number.bva:7:25"),
        "{err}"
    );
    assert!(err.contains("expected a number, found `abc`"), "{err}");
}

#[test]
fn an_unknown_file_or_option_exits_2() {
    assert_eq!(
        kokkaku(&["inspect", "no/such/file.bva"]).status.code(),
        Some(2)
    );
    assert_eq!(
        kokkaku(&["inspect", "--no-such-flag", "x"]).status.code(),
        Some(2)
    );
    let o = kokkaku(&["inspect", "README.md"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("no reader recognises"),
        "{}",
        stderr(&o)
    );
    let o = kokkaku(&[
        "inspect",
        "fixtures/bva/ok/0003_spec_two_segments.bva",
        "--format",
        "nope",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("unknown format `nope`"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn label_writes_the_contract_report() {
    let scene = crate::support::scenes()
        .into_iter()
        .find(|s| s.starts_with("fixtures/scenes/bva/"))
        .unwrap();
    let dir = std::env::temp_dir().join(format!("kokkaku-it-label-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("report.yaml");
    let o = kokkaku(&["label", &scene, "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).is_empty(),
        "with -o the report goes to the file only"
    );
    let y = yaml_file(&out);
    for key in [
        "source", "format", "method", "frames", "sensors", "missing", "skeleton", "warnings",
    ] {
        assert!(!y[key].is_null(), "report lacks `{key}`");
    }
    assert_eq!(y["source"].as_str(), Some(scene.as_str()));
    assert_eq!(y["method"].as_str(), Some("robust"));
    for (i, s) in y["sensors"].as_sequence().unwrap().iter().enumerate() {
        assert_eq!(s["index"].as_u64(), Some(i as u64), "sensors in file order");
        assert!(s["name"].is_string() && s["part"].is_string());
        let c = s["confidence"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&c));
    }
    assert_eq!(y["skeleton"]["chest"].as_str(), Some("hips"));
    let paper = kokkaku(&["label", &scene, "--method", "paper", "--trace"]);
    assert!(paper.status.success(), "{}", stderr(&paper));
    let p: serde_yaml::Value = serde_yaml::from_str(&stdout(&paper)).unwrap();
    assert_eq!(p["method"].as_str(), Some("paper"));
    assert!(
        p["trace"].as_sequence().is_some_and(|t| !t.is_empty()),
        "--trace adds the steps"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn label_options_are_checked() {
    let scene = "fixtures/bva/ok/0003_spec_two_segments.bva";
    assert_eq!(
        kokkaku(&["label", scene, "--up", "w"]).status.code(),
        Some(2)
    );
    assert_eq!(
        kokkaku(&["label", scene, "--frames", "9..3"]).status.code(),
        Some(2)
    );
    assert_eq!(
        kokkaku(&["label", scene, "--method", "magic"])
            .status
            .code(),
        Some(2)
    );
}
