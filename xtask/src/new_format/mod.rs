//! `cargo xtask new-format ID`: scaffold a reader crate for a newly found dialect.
//!
//! It writes `formats/<ID>` (manifest, docs, a working example reader for a tiny placeholder
//! dialect, its sniffer, nom grammar, error type and fixture tests), `fixtures/<ID>` with one
//! ok and one err fixture and a provenance README, runs codegen so the bundle links the crate,
//! and runs the crate's tests once to accept their first snapshots. The engineer then replaces
//! the placeholder grammar with the real one.
//!
//! [`check_scaffold`] proves the path works: it scaffolds into a copy of the workspace and
//! checks the crate's tests pass and `kokkaku formats` lists it.

use std::path::Path;

use anyhow::{Context as _, bail};

mod templates;

/// `true` for a kebab-case id: lower-case letters, digits and single dashes.
fn valid_id(id: &str) -> bool {
    !id.is_empty()
        && id
            .bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-')
        && id.as_bytes()[0].is_ascii_lowercase()
        && !id.ends_with('-')
        && !id.contains("--")
}

/// `polhemus-fastrak` → `PolhemusFastrak`.
fn camel(id: &str) -> String {
    id.split('-')
        .map(|w| {
            let mut c = w.chars();
            c.next().map_or_else(String::new, |f| {
                f.to_ascii_uppercase().to_string() + c.as_str()
            })
        })
        .collect()
}

fn fill(template: &str, id: &str, ext: &str) -> String {
    template
        .replace("{{id}}", id)
        .replace(
            "{{crate}}",
            &format!("kokkaku_format_{}", id.replace('-', "_")),
        )
        .replace("{{package}}", &format!("kokkaku-format-{id}"))
        .replace("{{Type}}", &format!("{}Reader", camel(id)))
        .replace("{{ext}}", ext)
}

pub(crate) fn run(root: &Path, id: &str, ext: &str, accept: bool) -> anyhow::Result<()> {
    if !valid_id(id) {
        bail!("`{id}` is not a kebab-case id (lower-case letters, digits, dashes)");
    }
    if !ext.bytes().all(|b| b.is_ascii_alphanumeric()) || ext.is_empty() {
        bail!("`{ext}` is not a file ending (letters and digits, no dot)");
    }
    let crate_dir = root.join("formats").join(id);
    let fixture_dir = root.join("fixtures").join(id);
    if crate_dir.exists() || fixture_dir.exists() {
        bail!("formats/{id} or fixtures/{id} exists already");
    }
    for (rel, template) in templates::CRATE_FILES {
        write(&crate_dir.join(rel), &fill(template, id, ext))?;
    }
    for (rel, template) in templates::FIXTURE_FILES {
        write(
            &fixture_dir.join(fill(rel, id, ext)),
            &fill(template, id, ext),
        )?;
    }
    crate::codegen::run(root, false)?;
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let package = format!("kokkaku-format-{id}");
    if accept {
        crate::ci::run_in(
            root,
            &cargo,
            &["test", "-p", &package],
            &[("INSTA_UPDATE", "always"), ("CI", "")],
        )?;
    }
    eprintln!(
        "new-format: scaffolded formats/{id} and fixtures/{id}; replace the placeholder grammar in \
         formats/{id}/src/parse.rs, the fixtures, and the README, then `cargo xtask snapshots accept`"
    );
    Ok(())
}

fn write(path: &Path, contents: &str) -> anyhow::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(path, contents).with_context(|| format!("writing {}", path.display()))
}

/// Scaffolds a reader into a copy of the workspace and checks that it builds, passes its tests
/// and is listed by `kokkaku formats`. The copy shares this workspace's target directory so
/// the dependencies are not built again.
pub(crate) fn check_scaffold(root: &Path) -> anyhow::Result<()> {
    let copy = std::env::temp_dir().join(format!("kokkaku-scaffold-check-{}", std::process::id()));
    if copy.exists() {
        std::fs::remove_dir_all(&copy)?;
    }
    copy_tree(root, &copy)?;
    let target = std::env::var("CARGO_TARGET_DIR").map_or_else(|_| root.join("target"), Into::into);
    let target = target.display().to_string();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let envs = [("CARGO_TARGET_DIR", target.as_str())];
    let result = (|| {
        crate::ci::run_in(
            &copy,
            &cargo,
            &[
                "run",
                "--quiet",
                "-p",
                "xtask",
                "--",
                "new-format",
                "scaffold-probe",
                "--ext",
                "spr",
            ],
            &envs,
        )?;
        // The new crate's own tests must pass without accepting anything further.
        crate::ci::run_in(
            &copy,
            &cargo,
            &["test", "-p", "kokkaku-format-scaffold-probe"],
            &[envs[0], ("INSTA_UPDATE", "no")],
        )?;
        // The CLI of the copy, from the test build the tests just made (no second profile).
        let kokkaku = |args: &[&str]| {
            std::process::Command::new(&cargo)
                .args([
                    "run",
                    "--quiet",
                    "--profile",
                    "test",
                    "-p",
                    "kokkaku-cli",
                    "--",
                ])
                .args(args)
                .env("CARGO_TARGET_DIR", &target)
                .current_dir(&copy)
                .output()
        };
        let out = kokkaku(&["formats"])?;
        let listing = String::from_utf8_lossy(&out.stdout);
        if !out.status.success() || !listing.lines().any(|l| l.starts_with("scaffold-probe ")) {
            bail!("`kokkaku formats` does not list the scaffolded reader:\n{listing}");
        }
        let inspect = kokkaku(&["inspect", "fixtures/scaffold-probe/ok/0001_example.spr"])?;
        if !inspect.status.success() {
            bail!(
                "`kokkaku inspect` fails on the scaffold's example: {}",
                String::from_utf8_lossy(&inspect.stderr)
            );
        }
        eprintln!("scaffold check: the new-format scaffold builds, passes its tests and registers");
        Ok(())
    })();
    let _ = std::fs::remove_dir_all(&copy);
    result
}

/// Copies the workspace's sources (not `target`, `.git`, `scratch`).
fn copy_tree(from: &Path, to: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(to)?;
    for e in std::fs::read_dir(from)?.filter_map(Result::ok) {
        let name = e.file_name();
        let n = name.to_string_lossy();
        if matches!(n.as_ref(), "target" | ".git" | "scratch") {
            continue;
        }
        let (src, dst) = (e.path(), to.join(&name));
        if e.file_type()?.is_dir() {
            copy_tree(&src, &dst)?;
        } else if e.file_type()?.is_file() {
            std::fs::copy(&src, &dst)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_kebab_case() {
        assert!(valid_id("polhemus-fastrak-ascii"));
        assert!(valid_id("trc2"));
        for bad in ["", "Bva", "a--b", "a-", "-a", "a_b", "2a"] {
            assert!(!valid_id(bad), "{bad}");
        }
    }

    #[test]
    fn templates_fill_every_placeholder() {
        assert_eq!(camel("polhemus-fastrak"), "PolhemusFastrak");
        for (rel, t) in templates::CRATE_FILES
            .iter()
            .chain(templates::FIXTURE_FILES)
        {
            let filled = fill(t, "some-dialect", "sdx");
            assert!(!filled.contains("{{"), "{rel}: {filled}");
        }
    }
}
