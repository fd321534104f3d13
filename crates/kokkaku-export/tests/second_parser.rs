//! An independent reading: the written BVH parses with the `PyPI` `bvh` package (another
//! lineage than the parser in `tests/common`), joint count, channel count, frames, frame
//! time, parents and offsets agreeing; with missing parts absent and as virtual joints. Needs `python3` with `bvh` installed (`.ci/run` does
//! it); fails, not skips, without them.
#![allow(clippy::unwrap_used)]

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use kokkaku_export::{BvhOptions, BvhUnit, MissingParts, joint_order_with, write_bvh};
use kokkaku_model::Part;
use kokkaku_synth::{Motion, TakeSpec, generate};

#[test]
fn the_pypi_bvh_package_reads_what_we_write() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("second-parser");
    std::fs::create_dir_all(&dir).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/second_parser/read_bvh.py");
    let takes = [
        (0, vec![], MissingParts::Absent),
        (
            1,
            vec![Part::LeftForearm, Part::RightThigh],
            MissingParts::Absent,
        ),
        (
            1,
            vec![Part::LeftForearm, Part::RightThigh],
            MissingParts::Virtual,
        ),
    ];
    for (k, (seed, missing, mode)) in takes.into_iter().enumerate() {
        let mut spec = TakeSpec::new(Motion::Kata, 40 + seed);
        spec.frames = 90;
        spec.missing = missing;
        let take = generate(&spec);
        let f = common::fit_truth(&take.recording, &take.truth.parts);
        let text = write_bvh(
            &f.recording,
            &f.skeleton,
            &BvhOptions {
                unit: BvhUnit::Centimetres,
                up: f.labeling.up,
                missing: mode,
            },
        );
        let path = dir.join(format!("take{k}.bvh"));
        std::fs::write(&path, &text).unwrap();
        let out = Command::new("python3")
            .arg(&script)
            .arg(&path)
            .output()
            .unwrap_or_else(|e| panic!("cannot run python3: {e}"));
        assert!(
            out.status.success(),
            "the bvh package failed (pip install bvh): {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stdout = String::from_utf8(out.stdout).unwrap();
        let mut kv: BTreeMap<String, String> = BTreeMap::new();
        let mut parents: BTreeMap<String, String> = BTreeMap::new();
        let mut offsets: BTreeMap<String, Vec<f64>> = BTreeMap::new();
        for line in stdout.lines() {
            let w: Vec<&str> = line.split_whitespace().collect();
            match w[0] {
                "parent" => {
                    parents.insert(w[1].to_owned(), w[2].to_owned());
                }
                "offset" => {
                    offsets.insert(
                        w[1].to_owned(),
                        w[2..].iter().map(|x| x.parse().unwrap()).collect(),
                    );
                }
                _ => {
                    kv.insert(w[0].to_owned(), w[1].to_owned());
                }
            }
        }
        let order = joint_order_with(&f.skeleton, mode);
        let n = order.len();
        if mode == MissingParts::Virtual {
            assert_eq!(n, 15, "the two missing parts are virtual joints");
        }
        assert_eq!(kv["joints"], n.to_string());
        assert_eq!(kv["channels"], (6 + 3 * (n - 1)).to_string());
        assert_eq!(kv["frames"], "90");
        assert!((kv["frame_time"].parse::<f64>().unwrap() - 1.0 / 60.0).abs() < 1e-7);
        let ours = common::parse(&text);
        for j in &ours.joints {
            let parent = j
                .parent
                .map_or("-".to_owned(), |p| ours.joints[p].name.clone());
            assert_eq!(parents[&j.name], parent, "{}", j.name);
            let o = &offsets[&j.name];
            assert!(
                (o[0] - j.offset.x).abs() < 1e-9
                    && (o[1] - j.offset.y).abs() < 1e-9
                    && (o[2] - j.offset.z).abs() < 1e-9
            );
        }
    }
}
