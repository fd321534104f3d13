//! The written BVH's forward kinematics puts every joint where the engine estimated it
//! (within 1 mm), for 6-DOF takes with every segment, with missing segments (absent, and as
//! virtual joints), in every unit; and its layout follows `cli.md`.
#![allow(clippy::unwrap_used, clippy::print_stdout)]

mod common;

use glam::DVec3;
use kokkaku_export::{BvhOptions, BvhUnit, MissingParts, Poses, write_bvh};
use kokkaku_model::{Axis, Part, SignedAxis};
use kokkaku_synth::{Motion, TakeSpec, generate};

const Y_UP: SignedAxis = SignedAxis::new(Axis::Y, false);

fn fk_error_m(spec: &TakeSpec, unit: BvhUnit, missing: MissingParts) -> f64 {
    let take = generate(spec);
    let f = common::fit_truth(&take.recording, &take.truth.parts);
    let text = write_bvh(
        &f.recording,
        &f.skeleton,
        &BvhOptions {
            unit,
            up: f.labeling.up,
            missing,
        },
    );
    let bvh = common::parse(&text);
    assert_eq!(
        bvh.joints.len(),
        f.skeleton.tree(missing).len(),
        "one BVH joint per joint of the tree"
    );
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
        let want = f.skeleton.world_joints_with(missing, |i| poses.at(i, t));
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
    // The other segment of each limb missing: virtual joints on the chest and the hips.
    let mut proximal = TakeSpec::new(Motion::WalkCircle, 8);
    proximal.missing = vec![Part::RightUpperArm, Part::LeftThigh];
    for (spec, unit, mode) in [
        (&full, BvhUnit::Centimetres, MissingParts::Absent),
        (&full, BvhUnit::Centimetres, MissingParts::Virtual),
        (&missing, BvhUnit::Metres, MissingParts::Absent),
        (&missing, BvhUnit::Metres, MissingParts::Virtual),
        (&missing, BvhUnit::Inches, MissingParts::Virtual),
        (&proximal, BvhUnit::Centimetres, MissingParts::Virtual),
        (&turning, BvhUnit::Inches, MissingParts::Absent),
    ] {
        let e = fk_error_m(spec, unit, mode);
        println!(
            "{:?} {unit:?} {mode:?}: worst FK error {:.6} mm",
            spec.motion,
            e * 1e3
        );
        assert!(e < 1e-3, "{:?} {mode:?}: {} mm", spec.motion, e * 1e3);
    }
}

/// With virtual joints, a missing segment is a joint named by its part between the parent
/// and the child, whose local rotation is a swing (no twist about its own bone); the default
/// output has no trace of it, and a take without missing segments is the same either way.
#[test]
fn virtual_joints_stand_for_the_missing_segments() {
    let mut spec = TakeSpec::new(Motion::BonOdori, 12);
    spec.frames = 120;
    spec.missing = vec![Part::RightUpperArm, Part::LeftForearm, Part::RightShin];
    let take = generate(&spec);
    let f = common::fit_truth(&take.recording, &take.truth.parts);
    let write = |missing| {
        write_bvh(
            &f.recording,
            &f.skeleton,
            &BvhOptions {
                unit: BvhUnit::Centimetres,
                up: Y_UP,
                missing,
            },
        )
    };
    let absent = common::parse(&write(MissingParts::Absent));
    let text = write(MissingParts::Virtual);
    let virt = common::parse(&text);
    assert_eq!(absent.joints.len(), 12);
    assert_eq!(virt.joints.len(), 15, "every part a joint");
    let at = |b: &common::Bvh, name: &str| b.joints.iter().position(|j| j.name == name).unwrap();
    let parent =
        |b: &common::Bvh, name: &str| b.joints[b.joints[at(b, name)].parent.unwrap()].name.clone();
    assert_eq!(parent(&absent, "right_forearm"), "chest");
    assert_eq!(parent(&virt, "right_upper_arm"), "chest");
    assert_eq!(parent(&virt, "right_forearm"), "right_upper_arm");
    assert_eq!(parent(&virt, "left_forearm"), "left_upper_arm");
    assert_eq!(parent(&virt, "left_hand"), "left_forearm");
    assert_eq!(parent(&virt, "right_shin"), "right_thigh");
    assert_eq!(parent(&virt, "right_foot"), "right_shin");
    assert!(virt.joints[at(&virt, "right_shin")].end.is_none());
    assert!(virt.joints[at(&virt, "right_foot")].end.is_some());
    // The child hangs at the fit's length along the virtual bone.
    for j in f
        .skeleton
        .joints
        .iter()
        .filter(|j| j.virtual_joint.is_some())
    {
        let v = j.virtual_joint.unwrap();
        let offset = virt.joints[at(&virt, j.part.name())].offset;
        assert!(
            (offset.length() - v.length * 100.0).abs() < 1e-5,
            "{}: {} cm vs {} m",
            j.part,
            offset.length(),
            v.length
        );
    }
    // A swing about the rest direction: the virtual bone's own axis does not turn.
    for name in ["right_upper_arm", "left_forearm", "right_shin"] {
        let k = at(&virt, name);
        let child = virt
            .joints
            .iter()
            .position(|j| j.parent == Some(k))
            .unwrap();
        let bone = virt.joints[child].offset.normalize();
        let first: usize = virt.joints[..k].iter().map(|j| j.channels.len()).sum();
        for frame in &virt.frames {
            let [z, x, y] = [frame[first], frame[first + 1], frame[first + 2]].map(f64::to_radians);
            let local = glam::DQuat::from_rotation_z(z)
                * glam::DQuat::from_rotation_x(x)
                * glam::DQuat::from_rotation_y(y);
            // The twist about the bone: the rotation's vector part along it.
            let twist = glam::DVec3::new(local.x, local.y, local.z).dot(bone);
            assert!(twist.abs() < 1e-6, "{name}: twist {twist}");
        }
    }
    // A take with every segment: the same bytes whichever the option.
    let mut full = TakeSpec::new(Motion::Kata, 13);
    full.frames = 60;
    let take = generate(&full);
    let f = common::fit_truth(&take.recording, &take.truth.parts);
    let both: Vec<String> = [MissingParts::Absent, MissingParts::Virtual]
        .into_iter()
        .map(|missing| {
            write_bvh(
                &f.recording,
                &f.skeleton,
                &BvhOptions {
                    unit: BvhUnit::Centimetres,
                    up: Y_UP,
                    missing,
                },
            )
        })
        .collect();
    assert_eq!(both[0], both[1]);
}

/// Positions-only takes have no sensor frame to hold a virtual joint: missing parts stay
/// absent with the option too.
#[test]
fn positions_only_takes_keep_missing_parts_absent() {
    let mut spec = TakeSpec::new(Motion::Kata, 14);
    spec.frames = 60;
    spec.missing = vec![Part::LeftForearm];
    let mut take = generate(&spec);
    for s in &mut take.recording.sensors {
        s.orientations = None;
    }
    let f = common::fit_truth(&take.recording, &take.truth.parts);
    let write = |missing| {
        write_bvh(
            &f.recording,
            &f.skeleton,
            &BvhOptions {
                unit: BvhUnit::Centimetres,
                up: Y_UP,
                missing,
            },
        )
    };
    assert_eq!(write(MissingParts::Absent), write(MissingParts::Virtual));
    assert_eq!(
        common::parse(&write(MissingParts::Virtual)).joints.len(),
        14
    );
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
            missing: kokkaku_export::MissingParts::Absent,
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
            missing: kokkaku_export::MissingParts::Absent,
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
            missing: kokkaku_export::MissingParts::Absent,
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

/// A spanning joint whose two sensors are never valid together has no two-point fit: no
/// virtual joint is made of it, and the virtual BVH is the absent one, every number finite.
#[test]
fn a_missing_segment_without_a_fit_stays_absent() {
    let mut spec = TakeSpec::new(Motion::Kata, 15);
    spec.frames = 60;
    spec.missing = vec![Part::LeftForearm];
    let take = generate(&spec);
    let mut f = common::fit_truth(&take.recording, &take.truth.parts);
    let hand = f.labeling.sensor_of(Part::LeftHand).unwrap();
    let arm = f.labeling.sensor_of(Part::LeftUpperArm).unwrap();
    // The hand valid only where the upper arm is not.
    for t in 0..f.recording.frame_count() {
        let even = t % 2 == 0;
        f.recording.sensors[hand].valid[t] = even;
        f.recording.sensors[arm].valid[t] = !even;
    }
    let skeleton = kokkaku_engine::skeleton_of(&f.recording, &f.labeling).unwrap();
    assert!(
        skeleton
            .joint(Part::LeftHand)
            .unwrap()
            .virtual_joint
            .is_none()
    );
    let write = |missing| {
        write_bvh(
            &f.recording,
            &skeleton,
            &BvhOptions {
                unit: BvhUnit::Centimetres,
                up: Y_UP,
                missing,
            },
        )
    };
    let text = write(MissingParts::Virtual);
    assert_eq!(text, write(MissingParts::Absent));
    assert!(!text.contains("NaN") && !text.contains("inf"));
}
