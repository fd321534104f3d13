//! Every committed scene, in every dialect, read through the probe and labelled by the
//! default method: every sensor of every take exactly right (the truth file beside it says),
//! 6-DOF and positions-only (TRC markers) alike, and the report pinned as a snapshot.

use crate::support::{kokkaku, root, scenes, stderr, stdout};

/// Whether a take carries orientations, as `kokkaku inspect` says.
fn has_orientations(scene: &str) -> bool {
    let o = kokkaku(&["inspect", scene, "--yaml"]);
    let y: serde_yaml::Value = serde_yaml::from_str(&stdout(&o)).unwrap();
    y["orientations"].as_bool().unwrap()
}

#[test]
fn every_scene_is_labelled_exactly_right() {
    let mut misses = Vec::new();
    let mut positional_total = 0usize;
    let all = scenes();
    assert!(all.len() >= 10, "the scene set is missing: {all:?}");
    for scene in &all {
        let truth = kokkaku_synth::read_truth(kokkaku_synth::truth_path(&root().join(scene)));
        let six_dof = has_orientations(scene);
        let o = kokkaku(&["label", scene]);
        if !o.status.success() {
            misses.push(format!("{scene}: label failed: {}", stderr(&o)));
            continue;
        }
        let y: serde_yaml::Value = serde_yaml::from_str(&stdout(&o)).unwrap();
        let sensors = y["sensors"].as_sequence().unwrap();
        assert_eq!(sensors.len(), truth.parts.len(), "{scene}");
        // An upside-down take reads two ways, mirror images of each other (hemisphere
        // reflection or an upside-down transmitter); no data decide. The engine must say so,
        // and its labels must be the truth or exactly its mirror, with the sides flagged.
        if y["reflected"].as_bool() == Some(true) {
            let warned = y["warnings"]
                .as_sequence()
                .unwrap()
                .iter()
                .any(|w| w.as_str().is_some_and(|w| w.contains("upside down")));
            let parts: Vec<&str> = sensors
                .iter()
                .map(|s| s["part"].as_str().unwrap_or("(none)"))
                .collect();
            let mirror: Vec<&str> = truth.parts.iter().map(|p| p.mirrored().name()).collect();
            let exact: Vec<&str> = truth.parts.iter().map(|p| p.name()).collect();
            let flagged = sensors
                .iter()
                .zip(&truth.parts)
                .all(|(s, p)| p.side().is_none() || s["confidence"].as_f64().unwrap() <= 0.5);
            if !(warned && flagged && (parts == mirror || parts == exact)) {
                misses.push(format!("{scene}: upside-down take not labelled as the truth or its flagged mirror: {parts:?}"));
            }
            continue;
        }
        for (s, want) in sensors.iter().zip(&truth.parts) {
            let got = s["part"].as_str().unwrap_or("(none)");
            let miss = format!(
                "{scene}: sensor {} `{}` is {want}, labelled {got}",
                s["index"].as_u64().unwrap(),
                s["name"].as_str().unwrap()
            );
            if !six_dof {
                positional_total += 1;
            }
            if got != want.name() {
                misses.push(miss);
            }
        }
    }
    assert!(positional_total > 0, "no positions-only scene");
    assert!(
        misses.is_empty(),
        "{} misses:\n{}",
        misses.len(),
        misses.join("\n")
    );
}

#[test]
fn label_reports_of_every_scene() {
    for scene in scenes() {
        let o = kokkaku(&["label", &scene]);
        assert!(o.status.success(), "{}", stderr(&o));
        let name = scene
            .trim_start_matches("fixtures/scenes/")
            .replace('/', "__");
        insta::with_settings!({ prepend_module_to_snapshot => false, omit_expression => true, snapshot_suffix => name, input_file => root().join(&scene) }, {
            insta::assert_snapshot!("label", stdout(&o));
        });
    }
}
