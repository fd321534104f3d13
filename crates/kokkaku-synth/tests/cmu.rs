//! Real motion: the project's copies of the CMU clips parse, map onto our parts, and give
//! takes whose truth is rigid and whose left and right are the performer's own.

use std::path::PathBuf;

use glam::DVec3;
use kokkaku_model::Part;
use kokkaku_synth::cmu::{self, CmuSpec};

fn clip(name: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/sources/cmu")
        .join(format!("{name}.bvh"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn clips_parse_with_their_frame_counts_and_joint_names() {
    for (name, frames) in [("131_01", 994), ("131_02", 1247), ("131_03", 1102)] {
        let b = cmu::parse(&clip(name)).unwrap();
        assert_eq!(b.frames.len(), frames, "{name}");
        assert_eq!(b.joints.len(), 31, "{name}");
        assert!((b.frame_time - 1.0 / 120.0).abs() < 1e-6);
        let map = cmu::map_joints(&b).unwrap();
        let name_of = |p: Part| b.joints[map[p.index()]].name.as_str();
        assert_eq!(name_of(Part::Chest), "Chest2");
        assert_eq!(name_of(Part::LeftUpperArm), "LeftShoulder");
        assert_eq!(name_of(Part::LeftThigh), "LeftHip");
        assert_eq!(name_of(Part::RightFoot), "RightAnkle");
        assert_eq!(name_of(Part::RightHand), "RightWrist");
    }
}

#[test]
fn virtual_sensors_have_rigid_truth_and_a_human_size() {
    for name in ["131_01", "131_02", "131_03"] {
        let mut spec = CmuSpec::new(name, 7);
        spec.shuffle = true;
        spec.missing = vec![Part::LeftForearm, Part::RightShin];
        let t = cmu::generate(&clip(name), &spec).unwrap();
        let rec = &t.recording;
        rec.check_invariants().unwrap();
        assert_eq!(rec.sensors.len(), 13);
        assert_eq!(rec.frame_count(), 180);
        assert_eq!(rec.frame_rate, Some(30.0));
        let mut parts = t.truth.parts.clone();
        parts.sort();
        assert_eq!(parts.len(), 13);
        assert!(!parts.contains(&Part::LeftForearm));
        for (s, st) in rec.sensors.iter().zip(&t.truth.sensors) {
            // Every sensor carries at least its own joint; its distance to it never changes.
            assert!(
                st.joints_local
                    .contains_key(kokkaku_synth::joint_name(st.part))
            );
            let o = s.orientations.as_ref().unwrap();
            for (joint, local) in &st.joints_local {
                for ((p, q), truth) in s.positions.iter().zip(o).zip(&t.truth.joints[joint]) {
                    let carried = *p + *q * *local;
                    assert!((carried - *truth).length() < 2e-3, "{name} {joint}");
                }
            }
        }
        let j = &t.truth.joints;
        let stature = j["neck"][0].y - t.truth.floor_y;
        assert!((1.2..1.8).contains(&stature), "{name}: neck at {stature} m");
        let thigh = (j["left_hip"][0] - j["left_knee"][0]).length();
        assert!((0.3..0.5).contains(&thigh), "{name}: thigh {thigh} m");
        // Within a tracker's range of the transmitter, far enough for a flip to be a real
        // jump.
        for s in &rec.sensors {
            for p in &s.positions {
                assert!((0.3..2.5).contains(&p.length()), "{name}: {} m", p.length());
            }
        }
    }
}

#[test]
fn the_walker_walks_forward_with_left_on_its_left() {
    let t = cmu::generate(&clip("131_01"), &CmuSpec::new("131_01", 1)).unwrap();
    let j = &t.truth.joints;
    let n = j["hips"].len();
    let mut agree = 0;
    let mut moving = 0;
    for f in 10..n {
        let v = j["hips"][f] - j["hips"][f - 10];
        let v = DVec3::new(v.x, 0.0, v.z);
        if v.length() < 0.05 {
            continue;
        }
        moving += 1;
        // Right-handed, y up: left = up × forward, so forward = left × up.
        let left = j["left_hip"][f] - j["right_hip"][f];
        let forward = DVec3::new(left.x, 0.0, left.z).cross(DVec3::Y);
        if forward.dot(v) > 0.0 {
            agree += 1;
        }
    }
    assert!(moving > 100, "{moving}");
    // Pelvis rotation in the gait and the start and stop blur single frames; a mirrored
    // take would agree in a small minority.
    assert!(agree * 4 > moving * 3, "{agree} of {moving}");
}

#[test]
fn a_clip_without_the_needed_joints_is_an_error() {
    let text = clip("131_01").replace("JOINT Head", "JOINT Kopf");
    let e = cmu::generate(&text, &CmuSpec::new("x", 1)).unwrap_err();
    assert!(e.message.contains("head"), "{e}");
    let mut spec = CmuSpec::new("x", 1);
    spec.start = 5000;
    assert!(cmu::generate(&clip("131_01"), &spec).is_err());
}

mod fuzz {
    use kokkaku_synth::cmu;
    use proptest::prelude::*;

    const TINY: &str = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition \
        Yposition Zposition Zrotation Yrotation Xrotation\n JOINT Chest\n {\n  OFFSET 0 2 0\n  \
        CHANNELS 3 Zrotation Yrotation Xrotation\n  End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\n\
        MOTION\nFrames: 2\nFrame Time: 0.5\n1 2 3 0 0 0 0 0 0\n1 2 3 90 0 0 0 0 0\n";

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// Damaged files are errors (or, by luck, still files), never panics.
        #[test]
        fn damaged_bvh_never_panics(at in 0usize..TINY.len(), len in 0usize..8, junk in "[ -~\n]{0,6}") {
            let end = (at + len).min(TINY.len());
            let damaged = format!("{}{junk}{}", &TINY[..at], &TINY[end..]);
            if let Ok(b) = cmu::parse(&damaged) {
                for f in 0..b.frames.len() {
                    prop_assert_eq!(b.pose(f).len(), b.joints.len());
                }
            }
        }

        #[test]
        fn arbitrary_text_never_panics(text in "[ -~\n{}]{0,200}") {
            let _ = cmu::parse(&text);
            let _ = cmu::generate(&text, &cmu::CmuSpec::new("x", 1));
        }
    }
}
