//! The labelling engine: turns a [`kokkaku_model::Recording`] into body-part labels and a
//! skeleton. Pure: it never reads files, never prints, never touches YAML.
//!
//! The pipeline (see `labelling.md`):
//!
//! 1. [`clean()`]: mask dropouts (reader-invalid, zero records, frozen repeats, NaN), repair
//!    hemisphere flips, mask outliers; the result is a [`CleanTake`], a cleaned and oriented
//!    view of the recording that exports can reuse.
//! 2. Either the paper's nine steps ([`Method::Paper`], module `paper`) on pairwise distance
//!    statistics ([`stats`]), or the default [`Method::Robust`] (module `robust`): joint-fit
//!    residuals per pair ([`jointfit`]), an exact search over body plans, left and right from
//!    the sense of the hinges, the up axis from the labelled head and feet ([`up`]).
//! 3. A [`LabelOutcome`]: the [`Labeling`] with a confidence per label
//!    and every warning, the cleaning counts, and (on request) a per-step trace.

pub mod clean;
pub mod determined;
pub mod jointfit;
mod linalg;
mod paper;
mod robust;
pub mod skeleton;
pub mod stats;
pub mod trace;
pub mod up;

use std::collections::BTreeMap;
use std::ops::Range;

use kokkaku_model::{Labeling, Part, Recording, SensorLabel, SignedAxis};

pub use clean::{CleanTake, CleaningCounts, clean};
pub use jointfit::{BoneFit, JointFit, fit_bone, fit_joint};
pub use skeleton::{SkeletonError, cleaned_recording, estimate_skeleton, skeleton_of};
pub use trace::TraceStep;

/// Which labelling method to run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Method {
    /// The default: the paper's structure where it is sound, joint fits, plan search, hinge
    /// sense for left and right, confidence from margins.
    #[default]
    Robust,
    /// The paper's nine steps exactly as `labelling.md` states them.
    Paper,
}

impl Method {
    /// The name used on the command line and in reports (`robust`, `paper`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Robust => "robust",
            Method::Paper => "paper",
        }
    }
}

/// How the up axis is chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum UpChoice {
    /// The data decide (head highest, feet lowest in upright frames), with the recording's
    /// canonical `+y` as the prior.
    #[default]
    Auto,
    /// Forced: this axis of the recording's canonical frame is up.
    Axis(SignedAxis),
}

/// The handedness of the recording's frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Handedness {
    /// Right-handed, as the canonical frame promises.
    #[default]
    Right,
    /// Written by software that mirrored an axis: the engine mirrors x before labelling.
    Left,
}

/// Options of [`label`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LabelOptions {
    /// Which method.
    pub method: Method,
    /// How the up axis is chosen.
    pub up: UpChoice,
    /// The recording frame's handedness.
    pub handedness: Handedness,
    /// Use only these frames (clamped to the take).
    pub frames: Option<Range<usize>>,
    /// Record the graph after each step.
    pub trace: bool,
}

/// What [`label`] returns.
#[derive(Clone, Debug, PartialEq)]
pub struct LabelOutcome {
    /// Parts, confidences, missing parts, skeleton, up axis and warnings.
    pub labeling: Labeling,
    /// Per sensor, in file order: what cleaning masked or repaired.
    pub cleaning: Vec<CleaningCounts>,
    /// The graph after each step, when [`LabelOptions::trace`] was set.
    pub trace: Option<Vec<TraceStep>>,
    /// How clearly the up axis won (0: a tie, 1: no contest).
    pub up_margin: f64,
    /// The take was point-reflected through the transmitter (it started in the other
    /// hemisphere); [`label_clean`] leaves the [`CleanTake`] reflected accordingly.
    pub reflected: bool,
}

/// The error of an input the engine cannot label at all.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum EngineError {
    /// Fewer sensors than the engine can do anything with.
    #[error("too few sensors: {0} (the body plan needs at least 11)")]
    TooFewSensors(usize),
    /// The take has no frames (or none in the range asked for).
    #[error("no frames to label{0}")]
    NoFrames(String),
    /// Sensors disagree on the number of frames.
    #[error("inconsistent recording: {0}")]
    Inconsistent(String),
}

/// The fewest sensors the body plan allows (`labelling.md`: 11 to 15).
pub const MIN_SENSORS: usize = 11;
/// The most sensors the body plan allows.
pub const MAX_SENSORS: usize = 15;

/// Labels every sensor of a recording with a body part.
///
/// Returns an error only for input that cannot be labelled at all (fewer than 6 sensors, no
/// frames, ragged channels). Anything else gives a result, partial where the engine cannot
/// decide, with every unmet precondition and every low-margin decision in the warnings.
pub fn label(recording: &Recording, opts: &LabelOptions) -> Result<LabelOutcome, EngineError> {
    let n = recording.sensors.len();
    // Cleaning reads every sample of the whole take and tests the samples' invariants as it
    // goes; only the shape must hold before it indexes the channels. Where it reads only some
    // frames (or there is nothing to clean), the whole check runs first, as it always did.
    let fused = opts.frames.is_none() && n >= 6 && recording.is_shaped();
    if !fused {
        recording
            .check_invariants()
            .map_err(EngineError::Inconsistent)?;
    }
    if n < 6 {
        return Err(EngineError::TooFewSensors(n));
    }
    let mut take = clean(recording, opts.frames.clone(), opts.handedness);
    if !take.samples_sound {
        // The whole check names the first violation.
        recording
            .check_invariants()
            .map_err(EngineError::Inconsistent)?;
    }
    if take.frames() == 0 {
        return Err(EngineError::NoFrames(match &opts.frames {
            Some(r) => format!(" in {}..{}", r.start, r.end),
            None => String::new(),
        }));
    }
    Ok(label_clean(&mut take, opts))
}

/// Labels an already cleaned take (see [`clean()`]); the take keeps what labelling decided
/// about it (the hemisphere reflection), so exports can reuse it as the labelling saw it.
/// `opts.frames` and `opts.handedness` are ignored here: they shaped the take.
pub fn label_clean(take: &mut CleanTake<'_>, opts: &LabelOptions) -> LabelOutcome {
    let recording = take.recording();
    let n = take.sensors();
    let mut warnings = Vec::new();
    if n < MIN_SENSORS {
        warnings.push(format!(
            "precondition not met: {n} sensors, fewer than {MIN_SENSORS}; the body plan cannot be complete"
        ));
    } else if n > MAX_SENSORS {
        warnings.push(format!(
            "precondition not met: {n} sensors, more than {MAX_SENSORS}; some sensors stay unlabelled"
        ));
    }
    if opts.handedness == Handedness::Left {
        warnings.push("handedness left: x mirrored before labelling".into());
    }
    warnings.extend(take.warnings.iter().cloned());
    let result = match opts.method {
        Method::Paper => paper::run(take, opts),
        Method::Robust => robust::run(take, opts),
    };
    take.set_reflected(result.reflected);
    warnings.extend(result.warnings);
    let sensors = recording
        .sensors
        .iter()
        .enumerate()
        .map(|(index, s)| SensorLabel {
            index,
            name: s.name.clone(),
            part: result.parts[index],
            confidence: if result.parts[index].is_some() {
                result.confidence[index].clamp(0.0, 1.0)
            } else {
                0.0
            },
        })
        .collect::<Vec<_>>();
    let undecided: Vec<&str> = sensors
        .iter()
        .filter(|s| s.part.is_none())
        .map(|s| s.name.as_str())
        .collect();
    if !undecided.is_empty() {
        warnings.push(format!("undecided sensors: {}", undecided.join(", ")));
    }
    let present = |p: Part| sensors.iter().any(|s| s.part == Some(p));
    let missing = Part::ALL.into_iter().filter(|p| !present(*p)).collect();
    let mut skeleton = BTreeMap::new();
    for p in Part::ALL {
        if present(p)
            && let Some(parent) = p.parent_among(present)
        {
            skeleton.insert(p, parent);
        }
    }
    LabelOutcome {
        labeling: Labeling {
            method: opts.method.name(),
            sensors,
            missing,
            skeleton,
            up: result.up,
            warnings,
        },
        cleaning: take.counts.clone(),
        trace: opts.trace.then_some(result.trace),
        up_margin: result.up_margin,
        reflected: result.reflected,
    }
}

/// What a method hands back to [`label`].
pub(crate) struct MethodResult {
    /// Per sensor, in file order.
    pub(crate) parts: Vec<Option<Part>>,
    /// Per sensor, 0..1.
    pub(crate) confidence: Vec<f64>,
    pub(crate) warnings: Vec<String>,
    pub(crate) trace: Vec<TraceStep>,
    pub(crate) up: SignedAxis,
    pub(crate) up_margin: f64,
    /// The take must be point-reflected (it started in the other hemisphere).
    pub(crate) reflected: bool,
}

/// Diagnostics for development: the joint-fit residuals of the true edges against the rest.
#[doc(hidden)]
pub fn debug_fits(recording: &Recording, truth: &[Part]) -> String {
    robust::debug(recording, truth)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DQuat, DVec3};
    use kokkaku_synth::{Motion, TakeSpec, generate};

    /// Cleaning tests the samples' invariants on its read of them; `label` must still refuse
    /// every take the whole check refuses, with its message, and accept the others.
    #[test]
    fn an_unsound_valid_sample_is_refused_with_the_checks_message() {
        let good = generate(&TakeSpec::new(Motion::Kata, 7)).recording;
        assert!(label(&good, &LabelOptions::default()).is_ok());
        let nan = DVec3::new(0.1, f64::NAN, 0.2);
        let long = DQuat::from_xyzw(0.0, 0.0, 0.6, 0.8001);
        // Frame 0 goes sample by sample, frame 100 in the middle of a calm block.
        for (sensor, t, p, q) in [
            (3, 100, Some(nan), None),
            (5, 100, None, Some(long)),
            (0, 0, None, Some(long)),
            (9, 0, Some(DVec3::splat(f64::INFINITY)), None),
            (14, 299, None, Some(long)),
        ] {
            for frames in [None, Some(0..50)] {
                let mut bad = good.clone();
                let s = &mut bad.sensors[sensor];
                if let Some(p) = p {
                    s.positions[t] = p;
                }
                if let Some(q) = q {
                    s.orientations.as_mut().unwrap()[t] = q;
                }
                let opts = LabelOptions {
                    frames: frames.clone(),
                    ..LabelOptions::default()
                };
                let want = bad.check_invariants().unwrap_err();
                assert_eq!(
                    label(&bad, &opts).unwrap_err(),
                    EngineError::Inconsistent(want),
                    "sensor {sensor} frame {t} frames {frames:?}"
                );
                // Marked invalid by the reader, the same sample breaks nothing.
                bad.sensors[sensor].valid[t] = false;
                assert!(label(&bad, &opts).is_ok());
            }
        }
    }
}
