//! The CSV layout of `cli.md`, and SVG snapshots of the skeleton picture and a labelling-step
//! picture (layout stable, text readable: reviewed as PNGs, see the README of the issue).
#![allow(clippy::unwrap_used)]

mod common;

use kokkaku_engine::{Handedness, LabelOptions, clean, cleaned_recording, label_clean};
use kokkaku_export::{CSV_HEADER, GraphStep, render_skeleton, render_step, write_csv};
use kokkaku_model::{Axis, Part, SignedAxis};
use kokkaku_synth::{Motion, TakeSpec, generate};

const Y_UP: SignedAxis = SignedAxis::new(Axis::Y, false);

fn small_take() -> kokkaku_synth::Take {
    let mut spec = TakeSpec::new(Motion::Kata, 3);
    spec.frames = 60;
    spec.shuffle = true;
    generate(&spec)
}

#[test]
fn csv_has_the_spec_layout() {
    let take = small_take();
    let mut f = common::fit_truth(&take.recording, &take.truth.parts);
    f.recording.sensors[2].valid[5] = false;
    let text = write_csv(&f.recording, &f.labeling, Y_UP);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], CSV_HEADER);
    assert_eq!(
        CSV_HEADER,
        "frame,time_s,sensor,part,x_m,y_m,z_m,qw,qx,qy,qz,valid"
    );
    assert_eq!(lines.len(), 1 + 60 * 15, "one row per frame and sensor");
    for l in &lines[1..] {
        assert_eq!(l.split(',').count(), 12, "{l}");
    }
    let row: Vec<&str> = lines[1].split(',').collect();
    assert_eq!(row[0], "0");
    assert_eq!(row[1], "0.000000");
    assert_eq!(row[2], take.recording.sensors[0].name);
    assert_eq!(row[3], take.truth.parts[0].name());
    let p = take.recording.sensors[0].positions[0];
    assert!((row[4].parse::<f64>().unwrap() - p.x).abs() < 1e-6);
    let q: Vec<f64> = row[7..11].iter().map(|x| x.parse().unwrap()).collect();
    assert!((q.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-5 && q[0] >= 0.0);
    assert_eq!(row[11], "1");
    // Frame 5, sensor 2 is a dropout: still written, valid 0; time from the rate (60 Hz).
    let dropout: Vec<&str> = lines[1 + 5 * 15 + 2].split(',').collect();
    assert_eq!(
        (dropout[0], dropout[1], dropout[11]),
        ("5", "0.083333", "0")
    );
    // Positions only: empty quaternion cells.
    for s in &mut f.recording.sensors {
        s.orientations = None;
    }
    let text = write_csv(&f.recording, &f.labeling, Y_UP);
    assert!(text.lines().nth(1).unwrap().ends_with(",,,,1"));
}

#[test]
fn skeleton_picture_snapshot() {
    let take = small_take();
    let f = common::fit_truth(&take.recording, &take.truth.parts);
    let svg = render_skeleton(
        &f.recording,
        &f.labeling,
        Some(&f.skeleton),
        Y_UP,
        0,
        "kata (synthetic)",
    );
    for p in Part::ALL {
        assert!(
            svg.contains(&format!(">{}</text>", p.name())),
            "{p} is named"
        );
    }
    insta::assert_snapshot!("skeleton_kata", svg);
}

#[test]
fn step_picture_snapshot() {
    let take = small_take();
    let mut t = clean(&take.recording, None, Handedness::Right);
    let outcome = label_clean(
        &mut t,
        &LabelOptions {
            trace: true,
            ..LabelOptions::default()
        },
    );
    let rec = cleaned_recording(&t);
    let steps: Vec<GraphStep> = outcome
        .trace
        .unwrap()
        .into_iter()
        .map(|s| GraphStep {
            name: s.name,
            decided: s.decided,
            edges: s.edges,
            note: s.note,
        })
        .collect();
    assert!(!steps.is_empty());
    let svg = render_step(&rec, &outcome.labeling, Y_UP, 0, &steps[0], None, 1);
    assert!(svg.contains("decided in this step"));
    insta::assert_snapshot!("step_1", svg);
}
