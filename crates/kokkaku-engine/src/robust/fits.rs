//! Pairwise joint and bone fits on a subsample of frames.
//!
//! Input: a [`CleanTake`] with orientations and a list of well-spread view frames. Output, for
//! every ordered pair of sensors: the [`JointFit`] with the first as parent and, on request,
//! the [`BoneFit`] (a missing segment between them). Rotation matrices are computed once per
//! sampled frame and sensor; no allocation per frame in the joint fits.

use glam::{DMat3, DVec3};

use crate::clean::CleanTake;
use crate::jointfit::{BoneFit, JointAccum, JointFit, RelSample, bone_from_samples};

/// Samples of the subsampled frames, frame-major (`k * n + i`).
pub(crate) struct Samples {
    pub(crate) n: usize,
    /// The take's body scale.
    pub(crate) scale: f64,
    /// View frame of each sample row.
    pub(crate) frames: Vec<usize>,
    pub(crate) rot: Vec<DMat3>,
    pub(crate) pos: Vec<DVec3>,
    pub(crate) valid: Vec<bool>,
}

impl Samples {
    pub(crate) fn new(take: &CleanTake<'_>, frames: Vec<usize>) -> Self {
        let n = take.sensors();
        let m = frames.len();
        // Frame-major rows filled sensor by sensor: each sensor's rows are looked up once,
        // and its samples read in frame order; the same values `valid`, `position` and
        // `rotation` give.
        let mut rot = vec![DMat3::IDENTITY; m * n];
        let mut pos = vec![DVec3::ZERO; m * n];
        let mut valid = vec![false; m * n];
        for i in 0..n {
            let track = take.track(i);
            let ori = take.orientations(i);
            for (k, &t) in frames.iter().enumerate() {
                valid[k * n + i] = track.valid(t);
                pos[k * n + i] = track.position(t);
                if let Some(o) = ori {
                    rot[k * n + i] = take.rotation_of(o[t]);
                }
            }
        }
        Samples {
            n,
            scale: take.scale(),
            frames,
            rot,
            pos,
            valid,
        }
    }

    pub(crate) fn len(&self) -> usize {
        self.frames.len()
    }

    #[inline]
    pub(crate) fn ok(&self, k: usize, i: usize) -> bool {
        self.valid[k * self.n + i]
    }

    #[inline]
    pub(crate) fn r(&self, k: usize, i: usize) -> DMat3 {
        self.rot[k * self.n + i]
    }

    #[inline]
    pub(crate) fn p(&self, k: usize, i: usize) -> DVec3 {
        self.pos[k * self.n + i]
    }

    /// A copy with every position high-passed: minus its moving average over `window` sample
    /// rows either side (field drift grows slowly with distance from the transmitter; a
    /// joint's constraint holds for the fast part of the motion too).
    pub(crate) fn high_passed(&self, window: usize) -> Samples {
        let (n, m) = (self.n, self.len());
        let mut pos = self.pos.clone();
        for i in 0..n {
            for k in 0..m {
                if !self.ok(k, i) {
                    continue;
                }
                let (lo, hi) = (k.saturating_sub(window), (k + window + 1).min(m));
                let (mut s, mut c) = (DVec3::ZERO, 0usize);
                for q in lo..hi {
                    if self.ok(q, i) {
                        s += self.p(q, i);
                        c += 1;
                    }
                }
                pos[k * n + i] = self.p(k, i) - s / c as f64;
            }
        }
        Samples {
            n,
            scale: self.scale,
            frames: self.frames.clone(),
            rot: self.rot.clone(),
            pos,
            valid: self.valid.clone(),
        }
    }
}

/// The bone fits try their three starts on every other sampled frame (about this many of
/// them) and carry only the best on over all frames: half the frames choose the basin as
/// well (labels and plans unchanged on every sweep and fixture), and the starts were most of
/// the bone fits' cost, which is most of labelling a take with missing segments.
const BONE_START_SAMPLES: usize = super::FIT_FRAMES / 2;

/// Weight of the joint's distance from its sensors in an edge's cost (dimensionless).
pub(crate) const GEOMETRY: f64 = 0.02;

/// Fits of every pair.
pub(crate) struct FitTable {
    pub(crate) n: usize,
    /// `joint[i * n + j]`: parent `i`, child `j`.
    pub(crate) joint: Vec<JointFit>,
    /// `bone[i * n + j]`, where computed.
    pub(crate) bone: Option<Vec<BoneFit>>,
    /// Weight of the geometry share in the edge costs (see [`GEOMETRY`]).
    pub(crate) geometry: f64,
    /// The fits' noise floor: the median over sensors of each sensor's best joint residual
    /// (tracker noise puts about this much into every edge, right or wrong).
    pub(crate) floor: f64,
}

impl FitTable {
    /// Fits every pair; bone fits too when `bones`.
    pub(crate) fn new(s: &Samples, bones: bool) -> Self {
        let n = s.n;
        let empty = JointAccum::default().finish();
        let mut joint = vec![empty; n * n];
        // Parent outside, frames in the middle, children inside: each pair still sums its
        // frames in order (the same bits), while the parent's sample is read and turned
        // once per frame rather than once per pair, and a parent's invalid frame is skipped
        // for all its children at once.
        let mut accs = vec![JointAccum::default(); n];
        for i in 0..n {
            accs.fill(JointAccum::default());
            for k in 0..s.len() {
                if !s.ok(k, i) {
                    continue;
                }
                let (rp, pp) = (s.r(k, i), s.p(k, i));
                let row = k * n + i + 1..(k + 1) * n;
                let children = s.valid[row.clone()]
                    .iter()
                    .zip(&s.rot[row.clone()])
                    .zip(&s.pos[row]);
                for (acc, ((&ok, &rc), &pc)) in accs[i + 1..].iter_mut().zip(children) {
                    if ok {
                        acc.add(&RelSample::new(rp, pp, rc, pc));
                    }
                }
            }
            for j in i + 1..n {
                let f = accs[j].finish();
                joint[i * n + j] = f;
                joint[j * n + i] = JointFit {
                    parent_offset: f.child_offset,
                    child_offset: f.parent_offset,
                    ..f
                };
            }
        }
        let bone = bones.then(|| {
            let mut out = vec![
                BoneFit {
                    parent_offset: DVec3::ZERO,
                    child_offset: DVec3::ZERO,
                    length: 0.0,
                    rms: f64::INFINITY,
                    frames: 0,
                };
                n * n
            ];
            let mut buf = Vec::with_capacity(s.len());
            for i in 0..n {
                for j in i + 1..n {
                    buf.clear();
                    for k in 0..s.len() {
                        if s.ok(k, i) && s.ok(k, j) {
                            buf.push(RelSample::new(s.r(k, i), s.p(k, i), s.r(k, j), s.p(k, j)));
                        }
                    }
                    let f = bone_from_samples(&buf, BONE_START_SAMPLES);
                    out[i * n + j] = f;
                    out[j * n + i] = BoneFit {
                        parent_offset: f.child_offset,
                        child_offset: f.parent_offset,
                        ..f
                    };
                }
            }
            out
        });
        // The geometry share only breaks ties: scale it with the noise floor of the fits (the
        // typical best residual of a sensor), so that in noise-free data where a body hardly
        // bends the tiny residual differences still decide.
        let mut best: Vec<f64> = (0..n)
            .map(|v| {
                (0..n)
                    .filter(|&u| u != v)
                    .map(|u| joint[u * n + v].rms)
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        let floor = crate::clean::median(&mut best);
        let size = s.scale.max(1e-300);
        let geometry = GEOMETRY * (floor / (0.01 * size)).clamp(0.2, 1.0);
        FitTable {
            n,
            joint,
            bone,
            geometry: if geometry.is_finite() {
                geometry
            } else {
                GEOMETRY
            },
            floor: if floor.is_finite() { floor } else { 0.0 },
        }
    }

    /// Joint edge costs: the fit residual plus a small share of the joint's distance from
    /// both sensors. The share breaks the ties of rigid pairs (a wrist that never bends fits
    /// any point, from the forearm as from the hand): of two readings that fit equally, the
    /// one whose joints lie nearer their sensors is the body's order along the chain.
    pub(crate) fn joint_costs(&self) -> Vec<f64> {
        self.joint
            .iter()
            .map(|f| f.rms + self.geometry * (f.parent_offset.length() + f.child_offset.length()))
            .collect()
    }

    /// Skip-edge residual matrix: the bone fit where computed, never worse than the joint fit
    /// (a joint is a bone of length zero).
    pub(crate) fn skip_costs(&self) -> Vec<f64> {
        match &self.bone {
            Some(b) => b
                .iter()
                .zip(self.joint_costs())
                .map(|(b, j)| {
                    (b.rms
                        + self.geometry
                            * (b.parent_offset.length() + b.child_offset.length() + b.length))
                        .min(j)
                })
                .collect(),
            None => self.joint_costs(),
        }
    }

    /// The hub-side point of the edge hub → `s`: the joint centre (or, for a skip edge, the
    /// bone's proximal end) in the hub's frame.
    pub(crate) fn hub_point(&self, hub: usize, s: usize, skip: bool) -> DVec3 {
        match (&self.bone, skip) {
            (Some(b), true) => b[hub * self.n + s].parent_offset,
            _ => self.joint[hub * self.n + s].parent_offset,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::jointfit::JointAccum;
    use glam::DQuat;

    /// Sample rows of `n` sensors with pseudo-random rotations, positions and validity.
    fn samples(n: usize, m: usize) -> Samples {
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut rot, mut pos, mut valid) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..m {
            for _ in 0..n {
                let q = DQuat::from_euler(
                    glam::EulerRot::ZYX,
                    6.0 * next(),
                    3.0 * next() - 1.5,
                    6.0 * next(),
                );
                rot.push(DMat3::from_quat(q));
                pos.push(DVec3::new(next(), next() + 0.5, next() - 0.5));
                valid.push(next() > 0.15);
            }
        }
        Samples {
            n,
            scale: 0.5,
            frames: (0..m).collect(),
            rot,
            pos,
            valid,
        }
    }

    #[test]
    fn the_table_holds_each_pairs_own_fit_bit_for_bit() {
        for n in [3, 11, 15] {
            let s = samples(n, 90);
            let table = FitTable::new(&s, false);
            for i in 0..n {
                for j in 0..n {
                    if i == j {
                        continue;
                    }
                    let (p, c) = (i.min(j), i.max(j));
                    let mut acc = JointAccum::default();
                    for k in 0..s.len() {
                        if s.ok(k, p) && s.ok(k, c) {
                            acc.add(&RelSample::new(s.r(k, p), s.p(k, p), s.r(k, c), s.p(k, c)));
                        }
                    }
                    let mut f = acc.finish();
                    if i > j {
                        std::mem::swap(&mut f.parent_offset, &mut f.child_offset);
                    }
                    let g = table.joint[i * n + j];
                    assert!(f.frames > 40, "the test data must give real fits");
                    assert_eq!(g.frames, f.frames);
                    assert_eq!(g.rms.to_bits(), f.rms.to_bits(), "pair {i} {j}");
                    for (a, b) in [
                        (g.parent_offset, f.parent_offset),
                        (g.child_offset, f.child_offset),
                    ] {
                        assert_eq!(
                            a.to_array().map(f64::to_bits),
                            b.to_array().map(f64::to_bits)
                        );
                    }
                }
            }
        }
    }
}
