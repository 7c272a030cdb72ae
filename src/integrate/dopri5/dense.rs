//! The dense output of [`Dopri5`]'s last step: Hairer's interpolant
//! ([`dense_coefficients`], [`dense_value`]) of y, and on the layer clock of t, and the fraction
//! of the step at which it passes a given time.

use super::Dopri5;
use crate::integrate::tableau::{dense_coefficients, dense_value};

impl<const N: usize> Dopri5<N> {
    /// Dense-output coefficients of the trial step (y → y_new over h).
    #[inline(always)]
    pub(super) fn build_dense(&mut self, h: f64) {
        let k = &self.k;
        for i in 0..N {
            let c = dense_coefficients(self.y[i], self.y_new[i], h, |j| k[j][i]);
            for (row, v) in self.cont.iter_mut().zip(c) {
                row[i] = v;
            }
        }
    }

    /// The dense interpolant at fraction θ ∈ [0, 1] of the step held in `cont`.
    #[inline(always)]
    pub(super) fn interpolate(&self, theta: f64, out: &mut [f64; N]) {
        for i in 0..N {
            out[i] = self.interpolate_component(i, theta);
        }
    }

    /// Component i of the dense interpolant at fraction θ of the step held in `cont`.
    #[inline(always)]
    fn interpolate_component(&self, i: usize, theta: f64) -> f64 {
        let c = &self.cont;
        dense_value([c[0][i], c[1][i], c[2][i], c[3][i], c[4][i]], theta)
    }

    /// The first M components of the dense output at t ∈ [t_prev, t] of the last accepted step
    /// (M ≤ N): what a caller tracking a few components pays for those only.
    pub fn dense_prefix<const M: usize>(&self, t: f64) -> [f64; M] {
        const { assert!(M <= N, "dense_prefix: M > N") };
        let theta = self.dense_fraction(t);
        std::array::from_fn(|i| self.interpolate_component(i, theta))
    }

    /// Dense output at t ∈ [t_prev, t] of the last accepted step.
    pub fn dense(&self, t: f64, out: &mut [f64; N]) {
        let theta = self.dense_fraction(t);
        self.interpolate(theta, out);
    }

    /// The fraction θ of the last accepted step at which it passes time t: (t − t_prev)/h for a
    /// step in t, the root of the dense output of t for a step on the layer clock.
    fn dense_fraction(&self, t: f64) -> f64 {
        let h = self.t - self.t_old;
        if h.is_nan() || h <= 0.0 {
            return 1.0;
        }
        let linear = (t - self.t_old) / h;
        if self.dense_on_clock {
            self.clock_fraction_at(t, linear.clamp(0.0, 1.0))
        } else {
            linear
        }
    }

    /// dense output of t over the step held in `cont_t`, at fraction θ.
    #[inline(always)]
    fn interpolate_t(&self, theta: f64) -> f64 {
        dense_value(self.cont_t, theta)
    }

    /// The fraction θ ∈ [0, 1] of the clock step held in `cont_t` at which its dense output of t
    /// equals `target` (Illinois regula falsi from `guess`; t is monotone along the step).
    pub(super) fn clock_fraction_at(&self, target: f64, guess: f64) -> f64 {
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        let (mut f_lo, mut f_hi) = (
            self.interpolate_t(0.0) - target,
            self.interpolate_t(1.0) - target,
        );
        if f_lo >= 0.0 {
            return 0.0;
        }
        if f_hi <= 0.0 {
            return 1.0;
        }
        let mut m = guess.clamp(0.0, 1.0);
        let mut last = 0i8;
        for _ in 0..100 {
            if !(m > lo && m < hi) {
                m = 0.5 * (lo + hi);
            }
            let f = self.interpolate_t(m) - target;
            if f == 0.0 {
                return m;
            }
            if f > 0.0 {
                hi = m;
                f_hi = f;
                if last == 1 {
                    f_lo *= 0.5;
                }
                last = 1;
            } else {
                lo = m;
                f_lo = f;
                if last == -1 {
                    f_hi *= 0.5;
                }
                last = -1;
            }
            if hi - lo <= 1e-15 {
                break;
            }
            m = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
        }
        0.5 * (lo + hi)
    }

    /// Dense-output coefficients of t over the trial step of size h on the layer clock.
    #[inline(always)]
    pub(super) fn build_dense_t(&mut self, h: f64) {
        let kt = &self.kt;
        self.cont_t = dense_coefficients(self.t, self.t_new, h, |j| kt[j]);
    }
}
