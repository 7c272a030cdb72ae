//! Periodic orbits as first-class objects: shooting, Floquet multipliers, continuation and
//! bifurcations of the forced rotor.
//!
//! The forcing has period T = 2π/ω, so a period-k orbit is a fixed point of P^k, P the
//! stroboscopic map over one forcing period. This module
//!
//! * integrates the rotor together with its variational equations Φ̇ = J(y) Φ, Φ(0) = I, so one
//!   integration gives P^k(x) and the monodromy matrix DP^k(x) = Φ(kT) ([`shoot`]);
//! * finds fixed points of P^k by a damped Newton method from any guess, and their Floquet
//!   multipliers (the eigenvalues of the 4×4 monodromy; stable when all |μ| < 1);
//! * continues a branch of period-k orbits in any model parameter by pseudo-arclength, detects and
//!   locates period doublings, folds, Neimark–Sacker points, grazings and changes of the number of
//!   contact intervals, and switches onto the period-2k branch at a period doubling
//!   ([`continuation`]).
//!
//! The contact force ω_s (r − 1)^γ is continuous at r = 1, so no saltation jump is needed in Φ,
//! but its derivative (r − 1)^(γ−1) is unbounded there for γ < 1: see [`shoot::Variational`] for
//! how the variational right-hand side is kept finite and accurate.
//!
//! Every integration takes a [`CancelToken`](crate::simulate::CancelToken) and every loop has a
//! budget ([`OrbitSettings`]), so nothing runs unbounded. No terminal code.

mod confirm;
pub mod continuation;
mod seeds;
pub mod shoot;

use serde::{Deserialize, Serialize};

use crate::integrate::IntegrationError;

pub use confirm::{confirm_orbit, least_period_orbit};
pub use continuation::{
    Bifurcation, BifurcationKind, Branch, BranchEnd, BranchPoint, ContinuationSettings, Family,
    continue_branch, run_family,
};
pub use shoot::{FixedPoint, Matrix, PeriodMap, find_orbit, newton_fixed_point, period_map};

/// The longest period k a periodic orbit may have here (Newton on P^k, continuation, branch
/// switching). Longer cycles are beyond what a stroboscopic Newton method resolves reliably.
pub const MAX_ORBIT_PERIOD: usize = 64;

pub use crate::model::Param;

/// Tolerances and work budgets of the orbit solvers.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OrbitSettings {
    /// Relative tolerance of the integrator (on the state).
    pub rtol: f64,
    /// Absolute tolerance of the integrator (on the state).
    pub atol: f64,
    /// Absolute tolerance on the monodromy entries Φ (see [`shoot::Variational`]); it is never
    /// below `atol`.
    pub monodromy_atol: f64,
    /// Newton's residual bound max|P^k(x) − x|; it is never below 50·max(rtol, atol), the level
    /// at which the numerical map is defined.
    pub newton_tolerance: f64,
    /// Newton iterations per fixed point (each one integration with the monodromy).
    pub max_newton_iterations: usize,
    /// Integrator trial steps (accepted or rejected) per forcing period before the run is
    /// abandoned.
    pub max_steps_per_period: u64,
}

impl Default for OrbitSettings {
    fn default() -> Self {
        OrbitSettings {
            rtol: 1e-10,
            atol: 1e-10,
            monodromy_atol: 1e-9,
            newton_tolerance: 1e-9,
            max_newton_iterations: 25,
            max_steps_per_period: 50_000,
        }
    }
}

impl OrbitSettings {
    /// The same settings at tolerance `tol` (rtol = atol = tol).
    pub fn with_tolerance(tol: f64) -> Self {
        OrbitSettings {
            rtol: tol,
            atol: tol,
            ..Default::default()
        }
    }

    /// The residual bound Newton actually uses.
    pub fn effective_newton_tolerance(&self) -> f64 {
        self.newton_tolerance.max(50.0 * self.rtol.max(self.atol))
    }

    /// Check the settings; the error names the key.
    pub fn validate(&self) -> Result<(), OrbitError> {
        for (key, v) in [
            ("rtol", self.rtol),
            ("atol", self.atol),
            ("monodromy_atol", self.monodromy_atol),
            ("newton_tolerance", self.newton_tolerance),
        ] {
            if !v.is_finite() || !(1e-14..=0.1).contains(&v) {
                return Err(OrbitError::Input(format!(
                    "orbit.{key} must be a number in [1e-14, 0.1] (got {v})"
                )));
            }
        }
        if self.max_newton_iterations == 0 || self.max_newton_iterations > 1000 {
            return Err(OrbitError::Input(format!(
                "orbit.max_newton_iterations must be in 1..=1000 (got {})",
                self.max_newton_iterations
            )));
        }
        if self.max_steps_per_period == 0 {
            return Err(OrbitError::Input(
                "orbit.max_steps_per_period must be at least 1".into(),
            ));
        }
        Ok(())
    }
}

/// Check a period k against 1..=[`MAX_ORBIT_PERIOD`].
pub fn check_period(k: usize) -> Result<(), OrbitError> {
    if k == 0 || k > MAX_ORBIT_PERIOD {
        Err(OrbitError::Input(format!(
            "the period must be in 1..={MAX_ORBIT_PERIOD} (got {k})"
        )))
    } else {
        Ok(())
    }
}

/// Why an orbit computation stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum OrbitError {
    /// Inadmissible input (the message names it and the admissible range).
    Input(String),
    /// The integrator failed.
    Integration(IntegrationError),
    /// More than `max_steps_per_period` steps in one forcing period.
    StepBudget { steps: u64 },
    /// Newton did not converge (the message says how).
    NotConverged { iterations: usize, residual: f64 },
    /// The Newton matrix DP^k − I is singular (a multiplier at +1).
    Singular,
    /// The caller cancelled.
    Cancelled,
}

impl std::fmt::Display for OrbitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OrbitError::Input(m) => f.write_str(m),
            OrbitError::Integration(e) => write!(f, "integration failed: {e}"),
            OrbitError::StepBudget { steps } => {
                write!(
                    f,
                    "more than {steps} integrator steps in one forcing period"
                )
            }
            OrbitError::NotConverged {
                iterations,
                residual,
            } => write!(
                f,
                "Newton did not converge ({iterations} iterations, residual {residual:.2e})"
            ),
            OrbitError::Singular => f.write_str("the Newton matrix DP^k − I is singular"),
            OrbitError::Cancelled => f.write_str("cancelled"),
        }
    }
}

impl std::error::Error for OrbitError {}

impl From<crate::simulate::SimError> for OrbitError {
    fn from(e: crate::simulate::SimError) -> Self {
        match e {
            crate::simulate::SimError::Cancelled => OrbitError::Cancelled,
            crate::simulate::SimError::Integration { error, .. } => OrbitError::Integration(error),
            crate::simulate::SimError::Internal(m) => OrbitError::Input(m),
            e @ crate::simulate::SimError::WorkBudget { .. } => OrbitError::Input(e.to_string()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Params;

    #[test]
    fn parameters_round_trip_by_name() {
        for p in Param::ALL {
            assert_eq!(p.name().parse::<Param>().unwrap(), p);
            let q = p.with(&Params::PAPER, 0.123);
            assert_eq!(p.get(&q), 0.123);
        }
        assert!("omega_x".parse::<Param>().unwrap_err().contains("omega_s"));
        assert!(check_period(0).is_err() && check_period(MAX_ORBIT_PERIOD + 1).is_err());
        assert!(check_period(1).is_ok());
    }
}
