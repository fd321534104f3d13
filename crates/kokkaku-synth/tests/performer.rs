//! The synthetic performer's promises: determinism, exact and rigid truth, anthropometry,
//! the sense of left and right, motions that do what they say, and artefacts that spoil the
//! recording but never the truth.

#![allow(clippy::needless_range_loop)] // frames index several joint tracks at once

use glam::DVec3;
use kokkaku_model::Part;
use kokkaku_synth::{ArtefactKind, Artefacts, Body, Motion, TakeSpec, Truth, generate, joint_name};
use proptest::prelude::*;

fn spec(motion: Motion, seed: u64) -> TakeSpec {
    TakeSpec {
        frames: 240,
        ..TakeSpec::new(motion, seed)
    }
}

/// The performer's forward direction (horizontal) at frame `i`, from the hip joints.
fn forward(truth: &Truth, i: usize) -> DVec3 {
    let left = truth.joints["left_hip"][i] - truth.joints["right_hip"][i];
    DVec3::new(left.x, 0.0, left.z).normalize().cross(DVec3::Y)
}

fn heading_deg(truth: &Truth, i: usize) -> f64 {
    let f = forward(truth, i);
    f.x.atan2(f.z).to_degrees()
}

fn up_of(truth: &Truth, joint: &str, i: usize) -> f64 {
    truth.joints[joint][i].y - truth.floor_y
}

#[test]
fn same_seed_same_take_other_seed_other_take() {
    for m in Motion::ALL {
        let mut s = spec(m, 11);
        s.shuffle = true;
        s.artefacts.noise_mm = 1.0;
        s.artefacts.flips = 1;
        let a = generate(&s);
        let b = generate(&s);
        assert_eq!(a.recording, b.recording, "{m:?}");
        assert_eq!(a.truth.to_yaml(), b.truth.to_yaml(), "{m:?}");
        s.seed = 12;
        let c = generate(&s);
        assert_ne!(a.recording, c.recording, "{m:?}");
    }
}

/// Every sensor's truth joints, carried by its recorded pose, land on the truth joint centre
/// at every frame: the sensor is rigid on its segment, and the joint between two segments is
/// at a constant place in both sensors' frames.
fn assert_rigid(truth: &Truth, rec: &kokkaku_model::Recording, tol: f64) {
    for (s, st) in rec.sensors.iter().zip(&truth.sensors) {
        let o = s.orientations.as_ref().expect("orientations");
        assert!(!st.joints_local.is_empty());
        for (joint, local) in &st.joints_local {
            for (k, &f) in truth.joint_frames.iter().enumerate() {
                let p = s.positions[f] + o[f] * *local;
                let d = (p - truth.joints[joint][k]).length();
                assert!(d < tol, "{} {joint} frame {f}: {d}", st.name);
            }
        }
    }
}

#[test]
fn truth_is_exact_and_rigid_for_every_motion() {
    for m in Motion::ALL {
        let mut s = spec(m, 5);
        s.shuffle = true;
        let t = generate(&s);
        t.recording.check_invariants().unwrap();
        assert_rigid(&t.truth, &t.recording, 1e-9);
        // Bone lengths stay constant.
        let j = &t.truth.joints;
        for (a, b) in [
            ("left_knee", "left_ankle"),
            ("right_hip", "right_knee"),
            ("left_shoulder", "left_elbow"),
            ("right_elbow", "right_wrist"),
            ("spine", "neck"),
        ] {
            let l0 = (j[a][0] - j[b][0]).length();
            for i in 0..j[a].len() {
                assert!(
                    ((j[a][i] - j[b][i]).length() - l0).abs() < 1e-9,
                    "{m:?} {a}-{b}"
                );
            }
        }
        // Sensors are never on the joints of their own segment.
        for (sen, st) in t.recording.sensors.iter().zip(&t.truth.sensors) {
            for joint in st.joints_local.keys() {
                let d = (sen.positions[0] - j[joint][0]).length();
                assert!(d > 0.02, "{m:?} {} on {joint}: {d}", st.name);
            }
        }
    }
}

#[test]
fn truth_file_round_trips_and_is_small() {
    let mut s = spec(Motion::Kata, 9);
    s.frames = 400;
    s.artefacts.dropouts = 3;
    let t = generate(&s);
    let y = t.truth.to_yaml();
    assert!(y.len() < 40_000, "{} bytes", y.len());
    let back = Truth::from_yaml(&y).unwrap();
    assert_eq!(back.parts, t.truth.parts);
    assert_eq!(back.artefacts, t.truth.artefacts);
    assert!(back.joint_frames.len() <= kokkaku_synth::TRUTH_FRAMES);
    assert_eq!(back.joint_frames[0], 0);
    for (k, &f) in back.joint_frames.iter().enumerate() {
        for (name, v) in &back.joints {
            assert!((v[k] - t.truth.joints[name][f]).length() < 1e-4);
        }
    }
    // The rounded file truth still carries the sensors onto the joints (clean take).
    let clean = generate(&spec(Motion::Kata, 9));
    let back = Truth::from_yaml(&clean.truth.to_yaml()).unwrap();
    assert_rigid(&back, &clean.recording, 5e-4);
    assert!(Truth::from_yaml("info: {}\n").is_err());
}

#[test]
fn segment_lengths_scale_with_height() {
    let (a, b) = (Body::new(1.45), Body::new(1.90));
    for p in Part::ALL {
        let r = b.length(p) / a.length(p);
        assert!((r - 1.90 / 1.45).abs() < 1e-9, "{p}");
    }
    for h in [1.45, 1.70, 1.90] {
        let t = generate(&TakeSpec {
            height_m: h,
            ..spec(Motion::Idle, 1)
        });
        let j = &t.truth.joints;
        let shin = (j["left_knee"][0] - j["left_ankle"][0]).length();
        assert!((shin / h - 0.246).abs() < 1e-3, "{h}: {shin}");
        let top = up_of(&t.truth, "neck", 0);
        assert!((top / h - 0.870).abs() < 0.02, "{h}: neck at {top}");
    }
}

#[test]
fn left_is_plus_x_when_facing_plus_z() {
    let mut s = spec(Motion::Idle, 2);
    s.heading_deg = 0.0;
    let t = generate(&s);
    let f = forward(&t.truth, 0);
    assert!(f.z > 0.99, "{f}");
    let j = &t.truth.joints;
    assert!(j["left_hip"][0].x > j["right_hip"][0].x + 0.1);
    assert!(j["left_wrist"][0].x > j["right_wrist"][0].x + 0.3);
    let x = |p: Part| {
        let i = t.truth.parts.iter().position(|q| *q == p).unwrap();
        t.recording.sensors[i].positions[0].x
    };
    assert!(x(Part::LeftHand) > x(Part::RightHand) + 0.3);
    assert!(x(Part::LeftFoot) > x(Part::RightFoot));
    // Facing the transmitter (the default) turns left to −x, and the performer is in front
    // of the transmitter (at +z) either way.
    let t2 = generate(&spec(Motion::Idle, 2));
    assert!(forward(&t2.truth, 0).z < -0.99);
    assert!(t2.truth.joints["left_hip"][0].x < t2.truth.joints["right_hip"][0].x);
    for t in [&t, &t2] {
        assert!(t.truth.joints["hips"].iter().all(|p| p.z > 0.5));
    }
}

#[test]
fn idle_moves_little() {
    let t = generate(&spec(Motion::Idle, 3));
    let h = &t.truth.joints["hips"];
    let mean = h.iter().copied().sum::<DVec3>() / h.len() as f64;
    let max = h.iter().map(|p| (*p - mean).length()).fold(0.0, f64::max);
    assert!(max < 0.03, "{max}");
    let w = &t.truth.joints["left_wrist"];
    let spread = w.iter().map(|p| (*p - w[0]).length()).fold(0.0, f64::max);
    assert!(spread < 0.1, "{spread}");
}

#[test]
fn lie_down_starts_upright_and_ends_with_the_head_near_the_floor() {
    let t = generate(&TakeSpec {
        frames: 300,
        rate_hz: 30.0,
        ..spec(Motion::LieDown, 4)
    });
    let n = t.truth.joint_frames.len();
    assert!(up_of(&t.truth, "neck", 0) > 1.2);
    assert!(
        up_of(&t.truth, "neck", n - 1) < 0.25,
        "{}",
        up_of(&t.truth, "neck", n - 1)
    );
    assert!(up_of(&t.truth, "hips", n - 1) < 0.2);
    // Nothing goes through the floor.
    for (name, v) in &t.truth.joints {
        assert!(v.iter().all(|p| p.y > t.truth.floor_y), "{name}");
    }
    // Half-way it sits: hips low, head still up.
    let mid = (0.45 * n as f64) as usize;
    assert!(up_of(&t.truth, "hips", mid) < 0.3 && up_of(&t.truth, "neck", mid) > 0.6);
}

#[test]
fn turn_in_place_covers_every_heading_and_stays_put() {
    let t = generate(&spec(Motion::TurnInPlace, 5));
    let mut octants = [false; 8];
    for i in 0..t.truth.joint_frames.len() {
        let h = heading_deg(&t.truth, i).rem_euclid(360.0);
        octants[(h / 45.0) as usize % 8] = true;
    }
    assert!(octants.iter().all(|o| *o), "{octants:?}");
    let h = &t.truth.joints["hips"];
    assert!(h.iter().all(|p| (*p - h[0]).length() < 0.1));
}

#[test]
fn kata_turns_punches_and_kicks() {
    let t = generate(&TakeSpec {
        frames: 600,
        ..spec(Motion::Kata, 6)
    });
    let n = t.truth.joint_frames.len();
    let hs: Vec<f64> = (0..n).map(|i| heading_deg(&t.truth, i)).collect();
    // Turns of at least 90° within 1.5 s somewhere.
    let w = 90;
    let turned = (0..n - w).any(|i| {
        let d = (hs[i + w] - hs[i]).rem_euclid(360.0);
        (60.0..=300.0).contains(&d)
    });
    assert!(turned);
    let j = &t.truth.joints;
    // A punch: a wrist at shoulder height far in front of its shoulder.
    let punch = (0..n).any(|i| {
        let f = forward(&t.truth, i);
        ["left", "right"].iter().any(|s| {
            let sh = j[&format!("{s}_shoulder")][i];
            let wr = j[&format!("{s}_wrist")][i];
            (wr - sh).dot(f) > 0.4 && (wr.y - sh.y).abs() < 0.15
        })
    });
    assert!(punch);
    // A kick: an ankle raised above knee height of standing.
    let kick = (0..n).any(|i| {
        up_of(&t.truth, "left_ankle", i) > 0.45 || up_of(&t.truth, "right_ankle", i) > 0.45
    });
    assert!(kick);
}

#[test]
fn walks_turn_round_and_circles_are_circles() {
    let t = generate(&TakeSpec {
        frames: 600,
        ..spec(Motion::WalkBackForth, 7)
    });
    let n = t.truth.joint_frames.len();
    let f0 = forward(&t.truth, 0);
    assert!(
        (0..n).any(|i| forward(&t.truth, i).dot(f0) < -0.95),
        "no 180° turn"
    );
    let h = &t.truth.joints["hips"];
    let travel = h.iter().map(|p| (*p - h[0]).length()).fold(0.0, f64::max);
    assert!(travel > 1.2, "{travel}");

    let t = generate(&TakeSpec {
        frames: 900,
        ..spec(Motion::WalkCircle, 7)
    });
    let h = &t.truth.joints["hips"];
    // The circle through three points a quarter-lap apart has the path's radius.
    let flat = |p: DVec3| glam::DVec2::new(p.x, p.z);
    for i in [0, 100, 300] {
        let (a, b, c) = (flat(h[i]), flat(h[i + 150]), flat(h[i + 300]));
        let area2 = (b - a).perp_dot(c - a).abs();
        let r = (b - a).length() * (c - b).length() * (a - c).length() / (2.0 * area2);
        assert!((r - 1.1).abs() < 0.1, "{r}");
    }
}

#[test]
fn bon_odori_raises_the_arms_and_claps() {
    let t = generate(&spec(Motion::BonOdori, 8));
    let j = &t.truth.joints;
    let n = j["neck"].len();
    assert!((0..n).any(|i| j["left_wrist"][i].y > j["neck"][i].y + 0.2));
    assert!((0..n).any(|i| (j["left_wrist"][i] - j["right_wrist"][i]).length() < 0.2));
}

#[test]
fn arms_behind_keeps_the_hands_behind_the_hips() {
    let t = generate(&spec(Motion::ArmsBehind, 9));
    let j = &t.truth.joints;
    for i in 0..j["hips"].len() {
        let f = forward(&t.truth, i);
        for w in ["left_wrist", "right_wrist"] {
            assert!((j[w][i] - j["hips"][i]).dot(f) < -0.05, "{w} frame {i}");
        }
    }
}

#[test]
fn shuffled_and_anonymous_takes_do_not_leak_the_part() {
    let mut s = spec(Motion::Idle, 10);
    s.shuffle = true;
    s.anonymous = true;
    s.missing = vec![Part::LeftForearm, Part::RightShin];
    let t = generate(&s);
    assert_eq!(t.recording.sensors.len(), 13);
    assert_ne!(t.truth.parts, s.present());
    let mut sorted = t.truth.parts.clone();
    sorted.sort();
    assert_eq!(sorted, s.present());
    for sen in &t.recording.sensors {
        assert!(
            sen.name.starts_with("ch") && sen.name.len() == 4,
            "{}",
            sen.name
        );
    }
    let plain = generate(&TakeSpec {
        shuffle: true,
        ..spec(Motion::Idle, 10)
    });
    let names: Vec<&str> = plain
        .recording
        .sensors
        .iter()
        .map(|s| s.name.as_str())
        .collect();
    assert_eq!(names[0], "S1");
    assert_eq!(names[14], "S15");
    assert!(!plain.truth.joints.contains_key("left_hand"));
    assert!(plain.truth.joints.contains_key(joint_name(Part::LeftHand)));
}

#[test]
fn artefacts_spoil_the_recording_but_never_the_truth() {
    let clean = generate(&spec(Motion::WalkCircle, 12));
    let mut s = spec(Motion::WalkCircle, 12);
    s.artefacts = Artefacts {
        noise_mm: 2.0,
        angle_noise_deg: 0.5,
        dropouts: 5,
        frozen: 3,
        flips: 2,
        drift: 0.02,
    };
    let t = generate(&s);
    assert_eq!(t.truth.joints, clean.truth.joints);
    assert_eq!(t.truth.sensors, clean.truth.sensors);
    t.recording.check_invariants().unwrap();
    assert!(t.recording.sensors.iter().all(|s| s.invalid_count() == 0));
    let kinds = |k| t.truth.artefacts.iter().filter(|e| e.kind == k).count();
    assert_eq!(kinds(ArtefactKind::Zero), 5);
    assert_eq!(kinds(ArtefactKind::Frozen), 3);
    assert_eq!(kinds(ArtefactKind::Flip), 2);
    for e in &t.truth.artefacts {
        let p = &t.recording.sensors[e.sensor].positions;
        let o = t.recording.sensors[e.sensor].orientations.as_ref().unwrap();
        match e.kind {
            ArtefactKind::Zero => {
                assert!((e.start..e.start + e.frames).all(|f| p[f] == DVec3::ZERO));
                assert!(o[e.start] == glam::DQuat::IDENTITY);
            }
            ArtefactKind::Flip => {
                // Later bursts may overwrite a flip's first sample; the jump is still real.
                let c = clean.recording.sensors[e.sensor].positions[e.start];
                assert!(
                    c.length() > 0.5,
                    "the performer is away from the transmitter"
                );
            }
            ArtefactKind::Frozen => {}
        }
    }
    // Noise of the right size: compare a sensor away from any burst.
    let hit: Vec<usize> = t.truth.artefacts.iter().map(|e| e.sensor).collect();
    let k = (0..15).find(|k| !hit.contains(k)).unwrap();
    let d: Vec<f64> = (0..10)
        .map(|f| {
            (t.recording.sensors[k].positions[f] - clean.recording.sensors[k].positions[f]).length()
        })
        .collect();
    assert!(d.iter().all(|x| *x > 1e-4 && *x < 0.3), "{d:?}");
}

#[test]
fn flips_are_sign_jumps_about_the_transmitter() {
    let clean = generate(&spec(Motion::Idle, 13));
    let mut s = spec(Motion::Idle, 13);
    s.artefacts.flips = 1;
    let t = generate(&s);
    let e = &t.truth.artefacts[0];
    let (a, b) = (
        &t.recording.sensors[e.sensor],
        &clean.recording.sensors[e.sensor],
    );
    for f in e.start..e.start + e.frames {
        assert_eq!(a.positions[f], -b.positions[f]);
    }
    let jump = (a.positions[e.start] - a.positions[e.start - 1]).length();
    assert!(jump > 0.1, "{jump}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn any_take_is_consistent(
        seed in 0u64..1_000_000,
        motion in 0usize..8,
        height in 1.45f64..1.90,
        rate in prop::sample::select(vec![30.0, 50.0, 60.0, 100.0, 120.0, 240.0]),
        heading in 0.0f64..360.0,
        drop_arm in prop::option::of(0usize..2),
        drop_leg in prop::option::of(0usize..2),
    ) {
        let mut missing = Vec::new();
        if let Some(k) = drop_arm {
            missing.push([Part::LeftUpperArm, Part::RightForearm][k]);
        }
        if let Some(k) = drop_leg {
            missing.push([Part::LeftShin, Part::RightThigh][k]);
        }
        let s = TakeSpec {
            motion: Motion::ALL[motion],
            height_m: height,
            rate_hz: rate,
            frames: 60,
            heading_deg: heading,
            shuffle: true,
            missing: missing.clone(),
            ..TakeSpec::new(Motion::Idle, seed)
        };
        let t = generate(&s);
        prop_assert!(t.recording.check_invariants().is_ok());
        prop_assert_eq!(t.recording.sensors.len(), 15 - missing.len());
        assert_rigid(&t.truth, &t.recording, 1e-9);
        let back = Truth::from_yaml(&t.truth.to_yaml()).unwrap();
        prop_assert_eq!(back.parts, t.truth.parts);
    }
}

#[test]
fn the_performer_stays_within_tracker_range_of_the_transmitter() {
    for m in Motion::ALL {
        for heading in [0.0, 180.0] {
            let t = generate(&TakeSpec {
                frames: 900,
                heading_deg: heading,
                ..spec(m, 14)
            });
            for s in &t.recording.sensors {
                for p in &s.positions {
                    let r = p.length();
                    assert!((0.2..2.2).contains(&r), "{m:?} {heading}: {r} m");
                }
            }
        }
    }
}

/// Eigenvalues, ascending, of a symmetric 3×3 matrix (the trigonometric closed form).
fn symmetric_eigenvalues(m: glam::DMat3) -> [f64; 3] {
    let a = |r: usize, c: usize| m.col(c)[r];
    let p1 = a(0, 1).powi(2) + a(0, 2).powi(2) + a(1, 2).powi(2);
    let q = (a(0, 0) + a(1, 1) + a(2, 2)) / 3.0;
    let p2 = (a(0, 0) - q).powi(2) + (a(1, 1) - q).powi(2) + (a(2, 2) - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    if p < 1e-300 {
        return [q; 3];
    }
    let b = (m - glam::DMat3::from_diagonal(DVec3::splat(q))) * (1.0 / p);
    let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let hi = q + 2.0 * p * phi.cos();
    let lo = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
    [lo, 3.0 * q - hi - lo, hi]
}

/// How a joint turns over a take, from the two segments' sensors: the eigenvalues of
/// `I − Q̄ᵀQ̄` (Q the child's rotation in the parent's frame, Q̄ its mean over frames). The
/// eigenvalue along a direction is the mean square angle turned about the axes across it, so
/// a joint that turns about at least two axes has all three well above zero, a hinge two.
fn joint_spread(rec: &kokkaku_model::Recording, parent: usize, child: usize) -> [f64; 3] {
    let (op, oc) = (
        rec.sensors[parent]
            .orientations
            .as_ref()
            .expect("orientations"),
        rec.sensors[child]
            .orientations
            .as_ref()
            .expect("orientations"),
    );
    let n = op.len() as f64;
    let mean = op
        .iter()
        .zip(oc)
        .map(|(p, c)| glam::DMat3::from_quat(p.inverse() * *c))
        .fold(glam::DMat3::ZERO, |a, b| a + b)
        * (1.0 / n);
    symmetric_eigenvalues(glam::DMat3::IDENTITY - mean.transpose() * mean)
}

/// Real performers never hold a joint still: in every motion, even the shortest committed
/// take (5 s), every joint turns about at least two axes by a couple of degrees (wrists and
/// ankles included), elbows and knees at least about their hinge, so that a joint fit finds
/// every centre: 1.5 times the spread below which `kokkaku-engine` calls a direction free
/// (2e-4 rad²; the least over these takes is about 3.5e-4).
#[test]
fn every_joint_turns_about_two_axes_and_every_hinge_bends() {
    let floor = 3e-4;
    for m in Motion::ALL {
        for seed in 0..4 {
            let t = generate(&TakeSpec {
                frames: 150,
                rate_hz: 30.0,
                ..TakeSpec::new(m, 40 + seed)
            });
            let index = |p: Part| t.truth.parts.iter().position(|&q| q == p).expect("present");
            for part in Part::ALL {
                let Some(parent) = part.full_parent() else {
                    continue;
                };
                let ev = joint_spread(&t.recording, index(parent), index(part));
                let hinge = matches!(part.limb(), Some((_, 1)));
                let least = if hinge { ev[1] } else { ev[0] };
                assert!(
                    least > floor,
                    "{m:?} seed {seed} {}: spread {ev:?}",
                    joint_name(part)
                );
            }
        }
    }
}

#[test]
fn a_parts_true_joint_is_its_proximal_joint_and_the_hips_midway_between_the_hips() {
    let take = generate(&spec(Motion::Kata, 3));
    let j = &take.truth.joints;
    for k in [0, 100, 239] {
        let hips = take.truth.joint_of(Part::Hips, k).unwrap();
        assert_eq!(hips, (j["left_hip"][k] + j["right_hip"][k]) / 2.0);
        assert_eq!(
            take.truth.joint_of(Part::LeftShin, k),
            Some(j[joint_name(Part::LeftShin)][k])
        );
    }
    assert_eq!(
        take.truth.joint_of(Part::Head, 240),
        None,
        "past the frames held"
    );
}
