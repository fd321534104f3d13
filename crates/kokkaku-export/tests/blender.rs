//! A real client: every scene fixture, labelled, fitted and written as BVH, imports into
//! Blender with Blender's own BVH importer (one headless Blender for all files), and the
//! joint world positions Blender reports at several frames match the engine's estimates
//! within 1 mm and the synthetic performer's true joint centres within 2 cm RMS.
//!
//! Needs `blender` on the PATH (`.ci/run` installs Debian's); the test fails, not skips,
//! without it. The script is `tests/blender/joints.py`.
#![allow(clippy::unwrap_used, clippy::print_stdout, clippy::too_many_lines)]

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use glam::DVec3;
use kokkaku_export::{BvhOptions, BvhUnit, Poses, write_bvh};
use kokkaku_formats as _;
use kokkaku_model::{Axis, Part, ReadOptions, Registry, SignedAxis, Skeleton};
use kokkaku_synth::{read_truth, truth_path};

/// Whether the take determines a joint (see the engine's skeleton test): a true joint that
/// bent about every axis, or an anchored hinge, that fits (residual under 1 cm), with every
/// joint above it determined.
fn determined(skeleton: &Skeleton, part: Part) -> bool {
    match skeleton.joint(part) {
        None => skeleton
            .children_of(Part::Hips)
            .iter()
            .filter(|c| c.side().is_some())
            .all(|c| determined(skeleton, *c)),
        Some(j) => {
            let anchored = part == Part::Head || matches!(part.limb(), Some((_, 1 | 2)));
            // A residual over 1 cm is no single joint (the CMU spine is several).
            j.spans_missing.is_empty()
                && j.rms < 0.01
                && (j.free_axes == 0 || (j.free_axes == 1 && anchored))
                && (j.parent == Part::Hips || determined(skeleton, j.parent))
        }
    }
}

struct Case {
    name: String,
    bvh: PathBuf,
    fitted: common::Fitted,
    frames: Vec<usize>,
    truth: kokkaku_synth::Truth,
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
    for path in &paths {
        let bytes = std::fs::read(path).unwrap();
        let origin = path.display().to_string();
        let reader = Registry::global().probe(&bytes, &origin).unwrap();
        let recording = reader
            .read(&bytes, &origin, &ReadOptions::default())
            .unwrap();
        let fitted = common::fit(&recording);
        let text = write_bvh(
            &fitted.recording,
            &fitted.skeleton,
            &BvhOptions {
                unit: BvhUnit::Centimetres,
                up: fitted.labeling.up,
            },
        );
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let bvh = out.join(format!("{name}.bvh"));
        std::fs::write(&bvh, text).unwrap();
        let truth = read_truth(truth_path(path));
        // Three frames of the truth's subsample, spread over the take.
        let tf = &truth.joint_frames;
        let frames = vec![tf[0], tf[tf.len() / 2], tf[tf.len() - 1]];
        cases.push(Case {
            name,
            bvh,
            fitted,
            frames,
            truth,
        });
    }
    let mut all_frames: Vec<usize> = cases.iter().flat_map(|c| c.frames.clone()).collect();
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
    let y_up = SignedAxis::new(Axis::Y, false);
    let mut failures: Vec<String> = Vec::new();
    let (mut compared, mut worst_engine, mut worst_truth_rms): (usize, f64, f64) = (0, 0.0, 0.0);
    for c in &cases {
        let key = c.bvh.display().to_string();
        let f = &c.fitted;
        assert_eq!(
            bones[&key],
            f.skeleton.parts().len(),
            "{}: one bone per joint",
            c.name
        );
        let poses = Poses::new(&f.recording, f.labeling.up);
        let labels_right = f
            .labeling
            .sensors
            .iter()
            .all(|s| s.part == Some(c.truth.parts[s.index]));
        // Field-distortion drift displaces the sensors themselves by centimetres: the truth
        // is the undistorted body, so such a take is compared with the engine only.
        let same_frame = f.labeling.up == y_up && !c.name.contains("drift");
        let labels_right = labels_right && same_frame;
        let mut engine_err: f64 = 0.0;
        let (mut sq, mut n) = (0.0, 0usize);
        // Every joint (not only the determined ones), for the record: what a user gets.
        let (mut sq_all, mut n_all) = (0.0, 0usize);
        for &t in &c.frames {
            let blender = &got[&key][&t];
            let ti = c.truth.joint_frames.iter().position(|x| *x == t).unwrap();
            for (part, p) in f.skeleton.world_joints(|i| poses.at(i, t)) {
                let b = blender[part.name()] / 100.0;
                engine_err = engine_err.max(b.distance(p));
                let truth = |name: &str| c.truth.joints[name][ti];
                let want = if part == Part::Hips {
                    (truth("left_hip") + truth("right_hip")) / 2.0
                } else {
                    truth(kokkaku_synth::joint_name(part))
                };
                if labels_right && same_frame {
                    sq_all += b.distance_squared(want);
                    n_all += 1;
                }
                if labels_right && same_frame && determined(&f.skeleton, part) {
                    sq += b.distance_squared(want);
                    n += 1;
                    if std::env::var_os("KOKKAKU_DEBUG").is_some() {
                        println!("  {} t{t} {part}: {:.1} mm", c.name, b.distance(want) * 1e3);
                    }
                }
            }
        }
        let rms = if n > 0 {
            (sq / n as f64).sqrt()
        } else {
            f64::NAN
        };
        println!(
            "{}: Blender vs engine max {:.4} mm; vs truth RMS over every joint {}, over the {n} determined joint samples {}{}",
            c.name,
            engine_err * 1e3,
            if n_all > 0 {
                format!("{:.1} mm", (sq_all / n_all as f64).sqrt() * 1e3)
            } else {
                "-".to_owned()
            },
            if n > 0 {
                format!("{:.1} mm", rms * 1e3)
            } else {
                "-".to_owned()
            },
            if labels_right {
                ""
            } else {
                " (labels, frame or drift differ from the truth: engine only)"
            }
        );
        assert!(
            engine_err < 1e-3,
            "{}: Blender puts a joint {} mm from the engine",
            c.name,
            engine_err * 1e3
        );
        worst_engine = worst_engine.max(engine_err);
        if n > 0 {
            compared += 1;
            worst_truth_rms = worst_truth_rms.max(rms);
            if rms >= 0.02 {
                failures.push(format!(
                    "{}: RMS {:.1} mm from the true joint centres",
                    c.name,
                    rms * 1e3
                ));
            }
        }
    }
    println!(
        "{} files imported; worst Blender vs engine {:.4} mm; {compared} compared with the truth, worst RMS {:.1} mm",
        cases.len(),
        worst_engine * 1e3,
        worst_truth_rms * 1e3
    );
    assert!(failures.is_empty(), "{failures:#?}");
    // Fixtures whose file breaks the convention (labelled up not +y: the BVH is turned, the
    // truth is not), with field drift, or labelled differently from the truth are compared
    // with the engine only.
    assert!(
        compared >= 5,
        "too few fixtures compared with the truth: {compared}"
    );
}
