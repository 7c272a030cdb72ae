//! K against ω (the paper's Fig. 5): the 0-1 test's K at each ω of a grid, each ω started from the
//! state the continuation sweep reached there, so the K–ω curve follows the same branch as the
//! bifurcation diagram. Given those states the ω points are independent: they are computed in
//! parallel, in any order (coarse-to-fine for the explorer), and streamed as they finish.
//!
//! Where the motion has settled on a stable period-k orbit, the series is that orbit's cycle
//! sampled once and repeated to the length L ([`zero_one_of_r_repeating`]; [`KPoint::from_cycle`]
//! says where): integrating L/4 = 12 500 periods to rediscover the cycle was most of the cost.

use std::panic::AssertUnwindSafe;
use std::sync::Mutex;

use rayon::prelude::*;

use crate::analysis::lyapunov::LyapunovSettings;
use crate::analysis::parallel;
use crate::analysis::run_analyses::{AnalysisError, lyapunov_of_rotor, zero_one_of_r_repeating};
use crate::analysis::sweep::SweepSettings;
use crate::analysis::zero_one::ZeroOneSettings;
use crate::model::{Params, State};
use crate::simulate::{CancelToken, IntegratorSettings, SimError, Simulation};

/// One point of the K–ω curve.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct KPoint {
    /// Position of the point in the caller's list.
    pub index: usize,
    pub omega: f64,
    /// Median K over the random c (0 for a constant series: regular motion).
    pub k: f64,
    /// min, q1, median, q3, max of K_c.
    pub summary: [f64; 5],
    /// Largest Lyapunov exponent, when requested.
    pub lambda: Option<f64>,
    pub warnings: Vec<String>,
    /// The period k of the settled orbit whose one sampled cycle was repeated to the series
    /// length ([`zero_one_of_r_repeating`]); `None` when every sample was integrated.
    pub from_cycle: Option<usize>,
}

/// At most this many K–ω points over a sweep grid (the paper's Δω = 0.05 over [2, 6.5]).
pub const K_POINTS: usize = 91;

/// The stride of the K grid over a sweep grid of `steps` points: s = ⌈(steps − 1)/(K_POINTS −
/// 1)⌉, at least 1 (every 5th point for the paper's 451 steps).
pub fn k_stride(steps: usize) -> usize {
    (steps.saturating_sub(1)).div_ceil(K_POINTS - 1).max(1)
}

/// The sweep-grid indices of the K–ω curve: 0, s, 2s, … below `grid.steps` (s = [`k_stride`]),
/// at most [`K_POINTS`] of them. On the grid, so each K starts from exactly the branch state the
/// sweep reached there.
pub fn k_grid_indices(grid: &SweepSettings) -> Vec<usize> {
    (0..grid.steps).step_by(k_stride(grid.steps)).collect()
}

/// The ω of the K–ω curve over the sweep grid `grid`: ω_i = [`SweepSettings::omega_at`] at each
/// of [`k_grid_indices`] (Δω = 0.05 over [2, 6.5] for the paper's 451 steps).
pub fn k_grid(grid: &SweepSettings) -> Vec<f64> {
    k_grid_indices(grid)
        .into_iter()
        .map(|i| grid.omega_at(i))
        .collect()
}

/// The order in which to compute n points so that the curve's shape appears early: every 8th
/// point first, then the points halfway between, and so on.
pub fn coarse_to_fine(n: usize) -> Vec<usize> {
    let mut order = Vec::with_capacity(n);
    let mut seen = vec![false; n];
    let mut stride = 8usize;
    loop {
        for i in (0..n).step_by(stride) {
            if !seen[i] {
                seen[i] = true;
                order.push(i);
            }
        }
        if stride == 1 {
            break;
        }
        stride /= 2;
    }
    order
}

/// What one K–ω sweep computes.
#[derive(Clone, Debug)]
pub struct KOmega {
    pub params: Params,
    pub integrator: IntegratorSettings,
    pub zero_one: ZeroOneSettings,
    /// Also estimate the largest Lyapunov exponent at each ω (about as costly again).
    pub lyapunov: Option<LyapunovSettings>,
}

impl KOmega {
    /// K (and λ) at one ω from `start`.
    pub fn point(
        &self,
        index: usize,
        omega: f64,
        start: State,
        cancel: &CancelToken,
    ) -> Result<KPoint, AnalysisError> {
        let params = self.params.with_omega(omega);
        let mut sim = Simulation::new(&params, &self.integrator, start);
        let (zero_one, _, from_cycle) =
            zero_one_of_r_repeating(&mut sim, &self.zero_one, &self.integrator, 1, cancel)?;
        let lambda = match &self.lyapunov {
            Some(ls) => Some(
                lyapunov_of_rotor(
                    &params,
                    &self.integrator,
                    start,
                    self.zero_one.transient_periods,
                    ls,
                    cancel,
                    |_, _| {},
                )?
                .lambda,
            ),
            None => None,
        };
        Ok(KPoint {
            index,
            omega,
            k: zero_one.k,
            summary: zero_one.summary,
            lambda,
            warnings: zero_one.warnings,
            from_cycle,
        })
    }

    /// K at every (ω, start state) on `threads` threads, started in the order given (so a
    /// coarse-to-fine order shows the curve's shape early); `on_point` is called from the pool's
    /// threads as each point finishes. Stops at the first error or cancellation: a failing point
    /// cancels `cancel`, so the points in flight stop too, and the failure (not the
    /// cancellations it caused) is returned.
    pub fn run(
        &self,
        points: &[(f64, State)],
        threads: usize,
        cancel: &CancelToken,
        on_point: &(dyn Fn(KPoint) + Sync),
    ) -> Result<(), AnalysisError> {
        let threads = threads.clamp(1, points.len().max(1));
        let failure: Mutex<Option<AnalysisError>> = Mutex::new(None);
        let point = |(i, &(omega, start)): (usize, &(f64, State))| match self
            .point(i, omega, start, cancel)
        {
            Ok(p) => {
                on_point(p);
                Ok(())
            }
            Err(e) => {
                cancel.cancel();
                if let Ok(mut slot) = failure.lock()
                    && slot
                        .as_ref()
                        .is_none_or(|f| f.is_cancelled() && !e.is_cancelled())
                {
                    *slot = Some(e);
                }
                Err(())
            }
        };
        // `par_bridge` hands the points out one at a time in the order given.
        let outcome = match parallel::pool(threads) {
            Ok(pool) => std::panic::catch_unwind(AssertUnwindSafe(|| {
                pool.install(|| points.iter().enumerate().par_bridge().try_for_each(point))
            })),
            Err(_) => Ok(points.iter().enumerate().try_for_each(point)),
        };
        if let Err(panic) = outcome {
            return Err(AnalysisError::Simulation(SimError::from_panic(panic)));
        }
        match failure.into_inner() {
            Ok(Some(e)) => Err(e),
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The explorer's K grid (`Level::k_grid`) and `k-sweep`'s default ω, bit for bit: every 5th
    /// point of the paper's 451, so Δω = 0.05 and 91 points from 2 to 6.5; a grid of at most
    /// K_POINTS points is taken whole, and a longer one strided to at most K_POINTS.
    #[test]
    fn the_k_grid_is_every_stride_th_point_of_the_sweep_grid() {
        let paper = SweepSettings::default();
        assert_eq!(k_stride(paper.steps), 5);
        let omegas = k_grid(&paper);
        assert_eq!(omegas.len(), K_POINTS);
        for (n, w) in omegas.iter().enumerate() {
            assert_eq!(w.to_bits(), paper.omega_at(5 * n).to_bits());
        }
        assert_eq!((omegas[0], omegas[90]), (2.0, 6.5));
        // (steps, stride, points): whole up to K_POINTS, then strided.
        for (steps, stride, points) in [
            (0, 1, 0),
            (1, 1, 1),
            (91, 1, 91),
            (92, 2, 46),
            (181, 2, 91),
            (1000, 12, 84),
        ] {
            let grid = SweepSettings { steps, ..paper };
            let idx = k_grid_indices(&grid);
            assert_eq!((k_stride(steps), idx.len()), (stride, points), "{steps}");
            assert!(
                idx.iter().enumerate().all(|(n, &i)| i == n * stride),
                "{steps}"
            );
        }
    }

    #[test]
    fn coarse_to_fine_visits_every_point_once_coarse_first() {
        for n in [0, 1, 5, 8, 9, 91] {
            let order = coarse_to_fine(n);
            let mut sorted = order.clone();
            sorted.sort();
            assert_eq!(sorted, (0..n).collect::<Vec<_>>());
            let coarse = n.div_ceil(8);
            assert!(order[..coarse].iter().all(|i| i % 8 == 0), "{order:?}");
        }
    }

    fn paper_job() -> KOmega {
        KOmega {
            params: Params::PAPER,
            integrator: IntegratorSettings::default(),
            zero_one: ZeroOneSettings::default(),
            lyapunov: None,
        }
    }

    /// At ω = 3.6 (period-1) K from the repeated cycle and K from integrating every sample are
    /// both regular (< 0.1) and agree within 0.05; at ω = 5.5 (chaotic) nothing is repeated and
    /// K is that of the integrated series.
    #[test]
    fn a_settled_orbit_repeats_its_cycle_and_chaos_integrates_every_sample() {
        let job = paper_job();
        let cancel = CancelToken::new();
        let start = crate::model::Rotor::initial_state();
        let full_k = |omega: f64| {
            let mut sim = Simulation::new(&Params::PAPER.with_omega(omega), &job.integrator, start);
            crate::analysis::run_analyses::zero_one_of_r(&mut sim, &job.zero_one, 1, &cancel)
                .unwrap()
                .0
                .k
        };
        let periodic = job.point(0, 3.6, start, &cancel).unwrap();
        let full = full_k(3.6);
        println!(
            "ω = 3.6: K {} from the cycle, {full} integrated",
            periodic.k
        );
        assert_eq!(periodic.from_cycle, Some(1));
        assert!(periodic.k < 0.1 && full < 0.1, "{} {full}", periodic.k);
        assert!((periodic.k - full).abs() < 0.05, "{} {full}", periodic.k);
        let chaotic = job.point(1, 5.5, start, &cancel).unwrap();
        assert_eq!(chaotic.from_cycle, None);
        assert!(chaotic.k > 0.5, "{}", chaotic.k);
        assert_eq!(chaotic.k, full_k(5.5), "the same series, integrated");
    }

    /// The paper's K–ω curve (91 ω on the up branch, every 5th sweep point): K from repeated
    /// cycles is on the same side of 0.5 as K from integrating every sample, at every ω, and
    /// within 0.05 of it where a cycle was repeated.
    #[test]
    #[ignore]
    fn repeated_cycles_keep_the_papers_k_omega_classification() {
        use crate::analysis::sweep::{Direction, Sweep};
        let job = paper_job();
        let cancel = CancelToken::new();
        let sweep = Sweep {
            params: Params::PAPER,
            integrator: job.integrator,
            settings: Default::default(),
        };
        let mut points = Vec::new();
        sweep
            .run(Direction::Up, &cancel, |s| {
                if s.index % 5 == 0 {
                    points.push((s.omega, s.start))
                }
            })
            .unwrap();
        assert_eq!(points.len(), 91);
        let fast = Mutex::new(Vec::new());
        let t = std::time::Instant::now();
        job.run(&points, 2, &cancel, &|p| fast.lock().unwrap().push(p))
            .unwrap();
        let t_fast = t.elapsed();
        let mut fast = fast.into_inner().unwrap();
        fast.sort_by_key(|p| p.index);
        let t = std::time::Instant::now();
        let full: Vec<f64> = points
            .par_iter()
            .map(|&(omega, start)| {
                let mut sim =
                    Simulation::new(&Params::PAPER.with_omega(omega), &job.integrator, start);
                crate::analysis::run_analyses::zero_one_of_r(&mut sim, &job.zero_one, 1, &cancel)
                    .unwrap()
                    .0
                    .k
            })
            .collect();
        let repeated = fast.iter().filter(|p| p.from_cycle.is_some()).count();
        println!(
            "{repeated} of 91 from a repeated cycle; {t_fast:.2?} vs {:.2?} integrating every sample",
            t.elapsed()
        );
        for (p, &k) in fast.iter().zip(&full) {
            println!(
                "ω {:.2}: K {:.4} vs {k:.4} {:?}",
                p.omega, p.k, p.from_cycle
            );
            assert_eq!(p.k > 0.5, k > 0.5, "ω = {}: {} vs {k}", p.omega, p.k);
            if p.from_cycle.is_some() {
                assert!((p.k - k).abs() < 0.05, "ω = {}: {} vs {k}", p.omega, p.k);
            }
        }
    }
}
