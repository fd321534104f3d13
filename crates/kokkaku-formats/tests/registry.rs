//! The registry as linked by the bundle: every reader crate is linked and registered once,
//! every reader has fixtures, and every fixture is claimed by its own reader (the sniff
//! matrix), whatever the registry order.

use std::path::{Path, PathBuf};

use kokkaku_model::{FormatReader, Registry};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn dirs(path: &Path) -> Vec<String> {
    let mut out: Vec<String> = std::fs::read_dir(path)
        .map(|rd| {
            rd.filter_map(Result::ok)
                .filter(|e| e.path().is_dir())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    out.sort();
    out
}

fn files(path: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(path)
        .map(|rd| {
            rd.filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| p.is_file())
                .collect()
        })
        .unwrap_or_default();
    out.sort();
    out
}

fn ids() -> Vec<&'static str> {
    kokkaku_formats::registry()
        .iter()
        .map(|r| r.info().id)
        .collect()
}

#[test]
fn every_format_crate_is_linked_and_registered_once() {
    let crates: Vec<String> = dirs(&root().join("formats"))
        .into_iter()
        .filter(|d| root().join("formats").join(d).join("Cargo.toml").is_file())
        .collect();
    assert_eq!(
        ids(),
        crates,
        "registered ids must be exactly the crates under formats/"
    );
    // The global registry is sorted and duplicate-free; rebuilding it from its own readers in
    // reverse order must give the same order.
    let mut readers: Vec<&'static dyn FormatReader> = kokkaku_formats::registry().iter().collect();
    readers.reverse();
    let rebuilt = Registry::from_readers(readers).expect("no duplicate ids");
    let rebuilt_ids: Vec<_> = rebuilt.iter().map(|r| r.info().id).collect();
    assert_eq!(rebuilt_ids, ids());
}

#[test]
fn every_format_has_fixtures_and_every_fixture_folder_a_format() {
    let ids = ids();
    for id in &ids {
        let ok = root().join("fixtures").join(id).join("ok");
        assert!(
            !files(&ok).is_empty(),
            "fixtures/{id}/ok/ is empty or missing"
        );
        assert!(
            root().join("fixtures").join(id).join("README.md").is_file(),
            "fixtures/{id}/README.md missing"
        );
    }
    for dir in dirs(&root().join("fixtures")) {
        if dir == "scenes" || dir == "sources" {
            continue;
        }
        assert!(ids.contains(&dir.as_str()), "fixtures/{dir} has no reader");
    }
    for dir in dirs(&root().join("fixtures/scenes")) {
        assert!(
            ids.contains(&dir.as_str()),
            "fixtures/scenes/{dir} has no reader"
        );
    }
}

/// Every fixture that must read, with the reader that must claim it.
fn claimed_fixtures() -> Vec<(&'static str, PathBuf)> {
    let mut out = Vec::new();
    for id in ids() {
        for f in files(&root().join("fixtures").join(id).join("ok")) {
            out.push((id, f));
        }
        for f in files(&root().join("fixtures/scenes").join(id)) {
            if !f.to_string_lossy().ends_with(".truth.yaml")
                && f.extension().is_some_and(|e| e != "md")
            {
                out.push((id, f));
            }
        }
    }
    out
}

#[test]
fn sniff_matrix_every_fixture_is_claimed_by_its_own_reader_alone() {
    let registry = kokkaku_formats::registry();
    let mut failures = Vec::new();
    for (id, path) in claimed_fixtures() {
        let bytes = std::fs::read(&path).unwrap();
        let scores = registry.sniff_all(&bytes);
        let own = scores.iter().find(|(r, _)| *r == id).and_then(|(_, c)| *c);
        let Some(own) = own else {
            failures.push(format!(
                "{}: its own reader `{id}` does not claim it",
                path.display()
            ));
            continue;
        };
        for (other, c) in &scores {
            if *other != id && c.is_some_and(|c| c >= own) {
                failures.push(format!(
                    "{}: `{other}` claims it at {} ≥ its own reader `{id}` at {}",
                    path.display(),
                    c.map_or(0, |c| c.0),
                    own.0
                ));
            }
        }
        match registry.probe(&bytes, &path.display().to_string()) {
            Ok(r) if r.info().id == id => {}
            Ok(r) => failures.push(format!(
                "{}: probe picks `{}`, not `{id}`",
                path.display(),
                r.info().id
            )),
            Err(e) => failures.push(format!("{}: probe fails: {e}", path.display())),
        }
    }
    assert!(
        failures.is_empty(),
        "sniff matrix:\n{}",
        failures.join("\n")
    );
}

#[test]
fn every_claimed_fixture_reads_through_the_probe() {
    for (id, path) in claimed_fixtures() {
        let bytes = std::fs::read(&path).unwrap();
        let reader = kokkaku_formats::registry().get(id).unwrap();
        let rec = reader
            .read(
                &bytes,
                &path.display().to_string(),
                &kokkaku_model::ReadOptions::default(),
            )
            .unwrap_or_else(|e| panic!("{e}"));
        rec.check_invariants()
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}

#[test]
fn sniffers_refuse_the_empty_file_and_noise() {
    let noise: Vec<u8> = (0u32..4096)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    for reader in kokkaku_formats::registry().iter() {
        assert_eq!(
            reader.sniff(b""),
            None,
            "`{}` claims the empty file",
            reader.info().id
        );
        let c = reader.sniff(&noise);
        assert!(
            c.is_none_or(|c| c < kokkaku_model::Confidence::LIKELY),
            "`{}` claims random bytes at {:?}",
            reader.info().id,
            c
        );
    }
}
