//! Joint centres against the synthetic performer's truth, per catalogue fixture and joint,
//! without Blender: what the Blender test (`kokkaku-export/tests/blender.rs`) measures at a
//! few frames, here over every frame where every sensor is valid, for both ways of writing
//! a missing segment (absent, virtual). Also how well the take itself pins each fitted joint:
//! the standard error of the joint fit along its weakest direction,
//! `rms / √(frames · λ_min)` with `λ_min` the smallest eigenvalue of `I − Q̄ᵀQ̄` (`Q̄` the mean
//! relative rotation; the normal matrix of the fit per frame). Angle noise adds to every
//! eigenvalue, so at low motion this is optimistic; a joint whose standard error is
//! centimetres cannot be placed to 2 cm by any fit of that take.
//!
//! `cargo run --release -p kokkaku-engine --example joint_truth -- [NAME-PART] [--verbose]`
//! prints one line per fixture (file RMS over every joint, and how many joints the take
//! determines with the worst of them, per mode) and, with `--verbose`, every joint.
//! Fixtures with field drift (their sensors are displaced, so the truth is out of reach),
//! positions only, or labelled differently from the truth are left out, as the Blender test
//! leaves them out of its truth comparison.
#![allow(clippy::print_stdout, clippy::unwrap_used, clippy::too_many_lines)]

use std::fmt::Write as _;

use glam::DMat3;
use kokkaku_engine::determined::undetermined_in;
use kokkaku_engine::{Handedness, LabelOptions, clean, estimate_skeleton, label_clean};
use kokkaku_model::{MissingParts, Part, Recording, SkeletonJoint};
use kokkaku_synth::{catalogue, generate_fixture};

/// The residual RMS a joint counts as undetermined from, as the Blender test uses it.
const RESIDUAL_LIMIT_M: f64 = 0.02;

/// The eigenvalues of a symmetric 3×3 matrix, ascending (the trigonometric solution).
fn eigenvalues(m: DMat3) -> [f64; 3] {
    let a = |r: usize, c: usize| m.col(c)[r];
    let p1 = a(0, 1).powi(2) + a(0, 2).powi(2) + a(1, 2).powi(2);
    let q = (a(0, 0) + a(1, 1) + a(2, 2)) / 3.0;
    let p2 = (a(0, 0) - q).powi(2) + (a(1, 1) - q).powi(2) + (a(2, 2) - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    if p < 1e-300 {
        return [q; 3];
    }
    let b = (m - DMat3::from_diagonal(glam::DVec3::splat(q))) * (1.0 / p);
    let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let hi = q + 2.0 * p * phi.cos();
    let lo = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    [lo, 3.0 * q - hi - lo, hi]
}

/// The standard error of a joint's fit along its weakest direction, metres.
fn weakest_se(rec: &Recording, j: &SkeletonJoint) -> f64 {
    let (ps, cs) = (&rec.sensors[j.parent_sensor], &rec.sensors[j.sensor]);
    let (Some(op), Some(oc)) = (&ps.orientations, &cs.orientations) else {
        return f64::NAN;
    };
    let (mut sum, mut n) = (DMat3::ZERO, 0usize);
    for t in 0..rec.frame_count() {
        if ps.valid[t] && cs.valid[t] {
            sum += DMat3::from_quat(op[t]).transpose() * DMat3::from_quat(oc[t]);
            n += 1;
        }
    }
    let mean = sum / n.max(1) as f64;
    let lo = eigenvalues(DMat3::IDENTITY - mean.transpose() * mean)[0];
    j.rms / (n as f64 * lo.max(1e-300)).sqrt()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let verbose = args.iter().any(|a| a == "--verbose");
    let want = args
        .iter()
        .find(|a| !a.starts_with("--"))
        .cloned()
        .unwrap_or_default();
    let sources = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/sources");
    let mut over = Vec::new();
    for spec in catalogue() {
        if !spec.stem.contains(&want) || spec.stem.contains("drift") {
            continue;
        }
        let take = generate_fixture(&spec, &sources).unwrap();
        let mut ct = clean(&take.recording, None, Handedness::Right);
        let outcome = label_clean(&mut ct, &LabelOptions::default());
        if outcome
            .labeling
            .sensors
            .iter()
            .any(|s| s.part != Some(take.truth.parts[s.index]))
        {
            println!(
                "{}: labelled differently from the truth, left out",
                spec.stem
            );
            continue;
        }
        let skeleton = estimate_skeleton(&ct, &outcome.labeling).unwrap();
        if skeleton.positions_only {
            continue;
        }
        let rec = kokkaku_engine::cleaned_recording(&ct);
        let mut line = format!("{:66}", spec.stem);
        let mut detail = String::new();
        for mode in [MissingParts::Absent, MissingParts::Virtual] {
            let (mut sums, mut seen, mut used) = ([0.0f64; 15], [false; 15], 0usize);
            for t in 0..rec.frame_count() {
                if rec.sensors.iter().any(|s| !s.valid[t]) {
                    continue;
                }
                used += 1;
                let pose = |i: usize| {
                    let s = &rec.sensors[i];
                    (s.orientations.as_ref().unwrap()[t], s.positions[t])
                };
                for (part, p) in skeleton.world_joints_with(mode, pose) {
                    let want = take.truth.joint_of(part, t).unwrap();
                    sums[part.index()] += p.distance_squared(want);
                    seen[part.index()] = true;
                }
            }
            let parts: Vec<Part> = Part::ALL.into_iter().filter(|p| seen[p.index()]).collect();
            let rms = |p: Part| (sums[p.index()] / used.max(1) as f64).sqrt();
            let file =
                (parts.iter().map(|&p| rms(p).powi(2)).sum::<f64>() / parts.len() as f64).sqrt();
            let determined: Vec<f64> = parts
                .iter()
                .filter(|&&p| undetermined_in(&skeleton, p, RESIDUAL_LIMIT_M, mode).is_none())
                .map(|&p| rms(p))
                .collect();
            let worst = determined.iter().copied().fold(0.0, f64::max);
            let _ = write!(
                line,
                " | {mode:?}: all {:6.1} mm, determined {:2}/{:2} worst {:5.1} mm",
                file * 1e3,
                determined.len(),
                parts.len(),
                worst * 1e3
            );
            if mode == MissingParts::Virtual && file >= 0.02 {
                over.push((spec.stem.clone(), file));
            }
            for &p in &parts {
                let se = skeleton.joint(p).map_or(f64::NAN, |j| weakest_se(&rec, j));
                let _ = writeln!(
                    detail,
                    "    {mode:?} {:16} {:6.1} mm  weakest SE {:7.1} mm  {}",
                    p.name(),
                    rms(p) * 1e3,
                    se * 1e3,
                    undetermined_in(&skeleton, p, RESIDUAL_LIMIT_M, mode).unwrap_or_default()
                );
            }
        }
        println!("{line}");
        if verbose {
            print!("{detail}");
        }
    }
    println!(
        "virtual joints: {} fixtures at 2 cm RMS or more",
        over.len()
    );
    for (name, rms) in over {
        println!("  {name}: {:.1} mm", rms * 1e3);
    }
}
