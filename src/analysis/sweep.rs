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
    /// points are that orbit's k stroboscopic points (one more cycle integrated, then repeated;
    /// [`Sweep::run_from_one_cycle`] only).
    Settled { period: usize, after: usize },
    /// The transient ended early after `after` periods (the motion repeated), and every recorded
    /// period was integrated.
    SettledEarly { after: usize },
    /// The whole transient ran and every recorded period was integrated.
    FullTransient { periods: usize },
}

/// One ω of a sweep: the transient (ending early once settled, see [`Simulation::settle`]),
/// then the recorded section. Once the transient has settled on a period-k orbit (and
/// `one_cycle`), one more cycle of k periods is integrated and the section is that cycle's points
/// repeated: the recorded point i is y_{i mod k} — what integrating every period would give to
/// within the settling tolerance, since the cycle repeats to it. The state then handed on is the
/// cycle's point where the full record would have ended (y_{R mod k}, R = record_periods).
/// Returns the section, how it ended and the periods integrated.
fn record_step(
    sim: &mut Simulation,
    s: &SweepSettings,
    integrator: &IntegratorSettings,
    one_cycle: bool,
    cancel: &CancelToken,
) -> Result<(PoincareSection, StepEnding, usize), SimError> {
    let transient = sim.settle(s.transient_periods, s.settle_tolerance, cancel)?;
    if one_cycle
        && s.settle_tolerance > 0.0
        && transient < s.transient_periods
        && let Some((cycle, trial)) = stable_cycle(sim, s, integrator, cancel)?
    {
        let k = cycle.len();
        let r = s.record_periods;
        let points = (1..=r).map(|i| radius_and_rate(&cycle[i % k])).collect();
        *sim = trial;
        sim.run_periods(r % k, cancel)?;
        return Ok((
            PoincareSection { points },
            StepEnding::Settled {
                period: k,
                after: transient,
            },
            transient + k + r % k,
        ));
    }
    let section = PoincareSection::record(sim, 0, s.record_periods, cancel)?;
    Ok((
        section,
        StepEnding::FullTransient { periods: transient },
        transient + s.record_periods,
    ))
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
    let mut trial = sim.clone();
    let y0 = *trial.state();
    let scale = 10.0 * s.settle_tolerance * (1.0 + y0.iter().fold(0.0f64, |m, v| m.max(v.abs())));
    let mut cycle = vec![y0];
    for j in 1..=SETTLE_MAX_PERIOD.min(s.record_periods) {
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
        self.run_impl(direction, start, cancel, false, on_step)
    }

    /// The faster sweep: once a transient has settled on a stable period-k orbit, the recorded
    /// points are that orbit's k points (see [`StepEnding::Settled`]) instead of `record_periods`
    /// more periods (about a third fewer periods on the paper's sweep). Not the default: the
    /// state handed to the next ω then differs from the full record's at the settling tolerance,
    /// and where a chaotic transient decides between coexisting attractors that changes which one
    /// the branch reaches (10 of the paper's 451 upward ω, all in its multistable windows; see
    /// the test `one_cycle_recording_keeps_the_classification_where_the_steps_start_alike`).
    pub fn run_from_one_cycle(
        &self,
        direction: Direction,
        start: State,
        cancel: &CancelToken,
        on_step: impl FnMut(SweepStep, StepEnding),
    ) -> Result<SweepSummary, SimError> {
        self.run_impl(direction, start, cancel, true, on_step)
    }

    fn run_impl(
        &self,
        direction: Direction,
        start: State,
        cancel: &CancelToken,
        one_cycle: bool,
        mut on_step: impl FnMut(SweepStep, StepEnding),
    ) -> Result<SweepSummary, SimError> {
        let s = &self.settings;
        let mut summary = SweepSummary::default();
        let mut sim: Option<Simulation> = None;
        for (order, (index, omega)) in s.grid(direction).enumerate() {
            let sim = match &mut sim {
                Some(sim) => {
                    sim.set_omega(omega);
                    sim
                }
                None => sim.insert(Simulation::new(
                    &self.params.with_omega(omega),
                    &self.integrator,
                    start,
                )),
            };
            let start = *sim.state();
            let (section, ending, periods) =
                record_step(sim, s, &self.integrator, one_cycle, cancel)?;
            summary.steps += 1;
            summary.periods += periods as u64;
            on_step(
                SweepStep {
                    direction,
                    index,
                    order,
                    omega,
                    start,
                    end: *sim.state(),
                    periodicity: section.classify(DEFAULT_TOLERANCE),
                    section,
                },
                ending,
            );
        }
        summary.rhs_evals = sim.map_or(0, |s| s.stats().rhs_evals);
        Ok(summary)
    }

    /// The state a sweep in `direction` hands to ω: the final state of the last grid point before ω
    /// (exactly what the sweep's step at ω starts from, when ω is on the grid). `progress(done,
    /// total)` is called after each grid point.
    pub fn state_at(
        &self,
        direction: Direction,
        omega: f64,
        cancel: &CancelToken,
        mut progress: impl FnMut(usize, usize),
    ) -> Result<State, SimError> {
        let s = &self.settings;
        let eps = 1e-9 * omega.abs().max(1.0);
        let before: Vec<f64> = s
            .grid(direction)
            .map(|(_, w)| w)
            .take_while(|&w| match direction {
                Direction::Up => w < omega - eps,
                Direction::Down => w > omega + eps,
            })
            .collect();
        let Some(&first) = before.first() else {
            return Ok(Rotor::initial_state());
        };
        let mut sim = Simulation::new(
            &self.params.with_omega(first),
            &self.integrator,
            Rotor::initial_state(),
        );
        for (k, &w) in before.iter().enumerate() {
            if k > 0 {
                sim.set_omega(w);
            }
            record_step(&mut sim, s, &self.integrator, false, cancel)?;
            progress(k + 1, before.len());
        }
        Ok(*sim.state())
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
        std::thread::scope(|scope| {
            let handles: Vec<_> = directions
                .iter()
                .map(|&d| {
                    scope.spawn(move || {
                        self.run_from_detailed(d, Rotor::initial_state(), cancel, on_step)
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
                .run_from_detailed(d, Rotor::initial_state(), &cancel, |s, _| {
                    before.push((s.periodicity, s.start))
                })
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
}
