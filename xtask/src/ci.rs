//! `cargo xtask ci`: every check CI makes, in the order that fails fastest.

use std::path::Path;
use std::process::Command;

use anyhow::{Context as _, bail};

/// Runs a command in `dir`, failing with its command line if it fails.
pub(crate) fn run_in(
    dir: &Path,
    program: &str,
    args: &[&str],
    envs: &[(&str, &str)],
) -> anyhow::Result<()> {
    eprintln!("$ {program} {}", args.join(" "));
    let status = Command::new(program)
        .args(args)
        .envs(envs.iter().copied())
        .current_dir(dir)
        .status()
        .with_context(|| format!("starting {program}"))?;
    if !status.success() {
        bail!("`{program} {}` failed ({status})", args.join(" "));
    }
    Ok(())
}

pub(crate) fn run(root: &Path, scaffold: bool) -> anyhow::Result<()> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    run_in(root, &cargo, &["fmt", "--all", "--check"], &[])?;
    crate::codegen::run(root, true)?;
    crate::tidy::run(root)?;
    run_in(
        root,
        &cargo,
        &[
            "clippy",
            "--workspace",
            "--all-targets",
            "--locked",
            "--",
            "-D",
            "warnings",
        ],
        &[],
    )?;
    run_in(
        root,
        &cargo,
        &["test", "--workspace", "--locked", "--no-fail-fast"],
        &[("INSTA_UPDATE", "no"), ("INSTA_FORCE_PASS", "0")],
    )?;
    run_in(
        root,
        &cargo,
        &["doc", "--workspace", "--no-deps", "--locked"],
        &[("RUSTDOCFLAGS", "-D warnings")],
    )?;
    // Benchmarks are type-checked and linted by clippy's `--all-targets` above; building them
    // in release too would double CI's build time. Their numbers come from `cargo bench`.
    if scaffold {
        crate::new_format::check_scaffold(root)?;
    }
    eprintln!("ci: all checks passed");
    Ok(())
}

/// `cargo xtask snapshots accept`.
pub(crate) fn accept_snapshots(root: &Path) -> anyhow::Result<()> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    run_in(
        root,
        &cargo,
        &["test", "--workspace"],
        &[("INSTA_UPDATE", "always")],
    )?;
    run_in(root, "git", &["status", "--short", "--", "*.snap"], &[])
}
