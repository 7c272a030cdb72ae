//! The seeds of an orbit family: the settled periodic states of a coarse quasistatic sweep up
//! and down the continuation range, run by the one continuation engine the bifurcation sweep and
//! the atlas rows run ([`Continuation`]); and the periodic attractors of a full sweep (every ω
//! whose section is periodic, both directions: [`sweep_attractors`]), the seeds of a complete
//! family.

use super::continuation::ContinuationSettings;
use super::shoot::max_norm_diff;
use super::{OrbitError, OrbitSettings};
use crate::analysis::continuation::{Carry, Continuation, OnFailure, Visit};
use crate::analysis::poincare::Periodicity;
use crate::analysis::sweep::{Direction, Recording, Sweep, SweepSettings, SweepStep};
use crate::model::{Params, Rotor, State};
use crate::simulate::CancelToken;

/// Settled periodic states of a coarse sweep up and down the range: (p, state, period). At each
/// of `cs.seed_steps` values of the parameter (a new simulation from the previous value's end,
/// rest at the first) a transient of at most 100 periods (ended once settled to 1e-6), then
/// `min(max_period, 16)` periods recorded: a seed where the state after k of them is within
/// 1e-4 (max norm) of the state the record started from, with the smallest such k.
pub(super) fn sweep_seeds(
    base: &Params,
    cs: &ContinuationSettings,
    os: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<Vec<(f64, State, usize)>, OrbitError> {
    let (lo, hi) = cs.range();
    // Seeds only need to be near an orbit (Newton polishes them): a looser tolerance and a
    // short transient from the previous point's state.
    let integrator = crate::simulate::IntegratorSettings {
        rtol: os.rtol.max(1e-8),
        atol: os.atol.max(1e-8),
        ..Default::default()
    };
    let settings = SweepSettings {
        from: lo,
        to: hi,
        steps: cs.seed_steps,
        transient_periods: 100,
        settle_tolerance: 1e-6,
        record_periods: cs.max_period.min(16),
        recording: Recording::EveryPeriod,
    };
    let sweep = |direction: Direction| -> Result<Vec<(f64, State, usize)>, OrbitError> {
        let continuation = Continuation {
            params: *base,
            integrator,
            param: cs.param,
            settings,
            direction,
            start: Rotor::initial_state(),
            recording: Recording::EveryPeriod,
            carry: Carry::Rebuild,
            on_failure: OnFailure::Stop,
            until: None,
            keep_states: true,
        };
        let mut out = Vec::new();
        continuation.run(cancel, |visit| {
            if let Visit::Step(step) = visit
                && let Some((x0, later)) = step.states.split_first()
                && let Some(k) = later.iter().position(|y| max_norm_diff(y, x0) < 1e-4)
            {
                out.push((step.value, *x0, k + 1));
            }
            Ok(())
        })?;
        Ok(out)
    };
    // The two directions are independent: one thread each.
    let (up, down) = rayon::join(|| sweep(Direction::Up), || sweep(Direction::Down));
    let mut out = up?;
    out.extend(down?);
    Ok(out)
}

/// The periodic attractors of `sweep` run up and down (as `rubscope sweep --direction both`):
/// (ω, state, k) for every ω whose section is periodic with period k, the state being the one
/// the step ended in (on the attractor, at forcing phase 0), up sweep first, each in ω order.
/// The period is the section's count: where a transient ended without settling it may be a
/// multiple of the orbit's least period, which Newton finds when the seed is polished.
pub fn sweep_attractors(
    sweep: &Sweep,
    cancel: &CancelToken,
) -> Result<Vec<(f64, State, usize)>, OrbitError> {
    let steps: std::sync::Mutex<Vec<SweepStep>> = std::sync::Mutex::new(Vec::new());
    for r in sweep.run_concurrently(&Direction::BOTH, cancel, &|s| {
        if let Ok(mut v) = steps.lock() {
            v.push(s);
        }
    }) {
        r?;
    }
    let mut steps = steps.into_inner().unwrap_or_default();
    steps.sort_by_key(|s| (s.direction != Direction::Up, s.index));
    Ok(steps
        .into_iter()
        .filter_map(|s| match s.periodicity {
            Periodicity::Period(k) => Some((s.omega, s.end, k)),
            _ => None,
        })
        .collect())
}
