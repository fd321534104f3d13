//! Small dense linear algebra: a regularised Cholesky solve for small fixed sizes and a symmetric 3×3
//! eigen-decomposition. Enough for the joint fits; no big linear-algebra crate.

use glam::{DMat3, DVec3};

/// Solves `a · x = b` for a symmetric positive semi-definite `N×N` matrix (row-major), adding
/// `ridge · mean(diag)` to the diagonal first so that a rank-deficient system (too little
/// motion) still gives the minimum-norm-like answer. Returns `None` if it still fails. On the
/// stack: the bone fits call it in their innermost loop.
// Index loops over fixed sizes: the compiler unrolls them and drops the bounds checks.
#[allow(clippy::needless_range_loop)]
pub(crate) fn solve_spd<const N: usize>(a: &[f64], b: &[f64; N], ridge: f64) -> Option<[f64; N]> {
    debug_assert_eq!(a.len(), N * N);
    let a = &a[..N * N];
    let mean_diag = (0..N).map(|i| a[i * N + i]).sum::<f64>() / N as f64;
    let eps = ridge * mean_diag.max(f64::MIN_POSITIVE);
    // Each entry sums its products in the same order as the textbook loops (`k` ascending),
    // so the bits are theirs.
    let mut l = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..i {
            let mut s = a[i * N + j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / l[j][j];
        }
        let mut s = a[i * N + i] + eps;
        for k in 0..i {
            s -= l[i][k] * l[i][k];
        }
        if s <= 0.0 || !s.is_finite() {
            return None;
        }
        l[i][i] = s.sqrt();
    }
    let mut y = *b;
    for i in 0..N {
        let mut s = y[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
    }
    for i in (0..N).rev() {
        let mut s = y[i];
        for k in i + 1..N {
            s -= l[k][i] * y[k];
        }
        y[i] = s / l[i][i];
    }
    y.iter().all(|v| v.is_finite()).then_some(y)
}

/// Eigenvalues (descending) and unit eigenvectors of a symmetric 3×3 matrix, by cyclic
/// Jacobi rotations.
// Indexing rows and columns by number follows the textbook form of the rotation.
#[allow(clippy::needless_range_loop)]
pub(crate) fn sym_eigen3(m: DMat3) -> ([f64; 3], [DVec3; 3]) {
    let mut a = m.to_cols_array_2d();
    let mut v = DMat3::IDENTITY.to_cols_array_2d();
    for _ in 0..32 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        if off < 1e-30 {
            break;
        }
        for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A ← JᵀAJ on the symmetric storage (columns = rows).
            for k in 0..3 {
                let (akp, akq) = (a[k][p], a[k][q]);
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[p][k], a[q][k]);
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    // Columns of `v` (stored as v[col][row] after to_cols) are the eigenvectors; we rotated
    // "rows" of the column-major array, i.e. v[k] is row k. Rebuild column vectors.
    let vecs = [
        DVec3::new(v[0][0], v[1][0], v[2][0]),
        DVec3::new(v[0][1], v[1][1], v[2][1]),
        DVec3::new(v[0][2], v[1][2], v[2][2]),
    ];
    let vals = [a[0][0], a[1][1], a[2][2]];
    let mut order = [0usize, 1, 2];
    order.sort_by(|&x, &y| vals[y].total_cmp(&vals[x]));
    (
        [vals[order[0]], vals[order[1]], vals[order[2]]],
        [vecs[order[0]], vecs[order[1]], vecs[order[2]]],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_small_system() {
        let a = [4.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 2.0];
        let x = [1.0, -2.0, 0.5];
        let b: [f64; 3] = std::array::from_fn(|i| (0..3).map(|j| a[i * 3 + j] * x[j]).sum());
        let got = solve_spd(&a, &b, 0.0).unwrap();
        for i in 0..3 {
            assert!((got[i] - x[i]).abs() < 1e-12);
        }
    }

    /// The solve before its loops were written over fixed sizes, as the reference.
    fn textbook<const N: usize>(a: &[f64], b: &[f64; N], ridge: f64) -> Option<[f64; N]> {
        debug_assert_eq!(a.len(), N * N);
        let mean_diag = (0..N).map(|i| a[i * N + i]).sum::<f64>() / N as f64;
        let eps = ridge * mean_diag.max(f64::MIN_POSITIVE);
        let mut l = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..=i {
                let mut s = a[i * N + j];
                if i == j {
                    s += eps;
                }
                for (x, y) in l[i][..j].iter().zip(&l[j][..j]) {
                    s -= x * y;
                }
                if i == j {
                    if s <= 0.0 || !s.is_finite() {
                        return None;
                    }
                    l[i][i] = s.sqrt();
                } else {
                    l[i][j] = s / l[j][j];
                }
            }
        }
        let mut y = *b;
        for i in 0..N {
            let mut s = y[i];
            for (x, yk) in l[i][..i].iter().zip(&y[..i]) {
                s -= x * yk;
            }
            y[i] = s / l[i][i];
        }
        for i in (0..N).rev() {
            let mut s = y[i];
            for (row, yk) in l[i + 1..].iter().zip(&y[i + 1..]) {
                s -= row[i] * yk;
            }
            y[i] = s / l[i][i];
        }
        y.iter().all(|v| v.is_finite()).then_some(y)
    }

    /// The same bits as the textbook loops, ridge and failures included, for the bone fits'
    /// 7×7 systems and the lifted start's 16×16.
    #[test]
    fn the_solve_is_the_textbook_solve_to_the_bit() {
        fn check<const N: usize>(seed: u64) {
            let mut x = seed;
            let mut next = || {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            };
            // AᵀA of a random matrix (some rank-deficient: fewer rows than columns), and b.
            let rows = if seed.is_multiple_of(3) { N / 2 } else { N + 3 };
            let m: Vec<f64> = (0..rows * N).map(|_| next()).collect();
            let mut a = vec![0.0; N * N];
            for i in 0..N {
                for j in 0..N {
                    a[i * N + j] = (0..rows).map(|r| m[r * N + i] * m[r * N + j]).sum();
                }
            }
            let b: [f64; N] = std::array::from_fn(|_| next());
            for ridge in [0.0, 1e-9, 1e-6] {
                let (got, want) = (solve_spd(&a, &b, ridge), textbook(&a, &b, ridge));
                assert_eq!(
                    got.map(|v| v.map(f64::to_bits)),
                    want.map(|v| v.map(f64::to_bits)),
                    "N {N} seed {seed} ridge {ridge}"
                );
            }
        }
        for seed in 1..200 {
            check::<7>(seed);
            check::<16>(seed);
        }
    }

    #[test]
    fn jacobi_finds_eigenvectors() {
        let r = DMat3::from_quat(glam::DQuat::from_euler(glam::EulerRot::XYZ, 0.3, 0.9, -0.4));
        let d = DMat3::from_diagonal(DVec3::new(5.0, 2.0, 0.5));
        let m = r * d * r.transpose();
        let (vals, vecs) = sym_eigen3(m);
        assert!((vals[0] - 5.0).abs() < 1e-9 && (vals[2] - 0.5).abs() < 1e-9);
        for k in 0..3 {
            let mv = m * vecs[k];
            assert!((mv - vecs[k] * vals[k]).length() < 1e-9);
            assert!((vecs[k].length() - 1.0).abs() < 1e-9);
        }
    }
}
