//! `cargo xtask tidy`: the repository's conventions, checked (also run as a test).
//!
//! - every `.rs` file opens with a `//!` module doc;
//! - every member's `[lints]` is `workspace = true` and every dependency `workspace = true`
//!   (the cargo-fuzz project `xtask/fuzz` is its own workspace and is left out);
//! - every `formats/<d>` has a `README.md`, a non-empty `fixtures/<d>/ok/` and a
//!   `fixtures/<d>/README.md`;
//! - no pending snapshot (`*.snap.new`, `*.pending-snap`) is present;
//! - every reader snapshot names a fixture that exists, and every fixture has a snapshot.

use std::path::{Path, PathBuf};

use anyhow::bail;

/// All files below `dir`, skipping `target`, `.git` and `scratch`.
fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.filter_map(Result::ok) {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if p.is_dir() {
            if !matches!(name.as_str(), "target" | ".git" | "scratch" | "fuzz") {
                walk(&p, out);
            }
        } else {
            out.push(p);
        }
    }
}

/// Every problem found, one line each.
pub(crate) fn problems(root: &Path) -> anyhow::Result<Vec<String>> {
    let mut problems = Vec::new();
    let mut files = Vec::new();
    for top in ["crates", "formats", "xtask"] {
        walk(&root.join(top), &mut files);
    }
    files.sort();
    let rel = |p: &Path| p.strip_prefix(root).unwrap_or(p).display().to_string();

    for f in files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "rs"))
    {
        let text = std::fs::read_to_string(f)?;
        let first = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
        if !first.starts_with("//!") {
            problems.push(format!("{}: does not open with a `//!` module doc", rel(f)));
        }
    }
    for f in files
        .iter()
        .filter(|f| f.file_name().is_some_and(|n| n == "Cargo.toml"))
    {
        let value: toml::Table = std::fs::read_to_string(f)?.parse()?;
        let lints_ok = value
            .get("lints")
            .and_then(|l| l.get("workspace"))
            .and_then(toml::Value::as_bool)
            == Some(true);
        if !lints_ok {
            problems.push(format!("{}: `[lints]` must be `workspace = true`", rel(f)));
        }
        for section in ["dependencies", "dev-dependencies", "build-dependencies"] {
            let Some(deps) = value.get(section).and_then(toml::Value::as_table) else {
                continue;
            };
            for (name, spec) in deps {
                if spec.get("workspace").and_then(toml::Value::as_bool) != Some(true) {
                    problems.push(format!(
                        "{}: [{section}] `{name}` must be `workspace = true`",
                        rel(f)
                    ));
                }
            }
        }
    }
    for c in crate::codegen::format_crates(root)? {
        let d = &c.dir;
        if !root.join("formats").join(d).join("README.md").is_file() {
            problems.push(format!("formats/{d}: no README.md"));
        }
        let fixtures = root.join("fixtures").join(&c.id);
        if !fixtures.join("README.md").is_file() {
            problems.push(format!(
                "fixtures/{}: no README.md (provenance of every file)",
                c.id
            ));
        }
        let ok: Vec<String> = list(&fixtures.join("ok"));
        let err: Vec<String> = list(&fixtures.join("err"));
        if ok.is_empty() {
            problems.push(format!("fixtures/{}/ok: no fixture", c.id));
        }
        let snaps = list(&root.join("formats").join(d).join("tests/snapshots"));
        for s in &snaps {
            let Some(stem) = s.strip_suffix(".snap") else {
                continue;
            };
            let Some((_, fixture)) = stem.split_once('@') else {
                continue;
            };
            if !ok.iter().chain(&err).any(|f| f == fixture) {
                problems.push(format!(
                    "formats/{d}/tests/snapshots/{s}: no fixture `{fixture}`"
                ));
            }
        }
        for f in ok.iter().chain(&err) {
            if !snaps.iter().any(|s| s.ends_with(&format!("@{f}.snap"))) {
                problems.push(format!("fixtures/{}/…/{f}: no snapshot", c.id));
            }
        }
    }
    let mut all = Vec::new();
    walk(root, &mut all);
    for f in all {
        let name = f
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if name.ends_with(".snap.new") || name.ends_with(".pending-snap") {
            problems.push(format!(
                "{}: pending snapshot (review or delete it)",
                rel(&f)
            ));
        }
    }
    Ok(problems)
}

fn list(dir: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut names: Vec<String> = entries
        .filter_map(Result::ok)
        .filter(|e| e.path().is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

pub(crate) fn run(root: &Path) -> anyhow::Result<()> {
    let problems = problems(root)?;
    if problems.is_empty() {
        return Ok(());
    }
    for p in &problems {
        eprintln!("tidy: {p}");
    }
    bail!("tidy found {} problem(s)", problems.len())
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_repository_is_tidy() {
        let problems = super::problems(&crate::project_root()).unwrap();
        assert!(problems.is_empty(), "{}", problems.join("\n"));
    }
}
