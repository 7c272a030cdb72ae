//! The mean square displacement of the walk (paper Eq. 5 before the limit),
//! M_c(n) = (1/(L−n)) Σ_{j=1}^{L−n} |z(j+n) − z(j)|², n = 1..=n_cut, in O(L log L) by one FFT
//! autocorrelation ([`MsdWorkspace`]); the O(L·n_cut) direct sum is kept as a test oracle.

use std::fmt;
use std::sync::Arc;

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};

use super::ZeroOneError;
use super::walk::{cis, pq_walk, walk_into};

/// All 7-smooth numbers (prime factors ≤ 7) in [lo, hi], sorted.
fn smooth_numbers(lo: usize, hi: usize) -> Vec<usize> {
    let mut v = Vec::new();
    let mut a = 1usize;
    while a <= hi {
        let mut b = a;
        while b <= hi {
            let mut c = b;
            while c <= hi {
                let mut d = c;
                while d <= hi {
                    if d >= lo {
                        v.push(d);
                    }
                    match d.checked_mul(7) {
                        Some(x) => d = x,
                        None => break,
                    }
                }
                match c.checked_mul(5) {
                    Some(x) => c = x,
                    None => break,
                }
            }
            match b.checked_mul(3) {
                Some(x) => b = x,
                None => break,
            }
        }
        match a.checked_mul(2) {
            Some(x) => a = x,
            None => break,
        }
    }
    v.sort_unstable();
    v
}

/// Smallest 7-smooth number ≥ n.
fn next_smooth(n: usize) -> usize {
    let n = n.max(1);
    smooth_numbers(n, n.saturating_mul(2))
        .first()
        .copied()
        .unwrap_or(n)
}

/// Chooses N = P·Q ≥ target with Q ≥ min_q and both P, Q 7-smooth, minimising N.
fn choose_lengths(target: usize, min_q: usize) -> (usize, usize) {
    let mut best = (usize::MAX, 1, target);
    for q in smooth_numbers(min_q, min_q.saturating_mul(2).max(16)) {
        let p = next_smooth(target.div_ceil(q));
        let n = p.saturating_mul(q);
        if n < best.0 {
            best = (n, p, q);
        }
    }
    (best.1, best.2)
}

/// (Σ |w|², Σ w) with four independent accumulators.
fn sum_sq_and_sum(w: &[Complex<f64>]) -> (f64, Complex<f64>) {
    let zero = Complex::new(0.0, 0.0);
    let mut sq = [0.0_f64; 4];
    let mut sm = [zero; 4];
    let mut it = w.chunks_exact(4);
    for g in it.by_ref() {
        for t in 0..4 {
            sq[t] += g[t].norm_sqr();
            sm[t] += g[t];
        }
    }
    for v in it.remainder() {
        sq[0] += v.norm_sqr();
        sm[0] += *v;
    }
    (
        (sq[0] + sq[1]) + (sq[2] + sq[3]),
        (sm[0] + sm[1]) + (sm[2] + sm[3]),
    )
}

/// Reusable state for computing M_c(n), n = 1..=n_cut, of series of one length L
/// in O(L log L): cached FFT plans and all buffers.
///
/// Algorithm: with z(j) = p(j) + i q(j),
/// |z(j+n) − z(j)|² = |z(j+n)|² + |z(j)|² − 2 Re(z(j+n) conj z(j)).
/// The squared-norm sums come from prefix sums; the cross term
/// A(n) = Σ_j z(j+n) conj z(j) is the autocorrelation A = IFFT(|FFT(z)|²) with z
/// zero-padded to N ≥ L + n_cut, so lags ≤ n_cut do not wrap around.
///
/// Only A(0..=n_cut) is needed, so the inverse transform is pruned: N = P·Q with
/// Q ≥ n_cut + 1 and, writing k = k1 + P·k2,
/// N·A(n) = Σ_{k1<P} e^{2πi k1 n/N} Σ_{k2<Q} S_{k1+P k2} e^{2πi k2 n/Q}, S = |Z|²,
/// i.e. P inverse FFTs of length Q (two real inputs packed per complex FFT) plus O(P·n_cut)
/// twiddle sums instead of one inverse FFT of length N.
///
/// [`Self::compute`]: z is walked, detrended z = w + a + b·j (least squares, for
/// accuracy), transformed; then
/// Σ|Δz|² = Σ|Δw|² + (L−n)|b|²n² + 2n Re(conj b · Σ Δw), with Σ Δw from prefix sums.
///
/// `Clone` shares the (thread-safe) FFT plans and gives the clone its own buffers (their
/// contents are scratch and are not copied), so a clone per thread is cheap; the N-sized
/// buffers are allocated on first use.
pub struct MsdWorkspace {
    len: usize,
    n_cut: usize,
    p_count: usize,
    q_len: usize,
    fwd: Arc<dyn Fft<f64>>,
    inv: Arc<dyn Fft<f64>>,
    buf: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
    stage: Vec<Complex<f64>>,
    inv_scratch: Vec<Complex<f64>>,
    cross: Vec<f64>,
    /// x_n = e^{2πi n/N}, n = 0..=n_cut (exact), shared between clones.
    lag_roots: Arc<[Complex<f64>]>,
    /// Running powers x_n^{k1} during the pruned inverse.
    powers: Vec<Complex<f64>>,
    head_sq: Vec<f64>,
    tail_sq: Vec<f64>,
    head_w: Vec<Complex<f64>>,
    tail_w: Vec<Complex<f64>>,
}

impl Clone for MsdWorkspace {
    fn clone(&self) -> Self {
        Self {
            len: self.len,
            n_cut: self.n_cut,
            p_count: self.p_count,
            q_len: self.q_len,
            fwd: Arc::clone(&self.fwd),
            inv: Arc::clone(&self.inv),
            buf: Vec::new(),
            scratch: Vec::new(),
            stage: self.stage.clone(),
            inv_scratch: self.inv_scratch.clone(),
            cross: self.cross.clone(),
            lag_roots: Arc::clone(&self.lag_roots),
            powers: self.powers.clone(),
            head_sq: self.head_sq.clone(),
            tail_sq: self.tail_sq.clone(),
            head_w: self.head_w.clone(),
            tail_w: self.tail_w.clone(),
        }
    }
}

impl fmt::Debug for MsdWorkspace {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("MsdWorkspace")
            .field("len", &self.len)
            .field("n_cut", &self.n_cut)
            .field("fft_len", &self.fft_len())
            .field("inner_len", &self.q_len)
            .finish_non_exhaustive()
    }
}

/// e^{−2πi t/N} for an integer t, reduced exactly modulo N first.
fn unit_root(t: u128, n: usize) -> Complex<f64> {
    let r = (t % n as u128) as f64;
    cis(-std::f64::consts::TAU * r / n as f64)
}

impl MsdWorkspace {
    /// Plans the FFTs (forward length N = P·Q ≥ len + n_cut, inverse length Q ≥ n_cut + 1,
    /// P and Q 7-smooth) and allocates buffers for series of length `len` and lags
    /// n = 1..=n_cut. Requires 1 ≤ n_cut < len.
    pub fn new(len: usize, n_cut: usize) -> Result<Self, ZeroOneError> {
        if n_cut == 0 {
            return Err(ZeroOneError::InvalidNCut { n_cut });
        }
        if len <= n_cut {
            return Err(ZeroOneError::TooShort {
                len,
                n_cut,
                required: n_cut.saturating_add(1),
            });
        }
        let (p_count, q_len) = choose_lengths(len + n_cut, n_cut + 1);
        let fft_len = p_count * q_len;
        let mut planner = FftPlanner::<f64>::new();
        let fwd = planner.plan_fft_forward(fft_len);
        let inv = planner.plan_fft_inverse(q_len);
        let zero = Complex::new(0.0, 0.0);
        Ok(Self {
            len,
            n_cut,
            p_count,
            q_len,
            buf: Vec::new(),
            scratch: Vec::new(),
            stage: vec![zero; p_count.div_ceil(2) * q_len],
            inv_scratch: vec![zero; inv.get_inplace_scratch_len()],
            fwd,
            inv,
            cross: vec![0.0; n_cut + 1],
            lag_roots: (0..=n_cut)
                .map(|n| unit_root(n as u128, fft_len).conj())
                .collect(),
            powers: vec![zero; n_cut + 1],
            head_sq: vec![0.0; n_cut + 1],
            tail_sq: vec![0.0; n_cut + 1],
            head_w: vec![zero; n_cut + 1],
            tail_w: vec![zero; n_cut + 1],
        })
    }

    /// Series length L this workspace was built for.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false (a workspace needs L > n_cut ≥ 1); provided for API symmetry.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Largest lag n_cut.
    pub fn n_cut(&self) -> usize {
        self.n_cut
    }

    /// Forward FFT length N = P·Q ≥ L + n_cut.
    pub fn fft_len(&self) -> usize {
        self.p_count * self.q_len
    }

    fn ensure_forward_buffers(&mut self) {
        let n = self.fft_len();
        let zero = Complex::new(0.0, 0.0);
        if self.buf.len() != n {
            self.buf = vec![zero; n];
        }
        let s = self.fwd.get_inplace_scratch_len();
        if self.scratch.len() != s {
            self.scratch = vec![zero; s];
        }
    }

    fn check_input(&self, phi: &[f64]) -> Result<(), ZeroOneError> {
        if phi.len() != self.len {
            return Err(ZeroOneError::LengthMismatch {
                expected: self.len,
                got: phi.len(),
            });
        }
        Ok(())
    }

    /// Writes M_c(n) = (1/(L−n)) Σ_{j=1}^{L−n} |z(j+n) − z(j)|², n = 1..=n_cut, into `out`
    /// (index 0 ↔ n = 1). See the type documentation for the algorithm.
    pub fn compute(&mut self, phi: &[f64], c: f64, out: &mut Vec<f64>) -> Result<(), ZeroOneError> {
        self.check_input(phi)?;
        if !c.is_finite() {
            return Err(ZeroOneError::InvalidC { c });
        }
        self.ensure_forward_buffers();
        let l = self.len;
        let n_cut = self.n_cut;
        let lf = l as f64;
        let zero = Complex::new(0.0, 0.0);

        // 1. Walk z(j) into buf[0..L].
        let (sum_z, sum_jz) = walk_into(phi, c, &mut self.buf[..l]);
        // Least squares z ≈ mean + b (j − j̄); Σ (j − j̄)² = L(L² − 1)/12.
        let mean_z = sum_z / lf;
        let jbar = 0.5 * (lf - 1.0);
        let sjj = lf * (lf * lf - 1.0) / 12.0;
        let b = (sum_jz - mean_z * (jbar * lf)) / sjj;

        // 2. Detrend in place (vectorisable map), then prefix sums of |w|² and w at
        //    indices 0..=n_cut (head) and L−n_cut..=L (tail), the only ones needed;
        //    the middle only contributes to the totals.
        let offset = mean_z - b * jbar;
        for (i, v) in self.buf[..l].iter_mut().enumerate() {
            *v = *v - offset - b * (i as f64);
        }
        let tail_start = l - n_cut;
        let head_end = n_cut.min(tail_start);
        let (mut acc_sq, mut acc_w) = (0.0_f64, zero);
        self.head_sq[0] = 0.0;
        self.head_w[0] = zero;
        for (i, w) in self.buf[..head_end].iter().enumerate() {
            acc_sq += w.norm_sqr();
            acc_w += *w;
            self.head_sq[i + 1] = acc_sq;
            self.head_w[i + 1] = acc_w;
        }
        let (mid_sq, mid_w) = sum_sq_and_sum(&self.buf[head_end..tail_start]);
        acc_sq += mid_sq;
        acc_w += mid_w;
        self.tail_sq[0] = acc_sq;
        self.tail_w[0] = acc_w;
        for (i, w) in self.buf[tail_start..l].iter().enumerate() {
            acc_sq += w.norm_sqr();
            acc_w += *w;
            let k = tail_start + i + 1;
            if k <= n_cut {
                self.head_sq[k] = acc_sq;
                self.head_w[k] = acc_w;
            }
            self.tail_sq[i + 1] = acc_sq;
            self.tail_w[i + 1] = acc_w;
        }
        self.buf[l..].fill(zero);

        // 3. Forward FFT of the padded detrended walk.
        self.fwd
            .process_with_scratch(&mut self.buf, &mut self.scratch);

        // 4. Stage S_k = |Z_k|², decimated by P: pair a holds k1 = 2a (re) and 2a+1 (im).
        let (p, q) = (self.p_count, self.q_len);
        let pairs = p.div_ceil(2);
        for (k2, row) in self.buf.chunks_exact(p).enumerate() {
            let mut two = row.chunks_exact(2);
            for (a, zz) in two.by_ref().enumerate() {
                self.stage[a * q + k2] = Complex::new(zz[0].norm_sqr(), zz[1].norm_sqr());
            }
            if let Some(last) = two.remainder().first() {
                self.stage[(pairs - 1) * q + k2] = Complex::new(last.norm_sqr(), 0.0);
            }
        }
        self.inverse_to_cross();
        self.assemble(b, out);
        Ok(())
    }

    /// Pruned inverse transform of the staged S (see the type documentation):
    /// leaves A(n) = Re Σ_j z(j+n) conj z(j) in `self.cross[n]`, n = 0..=n_cut.
    fn inverse_to_cross(&mut self) {
        let (p, q) = (self.p_count, self.q_len);
        // Batched inverse FFTs of length Q (unnormalised, e^{+2πi k2 n/Q}).
        self.inv
            .process_with_scratch(&mut self.stage, &mut self.inv_scratch);
        // N·Re A(n) = Σ_{k1} Re(x_n^{k1} G_{k1}(n)), x_n = e^{2πi n/N}; unpack the two real
        // inputs of each pair: G_a = (H(n) + H̃)/2, G_b = (H(n) − H̃)/(2i), H̃ = conj H(Q−n),
        // so Re(t_a G_a) + Re(t_b G_b) = ½[Re(t_a (H + H̃)) + Im(t_b (H − H̃))].
        // Elementwise over n (vectorisable); powers x_n^{k1} are updated in place.
        self.cross.fill(0.0);
        self.powers.fill(Complex::new(1.0, 0.0));
        let roots = &self.lag_roots[..];
        for (a, h) in self.stage.chunks_exact(q).enumerate() {
            let has_b = 2 * a + 1 < p;
            // n = 0 pairs with H(0) itself.
            {
                let hn = h[0];
                let hm = hn.conj();
                let t0 = self.powers[0];
                let t1 = t0 * roots[0];
                let (sum, dif) = (hn + hm, hn - hm);
                let mut v = t0.re * sum.re - t0.im * sum.im;
                if has_b {
                    v += t1.re * dif.im + t1.im * dif.re;
                }
                self.cross[0] += v;
                self.powers[0] = t1 * roots[0];
            }
            // n ≥ 1 pairs with H(Q − n): walk the tail of h backwards.
            let fwd_h = &h[1..];
            let back_h = h[1..].iter().rev();
            let rest = self.cross[1..]
                .iter_mut()
                .zip(self.powers[1..].iter_mut())
                .zip(&roots[1..])
                .zip(fwd_h.iter().zip(back_h));
            if has_b {
                for (((cr, pw), x), (hn, hb)) in rest {
                    let hm = hb.conj();
                    let (sum, dif) = (*hn + hm, *hn - hm);
                    let t0 = *pw;
                    let t1 = t0 * *x;
                    *cr += (t0.re * sum.re - t0.im * sum.im) + (t1.re * dif.im + t1.im * dif.re);
                    *pw = t1 * *x;
                }
            } else {
                for (((cr, pw), x), (hn, hb)) in rest {
                    let sum = *hn + hb.conj();
                    let t0 = *pw;
                    *cr += t0.re * sum.re - t0.im * sum.im;
                    *pw = t0 * *x * *x;
                }
            }
        }
        let scale = 0.5 / (p * q) as f64;
        for v in &mut self.cross {
            *v *= scale;
        }
    }

    /// M_c(n) from the prefix sums (head_sq[n] = Σ_{j<n}|w_j|², tail_sq[n_cut−n] =
    /// Σ_{j<L−n}|w_j|², likewise for w), the cross term A(n) and the trend slope b.
    fn assemble(&self, b: Complex<f64>, out: &mut Vec<f64>) {
        let (l, n_cut) = (self.len, self.n_cut);
        let b2 = b.norm_sqr();
        let total_sq = self.tail_sq[n_cut];
        let total_w = self.tail_w[n_cut];
        out.clear();
        out.reserve(n_cut);
        for n in 1..=n_cut {
            let m = l - n;
            let nf = n as f64;
            let sq = (total_sq - self.head_sq[n]) + self.tail_sq[n_cut - n];
            let dw2 = (sq - 2.0 * self.cross[n]).max(0.0);
            let mut total = dw2;
            if b2 != 0.0 {
                let sum_dw = (total_w - self.head_w[n]) - self.tail_w[n_cut - n];
                total += m as f64 * b2 * nf * nf + 2.0 * nf * (b.conj() * sum_dw).re;
            }
            out.push((total / m as f64).max(0.0));
        }
    }
}

/// Mean square displacement
/// M_c(n) = (1/(L−n)) Σ_{j=1}^{L−n} [(p(j+n)−p(j))² + (q(j+n)−q(j))²], n = 1..=n_cut
/// (index 0 ↔ n = 1), computed in O(L log L) via FFT (see [`MsdWorkspace`]).
///
/// n_cut is clamped to L − 1; returns an empty vector if L < 2, n_cut = 0 or c is not
/// finite. For many c values of the same length, reuse an [`MsdWorkspace`].
pub fn mean_square_displacement(phi: &[f64], c: f64, n_cut: usize) -> Vec<f64> {
    let n_cut = n_cut.min(phi.len().saturating_sub(1));
    let mut out = Vec::new();
    if n_cut == 0 {
        return out;
    }
    let ok = MsdWorkspace::new(phi.len(), n_cut).and_then(|mut ws| ws.compute(phi, c, &mut out));
    if ok.is_err() {
        out.clear();
    }
    out
}

/// Direct O(L·n_cut) evaluation of
/// M_c(n) = (1/(L−n)) Σ_{j=1}^{L−n} [(p(j+n)−p(j))² + (q(j+n)−q(j))²], n = 1..=n_cut.
///
/// Test oracle and benchmark reference only; use [`mean_square_displacement`].
/// n_cut is clamped to L − 1.
pub fn mean_square_displacement_direct(phi: &[f64], c: f64, n_cut: usize) -> Vec<f64> {
    let l = phi.len();
    let n_cut = n_cut.min(l.saturating_sub(1));
    let (p, q) = pq_walk(phi, c);
    (1..=n_cut)
        .map(|n| {
            let m = l - n;
            let s: f64 = p[n..]
                .iter()
                .zip(&p[..m])
                .zip(q[n..].iter().zip(&q[..m]))
                .map(|((a, b), (c, d))| {
                    let dp = a - b;
                    let dq = c - d;
                    dp * dp + dq * dq
                })
                .sum();
            s / m as f64
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::zero_one::standardize;
    use crate::analysis::zero_one::tests::random_series;

    fn max_rel_err(a: &[f64], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs() / y.abs().max(1e-300))
            .fold(0.0, f64::max)
    }

    #[test]
    fn fft_msd_matches_direct_sum() {
        let lengths = [500usize, 1000, 1331, 3001, 4096, 7919];
        let cs = [0.1, 0.7, 1.3, 2.2, 3.0];
        for (s, &len) in lengths.iter().enumerate() {
            let phi = standardize(&random_series(len, 10 + s as u64)).unwrap();
            let n_cut = len / 5;
            let mut ws = MsdWorkspace::new(len, n_cut).unwrap();
            let mut out = Vec::new();
            for &c in &cs {
                ws.compute(&phi, c, &mut out).unwrap();
                let direct = mean_square_displacement_direct(&phi, c, n_cut);
                let err = max_rel_err(&out, &direct);
                assert!(err < 1e-9, "len {len} c {c}: rel err {err}");
                // the free function agrees with the workspace
                let free = mean_square_displacement(&phi, c, n_cut);
                assert!(max_rel_err(&free, &direct) < 1e-9);
            }
        }
    }

    #[test]
    fn fft_msd_matches_direct_for_resonant_and_raw_input() {
        // Resonant c (linearly growing walk) and a non-centred raw series.
        let len = 3000;
        let periodic: Vec<f64> = (1..=len).map(|j| (0.3 * j as f64).sin()).collect();
        let raw: Vec<f64> = random_series(len, 3).iter().map(|x| 1.0 + x).collect();
        for (series, c) in [(&periodic, 0.3), (&periodic, 1.0), (&raw, 0.9)] {
            let fft = mean_square_displacement(series, c, 300);
            let direct = mean_square_displacement_direct(series, c, 300);
            let err = max_rel_err(&fft, &direct);
            assert!(err < 1e-9, "c {c}: rel err {err}");
        }
    }

    #[test]
    fn tiny_and_extreme_sizes_match_direct_sum() {
        // Includes P = 1 (odd pair count), n_cut = L − 1 and L = 2·n_cut layouts.
        for len in 2..=40 {
            let phi = random_series(len, 500 + len as u64);
            for n_cut in [1, len / 2, len - 1] {
                if n_cut == 0 {
                    continue;
                }
                let mut ws = MsdWorkspace::new(len, n_cut).unwrap();
                let mut out = Vec::new();
                for c in [0.4, 1.9, 2.8] {
                    ws.compute(&phi, c, &mut out).unwrap();
                    let direct = mean_square_displacement_direct(&phi, c, n_cut);
                    let err = max_rel_err(&out, &direct);
                    assert!(err < 1e-9, "len {len} n_cut {n_cut}: {err}");
                }
            }
        }
    }

    #[test]
    fn msd_clamps_and_validates() {
        let phi = random_series(10, 1);
        assert_eq!(mean_square_displacement(&phi, 1.0, 50).len(), 9);
        assert!(mean_square_displacement(&phi, f64::NAN, 5).is_empty());
        assert!(mean_square_displacement(&phi[..1], 1.0, 5).is_empty());
        assert!(MsdWorkspace::new(10, 10).is_err());
        assert!(MsdWorkspace::new(10, 0).is_err());
        let mut ws = MsdWorkspace::new(10, 3).unwrap();
        let mut out = Vec::new();
        assert_eq!(
            ws.compute(&phi[..9], 1.0, &mut out),
            Err(ZeroOneError::LengthMismatch {
                expected: 10,
                got: 9
            })
        );
    }
}
