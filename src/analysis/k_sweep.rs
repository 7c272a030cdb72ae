//! K against ω (the paper's Fig. 5): the 0-1 test's K at each ω of a grid, each ω started from the
//! state the continuation sweep reached there, so the K–ω curve follows the same branch as the
//! bifurcation diagram. Given those states the ω points are independent: they are computed in
//! parallel, in any order (coarse-to-fine for the explorer), and streamed as they finish.

use std::panic::AssertUnwindSafe;
use std::sync::Mutex;

use rayon::prelude::*;

use crate::analysis::lyapunov::LyapunovSettings;
use crate::analysis::parallel;
use crate::analysis::rotor::{AnalysisError, lyapunov_of_rotor, zero_one_of_r};
use crate::model::{Params, State};
use crate::preset::ZeroOneSettings;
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
        let (zero_one, _) = zero_one_of_r(&mut sim, &self.zero_one, 1, cancel)?;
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
}
