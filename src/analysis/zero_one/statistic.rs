//! The test itself: standardise the series, draw the random frequencies c, correlate each
//! M_c(n) with n (K_c), and take the median over c (paper Eqs. 3–7).

use rand::{RngExt, SeedableRng};
use rayon::prelude::*;

use super::msd::MsdWorkspace;
use super::warnings::collect_warnings;
use super::{CRange, LOGLOG_C, MIN_LEN_PER_NCUT, ZeroOneConfig, ZeroOneError, ZeroOneResult};
use crate::analysis::parallel;

/// A series whose standard deviation is at or below this fraction of |mean| is
/// treated as constant (fluctuations are at the level of rounding noise).
pub const CONSTANT_REL_TOL: f64 = 1e-14;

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

pub(super) fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    quantile_sorted(&v, 0.5)
}

/// Gottwald–Melbourne 0-1 test: K = median over c of K_c, where
/// K_c = corr(n, M_c(n)), n = 1..=n_cut, M_c(n) = (1/(L−n)) Σ_j |z(j+n) − z(j)|²,
/// z(n) = Σ_{j=1}^{n} φ_j e^{ijc}, φ = standardised `series` (paper Eqs. 3–7).
///
/// The c_count values of c are drawn first from `StdRng::seed_from_u64(cfg.seed)`
/// uniformly in the open `cfg.c_range`, then K_c is computed for each on `cfg.threads`
/// threads (0 = available parallelism) and collected in the order drawn, so the result is
/// bit-identical for a given seed regardless of the thread count. `cancel()` is polled
/// before each c (from any of the threads); once it returns true, `Err(Cancelled)` is
/// returned.
///
/// Requirements: n_cut ≥ 2, c_count ≥ 1, L ≥ 2·n_cut (so every M_c(n) averages at
/// least n_cut displacements), finite samples. A constant series gives
/// `Err(ConstantSeries)` (report as regular). Warnings are issued for
/// L < 10·n_cut or L < 5000, K in [0.2, 0.7], and suspected oversampling:
/// (max φ − min φ)/mean|Δφ| > 30, or |median K_c(c < mid) − median K_c(c ≥ mid)| > 0.5.
pub fn zero_one_test(
    series: &[f64],
    cfg: &ZeroOneConfig,
    cancel: &(dyn Fn() -> bool + Sync),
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
    let cs = draw_c_values(cfg.c_range, cfg.c_count, cfg.seed);
    let threads = if cfg.threads == 0 {
        parallel::default_threads()
    } else {
        cfg.threads
    }
    .clamp(1, cs.len());

    let mut ws = MsdWorkspace::new(l, n_cut)?;
    let kc = correlations(&phi, &cs, &ws, threads, cancel)?;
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

/// K_c = corr(n, M_c(n)) for every c of `cs`, in that order, on `threads` threads (each with
/// its own clone of `proto`). One thread, or a pool that cannot be started, computes them
/// on the calling thread. A panic in a pool thread is reported as `WorkerFailed`.
fn correlations(
    phi: &[f64],
    cs: &[f64],
    proto: &MsdWorkspace,
    threads: usize,
    cancel: &(dyn Fn() -> bool + Sync),
) -> Result<Vec<f64>, ZeroOneError> {
    let kc_at = |(ws, m): &mut (MsdWorkspace, Vec<f64>), c: &f64| {
        if cancel() {
            return Err(ZeroOneError::Cancelled);
        }
        ws.compute(phi, *c, m)?;
        Ok(correlation_k(m))
    };
    let workspace = || (proto.clone(), Vec::with_capacity(proto.n_cut()));
    let pool = match threads {
        1 => None,
        _ => parallel::pool(threads).ok(),
    };
    match pool {
        None => {
            let mut state = workspace();
            cs.iter().map(|c| kc_at(&mut state, c)).collect()
        }
        Some(pool) => std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            pool.install(|| cs.par_iter().map_init(workspace, kc_at).collect())
        }))
        .unwrap_or(Err(ZeroOneError::WorkerFailed)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::zero_one::tests::{cfg, logistic, never, random_series};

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
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let cancel = || calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed) >= 3;
        let r = zero_one_test(&series, &cfg(500, CRange::Paper, 2, 1), &cancel);
        assert_eq!(r, Err(ZeroOneError::Cancelled));
        let r = zero_one_test(&series, &cfg(500, CRange::Paper, 2, 1), &|| true);
        assert_eq!(r, Err(ZeroOneError::Cancelled));
    }
}
