//! Pairwise distance statistics over valid frames.
//!
//! Input: a [`CleanTake`]. Output: for every unordered pair of sensors, over the frames where
//! both are valid, the mean and variance of their distance (one pass, Welford, no allocation
//! per frame) and robust variants (median and MAD, from an evenly spread subsample), plus
//! per-sensor mean heights along a given up direction. O(n²·frames).

use glam::DVec3;

use crate::clean::{CleanTake, median, spread};

/// Statistics of the distance between two sensors.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairStats {
    /// Frames where both sensors are valid.
    pub count: usize,
    /// Mean distance.
    pub mean: f64,
    /// Variance of the distance (population).
    pub var: f64,
    /// Median distance (subsample).
    pub median: f64,
    /// Median absolute deviation of the distance from its median (subsample).
    pub mad: f64,
}

/// Pairwise statistics of all sensors, symmetric.
#[derive(Clone, Debug, PartialEq)]
pub struct PairTable {
    n: usize,
    cells: Vec<PairStats>,
}

impl PairTable {
    /// Number of sensors.
    pub fn sensors(&self) -> usize {
        self.n
    }

    /// A table from its cells (`i * n + j`), for tests.
    #[cfg(test)]
    pub(crate) fn from_cells(n: usize, cells: Vec<PairStats>) -> Self {
        PairTable { n, cells }
    }

    /// The statistics of the pair `(i, j)` (either order; the diagonal is all zero).
    pub fn get(&self, i: usize, j: usize) -> &PairStats {
        &self.cells[i * self.n + j]
    }
}

/// Subsample size for the robust variants.
const ROBUST_FRAMES: usize = 256;

/// Computes every pair's statistics over the take's valid frames.
pub fn pair_stats(take: &CleanTake<'_>) -> PairTable {
    let n = take.sensors();
    let f = take.frames();
    let npairs = n * (n.saturating_sub(1)) / 2;
    // Welford accumulators per pair: count, mean, M2.
    let mut acc = vec![(0usize, 0.0f64, 0.0f64); npairs];
    let mut pos = vec![DVec3::ZERO; n];
    let mut ok = vec![false; n];
    for t in 0..f {
        for i in 0..n {
            ok[i] = take.valid(i, t);
            if ok[i] {
                pos[i] = take.position(i, t);
            }
        }
        let mut k = 0;
        for i in 0..n {
            for j in i + 1..n {
                if ok[i] && ok[j] {
                    let d = pos[i].distance(pos[j]);
                    let a = &mut acc[k];
                    a.0 += 1;
                    let delta = d - a.1;
                    a.1 += delta / a.0 as f64;
                    a.2 += delta * (d - a.1);
                }
                k += 1;
            }
        }
    }
    let frames = spread(&(0..f).collect::<Vec<_>>(), ROBUST_FRAMES);
    let mut buf = Vec::with_capacity(frames.len());
    let mut cells = vec![PairStats::default(); n * n];
    let mut k = 0;
    for i in 0..n {
        for j in i + 1..n {
            buf.clear();
            buf.extend(
                frames
                    .iter()
                    .filter(|&&t| take.valid(i, t) && take.valid(j, t))
                    .map(|&t| take.position(i, t).distance(take.position(j, t))),
            );
            let med = median(&mut buf);
            for v in &mut buf {
                *v = (*v - med).abs();
            }
            let mad = median(&mut buf);
            let (count, mean, m2) = acc[k];
            let s = PairStats {
                count,
                mean: if count > 0 { mean } else { f64::NAN },
                var: if count > 0 {
                    m2 / count as f64
                } else {
                    f64::NAN
                },
                median: med,
                mad,
            };
            cells[i * n + j] = s;
            cells[j * n + i] = s;
            k += 1;
        }
    }
    PairTable { n, cells }
}

/// Mean height of each sensor along `up` over its valid frames among `frames` (all frames
/// when `None`); NaN for a sensor with no valid sample.
pub fn mean_heights(take: &CleanTake<'_>, up: DVec3, frames: Option<&[usize]>) -> Vec<f64> {
    let all: Vec<usize>;
    let frames = if let Some(f) = frames {
        f
    } else {
        all = (0..take.frames()).collect();
        &all
    };
    (0..take.sensors())
        .map(|i| {
            let (mut s, mut c) = (0.0, 0usize);
            for &t in frames {
                if take.valid(i, t) {
                    s += take.position(i, t).dot(up);
                    c += 1;
                }
            }
            if c > 0 { s / c as f64 } else { f64::NAN }
        })
        .collect()
}
