//! The written BVH's forward kinematics puts every joint where the engine estimated it
//! (within 1 mm), for 6-DOF takes with every segment, with missing segments, in every unit;
//! and its layout follows `cli.md`.
#![allow(clippy::unwrap_used, clippy::print_stdout)]

mod common;

use glam::DVec3;
use kokkaku_export::{BvhOptions, BvhUnit, Poses, write_bvh};
use kokkaku_model::{Axis, Part, SignedAxis};
use kokkaku_synth::{Motion, TakeSpec, generate};

const Y_UP: SignedAxis = SignedAxis::new(Axis::Y, false);

fn fk_error_m(spec: &TakeSpec, unit: BvhUnit) -> f64 {
    let take = generate(spec);
    let f = common::fit_truth(&take.recording, &take.truth.parts);
    let text = write_bvh(
        &f.recording,
        &f.skeleton,
        &BvhOptions {
            unit,
            up: f.labeling.up,
        },
    );
    let bvh = common::parse(&text);
    assert_eq!(
        bvh.frames.len(),
        f.recording.frame_count(),
        "one BVH frame per input frame"
    );
    assert!((bvh.frame_time - 1.0 / spec.rate_hz).abs() < 1e-7);
    let poses = Poses::new(&f.recording, f.labeling.up);
    let scale = unit.per_metre();
    let mut worst: f64 = 0.0;
    for t in 0..bvh.frames.len() {
        let (pos, ends) = bvh.world(t);
        let want = f.skeleton.world_joints(|i| poses.at(i, t));
        let want_ends = f.skeleton.world_end_sites(&want, |i| poses.at(i, t));
        for (part, p) in &want {
            let k = bvh
                .joints
                .iter()
                .position(|j| j.name == part.name())
                .unwrap();
            worst = worst.max(pos[k].distance(*p * scale) / scale);
        }
        for (part, e) in &want_ends {
            let k = bvh
                .joints
                .iter()
                .position(|j| j.name == part.name())
                .unwrap();
            worst = worst.max(ends[k].unwrap().distance(*e * scale) / scale);
        }
    }
    worst
}

#[test]
fn forward_kinematics_of_the_bvh_puts_every_joint_where_the_engine_estimated_it() {
    let mut full = TakeSpec::new(Motion::Kata, 5);
    full.shuffle = true;
    let mut missing = TakeSpec::new(Motion::BonOdori, 6);
    missing.missing = vec![Part::LeftForearm, Part::RightShin];
    let mut turning = TakeSpec::new(Motion::TurnInPlace, 7);
    turning.heading_deg = 0.0;
    for (spec, unit) in [
        (&full, BvhUnit::Centimetres),
        (&missing, BvhUnit::Metres),
        (&turning, BvhUnit::Inches),
    ] {
        let e = fk_error_m(spec, unit);
        println!(
            "{:?} {unit:?}: worst FK error {:.6} mm",
            spec.motion,
            e * 1e3
        );
        assert!(e < 1e-3, "{:?}: {} mm", spec.motion, e * 1e3);
    }
}

#[test]
fn the_layout_follows_the_spec() {
    let mut spec = TakeSpec::new(Motion::Idle, 8);
    spec.frames = 20;
    spec.missing = vec![Part::RightUpperArm];
    let take = generate(&spec);
    let f = common::fit_truth(&take.recording, &take.truth.parts);
    let text = write_bvh(
        &f.recording,
        &f.skeleton,
        &BvhOptions {
            unit: BvhUnit::default(),
            up: Y_UP,
        },
    );
    let bvh = common::parse(&text);
    assert_eq!(bvh.joints[0].name, "hips");
    assert_eq!(bvh.joints[0].offset, DVec3::ZERO);
    assert_eq!(
        bvh.joints[0].channels,
        [
            "Xposition",
            "Yposition",
            "Zposition",
            "Zrotation",
            "Xrotation",
            "Yrotation"
        ]
    );
    for j in &bvh.joints[1..] {
        assert_eq!(
            j.channels,
            ["Zrotation", "Xrotation", "Yrotation"],
            "{}",
            j.name
        );
        assert!(j.name.parse::<Part>().is_ok());
    }
    assert_eq!(bvh.joints.len(), 14, "the missing upper arm is absent");
    let forearm = bvh
        .joints
        .iter()
        .find(|j| j.name == "right_forearm")
        .unwrap();
    assert_eq!(bvh.joints[forearm.parent.unwrap()].name, "chest");
    let ends: Vec<&str> = bvh
        .joints
        .iter()
        .filter(|j| j.end.is_some())
        .map(|j| j.name.as_str())
        .collect();
    assert_eq!(
        ends,
        ["head", "left_hand", "right_hand", "left_foot", "right_foot"]
    );
    assert!(text.starts_with("HIERARCHY\nROOT hips\n{\n\tOFFSET 0.000000 0.000000 0.000000\n"));
    assert!(text.contains("\nMOTION\nFrames: 20\nFrame Time: 0.01666667\n"));
    // Deterministic: the same input gives the same bytes.
    let again = write_bvh(
        &f.recording,
        &f.skeleton,
        &BvhOptions {
            unit: BvhUnit::default(),
            up: Y_UP,
        },
    );
    assert_eq!(text, again);
}

/// Positions-only takes: sensor positions stand in for the joints; rotations are swing only
/// (a segment with one child) or a two-vector frame (hips, chest), so every bone of the
/// written BVH points where the sensors do, at the bone lengths of the reference frame.
#[test]
fn positions_only_takes_follow_the_sensor_directions() {
    let mut spec = TakeSpec::new(Motion::Kata, 9);
    spec.frames = 120;
    let mut take = generate(&spec);
    for s in &mut take.recording.sensors {
        s.orientations = None;
    }
    let f = common::fit_truth(&take.recording, &take.truth.parts);
    assert!(f.skeleton.positions_only);
    let text = write_bvh(
        &f.recording,
        &f.skeleton,
        &BvhOptions {
            unit: BvhUnit::Metres,
            up: Y_UP,
        },
    );
    let bvh = common::parse(&text);
    let poses = Poses::new(&f.recording, Y_UP);
    let mut worst_deg: f64 = 0.0;
    for t in (0..120).step_by(7) {
        let (pos, _) = bvh.world(t);
        let want = f.skeleton.world_joints(|i| poses.at(i, t));
        let at = |name: &str| bvh.joints.iter().position(|j| j.name == name).unwrap();
        assert!(
            pos[0].distance(want[0].1) < 1e-5,
            "the root follows the hips sensor"
        );
        for j in &f.skeleton.joints {
            // The first child of a segment (and every only child) points exactly.
            if f.skeleton.children_of(j.parent).first() != Some(&j.part) {
                continue;
            }
            let got = pos[at(j.part.name())] - pos[at(j.parent.name())];
            let w = |p: Part| want.iter().find(|x| x.0 == p).unwrap().1;
            let dir = w(j.part) - w(j.parent);
            worst_deg = worst_deg.max(got.angle_between(dir).to_degrees());
        }
    }
    assert!(
        worst_deg < 0.01,
        "bones point where the sensors do: {worst_deg}°"
    );
}
