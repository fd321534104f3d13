//! Pairwise distance statistics over valid frames.
//!
//! Input: a [`CleanTake`]. Output: for every unordered pair of sensors, over the frames where
//! both are valid, the mean and variance of their distance (one pass, Welford, no allocation
//! per frame) and robust variants (median and MAD, from an evenly spread subsample), plus
//! per-sensor mean heights along a given up direction. O(n²·frames).

use glam::DVec3;

use crate::clean::{CleanTake, median, spread_range};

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
    // Welford accumulators per pair, structure-of-arrays in the upper triangle's row order
    // (pair (i, j), j > i, at `row(i) + j - i - 1`), so that one sensor's pairs are
    // contiguous and a frame's update of them runs as vector operations. The count is kept
    // as a float: it is the same number the `usize` cast gave.
    let mut count = vec![0.0f64; npairs];
    let mut mean = vec![0.0f64; npairs];
    let mut m2 = vec![0.0f64; npairs];
    let (mut xs, mut ys, mut zs) = (vec![0.0f64; n], vec![0.0f64; n], vec![0.0f64; n]);
    let mut ok = vec![false; n];
    for t in 0..f {
        for i in 0..n {
            ok[i] = take.valid(i, t);
            // Invalid samples are never used; zero keeps their lanes finite.
            let p = if ok[i] {
                take.position(i, t)
            } else {
                DVec3::ZERO
            };
            (xs[i], ys[i], zs[i]) = (p.x, p.y, p.z);
        }
        let mut k = 0;
        for i in 0..n {
            let m = n - i - 1;
            if ok[i] {
                welford_row(
                    DVec3::new(xs[i], ys[i], zs[i]),
                    [&xs[i + 1..], &ys[i + 1..], &zs[i + 1..]],
                    &ok[i + 1..],
                    &mut count[k..k + m],
                    &mut mean[k..k + m],
                    &mut m2[k..k + m],
                );
            }
            k += m;
        }
    }
    let frames = spread_range(f, ROBUST_FRAMES);
    let mut buf = Vec::with_capacity(frames.len());
    let mut cells = vec![PairStats::default(); n * n];
    let mut k = 0;
    for i in 0..n {
        for j in i + 1..n {
            pair_distances(take, i, j, &frames, &mut buf);
            let med = median(&mut buf);
            for v in &mut buf {
                *v = (*v - med).abs();
            }
            let mad = median(&mut buf);
            let (count, mean, m2) = (count[k] as usize, mean[k], m2[k]);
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

/// One frame's Welford update of sensor `p`'s pairs with the sensors after it (positions
/// `others`, validity `ok`): the distance as glam computes it (`(p − q).length()`) and the
/// update in the scalar order, lane by lane; pairs with an invalid partner keep their sums.
#[inline]
fn welford_row(
    p: DVec3,
    others: [&[f64]; 3],
    ok: &[bool],
    count: &mut [f64],
    mean: &mut [f64],
    m2: &mut [f64],
) {
    let m = ok.len();
    let [xs, ys, zs] = others;
    // Equal lengths up front, so the loop below carries no bounds checks and vectorises.
    let (xs, ys, zs) = (&xs[..m], &ys[..m], &zs[..m]);
    let (count, mean, m2) = (&mut count[..m], &mut mean[..m], &mut m2[..m]);
    for l in 0..m {
        let (dx, dy, dz) = (p.x - xs[l], p.y - ys[l], p.z - zs[l]);
        let d = (dx * dx + dy * dy + dz * dz).sqrt();
        let nc = count[l] + 1.0;
        let delta = d - mean[l];
        let nmu = mean[l] + delta / nc;
        let ns = m2[l] + delta * (d - nmu);
        // A select on the bits, not a branch, so the loop vectorises.
        let keep = u64::from(ok[l]).wrapping_neg();
        let pick =
            |new: f64, old: f64| f64::from_bits((new.to_bits() & keep) | (old.to_bits() & !keep));
        count[l] = pick(nc, count[l]);
        mean[l] = pick(nmu, mean[l]);
        m2[l] = pick(ns, m2[l]);
    }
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
            // The sensor's rows looked up once, not per frame.
            let track = take.track(i);
            let (mut s, mut c) = (0.0, 0usize);
            for &t in frames {
                if track.valid(t) {
                    s += track.position(t).dot(up);
                    c += 1;
                }
            }
            if c > 0 { s / c as f64 } else { f64::NAN }
        })
        .collect()
}

/// The distances between sensors `i` and `j` at the `frames` where both are valid, into `buf`
/// (cleared first, so one buffer serves every pair without allocating).
pub(crate) fn pair_distances(
    take: &CleanTake<'_>,
    i: usize,
    j: usize,
    frames: &[usize],
    buf: &mut Vec<f64>,
) {
    buf.clear();
    buf.extend(
        frames
            .iter()
            .filter(|&&t| take.valid(i, t) && take.valid(j, t))
            .map(|&t| take.position(i, t).distance(take.position(j, t))),
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Handedness;
    use crate::clean::clean;
    use kokkaku_synth::{Artefacts, Motion, TakeSpec, generate};

    #[test]
    fn pair_means_and_variances_are_the_scalar_welford_bit_for_bit() {
        let mut spec = TakeSpec::new(Motion::Kata, 11);
        spec.frames = 700;
        spec.artefacts = Artefacts {
            noise_mm: 2.0,
            dropouts: 8,
            frozen: 6,
            flips: 3,
            ..Artefacts::none()
        };
        let rec = generate(&spec).recording;
        let take = clean(&rec, None, Handedness::Right);
        let table = pair_stats(&take);
        let n = take.sensors();
        let mut partial = 0;
        for i in 0..n {
            for j in i + 1..n {
                // One pair at a time, the textbook update.
                let (mut c, mut mean, mut m2) = (0usize, 0.0f64, 0.0f64);
                for t in 0..take.frames() {
                    if take.valid(i, t) && take.valid(j, t) {
                        let d = take.position(i, t).distance(take.position(j, t));
                        c += 1;
                        let delta = d - mean;
                        mean += delta / c as f64;
                        m2 += delta * (d - mean);
                    }
                }
                let s = table.get(i, j);
                assert_eq!(s.count, c);
                assert_eq!(s.mean.to_bits(), mean.to_bits(), "pair {i} {j}");
                assert_eq!(s.var.to_bits(), (m2 / c as f64).to_bits(), "pair {i} {j}");
                assert_eq!(table.get(j, i), s);
                partial += usize::from(c < take.frames());
            }
        }
        assert!(
            partial > 0,
            "the dropouts must leave some pairs fewer frames"
        );
    }
}
