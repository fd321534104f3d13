//! From a read recording to the exported bytes (BVH, CSV) and pictures (SVG): clean, label,
//! estimate the skeleton, write. One pure function per output, shared by `convert` (one
//! file or a parallel collection) and `render`; outputs are deterministic byte for byte.

use kokkaku_engine::{
    EngineError, LabelOptions, LabelOutcome, clean, cleaned_recording, skeleton_of,
};
use kokkaku_export::{BvhOptions, BvhUnit, GraphStep};
use kokkaku_model::{MissingParts, Recording, Skeleton};
use serde::Serialize;

use crate::args::{BvhMissing, BvhUnits};
use crate::report::round;

/// A take labelled and fitted, as the writers need it.
pub(crate) struct Fitted {
    /// The cleaned recording (what labelling saw).
    pub(crate) recording: Recording,
    /// The labelling.
    pub(crate) outcome: LabelOutcome,
    /// The estimated skeleton, or why there is none.
    pub(crate) skeleton: Result<Skeleton, String>,
}

/// Cleans, labels and fits a recording with the same checks as `kokkaku_engine::label`.
pub(crate) fn fit(recording: &Recording, opts: &LabelOptions) -> Result<Fitted, String> {
    // The same preconditions and result as `label` (it runs `clean` and `label_clean`), but
    // keeping the cleaned take, which the writers need. The checks are `label`'s own, repeated
    // here rather than labelling twice (labelling is a third of a take's conversion).
    let cannot = |e: EngineError| format!("cannot label: {e}");
    recording
        .check_invariants()
        .map_err(|e| cannot(EngineError::Inconsistent(e)))?;
    if recording.sensors.len() < 6 {
        return Err(cannot(EngineError::TooFewSensors(recording.sensors.len())));
    }
    let mut take = clean(recording, opts.frames.clone(), opts.handedness);
    if take.frames() == 0 {
        return Err(cannot(EngineError::NoFrames(match &opts.frames {
            Some(r) => format!(" in {}..{}", r.start, r.end),
            None => String::new(),
        })));
    }
    let outcome = kokkaku_engine::label_clean(&mut take, opts);
    // `estimate_skeleton` would build the cleaned recording a second time.
    let cleaned = cleaned_recording(&take);
    let skeleton = skeleton_of(&cleaned, &outcome.labeling).map_err(|e| e.to_string());
    Ok(Fitted {
        recording: cleaned,
        outcome,
        skeleton,
    })
}

/// The BVH unit for the command-line choice.
pub(crate) fn bvh_unit(u: BvhUnits) -> BvhUnit {
    match u {
        BvhUnits::Cm => BvhUnit::Centimetres,
        BvhUnits::M => BvhUnit::Metres,
        BvhUnits::In => BvhUnit::Inches,
    }
}

/// What BVH output makes of missing segments, for the command-line choice.
pub(crate) fn bvh_missing(m: BvhMissing) -> MissingParts {
    match m {
        BvhMissing::Absent => MissingParts::Absent,
        BvhMissing::Virtual => MissingParts::Virtual,
    }
}

/// The BVH text (bytes: it goes to a file as it is) and the skeleton's warnings, with a line
/// per virtual joint written.
pub(crate) fn bvh(
    fitted: &Fitted,
    unit: BvhUnit,
    missing: MissingParts,
) -> Result<(Vec<u8>, Vec<String>), String> {
    let skeleton = fitted.skeleton.as_ref().map_err(Clone::clone)?;
    let mut warnings = skeleton.warnings.clone();
    warnings.extend(virtual_warnings(skeleton, missing));
    if fitted.recording.frame_rate.is_none() {
        warnings.push(format!(
            "the file gives no frame rate: Frame Time {} s written",
            kokkaku_export::fmt_num(kokkaku_export::DEFAULT_FRAME_TIME, 8)
        ));
    }
    let text = kokkaku_export::write_bvh_bytes(
        &fitted.recording,
        skeleton,
        &BvhOptions {
            unit,
            up: fitted.outcome.labeling.up,
            missing,
        },
    );
    Ok((text, warnings))
}

/// One line per virtual joint `missing` writes: where it sits and how it moves. A take with
/// missing segments but no orientations says that they stay absent.
pub(crate) fn virtual_warnings(skeleton: &Skeleton, missing: MissingParts) -> Vec<String> {
    if missing != MissingParts::Virtual {
        return Vec::new();
    }
    if skeleton.positions_only && skeleton.joints.iter().any(|j| !j.spans_missing.is_empty()) {
        return vec![
            "positions only: missing parts stay absent (no sensor frame holds a virtual joint)"
                .to_owned(),
        ];
    }
    skeleton
        .joints
        .iter()
        .filter_map(|j| {
            let v = skeleton.virtual_of(j, missing)?;
            Some(format!(
                "virtual joint {} for the missing segment: fixed on {}, {:.1} mm to {}'s joint (RMS {:.1} mm), swing only",
                v.part,
                j.parent,
                v.length * 1e3,
                j.part,
                v.rms * 1e3
            ))
        })
        .collect()
}

/// The labelled CSV text.
pub(crate) fn csv(fitted: &Fitted) -> String {
    kokkaku_export::write_csv(
        &fitted.recording,
        &fitted.outcome.labeling,
        fitted.outcome.labeling.up,
    )
}

/// One joint's line of the report: where the fit put it and how well it fits.
#[derive(Serialize)]
pub(crate) struct JointLine {
    part: kokkaku_model::Part,
    parent: kokkaku_model::Part,
    /// RMS residual, millimetres.
    rms_mm: f64,
    /// Bone length from the parent's joint, millimetres.
    bone_mm: f64,
    /// Directions the take leaves the joint free along (1: a hinge; 2–3: barely bent).
    free_axes: u8,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    spans_missing: Vec<kokkaku_model::Part>,
    /// With `--bvh-missing virtual`: the virtual joint the BVH writes for the missing segment
    /// between `parent` and this part.
    #[serde(skip_serializing_if = "Option::is_none")]
    virtual_joint: Option<VirtualLine>,
}

/// A virtual joint's entry under the joint spanning its missing segment.
#[derive(Serialize)]
pub(crate) struct VirtualLine {
    /// The missing part (the BVH joint's name).
    part: kokkaku_model::Part,
    /// From the parent's joint to the virtual joint, millimetres.
    offset_mm: f64,
    /// The virtual segment's length (to this part's joint), millimetres.
    bone_mm: f64,
    /// RMS deviation of that length over the take, millimetres.
    rms_mm: f64,
    /// Directions the take leaves the virtual joint free along on the parent's sensor.
    free_axes: u8,
}

/// The skeleton section of the report; with [`MissingParts::Virtual`] each spanning joint
/// also names its virtual joint.
pub(crate) fn joint_lines(skeleton: &Skeleton, missing: MissingParts) -> Vec<JointLine> {
    skeleton
        .joints
        .iter()
        .map(|j| JointLine {
            part: j.part,
            parent: j.parent,
            rms_mm: round(j.rms * 1e3, 2),
            bone_mm: round(skeleton.bone_in_parent(j).length() * 1e3, 1),
            free_axes: j.free_axes,
            spans_missing: j.spans_missing.clone(),
            virtual_joint: skeleton.virtual_of(j, missing).map(|v| VirtualLine {
                part: v.part,
                offset_mm: round(
                    (v.proximal - skeleton.proximal_offset(j.parent)).length() * 1e3,
                    1,
                ),
                bone_mm: round(v.length * 1e3, 1),
                rms_mm: round(v.rms * 1e3, 2),
                free_axes: v.free_axes,
            }),
        })
        .collect()
}

/// The skeleton picture at `frame` (`None`: the first upright frame).
pub(crate) fn picture(fitted: &Fitted, frame: Option<usize>, title: &str) -> String {
    let l = &fitted.outcome.labeling;
    let frame = frame.unwrap_or_else(|| kokkaku_export::upright_frame(&fitted.recording, l, l.up));
    kokkaku_export::render_skeleton(
        &fitted.recording,
        l,
        fitted.skeleton.as_ref().ok(),
        l.up,
        frame,
        title,
    )
}

/// One picture per labelling step: (file stem, SVG), in step order.
pub(crate) fn step_pictures(fitted: &Fitted, frame: Option<usize>) -> Vec<(String, String)> {
    let l = &fitted.outcome.labeling;
    let frame = frame.unwrap_or_else(|| kokkaku_export::upright_frame(&fitted.recording, l, l.up));
    let steps: Vec<GraphStep> = fitted
        .outcome
        .trace
        .iter()
        .flatten()
        .map(|s| GraphStep {
            name: s.name.clone(),
            decided: s.decided.clone(),
            edges: s.edges.clone(),
            note: s.note.clone(),
        })
        .collect();
    steps
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let prev = k.checked_sub(1).map(|p| &steps[p]);
            let stem = format!("{:02}-{}", k + 1, sanitize(&s.name));
            (
                stem,
                kokkaku_export::render_step(&fitted.recording, l, l.up, frame, s, prev, k + 1),
            )
        })
        .collect()
}

/// A step name as a file name: letters, digits, `-` and `_` kept, the rest `_`.
fn sanitize(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}
