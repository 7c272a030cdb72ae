//! The layer clock of [`Dopri5`]: a contact's boundary layers, where the force ∝ d^γ is not
//! smooth in t, are stepped in ρ = d^(1/q) (d the depth beyond the switching surface), in which
//! the motion is analytic ([`System::layer_rhs`]); see [`Layer`].

use super::Dopri5;
use crate::integrate::error::finite_and_bounded;
use crate::integrate::{IntegrationError, MAX_TRIALS_PER_STEP, StepOutcome};
use crate::model::System;

/// A contact's boundary layer stepped on the system's layer clock ρ = d^(1/q), d the depth
/// beyond the switching surface (see [`System::layer_rhs`]).
///
/// Next to the surface a contact force ∝ d^γ (γ < 1) is not smooth in t: the increment of a
/// step from the surface holds a term ∝ h^(1+γ), error estimates are unreliable, and a stepper in
/// t grades its steps geometrically towards the surface on both sides of every contact. In ρ the
/// motion is analytic (d^γ = ρ^(qγ) with qγ an integer) as long as the depth changes
/// monotonically, so the layer is crossed in a few full-order steps, and the exit lands on the
/// surface exactly (ρ = 0) with no root finding. t becomes a component of the state
/// (dt/dρ = qρ^(q−1)/ḋ). The clock starts where a step has landed on the surface going in, or
/// inside contact when the depth falls fast enough; it is left where the depth's motion turns
/// (ḋ² < [`LAYER_TURN`]·|d̈|·d with d̈ against ḋ), or if it cannot be stepped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Layer {
    /// The clock's exponent q.
    q: f64,
    /// ρ at the current point.
    rho: f64,
    /// +1 going in (ρ grows from 0), −1 coming out (ρ falls to 0).
    dir: f64,
    /// The next trial step |Δρ|.
    h: f64,
    /// Whether k[0] and kt[0] hold dy/dρ and dt/dρ at the current point.
    fsal: bool,
    /// The step size in t when the clock started (the first step in t after it).
    h_t: f64,
}

/// The clock is kept (or started, coming out) while the depth's turning point is far in ρ:
/// ḋ² ≥ LAYER_TURN·|d̈|·d, i.e. (ḋ²/2|d̈|, the depth left to a turn at constant d̈) ≥ 2d.
const LAYER_TURN: f64 = 4.0;

/// The clock starts at the surface only when the depth could grow to at least twice this before
/// its motion turns (ḋ²/2|d̈| ≥ 2·LAYER_MIN_DEPTH; not for a graze).
const LAYER_MIN_DEPTH: f64 = 1e-9;

/// A step on the clock coming out lands on the surface (ρ = 0) when it would leave less than this
/// fraction of the current depth: for large q the remaining ρ is worth (ρ + h)^q in depth and
/// next to nothing in t.
const LAYER_LAND_DEPTH: f64 = 1e-6;

impl<const N: usize> Dopri5<N> {
    /// Start the layer clock after an accepted step in t that ended as `outcome`, when the system
    /// has one and the state is at the start of a boundary layer: on the surface going in, or in
    /// contact with the depth falling and its turning point far behind (see [`Layer`]).
    #[inline]
    pub(super) fn start_clock<S: System<N>>(&mut self, sys: &S, outcome: StepOutcome) {
        if !self.clock || self.layer_blocked || self.side != Some(true) {
            return;
        }
        let Some(q) = sys.layer_exponent() else {
            return;
        };
        let Some([d, rd, rdd]) = sys.layer_coordinates(&self.y, &self.k[0]) else {
            return;
        };
        let h_t = self.h;
        let (rho, dir, h) = if outcome == StepOutcome::OnSurface {
            if !(rd > 0.0 && rd * rd >= LAYER_TURN * rdd.abs() * LAYER_MIN_DEPTH) {
                return;
            }
            // The clock step covering about the next step in t: Δt ≈ Δρ^q/ḋ.
            (0.0, 1.0, (rd * h_t).powf(1.0 / q))
        } else {
            if !(d > 0.0 && rd < 0.0 && rd * rd >= LAYER_TURN * rdd.abs() * d) {
                return;
            }
            let rho = d.powf(1.0 / q);
            let below = (d + rd * h_t).max(0.0).powf(1.0 / q);
            (rho, -1.0, (rho - below).max(1e-3 * rho))
        };
        if !(h.is_finite() && h > 0.0) {
            return;
        }
        self.layer = Some(Layer {
            q,
            rho,
            dir,
            h,
            fsal: false,
            h_t,
        });
    }

    /// Leave the layer clock for steps in t (of size `h_t`), blocking it for the rest of this
    /// contact when it `failed`.
    fn stop_clock(&mut self, h_t: f64, failed: bool) {
        self.layer = None;
        self.layer_blocked |= failed;
        self.fsal_valid = false;
        self.at_surface = false;
        if h_t.is_finite() && h_t > 0.0 {
            self.h = h_t;
        }
    }

    /// One accepted step on the layer clock (see [`Layer`]), ending no later than `t_limit`
    /// (exactly on it if it is reached) and exactly on the surface coming out.
    #[inline]
    pub(super) fn clock_step<S: System<N>>(
        &mut self,
        sys: &S,
        t_limit: f64,
    ) -> Result<StepOutcome, IntegrationError> {
        let Some(mut l) = self.layer else {
            return self.step(sys, t_limit);
        };
        if !l.fsal && !self.clock_first_stage(sys, &mut l) {
            self.stop_clock(l.h_t, true);
            return self.step(sys, t_limit);
        }
        let t_eps = 1e-14 * t_limit.abs().max(1.0);
        let mut aimed = false;
        // Whether a trial may land (end on ρ = 0): not after a landing was rejected. A landing
        // is the step −ρ whatever l.h is, so its retry must be a step of the shrunk size, or it
        // would repeat the rejected trial exactly.
        let mut may_land = true;
        let mut trials = 0u32;
        loop {
            trials += 1;
            if l.h < 1e-12 * l.rho.max(1e-3) || trials > MAX_TRIALS_PER_STEP {
                // The clock cannot be stepped here: go on in t.
                self.stop_clock(l.h_t, true);
                return self.step(sys, t_limit);
            }
            let mut h = l.dir * l.h;
            let landing = may_land
                && !aimed
                && l.dir < 0.0
                && (l.rho + 1.1 * h <= 0.0
                    || l.rho + h <= l.rho * LAYER_LAND_DEPTH.powf(1.0 / l.q));
            if landing {
                h = -l.rho;
            }
            let (err, valid) = self.trial::<S, true>(sys, h, l.rho);
            let finite = valid && err.is_finite() && finite_and_bounded(&self.y_new).is_ok();
            if !finite || err > 1.0 {
                // Rejected: the retry is smaller than the step just tried (not merely than l.h,
                // which a landing step does not use).
                self.stats.rejected += 1;
                l.h = if finite {
                    self.controller.reject(err, h.abs())
                } else {
                    0.25 * h.abs()
                };
                aimed = false;
                may_land &= !landing;
                continue;
            }
            self.build_dense(h);
            self.build_dense_t(h);
            if self.t_new > t_limit + t_eps {
                // Past the limit: retake the step to end on it (counted as a rejected trial).
                self.stats.rejected += 1;
                let theta = self.clock_fraction_at(t_limit, 0.5);
                l.h = h.abs() * theta;
                aimed = true;
                continue;
            }
            let at_limit = self.t_new >= t_limit - t_eps;
            let h_next = self.controller.accept(err, h.abs());
            let dt = self.keep_clock_step(if at_limit { t_limit } else { self.t_new });
            l.rho = if landing { 0.0 } else { l.rho + h };
            l.h = if aimed { h_next.max(h.abs()) } else { h_next };
            if landing {
                self.land_from_clock(sys, l.h_t.max(dt));
                return Ok(StepOutcome::OnSurface);
            }
            let outcome = if at_limit {
                StepOutcome::AtLimit
            } else {
                StepOutcome::Interior
            };
            if !self.clock_usable(sys, l.dir) {
                self.stop_clock(dt, false);
                return Ok(outcome);
            }
            self.layer = Some(l);
            return Ok(outcome);
        }
    }

    /// dy/dρ and dt/dρ at the clock's current point into k[0] and kt[0] (the first stage of the
    /// next step on the clock); false when the system cannot give them there.
    #[inline(always)]
    fn clock_first_stage<S: System<N>>(&mut self, sys: &S, l: &mut Layer) -> bool {
        match sys.layer_rhs(self.t, &self.y, l.rho, &mut self.k[0]) {
            Some(tau) if tau.is_finite() => {
                self.kt[0] = tau;
                self.stats.rhs_evals += 1;
                l.fsal = true;
                true
            }
            _ => false,
        }
    }

    /// Keep the accepted trial step on the clock, ending at time `t_end` (`t_new`, or t_limit
    /// when it ends there), and return the time it took.
    #[inline(always)]
    fn keep_clock_step(&mut self, t_end: f64) -> f64 {
        self.t_old = self.t;
        self.t = t_end;
        self.cont_t[1] += self.t - self.t_new;
        self.y = self.y_new;
        self.k[0] = self.k[6];
        self.kt[0] = self.kt[6];
        self.stats.accepted += 1;
        self.dense_on_clock = true;
        self.t - self.t_old
    }

    /// On the surface, coming out: free flight from here, with the next step in t of size `h_t`
    /// (the dense output ends where the state is moved to).
    #[inline(always)]
    fn land_from_clock<S: System<N>>(&mut self, sys: &S, h_t: f64) {
        let before = self.y;
        sys.to_free_side(&mut self.y);
        for i in 0..N {
            self.cont[1][i] += self.y[i] - before[i];
        }
        self.side = Some(false);
        self.stats.events += 1;
        self.stop_clock(h_t, false);
    }

    /// Whether the clock can go on from the current point (kt[0] ≠ 0): the depth still moves in
    /// the clock's direction and its turning point is far ahead (see [`LAYER_TURN`]).
    fn clock_usable<S: System<N>>(&self, sys: &S, dir: f64) -> bool {
        let tau = self.kt[0];
        let along = tau * dir;
        if along.is_nan() || along <= 0.0 {
            return false;
        }
        let dy: [f64; N] = std::array::from_fn(|i| self.k[0][i] / tau);
        let Some([d, rd, rdd]) = sys.layer_coordinates(&self.y, &dy) else {
            return false;
        };
        rd * dir > 0.0 && (rdd * rd >= 0.0 || rd * rd >= LAYER_TURN * rdd.abs() * d.max(0.0))
    }
}
