//! Classical fixed-step Runge–Kutta 4 (y_new = y + h/6 (k₁ + 2k₂ + 2k₃ + k₄)) with cubic
//! Hermite dense output: the comparison stepper, without event handling.

use super::error::finite_and_bounded;
use super::{IntegrationError, Stats, StepOutcome};
use crate::model::System;

/// Classical Runge–Kutta 4 with a fixed step h (the last step before `t_limit` is shortened), with
/// cubic Hermite dense output from (y, f) at both ends of the step. No event handling: this is the
/// method whose erratic convergence on the contact model motivates [`Dopri5`](super::Dopri5).
#[derive(Clone, Debug)]
pub struct Rk4<const N: usize> {
    h: f64,
    pub(in crate::integrate) t: f64,
    pub(in crate::integrate) y: [f64; N],
    f: [f64; N],
    pub(in crate::integrate) t_old: f64,
    y_old: [f64; N],
    f_old: [f64; N],
    k: [[f64; N]; 3],
    stage: [f64; N],
    fsal_valid: bool,
    pub(in crate::integrate) stats: Stats,
}

impl<const N: usize> Rk4<N> {
    /// A stepper starting at (t0, y0) with step h.
    pub fn new(t0: f64, y0: [f64; N], h: f64) -> Self {
        Rk4 {
            h,
            t: t0,
            y: y0,
            f: [0.0; N],
            t_old: t0,
            y_old: y0,
            f_old: [0.0; N],
            k: [[0.0; N]; 3],
            stage: [0.0; N],
            fsal_valid: false,
            stats: Stats::default(),
        }
    }

    /// Change the step size.
    pub fn set_step(&mut self, h: f64) {
        self.h = h;
    }

    /// Restart from (t, y).
    pub fn reset(&mut self, t: f64, y: [f64; N]) {
        self.t = t;
        self.t_old = t;
        self.y = y;
        self.y_old = y;
        self.fsal_valid = false;
    }

    /// One step of size min(h, t_limit − t).
    pub fn step<S: System<N>>(
        &mut self,
        sys: &S,
        t_limit: f64,
    ) -> Result<StepOutcome, IntegrationError> {
        if !self.fsal_valid {
            sys.rhs(self.t, &self.y, &mut self.f);
            self.stats.rhs_evals += 1;
            self.fsal_valid = true;
        }
        let clipped = self.t + 1.01 * self.h >= t_limit;
        let h = if clipped { t_limit - self.t } else { self.h };
        if h <= 0.0 {
            self.t_old = self.t;
            self.y_old = self.y;
            self.f_old = self.f;
            return Ok(StepOutcome::AtLimit);
        }
        let (t, y) = (self.t, self.y);
        let [k2, k3, k4] = &mut self.k;
        let s = &mut self.stage;
        for i in 0..N {
            s[i] = y[i] + 0.5 * h * self.f[i];
        }
        sys.rhs(t + 0.5 * h, s, k2);
        for i in 0..N {
            s[i] = y[i] + 0.5 * h * k2[i];
        }
        sys.rhs(t + 0.5 * h, s, k3);
        for i in 0..N {
            s[i] = y[i] + h * k3[i];
        }
        sys.rhs(t + h, s, k4);
        let mut y_new = [0.0; N];
        for i in 0..N {
            y_new[i] = y[i] + h / 6.0 * (self.f[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        if let Err(nonfinite) = finite_and_bounded(&y_new) {
            let t = t + h;
            return Err(if nonfinite {
                IntegrationError::NonFinite { t }
            } else {
                IntegrationError::Diverged { t }
            });
        }
        self.t_old = t;
        self.y_old = y;
        self.f_old = self.f;
        self.t = if clipped { t_limit } else { t + h };
        self.y = y_new;
        sys.rhs(self.t, &self.y, &mut self.f);
        self.stats.rhs_evals += 4;
        self.stats.accepted += 1;
        Ok(if clipped {
            StepOutcome::AtLimit
        } else {
            StepOutcome::Interior
        })
    }

    /// Cubic Hermite interpolation on the last step.
    pub fn dense(&self, t: f64, out: &mut [f64; N]) {
        let h = self.t - self.t_old;
        if h <= 0.0 {
            *out = self.y;
            return;
        }
        let s = (t - self.t_old) / h;
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        for i in 0..N {
            out[i] = h00 * self.y_old[i]
                + h10 * h * self.f_old[i]
                + h01 * self.y[i]
                + h11 * h * self.f[i];
        }
    }
}
