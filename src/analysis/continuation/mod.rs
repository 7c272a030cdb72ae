//! The quasistatic continuation: the one loop over a parameter grid that the bifurcation sweep
//! ([`crate::analysis::sweep::Sweep`]) and every row of the chaos atlas
//! ([`crate::analysis::atlas::Atlas::row`]) run, so an atlas row in ω is the sweep by
//! construction.
//!
//! One model parameter p ([`Param`]) is stepped over the grid p_i = from + i (to − from)/(steps −
//! 1), visited up or down ([`Direction`]). At each p_i the rotor runs its transient (at most
//! `transient_periods` forcing periods, ending early once settled, [`Simulation::settle`]),
//! records `record_periods` stroboscopic points ([`Recording`]; where the transient ran in full
//! without settling, the orbit the record converges to by shooting, [`StepEnding::Shooting`]),
//! and hands its final state (the rotor's, also there) to p_{i+1}, so the continuation follows
//! one branch of attractors as a slowly changing parameter would. The state is carried at the period boundary, where the forcing phase ωt is 0: ω is
//! changed in the running simulation ([`Simulation::set_omega`]); any other parameter starts a
//! new simulation from the carried state ([`Carry`]). After a failed grid point the run either
//! ends ([`OnFailure::Stop`], the sweep) or restarts from rest at the next one
//! ([`OnFailure::RestartFromRest`], the atlas).

pub mod record;
pub(crate) mod shooting;

use crate::analysis::contact::ContactStats;
use crate::analysis::poincare::{DEFAULT_TOLERANCE, Periodicity, PoincareSection};
use crate::analysis::sweep::{Direction, SweepSettings};
use crate::model::{Param, Params, Rotor, State};
use crate::simulate::{CancelToken, IntegratorSettings, SimError, Simulation};
use record::{
    QUICK_SETTLE_PERIODS, Recorded, Recording, StepEnding, record_section, run_transient,
};

/// What a continuation does after a grid point's integration failed (cancellation always ends
/// the run with [`SimError::Cancelled`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OnFailure {
    /// The run ends with the error.
    Stop,
    /// The failure is handed on ([`Visit::Failed`]) and the continuation restarts from rest
    /// ([`Rotor::initial_state`]) at the next grid point. Needs a recording that decides each
    /// point at once (not [`Recording::Speculative`]).
    RestartFromRest,
}

/// How the state is carried from one grid point to the next.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Carry {
    /// ω is changed in the running simulation ([`Simulation::set_omega`], which keeps the
    /// integrator's step size); any other parameter starts a new simulation from the state.
    InPlace,
    /// Every grid point starts a new simulation from the carried state, whatever the parameter.
    Rebuild,
}

/// Work done by a continuation (a sweep).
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
    /// grid point's transient did not settle quickly ([`Recording::Speculative`]).
    pub undone: usize,
    /// Steps whose class shooting decided ([`StepEnding::Shooting`]).
    pub from_shooting: usize,
}

/// One quasistatic continuation: everything its loop needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Continuation {
    /// The model; `param` is replaced by each grid value.
    pub params: Params,
    pub integrator: IntegratorSettings,
    /// The parameter stepped.
    pub param: Param,
    /// The grid (`from`, `to`, `steps`, here values of `param`) and what runs at each grid point
    /// (`transient_periods`, `settle_tolerance`, `record_periods`). Its `recording` is not read:
    /// [`Continuation::recording`] says how sections are recorded.
    pub settings: SweepSettings,
    pub direction: Direction,
    /// The state the first grid point starts from.
    pub start: State,
    pub recording: Recording,
    pub carry: Carry,
    pub on_failure: OnFailure,
    /// Stop at the first grid point at or beyond this value (within 1e-9·max(1, |value|)), after
    /// the speculation on the point before it has been decided, returning the state that point
    /// starts from; `None` runs the whole grid.
    pub until: Option<f64>,
    /// Keep the recorded full states ([`ContinuationStep::states`]), not only their (r, ṙ):
    /// the orbit family's seeds compare whole states to find a period.
    pub keep_states: bool,
}

/// One grid point the continuation recorded.
#[derive(Clone, Debug, PartialEq)]
pub struct ContinuationStep {
    /// Index of the value in the grid (0 = `from`), independent of the direction.
    pub index: usize,
    /// How many grid points this continuation has visited before this one.
    pub order: usize,
    /// The parameter's value.
    pub value: f64,
    /// The state this point started from (the previous point's end).
    pub start: State,
    /// The state after the recorded periods (the next point's start).
    pub end: State,
    /// The recorded stroboscopic points.
    pub section: PoincareSection,
    /// With [`Continuation::keep_states`]: the state where the record started, then after each
    /// recorded period (`record_periods + 1` states; on a cycle recorded once, its states
    /// repeated as the section's points are); else empty.
    pub states: Vec<State>,
    /// The section's classification ([`PoincareSection::classify`] at [`DEFAULT_TOLERANCE`]),
    /// or for a point decided by shooting ([`StepEnding::Shooting`]) the orbit's least period
    /// (its points can lie closer than the tolerance just past a period doubling).
    pub periodicity: Periodicity,
    /// How the point ended.
    pub ending: StepEnding,
    /// The contact statistics, rub regime and whirl of the recorded periods (the last
    /// [`crate::analysis::contact::CONTACT_PERIODS`] of them, or the cycle recorded once).
    pub contact: ContactStats,
}

/// A grid point whose integration failed ([`OnFailure::RestartFromRest`]).
#[derive(Clone, Debug, PartialEq)]
pub struct FailedStep {
    pub index: usize,
    pub order: usize,
    pub value: f64,
    /// The state the point started from.
    pub start: State,
    pub error: SimError,
}

/// What a continuation hands its caller at each grid point, in the order the points are decided.
#[derive(Clone, Debug, PartialEq)]
// Handed to the caller once per grid point and taken apart at once: the size costs a move.
#[allow(clippy::large_enum_variant)]
pub enum Visit {
    Step(ContinuationStep),
    Failed(FailedStep),
}

/// What one grid point's run left to do. Returned once per grid point and taken apart at once, so
/// the large variant costs a move, not memory.
#[allow(clippy::large_enum_variant)]
enum Outcome {
    /// The point is `until`: stop, handing on the state it starts from.
    Reached(State),
    /// Recorded and decided: report it.
    Recorded {
        start: State,
        end: State,
        recorded: Recorded,
    },
    /// Recorded from one cycle, waiting for the next point's transient.
    Pending,
}

/// A step recorded from one cycle, waiting for the next grid point's transient.
struct Pending {
    index: usize,
    order: usize,
    value: f64,
    start: State,
    recorded: Recorded,
}

/// The loop's state besides the simulation.
struct Run<'c, F> {
    c: &'c Continuation,
    cancel: &'c CancelToken,
    on_visit: F,
    summary: SweepSummary,
    /// Right-hand-side evaluations of simulations no longer running (replaced, restarted or
    /// dropped with an undone speculation).
    finished_evals: u64,
    /// The state a new simulation starts from: `start`, or rest after a failure.
    from: State,
    pending: Option<Pending>,
}

impl Continuation {
    /// Run the continuation, calling `on_visit` as each grid point is decided (an error from it
    /// ends the run with that error). Returns the work done and the state the continuation ends
    /// in: the last grid point's end, or with `until` the state the point reached starts from.
    /// Cancellation is checked every forcing period.
    pub fn run(
        &self,
        cancel: &CancelToken,
        on_visit: impl FnMut(Visit) -> Result<(), SimError>,
    ) -> Result<(SweepSummary, State), SimError> {
        if self.on_failure == OnFailure::RestartFromRest && self.recording == Recording::Speculative
        {
            return Err(SimError::Internal(
                "a continuation that restarts after a failure cannot record speculatively".into(),
            ));
        }
        let mut run = Run {
            c: self,
            cancel,
            on_visit,
            summary: SweepSummary::default(),
            finished_evals: 0,
            from: self.start,
            pending: None,
        };
        let mut sim: Option<Simulation> = None;
        for (order, (index, value)) in self.settings.grid(self.direction).enumerate() {
            if let Some(start) = run.point(&mut sim, order, index, value)? {
                run.summary.rhs_evals = run.evals(&sim);
                return Ok((run.summary, start));
            }
        }
        run.finish(sim)
    }

    /// Whether the grid value `w` is at or beyond `until`.
    fn reached(&self, w: f64) -> bool {
        let eps = self.until.map_or(0.0, |w| 1e-9 * w.abs().max(1.0));
        match (self.until, self.direction) {
            (None, _) => false,
            (Some(u), Direction::Up) => w >= u - eps,
            (Some(u), Direction::Down) => w <= u + eps,
        }
    }
}

impl<F: FnMut(Visit) -> Result<(), SimError>> Run<'_, F> {
    /// Grid point `index` (value `value`, the `order`-th visited): run, record and report it, or
    /// its failure. `Some(start)` when it is `until`.
    fn point(
        &mut self,
        slot: &mut Option<Simulation>,
        order: usize,
        index: usize,
        value: f64,
    ) -> Result<Option<State>, SimError> {
        let params = self.c.param.with(&self.c.params, value);
        let sim = self.enter(slot, &params, value);
        let start = *sim.state();
        match self.advance(sim, &params, order, index, value, start) {
            Ok(Outcome::Reached(start)) => Ok(Some(start)),
            Ok(Outcome::Recorded {
                start,
                end,
                recorded,
            }) => {
                self.emit(index, order, value, start, end, recorded)?;
                Ok(None)
            }
            Ok(Outcome::Pending) => Ok(None),
            Err(SimError::Cancelled) => Err(SimError::Cancelled),
            Err(error) if self.c.on_failure == OnFailure::Stop => Err(error),
            Err(error) => {
                // Restart from rest at the next grid point.
                self.finished_evals += sim.stats().rhs_evals;
                *slot = None;
                self.from = Rotor::initial_state();
                (self.on_visit)(Visit::Failed(FailedStep {
                    index,
                    order,
                    value,
                    start,
                    error,
                }))?;
                Ok(None)
            }
        }
    }

    /// The simulation at `value`: the running one with the parameter moved, or a new one from
    /// [`Run::from`].
    fn enter<'s>(
        &mut self,
        slot: &'s mut Option<Simulation>,
        params: &Params,
        value: f64,
    ) -> &'s mut Simulation {
        match slot {
            Some(sim) => {
                self.move_to(sim, params, value);
                sim
            }
            None => slot.insert(Simulation::new(params, &self.c.integrator, self.from)),
        }
    }

    /// Carry `sim`'s state to the parameter value `value` (`params`), as [`Carry`] says.
    fn move_to(&mut self, sim: &mut Simulation, params: &Params, value: f64) {
        match (self.c.carry, self.c.param) {
            (Carry::InPlace, Param::Omega) => sim.set_omega(value),
            _ => {
                self.finished_evals += sim.stats().rhs_evals;
                *sim = Simulation::new(params, &self.c.integrator, *sim.state());
            }
        }
    }

    /// The transient and the record at one grid point, deciding the speculation on the point
    /// before (reported here, before this point).
    fn advance(
        &mut self,
        sim: &mut Simulation,
        params: &Params,
        order: usize,
        index: usize,
        value: f64,
        start: State,
    ) -> Result<Outcome, SimError> {
        let (c, cancel) = (self.c, self.cancel);
        let s = &c.settings;
        let mut start = start;
        let mut transient = run_transient(sim, s, cancel)?;
        if let Some(p) = self.pending.take() {
            let quick = transient.1 && transient.0 <= QUICK_SETTLE_PERIODS;
            if quick {
                self.emit(p.index, p.order, p.value, p.start, start, p.recorded)?;
            } else {
                *sim = self.undo(sim, p, transient.0)?;
                self.move_to(sim, params, value);
                start = *sim.state();
                transient = run_transient(sim, s, cancel)?;
            }
        }
        if c.reached(value) {
            return Ok(Outcome::Reached(start));
        }
        let one_cycle = match c.recording {
            Recording::EveryPeriod => false,
            Recording::OneCycle | Recording::Speculative => true,
        };
        let recorded = record_section(
            sim,
            s,
            &c.integrator,
            transient,
            one_cycle,
            c.keep_states,
            cancel,
        )?;
        if c.recording == Recording::Speculative && recorded.settle_point.is_some() {
            self.pending = Some(Pending {
                index,
                order,
                value,
                start,
                recorded,
            });
            return Ok(Outcome::Pending);
        }
        Ok(Outcome::Recorded {
            start,
            end: *sim.state(),
            recorded,
        })
    }

    /// Undo the speculation `p` after the next point's transient of `transient` periods (run on
    /// `sim`) did not settle quickly: record `p` with every period from its settle point, report
    /// it, and return the simulation at its end (the hand-off the next point starts again from).
    fn undo(
        &mut self,
        sim: &Simulation,
        p: Pending,
        transient: usize,
    ) -> Result<Simulation, SimError> {
        let (c, cancel) = (self.c, self.cancel);
        // Wasted: the one cycle recorded and this point's transient.
        let cycle_periods = p.recorded.periods - p.recorded.ending.transient();
        self.summary.periods += (transient + cycle_periods) as u64;
        self.summary.undone += 1;
        let Recorded {
            ending,
            settle_point,
            ..
        } = p.recorded;
        let mut back = settle_point.ok_or_else(|| {
            SimError::Internal("a speculative step without its settle point".into())
        })?;
        self.finished_evals = self.finished_evals + sim.stats().rhs_evals - back.stats().rhs_evals;
        let settled = (ending.transient(), true);
        let full = record_section(
            &mut back,
            &c.settings,
            &c.integrator,
            settled,
            false,
            c.keep_states,
            cancel,
        )?;
        let end = *back.state();
        self.emit(p.index, p.order, p.value, p.start, end, full)?;
        Ok(back)
    }

    /// Count a recorded grid point in the summary and report it.
    fn emit(
        &mut self,
        index: usize,
        order: usize,
        value: f64,
        start: State,
        end: State,
        r: Recorded,
    ) -> Result<(), SimError> {
        self.summary.steps += 1;
        self.summary.periods += r.periods as u64;
        self.summary.from_cycle += matches!(r.ending, StepEnding::Settled { .. }) as usize;
        self.summary.from_shooting += r.ending.shot_period().is_some() as usize;
        (self.on_visit)(Visit::Step(ContinuationStep {
            index,
            order,
            value,
            start,
            end,
            periodicity: match r.ending.shot_period() {
                Some(k) => Periodicity::Period(k),
                None => r.section.classify(DEFAULT_TOLERANCE),
            },
            section: r.section,
            states: r.states,
            ending: r.ending,
            contact: r.contact,
        }))
    }

    /// Right-hand-side evaluations so far, with those of the running simulation.
    fn evals(&self, sim: &Option<Simulation>) -> u64 {
        self.finished_evals + sim.as_ref().map_or(0, |s| s.stats().rhs_evals)
    }

    /// After the last grid point: report a pending speculation (no point follows that its
    /// hand-off could change) and return the summary and the end state.
    fn finish(mut self, sim: Option<Simulation>) -> Result<(SweepSummary, State), SimError> {
        let end = sim.as_ref().map_or(self.from, |sim| *sim.state());
        if let Some(p) = self.pending.take() {
            self.emit(p.index, p.order, p.value, p.start, end, p.recorded)?;
        }
        self.summary.rhs_evals = self.evals(&sim);
        Ok((self.summary, end))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A continuation in ζ from 0 at u = 0.1 (the rotor without damping diverges at the first
    /// points, as in the atlas ζ × u), with a short transient and record.
    fn in_zeta(on_failure: OnFailure) -> Continuation {
        Continuation {
            params: Params {
                u: 0.1,
                ..Params::PAPER
            },
            integrator: IntegratorSettings::default(),
            param: Param::Zeta,
            settings: SweepSettings {
                from: 0.0,
                to: 0.3,
                steps: 8,
                transient_periods: 100,
                record_periods: 10,
                ..Default::default()
            },
            direction: Direction::Up,
            start: Rotor::initial_state(),
            recording: Recording::EveryPeriod,
            carry: Carry::InPlace,
            on_failure,
            until: None,
            keep_states: false,
        }
    }

    fn visits(c: &Continuation) -> (Result<(SweepSummary, State), SimError>, Vec<Visit>) {
        let mut visits = Vec::new();
        let r = c.run(&CancelToken::new(), |v| {
            visits.push(v);
            Ok(())
        });
        (r, visits)
    }

    #[test]
    fn a_failed_point_ends_the_run_or_restarts_from_rest_as_asked() {
        let (restarted, all) = visits(&in_zeta(OnFailure::RestartFromRest));
        let (summary, _) = restarted.unwrap();
        assert_eq!(all.len(), 8);
        let first_failure = all
            .iter()
            .position(|v| matches!(v, Visit::Failed(_)))
            .expect("ζ = 0 diverges");
        let steps = all.iter().filter(|v| matches!(v, Visit::Step(_))).count();
        assert!(steps > 0 && summary.steps == steps, "{summary:?}");
        for (n, pair) in all.windows(2).enumerate() {
            let start = match &pair[1] {
                Visit::Step(s) => s.start,
                Visit::Failed(f) => f.start,
            };
            match &pair[0] {
                Visit::Failed(_) => assert_eq!(start, Rotor::initial_state(), "after {n}"),
                Visit::Step(s) => assert_eq!(start, s.end, "after {n}"),
            }
        }
        let Visit::Failed(failed) = &all[first_failure] else {
            unreachable!()
        };
        let (stopped, before) = visits(&in_zeta(OnFailure::Stop));
        assert_eq!(stopped, Err(failed.error.clone()));
        assert_eq!(before[..], all[..first_failure]);
    }

    #[test]
    fn a_restarting_continuation_refuses_to_speculate() {
        let mut c = in_zeta(OnFailure::RestartFromRest);
        c.recording = Recording::Speculative;
        let (r, all) = visits(&c);
        assert!(matches!(r, Err(SimError::Internal(_))), "{r:?}");
        assert!(all.is_empty());
    }

    /// Rebuilding the simulation at every point is what carrying a parameter other than ω does:
    /// the two give the same steps bit for bit.
    #[test]
    fn carrying_a_parameter_other_than_omega_rebuilds_the_simulation() {
        let mut c = in_zeta(OnFailure::RestartFromRest);
        c.settings.from = 0.2;
        c.settings.steps = 3;
        let (a, in_place) = visits(&c);
        c.carry = Carry::Rebuild;
        let (b, rebuilt) = visits(&c);
        assert_eq!(a.unwrap(), b.unwrap());
        assert_eq!(in_place, rebuilt);
        assert_eq!(in_place.len(), 3);
    }

    #[test]
    fn an_error_from_the_caller_ends_the_run_with_it() {
        let mut c = in_zeta(OnFailure::Stop);
        c.settings.from = 0.2;
        let mut n = 0;
        let r = c.run(&CancelToken::new(), |_| {
            n += 1;
            Err(SimError::Cancelled)
        });
        assert_eq!((r, n), (Err(SimError::Cancelled), 1));
    }

    #[test]
    fn kept_states_are_the_record_s_start_and_each_period_s_end_and_match_the_section() {
        use crate::model::radius_and_rate;
        let mut c = in_zeta(OnFailure::RestartFromRest);
        c.params.zeta = 0.6;
        c.settings.from = 0.5;
        c.settings.to = 0.7;
        c.keep_states = true;
        let (result, seen) = visits(&c);
        result.unwrap();
        let steps: Vec<&ContinuationStep> = seen
            .iter()
            .filter_map(|v| match v {
                Visit::Step(s) => Some(s),
                Visit::Failed(_) => None,
            })
            .collect();
        assert_eq!(steps.len(), c.settings.steps);
        for s in steps {
            assert_eq!(s.states.len(), c.settings.record_periods + 1);
            // After each recorded period: the section's point, and the last is the hand-off.
            for (y, p) in s.states[1..].iter().zip(&s.section.points) {
                assert_eq!(radius_and_rate(y), *p);
            }
            assert_eq!(s.states.last(), Some(&s.end));
        }
        // Not asked for: nothing kept.
        c.keep_states = false;
        let (_, seen) = visits(&c);
        assert!(seen.iter().all(|v| match v {
            Visit::Step(s) => s.states.is_empty(),
            Visit::Failed(_) => true,
        }));
    }
}
