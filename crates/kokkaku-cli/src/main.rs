//! The `kokkaku` binary: read legacy motion-capture takes in any dialect, label their sensors,
//! convert them. The command line and the YAML report are a stable contract
//! (`shared/spec/cli.md`); exit status 0 all went well, 1 some input failed, 2 the command line
//! was wrong or nothing could be read.

#![allow(clippy::print_stdout, clippy::print_stderr)] // a CLI prints

use std::process::ExitCode;

use clap::Parser;

use kokkaku_formats as _; // links every reader crate, so the registry sees them

mod args;
mod bulk;
mod commands;
mod export;
mod input;
mod labelling;
mod report;

/// How a command ended.
pub(crate) enum Outcome {
    /// Everything worked.
    Success,
    /// The work ran, but some inputs failed (each said on stderr and in the summary).
    SomeFailed,
}

fn main() -> ExitCode {
    // Long lines stay whole: a diagnostic's first line (`file:line:col: message`) is what logs
    // and scripts grep for.
    let _ = miette::set_hook(Box::new(|_| {
        Box::new(miette::MietteHandlerOpts::new().wrap_lines(false).build())
    }));
    let cli = args::Cli::parse();
    let result = match cli.command {
        args::Command::Formats(a) => commands::formats::run(&a),
        args::Command::Inspect(a) => commands::inspect::run(&a),
        args::Command::Label(a) => commands::label::run(&a),
        args::Command::Convert(a) => commands::convert::run(&a),
        args::Command::Render(a) => commands::render::run(&a),
    };
    match result {
        Ok(Outcome::Success) => ExitCode::SUCCESS,
        Ok(Outcome::SomeFailed) => ExitCode::from(1),
        Err(report) => {
            eprintln!("{report:?}");
            ExitCode::from(2)
        }
    }
}
