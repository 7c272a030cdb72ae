//! The orbit benchmark: wall time of the period-1 branch over ω ∈ [3.5, 4.6] and of the whole
//! family over [2, 6.5] (`rubscope bench --orbits`, `rubscope continue --bench`).

use serde::Serialize;

use crate::model::Params;
use crate::orbit::continuation::{
    BifurcationKind, ContinuationSettings, continue_branch, run_family,
};
use crate::orbit::{OrbitError, OrbitSettings, find_orbit};
use crate::simulate::CancelToken;

/// Timings of the orbit solvers (seconds, wall time): the period-1 branch over ω ∈ [3.5, 4.6]
/// with its multipliers (no branch switching, one thread), and the whole family over [2, 6.5]
/// (period 1 with its cascade, and the branches seeded by a 46-point sweep) on the threads of
/// the current rayon pool.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OrbitBench {
    /// Seconds for the period-1 branch over [3.5, 4.6].
    pub branch_seconds: f64,
    /// Its points.
    pub branch_points: usize,
    /// Seconds for the family over [2, 6.5].
    pub family_seconds: f64,
    /// Threads the family ran on.
    pub family_threads: usize,
    /// Its branches.
    pub family_branches: usize,
    /// Its points.
    pub family_points: usize,
    /// Its points per second of wall time.
    pub family_points_per_s: f64,
    /// Its located events by type (JSON name → count).
    pub family_bifurcations: std::collections::BTreeMap<&'static str, usize>,
    /// The located period doublings (ω).
    pub period_doublings: Vec<f64>,
}

/// Run the orbit benchmark on `base`'s parameters.
pub fn bench_orbit(base: &Params, cancel: &CancelToken) -> Result<OrbitBench, OrbitError> {
    let os = OrbitSettings::default();
    let t0 = std::time::Instant::now();
    let cs = ContinuationSettings {
        from: 3.5,
        to: 4.6,
        switch_branches: false,
        ..Default::default()
    };
    let start = find_orbit(
        &base.with_omega(3.5),
        &crate::model::Rotor::initial_state(),
        Some(1),
        300,
        &os,
        cancel,
    )?;
    let (branch, _) = continue_branch(base, &start, 4.6, &cs, &os, 0, cancel, &mut |_| {})?;
    let branch_seconds = t0.elapsed().as_secs_f64();
    let t1 = std::time::Instant::now();
    let cs = ContinuationSettings {
        seed_steps: 46,
        ..Default::default()
    };
    let family = run_family(
        base,
        &crate::model::Rotor::initial_state(),
        None,
        &cs,
        &os,
        cancel,
        &mut |_| {},
    )?;
    let family_seconds = t1.elapsed().as_secs_f64();
    let family_points = family.branches.iter().map(|b| b.points.len()).sum();
    let mut family_bifurcations = std::collections::BTreeMap::new();
    for b in &family.bifurcations {
        *family_bifurcations.entry(b.kind.name()).or_insert(0) += 1;
    }
    Ok(OrbitBench {
        branch_seconds,
        branch_points: branch.points.len(),
        family_seconds,
        family_threads: rayon::current_num_threads(),
        family_branches: family.branches.len(),
        family_points,
        family_points_per_s: family_points as f64 / family_seconds,
        family_bifurcations,
        period_doublings: family
            .bifurcations
            .iter()
            .filter(|b| b.kind == BifurcationKind::PeriodDoubling)
            .map(|b| b.param)
            .collect(),
    })
}
