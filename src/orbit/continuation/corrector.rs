//! The predictor–corrector of pseudo-arclength continuation: from the predictor u + Δs·τ, the
//! corrector solves
//!
//! ```text
//!     P^k(x; p) − x = 0,    τ·(u − u_pred) = 0
//! ```
//!
//! with the bordered Jacobian `[[DP^k − I, ∂P^k/∂q], [τᵀ]]`: Broyden's method from a nearby point's
//! Jacobian first (each step needs only P^k), then Newton's with the monodromy and ∂P^k/∂q at every
//! iterate ([`Ctx::correct`]); and the unit tangent, the null vector of [DP^k − I, ∂P^k/∂q]
//! ([`tangent_of`]).

use nalgebra::{SMatrix, SVector};

use super::settings::ContinuationSettings;
use crate::model::{DIM, Params, State};
use crate::orbit::shoot::{
    FixedPoint, Matrix, PeriodMap, floquet_multipliers, max_norm_diff, period_map,
    period_map_with_sensitivity,
};
use crate::orbit::{OrbitError, OrbitSettings};
use crate::simulate::CancelToken;

/// A point u = (x, q) of the extended space: the state and the scaled parameter q = p/s.
pub(super) type U = SVector<f64, 5>;

/// Everything a corrector needs.
pub(super) struct Ctx<'a> {
    pub(super) base: &'a Params,
    pub(super) cs: &'a ContinuationSettings,
    pub(super) os: &'a OrbitSettings,
    pub(super) cancel: &'a CancelToken,
    pub(super) k: usize,
}

/// A corrected point with what the tests need.
#[derive(Clone, Debug)]
pub(super) struct Solved {
    pub(super) u: U,
    pub(super) fp: FixedPoint,
    pub(super) dpdq: State,
    pub(super) iterations: usize,
}

impl Ctx<'_> {
    pub(super) fn scale(&self) -> f64 {
        self.cs.scale()
    }

    pub(super) fn params_at(&self, q: f64) -> Params {
        self.cs.param.with(self.base, q * self.scale())
    }

    /// P^k at (x, q) with its monodromy and ∂P^k/∂q (in the scaled parameter q), from one
    /// integration of the variational equations with the parameter sensitivity.
    pub(super) fn map_with_dpdq(
        &self,
        x: &State,
        q: f64,
    ) -> Result<(PeriodMap, State), OrbitError> {
        let params = self.params_at(q);
        params
            .validate()
            .map_err(|e| OrbitError::Input(e.to_string()))?;
        let (map, dpdq) =
            period_map_with_sensitivity(&params, x, self.k, self.cs.param, self.os, self.cancel)?;
        Ok((map, dpdq.map(|v| v * self.scale())))
    }

    /// The unit tangent at a solved point, oriented along `orient`.
    pub(super) fn tangent(&self, fp: &FixedPoint, dpdq: &State, orient: &U) -> Option<U> {
        tangent_of(&fp.monodromy, dpdq, orient)
    }

    /// The corrector for F(u) = [P^k(x; q) − x; τ·(u − u_pred)] = 0 from u_pred. It starts
    /// with Broyden's method: Newton steps −A⁻¹F with A first the Jacobian
    /// [DP^k − I, ∂P^k/∂q; τᵀ] of the nearby solved point `near` (the previous point of the
    /// branch), then updated by each step's secant condition, so each iterate needs only the
    /// plain map P^k, about a fifth of the cost of P^k with its monodromy and parameter
    /// sensitivity. Once the residual is below Newton's tolerance, or as soon as it falls by less
    /// than half, Newton's method with the monodromy and ∂P^k/∂q at every iterate takes over; its
    /// first integration at a converged iterate gives the solution's monodromy and ∂P^k/∂q (for
    /// its tangent), so a point costs one such integration instead of one per iteration.
    pub(super) fn correct(&self, pred: &U, tau: &U, near: &Solved) -> Result<Solved, OrbitError> {
        let ftol = self.os.effective_newton_tolerance();
        let mut u = *pred;
        let (broyden_iterations, _) = self.broyden(&mut u, pred, tau, near, ftol)?;
        self.newton(u, pred, tau, ftol, broyden_iterations)
    }

    /// Broyden iterations from `u` (see [`Ctx::correct`]); leaves `u` at the best iterate and
    /// returns how many steps were taken, with the best iterate's residual and plain map.
    pub(super) fn broyden(
        &self,
        u: &mut U,
        pred: &U,
        tau: &U,
        near: &Solved,
        ftol: f64,
    ) -> Result<(usize, Option<(f64, PeriodMap)>), OrbitError> {
        if !near.dpdq.iter().all(|v| v.is_finite()) {
            return Ok((0, None));
        }
        let mut a = newton_matrix(&near.fp.monodromy, &near.dpdq, tau);
        let mut last: Option<(U, U)> = None;
        let mut last_res = f64::INFINITY;
        let mut best = (*u, f64::INFINITY);
        let mut best_map = None;
        let mut steps = 0;
        for _ in 0..BROYDEN_ITERATIONS {
            let x: State = std::array::from_fn(|i| u[i]);
            let params = self.params_at(u[4]);
            // Outside the admissible parameters: Newton (from the best iterate) says so.
            if params.validate().is_err() {
                break;
            }
            let map = match period_map(&params, &x, self.k, false, self.os, self.cancel) {
                Ok(map) => map,
                Err(OrbitError::Cancelled) => return Err(OrbitError::Cancelled),
                Err(_) => break,
            };
            let end = map.end();
            let res = max_norm_diff(&end, &x);
            if res < best.1 {
                best = (*u, res);
                best_map = Some((res, map));
            }
            // Newton's quadratic steps used to end far below its tolerance, near the level at
            // which the map is defined; the located bifurcations depend on that accuracy, so
            // Broyden's cheap steps go on to 10·tol (or until they stall) before handing over.
            let target = ftol.min(self.os.rtol.max(self.os.atol));
            if res <= target || res > BROYDEN_CONTRACTION * last_res {
                break;
            }
            last_res = res;
            // F(u) = [P^k(x) − x; τ·(u − u_pred)].
            let mut f = U::zeros();
            for i in 0..DIM {
                f[i] = end[i] - x[i];
            }
            f[4] = tau.dot(&(*u - pred));
            // Broyden's update: A ← A + (ΔF − A δ) δᵀ / δᵀδ for the last step δ.
            if let Some((delta, f_old)) = last {
                let dd = delta.dot(&delta);
                if dd > 0.0 {
                    let y = f - f_old - a * delta;
                    a += y * delta.transpose() / dd;
                }
            }
            let Some(delta) = a.lu().solve(&(-f)) else {
                break;
            };
            if !delta.iter().all(|v| v.is_finite()) || delta.amax() > 0.5 {
                break;
            }
            *u += delta;
            last = Some((delta, f));
            steps += 1;
        }
        *u = best.0;
        Ok((steps, best_map))
    }

    /// The orbit alone at the corrector's solution from `pred` (see [`Ctx::correct`]): Broyden's
    /// iterations only, so no monodromy; the plain map at the solution gives the orbit's extremes
    /// of r and its contact intervals. `None` where Broyden does not reach Newton's tolerance.
    pub(super) fn correct_orbit(
        &self,
        pred: &U,
        tau: &U,
        near: &Solved,
    ) -> Result<Option<(U, PeriodMap)>, OrbitError> {
        let ftol = self.os.effective_newton_tolerance();
        let mut u = *pred;
        let (_, best) = self.broyden(&mut u, pred, tau, near, ftol)?;
        Ok(best.and_then(|(res, map)| (res <= ftol).then_some((u, map))))
    }

    /// Newton's method with the monodromy and ∂P^k/∂q at every iterate, from `u`, for at most
    /// `max_corrector_iterations` steps; `done` Broyden steps were taken before (they count in the
    /// reported iterations, not in that limit).
    pub(super) fn newton(
        &self,
        mut u: U,
        pred: &U,
        tau: &U,
        ftol: f64,
        done: usize,
    ) -> Result<Solved, OrbitError> {
        let mut last_res = f64::INFINITY;
        let limit = done + self.cs.max_corrector_iterations;
        for it in done..=limit {
            let x: State = std::array::from_fn(|i| u[i]);
            let (map, dpdq) = self.map_with_dpdq(&x, u[4])?;
            let end = map.end();
            let res = max_norm_diff(&end, &x);
            let m = map.monodromy.unwrap_or([[f64::NAN; DIM]; DIM]);
            if res <= ftol {
                let fp = FixedPoint {
                    params: self.params_at(u[4]),
                    period: self.k,
                    points: std::iter::once(x)
                        .chain(map.images.iter().take(self.k - 1).copied())
                        .collect(),
                    monodromy: m,
                    multipliers: floquet_multipliers(&m),
                    min_r: map.min_r,
                    max_r: map.max_r,
                    contact_intervals: map.contact_intervals,
                    iterations: it,
                    residual: res,
                };
                return Ok(Solved {
                    u,
                    fp,
                    dpdq,
                    iterations: it,
                });
            }
            if it == limit || (it >= done + 2 && res > last_res) {
                return Err(OrbitError::NotConverged {
                    iterations: it,
                    residual: res,
                });
            }
            last_res = res;
            let a = newton_matrix(&m, &dpdq, tau);
            let mut g = U::zeros();
            for i in 0..DIM {
                g[i] = x[i] - end[i];
            }
            g[4] = -tau.dot(&(u - pred));
            let delta = a.lu().solve(&g).ok_or(OrbitError::Singular)?;
            if !delta.iter().all(|v| v.is_finite()) {
                return Err(OrbitError::Singular);
            }
            if delta.amax() > 0.5 {
                return Err(OrbitError::NotConverged {
                    iterations: it + 1,
                    residual: res,
                });
            }
            u += delta;
        }
        Err(OrbitError::NotConverged {
            iterations: limit,
            residual: last_res,
        })
    }
}

/// The unit tangent of the branch at a solved point with monodromy `m` and ∂P^k/∂q `dpdq`:
/// the null vector of [DP^k − I, ∂P^k/∂q], oriented along `orient`.
pub(super) fn tangent_of(m: &Matrix, dpdq: &State, orient: &U) -> Option<U> {
    let a = SMatrix::<f64, 5, 5>::from_fn(|i, j| match (i, j) {
        (4, _) => orient[j],
        (_, 4) => dpdq[i],
        _ => m[i][j] - if i == j { 1.0 } else { 0.0 },
    });
    let mut rhs = U::zeros();
    rhs[4] = 1.0;
    let t = a.lu().solve(&rhs)?;
    let n = t.norm();
    if !(n.is_finite() && n > 0.0) {
        return None;
    }
    let t = t / n;
    Some(if t.dot(orient) < 0.0 { -t } else { t })
}

/// Broyden iterations at most per corrector (see [`Ctx::correct`]).
const BROYDEN_ITERATIONS: usize = 8;

/// Broyden's iterations give way to Newton's when the residual falls by less than this factor.
const BROYDEN_CONTRACTION: f64 = 0.5;

/// The Jacobian of [P^k(x; q) − x; τ·u] in u = (x, q): [DP^k − I, ∂P^k/∂q; τᵀ].
fn newton_matrix(m: &Matrix, dpdq: &State, tau: &U) -> SMatrix<f64, 5, 5> {
    SMatrix::<f64, 5, 5>::from_fn(|i, j| match (i, j) {
        (4, _) => tau[j],
        (_, 4) => dpdq[i],
        _ => m[i][j] - if i == j { 1.0 } else { 0.0 },
    })
}
