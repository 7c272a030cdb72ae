//! Bifurcation sweeps by quasistatic continuation (the paper's Fig. 2).
//!
//! ω is stepped over a grid; at each ω the rotor runs `transient_periods` forcing periods and then
//! records `record_periods` stroboscopic points. The final state at one ω is the initial state at the
//! next, so the sweep follows one branch of attractors as a slowly changing speed would. Sweeping up
//! and down follows possibly different branches: where they differ the system is multistable
//! (hysteresis). The two directions are independent and run on two threads at once. The loop is
//! the one continuation engine ([`Continuation`]) in ω. Where an ω's transient runs in full
//! without settling, its class is decided by shooting from the record
//! ([`StepEnding::Shooting`]).

pub mod hysteresis;
pub mod settings;

#[cfg(test)]
mod tests;

pub use crate::analysis::continuation::SweepSummary;
pub(crate) use crate::analysis::continuation::record::stable_cycle_within;
pub use crate::analysis::continuation::record::{
    DEFAULT_RECORDING, QUICK_SETTLE_PERIODS, Recording, StepEnding,
};
pub use hysteresis::{hysteresis_ranges, sections_differ};
pub use settings::{
    Direction, MAX_RECORD_PERIODS, MAX_STEPS, MAX_TRANSIENT_PERIODS, SweepSettings,
};

use crate::analysis::contact::ContactStats;
use crate::analysis::continuation::{Carry, Continuation, ContinuationStep, OnFailure, Visit};
use crate::analysis::poincare::{Periodicity, PoincareSection};
use crate::model::{Param, Params, Rotor, State};
use crate::simulate::{CancelToken, IntegratorSettings, SimError};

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
    /// The contact statistics, rub regime and whirl of the recorded periods.
    pub contact: ContactStats,
}

impl SweepStep {
    /// The sweep's step in `direction` from the continuation's grid point, and how it ended.
    fn of(direction: Direction, step: ContinuationStep) -> (SweepStep, StepEnding) {
        let ContinuationStep {
            index,
            order,
            value,
            start,
            end,
            section,
            periodicity,
            ending,
            states: _,
            contact,
        } = step;
        let step = SweepStep {
            direction,
            index,
            order,
            omega: value,
            start,
            end,
            section,
            periodicity,
            contact,
        };
        (step, ending)
    }
}

/// How one sweep runs besides its settings: where it starts and how it records.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunOptions {
    /// The state the first ω starts from: rest by default (e.g. a branch state of a coarser
    /// sweep).
    pub start: State,
    /// How each section is recorded; `None` (the default) for the settings'
    /// [`SweepSettings::recording`].
    pub recording: Option<Recording>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            start: Rotor::initial_state(),
            recording: None,
        }
    }
}

impl RunOptions {
    /// From rest, recorded as `recording` says.
    pub fn recording(recording: Recording) -> RunOptions {
        RunOptions {
            recording: Some(recording),
            ..Default::default()
        }
    }

    /// From `start`, recorded as the settings say.
    pub fn from_state(start: State) -> RunOptions {
        RunOptions {
            start,
            ..Default::default()
        }
    }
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
    /// The continuation in ω this sweep runs in `direction` (stopping at `until`, see
    /// [`Continuation::until`]): the settings' grid, failures ending the run.
    pub fn continuation(
        &self,
        direction: Direction,
        options: RunOptions,
        until: Option<f64>,
    ) -> Continuation {
        Continuation {
            params: self.params,
            integrator: self.integrator,
            param: Param::Omega,
            settings: self.settings,
            direction,
            start: options.start,
            recording: options.recording.unwrap_or(self.settings.recording),
            carry: Carry::InPlace,
            on_failure: OnFailure::Stop,
            until,
            keep_states: false,
        }
    }

    /// Run the sweep in one direction as `options` say, calling `on_step` as each ω is decided
    /// (one ω late when recorded speculatively, see [`Recording::Speculative`]) with how it ended.
    /// Cancellation is checked every forcing period.
    pub fn run_with(
        &self,
        direction: Direction,
        options: RunOptions,
        cancel: &CancelToken,
        mut on_step: impl FnMut(SweepStep, StepEnding),
    ) -> Result<SweepSummary, SimError> {
        self.continuation(direction, options, None)
            .run(cancel, |visit| {
                if let Visit::Step(step) = visit {
                    let (step, ending) = SweepStep::of(direction, step);
                    on_step(step, ending);
                }
                Ok(())
            })
            .map(|(summary, _)| summary)
    }

    /// Run the sweep in one direction from the rest state, calling `on_step` as each ω finishes.
    pub fn run(
        &self,
        direction: Direction,
        cancel: &CancelToken,
        mut on_step: impl FnMut(SweepStep),
    ) -> Result<SweepSummary, SimError> {
        self.run_with(direction, RunOptions::default(), cancel, |step, _| {
            on_step(step)
        })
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
        self.continuation(direction, RunOptions::recording(recording), Some(omega))
            .run(cancel, |_| {
                done += 1;
                progress(done, total);
                Ok(())
            })
            .map(|(_, state)| state)
    }

    /// Run one sweep per `(direction, options)` concurrently, one thread each; `on_step` is
    /// called from those threads. Returns each sweep's outcome in the order given.
    pub fn run_concurrently_with(
        &self,
        runs: &[(Direction, RunOptions)],
        cancel: &CancelToken,
        on_step: &(dyn Fn(SweepStep, StepEnding) + Sync),
    ) -> Vec<Result<SweepSummary, SimError>> {
        std::thread::scope(|scope| {
            let handles: Vec<_> = runs
                .iter()
                .map(|&(d, options)| {
                    scope.spawn(move || self.run_with(d, options, cancel, on_step))
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|p| Err(SimError::from_panic(p))))
                .collect()
        })
    }

    /// [`Sweep::run_concurrently_with`] from rest, recorded as the settings say.
    pub fn run_concurrently(
        &self,
        directions: &[Direction],
        cancel: &CancelToken,
        on_step: &(dyn Fn(SweepStep) + Sync),
    ) -> Vec<Result<SweepSummary, SimError>> {
        let runs: Vec<_> = directions
            .iter()
            .map(|&d| (d, RunOptions::default()))
            .collect();
        self.run_concurrently_with(&runs, cancel, &|step, _| on_step(step))
    }

    /// [`Sweep::run_concurrently_with`] from rest, recorded as the settings say, also saying how
    /// each ω ended.
    pub fn run_concurrently_detailed(
        &self,
        directions: &[Direction],
        cancel: &CancelToken,
        on_step: &(dyn Fn(SweepStep, StepEnding) + Sync),
    ) -> Vec<Result<SweepSummary, SimError>> {
        self.run_concurrently_recording(directions, self.settings.recording, cancel, on_step)
    }

    /// [`Sweep::run_concurrently_with`] from rest with the sections recorded as `recording` says.
    pub fn run_concurrently_recording(
        &self,
        directions: &[Direction],
        recording: Recording,
        cancel: &CancelToken,
        on_step: &(dyn Fn(SweepStep, StepEnding) + Sync),
    ) -> Vec<Result<SweepSummary, SimError>> {
        let runs: Vec<_> = directions
            .iter()
            .map(|&d| (d, RunOptions::recording(recording)))
            .collect();
        self.run_concurrently_with(&runs, cancel, on_step)
    }

    /// [`Sweep::run_concurrently_with`] with a start state per direction, recorded as the
    /// settings say.
    pub fn run_concurrently_from(
        &self,
        directions: &[Direction],
        starts: &[State],
        cancel: &CancelToken,
        on_step: &(dyn Fn(SweepStep) + Sync),
    ) -> Vec<Result<SweepSummary, SimError>> {
        let runs: Vec<_> = directions
            .iter()
            .zip(starts)
            .map(|(&d, &start)| (d, RunOptions::from_state(start)))
            .collect();
        self.run_concurrently_with(&runs, cancel, &|step, _| on_step(step))
    }
}
