//! Period-by-period runs of the rotor.
//!
//! The forcing is 2π/ω-periodic, so a [`Simulation`] integrates one forcing period at a time on the
//! local time t ∈ [0, T] and then shifts the time origin by T. Stroboscopic samples (t = t₀ + kT) are
//! therefore step ends that land exactly on T; samples in between come from the dense output.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use crate::integrate::{Dopri5, IntegrationError, Integrator, Method, Rk4, Stats, StepOutcome};
use crate::model::{Params, Rotor, SettingError, State, short_number};

/// The longest cycle [`Simulation::settle`] recognises.
pub const SETTLE_MAX_PERIOD: usize = 16;

/// The work budget: trial steps (accepted or rejected) one forcing period of length T ≤ π (ω ≥ 2)
/// may take; longer periods get proportionally more, see [`step_budget`]. Over the paper's up and
/// down sweeps (ω 2 → 6.5, 500 periods at each of 451 ω) a period takes at most 586 accepted
/// steps (the first one, from
/// rest; at ω = 0.01 with the paper's other parameters a period of T = 628 takes 12 400); this is
/// about a hundred times that, so no ordinary setting reaches it, while settings that make the
/// equations stiff (ζ, ω_s or the tolerances far beyond the paper's) end in a fraction of a second
/// with [`SimError::WorkBudget`] instead of running for days.
pub const STEP_BUDGET: u64 = 65_536;

/// The work budget of one forcing period of length `period`: [`STEP_BUDGET`] × max(1, T/π).
pub fn step_budget(period: f64) -> u64 {
    let scale = (period / std::f64::consts::PI).clamp(1.0, 1e6);
    (STEP_BUDGET as f64 * scale) as u64
}

/// Trial steps between two polls of the cancellation token inside a forcing period (a counter
/// and an atomic load: nothing next to a step; one step call is bounded by
/// [`MAX_TRIALS_PER_STEP`](crate::integrate::MAX_TRIALS_PER_STEP)).
pub const POLL_STEPS: u64 = 64;

/// The work of one forcing period (or any interval) so far, counted in trial steps (accepted or
/// rejected: a stepper that spends its steps on rejections is working too) from the stepper's
/// [`Stats`], and when the next poll of the cancellation token and the budget is due: once
/// [`POLL_STEPS`] more trials are done.
#[derive(Clone, Copy, Debug)]
pub struct WorkMeter {
    start: u64,
    next_poll: u64,
}

impl WorkMeter {
    /// A meter starting at the work done so far (`stats`).
    pub fn new(stats: Stats) -> Self {
        WorkMeter {
            start: stats.trials(),
            next_poll: POLL_STEPS,
        }
    }

    /// Trial steps since the start.
    pub fn trials(&self, stats: Stats) -> u64 {
        stats.trials() - self.start
    }

    /// Whether a poll is due after `trials` trial steps (and the next one after POLL_STEPS more).
    pub fn poll_due(&mut self, trials: u64) -> bool {
        let due = trials >= self.next_poll;
        if due {
            self.next_poll = trials + POLL_STEPS;
        }
        due
    }
}

/// Steps into a period after which a collapsed step size (at the mean step size so far, the
/// period would need ten budgets) ends the run early.
const COLLAPSE_MIN_STEPS: u64 = 4096;

/// A cheap, shareable cancellation flag, polled inside long loops.
#[derive(Clone, Debug, Default)]
pub struct CancelToken {
    flag: Arc<AtomicBool>,
    /// The tokens this one was made from ([`CancelToken::child`], and theirs): cancelling
    /// one of them cancels this.
    parents: Vec<Arc<AtomicBool>>,
}

impl CancelToken {
    /// A token that is not cancelled.
    pub fn new() -> Self {
        Self::default()
    }

    /// A token cancelled by its own [`CancelToken::cancel`] or by this one's (work that must
    /// stop when its owner's does, and can also be stopped alone).
    pub fn child(&self) -> Self {
        let mut parents = self.parents.clone();
        parents.push(self.flag.clone());
        CancelToken {
            flag: Arc::new(AtomicBool::new(false)),
            parents,
        }
    }

    /// Ask every holder to stop.
    pub fn cancel(&self) {
        self.flag.store(true, Ordering::Relaxed);
    }

    /// Whether cancellation was requested.
    #[inline]
    pub fn is_cancelled(&self) -> bool {
        self.flag.load(Ordering::Relaxed) || self.parents.iter().any(|p| p.load(Ordering::Relaxed))
    }

    /// `Err(SimError::Cancelled)` once cancelled.
    #[inline]
    pub fn check(&self) -> Result<(), SimError> {
        if self.is_cancelled() {
            Err(SimError::Cancelled)
        } else {
            Ok(())
        }
    }
}

/// Why a simulation stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// The integrator failed (divergence, non-finite state, step-size underflow) at speed ω.
    Integration { omega: f64, error: IntegrationError },
    /// One forcing period needed more accepted steps than [`step_budget`] allows (or was on
    /// course to: the step size collapsed), at speed ω. `suspect` names the setting most likely
    /// responsible, e.g. `model.zeta = 9 (the paper's value: 0.6)`.
    WorkBudget {
        omega: f64,
        budget: u64,
        suspect: String,
    },
    /// The caller cancelled the job.
    Cancelled,
    /// A computing thread panicked (a bug; the message says where).
    Internal(String),
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimError::Integration { omega, error } => {
                write!(f, "simulation failed at ω = {omega:.4}: {error}")
            }
            SimError::WorkBudget {
                omega,
                budget,
                suspect,
            } => write!(
                f,
                "the integration at ω = {omega:.4} needs more than {budget} steps (the work budget) for one forcing period: the equations are too stiff at these settings, most likely because of {suspect}"
            ),
            SimError::Cancelled => f.write_str("cancelled"),
            SimError::Internal(m) => write!(f, "internal error: {m}"),
        }
    }
}

impl std::error::Error for SimError {}

impl SimError {
    /// The error for a computing thread that panicked, from `JoinHandle::join`'s payload.
    pub fn from_panic(payload: Box<dyn std::any::Any + Send>) -> SimError {
        let text = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        SimError::Internal(format!("a computing thread panicked: {text}"))
    }
}

/// The `[integrator]` section of a preset.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegratorSettings {
    /// `dopri5` (adaptive, the default) or `rk4` (fixed step, for comparison).
    pub method: Method,
    /// Relative tolerance of the adaptive method.
    pub rtol: f64,
    /// Absolute tolerance of the adaptive method.
    pub atol: f64,
    /// Steps per forcing period of RK4.
    pub steps_per_period: usize,
}

impl Default for IntegratorSettings {
    fn default() -> Self {
        IntegratorSettings {
            method: Method::Dopri5,
            rtol: 1e-8,
            atol: 1e-8,
            steps_per_period: 1600,
        }
    }
}

impl IntegratorSettings {
    /// Check the settings; the error names the key.
    pub fn validate(&self) -> Result<(), SettingError> {
        for (key, v) in [("rtol", self.rtol), ("atol", self.atol)] {
            if !v.is_finite() || !(1e-14..=0.1).contains(&v) {
                return Err(SettingError::new(
                    "integrator",
                    key,
                    short_number(v),
                    "be a number in [1e-14, 0.1]",
                ));
            }
        }
        if self.steps_per_period == 0 || self.steps_per_period as u64 > STEP_BUDGET {
            return Err(SettingError::new(
                "integrator",
                "steps_per_period",
                self.steps_per_period,
                format!("be in 1..={STEP_BUDGET}"),
            )
            .because("the work budget of a forcing period"));
        }
        Ok(())
    }
}

/// One accepted step as a [`StepObserver`] sees it: its interval in the period's local time t
/// (the forcing phase is ωt; 0 at the period's start) and its dense output.
pub struct StepView<'a> {
    integrator: &'a Integrator<4>,
    /// Start of the step, local time.
    pub t_start: f64,
    /// End of the step, local time.
    pub t_end: f64,
    /// The absolute time at which the period started (absolute = `period_start` + local).
    pub period_start: f64,
    /// Where the step ended: with [`Method::Dopri5`] every step lies on one side of the contact
    /// surface r = 1 and ends on it ([`StepOutcome::OnSurface`]) where the motion reaches it.
    pub outcome: StepOutcome,
}

impl StepView<'_> {
    /// The state at local time t ∈ [`t_start`, `t_end`] (the stepper's dense output).
    ///
    /// [`t_start`]: StepView::t_start
    /// [`t_end`]: StepView::t_end
    #[inline]
    pub fn state_at(&self, t: f64) -> State {
        let mut s = [0.0; 4];
        self.integrator.dense(t, &mut s);
        s
    }

    /// The state at the step's end.
    #[inline]
    pub fn end_state(&self) -> State {
        *self.integrator.y()
    }
}

/// Something that watches every accepted step of a run ([`Simulation::run_period_observed`]),
/// e.g. the contact statistics ([`crate::analysis::contact::ContactMeter`]).
pub trait StepObserver {
    fn observe(&mut self, step: &StepView<'_>);
}

/// One rotor run, integrated forcing period by forcing period.
#[derive(Clone, Debug)]
pub struct Simulation {
    rotor: Rotor,
    settings: IntegratorSettings,
    integrator: Integrator<4>,
    /// Completed forcing periods since the start (the absolute time is `periods·T + local t`).
    periods: u64,
    /// Time already spent at earlier speeds (continuation changes T along the way).
    t_offset: f64,
    scratch: State,
}

impl Simulation {
    /// A run of `params` from `state` at t = 0.
    pub fn new(params: &Params, settings: &IntegratorSettings, state: State) -> Self {
        let period = params.period();
        let integrator = match settings.method {
            Method::Dopri5 => Integrator::Dopri5(Box::new(Dopri5::new(
                0.0,
                state,
                settings.rtol,
                settings.atol,
            ))),
            Method::Rk4 => Integrator::Rk4(Box::new(Rk4::new(
                0.0,
                state,
                period / settings.steps_per_period as f64,
            ))),
        };
        Simulation {
            rotor: Rotor::new(params),
            settings: *settings,
            integrator,
            periods: 0,
            t_offset: 0.0,
            scratch: state,
        }
    }

    /// The model parameters.
    pub fn params(&self) -> &Params {
        self.rotor.params()
    }

    /// The forcing period T.
    pub fn period(&self) -> f64 {
        self.rotor.params().period()
    }

    /// The current state (at a period boundary between calls).
    pub fn state(&self) -> &State {
        self.integrator.y()
    }

    /// Absolute time since the start of the run.
    pub fn time(&self) -> f64 {
        self.t_offset + self.periods as f64 * self.period() + self.integrator.t()
    }

    /// Integrator work counters.
    pub fn stats(&self) -> Stats {
        self.integrator.stats()
    }

    /// Continue from the current state at another rotation speed (quasistatic continuation). The
    /// forcing phase ωt is 0 at every period boundary, so the state carries over unchanged.
    pub fn set_omega(&mut self, omega: f64) {
        self.t_offset = self.time();
        self.periods = 0;
        let params = self.rotor.params().with_omega(omega);
        self.rotor = Rotor::new(&params);
        let y = *self.integrator.y();
        self.integrator.reset(0.0, y);
        if let Integrator::Rk4(s) = &mut self.integrator {
            s.set_step(params.period() / self.settings.steps_per_period as f64);
        }
    }

    /// Replace the state at the current time (the integrator restarts from it).
    pub fn replace_state(&mut self, y: State) {
        let t = self.integrator.t();
        self.integrator.reset(t, y);
    }

    /// Integrate one forcing period. With `samples_per_period = m > 0`, `on_sample(t, state)` is
    /// called at the local times t = kT/m, k = 1..=m (the last one is the stroboscopic point);
    /// `t` is the absolute time. The period ends with [`SimError::WorkBudget`] if it needs more
    /// than [`step_budget`] steps. It cannot be cancelled: use
    /// [`Simulation::run_period_cancellable`] where a period may be long.
    pub fn run_period(
        &mut self,
        samples_per_period: usize,
        on_sample: impl FnMut(f64, &State),
    ) -> Result<(), SimError> {
        self.advance_period(samples_per_period, None, None, on_sample)
    }

    /// [`Simulation::run_period`], polling `cancel` every [`POLL_STEPS`] steps inside the period.
    pub fn run_period_cancellable(
        &mut self,
        samples_per_period: usize,
        cancel: &CancelToken,
        on_sample: impl FnMut(f64, &State),
    ) -> Result<(), SimError> {
        self.advance_period(samples_per_period, Some(cancel), None, on_sample)
    }

    /// [`Simulation::run_period_cancellable`], showing every accepted step to `observer` (after
    /// the step, before the samples inside it are taken).
    pub fn run_period_observed(
        &mut self,
        samples_per_period: usize,
        cancel: &CancelToken,
        observer: &mut dyn StepObserver,
        on_sample: impl FnMut(f64, &State),
    ) -> Result<(), SimError> {
        self.advance_period(samples_per_period, Some(cancel), Some(observer), on_sample)
    }

    fn advance_period(
        &mut self,
        samples_per_period: usize,
        cancel: Option<&CancelToken>,
        mut observer: Option<&mut dyn StepObserver>,
        mut on_sample: impl FnMut(f64, &State),
    ) -> Result<(), SimError> {
        let period = self.period();
        let base = self.time();
        let m = samples_per_period;
        let mut next = 1usize;
        let mut next_t = if m > 0 {
            period / m as f64
        } else {
            f64::INFINITY
        };
        let budget = step_budget(period);
        let mut meter = WorkMeter::new(self.integrator.stats());
        while self.integrator.t() < period {
            let omega = self.rotor.params().omega;
            let outcome = self.integrator.step(&self.rotor, period).map_err(|error| {
                SimError::Integration {
                    omega,
                    error: error.shifted(base),
                }
            })?;
            let t = self.integrator.t();
            if let Some(observer) = observer.as_deref_mut() {
                observer.observe(&StepView {
                    integrator: &self.integrator,
                    t_start: self.integrator.t_prev(),
                    t_end: t,
                    period_start: base,
                    outcome,
                });
            }
            let steps = meter.trials(self.integrator.stats());
            if meter.poll_due(steps) {
                if let Some(cancel) = cancel {
                    cancel.check()?;
                }
                // The budget, and its early form: at the mean step size so far, the period would
                // need more than ten budgets (the step size has collapsed).
                let projected = steps as f64 * period / t.max(f64::MIN_POSITIVE);
                if steps >= budget
                    || (steps >= COLLAPSE_MIN_STEPS && projected > 10.0 * budget as f64)
                {
                    return Err(SimError::WorkBudget {
                        omega,
                        budget,
                        suspect: self.likely_cause_of_stiffness(),
                    });
                }
            }
            while next < m && next_t <= t {
                self.integrator.dense(next_t, &mut self.scratch);
                on_sample(base + next_t, &self.scratch);
                next += 1;
                next_t = period * next as f64 / m as f64;
            }
        }
        if m > 0 {
            on_sample(base + period, self.integrator.y());
        }
        self.integrator.rebase(period);
        self.periods += 1;
        Ok(())
    }

    /// The setting that departs furthest from the paper's, in the direction that makes the
    /// equations stiffer or a period longer (larger ζ, ω_s, u, |g′|, μ; smaller ω, tolerances;
    /// γ far from 3/4 either way), as `key = value (the paper's value: v)`.
    fn likely_cause_of_stiffness(&self) -> String {
        let p = self.rotor.params();
        let paper = Params::PAPER;
        let d = IntegratorSettings::default();
        // How many decades `value` lies beyond `reference` in the harmful direction.
        let above = |v: f64, r: f64| (v.abs() / r).log10().max(0.0);
        let below = |v: f64, r: f64| (r / v.abs().max(f64::MIN_POSITIVE)).log10().max(0.0);
        let mut candidates: Vec<(&str, f64, f64, f64)> = vec![
            ("model.zeta", p.zeta, paper.zeta, above(p.zeta, paper.zeta)),
            (
                "model.omega_s",
                p.omega_s,
                paper.omega_s,
                above(p.omega_s, paper.omega_s),
            ),
            // The paper sweeps ω over [2, 6.5].
            ("model.omega", p.omega, 2.0, below(p.omega, 2.0)),
            ("model.omega", p.omega, 6.5, above(p.omega, 6.5)),
            (
                "model.gamma",
                p.gamma,
                paper.gamma,
                above(p.gamma, paper.gamma).max(below(p.gamma, paper.gamma)),
            ),
            ("model.u", p.u, paper.u, above(p.u, paper.u)),
            ("model.g", p.g, paper.g, above(p.g, paper.g)),
            ("model.mu", p.mu, paper.mu, above(p.mu, paper.mu)),
        ];
        match self.settings.method {
            Method::Dopri5 => candidates.extend([
                (
                    "integrator.rtol",
                    self.settings.rtol,
                    d.rtol,
                    below(self.settings.rtol, d.rtol),
                ),
                (
                    "integrator.atol",
                    self.settings.atol,
                    d.atol,
                    below(self.settings.atol, d.atol),
                ),
            ]),
            Method::Rk4 => candidates.push((
                "integrator.steps_per_period",
                self.settings.steps_per_period as f64,
                d.steps_per_period as f64,
                above(
                    self.settings.steps_per_period as f64,
                    d.steps_per_period as f64,
                ),
            )),
        }
        match candidates
            .iter()
            .filter(|c| c.3 > 0.0)
            .max_by(|a, b| a.3.total_cmp(&b.3))
        {
            Some((key, value, reference, _)) => format!(
                "{key} = {} (the paper's value: {})",
                short_number(*value),
                short_number(*reference)
            ),
            None => "the combination of the parameters (none is far from the paper's)".into(),
        }
    }

    /// Integrate `n` forcing periods, polling `cancel` every period.
    pub fn run_periods(&mut self, n: usize, cancel: &CancelToken) -> Result<(), SimError> {
        for _ in 0..n {
            cancel.check()?;
            self.run_period_cancellable(0, cancel, |_, _| {})?;
        }
        Ok(())
    }

    /// A transient of at most `max_periods` forcing periods that ends early once the motion has
    /// settled on a periodic orbit: when the stroboscopic state has repeated with some period
    /// k ≤ [`SETTLE_MAX_PERIOD`] twice in a row, |y_n − y_{n−k}| ≤ tol·(1 + |y_n|) and
    /// |y_{n−k} − y_{n−2k}| ≤ tol·(1 + |y_n|) (max-norm). Running on would only trace the same
    /// cycle again. It ends on the same point of the cycle as the full transient would (the
    /// count is completed to `max_periods` modulo k). Chaotic and quasi-periodic motion never
    /// settles and runs every period; `tol = 0` always runs every period. Returns the number of
    /// periods run.
    pub fn settle(
        &mut self,
        max_periods: usize,
        tol: f64,
        cancel: &CancelToken,
    ) -> Result<usize, SimError> {
        const DEPTH: usize = 2 * SETTLE_MAX_PERIOD + 1;
        let mut ring = [[0.0; 4]; DEPTH];
        for n in 0..max_periods {
            cancel.check()?;
            self.run_period_cancellable(0, cancel, |_, _| {})?;
            let y = *self.state();
            ring[n % DEPTH] = y;
            if tol <= 0.0 {
                continue;
            }
            let scale = tol * (1.0 + y.iter().fold(0.0f64, |m, v| m.max(v.abs())));
            let close = |a: &State, b: &State| a.iter().zip(b).all(|(u, v)| (u - v).abs() <= scale);
            for k in 1..=SETTLE_MAX_PERIOD {
                if n < 2 * k {
                    break;
                }
                let back = |j: usize| &ring[(n - j) % DEPTH];
                if close(&y, back(k)) && close(back(k), back(2 * k)) {
                    // Stop at the point of the cycle where the full transient would have ended,
                    // so the next step of a continuation starts from the same point of a
                    // period-k orbit.
                    let align = (max_periods - (n + 1)) % k;
                    self.run_periods(align, cancel)?;
                    return Ok(n + 1 + align);
                }
            }
        }
        Ok(max_periods)
    }

    /// Integrate `n` periods with `m` samples each, collecting f(state) for every sample.
    pub fn sample<T>(
        &mut self,
        n: usize,
        m: usize,
        cancel: &CancelToken,
        mut f: impl FnMut(f64, &State) -> T,
    ) -> Result<Vec<T>, SimError> {
        let mut out = Vec::with_capacity(n.saturating_mul(m).min(1 << 20));
        for _ in 0..n {
            cancel.check()?;
            self.run_period_cancellable(m, cancel, |t, s| out.push(f(t, s)))?;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_child_token_is_cancelled_by_its_parents_and_alone() {
        let root = super::CancelToken::new();
        let child = root.child();
        let grandchild = child.child();
        grandchild.cancel();
        assert!(grandchild.is_cancelled() && !child.is_cancelled() && !root.is_cancelled());
        let other = child.child();
        root.cancel();
        assert!(child.is_cancelled() && other.is_cancelled());
    }

    use super::*;
    use crate::model::radius_and_rate;

    /// ζ = 1e12 needs ~1e12 steps a period (the explicit stepper's stability limit h ≈ 1/ζ): the
    /// run ends on the work budget, naming ζ, instead of running for days.
    #[test]
    fn a_stiff_period_ends_on_the_work_budget_naming_the_cause() {
        let cases = [
            (
                Params {
                    zeta: 1e12,
                    ..Params::PAPER
                },
                IntegratorSettings::default(),
                "model.zeta = 1e12",
            ),
            (
                Params {
                    zeta: 1e6,
                    omega_s: 1e7,
                    ..Params::PAPER
                },
                IntegratorSettings::default(),
                "model.zeta = 1e6",
            ),
        ];
        for (p, settings, cause) in cases {
            let mut sim = Simulation::new(&p, &settings, [0.0; 4]);
            match sim.run_periods(1, &CancelToken::new()) {
                Err(e @ SimError::WorkBudget { .. }) => {
                    let text = e.to_string();
                    assert!(text.contains(cause), "{text}");
                    assert!(text.contains("work budget"), "{text}");
                }
                other => panic!("expected the work budget, got {other:?}"),
            }
            assert!(sim.stats().accepted <= step_budget(sim.period()) + POLL_STEPS);
        }
        // The budget grows with the period: ω = 0.01 (T = 628) with the paper's parameters fits.
        let mut slow = Simulation::new(
            &Params::PAPER.with_omega(0.01),
            &IntegratorSettings::default(),
            [0.0; 4],
        );
        slow.run_periods(2, &CancelToken::new()).unwrap();
    }

    /// A cancelled token stops a period within [`POLL_STEPS`] trial steps, long before its end.
    #[test]
    fn cancellation_reaches_inside_a_forcing_period() {
        // T = 628: about 12 000 steps a period.
        let p = Params::PAPER.with_omega(0.01);
        let mut sim = Simulation::new(&p, &IntegratorSettings::default(), [0.0; 4]);
        let cancel = CancelToken::new();
        cancel.cancel();
        let r = sim.run_period_cancellable(0, &cancel, |_, _| {});
        assert_eq!(r, Err(SimError::Cancelled));
        // Polled once POLL_STEPS trials are done; the step that crossed that mark is bounded.
        let trials = sim.stats().trials();
        let bound = POLL_STEPS + u64::from(crate::integrate::MAX_TRIALS_PER_STEP);
        assert!((POLL_STEPS..bound).contains(&trials), "{trials} trials");
        assert!(sim.integrator.t() < 0.1 * sim.period());
    }

    /// The linear rotor (g′ = 0, orbit inside the clearance) settles on the circular orbit
    /// r = uω²/√((1−ω²)² + (2ζω)²), whatever the integrator.
    #[test]
    fn linear_rotor_steady_state_amplitude() {
        for method in [Method::Dopri5, Method::Rk4] {
            for omega in [0.5, 0.9, 1.0, 2.0, 3.6, 6.0] {
                let p = Params {
                    g: 0.0,
                    omega,
                    ..Params::PAPER
                };
                let expected = p.u * omega * omega
                    / ((1.0 - omega * omega).powi(2) + (2.0 * p.zeta * omega).powi(2)).sqrt();
                assert!(expected < 1.0, "the orbit must stay inside the clearance");
                let settings = IntegratorSettings {
                    method,
                    ..Default::default()
                };
                let mut sim = Simulation::new(&p, &settings, [0.0; 4]);
                // The transient decays like e^{−ζt}: 60/ζ time units leave e^{−60}.
                let n = (60.0 / p.zeta / p.period()).ceil() as usize;
                sim.run_periods(n, &CancelToken::new()).unwrap();
                let pts = sim
                    .sample(5, 1, &CancelToken::new(), |_, s| radius_and_rate(s))
                    .unwrap();
                for (r, rdot) in pts {
                    assert!(
                        (r - expected).abs() < 1e-6 * expected,
                        "{method} ω={omega}: r={r} expected {expected}"
                    );
                    assert!(rdot.abs() < 1e-6, "circular orbit: ṙ = {rdot}");
                }
            }
        }
    }

    #[test]
    fn samples_land_on_the_requested_times() {
        let mut sim = Simulation::new(&Params::PAPER, &IntegratorSettings::default(), [0.0; 4]);
        let t = sim.sample(3, 4, &CancelToken::new(), |t, _| t).unwrap();
        let period = Params::PAPER.period();
        assert_eq!(t.len(), 12);
        for (k, tk) in t.iter().enumerate() {
            let want = (k + 1) as f64 * period / 4.0;
            assert!((tk - want).abs() < 1e-12, "{tk} vs {want}");
        }
        assert!((sim.time() - 3.0 * period).abs() < 1e-12);
    }

    #[test]
    fn settling_ends_periodic_transients_early_on_the_same_point_of_the_cycle() {
        let cancel = CancelToken::new();
        // ω = 3.6 is period-1, ω = 4.7 period-2 (paper parameters); ω = 5.5 is chaotic.
        for (omega, period) in [(3.6, Some(1)), (4.7, Some(2)), (5.5, None)] {
            let p = Params::PAPER.with_omega(omega);
            let mut full = Simulation::new(&p, &IntegratorSettings::default(), [0.0; 4]);
            let mut short = full.clone();
            full.run_periods(600, &cancel).unwrap();
            let n = short.settle(600, 1e-9, &cancel).unwrap();
            println!("ω = {omega}: settled after {n} of 600 periods");
            match period {
                Some(k) => {
                    assert!(n < 300, "a periodic orbit settles early ({n})");
                    assert_eq!(
                        (600 - n) % k,
                        0,
                        "ends on the full transient's point of the cycle"
                    );
                    let d = (0..4)
                        .map(|i| (full.state()[i] - short.state()[i]).abs())
                        .fold(0.0, f64::max);
                    // The numerical stroboscopic map is only defined to about 10·rtol (the step
                    // pattern, and with it the rounding, can change from one period to the next).
                    assert!(
                        d < 100.0 * IntegratorSettings::default().rtol,
                        "ω = {omega}: {d}"
                    );
                }
                None => assert_eq!(n, 600, "chaos never settles"),
            }
        }
        let mut sim = Simulation::new(&Params::PAPER, &IntegratorSettings::default(), [0.0; 4]);
        assert_eq!(
            sim.settle(50, 0.0, &cancel).unwrap(),
            50,
            "tolerance 0: every period"
        );
    }

    #[test]
    fn cancellation_stops_a_run() {
        let mut sim = Simulation::new(&Params::PAPER, &IntegratorSettings::default(), [0.0; 4]);
        let cancel = CancelToken::new();
        cancel.cancel();
        assert_eq!(sim.run_periods(10, &cancel), Err(SimError::Cancelled));
    }
}
