//! How one grid point of a quasistatic continuation is run and recorded: the transient (ending
//! early once settled, [`Simulation::settle`]), then the stroboscopic section — every recorded
//! period integrated, or, on a settled stable period-k orbit, one cycle y_0 … y_{k−1}
//! integrated and repeated (y_i = y_{i mod k}), see [`Recording`]; where the transient ran in
//! full without settling, the orbit the record converges to found by shooting
//! (`continuation::shooting`).

use serde::{Deserialize, Serialize};

use super::shooting::{self, Shot};
use crate::analysis::contact::{CONTACT_PERIODS, ContactMeter, ContactStats};
use crate::analysis::poincare::PoincareSection;
use crate::analysis::sweep::SweepSettings;
use crate::model::{State, radius_and_rate};
use crate::simulate::{CancelToken, IntegratorSettings, SETTLE_MAX_PERIOD, SimError, Simulation};

/// How one ω of a sweep ended.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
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
    /// The whole transient ran (`after` periods) without settling, every recorded period was
    /// integrated, and Newton on P^d from the record's last state found the stable orbit of
    /// least period `period` that the record converges to (`continuation::shooting`) — slowly,
    /// with |μ| near 1 (ω = 5.65: period 2, μ = −0.990, counted as period 4), or after a long
    /// chaotic transient (ω = 4.88: period 10, |μ| 0.43). The recorded points are that orbit's
    /// points in phase with the record; the state handed on stays the one the rotor reached. `mu_max` is the largest |μ| of its Floquet
    /// `multipliers` ((re, im), largest modulus first). Only where settling is on
    /// (`settle_tolerance` > 0): a sweep that runs every transient period in full is decided by
    /// the count alone.
    Shooting {
        period: usize,
        after: usize,
        mu_max: f64,
        multipliers: [[f64; 2]; 4],
    },
}

impl StepEnding {
    /// The name in the JSON's `ending.ended` and the CSV's `ending` column.
    pub fn name(&self) -> &'static str {
        match self {
            StepEnding::Settled { .. } => "settled",
            StepEnding::SettledEarly { .. } => "settled-early",
            StepEnding::FullTransient { .. } => "full-transient",
            StepEnding::Shooting { .. } => "shooting",
        }
    }

    /// The least period of the orbit shooting decided the point's class by
    /// ([`StepEnding::Shooting`]); `None` for a class counted on the record.
    pub fn shot_period(&self) -> Option<usize> {
        match *self {
            StepEnding::Shooting { period, .. } => Some(period),
            _ => None,
        }
    }

    /// The transient's length in forcing periods.
    pub fn transient(&self) -> usize {
        match *self {
            StepEnding::Settled { after, .. }
            | StepEnding::SettledEarly { after }
            | StepEnding::Shooting { after, .. } => after,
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
    /// [`Recording::OneCycle`] as a speculation that the next ω checks (the default,
    /// [`DEFAULT_RECORDING`]): where the next ω's transient does not settle within
    /// [`QUICK_SETTLE_PERIODS`], the one-cycle ω is recorded again from its settle point with
    /// every period integrated, and the next ω starts again from that hand-off.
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
/// [`Recording::Speculative`]). A transient that contracts onto a stable orbit from the previous
/// ω's orbit (a grid step of Δω = 0.01 moves it by ~1e-2) reaches the settling tolerance 1e-9
/// in about ln(1e-2/1e-9)/ln(1/|μ|) periods: at most 80 for |μ| ≤ 0.82. Longer transients are
/// chaotic for a while, or nearly neutral (next to a bifurcation), and there the hand-off's
/// last digits are not trusted.
pub const QUICK_SETTLE_PERIODS: usize = 80;

/// One grid point's recorded section.
pub(crate) struct Recorded {
    pub(crate) section: PoincareSection,
    /// The contact statistics of the last [`CONTACT_PERIODS`] recorded periods (of the one
    /// cycle, on a cycle recorded once: the same motion).
    pub(crate) contact: ContactStats,
    /// The full states of the record, when asked for (see [`super::ContinuationStep::states`]).
    pub(crate) states: Vec<State>,
    pub(crate) ending: StepEnding,
    /// Periods integrated for it, transient included.
    pub(crate) periods: usize,
    /// For a section recorded from one cycle, the simulation at the settle point (where the
    /// record started), to record every period from if the speculation fails.
    pub(crate) settle_point: Option<Simulation>,
}

/// The transient of one ω (ending early once settled, see [`Simulation::settle`]): its length
/// and whether it settled.
pub(crate) fn run_transient(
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
/// is integrated. With `keep_states`, the full states are kept too: where the record starts,
/// then after each recorded period.
pub(crate) fn record_section(
    sim: &mut Simulation,
    s: &SweepSettings,
    integrator: &IntegratorSettings,
    (transient, settled): (usize, bool),
    one_cycle: bool,
    keep_states: bool,
    cancel: &CancelToken,
) -> Result<Recorded, SimError> {
    if one_cycle
        && settled
        && let Some((cycle, trial, contact)) = stable_cycle(sim, s, integrator, cancel)?
    {
        let k = cycle.len();
        let r = s.record_periods;
        let points = (1..=r).map(|i| radius_and_rate(&cycle[i % k])).collect();
        let states = if keep_states {
            (0..=r).map(|i| cycle[i % k]).collect()
        } else {
            Vec::new()
        };
        let settle_point = std::mem::replace(sim, trial);
        sim.run_periods(r % k, cancel)?;
        return Ok(Recorded {
            section: PoincareSection { points },
            contact,
            states,
            ending: StepEnding::Settled {
                period: k,
                after: transient,
            },
            periods: transient + k + r % k,
            settle_point: Some(settle_point),
        });
    }
    // Shooting needs the record's full states; they are kept for it, and dropped unless asked.
    let shoot = !settled && s.settle_tolerance > 0.0;
    let mut points = Vec::with_capacity(s.record_periods);
    let mut states = Vec::new();
    if keep_states || shoot {
        states.reserve(s.record_periods + 1);
        states.push(*sim.state());
    }
    let mut meter = ContactMeter::new(sim.params());
    let metered_from = s.record_periods.saturating_sub(CONTACT_PERIODS);
    for i in 0..s.record_periods {
        cancel.check()?;
        if i >= metered_from {
            sim.run_period_observed(0, cancel, &mut meter, |_, _| {})?;
        } else {
            sim.run_period_cancellable(0, cancel, |_, _| {})?;
        }
        points.push(radius_and_rate(sim.state()));
        if keep_states || shoot {
            states.push(*sim.state());
        }
    }
    if shoot && let Some(shot) = shooting::shoot(sim.params(), integrator, &states, cancel)? {
        return record_from_orbit(sim, s, &shot, transient, keep_states, cancel);
    }
    if !keep_states {
        states = Vec::new();
    }
    Ok(Recorded {
        section: PoincareSection { points },
        contact: meter.finish(),
        states,
        ending: if settled {
            StepEnding::SettledEarly { after: transient }
        } else {
            StepEnding::FullTransient { periods: transient }
        },
        periods: transient + s.record_periods,
        settle_point: None,
    })
}

/// The record of a grid point whose transient of `transient` periods did not settle and whose
/// `record_periods` recorded periods (integrated on `sim`) converge to the orbit `shot`: the
/// section is the orbit's points in phase with the record ([`Shot::point`]) and the contact
/// statistics those of one cycle of the orbit (integrated on a copy of `sim` from its point where
/// the record ended). `sim` is left where the record ended: the state handed on is the one the
/// rotor reached, so the next grid point starts as it would without shooting. With
/// `keep_states`, the orbit's states in phase with the record's.
fn record_from_orbit(
    sim: &Simulation,
    s: &SweepSettings,
    shot: &Shot,
    transient: usize,
    keep_states: bool,
    cancel: &CancelToken,
) -> Result<Recorded, SimError> {
    let r = s.record_periods;
    let k = shot.orbit.period;
    let points = (1..=r).map(|i| radius_and_rate(&shot.point(i))).collect();
    let states = if keep_states {
        (0..=r).map(|i| shot.point(i)).collect()
    } else {
        Vec::new()
    };
    let mut cycle = sim.clone();
    cycle.replace_state(shot.point(r));
    let mut meter = ContactMeter::new(sim.params());
    for _ in 0..k {
        cancel.check()?;
        cycle.run_period_observed(0, cancel, &mut meter, |_, _| {})?;
    }
    Ok(Recorded {
        section: PoincareSection { points },
        contact: meter.finish(),
        states,
        ending: StepEnding::Shooting {
            period: k,
            after: transient,
            mu_max: shot.orbit.mu_max(),
            multipliers: shot.orbit.multipliers,
        },
        periods: transient + r + k,
        settle_point: None,
    })
}

/// The cycle y_0, …, y_{k−1} a settled transient is on, integrated on a copy of `sim` (returned
/// with it, standing at y_k), when the cycle closes within 10× the settling tolerance in at most
/// 16 periods and is stable with a margin: its largest Floquet multiplier (from the variational
/// equations at the integrator's tolerance) below 0.999. A transient can "settle" next to an
/// unstable orbit it is about to leave; then `None`, and the sweep records every period as before.
/// With the cycle, the contact statistics of its periods.
fn stable_cycle(
    sim: &Simulation,
    s: &SweepSettings,
    integrator: &IntegratorSettings,
    cancel: &CancelToken,
) -> Result<Option<(Vec<State>, Simulation, ContactStats)>, SimError> {
    let max_period = SETTLE_MAX_PERIOD.min(s.record_periods);
    stable_cycle_within(sim, s.settle_tolerance, max_period, integrator, cancel)
}

/// The stable cycle `sim` stands on, as [`stable_cycle`] finds it, closing within
/// 10·`tolerance`·(1 + |y₀|) (max-norm) in at most `max_period` periods, with the contact
/// statistics of the cycle's periods.
pub(crate) fn stable_cycle_within(
    sim: &Simulation,
    tolerance: f64,
    max_period: usize,
    integrator: &IntegratorSettings,
    cancel: &CancelToken,
) -> Result<Option<(Vec<State>, Simulation, ContactStats)>, SimError> {
    let mut trial = sim.clone();
    let mut meter = ContactMeter::new(sim.params());
    let y0 = *trial.state();
    let scale = 10.0 * tolerance * (1.0 + y0.iter().fold(0.0f64, |m, v| m.max(v.abs())));
    let mut cycle = vec![y0];
    for j in 1..=max_period {
        cancel.check()?;
        trial.run_period_observed(0, cancel, &mut meter, |_, _| {})?;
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
            return Ok(stable.then(|| (cycle, trial, meter.finish())));
        }
        cycle.push(y);
    }
    Ok(None)
}
