//! K against ω (the paper's Fig. 5): the 0-1 test's K at each ω of a grid, each ω started from the
//! state the continuation sweep reached there, so the K–ω curve follows the same branch as the
//! bifurcation diagram. Given those states the ω points are independent: they are computed in
//! parallel, in any order (coarse-to-fine for the explorer), and streamed as they finish.

use std::sync::atomic::{AtomicUsize, Ordering};

use crate::analysis::lyapunov::LyapunovSettings;
use crate::analysis::rotor::{AnalysisError, lyapunov_of_rotor, zero_one_of_r};
use crate::analysis::zero_one::ZeroOneError;
use crate::model::{Params, State};
use crate::preset::ZeroOneSettings;
use crate::simulate::{CancelToken, IntegratorSettings, Simulation};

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
        let (k, summary, warnings) = match zero_one_of_r(&mut sim, &self.zero_one, 1, cancel) {
            Ok((r, _)) => (r.k, r.summary, r.warnings),
            // r constant to rounding: no dynamics at all, regular by definition.
            Err(AnalysisError::ZeroOne(ZeroOneError::ConstantSeries { .. })) => {
                (0.0, [0.0; 5], vec!["r is constant: regular motion".into()])
            }
            Err(e) => return Err(e),
        };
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
            k,
            summary,
            lambda,
            warnings,
        })
    }

    /// K at every (ω, start state), in the order given, on `threads` threads; `on_point` is called
    /// from the worker threads as each point finishes. Stops at the first error or cancellation.
    pub fn run(
        &self,
        points: &[(f64, State)],
        threads: usize,
        cancel: &CancelToken,
        on_point: &(dyn Fn(KPoint) + Sync),
    ) -> Result<(), AnalysisError> {
        let next = AtomicUsize::new(0);
        let threads = threads.clamp(1, points.len().max(1));
        let results: Vec<Result<(), AnalysisError>> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..threads)
                .map(|_| {
                    scope.spawn(|| {
                        loop {
                            let i = next.fetch_add(1, Ordering::Relaxed);
                            let Some(&(omega, start)) = points.get(i) else {
                                return Ok(());
                            };
                            match self.point(i, omega, start, cancel) {
                                Ok(p) => on_point(p),
                                Err(e) => {
                                    cancel.cancel();
                                    return Err(e);
                                }
                            }
                        }
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|p| {
                        Err(AnalysisError::Simulation(
                            crate::simulate::SimError::from_panic(p),
                        ))
                    })
                })
                .collect()
        });
        // Report a real failure rather than the cancellations it caused in the other threads.
        let mut outcome = Ok(());
        for r in results {
            match r {
                Err(e) if !e.is_cancelled() => return Err(e),
                Err(e) => outcome = Err(e),
                Ok(()) => {}
            }
        }
        outcome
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
