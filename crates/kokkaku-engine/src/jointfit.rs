//! Joint fits between two 6-DOF sensors.
//!
//! - [`fit_joint`]: the point fixed in both sensors' frames (O'Brien, Bodenheimer, Brostow,
//!   Hodgins 2000): `R_P(t)·c_P + p_P(t) = R_C(t)·c_C + p_C(t)` for all frames, a linear least
//!   squares problem in the six unknowns `(c_P, c_C)`. In the parent's frame it reads
//!   `c_P − Q(t)·c_C = e(t)` with `Q = R_Pᵀ R_C` and `e = R_Pᵀ (p_C − p_P)`; eliminating `c_P`
//!   leaves a 3×3 system, so the whole fit needs only the sums of `Q`, `e`, `Qᵀe` and `|e|²`.
//! - [`fit_bone`]: one point fixed on each sensor with a constant distance between them (a
//!   missing segment between the two): Levenberg–Marquardt on `|c_P − Q c_C − e| − L` with a
//!   weak prior that each point lies near an anchor (its sensor, or a neighbouring joint),
//!   which picks the answer along the directions the motion leaves flat (a hinge leaves a
//!   whole line of points at a constant distance), started from a lifted linear fit, the
//!   joint fit and the anchors. [`bone_conditioning`] says which directions of each point
//!   the frames determine (standard errors from the Schur complements of `JᵀJ`).
//!
//! Input assumptions: rotations are proper (sensor to world); frames given are valid for both
//! sensors. Output: offsets in each sensor's own frame, RMS residual in the positions' unit.

use glam::{DMat3, DVec3};
use kokkaku_model::Sensor;

use crate::linalg::{solve_spd, sym_eigen3};

/// The joint between two sensors: the point fixed in both frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointFit {
    /// The joint centre in the parent sensor's frame.
    pub parent_offset: DVec3,
    /// The joint centre in the child sensor's frame.
    pub child_offset: DVec3,
    /// RMS distance between the two estimates of the joint centre over the frames (the
    /// positions' unit, metres for a canonical recording).
    pub rms: f64,
    /// Frames used.
    pub frames: usize,
}

/// A missing segment between two sensors: a point on each, at a constant distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoneFit {
    /// The proximal end, in the parent sensor's frame.
    pub parent_offset: DVec3,
    /// The distal end, in the child sensor's frame.
    pub child_offset: DVec3,
    /// The bone's length.
    pub length: f64,
    /// RMS deviation of the distance from `length`.
    pub rms: f64,
    /// Frames used.
    pub frames: usize,
}

/// Relative ridge of the normal equations: keeps a fit with too little motion finite without
/// moving a well-posed one measurably.
const RIDGE: f64 = 1e-6;

/// One frame of a sensor pair, in the parent's frame: `Q = R_Pᵀ R_C`, `e = R_Pᵀ (p_C − p_P)`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RelSample {
    pub(crate) q: DMat3,
    pub(crate) e: DVec3,
}

impl RelSample {
    #[inline]
    pub(crate) fn new(rp: DMat3, pp: DVec3, rc: DMat3, pc: DVec3) -> Self {
        let rpt = rp.transpose();
        RelSample {
            q: rpt * rc,
            e: rpt * (pc - pp),
        }
    }
}

/// Running sums for [`fit_joint`]; add samples, then [`finish`](Self::finish).
#[derive(Clone, Copy, Debug)]
pub(crate) struct JointAccum {
    n: f64,
    sq: DMat3,
    se: DVec3,
    sqte: DVec3,
    see: f64,
}

impl Default for JointAccum {
    fn default() -> Self {
        JointAccum {
            n: 0.0,
            sq: DMat3::ZERO,
            se: DVec3::ZERO,
            sqte: DVec3::ZERO,
            see: 0.0,
        }
    }
}

impl JointAccum {
    #[inline]
    pub(crate) fn add(&mut self, s: &RelSample) {
        self.n += 1.0;
        self.sq += s.q;
        self.se += s.e;
        self.sqte += s.q.transpose() * s.e;
        self.see += s.e.length_squared();
    }

    /// Solves the fit from the sums.
    pub(crate) fn finish(&self) -> JointFit {
        let n = self.n;
        if n < 1.0 {
            return JointFit {
                parent_offset: DVec3::ZERO,
                child_offset: DVec3::ZERO,
                rms: f64::INFINITY,
                frames: 0,
            };
        }
        // Normal equations of Σ|c_P − Q c_C − e|² + λn(|c_P|² + |c_C|²): the ridge on both
        // offsets keeps a rigid pair (no relative rotation, any point fits) at the symmetric
        // minimum-norm answer, the midpoint, whichever sensor is called the parent.
        let a = n * (1.0 + RIDGE);
        let sq = self.sq;
        let b1 = self.se;
        let b2 = -self.sqte;
        let m = DMat3::from_diagonal(DVec3::splat(a)) - sq.transpose() * sq / a;
        let rhs = b2 + sq.transpose() * b1 / a;
        let cc = if m.determinant().abs() > 1e-300 {
            m.inverse() * rhs
        } else {
            DVec3::ZERO
        };
        let cp = (b1 + sq * cc) / a;
        // RSS = n|c_P|² + n|c_C|² − 2c_Pᵀ(ΣQ)c_C − 2c_Pᵀ(Σe) + 2c_Cᵀ(ΣQᵀe) + Σ|e|².
        let rss = (n * cp.length_squared() + n * cc.length_squared()
            - 2.0 * cp.dot(sq * cc)
            - 2.0 * cp.dot(self.se)
            + 2.0 * cc.dot(self.sqte)
            + self.see)
            .max(0.0);
        JointFit {
            parent_offset: cp,
            child_offset: cc,
            rms: (rss / n).sqrt(),
            frames: n as usize,
        }
    }
}

/// Fits the joint between `parent` and `child` over the given frames (indices into the
/// sensors' sample arrays; frames where either sample is invalid or either sensor lacks
/// orientations are skipped).
///
/// ```
/// use glam::{DQuat, DVec3};
/// use kokkaku_model::Sensor;
/// // A child swinging about a point 0.3 m below a fixed parent.
/// let mut p = Sensor::new("p", 50, true);
/// let mut c = Sensor::new("c", 50, true);
/// for t in 0..50 {
///     let q = DQuat::from_rotation_x(t as f64 * 0.03) * DQuat::from_rotation_z(t as f64 * 0.02);
///     c.orientations.as_mut().unwrap()[t] = q;
///     c.positions[t] = DVec3::new(0.0, -0.3, 0.0) + q * DVec3::new(0.0, -0.2, 0.05);
/// }
/// let frames: Vec<usize> = (0..50).collect();
/// let fit = kokkaku_engine::fit_joint(&p, &c, &frames);
/// assert!(fit.rms < 1e-5);
/// assert!((fit.parent_offset - DVec3::new(0.0, -0.3, 0.0)).length() < 1e-3);
/// ```
pub fn fit_joint(parent: &Sensor, child: &Sensor, valid_frames: &[usize]) -> JointFit {
    let mut acc = JointAccum::default();
    for_samples(parent, child, valid_frames, |s| acc.add(&s));
    acc.finish()
}

/// Fits a constant-length bone between a point on `parent` and a point on `child` (a missing
/// segment between them) over the given frames.
pub fn fit_bone(parent: &Sensor, child: &Sensor, valid_frames: &[usize]) -> BoneFit {
    let mut samples = Vec::with_capacity(valid_frames.len());
    for_samples(parent, child, valid_frames, |s| samples.push(s));
    bone_from_samples(&samples, START_SAMPLES)
}

fn for_samples(parent: &Sensor, child: &Sensor, frames: &[usize], mut f: impl FnMut(RelSample)) {
    let (Some(op), Some(oc)) = (parent.orientations.as_ref(), child.orientations.as_ref()) else {
        return;
    };
    for &t in frames {
        if t >= parent.frames() || t >= child.frames() || !parent.valid[t] || !child.valid[t] {
            continue;
        }
        f(RelSample::new(
            DMat3::from_quat(op[t]),
            parent.positions[t],
            DMat3::from_quat(oc[t]),
            child.positions[t],
        ));
    }
}

/// The bone fit from relative samples, each point pulled weakly towards its sensor (the
/// [`bone_anchored`] prior with both anchors at the sensors), its starts tried on an even
/// subsample of about `start_samples` of them where there are more (see [`START_SAMPLES`]).
pub(crate) fn bone_from_samples(samples: &[RelSample], start_samples: usize) -> BoneFit {
    bone_anchored_with(samples, DVec3::ZERO, DVec3::ZERO, start_samples)
}

/// Prior scale of a point's distance from its anchor, in units of the samples' RMS sensor
/// distance (about 0.4 m between the sensors of a missing segment's neighbours, so about
/// 10 cm): the anatomical "a joint lies near its anchor".
const PRIOR_SPREAD: f64 = 0.25;

/// The smallest residual the prior's weight assumes, in units of the samples' RMS sensor
/// distance (about 1 mm): a tracker's noise, so that a noise-free fit still has a prior.
const PRIOR_NOISE: f64 = 0.0025;

/// The bone fit with a prior on where its points lie: `c_P` near `anchor_parent` (parent's
/// frame), `c_C` near `anchor_child` (child's frame), each within about [`PRIOR_SPREAD`].
///
/// Why a prior: the two-point problem is often singular. A middle joint that bends in one
/// plane (a knee) leaves the proximal point free along its axis, the length following
/// (every point of the axis keeps a constant distance from the circle the distal point
/// draws); a distal joint that bends in one plane leaves the distal point free along its
/// axis; a pair that hardly moves leaves both free. Unregularised, such a fit wanders along
/// the flat valley to wherever the noise or the start sends it, metres away. The prior is a
/// maximum a posteriori term `σ²/s² · (|c_P − a_P|² + |c_C − a_C|²)` (σ the residual's RMS, at
/// least [`PRIOR_NOISE`]; `s` = [`PRIOR_SPREAD`]): negligible along every direction the
/// motion determines to better than `s`, decisive along the flat ones, where it picks the
/// point nearest the anchor. With both anchors at the sensors that is the minimum-norm
/// solution; the skeleton anchors a single free axis at a neighbouring joint.
///
/// The fit runs in units of the samples' RMS distance, so that its regularisation and
/// stopping rules do not depend on the length unit.
pub(crate) fn bone_anchored(
    samples: &[RelSample],
    anchor_parent: DVec3,
    anchor_child: DVec3,
) -> BoneFit {
    bone_anchored_with(samples, anchor_parent, anchor_child, START_SAMPLES)
}

/// [`bone_anchored`] with its starts tried on about `start_samples` of the samples.
fn bone_anchored_with(
    samples: &[RelSample],
    anchor_parent: DVec3,
    anchor_child: DVec3,
    start_samples: usize,
) -> BoneFit {
    let n = samples.len();
    let scale =
        (samples.iter().map(|s| s.e.length_squared()).sum::<f64>() / n.max(1) as f64).sqrt();
    if !(scale > 0.0 && scale.is_finite()) {
        return bone_unit(samples, anchor_parent, anchor_child, start_samples);
    }
    let scaled: Vec<RelSample> = samples
        .iter()
        .map(|s| RelSample {
            q: s.q,
            e: s.e / scale,
        })
        .collect();
    let b = bone_unit(
        &scaled,
        anchor_parent / scale,
        anchor_child / scale,
        start_samples,
    );
    BoneFit {
        parent_offset: b.parent_offset * scale,
        child_offset: b.child_offset * scale,
        length: b.length * scale,
        rms: b.rms * scale,
        frames: b.frames,
    }
}

/// The prior of [`bone_anchored`]: weight and anchors (scaled units).
#[derive(Clone, Copy, Debug)]
struct Prior {
    weight: f64,
    parent: DVec3,
    child: DVec3,
}

impl Prior {
    fn new(rms: f64, parent: DVec3, child: DVec3) -> Self {
        Prior {
            weight: (rms.max(PRIOR_NOISE) / PRIOR_SPREAD).powi(2),
            parent,
            child,
        }
    }

    fn cost(&self, cp: DVec3, cc: DVec3) -> f64 {
        self.weight * ((cp - self.parent).length_squared() + (cc - self.child).length_squared())
    }
}

/// Above this many samples the starts are tried on an even subsample of about this many and
/// only the best is carried on over all of them: a long take's frames are redundant for
/// choosing a basin, and each start costs a full Levenberg–Marquardt run. (The labelling's
/// fits, on a hundred-odd spread frames, choose on fewer: `robust::fits`.)
const START_SAMPLES: usize = 512;

fn bone_unit(
    samples: &[RelSample],
    anchor_parent: DVec3,
    anchor_child: DVec3,
    start_samples: usize,
) -> BoneFit {
    let n = samples.len();
    let fail = BoneFit {
        parent_offset: DVec3::ZERO,
        child_offset: DVec3::ZERO,
        length: 0.0,
        rms: f64::INFINITY,
        frames: n,
    };
    if n < 8 {
        return fail;
    }
    let sub: Vec<RelSample>;
    let trial: &[RelSample] = if n > start_samples {
        sub = samples
            .iter()
            .step_by(n.div_ceil(start_samples))
            .copied()
            .collect();
        &sub
    } else {
        samples
    };
    // Several starts: the lifted linear fit, the joint fit (the point that moves least in
    // both frames) and the anchors; Gauss-Newton from each, the best wins. With noise and
    // drift the lifted start alone can fall into a poor local minimum.
    let mut acc = JointAccum::default();
    for s in trial {
        acc.add(s);
    }
    let j = acc.finish();
    let starts = [
        lifted_start(trial),
        (j.parent_offset, j.child_offset),
        (anchor_parent, anchor_child),
    ];
    let prior = Prior::new(0.0, anchor_parent, anchor_child);
    let mut best: Option<(BoneFit, f64)> = None;
    for (cp, cc) in starts {
        let b = gauss_newton(trial, cp, cc, &prior);
        if best.is_none_or(|x| b.1 < x.1) {
            best = Some(b);
        }
    }
    let Some((b, _)) = best else {
        return fail;
    };
    // The prior's weight follows the residual (a noisier take trusts its data less along a
    // weakly determined direction): polish from the best fit with the weight of its RMS,
    // over every sample where the starts saw a subsample.
    if b.rms > PRIOR_NOISE || n > start_samples {
        let prior = Prior::new(b.rms, anchor_parent, anchor_child);
        return gauss_newton(samples, b.parent_offset, b.child_offset, &prior).0;
    }
    b
}

/// The bone fit `from` re-run with new anchors for its prior (the prior's weight from its
/// residual), one Levenberg–Marquardt run started at the anchors: how the skeleton moves a
/// free hinge axis to a neighbouring joint while the data keep every determined direction.
pub(crate) fn bone_refit(
    samples: &[RelSample],
    from: &BoneFit,
    anchor_parent: DVec3,
    anchor_child: DVec3,
) -> BoneFit {
    let n = samples.len();
    let scale =
        (samples.iter().map(|s| s.e.length_squared()).sum::<f64>() / n.max(1) as f64).sqrt();
    if n < 8 || !(scale > 0.0 && scale.is_finite()) {
        return *from;
    }
    let scaled: Vec<RelSample> = samples
        .iter()
        .map(|s| RelSample {
            q: s.q,
            e: s.e / scale,
        })
        .collect();
    let prior = Prior::new(
        from.rms / scale,
        anchor_parent / scale,
        anchor_child / scale,
    );
    // From the anchors themselves: along a flat valley the data do not pull, and a start
    // where the fit was would have to crawl along its curve to them.
    let (b, _) = gauss_newton(&scaled, prior.parent, prior.child, &prior);
    BoneFit {
        parent_offset: b.parent_offset * scale,
        child_offset: b.child_offset * scale,
        length: b.length * scale,
        rms: b.rms * scale,
        frames: b.frames,
    }
}

/// Levenberg–Marquardt on `|c_P − Q c_C − e| − L` plus the prior from a start; the fit and
/// its objective (data and prior).
fn gauss_newton(samples: &[RelSample], cp0: DVec3, cc0: DVec3, prior: &Prior) -> (BoneFit, f64) {
    let n = samples.len();
    let (mut cp, mut cc) = (cp0, cc0);
    // Each sample's `v = c_P − Q c_C − e` and `|v|` at the current point, kept from the cost
    // evaluation that accepted it for the next Jacobian (the same expressions, so the same
    // bits as computing them again); `trial` holds a candidate's until it is accepted.
    let at = |cp: DVec3, cc: DVec3, s: &RelSample| {
        let v = cp - s.q * cc - s.e;
        (v, v.length())
    };
    let mut current: Vec<(DVec3, f64)> = samples.iter().map(|s| at(cp, cc, s)).collect();
    let mut trial = current.clone();
    let mut len = current.iter().map(|&(_, d)| d).sum::<f64>() / n as f64;
    let mut data = current.iter().map(|&(_, d)| (d - len).powi(2)).sum::<f64>();
    let mut cur = data + prior.cost(cp, cc);
    let mut lambda = 1e-3;
    for _ in 0..30 {
        // Normal equations of the 7 unknowns (c_P, c_C, L).
        let mut jtj = [0.0; 49];
        let mut jtr = [0.0; 7];
        for (s, &(v, d)) in samples.iter().zip(&current) {
            if d < 1e-12 {
                continue;
            }
            let u = v / d;
            let uq = s.q.transpose() * u;
            let j = [u.x, u.y, u.z, -uq.x, -uq.y, -uq.z, -1.0];
            let r = d - len;
            // The upper triangle only (the lower is its mirror, filled below): j[a]·j[b] is
            // j[b]·j[a] to the bit, so every entry sums the same products in the same order.
            for a in 0..7 {
                let ja = j[a];
                jtr[a] += ja * r;
                for b in a..7 {
                    jtj[a * 7 + b] += ja * j[b];
                }
            }
        }
        // The prior's rows: √w·(c_P − a_P) and √w·(c_C − a_C).
        let (gp, gc) = (cp - prior.parent, cc - prior.child);
        for (a, g) in [gp.x, gp.y, gp.z, gc.x, gc.y, gc.z].into_iter().enumerate() {
            jtj[a * 8] += prior.weight;
            jtr[a] += prior.weight * g;
        }
        for a in 0..7 {
            for b in 0..a {
                jtj[a * 7 + b] = jtj[b * 7 + a];
            }
        }
        let mut improved = false;
        for _ in 0..6 {
            let mut m = jtj;
            for a in 0..7 {
                m[a * 8] *= 1.0 + lambda;
            }
            let Some(step) = solve_spd(&m, &jtr, 1e-9) else {
                lambda *= 10.0;
                continue;
            };
            let ncp = cp - DVec3::new(step[0], step[1], step[2]);
            let ncc = cc - DVec3::new(step[3], step[4], step[5]);
            let nlen = len - step[6];
            let d = samples
                .iter()
                .zip(trial.iter_mut())
                .map(|(s, slot)| {
                    *slot = at(ncp, ncc, s);
                    (slot.1 - nlen).powi(2)
                })
                .sum::<f64>();
            let c = d + prior.cost(ncp, ncc);
            if c < cur {
                let rel = (cur - c) / cur.max(1e-300);
                cp = ncp;
                cc = ncc;
                len = nlen;
                cur = c;
                data = d;
                std::mem::swap(&mut current, &mut trial);
                lambda = (lambda * 0.3).max(1e-9);
                improved = rel > 1e-9;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (
        BoneFit {
            parent_offset: cp,
            child_offset: cc,
            length: len.abs(),
            rms: (data / n as f64).sqrt(),
            frames: n,
        },
        cur,
    )
}

/// How well one point of a [`BoneFit`] is determined, per direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointConditioning {
    /// Standard error along each principal direction, worst first (metres, or the positions'
    /// unit): the residual's RMS (at least [`NOISE_FLOOR_M`]) over the root of the cost's
    /// curvature along that direction once the other unknowns re-fit.
    pub se: [f64; 3],
    /// The principal directions, in the point's sensor's frame, in the order of `se`.
    pub axes: [DVec3; 3],
}

impl PointConditioning {
    const LOOSE: PointConditioning = PointConditioning {
        se: [f64::INFINITY; 3],
        axes: [DVec3::X, DVec3::Y, DVec3::Z],
    };

    /// How many directions have a standard error above `limit`.
    pub fn loose(&self, limit: f64) -> usize {
        // NaN counts as loose.
        self.se.iter().filter(|&&x| x > limit || x.is_nan()).count()
    }
}

/// How well a [`BoneFit`]'s two points are determined by the frames it used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoneConditioning {
    /// The parent's point (the missing segment's proximal joint), in the parent's frame.
    pub parent: PointConditioning,
    /// The child's point (the child's own proximal joint), in the child's frame.
    pub child: PointConditioning,
}

/// The smallest residual a standard error is computed with (metres): a tracker's noise, so a
/// noise-free fit along a direction its motion leaves flat still reports that direction as
/// loose.
pub const NOISE_FLOOR_M: f64 = 0.001;

/// The conditioning of a bone fit over the same frames (see [`BoneConditioning`]).
pub fn bone_conditioning(
    parent: &Sensor,
    child: &Sensor,
    valid_frames: &[usize],
    fit: &BoneFit,
) -> BoneConditioning {
    let mut samples = Vec::with_capacity(valid_frames.len());
    for_samples(parent, child, valid_frames, |s| samples.push(s));
    conditioning_of(&samples, fit)
}

/// [`bone_conditioning`] from relative samples. The Gauss–Newton matrix `JᵀJ` of the 7
/// unknowns `(c_P, c_C, L)` at the fit; each point's block after eliminating the other four
/// unknowns (its Schur complement) is the curvature of the cost along that point's
/// directions when the rest re-fits: a direction the motion leaves flat (a knee that bends in
/// one plane leaves the knee free along its axis, with `L` following) has none. The standard
/// errors assume independent residuals; with noise the problem's curved valley makes them
/// optimistic, so they rank directions and catch flat ones rather than bound the error.
// Rows and columns of a 7×7 matrix by index, as the formulas write them.
#[allow(clippy::needless_range_loop)]
pub(crate) fn conditioning_of(samples: &[RelSample], fit: &BoneFit) -> BoneConditioning {
    let loose = BoneConditioning {
        parent: PointConditioning::LOOSE,
        child: PointConditioning::LOOSE,
    };
    if samples.len() < 8 || !fit.rms.is_finite() {
        return loose;
    }
    let mut jtj = [[0.0; 7]; 7];
    for s in samples {
        let v = fit.parent_offset - s.q * fit.child_offset - s.e;
        let d = v.length();
        if d < 1e-12 {
            continue;
        }
        let u = v / d;
        let uq = s.q.transpose() * u;
        let j = [u.x, u.y, u.z, -uq.x, -uq.y, -uq.z, -1.0];
        for a in 0..7 {
            for b in a..7 {
                jtj[a][b] += j[a] * j[b];
            }
        }
    }
    for a in 0..7 {
        for b in 0..a {
            jtj[a][b] = jtj[b][a];
        }
    }
    let sigma = fit.rms.max(NOISE_FLOOR_M);
    let block = |keep: [usize; 3], other: [usize; 4]| -> Option<PointConditioning> {
        // S = A_kk − A_ko A_oo⁻¹ A_ok.
        let mut aoo = [0.0; 16];
        for (r, &i) in other.iter().enumerate() {
            for (c, &k) in other.iter().enumerate() {
                aoo[r * 4 + c] = jtj[i][k];
            }
        }
        let mut solved = [[0.0; 4]; 3];
        for (c, &k) in keep.iter().enumerate() {
            let rhs = other.map(|i| jtj[i][k]);
            solved[c] = solve_spd(&aoo, &rhs, 1e-12)?;
        }
        let mut cols = [[0.0; 3]; 3];
        for (r, &i) in keep.iter().enumerate() {
            for (c, &k) in keep.iter().enumerate() {
                let corr: f64 = other
                    .iter()
                    .zip(&solved[c])
                    .map(|(&oi, x)| jtj[i][oi] * x)
                    .sum();
                cols[c][r] = jtj[i][k] - corr;
            }
        }
        let s = DMat3::from_cols_array_2d(&cols);
        // Descending eigenvalues: the last is the weakest direction.
        let (values, vectors) = sym_eigen3(s);
        let se = |k: usize| sigma / values[k].max(0.0).sqrt();
        Some(PointConditioning {
            se: [se(2), se(1), se(0)],
            axes: [vectors[2], vectors[1], vectors[0]],
        })
    };
    match (
        block([0, 1, 2], [3, 4, 5, 6]),
        block([3, 4, 5], [0, 1, 2, 6]),
    ) {
        (Some(parent), Some(child)) => BoneConditioning { parent, child },
        _ => loose,
    }
}

/// A starting point for the bone fit: `|c_P − Q c_C − e|² = L²` is linear in
/// `(k, c_C, c_P, W = c_P c_Cᵀ)` with `k = |c_P|² + |c_C|² − L²`; solve that lifted system and
/// keep the linear parts.
fn lifted_start(samples: &[RelSample]) -> (DVec3, DVec3) {
    const N: usize = 16;
    // On the stack: each pair's starts build one.
    let mut ata = [0.0; N * N];
    let mut atb = [0.0; N];
    let mut row = [0.0; N];
    for s in samples {
        // 2 c_Cᵀ(Qᵀe) − 2 c_Pᵀe − 2 Q:W + k = −|e|²
        let qte = s.q.transpose() * s.e;
        row[0] = 1.0;
        row[1] = 2.0 * qte.x;
        row[2] = 2.0 * qte.y;
        row[3] = 2.0 * qte.z;
        row[4] = -2.0 * s.e.x;
        row[5] = -2.0 * s.e.y;
        row[6] = -2.0 * s.e.z;
        // W_ab = c_Pa c_Cb multiplies Q_ab (row a, column b).
        for a in 0..3 {
            for b in 0..3 {
                row[7 + a * 3 + b] = -2.0 * s.q.col(b)[a];
            }
        }
        let rhs = -s.e.length_squared();
        // Upper triangle only, mirrored below (the same products in the same order).
        for i in 0..N {
            atb[i] += row[i] * rhs;
            for j in i..N {
                ata[i * N + j] += row[i] * row[j];
            }
        }
    }
    for i in 0..N {
        for j in 0..i {
            ata[i * N + j] = ata[j * N + i];
        }
    }
    match solve_spd(&ata, &atb, 1e-8) {
        Some(x) => (DVec3::new(x[4], x[5], x[6]), DVec3::new(x[1], x[2], x[3])),
        None => (DVec3::ZERO, DVec3::ZERO),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DQuat;

    /// A two-link chain: P fixed-ish and moving, a missing middle bone of length 0.3,
    /// C at the end.
    fn chain(frames: usize) -> Vec<RelSample> {
        (0..frames)
            .map(|t| {
                let a = t as f64 * 0.05;
                let rp = DMat3::from_quat(DQuat::from_rotation_y(0.4 * a.sin()));
                let pp = DVec3::new(0.1 * a.cos(), 1.0, 0.0);
                // Joint 1 at offset j1 on P; middle bone rotates; joint 2 at its end.
                let j1 = rp * DVec3::new(0.0, -0.1, 0.05) + pp;
                let rm = rp
                    * DMat3::from_quat(
                        DQuat::from_rotation_x(0.8 * (1.3 * a).sin())
                            * DQuat::from_rotation_z(0.5 * (0.7 * a).cos()),
                    );
                let j2 = j1 + rm * DVec3::new(0.0, -0.3, 0.0);
                let rc = rm
                    * DMat3::from_quat(
                        DQuat::from_rotation_x(0.9 * (0.9 * a).sin().abs())
                            * DQuat::from_rotation_y(0.6 * (1.1 * a).sin()),
                    );
                let pc = j2 - rc * DVec3::new(0.02, -0.15, 0.03);
                RelSample::new(rp, pp, rc, pc)
            })
            .collect()
    }

    /// The labelling's fits choose the basin on every other frame and polish on all: the
    /// same segment, to well within the noise-free fit's precision.
    #[test]
    fn starts_on_a_subsample_find_the_same_segment() {
        let s = chain(120);
        let all = bone_from_samples(&s, START_SAMPLES);
        let half = bone_from_samples(&s, 60);
        assert!(half.rms < 1e-4, "{half:?}");
        assert!((half.length - 0.3).abs() < 1e-3, "{half:?}");
        assert!((half.length - all.length).abs() < 1e-6, "{half:?} {all:?}");
        assert!(half.parent_offset.distance(all.parent_offset) < 1e-5);
        assert!(half.child_offset.distance(all.child_offset) < 1e-5);
    }

    #[test]
    fn bone_fit_recovers_a_missing_segment() {
        let s = chain(300);
        let b = bone_from_samples(&s, START_SAMPLES);
        assert!(b.rms < 1e-4, "{b:?}");
        assert!((b.length - 0.3).abs() < 1e-3, "{b:?}");
        let mut acc = JointAccum::default();
        for x in &s {
            acc.add(x);
        }
        assert!(
            acc.finish().rms > 0.02,
            "a two-joint pair does not fit one joint"
        );
    }
}
