//! A chaos atlas: the character of the motion over a grid of two model parameters (x, y).
//!
//! Each y row is a quasistatic continuation in x, run by the bifurcation sweep's own engine
//! ([`crate::analysis::continuation::Continuation`], [`Atlas::row_continuation`]): at x_i the
//! rotor settles for at most `transient_periods` forcing periods ([`Simulation::settle`]), records `record_periods`
//! stroboscopic points, and hands its final state to x_{i+1}. So a cell follows the branch of
//! attractors the bifurcation diagram follows (`direction` up or down in x). When x is ω the
//! continuation is the sweep's own (`Simulation::set_omega` between points); for any other
//! parameter the state is carried into a simulation with the new parameter value at the period
//! boundary, where the forcing phase ωt is 0, so nothing else changes.
//!
//! Per cell: the class, the stroboscopic r range, and on request the largest Lyapunov exponent λ
//! and the 0-1 test's K, both computed from the state the continuation reached at the cell (as
//! `k-sweep` does), and the contact figures of the recorded periods ([`CellContact`]: the
//! fraction of the time in contact, the deepest penetration r − 1, the rub regime and the whirl,
//! the continuation step's own [`ContactStats`], so they cost no integration). A map shows one
//! [`AtlasField`] of every cell: the class, or one of the contact figures. The class is decided
//! as follows ([`classify`]):
//!
//! - **periodic** (period k ≤ 16): the stroboscopic section repeats with period k within
//!   [`DEFAULT_TOLERANCE`](crate::analysis::poincare::DEFAULT_TOLERANCE)
//!   ([`PoincareSection::classify`](crate::analysis::poincare::PoincareSection::classify)),
//!   or, where the cell's transient ran in full without settling, the least period of the
//!   stable orbit Newton finds the record converging to (the continuation's
//!   [`StepEnding::Shooting`](crate::analysis::sweep::StepEnding::Shooting): a slowly converging
//!   period-2 orbit is period 2, not the period 4 its decaying alternation counts);
//! - otherwise, with λ computed: **chaotic** when λ > [`LAMBDA_ZERO`]; **quasi-periodic** when
//!   |λ| ≤ [`LAMBDA_ZERO`] and the section shows a torus — its points on invariant closed curves
//!   that the map rotates ([`SectionShape::InvariantCurve`]); else **aperiodic** (λ ≈ 0 alone is
//!   no torus: next to a period doubling a multiplier is close to −1 and the section converges
//!   slowly, [`SectionShape::Converging`]; λ < −[`LAMBDA_ZERO`] is a longer period or a
//!   transient that has not died out);
//! - otherwise, with K only: **chaotic** when K > [`K_CHAOS`], **quasi-periodic** when not and
//!   the section shows a torus, else **aperiodic**;
//! - with neither: **aperiodic** — the section alone cannot tell quasi-periodic from chaotic
//!   motion, and the atlas does not pretend it can;
//! - **diverged**: the state left every bound or became non-finite; **failed**: the integrator
//!   stopped for another stated reason (e.g. a step-size underflow). After either, the row's
//!   continuation restarts from rest at the next x.
//!
//! Rows are independent: [`Atlas::run_rows`] computes them on a rayon pool, each row on one thread
//! with its own simulation, and hands each finished row to the caller. A row depends on nothing
//! but its index, so the results are identical for any thread count and any sharding
//! ([`shard_rows`]); memory is bounded by the rows in flight.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::analysis::contact::ContactStats;
use crate::analysis::continuation::{
    Carry, Continuation, ContinuationStep, OnFailure, Visit, record::Recording,
};
use crate::analysis::lyapunov::LyapunovSettings;
use crate::analysis::poincare::{Periodicity, SectionShape};
use crate::analysis::rub::{RubRegime, Whirl};
use crate::analysis::run_analyses::{AnalysisError, lyapunov_of_rotor, zero_one_of_r};
use crate::analysis::sweep::{Direction, SweepSettings};
use crate::analysis::zero_one::{ZeroOneError, ZeroOneSettings};
use crate::integrate::IntegrationError;
use crate::model::{Param, Params, Rotor};
use crate::simulate::{CancelToken, IntegratorSettings, SimError, Simulation};

/// The model parameters an atlas axis can vary: the names of [`Param::ALL`] (the `[model]`
/// keys), in that order.
pub const PARAMETERS: [&str; 7] = {
    let mut names = [""; 7];
    let mut i = 0;
    while i < names.len() {
        names[i] = Param::ALL[i].name();
        i += 1;
    }
    names
};

/// At most this many points per axis.
pub const MAX_COUNT: usize = 100_000;

/// |λ| at most this (per unit time) counts as λ = 0: quasi-periodic, not chaotic. The Benettin
/// estimate over 1000 forcing periods is good to about 1e-3 on a torus; the paper's chaotic case
/// ω = 5.5 has λ ≈ +0.5 and its regular cases λ ≈ −0.15 … −0.36.
pub const LAMBDA_ZERO: f64 = 0.02;

/// K above this counts as chaotic (K → 1 for chaos, → 0 for regular motion).
pub const K_CHAOS: f64 = 0.5;

/// One axis of the grid: `count` values of the model parameter `name` from `from` to `to`,
/// v_i = from + (to − from) i/(count − 1) (the sweep's ω grid formula).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    pub name: String,
    pub from: f64,
    pub to: f64,
    pub count: usize,
}

impl Axis {
    /// Parse `NAME=FROM:TO:COUNT`; `flag` names the option in the error.
    pub fn parse(flag: &str, spec: &str) -> Result<Axis, String> {
        let form =
            format!("{flag} must be NAME=FROM:TO:COUNT, e.g. omega=2:6.5:181 (got `{spec}`)");
        let (name, range) = spec.split_once('=').ok_or_else(|| form.clone())?;
        let name = name.trim();
        let parts: Vec<&str> = range.split(':').map(str::trim).collect();
        let [from, to, count] = parts[..] else {
            return Err(form);
        };
        let number = |s: &str, what: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("{flag}: {what} must be a finite number (got `{s}`)"))
        };
        let axis = Axis {
            name: name.to_string(),
            from: number(from, "FROM")?,
            to: number(to, "TO")?,
            count: count.parse::<usize>().map_err(|_| {
                format!("{flag}: COUNT must be a whole number in 1..={MAX_COUNT} (got `{count}`)")
            })?,
        };
        axis.validate(flag)?;
        Ok(axis)
    }

    /// Check the name, the range and the count; `flag` names the option in the error.
    pub fn validate(&self, flag: &str) -> Result<(), String> {
        if self.param().is_none() {
            return Err(format!(
                "{flag}: unknown parameter `{}` (expected one of {})",
                self.name,
                PARAMETERS.join(", ")
            ));
        }
        if !(1..=MAX_COUNT).contains(&self.count) {
            return Err(format!(
                "{flag}: COUNT must be in 1..={MAX_COUNT} (got {})",
                self.count
            ));
        }
        if !(self.from.is_finite() && self.to.is_finite()) || self.from >= self.to {
            return Err(format!(
                "{flag}: FROM must be below TO (got {}:{}): the range is empty or reversed",
                self.from, self.to
            ));
        }
        if let Some(param) = self.param() {
            for v in [self.from, self.to] {
                param
                    .with(&Params::PAPER, v)
                    .validate()
                    .map_err(|e| format!("{flag}: {e}"))?;
            }
        }
        Ok(())
    }

    /// The parameter the axis varies (`None` for a name not in [`PARAMETERS`]).
    pub fn param(&self) -> Option<Param> {
        self.name.parse().ok()
    }

    /// The i-th value.
    pub fn value_at(&self, i: usize) -> f64 {
        if self.count < 2 {
            return self.from;
        }
        self.from + (self.to - self.from) * i as f64 / (self.count - 1) as f64
    }

    /// `NAME=FROM:TO:COUNT`, as parsed.
    pub fn spec(&self) -> String {
        format!("{}={}:{}:{}", self.name, self.from, self.to, self.count)
    }
}

/// The two axes of an atlas.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AtlasGrid {
    pub x: Axis,
    pub y: Axis,
}

impl AtlasGrid {
    /// Check both axes and that they vary different parameters.
    pub fn validate(&self) -> Result<(), String> {
        self.x.validate("--x")?;
        self.y.validate("--y")?;
        if self.x.name == self.y.name {
            return Err(format!(
                "--x and --y both vary `{}`: an atlas needs two different parameters",
                self.x.name
            ));
        }
        Ok(())
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.x.count * self.y.count
    }
}

/// The rows (y indices) of shard `index` of `count`: every `count`-th row starting at `index`, so
/// that every shard gets a share of the cheap and the costly rows.
pub fn shard_rows(rows: usize, index: usize, count: usize) -> Vec<usize> {
    (index..rows).step_by(count.max(1)).collect()
}

/// The character of the motion in one cell (see the module documentation for the rules).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CellClass {
    /// The stroboscopic section repeats with this period (1 ≤ k ≤ 16).
    Periodic(usize),
    /// Not periodic, λ ≈ 0 (or K ≤ [`K_CHAOS`] without λ), on invariant closed curves.
    QuasiPeriodic,
    /// Not periodic, λ > 0 (or K > [`K_CHAOS`] without λ).
    Chaotic,
    /// Not periodic, and neither λ nor K tells more (or λ < 0: a period > 16 or a long transient;
    /// or regular by λ or K without a torus in the section, e.g. converging slowly).
    Aperiodic,
    /// The state diverged or became non-finite.
    Diverged,
    /// The integration failed for another reason (the cell's `failure` says which).
    Failed,
}

impl CellClass {
    /// The class as written in the atlas's `class` column.
    pub fn name(&self) -> &'static str {
        match self {
            CellClass::Periodic(_) => "periodic",
            CellClass::QuasiPeriodic => "quasi-periodic",
            CellClass::Chaotic => "chaotic",
            CellClass::Aperiodic => "aperiodic",
            CellClass::Diverged => "diverged",
            CellClass::Failed => "failed",
        }
    }

    /// The class written as `name` in the `class` column (with the `period` column for
    /// periodic cells); `None` for anything else.
    pub fn from_name(name: &str, period: Option<usize>) -> Option<CellClass> {
        Some(match (name, period) {
            ("periodic", Some(k)) if (1..=crate::analysis::poincare::MAX_PERIOD).contains(&k) => {
                CellClass::Periodic(k)
            }
            ("quasi-periodic", None) => CellClass::QuasiPeriodic,
            ("chaotic", None) => CellClass::Chaotic,
            ("aperiodic", None) => CellClass::Aperiodic,
            ("diverged", None) => CellClass::Diverged,
            ("failed", None) => CellClass::Failed,
            _ => return None,
        })
    }

    /// The period k of a periodic cell.
    pub fn period(&self) -> Option<usize> {
        match self {
            CellClass::Periodic(k) => Some(*k),
            _ => None,
        }
    }
}

/// The class of a cell from its section's periodicity and shape ([`SectionShape`], `None` when
/// the points are not known) and, when computed, λ and K (the rules of the module
/// documentation): quasi-periodic needs λ ≈ 0 (or K small) *and* invariant curves.
pub fn classify(
    periodicity: Periodicity,
    shape: Option<SectionShape>,
    lambda: Option<f64>,
    k: Option<f64>,
) -> CellClass {
    if let Periodicity::Period(p) = periodicity {
        return CellClass::Periodic(p);
    }
    let torus = matches!(shape, Some(SectionShape::InvariantCurve(_)));
    match (lambda, k) {
        (Some(l), _) if l > LAMBDA_ZERO => CellClass::Chaotic,
        (Some(l), _) if l >= -LAMBDA_ZERO && torus => CellClass::QuasiPeriodic,
        (Some(_), _) => CellClass::Aperiodic,
        (None, Some(k)) if k > K_CHAOS => CellClass::Chaotic,
        (None, Some(_)) if torus => CellClass::QuasiPeriodic,
        (None, _) => CellClass::Aperiodic,
    }
}

/// One cell of the atlas.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// The x value.
    pub x: f64,
    pub class: CellClass,
    /// min and max of r over the recorded stroboscopic points (`None` when the run failed).
    pub r_range: Option<(f64, f64)>,
    /// Largest Lyapunov exponent, when requested and computed.
    pub lambda: Option<f64>,
    /// K of the 0-1 test, when requested and computed.
    pub k: Option<f64>,
    /// Why the cell failed (diverged or failed cells).
    pub failure: Option<String>,
    /// The contact statistics of the recorded periods (`None` when the continuation failed at
    /// the cell: diverged or failed before anything was recorded).
    pub contact: Option<CellContact>,
}

/// What an atlas cell records of its motion's contact with the stator
/// ([`ContactStats`] of the continuation step, over the periods it meters): the fraction of
/// the time in contact, the deepest penetration r − 1, the rub regime and the whirl.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellContact {
    pub contact_fraction: f64,
    pub max_penetration: f64,
    pub regime: RubRegime,
    pub whirl: Whirl,
}

impl CellContact {
    /// The four figures of a step's contact statistics.
    pub fn of(stats: &ContactStats) -> CellContact {
        CellContact {
            contact_fraction: stats.contact_fraction,
            max_penetration: stats.max_penetration,
            regime: stats.regime,
            whirl: stats.whirl,
        }
    }
}

/// The rub regime written `name` ([`RubRegime::name`]).
pub fn regime_from_name(name: &str) -> Option<RubRegime> {
    RubRegime::ALL.into_iter().find(|r| r.name() == name)
}

/// The whirl written `name` ([`Whirl::name`]).
pub fn whirl_from_name(name: &str) -> Option<Whirl> {
    Whirl::ALL.into_iter().find(|w| w.name() == name)
}

/// What a map of any field needs of a cell: its class and its contact figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellSummary {
    pub class: CellClass,
    pub contact: Option<CellContact>,
}

impl Cell {
    /// The cell's class and contact figures.
    pub fn summary(&self) -> CellSummary {
        CellSummary {
            class: self.class,
            contact: self.contact,
        }
    }
}

/// What an atlas map shows of each cell: its class (the chaos atlas), or one of the contact
/// figures of its motion.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum AtlasField {
    /// The class of the motion ([`CellClass`]).
    #[default]
    Class,
    /// The rub regime ([`RubRegime`], categorical).
    Regime,
    /// The whirl direction ([`Whirl`], categorical).
    Whirl,
    /// The fraction of the time in contact, 0 … 1.
    ContactFraction,
    /// The deepest penetration r − 1 (on a log scale when drawn).
    Penetration,
}

impl AtlasField {
    pub const ALL: [AtlasField; 5] = [
        AtlasField::Class,
        AtlasField::Regime,
        AtlasField::Whirl,
        AtlasField::ContactFraction,
        AtlasField::Penetration,
    ];

    /// The name `--field` takes.
    pub const fn name(self) -> &'static str {
        match self {
            AtlasField::Class => "class",
            AtlasField::Regime => "regime",
            AtlasField::Whirl => "whirl",
            AtlasField::ContactFraction => "contact-fraction",
            AtlasField::Penetration => "penetration",
        }
    }

    /// Words for a title: "rub regime".
    pub const fn words(self) -> &'static str {
        match self {
            AtlasField::Class => "class",
            AtlasField::Regime => "rub regime",
            AtlasField::Whirl => "whirl",
            AtlasField::ContactFraction => "contact fraction",
            AtlasField::Penetration => "penetration",
        }
    }

    /// The field after this one, in [`AtlasField::ALL`]'s order (round).
    pub fn next(self) -> AtlasField {
        let i = Self::ALL.iter().position(|&f| f == self).unwrap_or(0);
        Self::ALL[(i + 1) % Self::ALL.len()]
    }

    /// Whether the field is one of the contact figures (absent from files written before them).
    pub fn is_contact(self) -> bool {
        self != AtlasField::Class
    }

    /// The value of the field in a cell: its class for [`AtlasField::Class`], and for a cell
    /// without contact figures (the continuation failed there) whatever the field.
    pub fn value(self, cell: &CellSummary) -> FieldValue {
        match (self, cell.contact) {
            (AtlasField::Class, _) | (_, None) => FieldValue::Class(cell.class),
            (AtlasField::Regime, Some(c)) => FieldValue::Regime(c.regime),
            (AtlasField::Whirl, Some(c)) => FieldValue::Whirl(c.whirl),
            (AtlasField::ContactFraction, Some(c)) => {
                FieldValue::ContactFraction(c.contact_fraction)
            }
            (AtlasField::Penetration, Some(c)) => FieldValue::Penetration(c.max_penetration),
        }
    }
}

/// The value of a field in one cell ([`AtlasField::value`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FieldValue {
    Class(CellClass),
    Regime(RubRegime),
    Whirl(Whirl),
    ContactFraction(f64),
    Penetration(f64),
}

/// One finished row: every x of the grid in grid order (index 0 = x.from), whatever the
/// direction of the continuation.
#[derive(Clone, Debug, PartialEq)]
pub struct AtlasRow {
    /// Index of y in the grid.
    pub index: usize,
    pub y: f64,
    pub cells: Vec<Cell>,
}

/// The contact columns of the atlas CSV, after the others ([`CellContact`]; empty where the
/// continuation failed).
pub const CONTACT_COLUMNS: &str = "contact_fraction,max_penetration,regime,whirl";

/// The columns of the atlas CSV.
pub const CSV_HEADER: &str =
    "x,y,class,period,r_min,r_max,lambda,k,contact_fraction,max_penetration,regime,whirl";

/// The header of atlas files written before the contact columns (rubscope 0.x up to issue 22):
/// recognised, to say so, never resumed or merged.
pub const LEGACY_CSV_HEADER: &str = "x,y,class,period,r_min,r_max,lambda,k";

fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map_or(String::new(), |v| v.to_string())
}

impl AtlasRow {
    /// The row as CSV lines (columns [`CSV_HEADER`], empty where not computed), newline-terminated.
    /// Numbers are written in Rust's shortest round-trip form, so equal rows give equal bytes.
    pub fn to_csv(&self) -> String {
        let mut s = String::with_capacity(self.cells.len() * 64);
        for c in &self.cells {
            s.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{},{}\n",
                c.x,
                self.y,
                c.class.name(),
                opt(c.class.period()),
                opt(c.r_range.map(|r| r.0)),
                opt(c.r_range.map(|r| r.1)),
                opt(c.lambda),
                opt(c.k),
                opt(c.contact.map(|c| c.contact_fraction)),
                opt(c.contact.map(|c| c.max_penetration)),
                opt(c.contact.map(|c| c.regime.name())),
                opt(c.contact.map(|c| c.whirl.name())),
            ));
        }
        s
    }

    /// The row as one JSON line `{"row", "y", "cells": [{x, class, period, r_min, r_max, lambda,
    /// k, failure, contact_fraction, max_penetration, regime, whirl}]}` (null where not
    /// computed), newline-terminated.
    pub fn to_json_line(&self) -> String {
        let finite = |v: Option<f64>| v.filter(|v| v.is_finite());
        let cells: Vec<serde_json::Value> = self
            .cells
            .iter()
            .map(|c| {
                serde_json::json!({
                    "x": c.x,
                    "class": c.class.name(),
                    "period": c.class.period(),
                    "r_min": finite(c.r_range.map(|r| r.0)),
                    "r_max": finite(c.r_range.map(|r| r.1)),
                    "lambda": finite(c.lambda),
                    "k": finite(c.k),
                    "failure": c.failure,
                    "contact_fraction": finite(c.contact.map(|c| c.contact_fraction)),
                    "max_penetration": finite(c.contact.map(|c| c.max_penetration)),
                    "regime": c.contact.map(|c| c.regime.name()),
                    "whirl": c.contact.map(|c| c.whirl.name()),
                })
            })
            .collect();
        let mut s = serde_json::json!({"row": self.index, "y": self.y, "cells": cells}).to_string();
        s.push('\n');
        s
    }
}

/// Everything an atlas computes with.
#[derive(Clone, Debug, PartialEq)]
pub struct Atlas {
    /// The model; the grid's two parameters are replaced cell by cell.
    pub params: Params,
    pub integrator: IntegratorSettings,
    /// `transient_periods`, `record_periods` and `settle_tolerance` are used (the grid replaces
    /// from/to/steps). Every cell's recorded periods are integrated: a row is the sweep recorded
    /// with [`Recording::EveryPeriod`](crate::analysis::sweep::Recording), whatever `recording`
    /// says (a row's x need not be ω, and a failed cell restarts the row from rest).
    pub sweep: SweepSettings,
    pub grid: AtlasGrid,
    /// The direction of each row's continuation in x.
    pub direction: Direction,
    /// Estimate λ in every cell (after `zero_one_transient` periods from the cell's start state).
    pub lyapunov: Option<LyapunovSettings>,
    /// Compute K in every cell.
    pub zero_one: Option<ZeroOneSettings>,
    /// Periods run before λ is estimated (the preset's `zero_one.transient_periods`, as k-sweep).
    pub analysis_transient: usize,
}

impl Atlas {
    /// Forcing periods one cell integrates at most, the measure of its cost:
    ///
    /// ```text
    /// P = transient + recorded                                the class (the transient ends
    ///                                                         early once settled)
    ///   + analysis_transient + 2 (λ transient + λ intervals)  with λ (two trajectories)
    ///   + zero_one.transient_periods + samples / 4            with K (r sampled every T/4)
    /// ```
    pub fn periods_per_cell(&self) -> usize {
        let class = self.sweep.transient_periods + self.sweep.record_periods;
        let lambda = self.lyapunov.as_ref().map_or(0, |l| {
            self.analysis_transient + 2 * (l.transient_intervals + l.intervals)
        });
        let k = self.zero_one.as_ref().map_or(0, |z| {
            z.transient_periods
                + z.samples
                    .div_ceil(crate::analysis::run_analyses::ZERO_ONE_SAMPLES_PER_PERIOD)
        });
        class + lambda + k
    }

    /// Check the grid and the per-cell settings.
    pub fn validate(&self) -> Result<(), String> {
        self.grid.validate()?;
        if self.sweep.record_periods < 2 {
            return Err(format!(
                "sweep.record_periods must be at least 2 for an atlas (got {}): one point has no period",
                self.sweep.record_periods
            ));
        }
        if let Some(zo) = &self.zero_one {
            zo.validate()?;
        }
        Ok(())
    }

    /// The continuation in x of row `j` (at y_j): the sweep's engine over the x axis, every
    /// recorded period integrated, restarting from rest after a failed cell.
    /// `None` when an axis names no parameter (the grid is not valid, [`AtlasGrid::validate`]).
    pub fn row_continuation(&self, j: usize) -> Option<Continuation> {
        let (gx, gy) = (&self.grid.x, &self.grid.y);
        Some(Continuation {
            params: gy.param()?.with(&self.params, gy.value_at(j)),
            integrator: self.integrator,
            param: gx.param()?,
            settings: SweepSettings {
                from: gx.from,
                to: gx.to,
                steps: gx.count,
                recording: Recording::EveryPeriod,
                ..self.sweep
            },
            direction: self.direction,
            start: Rotor::initial_state(),
            recording: Recording::EveryPeriod,
            carry: Carry::InPlace,
            on_failure: OnFailure::RestartFromRest,
            until: None,
            keep_states: false,
        })
    }

    /// Row `j`: the continuation in x at y_j ([`Atlas::row_continuation`]). Only cancellation
    /// is an error; failures are cells.
    pub fn row(&self, j: usize, cancel: &CancelToken) -> Result<AtlasRow, SimError> {
        let continuation = self.row_continuation(j).ok_or_else(|| {
            SimError::Internal(format!(
                "an atlas grid without a parameter: {:?}",
                self.grid
            ))
        })?;
        let mut cells: Vec<Option<Cell>> = vec![None; self.grid.x.count];
        continuation.run(cancel, |visit| {
            let (i, cell) = match visit {
                Visit::Step(step) => {
                    let params = continuation.param.with(&continuation.params, step.value);
                    (step.index, self.cell(&params, &step, cancel)?)
                }
                Visit::Failed(failed) => (failed.index, failed_cell(failed.value, &failed.error)),
            };
            cells[i] = Some(cell);
            Ok(())
        })?;
        Ok(AtlasRow {
            index: j,
            y: self.grid.y.value_at(j),
            cells: cells.into_iter().flatten().collect(),
        })
    }

    /// A cell from its recorded section, with λ and K when requested.
    fn cell(
        &self,
        params: &Params,
        step: &ContinuationStep,
        cancel: &CancelToken,
    ) -> Result<Cell, SimError> {
        let (x, start, section) = (step.value, step.start, &step.section);
        let periodicity = step.periodicity;
        let r_range = section
            .points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.0), hi.max(p.0))
            });
        let mut failure = None;
        let lambda = match &self.lyapunov {
            Some(ls) => match lyapunov_of_rotor(
                params,
                &self.integrator,
                start,
                self.analysis_transient,
                ls,
                cancel,
                |_, _| {},
            ) {
                Ok(r) => Some(r.lambda),
                Err(SimError::Cancelled) => return Err(SimError::Cancelled),
                Err(e) => {
                    failure = Some(format!("Lyapunov exponent: {e}"));
                    None
                }
            },
            None => None,
        };
        let k = match &self.zero_one {
            Some(zo) => {
                let mut sim = Simulation::new(params, &self.integrator, start);
                match zero_one_of_r(&mut sim, zo, 1, cancel) {
                    Ok((r, _)) => Some(r.k),
                    // r constant to rounding: no dynamics, regular by definition (as k-sweep).
                    Err(AnalysisError::ZeroOne(ZeroOneError::ConstantSeries { .. })) => Some(0.0),
                    Err(e) if e.is_cancelled() => return Err(SimError::Cancelled),
                    Err(e) => {
                        failure = Some(format!("0-1 test: {e}"));
                        None
                    }
                }
            }
            None => None,
        };
        let class = if failure.is_some() {
            CellClass::Failed
        } else {
            classify(periodicity, Some(section.shape()), lambda, k)
        };
        Ok(Cell {
            x,
            class,
            r_range: Some(r_range),
            lambda,
            k,
            failure,
            contact: Some(CellContact::of(&step.contact)),
        })
    }

    /// Compute `rows` (y indices) on `threads` threads (0 = all cores), calling `on_row` from the
    /// worker threads as each row finishes. Rows are started in the order given (the explorer
    /// passes a coarse-to-fine order so the map's shape appears early) and finish in any order.
    /// Stops at cancellation. The rows share nothing mutable: each builds its own simulations,
    /// and the only shared state is the iterator handing out row indices.
    pub fn run_rows(
        &self,
        rows: &[usize],
        threads: usize,
        cancel: &CancelToken,
        on_row: &(dyn Fn(AtlasRow) + Sync),
    ) -> Result<(), SimError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("atlas-{i}"))
            .build()
            .map_err(|e| SimError::Internal(format!("cannot start the atlas threads: {e}")))?;
        // `par_bridge` hands the rows out one at a time in the order given (a row is seconds of
        // work, so the hand-out costs nothing).
        pool.install(|| {
            rows.iter()
                .par_bridge()
                .try_for_each(|&j| self.row(j, cancel).map(on_row))
        })
    }
}

/// The cell of a failed continuation step.
fn failed_cell(x: f64, e: &SimError) -> Cell {
    let diverged = matches!(
        e,
        SimError::Integration {
            error: IntegrationError::Diverged { .. } | IntegrationError::NonFinite { .. },
            ..
        }
    );
    Cell {
        x,
        class: if diverged {
            CellClass::Diverged
        } else {
            CellClass::Failed
        },
        r_range: None,
        lambda: None,
        k: None,
        failure: Some(e.to_string()),
        contact: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::sweep::Sweep;

    fn axis(name: &str, from: f64, to: f64, count: usize) -> Axis {
        Axis {
            name: name.into(),
            from,
            to,
            count,
        }
    }

    fn small_atlas(direction: Direction) -> Atlas {
        Atlas {
            params: Params::PAPER,
            integrator: IntegratorSettings::default(),
            sweep: SweepSettings {
                transient_periods: 60,
                record_periods: 24,
                ..Default::default()
            },
            grid: AtlasGrid {
                x: axis("omega", 3.4, 6.0, 6),
                y: axis("mu", 0.0, 0.4, 3),
            },
            direction,
            lyapunov: None,
            zero_one: None,
            analysis_transient: 0,
        }
    }

    #[test]
    fn axes_parse_and_bad_ones_are_named() {
        let a = Axis::parse("--x", "omega=2:6.5:181").unwrap();
        assert_eq!(a, axis("omega", 2.0, 6.5, 181));
        assert_eq!(a.value_at(0), 2.0);
        assert_eq!(a.value_at(180), 6.5);
        // The sweep's grid formula, bit for bit.
        let s = SweepSettings {
            from: 2.0,
            to: 6.5,
            steps: 181,
            ..Default::default()
        };
        assert!((0..181).all(|i| a.value_at(i) == s.omega_at(i)));
        for (spec, needle) in [
            ("omega=2:6.5:0", "COUNT must be in 1..="),
            ("omega=2:6.5:-3", "COUNT must be a whole number"),
            ("omega=6.5:2:10", "FROM must be below TO"),
            ("omega=2:2:10", "FROM must be below TO"),
            ("omgea=2:6.5:10", "unknown parameter `omgea`"),
            ("omega=2:6.5", "NAME=FROM:TO:COUNT"),
            ("omega", "NAME=FROM:TO:COUNT"),
            ("mu=-1:0.4:3", "model.mu must be in [0, 2]"),
            ("omega=x:6.5:3", "FROM must be a finite number"),
        ] {
            let e = Axis::parse("--x", spec).unwrap_err();
            assert!(e.contains(needle), "{spec}: {e}");
            assert!(e.starts_with("--x"), "{e}");
        }
        let dup = AtlasGrid {
            x: axis("mu", 0.0, 0.4, 3),
            y: axis("mu", 0.1, 0.2, 3),
        };
        assert!(dup.validate().unwrap_err().contains("both vary `mu`"));
    }

    #[test]
    fn every_axis_name_is_a_parameter_and_reads_what_it_writes() {
        for (i, name) in PARAMETERS.iter().enumerate() {
            let axis = Axis::parse("--x", &format!("{name}=0.5:1.5:3")).unwrap();
            let param = axis.param().unwrap();
            let v = 0.5 + i as f64;
            let p = param.with(&Params::PAPER, v);
            assert_eq!(param.get(&p), v, "{name}");
            assert_ne!(p, Params::PAPER, "{name}");
        }
    }

    #[test]
    fn classes_follow_the_stated_rules() {
        let np = Periodicity::NotPeriodic;
        let torus = Some(SectionShape::InvariantCurve(1));
        let slow = Some(SectionShape::Converging(1));
        let cloud = Some(SectionShape::Scattered);
        assert_eq!(
            classify(Periodicity::Period(3), slow, Some(0.4), Some(0.9)),
            CellClass::Periodic(3)
        );
        assert_eq!(classify(np, torus, None, None), CellClass::Aperiodic);
        assert_eq!(classify(np, cloud, Some(0.3), None), CellClass::Chaotic);
        assert_eq!(
            classify(np, torus, Some(0.001), Some(0.9)),
            CellClass::QuasiPeriodic
        );
        // λ ≈ 0 without a torus: converging slowly (a period doubling), scattered or unknown.
        for shape in [slow, cloud, None] {
            assert_eq!(
                classify(np, shape, Some(-0.001), None),
                CellClass::Aperiodic
            );
            assert_eq!(classify(np, shape, None, Some(0.05)), CellClass::Aperiodic);
        }
        assert_eq!(classify(np, torus, Some(-0.2), None), CellClass::Aperiodic);
        assert_eq!(classify(np, cloud, None, Some(0.95)), CellClass::Chaotic);
        assert_eq!(
            classify(np, torus, None, Some(0.05)),
            CellClass::QuasiPeriodic
        );
    }

    #[test]
    fn shards_partition_the_rows() {
        for n in 1..=7 {
            let mut all: Vec<usize> = (0..n).flat_map(|i| shard_rows(20, i, n)).collect();
            all.sort();
            assert_eq!(all, (0..20).collect::<Vec<_>>());
        }
    }

    /// A row of the atlas is the sweep recorded with every period integrated (the atlas does not
    /// speculate), bit for bit.
    #[test]
    fn an_omega_row_is_the_sweeps_branch_bit_for_bit() {
        for direction in Direction::BOTH {
            let atlas = small_atlas(direction);
            let row = atlas.row(1, &CancelToken::new()).unwrap();
            assert_eq!(row.y, 0.2);
            let sweep = Sweep {
                params: Params {
                    mu: 0.2,
                    ..Params::PAPER
                },
                integrator: atlas.integrator,
                settings: SweepSettings {
                    from: 3.4,
                    to: 6.0,
                    steps: 6,
                    recording: crate::analysis::sweep::Recording::EveryPeriod,
                    ..atlas.sweep
                },
            };
            let mut steps = Vec::new();
            sweep
                .run(direction, &CancelToken::new(), |s| steps.push(s))
                .unwrap();
            assert_eq!(steps.len(), 6);
            for s in &steps {
                let cell = &row.cells[s.index];
                assert_eq!(cell.x, s.omega);
                let lo = s
                    .section
                    .points
                    .iter()
                    .map(|p| p.0)
                    .fold(f64::INFINITY, f64::min);
                let hi = s
                    .section
                    .points
                    .iter()
                    .map(|p| p.0)
                    .fold(f64::NEG_INFINITY, f64::max);
                assert_eq!(cell.r_range, Some((lo, hi)), "{direction} ω = {}", s.omega);
                let expected = classify(s.periodicity, None, None, None);
                assert_eq!(cell.class, expected, "{direction} ω = {}", s.omega);
                // The contact figures are the sweep step's, bit for bit.
                assert_eq!(
                    cell.contact,
                    Some(CellContact::of(&s.contact)),
                    "{direction} ω = {}",
                    s.omega
                );
            }
        }
    }

    #[test]
    fn rows_do_not_depend_on_the_thread_count() {
        let atlas = small_atlas(Direction::Up);
        let run = |threads| {
            let rows = std::sync::Mutex::new(Vec::new());
            atlas
                .run_rows(&[0, 1, 2], threads, &CancelToken::new(), &|r| {
                    rows.lock().unwrap().push(r)
                })
                .unwrap();
            let mut rows = rows.into_inner().unwrap();
            rows.sort_by_key(|r| r.index);
            rows
        };
        let one = run(1);
        assert_eq!(one.len(), 3);
        assert_eq!(one, run(3));
        let classes: Vec<&str> = one
            .iter()
            .flat_map(|r| r.cells.iter().map(|c| c.class.name()))
            .collect();
        println!("{classes:?}");
    }

    #[test]
    fn x_can_be_another_parameter_than_omega() {
        // ω = 3.6 is the paper's regular case (period 1 at μ = 0.2); continuing in μ around it
        // stays on a period-1 orbit, which moves with μ.
        let atlas = Atlas {
            grid: AtlasGrid {
                x: axis("mu", 0.1, 0.3, 5),
                y: axis("omega", 3.6, 3.7, 1),
            },
            sweep: SweepSettings {
                transient_periods: 300,
                record_periods: 24,
                ..Default::default()
            },
            ..small_atlas(Direction::Up)
        };
        let row = atlas.row(0, &CancelToken::new()).unwrap();
        assert_eq!(row.y, 3.6);
        let xs: Vec<f64> = row.cells.iter().map(|c| c.x).collect();
        assert_eq!(
            xs,
            (0..5).map(|i| atlas.grid.x.value_at(i)).collect::<Vec<_>>()
        );
        for c in &row.cells {
            assert_eq!(c.class, CellClass::Periodic(1), "μ = {}", c.x);
        }
        let r: Vec<f64> = row.cells.iter().map(|c| c.r_range.unwrap().0).collect();
        println!("r(μ) at ω = 3.6: {r:?}");
        assert!(
            r.windows(2).all(|w| w[1] != w[0]),
            "the orbit changes with μ: {r:?}"
        );
    }

    #[test]
    fn a_diverging_cell_is_diverged_and_the_row_goes_on() {
        // Without damping and stator, the forced linear rotor at resonance (ω = 1) grows without
        // bound: r ~ uωt/2 passes the divergence bound in a long enough transient.
        let atlas = Atlas {
            params: Params {
                zeta: 0.0,
                omega_s: 0.0,
                g: 0.0,
                u: 1e6,
                ..Params::PAPER
            },
            grid: AtlasGrid {
                x: axis("omega", 1.0, 1.1, 2),
                y: axis("mu", 0.0, 0.1, 1),
            },
            sweep: SweepSettings {
                transient_periods: 2000,
                record_periods: 4,
                settle_tolerance: 0.0,
                ..Default::default()
            },
            ..small_atlas(Direction::Up)
        };
        let row = atlas.row(0, &CancelToken::new()).unwrap();
        assert_eq!(row.cells.len(), 2);
        assert_eq!(
            row.cells[0].class,
            CellClass::Diverged,
            "{:?}",
            row.cells[0]
        );
        assert!(
            row.cells[0]
                .failure
                .as_deref()
                .unwrap()
                .contains("diverged")
        );
        assert!(
            row.to_csv().starts_with("1,0,diverged,,,,,,,,,\n"),
            "{}",
            row.to_csv()
        );
    }
}
