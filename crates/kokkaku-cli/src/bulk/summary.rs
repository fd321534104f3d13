//! `DIR/kokkaku-summary.yaml`: every input with its outcome, and totals. Inputs are listed in
//! the walk's order, so the same collection gives the same summary whatever `--jobs`.

use serde::{Deserialize, Serialize};

/// What happened to one input.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum Outcome {
    /// Read, labelled and written.
    Converted,
    /// Its output exists already (rerun without `--force`), or it is a file already listed
    /// (reached again through a symbolic link), or a folder not walked (a link looping
    /// back into the walk, an earlier run's output folder).
    Skipped,
    /// A reader claimed it but it could not be converted, or it could not be read at all
    /// (a dangling link, a folder that cannot be listed).
    Failed,
    /// No reader claims it, or it is no regular file (FIFO, socket, device; never opened).
    Unclaimed,
}

/// One input's line in the summary.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct Entry {
    pub(crate) input: String,
    pub(crate) outcome: Outcome,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) dialect: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) sensors: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) frames: Option<usize>,
    /// The lowest label confidence of the take.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) confidence: Option<f64>,
    /// Low confidence or an unlabelled sensor: check this take by eye (`kokkaku render`).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub(crate) review: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) output: Option<String>,
    /// The diagnostic's first line, for failed and unclaimed inputs; why, for skipped ones.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) reason: Option<String>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub(crate) warnings: Vec<String>,
}

impl Entry {
    pub(crate) fn new(input: String, outcome: Outcome) -> Self {
        Entry {
            input,
            outcome,
            dialect: None,
            sensors: None,
            frames: None,
            confidence: None,
            review: false,
            output: None,
            reason: None,
            warnings: Vec::new(),
        }
    }
}

/// Counts per outcome.
#[derive(Clone, Debug, Default, Serialize)]
pub(crate) struct Totals {
    pub(crate) inputs: usize,
    pub(crate) converted: usize,
    pub(crate) skipped: usize,
    pub(crate) failed: usize,
    pub(crate) unclaimed: usize,
    pub(crate) to_review: usize,
}

/// The whole summary file.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct Summary {
    pub(crate) kokkaku: &'static str,
    pub(crate) to: &'static str,
    pub(crate) totals: Totals,
    pub(crate) inputs: Vec<Entry>,
}

impl Summary {
    pub(crate) fn new(to: &'static str, inputs: Vec<Entry>) -> Self {
        let mut totals = Totals {
            inputs: inputs.len(),
            ..Totals::default()
        };
        for e in &inputs {
            match e.outcome {
                Outcome::Converted => totals.converted += 1,
                Outcome::Skipped => totals.skipped += 1,
                Outcome::Failed => totals.failed += 1,
                Outcome::Unclaimed => totals.unclaimed += 1,
            }
            totals.to_review += usize::from(e.review);
        }
        Summary {
            kokkaku: env!("CARGO_PKG_VERSION"),
            to,
            totals,
            inputs,
        }
    }
}
