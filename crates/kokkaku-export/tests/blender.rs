//! A real client: every scene fixture, labelled, fitted and written as BVH, imports into
//! Blender with Blender's own BVH importer (one headless Blender for all files), and the
//! joint world positions Blender reports at several frames match the engine's estimates
//! within 1 mm and the synthetic performer's true joint centres within 2 cm RMS: every
//! joint the take determines, one by one and per file, spanning joints included where the
//! take determines them (`determined.rs`); the others (a spanning joint the missing
//! segment's motion moves about where the parent holds it, or one left free on its sensor;
//! joints left free by the motion) are listed with the reason. A spanning joint whose own
//! joint is determined on its sensor is also compared there (the child sensor's estimate of
//! it, which the BVH's one joint for two cannot follow) with the truth, within 2 cm RMS.
//!
//! Every fixture is written twice: missing parts absent (the default) and as virtual joints
//! (`MissingParts::Virtual`), each checked as above against the engine's joints for that
//! mode (`Skeleton::world_joints_with`, virtual joints included) and the truth, where
//! `determined::undetermined_in` says the take determines them for that mode. The closing
//! lines list per mode the files whose RMS over every joint, determined or not, reaches
//! 2 cm.
//!
//! Needs `blender` on the PATH (`.ci/run` installs Debian's); the test fails, not skips,
//! without it. The script is `tests/blender/joints.py`.
#![allow(clippy::unwrap_used, clippy::print_stdout, clippy::too_many_lines)]

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use glam::{DMat3, DVec3};
use kokkaku_engine::determined::undetermined_in;
use kokkaku_export::{BvhOptions, BvhUnit, Poses, up_rotation, write_bvh};
use kokkaku_formats as _;
use kokkaku_model::{MissingParts, Part, ReadOptions, Registry};
use kokkaku_synth::{read_truth, truth_path};

/// A scene fixture, labelled and fitted, with its truth.
struct Fixture {
    name: String,
    fitted: common::Fitted,
    frames: Vec<usize>,
    truth: kokkaku_synth::Truth,
    /// The linear map from the truth's canonical metres to what the reader made of the file
    /// (axes and unit the file was written in, as read), if it is a scaled rotation.
    to_read: Option<DMat3>,
}

/// One BVH written from a fixture.
struct Case {
    /// Index into the fixtures.
    fixture: usize,
    /// What the BVH makes of missing segments.
    mode: MissingParts,
    bvh: PathBuf,
}

/// How the reader sees the canonical frame: the least-squares linear map from the
/// generator's canonical sensor positions (the catalogue take, regenerated) to the positions
/// read from the file, kept when it fits every sample to 1e-4 of the positions' size and is a
/// scaled proper rotation. A fixture written in other axes or units (z-down inches, say) is
/// then compared with the truth carried into the file's frame, not left out; the artefacts
/// are in both recordings alike.
fn read_frame(name: &str, read: &kokkaku_model::Recording) -> Option<DMat3> {
    let spec = kokkaku_synth::catalogue()
        .into_iter()
        .find(|f| f.stem == name)?;
    let take =
        kokkaku_synth::generate_fixture(&spec, &common::root().join("fixtures/sources")).ok()?;
    let pairs: Vec<(DVec3, DVec3)> = take
        .recording
        .sensors
        .iter()
        .zip(&read.sensors)
        .flat_map(|(a, b)| a.positions.iter().copied().zip(b.positions.iter().copied()))
        .collect();
    let outer = |a: DVec3, b: DVec3| DMat3::from_cols(a * b.x, a * b.y, a * b.z);
    let (mut rc, mut cc, mut size) = (DMat3::ZERO, DMat3::ZERO, 0.0);
    for &(c, r) in &pairs {
        rc += outer(r, c);
        cc += outer(c, c);
        size += r.length_squared();
    }
    if cc.determinant().abs() < 1e-12 {
        return None;
    }
    let m = rc * cc.inverse();
    let residual: f64 = pairs
        .iter()
        .map(|&(c, r)| (r - m * c).length_squared())
        .sum();
    let scale = m.determinant().cbrt();
    let rotation = m * (1.0 / scale);
    let proper = scale > 0.0
        && (rotation.transpose() * rotation - DMat3::IDENTITY)
            .to_cols_array()
            .iter()
            .all(|x| x.abs() < 1e-3);
    (proper && residual <= 1e-8 * size).then_some(m)
}

/// Per export mode, what the checks found (for the closing lines and assertions).
#[derive(Default)]
struct Tally {
    /// Files compared with the truth, and the worst RMS over their determined joints.
    compared: usize,
    worst_truth_rms: f64,
    worst_engine: f64,
    determined_joints: usize,
    undetermined_joints: usize,
    worst_joint: f64,
    /// Joints spanning a missing segment, and virtual joints, among the determined ones.
    determined_spanning: usize,
    /// Files whose RMS over every joint (determined or not) is 2 cm or more.
    over_2cm_every_joint: Vec<String>,
}

#[test]
fn every_fixture_imports_into_blender_where_the_engine_and_the_truth_put_the_joints() {
    let dir = common::root().join("fixtures/scenes/bva");
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("blender");
    std::fs::create_dir_all(&out).unwrap();
    let mut cases = Vec::new();
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "bva"))
        .collect();
    paths.sort();
    assert!(paths.len() >= 10, "fixtures missing in {}", dir.display());
    let mut fixtures = Vec::new();
    for path in &paths {
        let bytes = std::fs::read(path).unwrap();
        let origin = path.display().to_string();
        let reader = Registry::global().probe(&bytes, &origin).unwrap();
        let recording = reader
            .read(&bytes, &origin, &ReadOptions::default())
            .unwrap();
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let to_read = read_frame(&name, &recording);
        let fitted = common::fit(&recording);
        let truth = read_truth(truth_path(path));
        // Three frames of the truth's subsample, spread over the take.
        let tf = &truth.joint_frames;
        let frames = vec![tf[0], tf[tf.len() / 2], tf[tf.len() - 1]];
        // Every fixture both ways: missing parts absent (the default) and virtual joints.
        for (mode, suffix) in [
            (MissingParts::Absent, ""),
            (MissingParts::Virtual, ".virtual"),
        ] {
            let text = write_bvh(
                &fitted.recording,
                &fitted.skeleton,
                &BvhOptions {
                    unit: BvhUnit::Centimetres,
                    up: fitted.labeling.up,
                    missing: mode,
                },
            );
            let bvh = out.join(format!("{name}{suffix}.bvh"));
            std::fs::write(&bvh, text).unwrap();
            cases.push(Case {
                fixture: fixtures.len(),
                mode,
                bvh,
            });
        }
        fixtures.push(Fixture {
            name,
            fitted,
            frames,
            truth,
            to_read,
        });
    }
    let mut all_frames: Vec<usize> = fixtures.iter().flat_map(|c| c.frames.clone()).collect();
    all_frames.sort_unstable();
    all_frames.dedup();
    let tsv = out.join("joints.tsv");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/blender/joints.py");
    let frames_arg: Vec<String> = all_frames.iter().map(ToString::to_string).collect();
    let status = Command::new("blender")
        .args(["-b", "--factory-startup", "--python"])
        .arg(&script)
        .arg("--")
        .arg(&tsv)
        .arg(frames_arg.join(","))
        .args(cases.iter().map(|c| &c.bvh))
        .output()
        .unwrap_or_else(|e| {
            panic!("cannot run blender (install it: apt-get install blender): {e}")
        });
    assert!(
        status.status.success() && tsv.exists(),
        "blender failed: {}\n{}",
        String::from_utf8_lossy(&status.stdout),
        String::from_utf8_lossy(&status.stderr)
    );
    // file → frame → joint → position (cm).
    let mut got: BTreeMap<String, BTreeMap<usize, BTreeMap<String, DVec3>>> = BTreeMap::new();
    let mut bones: BTreeMap<String, usize> = BTreeMap::new();
    for line in std::fs::read_to_string(&tsv).unwrap().lines() {
        let f: Vec<&str> = line.split('\t').collect();
        if f[1] == "bones" {
            bones.insert(f[0].to_owned(), f[2].parse().unwrap());
            continue;
        }
        let v = DVec3::new(
            f[3].parse().unwrap(),
            f[4].parse().unwrap(),
            f[5].parse().unwrap(),
        );
        got.entry(f[0].to_owned())
            .or_default()
            .entry(f[1].parse().unwrap())
            .or_default()
            .insert(f[2].to_owned(), v);
    }
    let mut failures: Vec<String> = Vec::new();
    let mut tallies: BTreeMap<&str, Tally> = BTreeMap::new();
    let (mut own_compared, mut worst_own) = (0usize, 0.0f64);
    for case in &cases {
        let c = &fixtures[case.fixture];
        let mode = case.mode;
        let label = match mode {
            MissingParts::Absent => "absent",
            MissingParts::Virtual => "virtual",
        };
        let tally = tallies.entry(label).or_default();
        let key = case.bvh.display().to_string();
        let f = &c.fitted;
        assert_eq!(
            bones[&key],
            f.skeleton.tree(mode).len(),
            "{} ({label}): one bone per joint",
            c.name
        );
        let poses = Poses::new(&f.recording, f.labeling.up);
        let labels_right = f
            .labeling
            .sensors
            .iter()
            .all(|s| s.part == Some(c.truth.parts[s.index]));
        // Field-distortion drift displaces the sensors themselves by centimetres: the truth
        // is the undistorted body, so such a take is compared with the engine only, as is a
        // file whose frame the reader's positions do not show plainly.
        let same_frame = c.to_read.is_some() && !c.name.contains("drift");
        let labels_right = labels_right && same_frame;
        // The truth in the BVH's frame: carried into the read frame, then turned up to +y
        // as the writer turns the poses; distances back in metres.
        let to_read = c.to_read.unwrap_or(DMat3::IDENTITY);
        let to_bvh = DMat3::from_quat(up_rotation(f.labeling.up)) * to_read;
        let metres = 1.0 / to_read.determinant().cbrt();
        // Per spanning joint determined on its sensor (missing parts absent: the BVH cannot
        // follow it there): squared distances of its own joint, as the child sensor carries
        // it, from the truth.
        let own_joints: Vec<&kokkaku_model::SkeletonJoint> = f
            .skeleton
            .joints
            .iter()
            .filter(|j| {
                mode == MissingParts::Absent && j.spans_missing.len() == 1 && j.free_axes == 0
            })
            .collect();
        let mut own_sq = vec![0.0; own_joints.len()];
        let mut engine_err: f64 = 0.0;
        // Per joint: squared distances from the truth over the compared frames.
        let mut per_joint: BTreeMap<Part, (f64, usize)> = BTreeMap::new();
        for &t in &c.frames {
            let blender = &got[&key][&t];
            let ti = c.truth.joint_frames.iter().position(|x| *x == t).unwrap();
            for (part, p) in f.skeleton.world_joints_with(mode, |i| poses.at(i, t)) {
                let b = blender[part.name()] / 100.0;
                engine_err = engine_err.max(b.distance(p));
                let want = c.truth.joint_of(part, ti).unwrap();
                let e = per_joint.entry(part).or_default();
                e.0 += (b.distance(to_bvh * want) * metres).powi(2);
                e.1 += 1;
            }
            for (k, j) in own_joints.iter().enumerate() {
                let want = c.truth.joints[kokkaku_synth::joint_name(j.part)][ti];
                let (r, p) = poses.at(j.sensor, t);
                own_sq[k] += ((r * j.child_offset + p).distance(to_bvh * want) * metres).powi(2);
            }
        }
        assert!(
            engine_err < 1e-3,
            "{} ({label}): Blender puts a joint {} mm from the engine",
            c.name,
            engine_err * 1e3
        );
        tally.worst_engine = tally.worst_engine.max(engine_err);
        let rms = |(sq, n): (f64, usize)| (sq / n.max(1) as f64).sqrt();
        if !labels_right {
            println!(
                "{} ({label}): Blender vs engine max {:.4} mm (labels, frame or drift differ from the truth: engine only)",
                c.name,
                engine_err * 1e3
            );
            continue;
        }
        // A joint through a missing segment: the spanning joint, or a virtual joint.
        let spanning = |part: Part| {
            f.skeleton
                .joint(part)
                .is_none_or(|j| !j.spans_missing.is_empty())
                && part != Part::Hips
        };
        // Every joint the take determines is compared with the truth, one by one and
        // together; the others are listed with the reason.
        let (mut sq, mut n, mut sq_all, mut n_all) = (0.0, 0usize, 0.0, 0usize);
        let mut free = Vec::new();
        for (&part, &(s, k)) in &per_joint {
            sq_all += s;
            n_all += k;
            if let Some(why) = undetermined_in(&f.skeleton, part, 0.01, mode) {
                free.push(format!("{part} {:.1} mm ({why})", rms((s, k)) * 1e3));
                continue;
            }
            sq += s;
            n += k;
            tally.determined_joints += 1;
            tally.determined_spanning += usize::from(spanning(part));
            tally.worst_joint = tally.worst_joint.max(rms((s, k)));
            if rms((s, k)) >= 0.02 {
                failures.push(format!(
                    "{} ({label}): {part} RMS {:.1} mm from the true joint centre",
                    c.name,
                    rms((s, k)) * 1e3
                ));
            }
        }
        let every = rms((sq_all, n_all));
        println!(
            "{} ({label}): Blender vs engine max {:.4} mm; vs truth RMS over every joint {:.1} mm, over the {} determined joints {}",
            c.name,
            engine_err * 1e3,
            every * 1e3,
            per_joint.len() - free.len(),
            if n > 0 {
                format!("{:.1} mm", rms((sq, n)) * 1e3)
            } else {
                "-".to_owned()
            },
        );
        if every >= 0.02 {
            tally
                .over_2cm_every_joint
                .push(format!("{} {:.1} mm", c.name, every * 1e3));
        }
        for why in &free {
            println!("  not compared: {why}");
        }
        for (j, sq) in own_joints.iter().zip(&own_sq) {
            let e = rms((*sq, c.frames.len()));
            println!(
                "  {} spans the missing {}: its own joint on its sensor {:.1} mm RMS from the truth",
                j.part,
                j.spans_missing[0],
                e * 1e3
            );
            own_compared += 1;
            worst_own = worst_own.max(e);
            if e >= 0.02 {
                failures.push(format!(
                    "{}: {}'s own joint RMS {:.1} mm from the true joint centre",
                    c.name,
                    j.part,
                    e * 1e3
                ));
            }
        }
        tally.undetermined_joints += free.len();
        if n > 0 {
            tally.compared += 1;
            tally.worst_truth_rms = tally.worst_truth_rms.max(rms((sq, n)));
            if rms((sq, n)) >= 0.02 {
                failures.push(format!(
                    "{} ({label}): RMS {:.1} mm from the true joint centres",
                    c.name,
                    rms((sq, n)) * 1e3
                ));
            }
        }
    }
    for (label, t) in &tallies {
        println!(
            "missing parts {label}: {} files imported; worst Blender vs engine {:.4} mm; {} compared with the truth, worst RMS {:.1} mm; {} joints determined (worst {:.1} mm; {} of them through a missing segment), {} not; RMS over every joint 2 cm or more: {:?}",
            fixtures.len(),
            t.worst_engine * 1e3,
            t.compared,
            t.worst_truth_rms * 1e3,
            t.determined_joints,
            t.worst_joint * 1e3,
            t.determined_spanning,
            t.undetermined_joints,
            t.over_2cm_every_joint
        );
    }
    println!(
        "{own_compared} spanning joints determined on their sensor compared there, worst RMS {:.1} mm",
        worst_own * 1e3
    );
    assert!(failures.is_empty(), "{failures:#?}");
    // Fixtures whose file breaks the convention (labelled up not +y: the BVH is turned, the
    // truth is not), with field drift, or labelled differently from the truth are compared
    // with the engine only.
    // Virtual joints make the joints through a missing segment comparable where the fit
    // pins both of its points (measured: 13 of them, none with missing parts absent).
    let through = tallies["virtual"].determined_spanning;
    assert!(
        through >= 10,
        "virtual: only {through} joints through a missing segment determined"
    );
    for (label, t) in &tallies {
        assert!(
            t.compared >= 5,
            "{label}: too few fixtures compared with the truth: {}",
            t.compared
        );
    }
}
