//! One trial step of the Dormand–Prince pair ([`tableau`](crate::integrate::tableau)): the six new
//! stages, the 5th-order solution and the embedded error estimate, in t or on the layer clock.

use super::Dopri5;
use crate::integrate::tableau::*;
use crate::model::System;

impl<const N: usize> Dopri5<N> {
    /// One trial step of size h from (t, y): fills the stages and `y_new`, returns the error norm.
    #[inline(always)]
    pub(super) fn attempt<S: System<N>>(&mut self, sys: &S, h: f64) -> f64 {
        self.trial::<S, false>(sys, h, 0.0).0
    }

    /// One trial step of the Dormand–Prince pair of size h: in t from (t, y) (`CLOCK` false),
    /// or, on the layer clock (`CLOCK` true), in ρ from (ρ, t, y) with t a component (h signed;
    /// kt holds dt/dρ at the stages, `t_new` the end's t). Fills the stages and `y_new`, and
    /// returns the error norm (of (y, t) on the clock) and whether every stage was valid: on the
    /// clock, dt/dρ of the step's sign (or 0 at ρ = 0); in t, always.
    #[inline(always)]
    pub(super) fn trial<S: System<N>, const CLOCK: bool>(
        &mut self,
        sys: &S,
        h: f64,
        rho: f64,
    ) -> (f64, bool) {
        let (t, y) = (self.t, &self.y);
        let k = &mut self.k;
        // dt/dρ at the stages, in a local the optimiser drops for steps in t.
        let mut kt = [0.0; 7];
        kt[0] = if CLOCK { self.kt[0] } else { 0.0 };
        let s = &mut self.stage;
        let sign = h.signum();
        let mut valid = true;
        // The stage derivative at fraction c of the step, at (t_s, y_s): f in t, (dy/dρ, dt/dρ)
        // on the clock.
        let mut eval = |c: f64, ts: f64, ys: &[f64; N], out: &mut [f64; N]| -> f64 {
            if !CLOCK {
                sys.rhs(t + c * h, ys, out);
                return 1.0;
            }
            let r = if c == 1.0 { rho + h } else { rho + c * h };
            let r = if r.abs() < 1e-300 || (sign < 0.0 && r < 0.0) {
                0.0
            } else {
                r
            };
            match sys.layer_rhs(ts, ys, r, out) {
                Some(tau) if tau.is_finite() && (tau * sign > 0.0 || (r == 0.0 && tau == 0.0)) => {
                    tau
                }
                _ => {
                    valid = false;
                    0.0
                }
            }
        };
        for i in 0..N {
            s[i] = y[i] + h * A21 * k[0][i];
        }
        let ts = t + h * A21 * kt[0];
        kt[1] = eval(C2, ts, s, &mut k[1]);
        for i in 0..N {
            s[i] = y[i] + h * (A31 * k[0][i] + A32 * k[1][i]);
        }
        let ts = t + h * (A31 * kt[0] + A32 * kt[1]);
        kt[2] = eval(C3, ts, s, &mut k[2]);
        for i in 0..N {
            s[i] = y[i] + h * (A41 * k[0][i] + A42 * k[1][i] + A43 * k[2][i]);
        }
        let ts = t + h * (A41 * kt[0] + A42 * kt[1] + A43 * kt[2]);
        kt[3] = eval(C4, ts, s, &mut k[3]);
        for i in 0..N {
            s[i] = y[i] + h * (A51 * k[0][i] + A52 * k[1][i] + A53 * k[2][i] + A54 * k[3][i]);
        }
        let ts = t + h * (A51 * kt[0] + A52 * kt[1] + A53 * kt[2] + A54 * kt[3]);
        kt[4] = eval(C5, ts, s, &mut k[4]);
        for i in 0..N {
            s[i] = y[i]
                + h * (A61 * k[0][i]
                    + A62 * k[1][i]
                    + A63 * k[2][i]
                    + A64 * k[3][i]
                    + A65 * k[4][i]);
        }
        let ts = t + h * (A61 * kt[0] + A62 * kt[1] + A63 * kt[2] + A64 * kt[3] + A65 * kt[4]);
        kt[5] = eval(1.0, ts, s, &mut k[5]);
        for i in 0..N {
            self.y_new[i] = y[i]
                + h * (A71 * k[0][i]
                    + A73 * k[2][i]
                    + A74 * k[3][i]
                    + A75 * k[4][i]
                    + A76 * k[5][i]);
        }
        self.t_new = if CLOCK {
            t + h * (A71 * kt[0] + A73 * kt[2] + A74 * kt[3] + A75 * kt[4] + A76 * kt[5])
        } else {
            t + h
        };
        kt[6] = eval(1.0, self.t_new, &self.y_new, &mut k[6]);
        self.stats.rhs_evals += 6;
        let err = self.trial_error::<CLOCK>(h, &kt);
        if !CLOCK {
            return (err, true);
        }
        self.kt = kt;
        (err, valid)
    }

    /// The error norm of the trial step of size h whose stages are in k (and, on the layer clock,
    /// dt/dρ at them in `kt`): the weighted RMS of e = h Σⱼ eⱼkⱼ, the 5th- minus the embedded
    /// 4th-order solution; on the clock, of (e, e_t) with t weighted like one more component.
    #[inline(always)]
    fn trial_error<const CLOCK: bool>(&self, h: f64, kt: &[f64; 7]) -> f64 {
        let (t, k) = (self.t, &self.k);
        let mut e = [0.0; N];
        for i in 0..N {
            e[i] = h
                * (E1 * k[0][i]
                    + E3 * k[2][i]
                    + E4 * k[3][i]
                    + E5 * k[4][i]
                    + E6 * k[5][i]
                    + E7 * k[6][i]);
        }
        let et = if CLOCK {
            h * (E1 * kt[0] + E3 * kt[2] + E4 * kt[3] + E5 * kt[4] + E6 * kt[5] + E7 * kt[6])
        } else {
            0.0
        };
        let err_y = self.weighted_rms(&e, &self.y, &self.y_new);
        if !CLOCK {
            return err_y;
        }
        let qt = et / (self.atol + self.rtol * t.abs().max(self.t_new.abs()));
        ((N as f64 * err_y * err_y + qt * qt) / (N as f64 + 1.0)).sqrt()
    }
}
