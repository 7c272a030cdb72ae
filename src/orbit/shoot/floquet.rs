//! Floquet multipliers: the eigenvalues μ of the monodromy DP^k (the orbit is stable when all
//! |μ| < 1), and the real eigenvector of a real multiplier (M − λI)v = 0.

use nalgebra::Matrix4;

use super::Matrix;
use crate::model::{DIM, State};

/// The Floquet multipliers of a monodromy matrix (its eigenvalues) as (re, im), largest modulus
/// first; complex pairs are adjacent.
pub fn floquet_multipliers(m: &Matrix) -> [[f64; 2]; DIM] {
    let mat = Matrix4::from_fn(|i, j| m[i][j]);
    let ev = mat.complex_eigenvalues();
    let mut out: [[f64; 2]; DIM] = std::array::from_fn(|i| [ev[i].re, ev[i].im]);
    out.sort_by(|a, b| {
        let (ma, mb) = (a[0].hypot(a[1]), b[0].hypot(b[1]));
        mb.total_cmp(&ma).then(b[1].total_cmp(&a[1]))
    });
    out
}

/// The largest modulus of the multipliers.
pub fn spectral_radius(mu: &[[f64; 2]; DIM]) -> f64 {
    mu.iter().map(|m| m[0].hypot(m[1])).fold(0.0, f64::max)
}

/// A unit real vector v with M v ≈ λ v for a real eigenvalue λ: the right singular vector of
/// M − λI of the smallest singular value.
pub fn real_eigenvector(m: &Matrix, lambda: f64) -> State {
    let a = Matrix4::from_fn(|i, j| m[i][j] - if i == j { lambda } else { 0.0 });
    let svd = a.svd(false, true);
    let Some(vt) = svd.v_t else {
        return [1.0, 0.0, 0.0, 0.0];
    };
    let (imin, _) =
        svd.singular_values
            .iter()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |(bi, bv), (i, &v)| {
                    if v < bv { (i, v) } else { (bi, bv) }
                },
            );
    std::array::from_fn(|j| vt[(imin, j)])
}
