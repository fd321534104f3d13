//! Joint centres of a labelled take: the [`Skeleton`] the BVH and SVG writers draw.
//!
//! For each parent–child pair of present parts, the joint is the point fixed in both sensors'
//! frames, found by linear least squares over every frame valid for both ([`fit_joint`](crate::fit_joint),
//! O'Brien et al. 2000), with its RMS residual. Where the segment between them has no sensor
//! (a foot on the thigh), no point is fixed in both frames: the two-point fit (a point on
//! each sensor at a constant distance, `jointfit::bone_anchored`, regularised towards the
//! sensors and with a single free hinge axis anchored at a neighbouring joint) finds the
//! child's own joint on its sensor (the ankle on the foot) and the missing segment's proximal
//! joint on the parent (the knee on the thigh; for a shin on the hips, the hip joint, which
//! the root uses). With missing parts absent from the BVH (the default), one joint must
//! stand for two in the chain, so the child's joint is held on the parent at its mean
//! position in the parent's frame; its residual is how far the missing segment's motion
//! carries the child's joint from there, and `free_axes` counts the directions the take
//! leaves it free on its sensor (standard error over `SPAN_LOOSE_M`). The joint is marked as
//! spanning the missing parts and the warnings say so and whether it is determined. The
//! fit's two points also make the missing segment a joint of its own
//! ([`VirtualJoint`]: the proximal point on the parent, the
//! constant length, its RMS and the proximal point's free directions), which a BVH written
//! with virtual joints (`kokkaku_model::MissingParts::Virtual`) swings from the parent to
//! the child's joint, so that the child follows the missing segment's bending. Positions-only
//! takes have nothing to fit: the sensor positions stand in for the joints. The joint
//! definitions (root at the midpoint of the legs' joints, end sites) are the model's
//! (`kokkaku_model::Skeleton`).
//!
//! Where the take does not determine a joint, the plain fit would answer with its ridge's
//! minimum-norm point, centimetres off. So the fit is re-solved without the ridge in the
//! directions the data pin down, the fit's standard error along them under 2 cm (the
//! residual over the root of the frames times the motion about the other axes, less what
//! the angle noise measured from second differences puts there); the others are left to a
//! prior. One such direction is a hinge: for elbow, wrist, knee, ankle and neck the joint
//! goes where the axis passes nearest the parent's proximal joint (the parent bone meets a
//! hinge axis at right angles) when the axis runs across the child's segment and the take
//! determines that proximal joint; a free axis along the segment (a forearm that turns but
//! hardly bends), a shoulder or hip swinging in one plane, a hinge below an undetermined
//! joint and a pair that barely moved keep the point nearest both sensors (the body plan's
//! prior: a joint lies between its two segments' sensors). What the report calls free
//! ([`SkeletonJoint::free_axes`]) is stricter, since the standard errors of a short noisy
//! take are optimistic: a direction is free unless the relative rotation about the other
//! axes exceeds ±1° and 25 times the angle noise; with two or more free axes the warnings say
//! the centre is a guess.
//!
//! Input: a cleaned take (validity masks, flip repair, mirror and reflection as labelling
//! left them) and its labelling. Pure: no I/O.

use glam::{DMat3, DQuat, DVec3};
use kokkaku_model::{
    Labeling, Limb, Part, Recording, Sensor, Skeleton, SkeletonJoint, VirtualJoint,
};

use crate::clean::CleanTake;
use crate::jointfit::{
    JointAccum, JointFit, RelSample, bone_anchored, bone_refit, conditioning_of,
};

/// Why no skeleton could be estimated.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SkeletonError {
    /// No sensor is labelled `hips`, so there is no root.
    #[error("no sensor is labelled hips: the skeleton has no root")]
    NoRoot,
    /// The take has no frames.
    #[error("the take has no frames")]
    NoFrames,
}

/// A joint whose fit leaves more than this RMS residual (metres) is called poor in the
/// warnings: sensors slipping on the skin, or a joint spanning a missing segment.
const POOR_FIT_M: f64 = 0.01;

/// The cleaned take as a plain recording: every sensor's cleaned positions and rotations
/// (flip repaired, mirrored and reflected as labelling decided), its validity the cleaning
/// mask, frames those of the take's view. What the writers export.
pub fn cleaned_recording(take: &CleanTake<'_>) -> Recording {
    let src = take.recording();
    let n = take.frames();
    let mut rec = Recording::new(src.source.clone());
    rec.frame_rate = src.frame_rate;
    rec.metadata.clone_from(&src.metadata);
    rec.reader_notes.clone_from(&src.reader_notes);
    for (i, s) in src.sensors.iter().enumerate() {
        let orientations = take.has_orientations().then(|| {
            (0..n)
                .map(|t| {
                    take.rotation(i, t)
                        .map_or(DQuat::IDENTITY, |m| DQuat::from_mat3(&m).normalize())
                })
                .collect()
        });
        rec.sensors.push(Sensor {
            name: s.name.clone(),
            positions: (0..n).map(|t| take.position(i, t)).collect(),
            orientations,
            valid: take.valid_mask(i).to_vec(),
            status: s
                .status
                .as_ref()
                .map(|st| st[take.frame_offset()..take.frame_offset() + n].to_vec()),
        });
    }
    rec
}

/// Estimates the skeleton of a labelled, cleaned take (see the module doc).
pub fn estimate_skeleton(
    take: &CleanTake<'_>,
    labeling: &Labeling,
) -> Result<Skeleton, SkeletonError> {
    if take.frames() == 0 {
        return Err(SkeletonError::NoFrames);
    }
    skeleton_of(&cleaned_recording(take), labeling)
}

/// [`estimate_skeleton`] on a recording already cleaned (e.g. by [`cleaned_recording`]):
/// its validity flags are taken as they are.
#[allow(clippy::too_many_lines)] // one pass over the parts, best read in one piece
pub fn skeleton_of(recording: &Recording, labeling: &Labeling) -> Result<Skeleton, SkeletonError> {
    let n = recording.frame_count();
    if n == 0 {
        return Err(SkeletonError::NoFrames);
    }
    let root_sensor = labeling
        .sensor_of(Part::Hips)
        .ok_or(SkeletonError::NoRoot)?;
    let oriented = recording.has_orientations();
    // Buffers of the per-joint fits, reused from joint to joint.
    let mut scratch = Scratch::default();
    let present = |p: Part| labeling.sensor_of(p).is_some();
    let mut joints = Vec::new();
    let mut warnings = Vec::new();
    // The hip joint on the hips sensor of each leg whose thigh is missing (the two-point
    // fit's proximal point), for the root.
    let mut span_hips: Vec<(Part, DVec3)> = Vec::new();
    // Per part, whether the fit of its joint left a direction to the prior (the solving
    // criterion, not the report's stricter `free_axes`): such a joint anchors no hinge.
    let mut left_to_prior = [false; Part::ALL.len()];
    for part in Part::ALL {
        let Some(sensor) = labeling.sensor_of(part) else {
            continue;
        };
        let Some(parent) = part.parent_among(present) else {
            continue;
        };
        let Some(parent_sensor) = labeling.sensor_of(parent) else {
            continue;
        };
        let spans_missing = spanned(part, parent);
        let (ps, cs) = (
            &recording.sensors[parent_sensor],
            &recording.sensors[sensor],
        );
        let joint = if oriented && spans_missing.len() == 1 {
            rel_samples(ps, cs, &mut scratch.samples);
            // The parent's proximal joint (parents come first) and the child's distal joint
            // anchor a hinge axis the two-point fit leaves free.
            // (A limb segment's: the chest's own proximal joint is the spine, no anchor
            // for a shoulder.)
            let prox = joints
                .iter()
                .find(|j: &&SkeletonJoint| j.part == parent && parent.limb().is_some())
                .map(|j| j.child_offset);
            let distal = distal_joint(recording, labeling, part, &mut scratch.extra);
            let span = span_fit(&scratch.samples, prox, distal);
            if parent == Part::Hips {
                span_hips.push((part, span.proximal));
            }
            SkeletonJoint {
                part,
                parent,
                parent_sensor,
                sensor,
                parent_offset: span.stand_in,
                child_offset: span.distal,
                rms: span.rms,
                frames: scratch.samples.len(),
                free_axes: span.free_axes,
                // A fit with nothing to fit (the two sensors never valid together) gives
                // no segment to write: the child stays on the parent as without the option.
                virtual_joint: (span.proximal.is_finite()
                    && span.distal.is_finite()
                    && span.length.is_finite()
                    && !scratch.samples.is_empty())
                .then(|| VirtualJoint {
                    part: spans_missing[0],
                    proximal: span.proximal,
                    length: span.length,
                    rms: span.bone_rms,
                    free_axes: span.proximal_free,
                }),
                spans_missing,
            }
        } else if oriented {
            // The pair's relative samples, built once for the fit and its refinement.
            rel_samples(ps, cs, &mut scratch.samples);
            let mut acc = JointAccum::default();
            for x in &scratch.samples {
                acc.add(x);
            }
            // What `fit_joint(ps, cs, &frames)` gives.
            let mut fit = acc.finish();
            // A hinge leaves the joint free along its axis: put it where the axis passes
            // nearest the parent's proximal joint (the bone meets its hinge axis at right
            // angles). Parents come first, so that joint is known — but only an anchor the
            // take determines helps: a proximal joint itself free along some axis (a
            // shoulder in a take that barely moves) can be centimetres off, and the hinge
            // would carry its error, where the fit's own answer along the axis (the point
            // nearest both sensors) is a guess of the hinge's own size. (Over 80 synthetic
            // takes of every motion at 60 and 150 frames, noise-free and with 2 mm and 0.5°
            // of noise, anchoring at any proximal joint left the mean per-take RMS error
            // 0.1–4 mm higher than this.)
            let prox = if hinge_anchored(part) {
                joints
                    .iter()
                    .find(|j: &&SkeletonJoint| j.part == parent && !left_to_prior[parent.index()])
                    .map(|j| j.child_offset)
            } else {
                None
            };
            let (refined, free, reported_free) = refine(&mut scratch, fit);
            left_to_prior[part.index()] = !free.is_empty();
            fit = refined;
            // Only a single free axis is a hinge; with more, the pair barely bent and the
            // fit's minimum-norm answer (the point nearest both sensors) is as good a guess.
            // The anchor holds for an axis across the child's segment; an axis along it (a
            // forearm that turns about its length but hardly bends) would drag the joint up
            // the parent bone to its proximal joint.
            if let (Some(prox), [(v_child, v_parent)]) = (prox, free.as_slice())
                && runs_across(fit.child_offset, *v_child)
            {
                let s = -(fit.parent_offset - prox).dot(*v_parent);
                fit.parent_offset += *v_parent * s;
                fit.child_offset += *v_child * s;
            }
            SkeletonJoint {
                part,
                parent,
                parent_sensor,
                sensor,
                parent_offset: fit.parent_offset,
                child_offset: fit.child_offset,
                rms: fit.rms,
                frames: fit.frames,
                free_axes: reported_free,
                spans_missing,
                virtual_joint: None,
            }
        } else {
            let (rms, used) = distance_spread(ps, cs);
            SkeletonJoint {
                part,
                parent,
                parent_sensor,
                sensor,
                parent_offset: DVec3::ZERO,
                child_offset: DVec3::ZERO,
                rms,
                frames: used,
                free_axes: 0,
                spans_missing,
                virtual_joint: None,
            }
        };
        if !joint.spans_missing.is_empty() {
            let names: Vec<&str> = joint.spans_missing.iter().map(|p| p.name()).collect();
            warnings.push(format!(
                "joint {parent}–{part} spans the missing {}: one joint stands for {}",
                names.join(", "),
                joint.spans_missing.len() + 1
            ));
            if oriented && joint.spans_missing.len() == 1 {
                warnings.push(if joint.free_axes > 0 {
                    format!(
                        "joint {parent}–{part}: the take leaves {part}'s joint free along {} axes on its sensor",
                        joint.free_axes
                    )
                } else {
                    format!(
                        "joint {parent}–{part}: {part}'s joint is determined on its sensor; held on {parent} it moves {:.1} mm RMS with the missing {}",
                        joint.rms * 1e3,
                        names.join(", ")
                    )
                });
            }
        }
        if joint.free_axes >= 2 && joint.spans_missing.is_empty() {
            warnings.push(format!(
                "joint {parent}–{part} barely bends in this take: its centre is a guess"
            ));
        }
        if oriented && joint.rms > POOR_FIT_M {
            warnings.push(format!(
                "joint {parent}–{part} fits poorly: RMS residual {:.1} mm",
                joint.rms * 1e3
            ));
        }
        joints.push(joint);
    }
    if !oriented {
        warnings.push("positions only: sensor positions stand in for the joints".to_owned());
    }
    // The root: midpoint of the legs' joints on the hips sensor (both legs always have a
    // thigh or a shin hanging off the hips in an allowed take).
    let legs: Vec<DVec3> = joints
        .iter()
        .filter(|j| j.parent == Part::Hips && matches!(j.part.limb(), Some((Limb::Leg, _))))
        .map(|j| {
            // A shin on the hips (thigh missing): the joint held on the hips stands for the
            // knee; the two-point fit's proximal point is the hip joint itself.
            span_hips
                .iter()
                .find(|(p, _)| *p == j.part)
                .map_or(j.parent_offset, |&(_, hip)| hip)
        })
        .collect();
    let root_offset = if oriented && !legs.is_empty() {
        legs.iter().copied().sum::<DVec3>() / legs.len() as f64
    } else {
        DVec3::ZERO
    };
    let end_sites = Part::ALL
        .into_iter()
        .filter(|&p| present(p) && !joints.iter().any(|j| j.parent == p))
        .map(|p| {
            let prox = if p == Part::Hips {
                root_offset
            } else {
                joints
                    .iter()
                    .find(|j| j.part == p)
                    .map_or(DVec3::ZERO, |j| j.child_offset)
            };
            // The proximal joint mirrored through the sensor, which sits about mid-segment.
            (p, -prox)
        })
        .collect();
    Ok(Skeleton {
        root_sensor,
        root_offset,
        joints,
        end_sites,
        positions_only: !oriented,
        warnings,
    })
}

/// Whether a hinge of this part's proximal joint is anchored by the parent's proximal joint:
/// elbow, wrist, knee and ankle (the parent bone runs at right angles to the hinge axis), and
/// the neck's nod. A shoulder or hip that swings in one plane only is left free along its
/// axis (the chest's and hips' "bones" to them run across the axis).
fn hinge_anchored(part: Part) -> bool {
    part == Part::Head || matches!(part.limb(), Some((_, 1 | 2)))
}

/// Whether a free axis (unit, child's frame) runs across the child's segment rather than
/// along it, seen from the child's sensor, which sits on the segment: more than 60° between
/// the axis and the direction to the joint (`child_offset`, whose component along the axis
/// is the point nearest both sensors). A hinge across the limb passes the sensor at about
/// its distance from the joint; the segment's own long axis passes it within its radius.
fn runs_across(child_offset: DVec3, axis: DVec3) -> bool {
    child_offset.normalize_or_zero().dot(axis).abs() < 0.5
}

/// Below this eigenvalue of `I − Q̄ᵀQ̄` (Q̄ the mean relative rotation), less the angle
/// noise's share, the fit leaves a direction of the child's frame to the prior whatever the
/// residual: rotations of about ±0.2° about the other axes. A noise-free take pins a joint
/// from less motion than any noisy one, but not from none (the sums would round).
const SOLVE_FLOOR: f64 = 1e-5;

/// Along a direction where the joint fit's standard error exceeds this (metres) the fit
/// keeps the prior's answer: `rms / √(frames · λ)`, with `λ` the eigenvalue of `I − Q̄ᵀQ̄` for
/// it less the angle noise's share. It replaced the reporting floor below for this, which
/// left joints that a long noisy take pins to millimetres to the hinge anchors and the
/// minimum-norm guess: over 80 synthetic takes of every motion (600 frames, 2 mm and 0.5° of
/// noise, other seeds than the tests'), the mean per-take RMS error over every joint went
/// from 20.5 to 10.7 mm and the takes over 2 cm from 19 to 3; 150-frame takes 21.1 → 18.2
/// mm, noise-free 60-frame takes 14.6 → 1.7 mm. Standard errors of a short noisy take are
/// optimistic (its residual is not white), hence 2 cm, not the 1 cm of `SPAN_LOOSE_M`: at
/// 1 cm, 150-frame noisy takes got worse.
const SOLVE_SE_M: f64 = 0.02;

/// Below this eigenvalue of `I − Q̄ᵀQ̄`, or [`NOISE_FACTOR`] times the angle noise, a
/// direction counts as free in the report ([`SkeletonJoint::free_axes`]): rotations of about
/// ±1° about the other axes give 2e-4, angle noise of 0.5° about 1e-4. (A nod of ±2° under
/// 2 mm noise still leaves the neck 1–2 cm uncertain; the residual says so.)
const FREE_AXIS: f64 = 2e-4;

/// How many times the angle-noise floor the motion about an axis must exceed for the report
/// to call a joint determined along the others (25: rotations of about ±5° under 0.5°
/// noise).
const NOISE_FACTOR: f64 = 25.0;

/// Buffers for [`refine`], kept across the joints of a take so that no joint allocates.
#[derive(Default)]
struct Scratch {
    /// The pair's relative samples over the frames valid for both, in frame order.
    samples: Vec<RelSample>,
    /// Frame-to-frame steps of the relative rotation.
    steps: Vec<DMat3>,
    /// Per window of three samples, the cosine of half the angle of its second difference.
    cos_half: Vec<f64>,
    /// A second pair's relative samples (the child's distal joint of a spanning joint).
    extra: Vec<RelSample>,
}

/// The relative samples (`Q = R_Pᵀ R_C`, `e = R_Pᵀ (p_C − p_P)`) of two sensors at every frame
/// valid for both, into `out` (cleared first); nothing for a sensor without orientations.
fn rel_samples(parent: &Sensor, child: &Sensor, out: &mut Vec<RelSample>) {
    out.clear();
    let (Some(op), Some(oc)) = (&parent.orientations, &child.orientations) else {
        return;
    };
    let frames = parent.frames().min(child.frames());
    // Room for every frame at once: a filtered iterator tells `extend` nothing of its length,
    // so it grew the vector element by element, checking the capacity at each.
    out.reserve(frames);
    for t in 0..frames {
        if parent.valid[t] && child.valid[t] {
            out.push(RelSample::new(
                DMat3::from_quat(op[t]),
                parent.positions[t],
                DMat3::from_quat(oc[t]),
                child.positions[t],
            ));
        }
    }
}

/// The directions along which the take leaves a joint fit to the prior (hinge axes: the
/// standard error along them over [`SOLVE_SE_M`]), each in the child's frame and, turned by
/// the mean relative rotation, in the parent's; the fit re-solved exactly (no ridge) in the
/// others, keeping `fit`'s answer in the free ones; and how many directions the report calls
/// free (the stricter [`FREE_AXIS`] and [`NOISE_FACTOR`] floor). The ridge of [`fit_joint`](crate::fit_joint) keeps a rigid pair finite but
/// biases a joint that moved only a little (a trunk that sways by ±1.5° moves by a
/// centimetre). The pair's samples are in `scratch.samples`.
fn refine(scratch: &mut Scratch, mut fit: JointFit) -> (JointFit, Vec<(DVec3, DVec3)>, u8) {
    let samples = &scratch.samples;
    if samples.is_empty() {
        return (fit, Vec::new(), 0);
    }
    let n = samples.len() as f64;
    let (mut sq, mut se, mut sqte) = (DMat3::ZERO, DVec3::ZERO, DVec3::ZERO);
    for s in samples {
        sq += s.q;
        se += s.e;
        sqte += s.q.transpose() * s.e;
    }
    let mean = sq / n;
    // Σ|c_P − Q c_C − e|² with c_P eliminated: n·(I − Q̄ᵀQ̄)·c_C = Q̄ᵀΣe − ΣQᵀe.
    let m = DMat3::IDENTITY - mean.transpose() * mean;
    let rhs = (mean.transpose() * se - sqte) / n;
    let (values, vectors) = symmetric_eigen(m);
    let noise = angle_noise(scratch);
    let samples = &scratch.samples;
    let floor = SOLVE_FLOOR.max(noise);
    let reported_floor = FREE_AXIS.max(NOISE_FACTOR * noise);
    let mut cc = DVec3::ZERO;
    let mut free = Vec::new();
    let mut reported_free = 0u8;
    for k in 0..3 {
        let v = vectors[k].normalize();
        reported_free += u8::from(values[k] < reported_floor);
        // The angle noise adds about its own size to every eigenvalue: the motion is the rest.
        let motion = values[k] - noise;
        if motion < floor || fit.rms > SOLVE_SE_M * (n * motion).sqrt() {
            cc += v * v.dot(fit.child_offset);
            free.push((v, (mean * v).normalize_or_zero()));
        } else {
            cc += v * (v.dot(rhs) / values[k]);
        }
    }
    let cp = (se + sq * cc) / n;
    let rss: f64 = samples
        .iter()
        .map(|s| (cp - s.q * cc - s.e).length_squared())
        .sum();
    fit.parent_offset = cp;
    fit.child_offset = cc;
    fit.rms = (rss / n).sqrt();
    (fit, free, reported_free)
}

/// The variance of the relative rotation's angle noise per axis, from second differences of
/// the relative rotation (the change between consecutive frame-to-frame steps): smooth motion
/// leaves almost none at tracker rates, noise of σ per axis leaves a squared angle of about
/// 18σ² (λ of noise alone is about 2σ²), so the median squared angle over 9 estimates 2σ².
/// Angle noise spreads the relative rotation in every direction: a direction counts as free
/// unless the motion about the other axes clearly exceeds it.
fn angle_noise(scratch: &mut Scratch) -> f64 {
    let Scratch {
        samples,
        steps,
        cos_half,
        ..
    } = scratch;
    // Each step once (a window of three samples shares its steps with its neighbours).
    steps.clear();
    steps.extend(samples.windows(2).map(|w| w[0].q.transpose() * w[1].q));
    cos_half.clear();
    cos_half.extend(steps.windows(2).map(|w| {
        let q = DQuat::from_mat3(&(w[0].transpose() * w[1])).normalize();
        q.w.abs().min(1.0)
    }));
    if cos_half.is_empty() {
        return 0.0;
    }
    // The median squared angle, (2·acos c)², falls as c rises: it is the angle of the median
    // of c taken from the top, so one selection and one acos instead of a sort of angles.
    let mid = cos_half.len() / 2;
    let (_, c, _) = cos_half.select_nth_unstable_by(mid, |a, b| b.total_cmp(a));
    let angle = 2.0 * c.acos();
    angle * angle / 9.0
}

/// Eigenvalues and eigenvectors of a symmetric 3×3 matrix (cyclic Jacobi rotations).
#[allow(clippy::needless_range_loop)] // rows p and q of a 3×3 matrix, by index
fn symmetric_eigen(m: DMat3) -> ([f64; 3], [DVec3; 3]) {
    // a[r][c]: row r, column c.
    let mut a = [[0.0; 3]; 3];
    for (r, row) in a.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = m.col(c)[r];
        }
    }
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..50 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        if off < 1e-30 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A ← A·J, then Jᵀ·A, and V ← V·J, J the rotation by (c, s) in the (p, q) plane.
            for row in &mut a {
                let (xp, xq) = (row[p], row[q]);
                row[p] = c * xp - s * xq;
                row[q] = s * xp + c * xq;
            }
            for k in 0..3 {
                let (xp, xq) = (a[p][k], a[q][k]);
                a[p][k] = c * xp - s * xq;
                a[q][k] = s * xp + c * xq;
            }
            for row in &mut v {
                let (xp, xq) = (row[p], row[q]);
                row[p] = c * xp - s * xq;
                row[q] = s * xp + c * xq;
            }
        }
    }
    let col = |k: usize| DVec3::new(v[0][k], v[1][k], v[2][k]);
    ([a[0][0], a[1][1], a[2][2]], [col(0), col(1), col(2)])
}

/// A direction of a two-point fit's point whose standard error exceeds this (metres) is
/// free. On noise-free sweep takes every point under it is within 6 mm of the truth (the
/// `spans` example); with 2 mm noise the standard errors are optimistic (see
/// `conditioning_of`), so a spanning joint is compared with a truth only where its
/// stand-in's residual is small too.
const SPAN_LOOSE_M: f64 = 0.01;

/// A joint spanning one missing segment, from the two-point fit (`bone_anchored`).
struct Span {
    /// The missing segment's proximal joint in the parent's frame (the hip on the hips for a
    /// missing thigh).
    proximal: DVec3,
    /// The child's own proximal joint in its frame (the ankle on the foot for a missing shin).
    distal: DVec3,
    /// Where the rigid chain holds that joint in the parent's frame: its mean position there.
    stand_in: DVec3,
    /// RMS distance of the child's joint from the stand-in: how far the missing segment's
    /// motion carries it (what the BVH, with one joint for two, cannot follow).
    rms: f64,
    /// Directions of the child's joint on its sensor the take leaves free (after anchoring).
    free_axes: u8,
    /// The fit's constant distance between `proximal` and `distal` (the missing segment's
    /// length, the virtual joint's bone).
    length: f64,
    /// RMS deviation of that distance.
    bone_rms: f64,
    /// Directions of `proximal` on the parent's sensor the take leaves free (after anchoring).
    proximal_free: u8,
}

/// The two-point fit of a spanning joint, regularised: first towards the sensors (the
/// minimum-norm answer along directions the motion leaves flat); then a single free axis of
/// either point is anchored where it passes nearest a known neighbouring joint, as a hinge is
/// (the bone meets its hinge axis at right angles): the parent's proximal joint for the
/// missing segment's proximal point (a knee on the thigh, nearest the hip), the child's
/// distal joint for the child's point (a knee on the shin, nearest the ankle). The child's
/// joint is then held on the parent at its mean position in the parent's frame: the point
/// fixed on the parent nearest it over the take, so that a BVH with one joint for two (the
/// contract's default: missing parts absent) carries the child's subtree from its own joint.
/// The proximal point, the length and their conditioning are kept for the virtual joint.
fn span_fit(samples: &[RelSample], prox: Option<DVec3>, distal: Option<DVec3>) -> Span {
    let mut b = bone_anchored(samples, DVec3::ZERO, DVec3::ZERO);
    let cond = conditioning_of(samples, &b);
    let slide = |point: DVec3, axis: DVec3, anchor: DVec3| point + axis * axis.dot(anchor - point);
    let (pl, cl) = (
        cond.parent.loose(SPAN_LOOSE_M),
        cond.child.loose(SPAN_LOOSE_M),
    );
    // A hinge axis runs across the segment, towards neither end: an axis along it (a forearm
    // that twists but hardly bends) would slide the joint to the other end.
    let across = |point: DVec3, axis: DVec3, anchor: DVec3| {
        (anchor - point).normalize_or_zero().dot(axis).abs() < 0.5
    };
    let anchor_p = prox.filter(|&a| pl == 1 && across(b.parent_offset, cond.parent.axes[0], a));
    let anchor_c = distal.filter(|&a| cl == 1 && across(b.child_offset, cond.child.axes[0], a));
    if anchor_p.is_some() || anchor_c.is_some() {
        let ap = anchor_p.map_or(b.parent_offset, |a| {
            slide(b.parent_offset, cond.parent.axes[0], a)
        });
        let ac = anchor_c.map_or(b.child_offset, |a| {
            slide(b.child_offset, cond.child.axes[0], a)
        });
        b = bone_refit(samples, &b, ap, ac);
    }
    // An anchored axis counts as determined, as a single joint's anchored hinge does
    // (`determined.rs`): on noise-free sweeps the anchored knees land within a millimetre,
    // the anchored elbows of a take whose arms barely move within 15 mm.
    let free_axes = cl - usize::from(anchor_c.is_some());
    let proximal_free = pl - usize::from(anchor_p.is_some());
    let c = b.child_offset;
    let n = samples.len().max(1) as f64;
    let mean = samples.iter().map(|s| s.q * c + s.e).sum::<DVec3>() / n;
    let spread = samples
        .iter()
        .map(|s| (s.q * c + s.e - mean).length_squared())
        .sum::<f64>()
        / n;
    Span {
        proximal: b.parent_offset,
        distal: c,
        stand_in: mean,
        rms: if samples.is_empty() {
            f64::INFINITY
        } else {
            spread.sqrt()
        },
        free_axes: u8::try_from(free_axes).unwrap_or(3),
        length: b.length,
        bone_rms: b.rms,
        proximal_free: u8::try_from(proximal_free).unwrap_or(3),
    }
}

/// The distal joint of `part` in its own sensor's frame, where a child segment with a sensor
/// hangs directly off it (a shin's ankle, from the shin–foot joint fit): `None` for an end
/// segment or a child across another missing segment.
fn distal_joint(
    recording: &Recording,
    labeling: &Labeling,
    part: Part,
    buf: &mut Vec<RelSample>,
) -> Option<DVec3> {
    let own = labeling.sensor_of(part)?;
    let child = Part::ALL
        .into_iter()
        .find(|c| c.full_parent() == Some(part) && labeling.sensor_of(*c).is_some())?;
    let sensor = labeling.sensor_of(child)?;
    rel_samples(&recording.sensors[own], &recording.sensors[sensor], buf);
    if buf.len() < 8 {
        return None;
    }
    let mut acc = JointAccum::default();
    for x in buf.iter() {
        acc.add(x);
    }
    Some(acc.finish().parent_offset)
}

/// The parts strictly between `part` and its present ancestor `parent` in the full plan.
fn spanned(part: Part, parent: Part) -> Vec<Part> {
    let mut v = Vec::new();
    let mut cur = part.full_parent();
    while let Some(p) = cur {
        if p == parent {
            break;
        }
        v.push(p);
        cur = p.full_parent();
    }
    v.reverse();
    v
}

/// RMS deviation of the distance between two sensors from its mean, over frames valid for
/// both, and the number of such frames.
fn distance_spread(a: &Sensor, b: &Sensor) -> (f64, usize) {
    let d: Vec<f64> = (0..a.frames().min(b.frames()))
        .filter(|&t| a.valid[t] && b.valid[t])
        .map(|t| a.positions[t].distance(b.positions[t]))
        .collect();
    if d.is_empty() {
        return (f64::INFINITY, 0);
    }
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64;
    (var.sqrt(), d.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigen_decomposes_a_symmetric_matrix() {
        let r = DMat3::from_quat(DQuat::from_euler(glam::EulerRot::ZXY, 0.3, -0.7, 1.1));
        let m = r * DMat3::from_diagonal(DVec3::new(0.0, 0.5, 2.0)) * r.transpose();
        let (vals, vecs) = symmetric_eigen(m);
        for k in 0..3 {
            let v = vecs[k];
            assert!((m * v - v * vals[k]).length() < 1e-9, "{k}: {vals:?}");
            assert!((v.length() - 1.0).abs() < 1e-9);
        }
        let mut sorted = vals;
        sorted.sort_by(f64::total_cmp);
        assert!(sorted[0].abs() < 1e-9 && (sorted[2] - 2.0).abs() < 1e-9);
    }

    #[test]
    fn a_hand_on_the_upper_arm_spans_the_forearm() {
        assert_eq!(
            spanned(Part::LeftHand, Part::LeftUpperArm),
            vec![Part::LeftForearm]
        );
        assert_eq!(
            spanned(Part::RightForearm, Part::Chest),
            vec![Part::RightUpperArm]
        );
        assert!(spanned(Part::Head, Part::Chest).is_empty());
    }

    /// Noise-free takes with a missing segment in every limb, written with virtual joints:
    /// every virtual joint and every joint through one that the take determines
    /// (`determined::undetermined_in`) lies within 5 mm RMS of the true joint centre, as
    /// the issue asks of joint centres on noise-free takes; and the fit determines at least a
    /// quarter of them (measured: 48 of 128, worst 1.6 mm; the others are left free by
    /// motions that barely bend the joints across the gap, as the idle and walking takes'
    /// arms, judged for a tracker's 1 mm noise by `jointfit::conditioning_of`).
    #[test]
    fn virtual_joints_of_noise_free_takes_are_within_5_mm() {
        use kokkaku_model::MissingParts;
        use kokkaku_synth::{Motion, TakeSpec, generate, joint_name};

        use crate::determined::undetermined_in;
        use crate::{Handedness, LabelOptions, clean, label_clean};

        let (mut determined, mut total, mut worst) = (0usize, 0usize, 0.0f64);
        for motion in Motion::ALL {
            for seed in [3u64, 12] {
                // One segment per limb, the proximal or the distal one by the seed.
                let pick = |a: Part, b: Part, bit: u64| if (seed >> bit) & 1 == 0 { a } else { b };
                let mut spec = TakeSpec::new(motion, seed);
                spec.missing = vec![
                    pick(Part::LeftUpperArm, Part::LeftForearm, 0),
                    pick(Part::RightForearm, Part::RightUpperArm, 1),
                    pick(Part::LeftShin, Part::LeftThigh, 2),
                    pick(Part::RightThigh, Part::RightShin, 3),
                ];
                let take = generate(&spec);
                let mut clean_take = clean(&take.recording, None, Handedness::Right);
                let mut labeling = label_clean(&mut clean_take, &LabelOptions::default()).labeling;
                // The true labels: this tests the skeleton, not the labelling.
                for s in &mut labeling.sensors {
                    s.part = Some(take.truth.parts[s.index]);
                }
                let skeleton = estimate_skeleton(&clean_take, &labeling).unwrap();
                let rec = cleaned_recording(&clean_take);
                let pose = |i: usize, t: usize| {
                    let s = &rec.sensors[i];
                    (s.orientations.as_ref().unwrap()[t], s.positions[t])
                };
                // The virtual joints and the joints spanning their segments.
                let through: Vec<Part> = skeleton
                    .joints
                    .iter()
                    .filter_map(|j| j.virtual_joint.map(|v| [v.part, j.part]))
                    .flatten()
                    .collect();
                assert_eq!(through.len(), 8, "{motion:?} {seed}: four virtual joints");
                let mut sq = vec![0.0; through.len()];
                for t in 0..rec.frame_count() {
                    let at = skeleton.world_joints_with(MissingParts::Virtual, |i| pose(i, t));
                    for (k, part) in through.iter().enumerate() {
                        let p = at.iter().find(|(q, _)| q == part).unwrap().1;
                        sq[k] += p.distance_squared(take.truth.joints[joint_name(*part)][t]);
                    }
                }
                for (k, part) in through.iter().enumerate() {
                    total += 1;
                    let rms = (sq[k] / rec.frame_count() as f64).sqrt();
                    let why = undetermined_in(&skeleton, *part, 0.005, MissingParts::Virtual);
                    println!(
                        "{motion:?} {seed}: {part} {:.2} mm{}",
                        rms * 1e3,
                        why.as_ref().map_or(String::new(), |w| format!(" ({w})"))
                    );
                    if why.is_none() {
                        determined += 1;
                        worst = worst.max(rms);
                        assert!(
                            rms <= 0.005,
                            "{motion:?} {seed}: {part} {:.2} mm",
                            rms * 1e3
                        );
                    }
                }
            }
        }
        println!(
            "{determined} of {total} determined, worst {:.2} mm",
            worst * 1e3
        );
        assert!(
            4 * determined >= total,
            "{determined} of {total} determined"
        );
    }
}
