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
        let mut rot = Vec::with_capacity(frames.len() * n);
        let mut pos = Vec::with_capacity(frames.len() * n);
        let mut valid = Vec::with_capacity(frames.len() * n);
        for &t in &frames {
            for i in 0..n {
                valid.push(take.valid(i, t));
                pos.push(take.position(i, t));
                rot.push(take.rotation(i, t).unwrap_or(DMat3::IDENTITY));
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
}

impl FitTable {
    /// Fits every pair; bone fits too when `bones`.
    pub(crate) fn new(s: &Samples, bones: bool) -> Self {
        let n = s.n;
        let empty = JointAccum::default().finish();
        let mut joint = vec![empty; n * n];
        for i in 0..n {
            for j in i + 1..n {
                let mut acc = JointAccum::default();
                for k in 0..s.len() {
                    if s.ok(k, i) && s.ok(k, j) {
                        acc.add(&RelSample::new(s.r(k, i), s.p(k, i), s.r(k, j), s.p(k, j)));
                    }
                }
                let f = acc.finish();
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
                    let f = bone_from_samples(&buf);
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
