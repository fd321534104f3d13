//! What earlier runs into the same output folder found, so that a rerun's summary keeps it.
//!
//! A rerun skips every output that exists, and the summary it writes replaces the last one:
//! without this, each skipped take would lose its dialect, sensors, frames, confidence,
//! warnings and review flag, and `--review` would forget the takes to check by eye. And an
//! interrupted run writes no summary at all. So every converted entry is also appended to a
//! journal in the output folder the moment its worker is done (`.kokkaku-journal.yaml`, one
//! list item ending in `complete: true`, so an item cut short by a kill is left out), and a
//! run starts by reading the last summary and the journal; a skipped output whose input and
//! output match an entry found there takes its details. The journal is removed once the
//! summary, which then holds everything, is written. Conversion is deterministic, so the
//! details are what converting the same input again would give.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use super::summary::{Entry, Outcome};

/// The journal's file name in the output folder.
pub(crate) const JOURNAL_FILE: &str = ".kokkaku-journal.yaml";

/// One input's details from an earlier run.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(default)]
struct Earlier {
    input: String,
    output: Option<String>,
    outcome: Option<Outcome>,
    dialect: Option<String>,
    sensors: Option<usize>,
    frames: Option<usize>,
    confidence: Option<f64>,
    review: bool,
    warnings: Vec<String>,
    complete: bool,
}

#[derive(Deserialize)]
struct EarlierSummary {
    #[serde(default)]
    inputs: Vec<Earlier>,
}

/// A journal line: the entry, then the mark that it was written whole.
#[derive(Serialize)]
struct Record<'a> {
    #[serde(flatten)]
    entry: &'a Entry,
    complete: bool,
}

/// Earlier runs' converted entries by (input, output), the journal's over the summary's,
/// and the input each output was written for.
pub(crate) struct Earliers {
    details: BTreeMap<(String, String), Earlier>,
    owners: BTreeMap<String, String>,
}

impl Earliers {
    /// Reads the last summary and the journal in `out_dir`; missing or damaged ones give
    /// nothing (the rerun then lists those takes as skipped without details, as before).
    pub(crate) fn load(out_dir: &Path, summary_file: &str) -> Self {
        let mut found = BTreeMap::new();
        let mut owners = BTreeMap::new();
        let mut keep = |e: Earlier| {
            if let Some(out) = &e.output {
                owners.insert(out.clone(), e.input.clone());
            }
            let converted = matches!(e.outcome, Some(Outcome::Converted | Outcome::Skipped));
            if converted
                && e.dialect.is_some()
                && let Some(out) = e.output.clone()
            {
                found.insert((e.input.clone(), out), e);
            }
        };
        if let Ok(text) = std::fs::read_to_string(out_dir.join(summary_file))
            && let Ok(s) = serde_yaml::from_str::<EarlierSummary>(&text)
        {
            s.inputs.into_iter().for_each(&mut keep);
        }
        if let Ok(text) = std::fs::read_to_string(out_dir.join(JOURNAL_FILE)) {
            for item in items(&text) {
                if let Ok([e]) = serde_yaml::from_str::<[Earlier; 1]>(item)
                    && e.complete
                {
                    keep(e);
                }
            }
        }
        Earliers {
            details: found,
            owners,
        }
    }

    /// The input an earlier run wrote this output for, if a record says.
    pub(crate) fn owner(&self, output: &str) -> Option<&str> {
        self.owners.get(output).map(String::as_str)
    }

    /// Gives a skipped entry the details an earlier run found for the same input and output.
    pub(crate) fn fill(&self, e: &mut Entry) {
        let Some(out) = &e.output else { return };
        let Some(prev) = self.details.get(&(e.input.clone(), out.clone())) else {
            return;
        };
        // Only the registry's own ids: the summary names a dialect by a `&'static str`.
        e.dialect = prev.dialect.as_deref().and_then(|id| {
            kokkaku_model::Registry::global()
                .get(id)
                .ok()
                .map(|r| r.info().id)
        });
        if e.dialect.is_none() {
            return;
        }
        e.sensors = prev.sensors;
        e.frames = prev.frames;
        e.confidence = prev.confidence;
        e.review = prev.review;
        e.warnings.clone_from(&prev.warnings);
    }
}

/// The journal's items: each starts with `- ` at the start of a line (a value's own lines
/// are indented), so an item cut short spoils only itself.
fn items(text: &str) -> Vec<&str> {
    let mut starts: Vec<usize> = text.match_indices("\n- ").map(|(i, _)| i + 1).collect();
    if text.starts_with("- ") {
        starts.insert(0, 0);
    }
    starts
        .iter()
        .enumerate()
        .map(|(k, &s)| &text[s..starts.get(k + 1).copied().unwrap_or(text.len())])
        .collect()
}

/// The journal being appended to by this run's workers.
pub(crate) struct Journal {
    path: PathBuf,
    file: Mutex<Option<std::fs::File>>,
}

impl Journal {
    /// Opens the journal for appending; if it cannot be opened, the run goes on without
    /// (only a rerun after an interruption would miss the details).
    pub(crate) fn open(out_dir: &Path) -> Self {
        let path = out_dir.join(JOURNAL_FILE);
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .ok();
        Journal {
            path,
            file: Mutex::new(file),
        }
    }

    /// Appends a converted entry, in one write.
    pub(crate) fn record(&self, entry: &Entry) {
        if entry.outcome != Outcome::Converted {
            return;
        }
        let Ok(text) = serde_yaml::to_string(&[Record {
            entry,
            complete: true,
        }]) else {
            return;
        };
        let mut guard = match self.file.lock() {
            Ok(g) => g,
            Err(poisoned) => poisoned.into_inner(),
        };
        if let Some(f) = guard.as_mut()
            && f.write_all(text.as_bytes()).is_err()
        {
            *guard = None;
        }
    }

    /// Removes the journal: called once the summary holds every entry.
    pub(crate) fn remove(self) {
        drop(self.file);
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_item_cut_short_is_left_out() {
        let whole = "- input: a\n  outcome: converted\n  dialect: bva\n  output: o/a\n  warnings:\n  - w\n  complete: true\n";
        let cut =
            "- input: b\n  outcome: converted\n  dialect: bva\n  output: o/b\n  warnings:\n  - w\n";
        let text = format!("{whole}{cut}");
        let parsed: Vec<Earlier> = items(&text)
            .into_iter()
            .filter_map(|i| serde_yaml::from_str::<[Earlier; 1]>(i).ok())
            .map(|[e]| e)
            .collect();
        assert_eq!(parsed.len(), 2);
        assert!(parsed[0].complete && parsed[0].warnings == ["w"]);
        assert!(!parsed[1].complete, "no end mark: not taken");
    }
}
