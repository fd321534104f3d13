//! Progress of a bulk run: a bar on a terminal (files done/total, current file, rate, ETA), a
//! plain line per file when piped or with `--verbose`, nothing but failures with `--quiet`.

use std::io::IsTerminal as _;
use std::path::Path;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::summary::{Entry, Outcome};

pub(crate) struct Progress {
    bar: Option<ProgressBar>,
    lines: bool,
    quiet: bool,
}

impl Progress {
    pub(crate) fn new(total: u64, quiet: bool, verbose: bool) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = (terminal && !quiet && !verbose).then(|| {
            let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            if let Ok(style) = ProgressStyle::with_template(
                "{bar:30} {pos}/{len} files  {per_sec}  eta {eta}  {wide_msg}",
            ) {
                bar.set_style(style);
            }
            bar
        });
        Progress {
            bar,
            lines: !terminal || verbose,
            quiet,
        }
    }

    pub(crate) fn start(&self, input: &Path) {
        if let Some(bar) = &self.bar {
            bar.set_message(crate::input::shown(input));
        }
    }

    pub(crate) fn finish(&self, entry: &Entry) {
        if let Some(bar) = &self.bar {
            bar.inc(1);
            if entry.outcome == Outcome::Failed {
                bar.println(format!(
                    "failed: {}",
                    entry.reason.as_deref().unwrap_or(&entry.input)
                ));
            }
            return;
        }
        let failed = entry.outcome == Outcome::Failed;
        if self.quiet && !failed {
            return;
        }
        if self.lines || failed {
            let outcome = match entry.outcome {
                Outcome::Converted => "converted",
                Outcome::Skipped => "skipped",
                Outcome::Failed => "failed",
                Outcome::Unclaimed => "unclaimed",
            };
            let detail = entry
                .output
                .as_deref()
                .or(entry.reason.as_deref())
                .unwrap_or("");
            eprintln!("{outcome:9} {}  {detail}", entry.input);
        }
    }

    pub(crate) fn done(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
