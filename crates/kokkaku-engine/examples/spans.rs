//! The two-point fit across a missing segment against the synthetic performer's truth: for
//! every sweep seed's take (true labels, no labelling), every pair of present parts with one
//! missing segment between them is fitted with [`fit_bone`] over all frames, and the two
//! points are compared with the true joints in each sensor's frame: the missing segment's
//! proximal joint on the parent (a knee on the thigh for a missing shin) and the child's own
//! proximal joint on the child (the ankle on the foot).
//!
//! `cargo run --release -p kokkaku-engine --example spans -- FIRST..END [--noise MM]
//! [--angle DEG] [--frames N] [--verbose]` (angle noise a quarter of a degree per mm by default) prints the worst pairs and the error quantiles.
#![allow(clippy::print_stdout, clippy::unwrap_used, clippy::too_many_lines)]

#[path = "support/sweep_spec.rs"]
mod sweep_spec;

use kokkaku_engine::fit_bone;
use kokkaku_engine::jointfit::bone_conditioning;
use kokkaku_model::Part;
use kokkaku_synth::{Artefacts, generate, joint_name};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let range = args
        .iter()
        .find_map(|a| {
            let (a, b) = a.split_once("..")?;
            Some(a.parse::<u64>().ok()?..b.parse::<u64>().ok()?)
        })
        .unwrap_or(5000..5060);
    let opt = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1)?.parse::<f64>().ok())
    };
    let noise = opt("--noise").unwrap_or(0.0);
    let angle = opt("--angle").unwrap_or(noise / 4.0);
    let frames = opt("--frames").map_or(600, |f| f as usize);
    let verbose = args.iter().any(|a| a == "--verbose");
    let (mut child_err, mut parent_err) = (Vec::new(), Vec::new());
    let mut by_se: Vec<(f64, f64)> = Vec::new();
    let mut rows = Vec::new();
    let t0 = std::time::Instant::now();
    for seed in range {
        let mut s = sweep_spec::spec(seed, frames);
        s.artefacts = Artefacts {
            noise_mm: noise,
            angle_noise_deg: angle,
            ..Artefacts::none()
        };
        let take = generate(&s);
        let parts = &take.truth.parts;
        let sensor_of = |p: Part| parts.iter().position(|&q| q == p);
        for (ci, &child) in parts.iter().enumerate() {
            let present = |p: Part| sensor_of(p).is_some();
            let Some(parent) = child.parent_among(present) else {
                continue;
            };
            let Some(missing) = child.full_parent().filter(|&m| m != parent) else {
                continue;
            };
            if missing.full_parent() != Some(parent) {
                continue;
            }
            let pi = sensor_of(parent).unwrap();
            let (ps, cs) = (&take.recording.sensors[pi], &take.recording.sensors[ci]);
            let all: Vec<usize> = (0..ps.frames()).collect();
            let b = fit_bone(ps, cs, &all);
            let cond = bone_conditioning(ps, cs, &all, &b);
            let even: Vec<usize> = all.iter().copied().filter(|t| t % 2 == 0).collect();
            let odd: Vec<usize> = all.iter().copied().filter(|t| t % 2 == 1).collect();
            let (be, bo) = (fit_bone(ps, cs, &even), fit_bone(ps, cs, &odd));
            let split_c = be.child_offset.distance(bo.child_offset);
            let split_p = be.parent_offset.distance(bo.parent_offset);
            let want_c = take.truth.sensors[ci].joints_local[joint_name(child)];
            let want_p = take.truth.sensors[pi].joints_local[joint_name(missing)];
            let (ec, ep) = (
                b.child_offset.distance(want_c),
                b.parent_offset.distance(want_p),
            );
            // The residual at the true points (the length re-fitted): below the fit's own,
            // the fit missed the global minimum; above it, the data prefer a wrong answer.
            let (op, oc) = (
                ps.orientations.as_ref().unwrap(),
                cs.orientations.as_ref().unwrap(),
            );
            let d: Vec<f64> = (0..ps.frames())
                .map(|t| {
                    let (rp, rc) = (op[t], oc[t]);
                    (rp * want_p + ps.positions[t]).distance(rc * want_c + cs.positions[t])
                })
                .collect();
            let mean = d.iter().sum::<f64>() / d.len() as f64;
            let true_rms =
                (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
            child_err.push(ec);
            by_se.push((cond.child.se[0].max(split_c), ec));
            by_se.push((cond.parent.se[0].max(split_p), ep));
            parent_err.push(ep);
            rows.push((
                ec.max(ep),
                format!(
                    "seed {seed} {:?} {parent}->{child} (missing {missing}): child {:.1} mm (se {:.1}, split {:.1}), parent {:.1} mm (se {:.1}, split {:.1}), rms {:.2} mm (at the truth {:.2}), length {:.3}",
                    s.motion,
                    ec * 1e3,
                    cond.child.se[0] * 1e3,
                    split_c * 1e3,
                    ep * 1e3,
                    cond.parent.se[0] * 1e3,
                    split_p * 1e3,
                    b.rms * 1e3,
                    true_rms * 1e3,
                    b.length
                ),
            ));
        }
    }
    let elapsed = t0.elapsed();
    // How far the standard error predicts the error: of the points whose standard error is
    // under a limit, how many are within 15 mm of the truth.
    for limit in [0.005, 0.01, 0.02, 0.04, f64::INFINITY] {
        let under: Vec<f64> = by_se.iter().filter(|x| x.0 < limit).map(|x| x.1).collect();
        let good = under.iter().filter(|&&e| e < 0.015).count();
        println!(
            "se < {:.0} mm: {} points, {good} within 15 mm, worst {:.1} mm",
            limit * 1e3,
            under.len(),
            under.iter().copied().fold(0.0, f64::max) * 1e3
        );
    }
    rows.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, r) in rows.iter().take(if verbose { rows.len() } else { 12 }) {
        println!("{r}");
    }
    let q = |v: &mut Vec<f64>, f: f64| {
        v.sort_by(f64::total_cmp);
        v.get(((v.len() as f64 - 1.0) * f).round() as usize)
            .copied()
            .unwrap_or(0.0)
            * 1e3
    };
    println!(
        "{} spanned pairs, noise {noise} mm: child point median {:.1} / p90 {:.1} / max {:.1} mm; parent point median {:.1} / p90 {:.1} / max {:.1} mm ({:.0} ms incl. generation)",
        rows.len(),
        q(&mut child_err, 0.5),
        q(&mut child_err, 0.9),
        q(&mut child_err, 1.0),
        q(&mut parent_err, 0.5),
        q(&mut parent_err, 0.9),
        q(&mut parent_err, 1.0),
        elapsed.as_secs_f64() * 1e3
    );
}
