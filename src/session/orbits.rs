//! The explorer's periodic-orbit family: the branches over the shown ω range, by the same
//! library call as `rubscope continue` ([`run_family`]), with settings sized for an interactive
//! screen (the session's policy; the worker runs the job as specified).
//!
//! The first orbit is found at the range start from the state the up sweep settled in there (the
//! attractor the diagram shows at its left edge); the branches of the periodic attractors that
//! branch does not reach are seeded by the coarse up-and-down sweep of `run_family` (one seed per
//! 0.1 in ω, at least [`MIN_SEEDS`] and at most [`MAX_SEEDS`]). Period doublings are followed
//! up to period [`MAX_PERIOD`] and every branch to [`MAX_POINTS`] points, which bounds the job.

use crate::model::{Params, State};
use crate::orbit::continuation::FamilyProgress;
use crate::orbit::{ContinuationSettings, Family, OrbitError, OrbitSettings, Param, run_family};
use crate::simulate::CancelToken;

/// Fewest seeds of the coarse sweep (a zoomed range still gets some).
pub const MIN_SEEDS: usize = 12;
/// Most seeds (the paper's [2, 6.5] at Δω = 0.1).
pub const MAX_SEEDS: usize = 46;
/// Longest period followed through a period-doubling cascade on screen (a period-16 branch is
/// a few pixels wide on any terminal).
pub const MAX_PERIOD: usize = 8;
/// Points per branch.
pub const MAX_POINTS: usize = 500;

/// Seeds of the coarse sweep over [from, to]: one per 0.1 in ω, within
/// [`MIN_SEEDS`]..=[`MAX_SEEDS`].
pub fn seed_steps(from: f64, to: f64) -> usize {
    let n = ((to - from).abs() / 0.1).round() as usize + 1;
    n.clamp(MIN_SEEDS, MAX_SEEDS)
}

/// The continuation settings of the explorer's family over [from, to] in ω.
pub fn family_settings(from: f64, to: f64) -> ContinuationSettings {
    ContinuationSettings {
        param: Param::Omega,
        from,
        to,
        max_points: MAX_POINTS,
        max_period: MAX_PERIOD,
        switch_branches: true,
        seed_steps: seed_steps(from, to),
        ..Default::default()
    }
}

/// The family the session's orbit job computes ([`crate::worker::Job::Orbits`] with
/// [`family_settings`]): the periodic orbits of `params` over [from, to] in ω, starting from
/// `start` at `from` (the up sweep's settled state, or rest), with the default orbit
/// tolerances (those of `rubscope orbit --floquet`). `progress` is called for every computed
/// point. The tests and their fixtures compute the explorer's family with it.
pub fn orbit_family(
    params: &Params,
    from: f64,
    to: f64,
    start: &State,
    cancel: &CancelToken,
    progress: &mut (dyn FnMut(FamilyProgress) + Send),
) -> Result<Family, OrbitError> {
    run_family(
        params,
        start,
        None,
        &family_settings(from, to),
        &OrbitSettings::default(),
        cancel,
        progress,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Rotor;
    use crate::preset::Preset;

    #[test]
    fn seeds_scale_with_the_range_within_bounds() {
        assert_eq!(seed_steps(2.0, 6.5), 46);
        assert_eq!(seed_steps(3.0, 3.2), MIN_SEEDS);
        assert_eq!(seed_steps(0.0, 100.0), MAX_SEEDS);
        assert!(
            family_settings(2.0, 6.5)
                .validate(&Preset::default().model)
                .is_ok()
        );
    }

    #[test]
    fn the_family_over_a_short_regular_range_is_one_stable_period_1_branch_spanning_it() {
        // ω ∈ [3.55, 3.65] on the paper's parameters: the period-1 orbit of the paper's Fig. 3a,
        // stable, no bifurcation (the first period doubling is near ω ≈ 4.56).
        let params = Params::PAPER;
        let mut calls = 0;
        let family = orbit_family(
            &params,
            3.55,
            3.65,
            &Rotor::initial_state(),
            &CancelToken::new(),
            &mut |_| calls += 1,
        )
        .unwrap();
        assert!(calls > 0, "progress is reported");
        let b = &family.branches[0];
        assert_eq!(b.period, 1);
        let (lo, hi) = b
            .points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |m, p| {
                (m.0.min(p.param), m.1.max(p.param))
            });
        assert!(lo <= 3.55 + 1e-9 && hi >= 3.65 - 1e-6, "[{lo}, {hi}]");
        assert!(b.points.iter().all(|p| p.stable && p.mu_max < 1.0));
        assert!(
            family
                .bifurcations
                .iter()
                .all(|x| x.kind != crate::orbit::BifurcationKind::PeriodDoubling)
        );
    }

    #[test]
    fn a_cancelled_family_stops_with_cancelled() {
        let cancel = CancelToken::new();
        cancel.cancel();
        let r = orbit_family(
            &Params::PAPER,
            2.0,
            6.5,
            &Rotor::initial_state(),
            &cancel,
            &mut |_| {},
        );
        assert!(matches!(r, Err(OrbitError::Cancelled)), "{r:?}");
    }
}
