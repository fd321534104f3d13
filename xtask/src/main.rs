//! Project tasks, run as `cargo xtask <task>` (the alias lives in `.cargo/config.toml`).
//!
//! `cargo xtask` alone lists the tasks. CI calls `cargo xtask ci`.

#![allow(clippy::print_stdout, clippy::print_stderr)] // a task runner reports on the terminal

use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

use kokkaku_formats as _; // every reader, for `sniff` and `fixtures`

mod bench;
mod ci;
mod codegen;
mod fixtures;
mod fuzz;
mod new_format;
mod sniff;
mod tidy;

/// kokkaku's project tasks.
#[derive(Debug, Parser)]
#[command(name = "cargo xtask", arg_required_else_help = true)]
struct Cli {
    #[command(subcommand)]
    task: Task,
}

#[derive(Debug, Subcommand)]
enum Task {
    /// Everything CI checks: fmt, clippy, tests, codegen, tidy, docs, the new-format scaffold.
    Ci {
        /// Skip the scaffold check (it copies the workspace and builds a new reader crate).
        #[arg(long)]
        no_scaffold: bool,
    },
    /// Regenerate the reader bundle's link list and the README's dialect table.
    Codegen {
        /// Fail if anything generated is stale instead of writing it.
        #[arg(long)]
        check: bool,
    },
    /// Check the repository's conventions (module docs, lints, fixtures, snapshots).
    Tidy,
    /// Scaffold a reader crate for a newly found dialect: `formats/<ID>` and `fixtures/<ID>`.
    NewFormat {
        /// Kebab-case id, e.g. `polhemus-fastrak-ascii`.
        id: String,
        /// File ending of the dialect, without the dot.
        #[arg(long, default_value = "txt")]
        ext: String,
        /// Do not run the new crate's tests to accept its first snapshot.
        #[arg(long)]
        no_test: bool,
    },
    /// Regenerate the synthetic-performer fixtures (`fixtures/scenes`).
    Fixtures {
        /// Write full-length takes to `scratch/full/` instead (for benchmarks).
        #[arg(long)]
        full: bool,
        /// Fail if the committed fixtures differ from a fresh generation.
        #[arg(long)]
        check: bool,
    },
    /// Fuzz one reader with cargo-fuzz (libFuzzer), seeded with its fixtures.
    Fuzz {
        /// Reader id (`kokkaku formats`); `all` fuzzes every reader in turn.
        id: String,
        /// How long to run, per reader.
        #[arg(long, default_value_t = 60)]
        seconds: u64,
    },
    /// Print every reader's confidence for each file (to debug dialect collisions).
    Sniff {
        /// Files to sniff.
        files: Vec<PathBuf>,
    },
    /// Benchmarks beyond criterion: `bulk` converts a 600-take collection end to end.
    Bench {
        /// Which benchmark (`bulk`).
        what: String,
        /// Number of takes in the collection.
        #[arg(long, default_value_t = 600)]
        takes: usize,
    },
    /// Accept changed snapshots without cargo-insta, then show what changed.
    Snapshots {
        #[command(subcommand)]
        action: SnapshotAction,
    },
}

#[derive(Debug, Subcommand)]
enum SnapshotAction {
    /// Run the tests with `INSTA_UPDATE=always` and print `git status` of the snapshots.
    Accept,
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let root = project_root();
    match cli.task {
        Task::Ci { no_scaffold } => ci::run(&root, !no_scaffold),
        Task::Codegen { check } => codegen::run(&root, check),
        Task::Tidy => tidy::run(&root),
        Task::NewFormat { id, ext, no_test } => new_format::run(&root, &id, &ext, !no_test),
        Task::Fixtures { full, check } => fixtures::run(full, check),
        Task::Sniff { files } => sniff::run(&files),
        Task::Fuzz { id, seconds } => fuzz::run(&root, &id, seconds),
        Task::Bench { what, takes } => match what.as_str() {
            "bulk" => bench::run(&root, takes),
            other => anyhow::bail!("unknown benchmark `{other}` (known: bulk)"),
        },
        Task::Snapshots {
            action: SnapshotAction::Accept,
        } => ci::accept_snapshots(&root),
    }
}

/// The workspace root: the parent of this crate's manifest directory.
///
/// Taken from the environment cargo sets when it runs the task, not from the path compiled
/// in: a binary built in one checkout may be run in another (the scaffold check does this).
pub(crate) fn project_root() -> PathBuf {
    let manifest = std::env::var_os("CARGO_MANIFEST_DIR")
        .map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")), PathBuf::from);
    manifest
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}
