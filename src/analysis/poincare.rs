//! Stroboscopic (Poincaré) sections of the forced rotor.
//!
//! The forcing has period T = 2π/ω, so the stroboscopic map P: y(t₀) ↦ y(t₀ + T) is the natural
//! Poincaré map. After a transient of N₁ periods we record (r, ṙ) at N₂ successive periods and
//! classify the section: period-k when the points repeat with period k (k ≤ [`MAX_PERIOD`]) within a
//! tolerance, "not periodic" otherwise (quasi-periodic or chaotic motion, or a transient that has not
//! died out).

use crate::model::{State, radius_and_rate};
use crate::simulate::{CancelToken, SimError, Simulation};

/// The longest period the classifier looks for.
pub const MAX_PERIOD: usize = 16;

/// Default classification tolerance on (r, ṙ) (non-dimensional, r ~ 1).
pub const DEFAULT_TOLERANCE: f64 = 1e-5;

/// The recorded stroboscopic points (r, ṙ) at t = t₀ + kT, k = 1..N₂.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PoincareSection {
    /// (r, ṙ) at successive periods.
    pub points: Vec<(f64, f64)>,
}

/// The character of a stroboscopic section.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Periodicity {
    /// The points repeat with period k (k distinct points).
    Period(usize),
    /// No period up to [`MAX_PERIOD`]: quasi-periodic, chaotic, or still in a transient.
    NotPeriodic,
    /// Too few points to tell.
    Unknown,
}

impl std::fmt::Display for Periodicity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Periodicity::Period(k) => write!(f, "period-{k}"),
            Periodicity::NotPeriodic => f.write_str("not periodic"),
            Periodicity::Unknown => f.write_str("unknown"),
        }
    }
}

impl PoincareSection {
    /// Run `sim` for `transient` periods, then record `periods` stroboscopic points.
    pub fn record(
        sim: &mut Simulation,
        transient: usize,
        periods: usize,
        cancel: &CancelToken,
    ) -> Result<Self, SimError> {
        sim.run_periods(transient, cancel)?;
        let points = sim.sample(periods, 1, cancel, |_, s: &State| radius_and_rate(s))?;
        Ok(PoincareSection { points })
    }

    /// The smallest k ≤ 16 such that every point equals the one k periods later within `tol`
    /// (max-norm on (r, ṙ), relative to 1 + |value|). At least two repetitions of the pattern
    /// (2k points) are required to call it period-k.
    pub fn classify(&self, tol: f64) -> Periodicity {
        let p = &self.points;
        if p.len() < 2 {
            return Periodicity::Unknown;
        }
        let close = |a: (f64, f64), b: (f64, f64)| {
            (a.0 - b.0).abs() <= tol * (1.0 + a.0.abs())
                && (a.1 - b.1).abs() <= tol * (1.0 + a.1.abs())
        };
        for k in 1..=MAX_PERIOD.min(p.len() / 2) {
            if (0..p.len() - k).all(|i| close(p[i], p[i + k])) {
                return Periodicity::Period(k);
            }
        }
        Periodicity::NotPeriodic
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn section(f: impl Fn(usize) -> f64, n: usize) -> PoincareSection {
        PoincareSection {
            points: (0..n).map(|i| (f(i), -f(i))).collect(),
        }
    }

    #[test]
    fn classifies_known_patterns() {
        assert_eq!(section(|_| 1.2, 50).classify(1e-6), Periodicity::Period(1));
        assert_eq!(
            section(|i| [1.0, 1.3][i % 2], 50).classify(1e-6),
            Periodicity::Period(2)
        );
        assert_eq!(
            section(|i| 1.0 + 0.01 * (i % 7) as f64, 60).classify(1e-6),
            Periodicity::Period(7)
        );
        assert_eq!(
            section(|i| 1.0 + 0.1 * (i as f64 * 2f64.sqrt()).sin(), 200).classify(1e-6),
            Periodicity::NotPeriodic
        );
        // Noise below the tolerance does not break a period.
        assert_eq!(
            section(|i| [1.0, 1.3][i % 2] + 1e-9 * (i as f64).sin(), 50).classify(1e-6),
            Periodicity::Period(2)
        );
        assert_eq!(section(|_| 1.0, 1).classify(1e-6), Periodicity::Unknown);
        // Period 17 is beyond the classifier's reach.
        assert_eq!(
            section(|i| 1.0 + 0.01 * (i % 17) as f64, 200).classify(1e-6),
            Periodicity::NotPeriodic
        );
    }
}
