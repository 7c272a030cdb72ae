//! The translation variables of the 0-1 test (paper Eq. 4): the walk
//! z(n) = p(n) + i q(n) = Σ_{j=1}^{n} φ_j e^{ijc} in the complex plane.

use rustfft::num_complex::Complex;

/// Number of rotation-recurrence steps between exact `sin_cos` resynchronisations.
const RESYNC_INTERVAL: usize = 256;

#[inline]
pub(super) fn cis(x: f64) -> Complex<f64> {
    let (s, c) = x.sin_cos();
    Complex::new(c, s)
}

/// Writes z[i] = p(i+1) + i q(i+1) = Σ_{j=1}^{i+1} φ_j e^{ijc} for i = 0..L−1 and
/// returns (Σ_i z[i], Σ_i i·z[i]).
///
/// e^{ijc} comes from four interleaved rotation recurrences
/// e^{i(j+4)c} = e^{ijc}·e^{i4c}, restarted from an exact `sin_cos` every
/// `RESYNC_INTERVAL` steps; the running sum is blocked by four so the loop is not
/// latency bound.
pub(super) fn walk_into(
    phi: &[f64],
    c: f64,
    z: &mut [Complex<f64>],
) -> (Complex<f64>, Complex<f64>) {
    let zero = Complex::new(0.0, 0.0);
    let (e1, e2, e3, e4) = (cis(c), cis(2.0 * c), cis(3.0 * c), cis(4.0 * c));
    let mut acc = zero;
    let mut sum_z = zero;
    let mut sum_jz = zero;
    for (chunk_idx, (pc, zc)) in phi
        .chunks(RESYNC_INTERVAL)
        .zip(z.chunks_mut(RESYNC_INTERVAL))
        .enumerate()
    {
        let first = chunk_idx * RESYNC_INTERVAL; // 0-based index; j = first + 1
        let r0 = cis((first + 1) as f64 * c);
        let mut r = [r0, r0 * e1, r0 * e2, r0 * e3];
        let mut idx = first as f64;
        let mut pg = pc.chunks_exact(4);
        let mut zg = zc.chunks_exact_mut(4);
        for (p4, z4) in pg.by_ref().zip(zg.by_ref()) {
            let u0 = r[0] * p4[0];
            let u1 = r[1] * p4[1];
            let u2 = r[2] * p4[2];
            let u3 = r[3] * p4[3];
            let s1 = u0 + u1;
            let s2 = s1 + u2;
            let s3 = s2 + u3;
            let z0 = acc + u0;
            let z1 = acc + s1;
            let z2 = acc + s2;
            let z3 = acc + s3;
            acc = z3;
            z4[0] = z0;
            z4[1] = z1;
            z4[2] = z2;
            z4[3] = z3;
            let group = (z0 + z1) + (z2 + z3);
            sum_z += group;
            sum_jz += group * idx + (z1 + z2 * 2.0 + z3 * 3.0);
            idx += 4.0;
            for rt in &mut r {
                *rt *= e4;
            }
        }
        for ((&x, zz), rr) in pg
            .remainder()
            .iter()
            .zip(zg.into_remainder().iter_mut())
            .zip(r)
        {
            acc += rr * x;
            *zz = acc;
            sum_z += acc;
            sum_jz += acc * idx;
            idx += 1.0;
        }
    }
    (sum_z, sum_jz)
}

/// Translation variables p(n) = Σ_{j=1}^{n} φ_j cos(jc), q(n) = Σ_{j=1}^{n} φ_j sin(jc)
/// for n = 1..=L (index 0 ↔ n = 1) (paper Eq. 4).
///
/// cos/sin(jc) use a rotation recurrence (cos, sin)((j+k)c) = rotation of (cos, sin)(jc)
/// by kc, resynchronised with exact `sin_cos` every 256 steps (agrees with exact
/// evaluation to ~1e-13 relative). This is the same walk
/// [`super::MsdWorkspace`] transforms.
pub fn pq_walk(phi: &[f64], c: f64) -> (Vec<f64>, Vec<f64>) {
    let mut z = vec![Complex::new(0.0, 0.0); phi.len()];
    walk_into(phi, c, &mut z);
    z.iter().map(|v| (v.re, v.im)).unzip()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::zero_one::tests::random_series;

    #[test]
    fn pq_walk_recurrence_matches_exact() {
        let phi = random_series(50000, 8);
        for c in [0.01, 0.7, 1.9, 3.1] {
            let (p, q) = pq_walk(&phi, c);
            let (mut pe, mut qe) = (0.0_f64, 0.0_f64);
            for (i, &x) in phi.iter().enumerate() {
                let (s, co) = ((i + 1) as f64 * c).sin_cos();
                pe += x * co;
                qe += x * s;
                assert!(
                    (p[i] - pe).abs() <= 1e-9 * pe.abs().max(1.0),
                    "p c {c} i {i}"
                );
                assert!(
                    (q[i] - qe).abs() <= 1e-9 * qe.abs().max(1.0),
                    "q c {c} i {i}"
                );
            }
        }
    }
}
