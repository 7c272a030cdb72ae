//! The largest Lyapunov exponent by the two-trajectory (Benettin) method.
//!
//! A reference trajectory y(t) and a neighbour ỹ(t) = y(t) + δ₀ u (|u| = 1) are integrated side by
//! side. After every renormalisation interval τ the separation d = |ỹ − y| is measured, ln(d/δ₀) is
//! accumulated, and ỹ is pulled back to distance δ₀ along (ỹ − y):
//!
//! ```text
//!     λ ≈ (1/(n τ)) Σ_{i=1}^{n} ln(d_i / δ₀)
//! ```
//!
//! The method needs no Jacobian, so it applies to the rub-impact rotor whose contact force is not
//! differentiable at r = 1 (the paper calls Lyapunov exponents hard for such systems; the
//! two-trajectory method sidesteps the linearisation). The running estimate is returned so
//! convergence can be judged. δ₀ must sit well above the integration error and well below the
//! attractor's size.

use serde::Serialize;

use crate::integrate::Dopri5;
use crate::model::System;
use crate::simulate::{CancelToken, SimError, Simulation, WorkMeter, step_budget};

/// Settings of a Lyapunov run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LyapunovSettings {
    /// Renormalisation intervals discarded before averaging.
    pub transient_intervals: usize,
    /// Renormalisation intervals averaged.
    pub intervals: usize,
    /// Initial separation δ₀ (Euclidean norm in state space).
    pub separation: f64,
}

impl LyapunovSettings {
    /// The default: 20 + 1000 forcing periods at δ₀ = 1e-7.
    pub const DEFAULT: LyapunovSettings = LyapunovSettings {
        transient_intervals: 20,
        intervals: 1000,
        separation: 1e-7,
    };

    /// The explorer's estimate at the cursor: 400 periods instead of 1000, enough for the sign.
    pub const AT_CURSOR: LyapunovSettings = LyapunovSettings {
        intervals: 400,
        ..LyapunovSettings::DEFAULT
    };
}

impl Default for LyapunovSettings {
    fn default() -> Self {
        LyapunovSettings::DEFAULT
    }
}

/// The estimate and its history.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LyapunovResult {
    /// The largest Lyapunov exponent (per unit time).
    pub lambda: f64,
    /// (time since averaging began, running estimate) after each interval.
    pub history: Vec<(f64, f64)>,
}

/// Something that can be advanced by one renormalisation interval and whose state can be set.
pub trait Flow<const N: usize> {
    /// Advance by one interval; returns its length τ.
    fn advance(&mut self, cancel: &CancelToken) -> Result<f64, SimError>;
    /// The current state.
    fn state(&self) -> [f64; N];
    /// Replace the state (at the current time).
    fn set_state(&mut self, y: [f64; N]);
}

/// The rotor advanced one forcing period at a time.
impl Flow<4> for Simulation {
    fn advance(&mut self, cancel: &CancelToken) -> Result<f64, SimError> {
        cancel.check()?;
        self.run_period_cancellable(0, cancel, |_, _| {})?;
        Ok(self.period())
    }
    fn state(&self) -> [f64; 4] {
        *Simulation::state(self)
    }
    fn set_state(&mut self, y: [f64; 4]) {
        self.replace_state(y);
    }
}

/// Any [`System`] advanced by a fixed interval τ with [`Dopri5`].
pub struct FixedIntervalFlow<'a, S, const N: usize> {
    pub system: &'a S,
    pub stepper: Dopri5<N>,
    pub interval: f64,
}

impl<S: System<N>, const N: usize> Flow<N> for FixedIntervalFlow<'_, S, N> {
    /// One interval, polling `cancel` inside it and ending with [`SimError::WorkBudget`] past
    /// [`step_budget`]`(interval)` trial steps, as a forcing period of the rotor does.
    fn advance(&mut self, cancel: &CancelToken) -> Result<f64, SimError> {
        cancel.check()?;
        let end = self.stepper.t() + self.interval;
        let budget = step_budget(self.interval);
        let mut meter = WorkMeter::new(self.stepper.stats());
        while self.stepper.t() < end {
            self.stepper
                .step(self.system, end)
                .map_err(|error| SimError::Integration {
                    omega: f64::NAN,
                    error,
                })?;
            let steps = meter.trials(self.stepper.stats());
            if meter.poll_due(steps) {
                cancel.check()?;
                if steps >= budget {
                    return Err(SimError::WorkBudget {
                        omega: f64::NAN,
                        budget,
                        suspect: "the system's stiffness over one interval".into(),
                    });
                }
            }
        }
        Ok(self.interval)
    }
    fn state(&self) -> [f64; N] {
        *self.stepper.y()
    }
    fn set_state(&mut self, y: [f64; N]) {
        let t = self.stepper.t();
        self.stepper.reset(t, y);
    }
}

fn distance<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Benettin's estimate of the largest Lyapunov exponent from a reference flow and a copy of it
/// (same system, same state). `progress(done, total)` is called after every interval.
pub fn largest_lyapunov<const N: usize, F: Flow<N>>(
    reference: &mut F,
    neighbour: &mut F,
    settings: &LyapunovSettings,
    cancel: &CancelToken,
    mut progress: impl FnMut(usize, usize),
) -> Result<LyapunovResult, SimError> {
    let d0 = settings.separation;
    // A fixed, generic direction: all components, alternating signs.
    let mut u = [0.0; N];
    for (i, v) in u.iter_mut().enumerate() {
        *v = if i % 2 == 0 { 1.0 } else { -0.7 };
    }
    let norm = u.iter().map(|v| v * v).sum::<f64>().sqrt();
    let y = reference.state();
    let mut z = y;
    for i in 0..N {
        z[i] += d0 * u[i] / norm;
    }
    neighbour.set_state(z);
    let total = settings.transient_intervals + settings.intervals;
    let mut sum = 0.0;
    let mut time = 0.0;
    let mut history = Vec::with_capacity(settings.intervals);
    for i in 0..total {
        let tau = reference.advance(cancel)?;
        neighbour.advance(cancel)?;
        let (y, z) = (reference.state(), neighbour.state());
        let d = distance(&y, &z);
        if !(d.is_finite() && d > 0.0) {
            return Err(SimError::Integration {
                omega: f64::NAN,
                error: crate::integrate::IntegrationError::NonFinite { t: time },
            });
        }
        if i >= settings.transient_intervals {
            sum += (d / d0).ln();
            time += tau;
            history.push((time, sum / time));
        }
        let mut w = y;
        for k in 0..N {
            w[k] += (z[k] - y[k]) * d0 / d;
        }
        neighbour.set_state(w);
        progress(i + 1, total);
    }
    Ok(LyapunovResult {
        lambda: if time > 0.0 { sum / time } else { f64::NAN },
        history,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Params;
    use crate::simulate::IntegratorSettings;

    #[test]
    fn linear_rotor_decays_at_the_damping_rate() {
        // ω_s = 0, g′ = 0: a damped linear oscillator whose four eigenvalues all have real part −ζ.
        for zeta in [0.6, 0.2] {
            let p = Params {
                omega_s: 0.0,
                g: 0.0,
                zeta,
                omega: 3.0,
                ..Params::PAPER
            };
            let tight = IntegratorSettings {
                rtol: 1e-11,
                atol: 1e-11,
                ..Default::default()
            };
            let mut a = Simulation::new(&p, &tight, [0.1, 0.0, 0.0, 0.0]);
            let mut b = a.clone();
            let s = LyapunovSettings {
                transient_intervals: 5,
                intervals: 300,
                separation: 1e-6,
            };
            let r = largest_lyapunov(&mut a, &mut b, &s, &CancelToken::new(), |_, _| {}).unwrap();
            println!("ζ = {zeta}: λ = {:.5}", r.lambda);
            assert!(
                (r.lambda + zeta).abs() < 0.02 * zeta,
                "λ = {} vs −ζ = {}",
                r.lambda,
                -zeta
            );
            assert_eq!(r.history.len(), 300);
        }
    }

    /// The Lorenz system (σ, ρ, β) = (10, 28, 8/3); its largest exponent is about 0.906.
    struct Lorenz;
    impl System<3> for Lorenz {
        fn rhs(&self, _t: f64, y: &[f64; 3], dy: &mut [f64; 3]) {
            dy[0] = 10.0 * (y[1] - y[0]);
            dy[1] = y[0] * (28.0 - y[2]) - y[1];
            dy[2] = y[0] * y[1] - 8.0 / 3.0 * y[2];
        }
    }

    #[test]
    fn lorenz_attractor_has_a_positive_exponent() {
        let flow = |y| FixedIntervalFlow {
            system: &Lorenz,
            stepper: Dopri5::new(0.0, y, 1e-10, 1e-10),
            interval: 0.5,
        };
        let mut a = flow([1.0, 1.0, 20.0]);
        let mut b = flow([1.0, 1.0, 20.0]);
        let s = LyapunovSettings {
            transient_intervals: 40,
            intervals: 2000,
            separation: 1e-8,
        };
        let r = largest_lyapunov(&mut a, &mut b, &s, &CancelToken::new(), |_, _| {}).unwrap();
        println!("Lorenz λ = {:.4}", r.lambda);
        assert!(r.lambda > 0.8 && r.lambda < 1.0, "λ = {}", r.lambda);
    }

    /// ẏ = −λy with λ = 1e7: an explicit stepper is held to h ≈ 3/λ by stability, far more
    /// steps than a budget allows over an interval of 1. It cancels `token` after `cancel_after`
    /// right-hand-side evaluations.
    struct Stiff {
        evals: std::sync::atomic::AtomicUsize,
        cancel_after: usize,
        token: CancelToken,
    }
    impl System<1> for Stiff {
        fn rhs(&self, _t: f64, y: &[f64; 1], dy: &mut [f64; 1]) {
            dy[0] = -1e7 * y[0];
            let n = self
                .evals
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            if n == self.cancel_after {
                self.token.cancel();
            }
        }
    }

    #[test]
    fn an_interval_ends_on_the_work_budget_and_sees_cancellation_inside() {
        let stiff = |cancel_after| Stiff {
            evals: Default::default(),
            cancel_after,
            token: CancelToken::new(),
        };
        let flow = |system| FixedIntervalFlow {
            system,
            stepper: Dopri5::new(0.0, [1.0], 1e-8, 1e-8),
            interval: 1.0,
        };
        let never = stiff(usize::MAX);
        let mut f = flow(&never);
        match f.advance(&never.token) {
            Err(SimError::WorkBudget { budget, .. }) => assert_eq!(budget, step_budget(1.0)),
            other => panic!("{other:?}"),
        }
        let soon = stiff(1000);
        let mut f = flow(&soon);
        assert_eq!(f.advance(&soon.token), Err(SimError::Cancelled));
        assert!(
            f.stepper.t() < 1e-3,
            "stopped inside the interval, at {}",
            f.stepper.t()
        );
    }
}
