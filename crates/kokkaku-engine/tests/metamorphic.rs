//! Metamorphic properties of the default method: the sensor order, a rotation about the
//! vertical, a translation and the length unit change nothing; a left-right mirror swaps
//! exactly the left and right labels; the first 100 frames of an upright take suffice.
#![allow(clippy::unwrap_used)]

mod common;

use glam::{DMat3, DQuat, DVec3};
use kokkaku_engine::{Handedness, LabelOptions, label};
use kokkaku_model::{Part, Recording};
use kokkaku_synth::{Motion, TakeSpec, generate};
use proptest::prelude::*;

fn parts(rec: &Recording) -> Vec<Option<Part>> {
    label(rec, &LabelOptions::default())
        .unwrap()
        .labeling
        .sensors
        .iter()
        .map(|s| s.part)
        .collect()
}

fn take(motion: Motion, seed: u64, missing: Vec<Part>) -> (Recording, Vec<Part>) {
    let mut s = TakeSpec::new(motion, seed);
    s.frames = 240;
    s.missing = missing;
    let t = generate(&s);
    (t.recording, t.truth.parts)
}

fn takes() -> Vec<(Recording, Vec<Part>)> {
    vec![
        take(Motion::Kata, 7, vec![]),
        take(
            Motion::WalkCircle,
            8,
            vec![Part::LeftForearm, Part::RightThigh],
        ),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    #[test]
    fn permuting_sensors_permutes_the_labels(seed in 0u64..1000, which in 0usize..2) {
        let (rec, _) = takes().swap_remove(which);
        let base = parts(&rec);
        let n = rec.sensors.len();
        // A permutation from the seed (Fisher-Yates with a tiny LCG).
        let mut perm: Vec<usize> = (0..n).collect();
        let mut x = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        for i in (1..n).rev() {
            x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            perm.swap(i, (x >> 33) as usize % (i + 1));
        }
        let mut shuffled = rec.clone();
        shuffled.sensors = perm.iter().map(|&i| rec.sensors[i].clone()).collect();
        let got = parts(&shuffled);
        for (k, &i) in perm.iter().enumerate() {
            prop_assert_eq!(got[k], base[i]);
        }
    }

    #[test]
    fn rotating_translating_and_rescaling_change_nothing(
        angle in -3.1f64..3.1, dx in -2.0f64..2.0, dz in -2.0f64..2.0, which in 0usize..2,
        unit in prop::sample::select(vec![1.0, 0.0254, 0.01, 0.001]),
    ) {
        let (rec, _) = takes().swap_remove(which);
        let base = parts(&rec);
        let mut moved = common::rigid(&rec, angle, DVec3::new(dx, 0.0, dz));
        for s in &mut moved.sensors {
            for p in &mut s.positions {
                *p /= unit;
            }
        }
        prop_assert_eq!(parts(&moved), base);
    }
}

#[test]
fn mirroring_swaps_exactly_left_and_right() {
    for (rec, truth) in takes() {
        let mut m = rec.clone();
        for s in &mut m.sensors {
            for p in &mut s.positions {
                p.x = -p.x;
            }
            if let Some(o) = &mut s.orientations {
                for q in o.iter_mut() {
                    let f = DMat3::from_diagonal(DVec3::new(-1.0, 1.0, 1.0));
                    *q = DQuat::from_mat3(&(f * DMat3::from_quat(*q) * f)).normalize();
                }
            }
        }
        let got = parts(&m);
        let want: Vec<Option<Part>> = truth.iter().map(|p| Some(p.mirrored())).collect();
        assert_eq!(got, want);
        // Declaring the mirrored file left-handed undoes the mirror.
        let o = label(
            &m,
            &LabelOptions {
                handedness: Handedness::Left,
                ..LabelOptions::default()
            },
        )
        .unwrap();
        let back: Vec<Option<Part>> = o.labeling.sensors.iter().map(|s| s.part).collect();
        assert_eq!(back, truth.iter().map(|p| Some(*p)).collect::<Vec<_>>());
    }
}

#[test]
fn the_first_hundred_frames_label_an_upright_take() {
    for (motion, seed) in [
        (Motion::Kata, 31),
        (Motion::WalkBackForth, 32),
        (Motion::BonOdori, 33),
    ] {
        let mut s = TakeSpec::new(motion, seed);
        s.frames = 600;
        s.shuffle = true;
        let t = generate(&s);
        let o = label(
            &t.recording,
            &LabelOptions {
                frames: Some(0..100),
                ..LabelOptions::default()
            },
        )
        .unwrap();
        let got: Vec<Option<Part>> = o.labeling.sensors.iter().map(|s| s.part).collect();
        assert_eq!(
            got,
            t.truth.parts.iter().map(|p| Some(*p)).collect::<Vec<_>>(),
            "{}",
            motion.slug()
        );
    }
}
