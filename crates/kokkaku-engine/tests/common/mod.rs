//! Shared helpers of the engine's integration tests: fixtures from the synthetic performer,
//! the ways a file can misstate its frame, and scoring against the truth.
#![allow(dead_code, unreachable_pub)]

use std::path::PathBuf;

use glam::{DMat3, DQuat, DVec3};
use kokkaku_engine::{LabelOptions, Method, label};
use kokkaku_model::{AxisConvention, LengthUnit, Part, Recording};
use kokkaku_synth::{FixtureKind, FixtureSpec, catalogue, generate, generate_fixture};

/// A recording with its true parts, named.
pub struct Case {
    pub name: String,
    pub recording: Recording,
    pub truth: Vec<Part>,
}

/// The workspace's fixture sources (CMU clips), if present.
pub fn sources() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/sources")
}

/// The data as a reader that assumed canonical metres, y up, would see a file written in
/// `axes` and `unit`: the frame and unit the fixture name promises, left unconverted.
pub fn misread(rec: &Recording, axes: AxisConvention, unit: LengthUnit) -> Recording {
    let m = axes.matrix().transpose(); // canonical → file axes
    let s = 1.0 / unit.metres();
    let mut r = rec.clone();
    for sensor in &mut r.sensors {
        for p in &mut sensor.positions {
            *p = m * *p * s;
        }
        if let Some(o) = &mut sensor.orientations {
            for q in o.iter_mut() {
                let rot = m * DMat3::from_quat(*q) * m.transpose();
                *q = DQuat::from_mat3(&rot).normalize();
            }
        }
    }
    r
}

/// Every catalogue fixture the engine can generate in memory (synthetic always, CMU where the
/// clips are present), each as the canonical recording and, where the fixture names a frame or
/// unit, also misread in it.
pub fn cases() -> Vec<Case> {
    cases_of(catalogue())
}

/// [`cases`] with every synthetic spec's seed moved by `offset` (other styles, mountings,
/// shuffles and artefacts: a check that nothing is tuned to the committed seeds).
pub fn reseeded_cases(offset: u64) -> Vec<Case> {
    let specs = catalogue()
        .into_iter()
        .filter_map(|mut f| match &mut f.kind {
            FixtureKind::Synthetic(s) => {
                s.seed += offset;
                Some(f)
            }
            FixtureKind::Cmu(_) => None,
        })
        .collect();
    cases_of(specs)
}

/// [`cases`] of the long takes (`full_catalogue`).
pub fn full_cases() -> Vec<Case> {
    cases_of(kokkaku_synth::full_catalogue())
}

fn cases_of(specs: Vec<FixtureSpec>) -> Vec<Case> {
    let mut out = Vec::new();
    for f in specs {
        let take = match &f.kind {
            FixtureKind::Synthetic(s) => generate(s),
            FixtureKind::Cmu(_) => match generate_fixture(&f, &sources()) {
                Ok(t) => t,
                Err(_) => continue,
            },
        };
        push_variants(&mut out, &f, take.recording, take.truth.parts);
    }
    out
}

fn push_variants(out: &mut Vec<Case>, f: &FixtureSpec, rec: Recording, truth: Vec<Part>) {
    if f.axes.is_some() || f.unit.is_some() {
        let axes = f.axes.unwrap_or(AxisConvention::Y_UP);
        let unit = f.unit.unwrap_or(LengthUnit::Metres);
        out.push(Case {
            name: format!("{} (misread)", f.stem),
            recording: misread(&rec, axes, unit),
            truth: truth.clone(),
        });
    }
    out.push(Case {
        name: f.stem.clone(),
        recording: rec,
        truth,
    });
}

/// Sensors labelled exactly right.
pub fn score(rec: &Recording, truth: &[Part], method: Method) -> (usize, usize) {
    let opts = LabelOptions {
        method,
        ..LabelOptions::default()
    };
    match label(rec, &opts) {
        Ok(o) => (
            o.labeling
                .sensors
                .iter()
                .zip(truth)
                .filter(|(s, t)| s.part == Some(**t))
                .count(),
            truth.len(),
        ),
        Err(_) => (0, truth.len()),
    }
}

/// Rotates a take about +y by `angle` and translates it.
pub fn rigid(rec: &Recording, angle: f64, shift: DVec3) -> Recording {
    let q = DQuat::from_rotation_y(angle);
    let mut r = rec.clone();
    for s in &mut r.sensors {
        for p in &mut s.positions {
            *p = q * *p + shift;
        }
        if let Some(o) = &mut s.orientations {
            for x in o.iter_mut() {
                *x = (q * *x).normalize();
            }
        }
    }
    r
}

/// The same take without orientations (a positions-only dialect).
pub fn positions_only(rec: &Recording) -> Recording {
    let mut r = rec.clone();
    for s in &mut r.sensors {
        s.orientations = None;
    }
    r
}
