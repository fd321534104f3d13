//! `cargo xtask fuzz ID --seconds N`: run a reader's cargo-fuzz target, seeded with its
//! fixtures, on the stable toolchain.
//!
//! cargo-fuzz needs nightly flags (`-Zsanitizer`); `RUSTC_BOOTSTRAP=1` lets the stable
//! compiler accept them. Crashes land in `xtask/fuzz/artifacts/<id>/`; the working corpus in
//! `scratch/fuzz/<id>/` (not committed).
//!
//! Besides panics (the address sanitizer is on, and so are overflow checks), libFuzzer is told
//! to fail on a hang (one input running longer than [`TIMEOUT_SECONDS`]) and on a single
//! allocation of [`MALLOC_LIMIT_MB`] or more: inputs are capped at [`MAX_LEN`] bytes, so the
//! contract's heap bound is a few MiB and such an allocation can only follow a header's count.
//! It prints its final statistics (executions, exec/s, peak RSS); the run ends with the
//! corpus size.

use std::path::Path;
use std::process::Command;

use anyhow::{Context as _, bail};

use crate::codegen::FUZZ_DIR;

/// Longest input tried, in bytes.
const MAX_LEN: usize = 65_536;
/// One input running longer than this is a hang.
const TIMEOUT_SECONDS: u64 = 10;
/// One allocation this large (MiB) is an out-of-memory: 16 times the contract's bound at
/// [`MAX_LEN`].
const MALLOC_LIMIT_MB: usize = 64;
/// The whole process may not grow beyond this (MiB); the sanitizer's quarantine takes a few
/// hundred.
const RSS_LIMIT_MB: usize = 2048;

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
                &format!("-max_len={MAX_LEN}"),
                &format!("-timeout={TIMEOUT_SECONDS}"),
                &format!("-malloc_limit_mb={MALLOC_LIMIT_MB}"),
                &format!("-rss_limit_mb={RSS_LIMIT_MB}"),
                "-print_final_stats=1",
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
        let units = std::fs::read_dir(&corpus)?.filter_map(Result::ok).count();
        eprintln!(
            "fuzz {id}: {seconds} s, no finding, corpus {units} inputs in {}",
            corpus.display()
        );
    }
    Ok(())
}
