//! When the answer of the 0-1 test is not to be trusted: oversampled or short series and
//! ambiguous K, with the thresholds that decide it.

use super::ZeroOneConfig;
use super::statistic::median;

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

/// Plain-English warnings about the reliability of a result: oversampling (by the smoothness
/// ratio and by a split of K_c between low and high c), a short series, an ambiguous K.
pub(super) fn collect_warnings(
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
    use crate::analysis::zero_one::standardize;
    use crate::analysis::zero_one::tests::{cfg, logistic, never};
    use crate::analysis::zero_one::{CRange, zero_one_test};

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
}
