//! The adaptive Dormand–Prince 5(4) stepper ([`Dopri5`]): its state and the driver of one
//! accepted step. The step is assembled from
//!
//! * [`trial`]: one trial step of the pair (the stages of the tableau) and its error estimate;
//! * [`control`]: the error norm, the initial step and the judgement of a trial step (accept,
//!   retry smaller, or retry aimed at a crossing of the switching surface);
//! * [`events`]: the contact events — where the switching surface is crossed inside a step, the
//!   step aimed at it from the free side, and the retake that ends on it;
//! * [`dense`]: the dense output of the last step (in t, or on the layer clock);
//! * [`clock`]: the boundary layers of a contact, stepped on the system's layer clock.

mod clock;
mod control;
mod dense;
mod events;
mod trial;

use self::clock::Layer;
use self::events::Target;
use super::controller::Controller;
use super::{IntegrationError, MAX_TRIALS_PER_STEP, Stats, StepOutcome};
use crate::model::System;

/// Adaptive Dormand–Prince 5(4) with dense output and switching-surface location.
///
/// Local error control: a step is accepted when
/// `sqrt(mean_i (e_i / (atol + rtol·max(|y_i|, |y_i,new|)))²) ≤ 1`, with e the difference of the
/// embedded 5th- and 4th-order solutions. Step-size update: the PI [`Controller`].
#[derive(Clone, Debug)]
pub struct Dopri5<const N: usize> {
    rtol: f64,
    atol: f64,
    pub(in crate::integrate) t: f64,
    pub(in crate::integrate) y: [f64; N],
    t_old: f64,
    h: f64,
    controller: Controller,
    /// k[0] = f(t, y) (first same as last), k[1..7] the stages.
    k: [[f64; N]; 7],
    y_new: [f64; N],
    stage: [f64; N],
    /// Dense-output coefficients of the last accepted step.
    cont: [[f64; N]; 5],
    fsal_valid: bool,
    /// Which side of the switching surface the state is on (true: s > 0), once known.
    side: Option<bool>,
    /// Whether the state lies on the switching surface (the last step ended there).
    at_surface: bool,
    pub(in crate::integrate) stats: Stats,
    /// The boundary layer being stepped on the system's layer clock, if any.
    layer: Option<Layer>,
    /// Whether the layer clock may not be started before the next crossing of the surface (it
    /// failed in this contact).
    layer_blocked: bool,
    /// dt/dρ at the stages of a step on the layer clock (kt[0] at its start).
    kt: [f64; 7],
    /// The time at the end of a trial step on the layer clock.
    t_new: f64,
    /// Dense-output coefficients of t over the last accepted step on the layer clock.
    cont_t: [f64; 5],
    /// Whether the last accepted step was on the layer clock (its dense output is in ρ).
    dense_on_clock: bool,
    /// Whether boundary layers are stepped on the system's layer clock (see [`Layer`]).
    clock: bool,
}

impl<const N: usize> Dopri5<N> {
    /// A stepper starting at (t0, y0) with relative and absolute tolerances.
    pub fn new(t0: f64, y0: [f64; N], rtol: f64, atol: f64) -> Self {
        Dopri5 {
            rtol,
            atol,
            t: t0,
            y: y0,
            t_old: t0,
            h: 0.0,
            controller: Controller::new(),
            k: [[0.0; N]; 7],
            y_new: [0.0; N],
            stage: [0.0; N],
            cont: [[0.0; N]; 5],
            fsal_valid: false,
            side: None,
            at_surface: false,
            stats: Stats::default(),
            layer: None,
            layer_blocked: false,
            kt: [0.0; 7],
            t_new: t0,
            cont_t: [t0, 0.0, 0.0, 0.0, 0.0],
            dense_on_clock: false,
            clock: true,
        }
    }

    /// The same stepper stepping in t also through boundary layers (the reference the layer
    /// clock is checked against; the free flight is still aimed at the surface, see
    /// `Target::Aimed`).
    pub fn without_layer_clock(mut self) -> Self {
        self.clock = false;
        self
    }

    /// Restart from (t, y), e.g. after the system changed; the step-size estimate is kept.
    pub fn reset(&mut self, t: f64, y: [f64; N]) {
        self.t = t;
        self.t_old = t;
        self.y = y;
        self.fsal_valid = false;
        self.side = None;
        self.at_surface = false;
        self.controller = Controller::new();
        self.cont = [[0.0; N]; 5];
        self.cont[0] = y;
        self.layer = None;
        self.layer_blocked = false;
        self.dense_on_clock = false;
    }

    /// Current time.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// Current state.
    pub fn y(&self) -> &[f64; N] {
        &self.y
    }

    /// Start of the last accepted step (dense output is valid on [t_prev, t]).
    pub fn t_prev(&self) -> f64 {
        self.t_old
    }

    /// Work counters.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Shift the time origin: t ↦ t − dt (for periodic forcing integrated period by period).
    pub fn rebase(&mut self, dt: f64) {
        self.t -= dt;
        self.t_old -= dt;
        self.t_new -= dt;
        self.cont_t[0] -= dt;
    }

    /// Take one accepted step, ending no later than `t_limit` and on the switching surface if the
    /// solution reaches it, and say where it ended. Returns the error if the step cannot be taken.
    ///
    /// Each trial step is judged ([`Self::judge`]); a rejected one is retried at the size the
    /// judgement chose. An accepted one that crosses the surface is retaken to end on it
    /// ([`Self::locate`]); otherwise it is kept ([`Self::accept`]).
    pub fn step<S: System<N>>(
        &mut self,
        sys: &S,
        t_limit: f64,
    ) -> Result<StepOutcome, IntegrationError> {
        if self.layer.is_some() {
            return self.clock_step(sys, t_limit);
        }
        if !self.fsal_valid {
            sys.rhs(self.t, &self.y, &mut self.k[0]);
            self.stats.rhs_evals += 1;
            self.fsal_valid = true;
            self.side = sys.switching(&self.y).map(|s| s > 0.0);
            if self.h == 0.0 {
                self.h = self.initial_step(sys);
            }
        }
        let mut target = self.approach(sys, t_limit).unwrap_or(Target::Natural);
        let mut trials = 0u32;
        loop {
            trials += 1;
            if trials > MAX_TRIALS_PER_STEP {
                return Err(IntegrationError::TrialBudget { t: self.t });
            }
            let remaining = t_limit - self.t;
            let (h, clipped) = match target {
                Target::Located(he) | Target::Estimated(he) | Target::Aimed(he) => (he, false),
                Target::Natural if self.t + 1.01 * self.h >= t_limit => (remaining, true),
                Target::Natural => (self.h, false),
            };
            if h <= 1e-14 * self.t.abs().max(1.0) {
                if remaining <= 1e-14 * self.t.abs().max(1.0) && remaining >= 0.0 {
                    // At t_limit to within the resolution of t: land on it.
                    self.t_old = self.t;
                    self.t = t_limit;
                    self.cont = [[0.0; N]; 5];
                    self.cont[0] = self.y;
                    self.dense_on_clock = false;
                    return Ok(StepOutcome::AtLimit);
                }
                return Err(IntegrationError::StepSizeUnderflow { t: self.t, h });
            }
            let err = self.attempt(sys, h);
            if let Some(retry) = self.judge(sys, h, err, &target)? {
                target = retry;
                continue;
            }
            self.build_dense(h);
            match self.locate(sys, h, &target) {
                Err(located) => target = located,
                Ok(on_surface) => {
                    let end = if clipped { t_limit } else { self.t + h };
                    let outcome = self.accept(err, h, end, clipped, on_surface);
                    self.start_clock(sys, outcome);
                    return Ok(outcome);
                }
            }
        }
    }

    /// Keep the trial step of size h with error norm `err`, ending at `end` (t_limit when
    /// `clipped`), and choose the next step size.
    fn accept(
        &mut self,
        err: f64,
        h: f64,
        end: f64,
        clipped: bool,
        on_surface: bool,
    ) -> StepOutcome {
        let natural = self.h;
        let mut h_new = self.controller.accept(err, h);
        if clipped {
            h_new = h_new.max(natural);
        }
        self.at_surface = on_surface;
        self.dense_on_clock = false;
        if on_surface {
            self.layer_blocked = false;
        }
        self.h = h_new;
        self.t_old = self.t;
        self.t = end;
        self.y = self.y_new;
        self.k[0] = self.k[6];
        self.stats.accepted += 1;
        match (on_surface, clipped) {
            (true, _) => StepOutcome::OnSurface,
            (false, true) => StepOutcome::AtLimit,
            (false, false) => StepOutcome::Interior,
        }
    }
}
