//! Bulk conversion of a mixed collection (issue 7): nested folders, several dialects, damaged
//! and foreign files; nothing lost, every failure said, inputs untouched, reruns resumable,
//! results independent of the thread count.

use std::collections::BTreeMap;
use std::path::Path;

use crate::support::{Scratch, convert_killed_when, kokkaku, root, scenes, stderr, summary};

/// Every file below `dir` with its bytes, by relative path.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap().filter_map(Result::ok) {
            let p = e.path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                out.insert(
                    p.strip_prefix(base).unwrap().display().to_string(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// A mixed collection: a few scenes of each dialect in nested folders, plus a truncated take,
/// an empty file, a text file and random bytes.
fn collection(dir: &Path) -> usize {
    let mut per_dialect: BTreeMap<String, usize> = BTreeMap::new();
    let mut good = 0;
    for scene in scenes() {
        let dialect = scene.split('/').nth(2).unwrap().to_owned();
        let n = per_dialect.entry(dialect.clone()).or_default();
        if *n >= 2 {
            continue;
        }
        *n += 1;
        let name = Path::new(&scene).file_name().unwrap();
        let target = dir.join(format!("day{}", *n)).join(&dialect).join(name);
        std::fs::create_dir_all(target.parent().unwrap()).unwrap();
        std::fs::copy(root().join(&scene), &target).unwrap();
        good += 1;
    }
    let bva = std::fs::read(root().join("fixtures/bva/ok/0003_spec_two_segments.bva")).unwrap();
    let broken = dir.join("damaged");
    std::fs::create_dir_all(&broken).unwrap();
    let one = root().join(scenes().into_iter().find(|s| s.ends_with(".bva")).unwrap());
    let take = std::fs::read(one).unwrap();
    std::fs::write(broken.join("truncated.bva"), &take[..take.len() / 2]).unwrap();
    std::fs::write(broken.join("empty.bva"), b"").unwrap();
    std::fs::write(
        broken.join("notes.txt"),
        b"Rehearsal notes: take 3 was the best one.\n",
    )
    .unwrap();
    let noise: Vec<u8> = (0u32..5000)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 11) as u8)
        .collect();
    std::fs::write(broken.join("noise.bin"), noise).unwrap();
    std::fs::write(broken.join("two_segments.bva"), bva).unwrap(); // readable but too few sensors
    good
}

#[test]
fn a_mixed_collection_converts_with_nothing_lost() {
    let s = Scratch::new("bulk");
    let input = s.0.join("archive");
    let good = collection(&input);
    let before = snapshot(&input);
    let out1 = s.0.join("out1");
    let o = kokkaku(&[
        "convert",
        input.to_str().unwrap(),
        "--out-dir",
        out1.to_str().unwrap(),
        "--to",
        "yaml",
        "--jobs",
        "1",
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "a failed file makes the exit status 1: {}",
        stderr(&o)
    );
    assert_eq!(snapshot(&input), before, "inputs are never modified");
    let y = summary(&out1);
    let t = &y["totals"];
    assert_eq!(t["converted"].as_u64(), Some(good as u64), "{}", stderr(&o));
    assert_eq!(t["inputs"].as_u64(), Some(good as u64 + 5));
    let by_input: BTreeMap<String, &serde_yaml::Value> = y["inputs"]
        .as_sequence()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["input"]
                    .as_str()
                    .unwrap()
                    .rsplit('/')
                    .next()
                    .unwrap()
                    .to_owned(),
                e,
            )
        })
        .collect();
    assert_eq!(
        by_input["truncated.bva"]["outcome"].as_str(),
        Some("failed")
    );
    assert!(
        by_input["truncated.bva"]["reason"]
            .as_str()
            .unwrap()
            .contains("truncated.bva")
    );
    assert_eq!(
        by_input["two_segments.bva"]["outcome"].as_str(),
        Some("failed")
    );
    for foreign in ["empty.bva", "notes.txt", "noise.bin"] {
        assert_eq!(
            by_input[foreign]["outcome"].as_str(),
            Some("unclaimed"),
            "{foreign}"
        );
    }
    let outputs = snapshot(&out1);
    assert_eq!(
        outputs
            .keys()
            .filter(|k| k.ends_with(".yaml") && !k.starts_with("kokkaku-summary"))
            .count(),
        good
    );
    assert!(
        outputs.keys().all(|k| !k.contains(".kokkaku-tmp-")),
        "no temporary left"
    );
    assert!(
        outputs.keys().any(|k| k.starts_with("day1/")),
        "the tree is mirrored: {:?}",
        outputs.keys()
    );

    // A second run converts nothing and says so.
    let again = kokkaku(&[
        "convert",
        input.to_str().unwrap(),
        "--out-dir",
        out1.to_str().unwrap(),
        "--to",
        "yaml",
    ]);
    assert_eq!(again.status.code(), Some(1));
    let y2 = summary(&out1);
    assert_eq!(y2["totals"]["converted"].as_u64(), Some(0));
    assert_eq!(y2["totals"]["skipped"].as_u64(), Some(good as u64));

    // Two workers give byte-identical outputs and summary.
    let out2 = s.0.join("out2");
    let o2 = kokkaku(&[
        "convert",
        input.to_str().unwrap(),
        "--out-dir",
        out2.to_str().unwrap(),
        "--to",
        "yaml",
        "--jobs",
        "2",
    ]);
    assert_eq!(o2.status.code(), Some(1));
    let a: BTreeMap<_, _> = outputs
        .into_iter()
        .filter(|(k, _)| !k.starts_with("kokkaku-summary"))
        .collect();
    let b: BTreeMap<_, _> = snapshot(&out2)
        .into_iter()
        .filter(|(k, _)| !k.starts_with("kokkaku-summary"))
        .collect();
    assert_eq!(a, b, "outputs do not depend on --jobs");
    let strip = |v: serde_yaml::Value| {
        serde_yaml::to_string(&v)
            .unwrap()
            .replace(out1.to_str().unwrap(), "OUT")
            .replace(out2.to_str().unwrap(), "OUT")
    };
    assert_eq!(
        strip(y),
        strip(summary(&out2)),
        "the summary does not depend on --jobs"
    );
}

#[test]
fn an_interrupted_run_leaves_no_partial_file_and_a_rerun_completes() {
    let s = Scratch::new("interrupt");
    let input = s.0.join("archive");
    let good = collection(&input);
    let out = s.0.join("out");
    // Killed as soon as the first output lands (or after a while).
    convert_killed_when(&input, &out, |out| {
        snapshot_if_exists(out).keys().any(|k| k.ends_with(".yaml"))
    });
    // Every output present is whole: it parses as a complete report.
    for (name, bytes) in snapshot_if_exists(&out) {
        if name.contains(".kokkaku-tmp-")
            || name.starts_with("kokkaku-summary")
            || name == ".kokkaku-journal.yaml"
            || name == ".kokkaku-lock"
        {
            continue;
        }
        let text = String::from_utf8(bytes).unwrap();
        let y: serde_yaml::Value =
            serde_yaml::from_str(&text).unwrap_or_else(|e| panic!("{name} is partial: {e}"));
        assert!(y["warnings"].is_sequence(), "{name} is partial");
    }
    let o = kokkaku(&[
        "convert",
        input.to_str().unwrap(),
        "--out-dir",
        out.to_str().unwrap(),
        "--to",
        "yaml",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let y = summary(&out);
    let done =
        y["totals"]["converted"].as_u64().unwrap() + y["totals"]["skipped"].as_u64().unwrap();
    assert_eq!(done, good as u64, "the rerun completes the set");
    assert!(
        snapshot(&out).keys().all(|k| !k.contains(".kokkaku-tmp-")),
        "temporaries are cleaned"
    );
}

fn snapshot_if_exists(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    if dir.exists() {
        snapshot(dir)
    } else {
        BTreeMap::new()
    }
}
