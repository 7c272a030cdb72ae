//! Hairer's PI step-size controller: the next step size from the error norm of the last one.

use crate::fastmath::approx_powf;

/// Hairer's PI step-size controller for an error norm `err` of a step of size h
/// (`dopri5.f`, with β = 0.04):
///
/// ```text
/// accepted (err ≤ 1):  h_new = h / clamp(err^(0.2−0.75β) · err_old^(−β) / 0.9, 0.1, 5),
///                      at most h right after a rejection; err_old = max(err, 1e-4)
/// rejected (err > 1):  h_new = h / min(err^(0.2−0.75β) / 0.9, 5)
/// ```
///
/// i.e. `h_new = h · clamp(0.9 · err^(−0.17) · err_old^(0.04), 0.2, 10)` on acceptance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Controller {
    /// The error norm of the last accepted step (at least 1e-4).
    err_old: f64,
    /// Whether the last trial step was rejected.
    last_rejected: bool,
}

impl Controller {
    const SAFE: f64 = 0.9;
    const BETA: f64 = 0.04;
    const EXPO1: f64 = 0.2 - Self::BETA * 0.75;

    pub(super) fn new() -> Self {
        Controller {
            err_old: 1e-4,
            last_rejected: false,
        }
    }

    /// The next step size after accepting a step of size h with error norm err ≤ 1.
    #[inline(always)]
    pub(super) fn accept(&mut self, err: f64, h: f64) -> f64 {
        let mut fac = approx_powf(err, Self::EXPO1) / approx_powf(self.err_old, Self::BETA);
        fac = (1.0 / 10.0f64).max((1.0 / 0.2f64).min(fac / Self::SAFE));
        let mut h_new = h / fac;
        if self.last_rejected {
            h_new = h_new.min(h);
        }
        self.err_old = err.max(1e-4);
        self.last_rejected = false;
        h_new
    }

    /// The retry's step size after rejecting a step of size h with error norm err > 1.
    #[inline(always)]
    pub(super) fn reject(&mut self, err: f64, h: f64) -> f64 {
        self.last_rejected = true;
        h / (1.0 / 0.2f64).min(approx_powf(err, Self::EXPO1) / Self::SAFE)
    }

    /// Record a rejection whose retry size the caller chose (`h_new`, returned).
    #[inline(always)]
    pub(super) fn reject_to(&mut self, h_new: f64) -> f64 {
        self.last_rejected = true;
        h_new
    }
}
