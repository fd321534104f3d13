//! `cargo xtask fuzz ID --seconds N`: run a reader's cargo-fuzz target, seeded with its
//! fixtures, on the stable toolchain.
//!
//! cargo-fuzz needs nightly flags (`-Zsanitizer`); `RUSTC_BOOTSTRAP=1` lets the stable
//! compiler accept them. Crashes land in `xtask/fuzz/artifacts/<id>/`; the working corpus in
//! `scratch/fuzz/<id>/` (not committed).

use std::path::Path;
use std::process::Command;

use anyhow::{Context as _, bail};

use crate::codegen::FUZZ_DIR;

pub(crate) fn run(root: &Path, id: &str, seconds: u64) -> anyhow::Result<()> {
    let crates = crate::codegen::format_crates(root)?;
    let ids: Vec<String> = if id == "all" {
        crates.iter().map(|c| c.id.clone()).collect()
    } else if crates.iter().any(|c| c.id == id) {
        vec![id.to_owned()]
    } else {
        bail!("no reader `{id}` (see `kokkaku formats`)");
    };
    let has_cargo_fuzz = Command::new("cargo")
        .args(["fuzz", "--version"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_cargo_fuzz {
        bail!("cargo-fuzz is not installed: `cargo install cargo-fuzz`");
    }
    for id in ids {
        let corpus = root.join("scratch/fuzz").join(&id);
        std::fs::create_dir_all(&corpus)?;
        let mut seeds = 0;
        for dir in [
            root.join("fixtures").join(&id).join("ok"),
            root.join("fixtures").join(&id).join("err"),
            root.join("fixtures/scenes").join(&id),
        ] {
            let Ok(entries) = std::fs::read_dir(&dir) else {
                continue;
            };
            for e in entries.filter_map(Result::ok) {
                let p = e.path();
                if p.is_file() && !p.to_string_lossy().ends_with(".truth.yaml") {
                    let name = format!("seed-{}", e.file_name().to_string_lossy());
                    std::fs::copy(&p, corpus.join(name))?;
                    seeds += 1;
                }
            }
        }
        eprintln!("fuzz {id}: {seeds} seeds, {seconds} s");
        let status = Command::new("cargo")
            .args(["fuzz", "run", "--fuzz-dir", FUZZ_DIR, &id])
            .arg(&corpus)
            .args([
                "--",
                &format!("-max_total_time={seconds}"),
                "-max_len=65536",
                "-rss_limit_mb=2048",
            ])
            .env("RUSTC_BOOTSTRAP", "1")
            .current_dir(root)
            .status()
            .context("starting cargo fuzz")?;
        if !status.success() {
            bail!(
                "fuzzing `{id}` failed ({status}): a build error above, or a crash whose input is \
                 in {FUZZ_DIR}/artifacts/{id}/"
            );
        }
    }
    Ok(())
}
