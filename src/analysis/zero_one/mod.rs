//! Gottwald–Melbourne 0-1 test for chaos (Litak & Sawicki, section 3).
//!
//! Given a scalar observable r_j, j = 1..L, the test
//!
//! 1. standardises it, φ_j = (r_j − r̄)/σ_r (paper Eq. 3);
//! 2. for a random frequency c builds the translation variables
//!    p(n) = Σ_{j=1}^{n} φ_j cos(jc), q(n) = Σ_{j=1}^{n} φ_j sin(jc) (paper Eq. 4; [`walk`]);
//! 3. computes the mean square displacement
//!    M_c(n) = (1/(L−n)) Σ_{j=1}^{L−n} [(p(j+n)−p(j))² + (q(j+n)−q(j))²] ([`msd`]);
//! 4. measures its linear growth by the correlation coefficient
//!    K_c = cov(X, M)/sqrt(var X · var M), X = (1, 2, …, n_cut) (paper Eqs. 6–7);
//! 5. reports the median of K_c over many random c ([`statistic`]), with warnings when the answer
//!    is not to be trusted ([`warnings`]).
//!
//! K ≈ 0 indicates regular (periodic / quasi-periodic) dynamics, K ≈ 1 chaos.
//!
//! M_c(n) for all n ≤ n_cut is computed in O(L log L) with one FFT autocorrelation
//! ([`MsdWorkspace`]); the O(L·n_cut) direct sum is kept as a test oracle.
//!
//! The test uses M_c, not Gottwald–Melbourne's modified D_c(n) = M_c(n) − (mean φ)²
//! (1 − cos nc)/(1 − cos c): φ is centred in step 1, so the correction vanishes and D_c would
//! equal M_c.

use std::fmt;
use std::str::FromStr;

pub mod msd;
pub mod settings;
pub mod statistic;
pub mod walk;
pub mod warnings;

pub use crate::analysis::parallel::default_threads;
pub use msd::{MsdWorkspace, mean_square_displacement, mean_square_displacement_direct};
pub use settings::ZeroOneSettings;
pub use statistic::{
    CONSTANT_REL_TOL, correlation_k, draw_c_values, growth_rate_loglog, standardize, zero_one_test,
};
pub use walk::pq_walk;
pub use warnings::{
    AMBIGUOUS_BAND, C_SPLIT_THRESHOLD, MIN_TRUSTWORTHY_LEN, OVERSAMPLING_RATIO_THRESHOLD,
    RECOMMENDED_LEN_PER_NCUT, smoothness_ratio,
};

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
    /// Worker threads (0 = available parallelism). Does not affect the result.
    pub threads: usize,
}

impl Default for ZeroOneConfig {
    fn default() -> Self {
        Self {
            n_cut: 4000,
            c_count: 100,
            c_range: CRange::Paper,
            seed: 1,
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

/// The reading of K: "regular" below [`AMBIGUOUS_BAND`] (K near 0), "chaotic" above it (K near
/// 1), "ambiguous" within it (closed, as its warning), "undefined" for a K that is not finite.
pub fn verdict(k: f64) -> &'static str {
    let (low, high) = AMBIGUOUS_BAND;
    match k {
        k if !k.is_finite() => "undefined",
        k if k < low => "regular",
        k if k > high => "chaotic",
        _ => "ambiguous",
    }
}

/// What a constant series is reported with (no dynamics at all: regular by definition).
pub const CONSTANT_SERIES_WARNING: &str = "the series is constant: regular motion, K = 0";

impl ZeroOneResult {
    /// The answer for a constant series, for which the test itself is undefined (σ = 0):
    /// K = 0, no c, K'_c undefined (NaN), and [`CONSTANT_SERIES_WARNING`].
    pub fn of_constant_series() -> Self {
        ZeroOneResult {
            k: 0.0,
            c: Vec::new(),
            kc: Vec::new(),
            summary: [0.0; 5],
            k_loglog: f64::NAN,
            warnings: vec![CONSTANT_SERIES_WARNING.into()],
        }
    }
}

/// A test's outcome with [`ZeroOneError::ConstantSeries`] turned into its answer,
/// [`ZeroOneResult::of_constant_series`]; other errors pass through.
pub fn regular_if_constant(
    outcome: Result<ZeroOneResult, ZeroOneError>,
) -> Result<ZeroOneResult, ZeroOneError> {
    match outcome {
        Err(ZeroOneError::ConstantSeries { .. }) => Ok(ZeroOneResult::of_constant_series()),
        other => other,
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn the_verdict_reads_k_against_the_closed_ambiguous_band() {
        // The band is [0.2, 0.7], the same as the ambiguous-K warning's.
        assert_eq!(AMBIGUOUS_BAND, (0.2, 0.7));
        assert_eq!(verdict(0.0), "regular");
        assert_eq!(verdict(0.199), "regular");
        assert_eq!(verdict(0.2), "ambiguous");
        assert_eq!(verdict(0.7), "ambiguous");
        assert_eq!(verdict(0.701), "chaotic");
        assert_eq!(verdict(1.0), "chaotic");
        assert_eq!(verdict(f64::NAN), "undefined");
    }

    pub(crate) fn random_series(len: usize, seed: u64) -> Vec<f64> {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        (0..len).map(|_| rng.random_range(-1.0..1.0)).collect()
    }

    /// The logistic map x ↦ 3.97 x (1 − x) after a transient of 1000 iterations (chaotic).
    pub(crate) fn logistic(len: usize, x0: f64) -> Vec<f64> {
        let mut x = x0;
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

    pub(crate) fn cfg(n_cut: usize, range: CRange, threads: usize, seed: u64) -> ZeroOneConfig {
        ZeroOneConfig {
            n_cut,
            c_count: 100,
            c_range: range,
            seed,
            threads,
        }
    }

    pub(crate) fn never() -> bool {
        false
    }

    #[test]
    fn names_round_trip() {
        for r in [CRange::Paper, CRange::Gm2009] {
            assert_eq!(r.to_string().parse::<CRange>(), Ok(r));
        }
        assert!("bogus".parse::<CRange>().is_err());
        let (lo, hi) = CRange::Gm2009.bounds();
        assert!((lo - std::f64::consts::PI / 5.0).abs() < 1e-15 && hi > lo);
    }
}
