//! The label report (the YAML contract of `shared/spec/cli.md`) and YAML output behind one
//! function, so that replacing `serde_yaml` (archived upstream) touches one file.

use std::collections::BTreeMap;

use kokkaku_engine::LabelOutcome;
use kokkaku_model::{Part, Recording};
use serde::Serialize;

/// Serialises a report as YAML.
pub(crate) fn to_yaml<T: Serialize>(value: &T) -> miette::Result<String> {
    serde_yaml::to_string(value)
        .map_err(|e| miette::miette!(code = "kokkaku::yaml", "cannot write YAML: {e}"))
}

/// Rounds for reports: stable across platforms, −0 printed as 0.
pub(crate) fn round(v: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    let r = (v * scale).round() / scale;
    if r == 0.0 { 0.0 } else { r }
}

/// The warning of a take that is upside down along its declared up.
///
/// Point-reflecting the positions (a take recorded in the transmitter's other hemisphere: the
/// device reports −p, orientations untouched) and rotating everything half a turn (a
/// transmitter mounted upside down, or axes turned by other software) both fit every joint;
/// they differ by a mirror, so no data can tell them apart. The engine takes the first.
pub(crate) const UPSIDE_DOWN: &str = "the body is upside down along the file's declared up: \
taken as recorded in the transmitter's other hemisphere and point-reflected; the data cannot \
tell this from a transmitter mounted upside down (or axes rotated by other software), which \
would swap left and right — if so, rerun with `--up -y`";

/// The most confidence a left/right label gets when the take's mirror reading is as good.
pub(crate) const SIDE_GUESS_CONFIDENCE: f64 = 0.5;

/// One sensor's line of the report.
#[derive(Serialize)]
pub(crate) struct SensorLine {
    pub(crate) index: usize,
    pub(crate) name: String,
    pub(crate) part: Option<Part>,
    pub(crate) confidence: f64,
}

/// What cleaning did to one sensor.
#[derive(Serialize)]
pub(crate) struct CleaningLine {
    index: usize,
    reader_invalid: usize,
    zero_records: usize,
    frozen: usize,
    nan: usize,
    flips_repaired: usize,
    outliers_masked: usize,
    valid: usize,
}

/// One step of the trace.
#[derive(Serialize)]
pub(crate) struct TraceLine {
    step: String,
    decided: BTreeMap<usize, Part>,
    edges: Vec<[usize; 2]>,
    note: String,
}

/// The report of `kokkaku label` (and `convert --to yaml`).
#[derive(Serialize)]
pub(crate) struct LabelReport {
    pub(crate) source: String,
    pub(crate) format: &'static str,
    pub(crate) method: &'static str,
    pub(crate) frames: usize,
    pub(crate) sensors: Vec<SensorLine>,
    pub(crate) missing: Vec<Part>,
    pub(crate) skeleton: BTreeMap<Part, Part>,
    pub(crate) warnings: Vec<String>,
    /// The canonical axis taken as up, and how clearly it won (0..1).
    pub(crate) up: String,
    pub(crate) up_margin: f64,
    /// The take started in the other hemisphere and was point-reflected.
    pub(crate) reflected: bool,
    /// The lowest label confidence (1 when there are no sensors).
    pub(crate) min_confidence: f64,
    pub(crate) cleaning: Vec<CleaningLine>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) trace: Option<Vec<TraceLine>>,
    /// The estimated joint centres (`convert --to yaml`): per joint its residual and bone.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) joints: Option<Vec<crate::export::JointLine>>,
}

impl LabelReport {
    pub(crate) fn new(
        source: &str,
        format: &'static str,
        recording: &Recording,
        outcome: &LabelOutcome,
    ) -> Self {
        let l = &outcome.labeling;
        let mut warnings: Vec<String> = recording
            .reader_notes
            .iter()
            .map(|n| format!("reader: {n}"))
            .collect();
        warnings.extend(l.warnings.iter().cloned());
        if outcome.reflected {
            warnings.push(UPSIDE_DOWN.to_owned());
        }
        let sensors: Vec<SensorLine> = l
            .sensors
            .iter()
            .map(|s| {
                // An upside-down take has two readings, mirror images of each other; the
                // side of a limb part is then a guess, and its confidence says so.
                let sided = s.part.is_some_and(|p| p.side().is_some());
                let confidence = if outcome.reflected && sided {
                    s.confidence.min(SIDE_GUESS_CONFIDENCE)
                } else {
                    s.confidence
                };
                SensorLine {
                    index: s.index,
                    name: s.name.clone(),
                    part: s.part,
                    confidence: round(confidence, 3),
                }
            })
            .collect();
        LabelReport {
            source: source.to_owned(),
            format,
            method: l.method,
            frames: recording.frame_count(),
            min_confidence: sensors.iter().map(|s| s.confidence).fold(1.0, f64::min),
            sensors,
            missing: l.missing.clone(),
            skeleton: l.skeleton.clone(),
            warnings,
            up: l.up.to_string(),
            up_margin: round(outcome.up_margin, 3),
            reflected: outcome.reflected,
            cleaning: outcome
                .cleaning
                .iter()
                .enumerate()
                .map(|(index, c)| CleaningLine {
                    index,
                    reader_invalid: c.reader_invalid,
                    zero_records: c.zero_records,
                    frozen: c.frozen,
                    nan: c.nan,
                    flips_repaired: c.flips_repaired,
                    outliers_masked: c.outliers_masked,
                    valid: c.valid,
                })
                .collect(),
            joints: None,
            trace: outcome.trace.as_ref().map(|steps| {
                steps
                    .iter()
                    .map(|s| TraceLine {
                        step: s.name.clone(),
                        decided: s.decided.iter().copied().collect(),
                        edges: s.edges.iter().map(|&(a, b)| [a, b]).collect(),
                        note: s.note.clone(),
                    })
                    .collect()
            }),
        }
    }
}
