//! Joint fits between two 6-DOF sensors.
//!
//! - [`fit_joint`]: the point fixed in both sensors' frames (O'Brien, Bodenheimer, Brostow,
//!   Hodgins 2000): `R_P(t)·c_P + p_P(t) = R_C(t)·c_C + p_C(t)` for all frames, a linear least
//!   squares problem in the six unknowns `(c_P, c_C)`. In the parent's frame it reads
//!   `c_P − Q(t)·c_C = e(t)` with `Q = R_Pᵀ R_C` and `e = R_Pᵀ (p_C − p_P)`; eliminating `c_P`
//!   leaves a 3×3 system, so the whole fit needs only the sums of `Q`, `e`, `Qᵀe` and `|e|²`.
//! - [`fit_bone`]: one point fixed on each sensor with a constant distance between them (a
//!   missing segment between the two): Gauss–Newton on `|c_P − Q c_C − e| − L`, started from a
//!   lifted linear fit.
//!
//! Input assumptions: rotations are proper (sensor to world); frames given are valid for both
//! sensors. Output: offsets in each sensor's own frame, RMS residual in the positions' unit.

use glam::{DMat3, DVec3};
use kokkaku_model::Sensor;

use crate::linalg::solve_spd;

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
    bone_from_samples(&samples)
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

/// The bone fit from relative samples. The fit runs in units of the samples' RMS distance,
/// so that its regularisation and stopping rules do not depend on the length unit.
pub(crate) fn bone_from_samples(samples: &[RelSample]) -> BoneFit {
    let n = samples.len();
    let scale =
        (samples.iter().map(|s| s.e.length_squared()).sum::<f64>() / n.max(1) as f64).sqrt();
    if !(scale > 0.0 && scale.is_finite()) {
        return bone_unit(samples);
    }
    let scaled: Vec<RelSample> = samples
        .iter()
        .map(|s| RelSample {
            q: s.q,
            e: s.e / scale,
        })
        .collect();
    let b = bone_unit(&scaled);
    BoneFit {
        parent_offset: b.parent_offset * scale,
        child_offset: b.child_offset * scale,
        length: b.length * scale,
        rms: b.rms * scale,
        frames: b.frames,
    }
}

fn bone_unit(samples: &[RelSample]) -> BoneFit {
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
    // Several starts: the lifted linear fit, the joint fit (the point that moves least in
    // both frames) and the sensors themselves; Gauss-Newton from each, the best wins. With
    // noise and drift the lifted start alone can fall into a poor local minimum.
    let mut acc = JointAccum::default();
    for s in samples {
        acc.add(s);
    }
    let j = acc.finish();
    let starts = [
        lifted_start(samples),
        (j.parent_offset, j.child_offset),
        (DVec3::ZERO, DVec3::ZERO),
    ];
    let mut best: Option<BoneFit> = None;
    for (cp, cc) in starts {
        let b = gauss_newton(samples, cp, cc);
        if best.is_none_or(|x| b.rms < x.rms) {
            best = Some(b);
        }
    }
    best.unwrap_or(fail)
}

/// Levenberg–Marquardt on `|c_P − Q c_C − e| − L` from a start.
fn gauss_newton(samples: &[RelSample], cp0: DVec3, cc0: DVec3) -> BoneFit {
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
    let mut cur = current.iter().map(|&(_, d)| (d - len).powi(2)).sum::<f64>();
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
            let Some(step) = solve_spd(&m, &jtr, 7, 1e-9) else {
                lambda *= 10.0;
                continue;
            };
            let ncp = cp - DVec3::new(step[0], step[1], step[2]);
            let ncc = cc - DVec3::new(step[3], step[4], step[5]);
            let nlen = len - step[6];
            let c = samples
                .iter()
                .zip(trial.iter_mut())
                .map(|(s, slot)| {
                    *slot = at(ncp, ncc, s);
                    (slot.1 - nlen).powi(2)
                })
                .sum::<f64>();
            if c < cur {
                let rel = (cur - c) / cur.max(1e-300);
                cp = ncp;
                cc = ncc;
                len = nlen;
                cur = c;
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
    BoneFit {
        parent_offset: cp,
        child_offset: cc,
        length: len.abs(),
        rms: (cur / n as f64).sqrt(),
        frames: n,
    }
}

/// A starting point for the bone fit: `|c_P − Q c_C − e|² = L²` is linear in
/// `(k, c_C, c_P, W = c_P c_Cᵀ)` with `k = |c_P|² + |c_C|² − L²`; solve that lifted system and
/// keep the linear parts.
fn lifted_start(samples: &[RelSample]) -> (DVec3, DVec3) {
    const N: usize = 16;
    let mut ata = vec![0.0; N * N];
    let mut atb = vec![0.0; N];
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
    match solve_spd(&ata, &atb, N, 1e-8) {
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

    #[test]
    fn bone_fit_recovers_a_missing_segment() {
        let s = chain(300);
        let b = bone_from_samples(&s);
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
