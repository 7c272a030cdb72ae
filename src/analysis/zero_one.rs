//! Gottwald–Melbourne 0-1 test for chaos (Litak & Sawicki, section 3).
//!
//! Given a scalar observable r_j, j = 1..L, the test
//!
//! 1. standardises it, φ_j = (r_j − r̄)/σ_r (paper Eq. 3);
//! 2. for a random frequency c builds the translation variables
//!    p(n) = Σ_{j=1}^{n} φ_j cos(jc), q(n) = Σ_{j=1}^{n} φ_j sin(jc) (paper Eq. 4);
//! 3. computes the mean square displacement
//!    M_c(n) = (1/(L−n)) Σ_{j=1}^{L−n} [(p(j+n)−p(j))² + (q(j+n)−q(j))²];
//! 4. measures its linear growth by the correlation coefficient
//!    K_c = cov(X, M)/sqrt(var X · var M), X = (1, 2, …, n_cut) (paper Eqs. 6–7);
//! 5. reports the median of K_c over many random c.
//!
//! K ≈ 0 indicates regular (periodic / quasi-periodic) dynamics, K ≈ 1 chaos.
//!
//! M_c(n) for all n ≤ n_cut is computed in O(L log L) with one FFT autocorrelation
//! ([`MsdWorkspace`]); the O(L·n_cut) direct sum is kept as a test oracle.
//! [`zero_one_test`] uses the drawn c exactly; [`zero_one_test_fast`] rounds each c to
//! the FFT grid 2πm/N and is about 2× faster (see there).

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rand::{RngExt, SeedableRng};
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};

/// Number of rotation-recurrence steps between exact `sin_cos` resynchronisations.
const RESYNC_INTERVAL: usize = 256;

/// A series whose standard deviation is at or below this fraction of |mean| is
/// treated as constant (fluctuations are at the level of rounding noise).
pub const CONSTANT_REL_TOL: f64 = 1e-14;

/// Oversampling warning threshold for (max φ − min φ) / mean|φ_{j+1} − φ_j|.
///
/// For a sinusoid with P samples per period the ratio is ≈ P/2, so 30 means
/// "dominant period longer than ~60 samples", i.e. a dominant angular frequency
/// below ~0.1 rad/sample, far below almost all of the c range. White noise gives
/// ≈ 3–8, the logistic map ≈ 2–3, sin(0.3 j) ≈ 10.
pub const OVERSAMPLING_RATIO_THRESHOLD: f64 = 30.0;

/// Oversampling warning threshold on |median K(c < mid) − median K(c ≥ mid)|.
pub const C_SPLIT_THRESHOLD: f64 = 0.5;

/// K values in this closed band are reported as ambiguous.
pub const AMBIGUOUS_BAND: (f64, f64) = (0.2, 0.7);

/// Below this length the result is flagged as not trustworthy.
pub const MIN_TRUSTWORTHY_LEN: usize = 5000;

/// Minimum ratio L / n_cut below which a length warning is issued
/// (Gottwald & Melbourne recommend n_cut ≈ L/10).
pub const RECOMMENDED_LEN_PER_NCUT: usize = 10;

/// The hard requirement is L ≥ MIN_LEN_PER_NCUT · n_cut, so that every M_c(n),
/// n ≤ n_cut, is an average over at least n_cut displacement pairs.
pub const MIN_LEN_PER_NCUT: usize = 2;

/// The c value used for the log–log growth rate K'_c reported in [`ZeroOneResult`].
pub const LOGLOG_C: f64 = 0.7;

/// Errors of the 0-1 test.
#[derive(Debug, Clone, PartialEq)]
pub enum ZeroOneError {
    /// The input series is empty.
    EmptySeries,
    /// The input contains NaN or ±∞ at `index`.
    NonFinite { index: usize, value: f64 },
    /// Mean or variance overflowed (values too large to standardise).
    Overflow,
    /// The series is constant (σ = 0 or σ ≤ 1e-14·|mean|). Not a failure of the
    /// input as such: the caller should report the dynamics as regular.
    ConstantSeries { mean: f64, std_dev: f64 },
    /// The series is shorter than `required` = 2·n_cut samples.
    TooShort {
        len: usize,
        n_cut: usize,
        required: usize,
    },
    /// n_cut must be at least 2 (K_c is a correlation over n = 1..n_cut and
    /// K'_c divides by ln n_cut).
    InvalidNCut { n_cut: usize },
    /// c_count must be at least 1.
    InvalidCCount,
    /// A workspace was used with a series of a different length.
    LengthMismatch { expected: usize, got: usize },
    /// The frequency c is not finite.
    InvalidC { c: f64 },
    /// A name given to `FromStr` was not recognised.
    UnknownName { kind: &'static str, name: String },
    /// The cancel callback returned true.
    Cancelled,
    /// A worker thread terminated abnormally (internal error).
    WorkerFailed,
}

impl fmt::Display for ZeroOneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::EmptySeries => write!(f, "0-1 test: the series is empty"),
            Self::NonFinite { index, value } => {
                write!(f, "0-1 test: non-finite sample {value} at index {index}")
            }
            Self::Overflow => write!(
                f,
                "0-1 test: mean/variance of the series overflowed (values too large)"
            ),
            Self::ConstantSeries { mean, std_dev } => write!(
                f,
                "0-1 test: the series is constant (mean {mean}, standard deviation {std_dev}); \
                 the dynamics is regular"
            ),
            Self::TooShort {
                len,
                n_cut,
                required,
            } => write!(
                f,
                "0-1 test: series of length {len} is too short for n_cut = {n_cut} \
                 (need at least {required} samples)"
            ),
            Self::InvalidNCut { n_cut } => {
                write!(f, "0-1 test: n_cut = {n_cut} is invalid (need n_cut ≥ 2)")
            }
            Self::InvalidCCount => write!(f, "0-1 test: c_count must be at least 1"),
            Self::LengthMismatch { expected, got } => write!(
                f,
                "0-1 test: workspace built for length {expected} used with length {got}"
            ),
            Self::InvalidC { c } => write!(f, "0-1 test: frequency c = {c} is not finite"),
            Self::UnknownName { kind, name } => {
                write!(f, "unknown {kind} '{name}'")
            }
            Self::Cancelled => write!(f, "0-1 test cancelled"),
            Self::WorkerFailed => write!(f, "0-1 test: a worker thread failed"),
        }
    }
}

impl std::error::Error for ZeroOneError {}

/// Range from which the random frequencies c are drawn (uniformly, open interval).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CRange {
    /// c ∈ (0, π), as in Litak & Sawicki.
    #[default]
    Paper,
    /// c ∈ (π/5, 4π/5), Gottwald & Melbourne (2009); avoids the resonances
    /// near c = 0 and c = π.
    Gm2009,
}

impl CRange {
    /// Returns the open interval (lo, hi): (0, π) for `Paper`, (π/5, 4π/5) for `Gm2009`.
    pub fn bounds(self) -> (f64, f64) {
        use std::f64::consts::PI;
        match self {
            Self::Paper => (0.0, PI),
            Self::Gm2009 => (PI / 5.0, 4.0 * PI / 5.0),
        }
    }
}

impl fmt::Display for CRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Paper => "paper",
            Self::Gm2009 => "gm2009",
        })
    }
}

impl FromStr for CRange {
    type Err = ZeroOneError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "paper" => Ok(Self::Paper),
            "gm2009" => Ok(Self::Gm2009),
            _ => Err(ZeroOneError::UnknownName {
                kind: "c range (expected 'paper' or 'gm2009')",
                name: s.to_string(),
            }),
        }
    }
}

/// Which displacement statistic K_c is computed from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Statistic {
    /// M_c(n), the mean square displacement.
    #[default]
    Mc,
    /// D_c(n) = M_c(n) − (mean φ)² (1 − cos nc)/(1 − cos c) (Gottwald–Melbourne 2009).
    ///
    /// Note: [`zero_one_test`] standardises (centres) the series, so mean φ = 0 up to
    /// rounding and D_c coincides with M_c there. The distinction matters only for
    /// non-centred input passed to [`modified_msd`] / [`MsdWorkspace::compute_statistic`].
    Dc,
}

impl fmt::Display for Statistic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Mc => "mc",
            Self::Dc => "dc",
        })
    }
}

impl FromStr for Statistic {
    type Err = ZeroOneError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "mc" => Ok(Self::Mc),
            "dc" => Ok(Self::Dc),
            _ => Err(ZeroOneError::UnknownName {
                kind: "statistic (expected 'mc' or 'dc')",
                name: s.to_string(),
            }),
        }
    }
}

/// Configuration of [`zero_one_test`].
#[derive(Debug, Clone, PartialEq)]
pub struct ZeroOneConfig {
    /// Largest lag n for M_c(n); K_c correlates M_c(1..=n_cut) with 1..=n_cut.
    pub n_cut: usize,
    /// Number of random c values.
    pub c_count: usize,
    /// Interval the c values are drawn from.
    pub c_range: CRange,
    /// Seed of the `StdRng` that draws c. Same seed ⇒ identical result.
    pub seed: u64,
    /// M_c or D_c.
    pub statistic: Statistic,
    /// Worker threads (0 = available parallelism). Does not affect the result.
    pub threads: usize,
}

/// Number of threads reported by `std::thread::available_parallelism`, or 1.
pub fn default_threads() -> usize {
    std::thread::available_parallelism()
        .map(std::num::NonZeroUsize::get)
        .unwrap_or(1)
}

impl Default for ZeroOneConfig {
    fn default() -> Self {
        Self {
            n_cut: 4000,
            c_count: 100,
            c_range: CRange::Paper,
            seed: 1,
            statistic: Statistic::Mc,
            threads: default_threads(),
        }
    }
}

/// Result of [`zero_one_test`].
#[derive(Debug, Clone, PartialEq)]
pub struct ZeroOneResult {
    /// K = median over c of K_c.
    pub k: f64,
    /// The c values, in the order they were drawn.
    pub c: Vec<f64>,
    /// K_c for each c (same order as `c`).
    pub kc: Vec<f64>,
    /// min, first quartile, median, third quartile, max of `kc`
    /// (quartiles by linear interpolation between order statistics).
    pub summary: [f64; 5],
    /// K'_c = ln M_c(n_cut)/ln n_cut at c = 0.7 with statistic M_c (paper Eq. 5).
    /// Not scale invariant; see [`growth_rate_loglog`].
    pub k_loglog: f64,
    /// Plain-English warnings about the reliability of the answer.
    pub warnings: Vec<String>,
}

/// Standardises a series: φ_j = (r_j − r̄)/σ_r with r̄ = (1/L) Σ r_j and
/// σ_r² = (1/L) Σ (r_j − r̄)² (paper Eq. 3).
///
/// The mean is computed in two passes (with a correction term) so that a signal
/// fluctuating by ~1e-4 around ~1 is centred accurately.
///
/// Errors: empty input, non-finite samples, overflow, and
/// [`ZeroOneError::ConstantSeries`] when σ = 0 or σ ≤ 1e-14·|r̄| (the caller
/// should report such a series as regular).
pub fn standardize(series: &[f64]) -> Result<Vec<f64>, ZeroOneError> {
    if series.is_empty() {
        return Err(ZeroOneError::EmptySeries);
    }
    if let Some((index, &value)) = series.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(ZeroOneError::NonFinite { index, value });
    }
    let n = series.len() as f64;
    let mean0 = series.iter().sum::<f64>() / n;
    if !mean0.is_finite() {
        return Err(ZeroOneError::Overflow);
    }
    let (mut s1, mut s2) = (0.0_f64, 0.0_f64);
    for &r in series {
        let d = r - mean0;
        s1 += d;
        s2 += d * d;
    }
    let mean = mean0 + s1 / n;
    let var = ((s2 - s1 * s1 / n) / n).max(0.0);
    if !var.is_finite() {
        return Err(ZeroOneError::Overflow);
    }
    let sd = var.sqrt();
    if sd == 0.0 || sd <= CONSTANT_REL_TOL * mean.abs() {
        return Err(ZeroOneError::ConstantSeries { mean, std_dev: sd });
    }
    let inv = 1.0 / sd;
    Ok(series.iter().map(|&r| (r - mean) * inv).collect())
}

#[inline]
fn cis(x: f64) -> Complex<f64> {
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
fn walk_into(phi: &[f64], c: f64, z: &mut [Complex<f64>]) -> (Complex<f64>, Complex<f64>) {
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
/// evaluation to ~1e-13 relative). This is the same walk the FFT path uses.
pub fn pq_walk(phi: &[f64], c: f64) -> (Vec<f64>, Vec<f64>) {
    let mut z = vec![Complex::new(0.0, 0.0); phi.len()];
    walk_into(phi, c, &mut z);
    z.iter().map(|v| (v.re, v.im)).unzip()
}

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

/// (1 − cos nc)/(1 − cos c) = sin²(nc/2)/sin²(c/2), with the limit n² where sin(c/2) = 0.
fn oscillating_term(n: usize, c: f64) -> f64 {
    let d = (0.5 * c).sin();
    if d == 0.0 {
        let nf = n as f64;
        return nf * nf;
    }
    let s = (0.5 * n as f64 * c).sin();
    (s * s) / (d * d)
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
/// Exact path ([`Self::compute`]): z is walked, detrended z = w + a + b·j (least
/// squares, for accuracy), transformed; then
/// Σ|Δz|² = Σ|Δw|² + (L−n)|b|²n² + 2n Re(conj b · Σ Δw), with Σ Δw from prefix sums.
///
/// Grid path ([`Self::compute_on_grid`]): for c = 2πm/N the transform of z follows
/// in O(N) from the once-per-series spectrum Φ = FFT(φ) ([`GridSpectra`]), see there.
///
/// `Clone` shares the (thread-safe) FFT plans and gives the clone its own buffers (their
/// contents are scratch and are not copied), so a clone per thread is cheap; the N-sized
/// buffers of the exact path are allocated on first use.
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
    row_s: Vec<f64>,
    edge: Vec<Complex<f64>>,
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
            row_s: self.row_s.clone(),
            edge: self.edge.clone(),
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

/// Once-per-series data for [`MsdWorkspace::compute_on_grid`] (read-only, `Sync`).
///
/// For c = 2πm/N and u_l = φ_{l+1} e^{i(l+1)c} (l = 0..L−1), the zero-padded walk z̃
/// satisfies z̃_j − z̃_{j−1} = u_j (j < L), −z_{L−1} (j = L), so
/// Z̃_k (1 − ω^k) = U_k − U_0 ω^{kL}, ω = e^{−2πi/N}, with U_k = e^{ic} Φ_{k−m},
/// Φ = FFT_N(φ). Hence, since |1 − ω^k|² = 4 sin²(πk/N),
/// S_k = |Z̃_k|² = |Φ_{k−m} − Φ_{−m} ω^{kL}|² / (4 sin²(πk/N)) for k ≠ 0 and
/// S_0 = |Σ_j z_j|² = |L Φ_{−m} − Ψ_{−m}|², Ψ = FFT_N(l φ_{l+1}).
#[derive(Debug, Clone)]
pub struct GridSpectra {
    len: usize,
    fft_len: usize,
    phi_hat: Vec<Complex<f64>>,
    psi_hat: Vec<Complex<f64>>,
    inv_4sin2: Vec<f64>,
    row_tw: Vec<Complex<f64>>,
    col_tw: Vec<Complex<f64>>,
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
            row_s: vec![0.0; p_count],
            edge: vec![zero; n_cut],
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

    /// Forward FFT length N = P·Q ≥ L + n_cut (also the size of the c grid 2πm/N).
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
        self.compute_statistic(phi, c, Statistic::Mc, out)
    }

    /// Like [`Self::compute`] but for either statistic:
    /// M_c(n), or D_c(n) = M_c(n) − (mean φ)² (1 − cos nc)/(1 − cos c).
    pub fn compute_statistic(
        &mut self,
        phi: &[f64],
        c: f64,
        statistic: Statistic,
        out: &mut Vec<f64>,
    ) -> Result<(), ZeroOneError> {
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
        let mean_phi_sq = mean_square_of(phi, statistic);
        self.assemble(c, b, mean_phi_sq, out);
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
    fn assemble(&self, c: f64, b: Complex<f64>, mean_phi_sq: f64, out: &mut Vec<f64>) {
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
            let mut v = (total / m as f64).max(0.0);
            if mean_phi_sq != 0.0 {
                v -= mean_phi_sq * oscillating_term(n, c);
            }
            out.push(v);
        }
    }

    /// Computes the once-per-series spectra Φ = FFT_N(φ), Ψ = FFT_N(l φ_{l+1}) and tables
    /// for [`Self::compute_on_grid`]. Cost: two FFTs of length N.
    pub fn grid_spectra(&mut self, phi: &[f64]) -> Result<GridSpectra, ZeroOneError> {
        self.check_input(phi)?;
        self.ensure_forward_buffers();
        let (l, n) = (self.len, self.fft_len());
        let zero = Complex::new(0.0, 0.0);
        let transform = |weight: &dyn Fn(usize) -> f64, ws: &mut Self| {
            for (i, v) in ws.buf.iter_mut().enumerate() {
                *v = if i < l {
                    Complex::new(phi[i] * weight(i), 0.0)
                } else {
                    zero
                };
            }
            ws.fwd.process_with_scratch(&mut ws.buf, &mut ws.scratch);
            ws.buf.clone()
        };
        let phi_hat = transform(&|_| 1.0, self);
        let psi_hat = transform(&|i| i as f64, self);
        let inv_4sin2 = (0..n)
            .map(|k| {
                if k == 0 {
                    0.0
                } else {
                    let s = (std::f64::consts::PI * k as f64 / n as f64).sin();
                    0.25 / (s * s)
                }
            })
            .collect();
        let row_tw = (0..self.p_count)
            .map(|k1| unit_root(k1 as u128 * l as u128, n))
            .collect();
        let col_tw = (0..self.q_len)
            .map(|k2| unit_root((self.p_count * k2) as u128 * l as u128, n))
            .collect();
        Ok(GridSpectra {
            len: l,
            fft_len: n,
            phi_hat,
            psi_hat,
            inv_4sin2,
            row_tw,
            col_tw,
        })
    }

    /// Grid index m = round(c N/(2π)) of the grid point 2πm/N nearest to c.
    pub fn grid_index(&self, c: f64) -> usize {
        let n = self.fft_len() as f64;
        let m = (c.rem_euclid(std::f64::consts::TAU) * n / std::f64::consts::TAU).round();
        (m as usize) % self.fft_len()
    }

    /// The grid frequency c_m = 2πm/N.
    pub fn grid_c(&self, m: usize) -> f64 {
        std::f64::consts::TAU * (m % self.fft_len()) as f64 / self.fft_len() as f64
    }

    /// M_c(n) (or D_c(n)) for c = c_m = 2πm/N, n = 1..=n_cut, in O(N) + the pruned inverse,
    /// using S_k from `spectra` (see [`GridSpectra`]); no forward FFT per c. The prefix
    /// sums come from short walks over the first and last n_cut samples, and
    /// Σ_j |z_j|² = A(0). Equals [`Self::compute_statistic`] at c = c_m up to rounding.
    pub fn compute_on_grid(
        &mut self,
        spectra: &GridSpectra,
        phi: &[f64],
        m: usize,
        statistic: Statistic,
        out: &mut Vec<f64>,
    ) -> Result<(), ZeroOneError> {
        self.check_input(phi)?;
        let (l, n_cut, n_fft) = (self.len, self.n_cut, self.fft_len());
        if spectra.len != l || spectra.fft_len != n_fft {
            return Err(ZeroOneError::LengthMismatch {
                expected: n_fft,
                got: spectra.fft_len,
            });
        }
        let m = m % n_fft;
        let c = self.grid_c(m);
        let (p, q) = (self.p_count, self.q_len);
        let neg_m = (n_fft - m) % n_fft;

        // Head prefix sums Σ_{j<k} |z_j|², k = 0..=n_cut, from a short forward walk.
        walk_into(&phi[..n_cut], c, &mut self.edge);
        let mut acc = 0.0;
        self.head_sq[0] = 0.0;
        for (h, z) in self.head_sq[1..].iter_mut().zip(&self.edge) {
            acc += z.norm_sqr();
            *h = acc;
        }
        // Tail suffix sums Σ_{j ≥ L−n_cut+t} |z_j|², from z_{L−1} = e^{ic} Φ_{−m} walking
        // back with z_{j−1} = z_j − φ_{j+1} e^{i(j+1)c}; converted to prefix sums below.
        let mut z = cis(c) * spectra.phi_hat[neg_m];
        let step_back = cis(-c);
        let mut suffix = 0.0;
        self.tail_sq[n_cut] = 0.0;
        let mut rot = Complex::new(0.0, 0.0);
        for (t, j) in (l - n_cut..l).rev().enumerate() {
            if t % RESYNC_INTERVAL == 0 {
                rot = unit_root((j as u128 + 1) * m as u128, n_fft).conj();
            }
            suffix += z.norm_sqr();
            self.tail_sq[j - (l - n_cut)] = suffix;
            z -= rot * phi[j];
            rot *= step_back;
        }

        // S_k into the decimated stage layout (k = k1 + P k2), one row of P at a time.
        let base = spectra.phi_hat[neg_m];
        let pairs = p.div_ceil(2);
        for (k2, (inv_row, col)) in spectra
            .inv_4sin2
            .chunks_exact(p)
            .zip(&spectra.col_tw)
            .enumerate()
        {
            let row_base = base * *col;
            let start = k2 * p + neg_m; // index into Φ of k = k2·P, before wrapping
            let row_s = &mut self.row_s;
            let mut fill = |src: &[Complex<f64>], off: usize| {
                for (((s, ph), inv), tw) in row_s[off..]
                    .iter_mut()
                    .zip(src)
                    .zip(&inv_row[off..])
                    .zip(&spectra.row_tw[off..])
                {
                    *s = (*ph - row_base * *tw).norm_sqr() * *inv;
                }
            };
            if start + p <= n_fft {
                fill(&spectra.phi_hat[start..start + p], 0);
            } else if start >= n_fft {
                fill(&spectra.phi_hat[start - n_fft..start - n_fft + p], 0);
            } else {
                let first = n_fft - start;
                fill(&spectra.phi_hat[start..], 0);
                fill(&spectra.phi_hat[..p - first], first);
            }
            let mut two = self.row_s.chunks_exact(2);
            for (a, pr) in two.by_ref().enumerate() {
                self.stage[a * q + k2] = Complex::new(pr[0], pr[1]);
            }
            if let Some(&last) = two.remainder().first() {
                self.stage[(pairs - 1) * q + k2] = Complex::new(last, 0.0);
            }
        }
        let s0 = (base * l as f64 - spectra.psi_hat[neg_m]).norm_sqr();
        self.stage[0].re = s0;

        self.inverse_to_cross();
        // Σ_j |z_j|² = A(0); prefix(L−n_cut+t) = total − suffix(L−n_cut+t).
        let total = self.cross[0];
        for v in &mut self.tail_sq {
            *v = total - *v;
        }
        self.tail_sq[n_cut] = total;
        let mean_phi_sq = mean_square_of(phi, statistic);
        self.assemble(c, Complex::new(0.0, 0.0), mean_phi_sq, out);
        Ok(())
    }
}

/// (mean φ)² for D_c, 0 for M_c.
fn mean_square_of(phi: &[f64], statistic: Statistic) -> f64 {
    match statistic {
        Statistic::Mc => 0.0,
        Statistic::Dc => {
            let m = phi.iter().sum::<f64>() / phi.len().max(1) as f64;
            m * m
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
    msd_with(phi, c, n_cut, Statistic::Mc)
}

/// Modified mean square displacement (Gottwald–Melbourne 2009)
/// D_c(n) = M_c(n) − (mean φ)² (1 − cos nc)/(1 − cos c), mean φ = (1/L) Σ φ_j,
/// n = 1..=n_cut. Same clamping rules as [`mean_square_displacement`].
///
/// For non-centred φ = φ' + μ, M_c contains the bounded oscillating term
/// μ² (1 − cos nc)/(1 − cos c) = |Σ_{l=j+1}^{j+n} μ e^{ilc}|²; D_c removes it.
pub fn modified_msd(phi: &[f64], c: f64, n_cut: usize) -> Vec<f64> {
    msd_with(phi, c, n_cut, Statistic::Dc)
}

fn msd_with(phi: &[f64], c: f64, n_cut: usize, statistic: Statistic) -> Vec<f64> {
    let n_cut = n_cut.min(phi.len().saturating_sub(1));
    let mut out = Vec::new();
    if n_cut == 0 {
        return out;
    }
    let ok = MsdWorkspace::new(phi.len(), n_cut)
        .and_then(|mut ws| ws.compute_statistic(phi, c, statistic, &mut out));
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

/// Correlation coefficient K_c = cov(X, M)/sqrt(var X · var M) with X = (1, 2, …, N),
/// N = m.len(), cov(x, y) = (1/N) Σ (x_j − x̄)(y_j − ȳ), var x = cov(x, x)
/// (paper Eqs. 6–7).
///
/// Returns 0 when N < 2 or var M = 0 (including fluctuations of M below ~1e-13 of
/// max|M|, i.e. rounding noise). The result is clamped to [−1, 1]; NaN in `m`
/// propagates.
pub fn correlation_k(m: &[f64]) -> f64 {
    let n = m.len();
    if n < 2 {
        return 0.0;
    }
    let nf = n as f64;
    let xbar = 0.5 * (nf + 1.0);
    let var_x = (nf * nf - 1.0) / 12.0;
    let mbar = m.iter().sum::<f64>() / nf;
    let (mut cov, mut var_m, mut max_abs) = (0.0_f64, 0.0_f64, 0.0_f64);
    for (i, &v) in m.iter().enumerate() {
        let dx = (i + 1) as f64 - xbar;
        let dm = v - mbar;
        cov += dx * dm;
        var_m += dm * dm;
        max_abs = max_abs.max(v.abs());
    }
    if var_m.is_nan() || cov.is_nan() {
        return f64::NAN;
    }
    cov /= nf;
    var_m /= nf;
    if var_m == 0.0 || var_m.sqrt() <= 1e-13 * max_abs {
        return 0.0;
    }
    (cov / (var_x * var_m).sqrt()).clamp(-1.0, 1.0)
}

/// Log–log growth rate K'_c(n) = ln M_c(n)/ln n (paper Eq. 5), with M_c(n) = m[n − 1].
///
/// Unlike K_c this is NOT scale invariant: scaling φ by s multiplies M_c by s², which
/// adds ln(s²)/ln n; likewise any prefactor D in M_c ≈ D n adds ln D/ln n. It therefore
/// depends on the normalisation of φ and on n, and converges to the growth exponent
/// (0 regular, 1 chaotic) only slowly, like 1/ln n, as n → ∞.
///
/// Returns NaN if n < 2, n > m.len() or M_c(n) ≤ 0.
pub fn growth_rate_loglog(m: &[f64], n: usize) -> f64 {
    if n < 2 || n > m.len() {
        return f64::NAN;
    }
    let v = m[n - 1];
    if v > 0.0 {
        v.ln() / (n as f64).ln()
    } else {
        f64::NAN
    }
}

/// Draws `count` values of c uniformly from the open interval `range.bounds()` using
/// `StdRng::seed_from_u64(seed)`; the sequence depends only on (range, count, seed).
pub fn draw_c_values(range: CRange, count: usize, seed: u64) -> Vec<f64> {
    let (lo, hi) = range.bounds();
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            loop {
                let c = rng.random_range(lo..hi);
                if c > lo {
                    break c;
                }
            }
        })
        .collect()
}

/// Quantile of sorted data by linear interpolation between order statistics
/// (position q·(N − 1)).
fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        len => {
            let pos = q.clamp(0.0, 1.0) * (len - 1) as f64;
            let lo = pos.floor() as usize;
            let hi = (lo + 1).min(len - 1);
            let frac = pos - lo as f64;
            sorted[lo] + (sorted[hi] - sorted[lo]) * frac
        }
    }
}

fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    quantile_sorted(&v, 0.5)
}

/// (max φ − min φ) / mean |φ_{j+1} − φ_j|: ≈ P/2 for a sinusoid with P samples per period.
pub fn smoothness_ratio(phi: &[f64]) -> f64 {
    if phi.len() < 2 {
        return 0.0;
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &x in phi {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    let steps: f64 = phi.windows(2).map(|w| (w[1] - w[0]).abs()).sum();
    let mean_step = steps / (phi.len() - 1) as f64;
    if mean_step > 0.0 {
        (hi - lo) / mean_step
    } else {
        f64::INFINITY
    }
}

/// How each M_c is computed by the workers.
#[derive(Clone, Copy)]
enum Mode<'a> {
    /// Exact c via walk + forward FFT per c.
    Exact,
    /// c = 2π m_i/N via the once-per-series spectra.
    Grid {
        spectra: &'a GridSpectra,
        m: &'a [usize],
    },
}

/// Shared read-only inputs of the K_c workers.
struct Job<'a> {
    phi: &'a [f64],
    cs: &'a [f64],
    mode: Mode<'a>,
    statistic: Statistic,
    next: &'a AtomicUsize,
    stop: &'a AtomicBool,
}

fn worker(
    job: &Job<'_>,
    ws: &mut MsdWorkspace,
    cancel: Option<&dyn Fn() -> bool>,
) -> Result<Vec<(usize, f64)>, ZeroOneError> {
    let mut out = Vec::with_capacity(ws.n_cut());
    let mut local = Vec::new();
    loop {
        if job.stop.load(Ordering::Relaxed) {
            break;
        }
        if let Some(f) = cancel
            && f()
        {
            job.stop.store(true, Ordering::Relaxed);
            return Err(ZeroOneError::Cancelled);
        }
        let i = job.next.fetch_add(1, Ordering::Relaxed);
        let Some(&c) = job.cs.get(i) else { break };
        let res = match job.mode {
            Mode::Exact => ws.compute_statistic(job.phi, c, job.statistic, &mut out),
            Mode::Grid { spectra, m } => match m.get(i) {
                Some(&mi) => ws.compute_on_grid(spectra, job.phi, mi, job.statistic, &mut out),
                None => Err(ZeroOneError::WorkerFailed),
            },
        };
        if let Err(e) = res {
            job.stop.store(true, Ordering::Relaxed);
            return Err(e);
        }
        local.push((i, correlation_k(&out)));
    }
    Ok(local)
}

/// K_c for every c, in parallel. The calling thread is one of the workers and is the
/// only one that polls `cancel` (the callback need not be `Sync`); others stop via a flag.
fn compute_kc(
    job: &Job<'_>,
    threads: usize,
    proto: &MsdWorkspace,
    cancel: &dyn Fn() -> bool,
) -> Result<Vec<f64>, ZeroOneError> {
    let mut kc: Vec<Option<f64>> = vec![None; job.cs.len()];
    let mut first_err: Option<ZeroOneError> = None;
    std::thread::scope(|s| {
        // A thread that cannot be spawned is simply skipped: the atomic counter hands its
        // share to the remaining workers (at least the calling thread).
        let handles: Vec<_> = (1..threads)
            .filter_map(|_| {
                let mut ws = proto.clone();
                std::thread::Builder::new()
                    .spawn_scoped(s, move || worker(job, &mut ws, None))
                    .ok()
            })
            .collect();
        let mut ws = proto.clone();
        let mut results = vec![worker(job, &mut ws, Some(cancel))];
        for h in handles {
            results.push(h.join().unwrap_or(Err(ZeroOneError::WorkerFailed)));
        }
        for r in results {
            match r {
                Ok(list) => {
                    for (i, k) in list {
                        if let Some(slot) = kc.get_mut(i) {
                            *slot = Some(k);
                        }
                    }
                }
                Err(e) => {
                    // Cancellation takes precedence over secondary errors.
                    if first_err.is_none() || e == ZeroOneError::Cancelled {
                        first_err = Some(e);
                    }
                }
            }
        }
    });
    if let Some(e) = first_err {
        return Err(e);
    }
    kc.into_iter()
        .map(|k| k.ok_or(ZeroOneError::WorkerFailed))
        .collect()
}

/// Gottwald–Melbourne 0-1 test: K = median over c of K_c, where
/// K_c = corr(n, M_c(n)), n = 1..=n_cut, M_c(n) = (1/(L−n)) Σ_j |z(j+n) − z(j)|²,
/// z(n) = Σ_{j=1}^{n} φ_j e^{ijc}, φ = standardised `series` (paper Eqs. 3–7).
///
/// The c_count values of c are drawn first from `StdRng::seed_from_u64(cfg.seed)`
/// uniformly in the open `cfg.c_range`, then distributed over `cfg.threads` threads
/// (0 = available parallelism) via an atomic counter, so the result is bit-identical
/// for a given seed regardless of the thread count. `cancel()` is polled by the
/// calling thread between c values; if it returns true, `Err(Cancelled)` is returned.
///
/// Requirements: n_cut ≥ 2, c_count ≥ 1, L ≥ 2·n_cut (so every M_c(n) averages at
/// least n_cut displacements), finite samples. A constant series gives
/// `Err(ConstantSeries)` (report as regular). Warnings are issued for
/// L < 10·n_cut or L < 5000, K in [0.2, 0.7], and suspected oversampling:
/// (max φ − min φ)/mean|Δφ| > 30, or |median K_c(c < mid) − median K_c(c ≥ mid)| > 0.5.
pub fn zero_one_test(
    series: &[f64],
    cfg: &ZeroOneConfig,
    cancel: &dyn Fn() -> bool,
) -> Result<ZeroOneResult, ZeroOneError> {
    run_test(series, cfg, cancel, false)
}

/// Fast variant of [`zero_one_test`] (about 2× faster at L = 50000, n_cut = 4000):
/// identical, except that each drawn c is rounded to the nearest grid frequency
/// c_m = 2πm/N (N = FFT length ≥ L + n_cut, see [`MsdWorkspace::fft_len`]; spacing
/// 2π/N ≈ 1.2e-4 at N = 54000, kept inside the open c range). Then
/// S_k = |FFT(z)_k|² = |Φ_{k−m} − Φ_{−m} e^{−2πikL/N}|²/(4 sin²(πk/N)) follows from one
/// FFT Φ of φ per series (see [`GridSpectra`]), so no walk or forward FFT is needed per c.
/// `ZeroOneResult::c` holds the grid values actually used. The snapping shift (≤ π/N) is
/// far below the width ~2π/n_cut of the resonances in c, so K is statistically unchanged,
/// but it is not bit-identical to [`zero_one_test`]. M_c is not detrended on this path,
/// so M_c(n) at small n loses a few more digits near resonances (irrelevant for K_c).
/// K'_c (`k_loglog`) is still computed at exactly c = 0.7.
pub fn zero_one_test_fast(
    series: &[f64],
    cfg: &ZeroOneConfig,
    cancel: &dyn Fn() -> bool,
) -> Result<ZeroOneResult, ZeroOneError> {
    run_test(series, cfg, cancel, true)
}

fn run_test(
    series: &[f64],
    cfg: &ZeroOneConfig,
    cancel: &dyn Fn() -> bool,
    on_grid: bool,
) -> Result<ZeroOneResult, ZeroOneError> {
    let n_cut = cfg.n_cut;
    if n_cut < 2 {
        return Err(ZeroOneError::InvalidNCut { n_cut });
    }
    if cfg.c_count == 0 {
        return Err(ZeroOneError::InvalidCCount);
    }
    let l = series.len();
    let required = n_cut.saturating_mul(MIN_LEN_PER_NCUT);
    if l < required {
        return Err(ZeroOneError::TooShort {
            len: l,
            n_cut,
            required,
        });
    }
    if cancel() {
        return Err(ZeroOneError::Cancelled);
    }
    let phi = standardize(series)?;
    let mut cs = draw_c_values(cfg.c_range, cfg.c_count, cfg.seed);
    let threads = if cfg.threads == 0 {
        default_threads()
    } else {
        cfg.threads
    }
    .clamp(1, cs.len());

    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let mut ws = MsdWorkspace::new(l, n_cut)?;
    let kc = if on_grid {
        let spectra = ws.grid_spectra(&phi)?;
        let (lo, hi) = cfg.c_range.bounds();
        let m: Vec<usize> = cs.iter().map(|&c| snap_index(&ws, c, lo, hi)).collect();
        for (c, &mi) in cs.iter_mut().zip(&m) {
            *c = ws.grid_c(mi);
        }
        let job = Job {
            phi: &phi,
            cs: &cs,
            mode: Mode::Grid {
                spectra: &spectra,
                m: &m,
            },
            statistic: cfg.statistic,
            next: &next,
            stop: &stop,
        };
        compute_kc(&job, threads, &ws, cancel)?
    } else {
        let job = Job {
            phi: &phi,
            cs: &cs,
            mode: Mode::Exact,
            statistic: cfg.statistic,
            next: &next,
            stop: &stop,
        };
        compute_kc(&job, threads, &ws, cancel)?
    };
    if cancel() {
        return Err(ZeroOneError::Cancelled);
    }

    let mut m = Vec::with_capacity(n_cut);
    ws.compute(&phi, LOGLOG_C, &mut m)?;
    let k_loglog = growth_rate_loglog(&m, n_cut);

    let mut sorted = kc.clone();
    sorted.sort_by(f64::total_cmp);
    let summary = [
        quantile_sorted(&sorted, 0.0),
        quantile_sorted(&sorted, 0.25),
        quantile_sorted(&sorted, 0.5),
        quantile_sorted(&sorted, 0.75),
        quantile_sorted(&sorted, 1.0),
    ];
    let k = summary[2];
    let warnings = collect_warnings(&phi, &cs, &kc, k, cfg);
    Ok(ZeroOneResult {
        k,
        c: cs,
        kc,
        summary,
        k_loglog,
        warnings,
    })
}

/// Nearest grid index to c whose frequency 2πm/N lies strictly inside (lo, hi).
fn snap_index(ws: &MsdWorkspace, c: f64, lo: f64, hi: f64) -> usize {
    let mut m = ws.grid_index(c);
    let n = ws.fft_len();
    while m + 1 < n && ws.grid_c(m) <= lo {
        m += 1;
    }
    while m > 1 && ws.grid_c(m) >= hi {
        m -= 1;
    }
    m
}

fn collect_warnings(
    phi: &[f64],
    cs: &[f64],
    kc: &[f64],
    k: f64,
    cfg: &ZeroOneConfig,
) -> Vec<String> {
    let mut warnings = Vec::new();
    let l = phi.len();

    let ratio = smoothness_ratio(phi);
    if ratio > OVERSAMPLING_RATIO_THRESHOLD {
        warnings.push(format!(
            "The series looks oversampled: its range is {ratio:.0} times the mean step between \
             consecutive samples (threshold {OVERSAMPLING_RATIO_THRESHOLD:.0}; a sine with P \
             samples per period gives about P/2). The 0-1 test then tends to report K near 0 \
             even for chaos. Sample more coarsely (e.g. once per forcing period, or every few \
             characteristic times) and rerun."
        ));
    }
    let (lo, hi) = cfg.c_range.bounds();
    let mid = 0.5 * (lo + hi);
    let below: Vec<f64> = cs
        .iter()
        .zip(kc)
        .filter(|(c, _)| **c < mid)
        .map(|(_, k)| *k)
        .collect();
    let above: Vec<f64> = cs
        .iter()
        .zip(kc)
        .filter(|(c, _)| **c >= mid)
        .map(|(_, k)| *k)
        .collect();
    if below.len() >= 3 && above.len() >= 3 {
        let (kb, ka) = (median(&below), median(&above));
        if (kb - ka).abs() > C_SPLIT_THRESHOLD {
            warnings.push(format!(
                "K depends strongly on c: median K_c is {kb:.2} for c < {mid:.3} but {ka:.2} for \
                 c >= {mid:.3}. This usually means the series is oversampled (its power is \
                 concentrated at low frequencies); sample more coarsely and rerun."
            ));
        }
    }
    if l < RECOMMENDED_LEN_PER_NCUT * cfg.n_cut || l < MIN_TRUSTWORTHY_LEN {
        warnings.push(format!(
            "The series ({l} samples) is too short for a trustworthy answer: Gottwald and \
             Melbourne recommend n_cut about L/10 (here n_cut = {}, L/n_cut = {:.1}) and at \
             least {MIN_TRUSTWORTHY_LEN} samples. Use a longer series.",
            cfg.n_cut,
            l as f64 / cfg.n_cut as f64
        ));
    }
    let (a, b) = AMBIGUOUS_BAND;
    if (a..=b).contains(&k) {
        warnings.push(format!(
            "K = {k:.3} lies in the ambiguous band {a}-{b}: neither clearly regular (K near 0) \
             nor clearly chaotic (K near 1). Possible causes: a transient not removed, weak or \
             intermittent chaos, too short a series, or oversampling."
        ));
    }
    warnings
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random_series(len: usize, seed: u64) -> Vec<f64> {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        (0..len).map(|_| rng.random_range(-1.0..1.0)).collect()
    }

    fn logistic(len: usize, x0: f64) -> Vec<f64> {
        let mut x = x0;
        // discard a transient
        for _ in 0..1000 {
            x = 3.97 * x * (1.0 - x);
        }
        (0..len)
            .map(|_| {
                x = 3.97 * x * (1.0 - x);
                x
            })
            .collect()
    }

    fn max_rel_err(a: &[f64], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs() / y.abs().max(1e-300))
            .fold(0.0, f64::max)
    }

    fn cfg(n_cut: usize, range: CRange, threads: usize, seed: u64) -> ZeroOneConfig {
        ZeroOneConfig {
            n_cut,
            c_count: 100,
            c_range: range,
            seed,
            statistic: Statistic::Mc,
            threads,
        }
    }

    fn never() -> bool {
        false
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
    fn grid_path_matches_direct_sum() {
        for (s, &len) in [600usize, 1331, 3001, 7919].iter().enumerate() {
            let phi = standardize(&random_series(len, 40 + s as u64)).unwrap();
            let n_cut = len / 5;
            let mut ws = MsdWorkspace::new(len, n_cut).unwrap();
            let spectra = ws.grid_spectra(&phi).unwrap();
            let mut out = Vec::new();
            for c in [0.05, 0.7, 1.3, 2.2, 3.1] {
                let m = ws.grid_index(c);
                let cm = ws.grid_c(m);
                assert!((cm - c).abs() <= std::f64::consts::PI / ws.fft_len() as f64 + 1e-15);
                ws.compute_on_grid(&spectra, &phi, m, Statistic::Mc, &mut out)
                    .unwrap();
                let direct = mean_square_displacement_direct(&phi, cm, n_cut);
                let err = max_rel_err(&out, &direct);
                assert!(err < 1e-9, "len {len} c {cm}: rel err {err}");
            }
        }
    }

    #[test]
    fn fast_test_agrees_with_exact_test() {
        let chaotic = logistic(20000, 0.3);
        let periodic: Vec<f64> = (1..=20000).map(|j| (0.3 * j as f64).sin()).collect();
        for series in [&chaotic, &periodic] {
            for range in [CRange::Paper, CRange::Gm2009] {
                let c = cfg(2000, range, 2, 5);
                let exact = zero_one_test(series, &c, &never).unwrap();
                let fast = zero_one_test_fast(series, &c, &never).unwrap();
                let (lo, hi) = range.bounds();
                assert!(fast.c.iter().all(|&x| x > lo && x < hi));
                let max_shift = fast
                    .c
                    .iter()
                    .zip(&exact.c)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                assert!(max_shift < 2e-4, "shift {max_shift}");
                assert!((fast.k - exact.k).abs() < 0.02, "{} vs {}", fast.k, exact.k);
                assert_eq!(fast.k_loglog.to_bits(), exact.k_loglog.to_bits());
                let again = zero_one_test_fast(series, &cfg(2000, range, 1, 5), &never).unwrap();
                assert_eq!(again.kc, fast.kc);
            }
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
                let spectra = ws.grid_spectra(&phi).unwrap();
                let mut out = Vec::new();
                for c in [0.4, 1.9, 2.8] {
                    ws.compute(&phi, c, &mut out).unwrap();
                    let direct = mean_square_displacement_direct(&phi, c, n_cut);
                    let err = max_rel_err(&out, &direct);
                    assert!(err < 1e-9, "exact len {len} n_cut {n_cut}: {err}");
                    let m = ws.grid_index(c);
                    ws.compute_on_grid(&spectra, &phi, m, Statistic::Mc, &mut out)
                        .unwrap();
                    let direct = mean_square_displacement_direct(&phi, ws.grid_c(m), n_cut);
                    let err = max_rel_err(&out, &direct);
                    assert!(err < 1e-9, "grid len {len} n_cut {n_cut}: {err}");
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

    #[test]
    fn dc_equals_mc_for_zero_mean_and_removes_mean_term_otherwise() {
        let len = 4000;
        let n_cut = 400;
        let phi = standardize(&random_series(len, 77)).unwrap();
        for c in [0.5, 1.7, 2.9] {
            let m = mean_square_displacement(&phi, c, n_cut);
            let d = modified_msd(&phi, c, n_cut);
            assert!(max_rel_err(&d, &m) < 1e-12, "zero mean: D_c != M_c");

            // Non-centred, not standardised: φ' = φ + μ.
            let mu = 3.0;
            let shifted: Vec<f64> = phi.iter().map(|x| x + mu).collect();
            let m_s = mean_square_displacement(&shifted, c, n_cut);
            let d_s = modified_msd(&shifted, c, n_cut);
            let mean_s = shifted.iter().sum::<f64>() / len as f64;
            // Documented identity D_c = M_c − (mean φ')² (1 − cos nc)/(1 − cos c).
            let mut max_osc: f64 = 0.0;
            for n in 1..=n_cut {
                let osc = mean_s * mean_s * (1.0 - (n as f64 * c).cos()) / (1.0 - c.cos());
                max_osc = max_osc.max(osc);
                let diff = m_s[n - 1] - d_s[n - 1];
                assert!(
                    (diff - osc).abs() <= 1e-8 * m_s[n - 1].abs().max(1.0),
                    "n {n} c {c}"
                );
            }
            assert!(max_osc > 1.0, "the oscillating term must be visible");
            // M_c of the shifted series is far from that of the centred one,
            // D_c is much closer (the remaining difference is the cross term).
            let dev = |a: &[f64]| {
                a.iter()
                    .zip(&m)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max)
            };
            assert!(
                dev(&d_s) < 0.5 * dev(&m_s),
                "c {c}: D_c should be closer to centred M_c than M_c is"
            );
        }
    }

    #[test]
    fn periodic_signal_is_regular() {
        let series: Vec<f64> = (1..=20000)
            .map(|j| {
                let t = j as f64;
                (0.3 * t).sin() + 0.2 * (0.6 * t).sin() + 0.1 * (0.9 * t + 0.4).cos()
            })
            .collect();
        for range in [CRange::Paper, CRange::Gm2009] {
            let r = zero_one_test(&series, &cfg(2000, range, 2, 1), &never).unwrap();
            assert!(r.k < 0.1, "periodic, {range}: K = {}", r.k);
            assert!(r.kc.iter().all(|k| (-1.0..=1.0).contains(k)));
        }
    }

    #[test]
    fn quasi_periodic_signal_is_regular() {
        let w2 = 0.3 * std::f64::consts::SQRT_2;
        let series: Vec<f64> = (1..=20000)
            .map(|j| (0.3 * j as f64).sin() + (w2 * j as f64).sin())
            .collect();
        for range in [CRange::Paper, CRange::Gm2009] {
            let r = zero_one_test(&series, &cfg(2000, range, 2, 1), &never).unwrap();
            assert!(r.k < 0.1, "quasi-periodic, {range}: K = {}", r.k);
        }
    }

    #[test]
    fn logistic_map_is_chaotic_and_reproducible() {
        let series = logistic(20000, 0.3);
        let base = zero_one_test(&series, &cfg(2000, CRange::Paper, 2, 1), &never).unwrap();
        assert!(base.k > 0.9, "logistic K = {}", base.k);
        assert!(base.kc.iter().all(|k| (-1.0..=1.0).contains(k)));
        assert!(base.summary.windows(2).all(|w| w[0] <= w[1]));
        assert_eq!(base.c.len(), 100);
        // Same seed ⇒ bit-identical, for any thread count.
        for threads in [1, 2, 3] {
            let r = zero_one_test(&series, &cfg(2000, CRange::Paper, threads, 1), &never).unwrap();
            assert_eq!(r.k.to_bits(), base.k.to_bits(), "threads {threads}");
            assert!(
                r.kc.iter()
                    .zip(&base.kc)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
            assert!(
                r.c.iter()
                    .zip(&base.c)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
            assert_eq!(r.k_loglog.to_bits(), base.k_loglog.to_bits());
        }
        // Different seed ⇒ different c, still chaotic.
        let other = zero_one_test(&series, &cfg(2000, CRange::Gm2009, 2, 99), &never).unwrap();
        assert!(other.c != base.c);
        assert!(other.k > 0.9, "logistic (seed 99, gm2009) K = {}", other.k);
        let c_in_range = |r: &ZeroOneResult, range: CRange| {
            let (lo, hi) = range.bounds();
            r.c.iter().all(|&c| c > lo && c < hi)
        };
        assert!(c_in_range(&base, CRange::Paper));
        assert!(c_in_range(&other, CRange::Gm2009));
        // No length/oversampling warnings for this well-conditioned case.
        assert!(base.warnings.is_empty(), "{:?}", base.warnings);
    }

    #[test]
    fn correlation_k_extremes() {
        let linear: Vec<f64> = (1..=1000).map(|n| 3.0 + 2.5 * n as f64).collect();
        assert!((correlation_k(&linear) - 1.0).abs() < 1e-12);
        let falling: Vec<f64> = (1..=1000).map(|n| -(n as f64)).collect();
        assert!((correlation_k(&falling) + 1.0).abs() < 1e-12);
        assert_eq!(correlation_k(&[4.2; 500]), 0.0);
        assert_eq!(correlation_k(&[1.0]), 0.0);
        // Random M: stays within [−1, 1].
        for s in 0..20 {
            let m = random_series(200, s);
            let k = correlation_k(&m);
            assert!((-1.0..=1.0).contains(&k));
        }
    }

    #[test]
    fn growth_rate_loglog_depends_on_scale() {
        let m: Vec<f64> = (1..=1000).map(|n| n as f64).collect();
        assert!((growth_rate_loglog(&m, 1000) - 1.0).abs() < 1e-12);
        let scaled: Vec<f64> = m.iter().map(|v| 4.0 * v).collect();
        let k = growth_rate_loglog(&scaled, 1000);
        assert!((k - (1.0 + 4.0_f64.ln() / 1000.0_f64.ln())).abs() < 1e-12);
        assert!(growth_rate_loglog(&m, 1).is_nan());
        assert!(growth_rate_loglog(&m, 1001).is_nan());
    }

    #[test]
    fn standardize_centres_small_fluctuations() {
        let raw: Vec<f64> = random_series(10000, 5)
            .iter()
            .map(|x| 1.0 + 1e-4 * x)
            .collect();
        let phi = standardize(&raw).unwrap();
        let n = phi.len() as f64;
        let mean = phi.iter().sum::<f64>() / n;
        let var = phi.iter().map(|x| x * x).sum::<f64>() / n;
        assert!(mean.abs() < 1e-10, "mean {mean}");
        assert!((var - 1.0).abs() < 1e-10, "var {var}");
        assert!(matches!(
            standardize(&[1.0; 100]),
            Err(ZeroOneError::ConstantSeries { .. })
        ));
        // Fluctuations at rounding level are constant too.
        let tiny: Vec<f64> = (0..100)
            .map(|j| 1.0 + if j % 2 == 0 { 0.0 } else { f64::EPSILON })
            .collect();
        assert!(matches!(
            standardize(&tiny),
            Err(ZeroOneError::ConstantSeries { .. })
        ));
        assert!(matches!(
            standardize(&[1.0, f64::NAN, 2.0]),
            Err(ZeroOneError::NonFinite { index: 1, .. })
        ));
        assert_eq!(standardize(&[]), Err(ZeroOneError::EmptySeries));
    }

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

    #[test]
    fn oversampled_signal_warns() {
        // Smooth quasi-periodic signal with ~400 samples per period.
        let series: Vec<f64> = (0..20000)
            .map(|j| {
                let t = j as f64 * 0.015;
                t.sin() + 0.5 * (1.7 * t).sin()
            })
            .collect();
        let r = zero_one_test(&series, &cfg(2000, CRange::Paper, 2, 1), &never).unwrap();
        assert!(
            r.warnings.iter().any(|w| w.contains("oversampled")),
            "{:?}",
            r.warnings
        );
        // The logistic map does not trigger it.
        assert!(smoothness_ratio(&standardize(&logistic(5000, 0.2)).unwrap()) < 10.0);
    }

    #[test]
    fn short_series_warns_and_errors() {
        let series = logistic(3000, 0.4);
        let r = zero_one_test(&series, &cfg(1000, CRange::Paper, 2, 1), &never).unwrap();
        assert!(
            r.warnings.iter().any(|w| w.contains("too short")),
            "{:?}",
            r.warnings
        );
        assert!(matches!(
            zero_one_test(&series[..1999], &cfg(1000, CRange::Paper, 2, 1), &never),
            Err(ZeroOneError::TooShort { .. })
        ));
        let mut c = cfg(0, CRange::Paper, 2, 1);
        assert!(matches!(
            zero_one_test(&series, &c, &never),
            Err(ZeroOneError::InvalidNCut { .. })
        ));
        c.n_cut = 100;
        c.c_count = 0;
        assert_eq!(
            zero_one_test(&series, &c, &never),
            Err(ZeroOneError::InvalidCCount)
        );
        let mut bad = series.clone();
        bad[17] = f64::INFINITY;
        assert!(matches!(
            zero_one_test(&bad, &cfg(100, CRange::Paper, 2, 1), &never),
            Err(ZeroOneError::NonFinite { index: 17, .. })
        ));
        assert!(matches!(
            zero_one_test(&[2.0; 3000], &cfg(100, CRange::Paper, 2, 1), &never),
            Err(ZeroOneError::ConstantSeries { .. })
        ));
    }

    #[test]
    fn cancel_is_honoured() {
        let series = logistic(6000, 0.1);
        let calls = std::cell::Cell::new(0);
        let cancel = || {
            calls.set(calls.get() + 1);
            calls.get() > 3
        };
        let r = zero_one_test(&series, &cfg(500, CRange::Paper, 2, 1), &cancel);
        assert_eq!(r, Err(ZeroOneError::Cancelled));
        let r = zero_one_test(&series, &cfg(500, CRange::Paper, 2, 1), &|| true);
        assert_eq!(r, Err(ZeroOneError::Cancelled));
    }

    #[test]
    fn names_round_trip() {
        for r in [CRange::Paper, CRange::Gm2009] {
            assert_eq!(r.to_string().parse::<CRange>(), Ok(r));
        }
        for s in [Statistic::Mc, Statistic::Dc] {
            assert_eq!(s.to_string().parse::<Statistic>(), Ok(s));
        }
        assert!("bogus".parse::<CRange>().is_err());
        assert!("bogus".parse::<Statistic>().is_err());
        let (lo, hi) = CRange::Gm2009.bounds();
        assert!((lo - std::f64::consts::PI / 5.0).abs() < 1e-15 && hi > lo);
    }

    #[test]
    #[ignore]
    fn bench_fft_vs_direct_printout() {
        use std::time::Instant;
        let len = 50000;
        let n_cut = 4000;
        let series = logistic(len, 0.3);
        let phi = standardize(&series).unwrap();
        let mut ws = MsdWorkspace::new(len, n_cut).unwrap();
        let mut out = Vec::new();
        ws.compute(&phi, 1.1, &mut out).unwrap(); // warm-up
        let reps = 50;
        let t = Instant::now();
        for _ in 0..reps {
            ws.compute(&phi, 1.1, &mut out).unwrap();
        }
        let fft_t = t.elapsed().as_secs_f64() / reps as f64;
        let t = Instant::now();
        let direct = mean_square_displacement_direct(&phi, 1.1, n_cut);
        let direct_t = t.elapsed().as_secs_f64();
        println!("fft length {}", ws.fft_len());
        println!(
            "one c: FFT {:.3} ms, direct {:.1} ms, ratio {:.0}x, max rel err {:.2e}",
            fft_t * 1e3,
            direct_t * 1e3,
            direct_t / fft_t,
            max_rel_err(&out, &direct)
        );
        let spectra = ws.grid_spectra(&phi).unwrap();
        let m = ws.grid_index(1.1);
        let t = Instant::now();
        for _ in 0..reps {
            ws.compute_on_grid(&spectra, &phi, m, Statistic::Mc, &mut out)
                .unwrap();
        }
        println!(
            "one c on the grid: {:.3} ms",
            t.elapsed().as_secs_f64() * 1e3 / reps as f64
        );
        type TestFn =
            fn(&[f64], &ZeroOneConfig, &dyn Fn() -> bool) -> Result<ZeroOneResult, ZeroOneError>;
        let variants: [(&str, TestFn); 2] = [
            ("zero_one_test", zero_one_test),
            ("zero_one_test_fast", zero_one_test_fast),
        ];
        for (name, f) in variants {
            for threads in [1, 2] {
                let c = ZeroOneConfig {
                    n_cut,
                    c_count: 100,
                    threads,
                    ..ZeroOneConfig::default()
                };
                let _ = f(&series, &c, &never).unwrap();
                let reps = 5;
                let t = Instant::now();
                let mut k = 0.0;
                for _ in 0..reps {
                    k = f(&series, &c, &never).unwrap().k;
                }
                println!(
                    "{name}: 100 c, L {len}, n_cut {n_cut}, {threads} thread(s): {:.1} ms, K = {k:.4}",
                    t.elapsed().as_secs_f64() * 1e3 / reps as f64
                );
            }
        }
    }
}
