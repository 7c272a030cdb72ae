//! Step-size control of [`Dopri5`]: the weighted RMS error norm
//!
//! ```text
//!     ‖e‖ = sqrt(meanᵢ (eᵢ / (atol + rtol·max(|y₀ᵢ|, |y₁ᵢ|)))²),
//! ```
//!
//! Hairer's initial step, and the judgement of a trial step by its error norm (tighter at the
//! switching surface, where the motion is not smooth), which asks the PI
//! [`Controller`](crate::integrate::controller::Controller) for the
//! retry's size or aims the retry at a crossing of the surface.

use super::Dopri5;
use super::events::Target;
use crate::integrate::IntegrationError;
use crate::integrate::error::finite_and_bounded;
use crate::model::System;

/// The error-estimate bound for steps that start or end on the switching surface (1 elsewhere).
const SURFACE_ERR: f64 = 0.001;

impl<const N: usize> Dopri5<N> {
    /// The weighted RMS norm ‖e‖ of `e` with the scales of a step from y0 to y1.
    #[inline]
    pub(super) fn weighted_rms(&self, e: &[f64; N], y0: &[f64; N], y1: &[f64; N]) -> f64 {
        let mut sum = 0.0;
        for i in 0..N {
            let sk = self.atol + self.rtol * y0[i].abs().max(y1[i].abs());
            let q = e[i] / sk;
            sum += q * q;
        }
        (sum / N as f64).sqrt()
    }

    /// Initial step size (Hairer's `hinit`).
    #[inline]
    pub(super) fn initial_step<S: System<N>>(&mut self, sys: &S) -> f64 {
        let zero = [0.0; N];
        let d0 = self.weighted_rms(&self.y, &zero, &self.y);
        let d1 = self.weighted_rms(&self.k[0], &zero, &self.y);
        let h0 = if d0 < 1e-10 || d1 < 1e-10 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        for i in 0..N {
            self.stage[i] = self.y[i] + h0 * self.k[0][i];
        }
        sys.rhs(self.t + h0, &self.stage, &mut self.k[1]);
        self.stats.rhs_evals += 1;
        let mut diff = [0.0; N];
        for i in 0..N {
            diff[i] = (self.k[1][i] - self.k[0][i]) / h0;
        }
        let d2 = self.weighted_rms(&diff, &zero, &self.y);
        let m = d1.max(d2);
        let h1 = if m <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / m).powf(0.2)
        };
        (100.0 * h0).min(h1)
    }

    /// Judge the trial step of size h towards `target` with error norm `err`: `None` to accept
    /// it, the retry's target to reject it, or the error when the solution is lost.
    #[inline]
    pub(super) fn judge<S: System<N>>(
        &mut self,
        sys: &S,
        h: f64,
        err: f64,
        target: &Target,
    ) -> Result<Option<Target>, IntegrationError> {
        let bounded = finite_and_bounded(&self.y_new);
        if !err.is_finite() || bounded == Err(true) {
            // A stage overflowed: retry much smaller, give up when the step is negligible.
            if h < 1e-10 * self.t.abs().max(1.0) {
                return Err(IntegrationError::NonFinite { t: self.t + h });
            }
            self.stats.rejected += 1;
            self.h = self.controller.reject_to(0.1 * h);
            return Ok(Some(Target::Natural));
        }
        if bounded == Err(false) && err <= 1.0 {
            return Err(IntegrationError::Diverged { t: self.t + h });
        }
        // At the switching surface the solution is not smooth (the contact force behaves like
        // τ^γ there), both embedded solutions err alike and their difference underestimates
        // the error of the step: a step that ends on or starts from the surface must meet a
        // thousand times tighter estimate. Its error then scales like a low power of h, so
        // the retry shrinks by the square root of the excess rather than its fifth root.
        let surface_step = self.at_surface || !matches!(target, Target::Natural | Target::Aimed(_));
        if surface_step && err > SURFACE_ERR {
            self.stats.rejected += 1;
            self.h = self
                .controller
                .reject_to(h * (0.9 * (SURFACE_ERR / err).sqrt()).clamp(0.05, 0.7));
            return Ok(Some(Target::Natural));
        }
        if err <= 1.0 {
            return Ok(None);
        }
        self.stats.rejected += 1;
        let shrunk = self.controller.reject(err, h);
        // A step that straddles the surface is rejected because of the kink it contains;
        // aim the retry at the crossing instead of merely shrinking it.
        let crossing = match self.side {
            Some(contact) if matches!(target, Target::Natural | Target::Aimed(_)) => {
                self.build_dense(h);
                self.find_crossing(sys, contact, 1e-3)
            }
            _ => None,
        };
        Ok(Some(match crossing {
            Some(theta)
                if theta < 0.95
                    && theta * h > shrunk.min(0.5 * h)
                    && theta * h > 1e-13 * self.t.abs().max(1.0) =>
            {
                Target::Estimated(theta * h)
            }
            _ => {
                self.h = shrunk;
                Target::Natural
            }
        }))
    }
}
