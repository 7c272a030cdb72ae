//! The stepper as a run-time choice of the user: [`Method`] names it, [`Integrator`] holds
//! either one behind one interface.

use super::{Dopri5, IntegrationError, Rk4, Stats, StepOutcome};
use crate::model::System;

/// Which stepper to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Adaptive Dormand–Prince 5(4) with contact-event location (the default).
    Dopri5,
    /// Fixed-step classical Runge–Kutta 4 (for comparison; no event handling).
    Rk4,
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Method::Dopri5 => "dopri5",
            Method::Rk4 => "rk4",
        })
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "dopri5" => Ok(Method::Dopri5),
            "rk4" => Ok(Method::Rk4),
            _ => Err(format!("unknown method `{s}` (expected dopri5 or rk4)")),
        }
    }
}

/// Either stepper behind one interface (the method is a run-time choice of the user).
#[derive(Clone, Debug)]
pub enum Integrator<const N: usize> {
    Dopri5(Box<Dopri5<N>>),
    Rk4(Box<Rk4<N>>),
}

impl<const N: usize> Integrator<N> {
    /// Current time.
    pub fn t(&self) -> f64 {
        match self {
            Integrator::Dopri5(s) => s.t,
            Integrator::Rk4(s) => s.t,
        }
    }

    /// Start of the last accepted step (its dense output is valid on [t_prev, t]).
    pub fn t_prev(&self) -> f64 {
        match self {
            Integrator::Dopri5(s) => s.t_prev(),
            Integrator::Rk4(s) => s.t_old,
        }
    }

    /// Current state.
    pub fn y(&self) -> &[f64; N] {
        match self {
            Integrator::Dopri5(s) => &s.y,
            Integrator::Rk4(s) => &s.y,
        }
    }

    /// Work counters.
    pub fn stats(&self) -> Stats {
        match self {
            Integrator::Dopri5(s) => s.stats,
            Integrator::Rk4(s) => s.stats,
        }
    }

    /// One step not beyond `t_limit`.
    #[inline]
    pub fn step<S: System<N>>(
        &mut self,
        sys: &S,
        t_limit: f64,
    ) -> Result<StepOutcome, IntegrationError> {
        match self {
            Integrator::Dopri5(s) => s.step(sys, t_limit),
            Integrator::Rk4(s) => s.step(sys, t_limit),
        }
    }

    /// Dense output on the last step.
    #[inline]
    pub fn dense(&self, t: f64, out: &mut [f64; N]) {
        match self {
            Integrator::Dopri5(s) => s.dense(t, out),
            Integrator::Rk4(s) => s.dense(t, out),
        }
    }

    /// Shift the time origin by −dt.
    pub fn rebase(&mut self, dt: f64) {
        match self {
            Integrator::Dopri5(s) => s.rebase(dt),
            Integrator::Rk4(s) => {
                s.t -= dt;
                s.t_old -= dt;
            }
        }
    }

    /// Restart from (t, y) (after the system changed).
    pub fn reset(&mut self, t: f64, y: [f64; N]) {
        match self {
            Integrator::Dopri5(s) => s.reset(t, y),
            Integrator::Rk4(s) => s.reset(t, y),
        }
    }
}
