//! Bifurcation sweeps by quasistatic continuation (the paper's Fig. 2).
//!
//! ω is stepped over a grid; at each ω the rotor runs `transient_periods` forcing periods and then
//! records `record_periods` stroboscopic points. The final state at one ω is the initial state at the
//! next, so the sweep follows one branch of attractors as a slowly changing speed would. Sweeping up
//! and down follows possibly different branches: where they differ the system is multistable
//! (hysteresis). The two directions are independent and run on two threads at once.

use serde::{Deserialize, Serialize};

use crate::analysis::poincare::{DEFAULT_TOLERANCE, Periodicity, PoincareSection};
use crate::model::{
    OMEGA_MAX, OMEGA_MIN, Params, Rotor, SettingError, State, radius_and_rate, short_number,
};
use crate::simulate::{CancelToken, IntegratorSettings, SETTLE_MAX_PERIOD, SimError, Simulation};

/// Limits that keep a sweep's memory bounded (steps × record_periods points are kept).
pub const MAX_STEPS: usize = 100_000;
/// See [`MAX_STEPS`].
pub const MAX_RECORD_PERIODS: usize = 100_000;
/// A transient longer than this is a typing error, not a transient.
pub const MAX_TRANSIENT_PERIODS: usize = 100_000_000;

/// The `[sweep]` section of a preset.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SweepSettings {
    /// Lowest ω of the grid.
    pub from: f64,
    /// Highest ω of the grid.
    pub to: f64,
    /// Number of grid points (including both ends).
    pub steps: usize,
    /// Forcing periods discarded at each ω before recording.
    pub transient_periods: usize,
    /// Stroboscopic points recorded at each ω.
    pub record_periods: usize,
    /// The transient ends early once the stroboscopic state repeats with a period ≤ 16 to within
    /// this (see [`Simulation::settle`]); 0 runs every transient period.
    pub settle_tolerance: f64,
    /// How each ω's section is recorded once its transient has settled ([`Recording`]).
    pub recording: Recording,
}

impl Default for SweepSettings {
    fn default() -> Self {
        SweepSettings {
            from: 2.0,
            to: 6.5,
            steps: 451,
            transient_periods: 300,
            record_periods: 200,
            settle_tolerance: 1e-9,
            recording: DEFAULT_RECORDING,
        }
    }
}

/// The direction of a continuation sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// ω increasing.
    Up,
    /// ω decreasing.
    Down,
}

impl Direction {
    /// Both directions, up first.
    pub const BOTH: [Direction; 2] = [Direction::Up, Direction::Down];
}

impl std::fmt::Display for Direction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Direction::Up => "up",
            Direction::Down => "down",
        })
    }
}

impl SweepSettings {
    /// Check the settings; the error names the key.
    pub fn validate(&self) -> Result<(), SettingError> {
        let fail = |key, value: &dyn std::fmt::Display, rule: &str| {
            Err(SettingError::new("sweep", key, value, rule))
        };
        for (key, v) in [("from", self.from), ("to", self.to)] {
            if !v.is_finite() || !(OMEGA_MIN..=OMEGA_MAX).contains(&v) {
                return Err(SettingError::new(
                    "sweep",
                    key,
                    short_number(v),
                    format!("be a finite number in [{OMEGA_MIN}, {OMEGA_MAX}]"),
                )
                .because("the range of model.omega"));
            }
        }
        if self.from >= self.to {
            return Err(SettingError::new(
                "sweep",
                "from",
                format!("from = {}, to = {}", self.from, self.to),
                "be below sweep.to",
            )
            .because("the range is empty or reversed"));
        }
        if self.steps < 2 {
            return fail("steps", &self.steps, "be at least 2");
        }
        if self.steps > MAX_STEPS {
            return fail("steps", &self.steps, &format!("be at most {MAX_STEPS}"));
        }
        if self.record_periods == 0 {
            return fail("record_periods", &self.record_periods, "be at least 1");
        }
        if self.record_periods > MAX_RECORD_PERIODS {
            return fail(
                "record_periods",
                &self.record_periods,
                &format!("be at most {MAX_RECORD_PERIODS}"),
            );
        }
        if self.transient_periods > MAX_TRANSIENT_PERIODS {
            return fail(
                "transient_periods",
                &self.transient_periods,
                &format!("be at most {MAX_TRANSIENT_PERIODS}"),
            );
        }
        if !(self.settle_tolerance.is_finite() && (0.0..1.0).contains(&self.settle_tolerance)) {
            return fail("settle_tolerance", &self.settle_tolerance, "be in [0, 1)");
        }
        Ok(())
    }

    /// The i-th grid point ω_i = from + i (to − from)/(steps − 1).
    pub fn omega_at(&self, i: usize) -> f64 {
        if self.steps < 2 {
            return self.from;
        }
        self.from + (self.to - self.from) * i as f64 / (self.steps - 1) as f64
    }

    /// The grid in the order a sweep in `direction` visits it, as (grid index, ω).
    pub fn grid(&self, direction: Direction) -> impl Iterator<Item = (usize, f64)> + '_ {
        let n = self.steps;
        (0..n).map(move |k| {
            let i = match direction {
                Direction::Up => k,
                Direction::Down => n - 1 - k,
            };
            (i, self.omega_at(i))
        })
    }
}

/// Whether two sweeps reached different attractors at one ω, judged from their stroboscopic
/// sections: periodic sections agree when each distinct point of one lies within 1e-3 of a point
/// of the other (in r and ṙ); sections that are both not periodic agree when their r ranges agree
/// within 5% of the larger range (two samples of one chaotic attractor never coincide pointwise);
/// a periodic and a non-periodic section differ. `None` when either is [`Periodicity::Unknown`]
/// (too few points to tell).
pub fn sections_differ(
    a: &PoincareSection,
    pa: Periodicity,
    b: &PoincareSection,
    pb: Periodicity,
) -> Option<bool> {
    if pa == Periodicity::Unknown || pb == Periodicity::Unknown {
        return None;
    }
    let periodic = |p: Periodicity| matches!(p, Periodicity::Period(_));
    Some(match (periodic(pa), periodic(pb)) {
        (true, true) => {
            let near = |x: &(f64, f64), s: &PoincareSection| {
                s.points
                    .iter()
                    .any(|y| (x.0 - y.0).abs() < 1e-3 && (x.1 - y.1).abs() < 1e-3)
            };
            !(a.points.iter().all(|x| near(x, b)) && b.points.iter().all(|x| near(x, a)))
        }
        (false, false) => {
            let range = |s: &PoincareSection| {
                s.points
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                        (lo.min(p.0), hi.max(p.0))
                    })
            };
            let ((a0, a1), (b0, b1)) = (range(a), range(b));
            let scale = 0.05 * (a1 - a0).max(b1 - b0).max(1e-9);
            (a0 - b0).abs() > scale || (a1 - b1).abs() > scale
        }
        _ => true,
    })
}

/// The ω ranges where consecutive grid points differ (`differ[i]` for grid point i, `None` while
/// unknown), as (first ω, last ω) of each run.
pub fn hysteresis_ranges(settings: &SweepSettings, differ: &[Option<bool>]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start: Option<usize> = None;
    for (i, d) in differ.iter().chain(std::iter::once(&None)).enumerate() {
        match (d, start) {
            (Some(true), None) => start = Some(i),
            (Some(true), Some(_)) => {}
            (_, Some(s)) => {
                out.push((settings.omega_at(s), settings.omega_at(i - 1)));
                start = None;
            }
            (_, None) => {}
        }
    }
    out
}

/// How one ω of a sweep ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "ended", rename_all = "kebab-case")]
pub enum StepEnding {
    /// The transient settled on a stable period-k orbit after `after` periods; the recorded
    /// points are that orbit's k stroboscopic points (one more cycle integrated, then repeated).
    Settled { period: usize, after: usize },
    /// The transient ended early after `after` periods (the motion repeated to the settling
    /// tolerance), and every recorded period was integrated.
    SettledEarly { after: usize },
    /// The whole transient ran and every recorded period was integrated.
    FullTransient { periods: usize },
}

impl StepEnding {
    /// The name in the JSON's `ending.ended` and the CSV's `ending` column.
    pub fn name(&self) -> &'static str {
        match self {
            StepEnding::Settled { .. } => "settled",
            StepEnding::SettledEarly { .. } => "settled-early",
            StepEnding::FullTransient { .. } => "full-transient",
        }
    }

    /// The transient's length in forcing periods.
    pub fn transient(&self) -> usize {
        match *self {
            StepEnding::Settled { after, .. } | StepEnding::SettledEarly { after } => after,
            StepEnding::FullTransient { periods } => periods,
        }
    }
}

/// How a sweep records the section at each ω (after the same transient): `sweep.recording`,
/// `"speculative"` (the default) or `"every-period"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Recording {
    /// Every recorded period integrated (the reference the others are checked against).
    EveryPeriod,
    /// Once settled on a stable period-k orbit, one more cycle integrated and repeated
    /// ([`StepEnding::Settled`]), unconditionally: the hand-off then differs from
    /// [`Recording::EveryPeriod`]'s at the settling tolerance, which changes the attractor
    /// reached where the next ω's transient is chaotic (13 of the paper's 902 ω). Not a setting.
    #[serde(skip)]
    OneCycle,
    /// [`Recording::OneCycle`] as a speculation that the next ω checks (see
    /// [`Sweep::run_recording`]; the default, [`DEFAULT_RECORDING`]): where the next ω's transient
    /// does not settle within
    /// [`QUICK_SETTLE_PERIODS`], the one-cycle ω is recorded again from its settle point with
    /// every period integrated, and the next ω starts again from that hand-off.
    Speculative,
}

/// How a sweep records by default ([`SweepSettings::recording`]): speculatively. On the paper's
/// sweeps it integrates 1.3× fewer periods than [`Recording::EveryPeriod`] and changes the class
/// only at ω whose class the every-period sweep cannot reproduce itself: where a relative nudge
/// of 1e-12 to g′, u, ζ or atol already changes it (a chaotic transient decides between
/// coexisting attractors by rounding; see the ignored test
/// `speculative_sweep_changes_only_classes_a_nudge_changes`).
pub const DEFAULT_RECORDING: Recording = Recording::Speculative;

/// The longest transient after which a speculative one-cycle hand-off is kept (see
/// [`Sweep::run_recording`]). A transient that contracts onto a stable orbit from the previous
/// ω's orbit (a grid step of Δω = 0.01 moves it by ~1e-2) reaches the settling tolerance 1e-9
/// in about ln(1e-2/1e-9)/ln(1/|μ|) periods: at most 80 for |μ| ≤ 0.82. Longer transients are
/// chaotic for a while, or nearly neutral (next to a bifurcation), and there the hand-off's
/// last digits are not trusted.
pub const QUICK_SETTLE_PERIODS: usize = 80;

/// One ω's recorded section.
struct Recorded {
    section: PoincareSection,
    ending: StepEnding,
    /// Periods integrated for it, transient included.
    periods: usize,
    /// For a section recorded from one cycle, the simulation at the settle point (where the
    /// record started), to record every period from if the speculation fails.
    settle_point: Option<Simulation>,
}

/// The transient of one ω (ending early once settled, see [`Simulation::settle`]): its length
/// and whether it settled.
fn run_transient(
    sim: &mut Simulation,
    s: &SweepSettings,
    cancel: &CancelToken,
) -> Result<(usize, bool), SimError> {
    let transient = sim.settle(s.transient_periods, s.settle_tolerance, cancel)?;
    Ok((
        transient,
        s.settle_tolerance > 0.0 && transient < s.transient_periods,
    ))
}

/// The section of one ω after its transient of `transient` periods. With `one_cycle`, once the
/// transient has settled on a stable period-k orbit ([`stable_cycle`]), one more cycle of k
/// periods is integrated and the section is that cycle's points repeated: the recorded point i
/// is y_{i mod k} — what integrating every period would give to within the settling tolerance,
/// since the cycle repeats to it. The state then handed on is the cycle's point where the full
/// record would have ended (y_{R mod k}, R = record_periods). Otherwise every recorded period
/// is integrated.
fn record_section(
    sim: &mut Simulation,
    s: &SweepSettings,
    integrator: &IntegratorSettings,
    (transient, settled): (usize, bool),
    one_cycle: bool,
    cancel: &CancelToken,
) -> Result<Recorded, SimError> {
    if one_cycle
        && settled
        && let Some((cycle, trial)) = stable_cycle(sim, s, integrator, cancel)?
    {
        let k = cycle.len();
        let r = s.record_periods;
        let points = (1..=r).map(|i| radius_and_rate(&cycle[i % k])).collect();
        let settle_point = std::mem::replace(sim, trial);
        sim.run_periods(r % k, cancel)?;
        return Ok(Recorded {
            section: PoincareSection { points },
            ending: StepEnding::Settled {
                period: k,
                after: transient,
            },
            periods: transient + k + r % k,
            settle_point: Some(settle_point),
        });
    }
    let mut points = Vec::with_capacity(s.record_periods);
    for _ in 0..s.record_periods {
        cancel.check()?;
        sim.run_period_cancellable(0, cancel, |_, _| {})?;
        points.push(radius_and_rate(sim.state()));
    }
    Ok(Recorded {
        section: PoincareSection { points },
        ending: if settled {
            StepEnding::SettledEarly { after: transient }
        } else {
            StepEnding::FullTransient { periods: transient }
        },
        periods: transient + s.record_periods,
        settle_point: None,
    })
}

/// The cycle y_0, …, y_{k−1} a settled transient is on, integrated on a copy of `sim` (returned
/// with it, standing at y_k), when the cycle closes within 10× the settling tolerance in at most
/// 16 periods and is stable with a margin: its largest Floquet multiplier (from the variational
/// equations at the integrator's tolerance) below 0.999. A transient can "settle" next to an
/// unstable orbit it is about to leave; then `None`, and the sweep records every period as before.
fn stable_cycle(
    sim: &Simulation,
    s: &SweepSettings,
    integrator: &IntegratorSettings,
    cancel: &CancelToken,
) -> Result<Option<(Vec<State>, Simulation)>, SimError> {
    let max_period = SETTLE_MAX_PERIOD.min(s.record_periods);
    stable_cycle_within(sim, s.settle_tolerance, max_period, integrator, cancel)
}

/// The stable cycle `sim` stands on, as [`stable_cycle`] finds it, closing within
/// 10·`tolerance`·(1 + |y₀|) (max-norm) in at most `max_period` periods.
pub(crate) fn stable_cycle_within(
    sim: &Simulation,
    tolerance: f64,
    max_period: usize,
    integrator: &IntegratorSettings,
    cancel: &CancelToken,
) -> Result<Option<(Vec<State>, Simulation)>, SimError> {
    let mut trial = sim.clone();
    let y0 = *trial.state();
    let scale = 10.0 * tolerance * (1.0 + y0.iter().fold(0.0f64, |m, v| m.max(v.abs())));
    let mut cycle = vec![y0];
    for j in 1..=max_period {
        cancel.check()?;
        trial.run_period(0, |_, _| {})?;
        let y = *trial.state();
        if y.iter().zip(&y0).all(|(a, b)| (a - b).abs() <= scale) {
            let os = crate::orbit::OrbitSettings {
                rtol: integrator.rtol,
                atol: integrator.atol,
                ..Default::default()
            };
            let stable = crate::orbit::period_map(sim.params(), &y0, j, true, &os, cancel)
                .ok()
                .and_then(|m| m.monodromy)
                .is_some_and(|m| {
                    crate::orbit::shoot::spectral_radius(&crate::orbit::shoot::floquet_multipliers(
                        &m,
                    )) < 0.999
                });
            return Ok(stable.then_some((cycle, trial)));
        }
        cycle.push(y);
    }
    Ok(None)
}

/// The result of one ω of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepStep {
    /// Which sweep this step belongs to.
    pub direction: Direction,
    /// Index of ω in the grid (0 = `from`), independent of the direction.
    pub index: usize,
    /// How many steps this sweep has done before this one.
    pub order: usize,
    /// The rotation speed.
    pub omega: f64,
    /// The state this step started from (the previous step's end).
    pub start: State,
    /// The state after the recorded periods (the next step's start).
    pub end: State,
    /// The recorded stroboscopic points.
    pub section: PoincareSection,
    /// The section's classification.
    pub periodicity: Periodicity,
}

/// Work done by a sweep.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SweepSummary {
    /// Steps completed.
    pub steps: usize,
    /// Forcing periods integrated.
    pub periods: u64,
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Steps whose section was recorded from one settled cycle ([`StepEnding::Settled`]).
    pub from_cycle: usize,
    /// Speculations undone: one-cycle steps recorded again with every period because the next
    /// ω's transient did not settle quickly ([`Recording::Speculative`]).
    pub undone: usize,
}

/// A continuation sweep over ω of one parameter set.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// Model parameters (their ω is replaced by the grid's).
    pub params: Params,
    /// Integrator settings.
    pub integrator: IntegratorSettings,
    /// The grid and periods.
    pub settings: SweepSettings,
}

impl Sweep {
    /// Run the sweep in one direction from the rest state, calling `on_step` as each ω finishes.
    /// Cancellation is checked every forcing period.
    pub fn run(
        &self,
        direction: Direction,
        cancel: &CancelToken,
        on_step: impl FnMut(SweepStep),
    ) -> Result<SweepSummary, SimError> {
        self.run_from(direction, Rotor::initial_state(), cancel, on_step)
    }

    /// Run the sweep in one direction from `start` (e.g. a branch state of a coarser sweep).
    pub fn run_from(
        &self,
        direction: Direction,
        start: State,
        cancel: &CancelToken,
        mut on_step: impl FnMut(SweepStep),
    ) -> Result<SweepSummary, SimError> {
        self.run_from_detailed(direction, start, cancel, |step, _| on_step(step))
    }

    /// [`Sweep::run_from`], also saying how each ω ended ([`StepEnding`]).
    pub fn run_from_detailed(
        &self,
        direction: Direction,
        start: State,
        cancel: &CancelToken,
        on_step: impl FnMut(SweepStep, StepEnding),
    ) -> Result<SweepSummary, SimError> {
        self.run_recording(direction, start, self.settings.recording, cancel, on_step)
    }

    /// The unconditional one-cycle sweep ([`Recording::OneCycle`]), kept to show what the
    /// speculation's check guards against (see the test
    /// `one_cycle_recording_keeps_the_classification_where_the_steps_start_alike`).
    pub fn run_from_one_cycle(
        &self,
        direction: Direction,
        start: State,
        cancel: &CancelToken,
        on_step: impl FnMut(SweepStep, StepEnding),
    ) -> Result<SweepSummary, SimError> {
        self.run_recording(direction, start, Recording::OneCycle, cancel, on_step)
    }

    /// The sweep with each section recorded as `recording` says; the other `run` methods use
    /// the settings' [`SweepSettings::recording`].
    ///
    /// The speculation: once ω_n's transient has settled on a stable period-k orbit, its section
    /// is recorded from one cycle (about 200 periods fewer) and its hand-off y_{R mod k} differs
    /// from the full record's by about the settling tolerance (and the numerical stroboscopic
    /// map's own scatter, ~1e-8 from period to period). That difference matters only if the
    /// next ω's transient amplifies it: a transient that contracts onto a stable orbit shrinks
    /// every perturbation by |μ| per period and reaches the same orbit from either hand-off; a
    /// chaotic transient (or chaos itself) stretches it until it decides which of coexisting
    /// attractors is reached, and what is handed on further. So ω_n is only reported once
    /// ω_{n+1}'s transient, run from the speculative hand-off, has settled within
    /// [`QUICK_SETTLE_PERIODS`] periods. Otherwise — it did not settle (chaos, quasi-periodic
    /// motion, a period above 16) or settled late (a long chaotic or nearly neutral transient)
    /// — the speculation is undone: ω_n's section is recorded again from the simulation kept at
    /// its settle point with every period integrated, which is exactly the reference's record
    /// when ω_n started where the reference's did, and ω_{n+1} starts again from that hand-off.
    /// Steps are therefore reported one ω late; the wasted transient counts in the periods.
    pub fn run_recording(
        &self,
        direction: Direction,
        start: State,
        recording: Recording,
        cancel: &CancelToken,
        on_step: impl FnMut(SweepStep, StepEnding),
    ) -> Result<SweepSummary, SimError> {
        self.run_core(direction, start, recording, None, cancel, on_step)
            .map(|(summary, _)| summary)
    }

    /// The sweep loop. With `until = Some(ω)`, it stops at the first grid point at or beyond ω
    /// (after the speculation on the step before it has been decided) and returns the state that
    /// grid point's step starts from, else after the last grid point with its end state.
    fn run_core(
        &self,
        direction: Direction,
        start: State,
        recording: Recording,
        until: Option<f64>,
        cancel: &CancelToken,
        mut on_step: impl FnMut(SweepStep, StepEnding),
    ) -> Result<(SweepSummary, State), SimError> {
        /// A step recorded from one cycle, waiting for the next ω's transient.
        struct Pending {
            index: usize,
            order: usize,
            omega: f64,
            start: State,
            recorded: Recorded,
        }
        let s = &self.settings;
        let integrator = &self.integrator;
        let mut summary = SweepSummary::default();
        // Right-hand-side evaluations of simulations that were dropped (undone speculations).
        let mut dropped_evals = 0u64;
        let mut emit =
            |summary: &mut SweepSummary, index, order, omega, start, end, r: Recorded| {
                summary.steps += 1;
                summary.periods += r.periods as u64;
                summary.from_cycle += matches!(r.ending, StepEnding::Settled { .. }) as usize;
                on_step(
                    SweepStep {
                        direction,
                        index,
                        order,
                        omega,
                        start,
                        end,
                        periodicity: r.section.classify(DEFAULT_TOLERANCE),
                        section: r.section,
                    },
                    r.ending,
                );
            };
        let eps = until.map_or(0.0, |w| 1e-9 * w.abs().max(1.0));
        let reached = |w: f64| match (until, direction) {
            (None, _) => false,
            (Some(u), Direction::Up) => w >= u - eps,
            (Some(u), Direction::Down) => w <= u + eps,
        };
        let mut pending: Option<Pending> = None;
        let mut sim: Option<Simulation> = None;
        for (order, (index, omega)) in s.grid(direction).enumerate() {
            let sim = match &mut sim {
                Some(sim) => {
                    sim.set_omega(omega);
                    sim
                }
                None => sim.insert(Simulation::new(
                    &self.params.with_omega(omega),
                    integrator,
                    start,
                )),
            };
            let mut start = *sim.state();
            let mut transient = run_transient(sim, s, cancel)?;
            if let Some(p) = pending.take() {
                let quick = transient.1 && transient.0 <= QUICK_SETTLE_PERIODS;
                if quick {
                    emit(
                        &mut summary,
                        p.index,
                        p.order,
                        p.omega,
                        p.start,
                        start,
                        p.recorded,
                    );
                } else {
                    // Undo: record ω_n with every period from its settle point, then run this
                    // ω's transient again from that hand-off.
                    // Wasted: the one cycle recorded and this ω's transient.
                    let cycle_periods = p.recorded.periods - p.recorded.ending.transient();
                    summary.periods += (transient.0 + cycle_periods) as u64;
                    summary.undone += 1;
                    let Recorded {
                        ending,
                        settle_point,
                        ..
                    } = p.recorded;
                    let mut back = settle_point.ok_or_else(|| {
                        SimError::Internal("a speculative step without its settle point".into())
                    })?;
                    dropped_evals += sim.stats().rhs_evals - back.stats().rhs_evals;
                    let settled = (ending.transient(), true);
                    let full = record_section(&mut back, s, integrator, settled, false, cancel)?;
                    let end = *back.state();
                    emit(&mut summary, p.index, p.order, p.omega, p.start, end, full);
                    *sim = back;
                    sim.set_omega(omega);
                    start = *sim.state();
                    transient = run_transient(sim, s, cancel)?;
                }
            }
            if reached(omega) {
                summary.rhs_evals = dropped_evals + sim.stats().rhs_evals;
                return Ok((summary, start));
            }
            let one_cycle = match recording {
                Recording::EveryPeriod => false,
                Recording::OneCycle | Recording::Speculative => true,
            };
            let recorded = record_section(sim, s, integrator, transient, one_cycle, cancel)?;
            if recording == Recording::Speculative && recorded.settle_point.is_some() {
                pending = Some(Pending {
                    index,
                    order,
                    omega,
                    start,
                    recorded,
                });
            } else {
                emit(
                    &mut summary,
                    index,
                    order,
                    omega,
                    start,
                    *sim.state(),
                    recorded,
                );
            }
        }
        let end = sim.as_ref().map_or(start, |sim| *sim.state());
        if let Some(p) = pending.take() {
            // The last ω: no step follows that its hand-off could change.
            emit(
                &mut summary,
                p.index,
                p.order,
                p.omega,
                p.start,
                end,
                p.recorded,
            );
        }
        summary.rhs_evals = dropped_evals + sim.map_or(0, |s| s.stats().rhs_evals);
        Ok((summary, end))
    }

    /// The state a sweep in `direction` hands to ω: the state the sweep's step at the first grid
    /// point at or beyond ω starts from (exactly what the sweep's step at ω starts from, when ω
    /// is on the grid; the end of the last grid point when ω lies beyond the grid, and the
    /// start state — rest — before it). `progress(done, total)` is called after each grid point
    /// before ω.
    pub fn state_at(
        &self,
        direction: Direction,
        omega: f64,
        cancel: &CancelToken,
        progress: impl FnMut(usize, usize),
    ) -> Result<State, SimError> {
        self.state_at_recording(direction, omega, self.settings.recording, cancel, progress)
    }

    /// [`Sweep::state_at`] for a sweep recorded as `recording` says.
    fn state_at_recording(
        &self,
        direction: Direction,
        omega: f64,
        recording: Recording,
        cancel: &CancelToken,
        mut progress: impl FnMut(usize, usize),
    ) -> Result<State, SimError> {
        let s = &self.settings;
        let eps = 1e-9 * omega.abs().max(1.0);
        let total = s
            .grid(direction)
            .take_while(|&(_, w)| match direction {
                Direction::Up => w < omega - eps,
                Direction::Down => w > omega + eps,
            })
            .count();
        if total == 0 {
            return Ok(Rotor::initial_state());
        }
        let mut done = 0;
        self.run_core(
            direction,
            Rotor::initial_state(),
            recording,
            Some(omega),
            cancel,
            |_, _| {
                done += 1;
                progress(done, total);
            },
        )
        .map(|(_, state)| state)
    }

    /// Run the given directions concurrently, one thread each; `on_step` is called from those
    /// threads. Returns each direction's outcome in the order given.
    pub fn run_concurrently(
        &self,
        directions: &[Direction],
        cancel: &CancelToken,
        on_step: &(dyn Fn(SweepStep) + Sync),
    ) -> Vec<Result<SweepSummary, SimError>> {
        let starts = vec![Rotor::initial_state(); directions.len()];
        self.run_concurrently_from(directions, &starts, cancel, on_step)
    }

    /// [`Sweep::run_concurrently`] from rest, also saying how each ω ended.
    pub fn run_concurrently_detailed(
        &self,
        directions: &[Direction],
        cancel: &CancelToken,
        on_step: &(dyn Fn(SweepStep, StepEnding) + Sync),
    ) -> Vec<Result<SweepSummary, SimError>> {
        self.run_concurrently_recording(directions, self.settings.recording, cancel, on_step)
    }

    /// [`Sweep::run_concurrently_detailed`] with the sections recorded as `recording` says.
    pub fn run_concurrently_recording(
        &self,
        directions: &[Direction],
        recording: Recording,
        cancel: &CancelToken,
        on_step: &(dyn Fn(SweepStep, StepEnding) + Sync),
    ) -> Vec<Result<SweepSummary, SimError>> {
        std::thread::scope(|scope| {
            let handles: Vec<_> = directions
                .iter()
                .map(|&d| {
                    scope.spawn(move || {
                        let start = Rotor::initial_state();
                        self.run_recording(d, start, recording, cancel, on_step)
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|p| Err(SimError::from_panic(p))))
                .collect()
        })
    }

    /// [`Sweep::run_concurrently`] with a start state per direction.
    pub fn run_concurrently_from(
        &self,
        directions: &[Direction],
        starts: &[State],
        cancel: &CancelToken,
        on_step: &(dyn Fn(SweepStep) + Sync),
    ) -> Vec<Result<SweepSummary, SimError>> {
        std::thread::scope(|scope| {
            let handles: Vec<_> = directions
                .iter()
                .zip(starts)
                .map(|(&d, &start)| scope.spawn(move || self.run_from(d, start, cancel, on_step)))
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|p| Err(SimError::from_panic(p))))
                .collect()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn short_sweep(from: f64, to: f64, steps: usize) -> Sweep {
        Sweep {
            params: Params::PAPER,
            integrator: IntegratorSettings::default(),
            settings: SweepSettings {
                from,
                to,
                steps,
                transient_periods: 150,
                record_periods: 20,
                ..Default::default()
            },
        }
    }

    #[test]
    fn grid_covers_the_range_in_both_directions() {
        let s = SweepSettings::default();
        let up: Vec<_> = s.grid(Direction::Up).collect();
        let down: Vec<_> = s.grid(Direction::Down).collect();
        assert_eq!(up.len(), 451);
        assert_eq!(up[0], (0, 2.0));
        assert_eq!(up[450], (450, 6.5));
        assert!((up[160].1 - 3.6).abs() < 1e-12);
        assert_eq!(down[0], up[450]);
        assert_eq!(down[450], up[0]);
    }

    #[test]
    fn continuation_hands_the_final_state_to_the_next_step() {
        let sweep = short_sweep(3.6, 3.7, 3);
        let mut steps = Vec::new();
        sweep
            .run(Direction::Up, &CancelToken::new(), |s| steps.push(s))
            .unwrap();
        assert_eq!(steps.len(), 3);
        assert_eq!(steps[0].start, Rotor::initial_state());
        for w in steps.windows(2) {
            assert_eq!(w[1].start, w[0].end);
            assert!(w[1].omega > w[0].omega);
        }
    }

    #[test]
    fn up_and_down_agree_where_there_is_no_hysteresis() {
        let sweep = short_sweep(3.6, 4.3, 8);
        let results = std::sync::Mutex::new(Vec::new());
        let outcome = sweep.run_concurrently(&Direction::BOTH, &CancelToken::new(), &|s| {
            results.lock().unwrap().push(s)
        });
        assert!(outcome.iter().all(|r| r.is_ok()));
        let results = results.into_inner().unwrap();
        assert_eq!(results.len(), 16);
        for i in 0..8 {
            let find = |d| {
                results
                    .iter()
                    .find(|s| s.index == i && s.direction == d)
                    .unwrap()
            };
            let (up, down) = (find(Direction::Up), find(Direction::Down));
            assert_eq!(up.periodicity, Periodicity::Period(1), "ω = {}", up.omega);
            let (a, b) = (up.section.points[0], down.section.points[0]);
            println!("ω {:.2}: up {:?} down {:?}", up.omega, a, b);
            assert!((a.0 - b.0).abs() < 1e-6 && (a.1 - b.1).abs() < 1e-6);
        }
    }

    #[test]
    fn state_at_reproduces_the_sweeps_start_state() {
        let sweep = short_sweep(3.6, 3.7, 3);
        let mut steps = Vec::new();
        for d in Direction::BOTH {
            sweep
                .run(d, &CancelToken::new(), |s| steps.push(s))
                .unwrap();
        }
        for s in &steps {
            let state = sweep
                .state_at(s.direction, s.omega, &CancelToken::new(), |_, _| {})
                .unwrap();
            assert_eq!(state, s.start, "{} ω = {}", s.direction, s.omega);
        }
    }

    #[test]
    fn differing_branches_are_grouped_into_ranges() {
        let section = |r: &[f64]| PoincareSection {
            points: r.iter().map(|&x| (x, 0.0)).collect(),
        };
        let p1 = Periodicity::Period(1);
        let np = Periodicity::NotPeriodic;
        assert_eq!(
            Some(false),
            sections_differ(&section(&[0.9]), p1, &section(&[0.9 + 1e-5]), p1)
        );
        assert_eq!(
            Some(true),
            sections_differ(&section(&[0.9]), p1, &section(&[0.7]), p1)
        );
        assert_eq!(
            Some(true),
            sections_differ(&section(&[0.9]), p1, &section(&[0.5, 0.9]), np)
        );
        let chaos_a = section(&[0.5, 0.7, 1.0, 0.6]);
        let chaos_b = section(&[0.51, 0.99, 0.8]);
        assert_eq!(Some(false), sections_differ(&chaos_a, np, &chaos_b, np));
        assert_eq!(
            Some(true),
            sections_differ(&chaos_a, np, &section(&[0.2, 0.4]), np)
        );
        let s = SweepSettings {
            from: 1.0,
            to: 2.0,
            steps: 11,
            ..Default::default()
        };
        let t = Some(true);
        let f = Some(false);
        let d = [f, t, t, f, None, t, f, f, f, t, t];
        let unknown = Periodicity::Unknown;
        assert_eq!(
            sections_differ(&section(&[0.9]), unknown, &section(&[0.7]), p1),
            None
        );
        let r = hysteresis_ranges(&s, &d);
        assert_eq!(r.len(), 3);
        assert!((r[0].0 - 1.1).abs() < 1e-12 && (r[0].1 - 1.2).abs() < 1e-12);
        assert!((r[1].0 - 1.5).abs() < 1e-12 && (r[1].1 - 1.5).abs() < 1e-12);
        assert!((r[2].0 - 1.9).abs() < 1e-12 && (r[2].1 - 2.0).abs() < 1e-12);
    }

    #[test]
    fn cancelling_stops_a_sweep_inside_a_step() {
        let sweep = short_sweep(2.0, 6.5, 451);
        let cancel = CancelToken::new();
        let mut n = 0;
        let r = sweep.run(Direction::Up, &cancel, |_| {
            n += 1;
            if n == 2 {
                cancel.cancel();
            }
        });
        assert_eq!(r, Err(SimError::Cancelled));
        assert_eq!(n, 2);
    }

    /// Recording a settled stable orbit from one cycle gives the classification that recording
    /// every period gives, at every ω of the paper's up and down sweeps where the two sweeps'
    /// steps start from the same state (elsewhere a chaotic transient before a multistable
    /// window has amplified the settling tolerance into a different attractor: counted, printed).
    #[test]
    #[ignore]
    fn one_cycle_recording_keeps_the_classification_where_the_steps_start_alike() {
        let sweep = Sweep {
            params: Params::PAPER,
            integrator: IntegratorSettings::default(),
            settings: SweepSettings::default(),
        };
        let cancel = CancelToken::new();
        for d in Direction::BOTH {
            let mut before = Vec::new();
            let t0 = std::time::Instant::now();
            let a = sweep
                .run_recording(
                    d,
                    Rotor::initial_state(),
                    Recording::EveryPeriod,
                    &cancel,
                    |s, _| before.push((s.periodicity, s.start)),
                )
                .unwrap();
            let t_before = t0.elapsed();
            let mut after = Vec::new();
            let mut settled = 0;
            let t1 = std::time::Instant::now();
            let b = sweep
                .run_from_one_cycle(d, Rotor::initial_state(), &cancel, |s, e| {
                    after.push((s.periodicity, s.start));
                    settled += matches!(e, StepEnding::Settled { .. }) as usize;
                })
                .unwrap();
            let t_after = t1.elapsed();
            println!(
                "{d}: {} → {} periods, {t_before:.2?} → {t_after:.2?}, {settled} of 451 settled",
                a.periods, b.periods
            );
            let alike = |i: usize| (0..4).all(|c| (before[i].1[c] - after[i].1[c]).abs() < 1e-6);
            let diverged: Vec<_> = (0..before.len())
                .filter(|&i| !alike(i) && before[i].0 != after[i].0)
                .map(|i| (i, before[i].0, after[i].0))
                .collect();
            println!(
                "{d}: {} ω with other start states and classes: {diverged:?}",
                diverged.len()
            );
            let differ: Vec<_> = (0..before.len())
                .filter(|&i| alike(i) && before[i].0 != after[i].0)
                .map(|i| (i, before[i].0, after[i].0))
                .collect();
            assert!(differ.is_empty(), "{d}: {differ:?}");
        }
    }

    /// The classes a sweep of `sweep` in `d` finds, recorded as `recording` says, with its
    /// steps in order and its summary.
    fn classes(
        sweep: &Sweep,
        d: Direction,
        start: State,
        recording: Recording,
    ) -> (Vec<SweepStep>, SweepSummary) {
        let mut steps = Vec::new();
        let summary = sweep
            .run_recording(d, start, recording, &CancelToken::new(), |s, _| {
                steps.push(s)
            })
            .unwrap();
        (steps, summary)
    }

    /// Around the first period doubling (ω ≈ 4.56) the transients slow down (|μ| → 1), so some
    /// speculations are undone; the speculative sweep must classify every ω as the sweep that
    /// integrates every recorded period does, hand each step's end to the next, report the steps
    /// in order, and `state_at` must reproduce its start states.
    #[test]
    fn speculative_sweep_classifies_like_every_period_around_the_first_doubling() {
        let sweep = Sweep {
            params: Params::PAPER,
            integrator: IntegratorSettings::default(),
            settings: SweepSettings {
                from: 4.3,
                to: 4.75,
                steps: 46,
                ..Default::default()
            },
        };
        for d in Direction::BOTH {
            let (reference, r) = classes(&sweep, d, Rotor::initial_state(), Recording::EveryPeriod);
            let (fast, f) = classes(&sweep, d, Rotor::initial_state(), Recording::Speculative);
            println!(
                "{d}: {} → {} periods, {} from the cycle, {} undone",
                r.periods, f.periods, f.from_cycle, f.undone
            );
            assert!(f.from_cycle > 10 && f.undone >= 1, "{d}: {f:?}");
            assert!(f.periods < r.periods, "{d}: {f:?} vs {r:?}");
            assert_eq!(fast.len(), 46);
            for (i, (a, b)) in reference.iter().zip(&fast).enumerate() {
                assert_eq!(b.order, i);
                assert_eq!(a.index, b.index);
                assert_eq!(a.periodicity, b.periodicity, "{d} ω = {}", a.omega);
            }
            for w in fast.windows(2) {
                assert_eq!(w[1].start, w[0].end, "{d} ω = {}", w[1].omega);
            }
            for step in [&fast[5], &fast[25], &fast[45]] {
                let cancel = CancelToken::new();
                let state = sweep
                    .state_at_recording(d, step.omega, Recording::Speculative, &cancel, |_, _| {})
                    .unwrap();
                assert_eq!(state, step.start, "{d} ω = {}", step.omega);
            }
        }
    }

    /// The paper's up and down sweeps (902 ω) recorded speculatively (the default), against the
    /// sweep that integrates every recorded period. Not every class can be kept: at some ω the
    /// reference's own class is decided by rounding (a chaotic transient chooses between
    /// coexisting attractors), so any hand-off that is not bit for bit the reference's may change
    /// it. Those ω are found by running the reference again with g′, u, ζ or atol moved by a
    /// relative 1e-12 (24 ω of 902); the speculative sweep may differ from the reference only
    /// there (at 6 of them). About a minute: `cargo test --release -- --ignored
    /// speculative_sweep_changes_only`.
    #[test]
    #[ignore]
    fn speculative_sweep_changes_only_classes_a_nudge_changes() {
        let base = Sweep {
            params: Params::PAPER,
            integrator: IntegratorSettings::default(),
            settings: SweepSettings::default(),
        };
        let nudged = |name: &str, f: f64| {
            let mut s = base.clone();
            match name {
                "g" => s.params.g *= f,
                "u" => s.params.u *= f,
                "zeta" => s.params.zeta *= f,
                _ => s.integrator.atol *= f,
            }
            s
        };
        let nudges = [
            ("g", 1.0 + 1e-12),
            ("g", 1.0 - 1e-12),
            ("u", 1.0 + 1e-12),
            ("zeta", 1.0 + 1e-12),
            ("atol", 1.0 + 1e-12),
        ];
        for d in Direction::BOTH {
            let rest = Rotor::initial_state();
            let t = std::time::Instant::now();
            let (reference, r) = classes(&base, d, rest, Recording::EveryPeriod);
            let t_ref = t.elapsed();
            let t = std::time::Instant::now();
            let (fast, f) = classes(&base, d, rest, Recording::Speculative);
            let t_fast = t.elapsed();
            println!(
                "{d}: {} → {} periods ({:.2}×), {t_ref:.2?} → {t_fast:.2?}, {} from the cycle, {} undone",
                r.periods,
                f.periods,
                r.periods as f64 / f.periods as f64,
                f.from_cycle,
                f.undone
            );
            let differ = |other: &[SweepStep]| -> Vec<usize> {
                (0..reference.len())
                    .filter(|&i| reference[i].periodicity != other[i].periodicity)
                    .collect()
            };
            let mut fragile = std::collections::BTreeSet::new();
            for (name, factor) in nudges {
                let (moved, _) = classes(&nudged(name, factor), d, rest, Recording::EveryPeriod);
                let changed = differ(&moved);
                println!("{d}: {name} × {factor}: {} ω change class", changed.len());
                fragile.extend(changed);
            }
            let changed = differ(&fast);
            let omega = |i: &usize| format!("{:.2}", reference[*i].omega);
            println!(
                "{d}: {} ω decided by rounding: {:?}",
                fragile.len(),
                fragile.iter().map(omega).collect::<Vec<_>>()
            );
            println!(
                "{d}: recorded speculatively, {} ω change class: {:?}",
                changed.len(),
                changed.iter().map(omega).collect::<Vec<_>>()
            );
            let kept: Vec<String> = changed
                .iter()
                .filter(|i| !fragile.contains(i))
                .map(|i| {
                    format!(
                        "ω = {}: {} → {}",
                        omega(i),
                        reference[*i].periodicity,
                        fast[*i].periodicity
                    )
                })
                .collect();
            assert!(
                kept.is_empty(),
                "{d}: reproducible classes changed: {kept:?}"
            );
        }
    }
}
