//! Pseudo-arclength continuation of periodic orbits, detection and location of their
//! bifurcations, and branch switching at period doublings.
//!
//! A branch of period-k orbits is the curve G(x, p) = P^k(x; p) − x = 0 in (x, q), q = p/s with
//! s = |to − from| (so the whole parameter range is one unit of arclength, on the scale of the
//! state). From a point u = (x, q) with unit tangent τ, the predictor is u + Δs·τ and the
//! corrector solves
//!
//! ```text
//!     P^k(x; p) − x = 0,    τ·(u − u_pred) = 0
//! ```
//!
//! whose bordered Jacobian is [[DP^k − I, ∂P^k/∂q], [τᵀ]], DP^k and ∂P^k/∂q from one integration
//! of the variational equations with the parameter sensitivity ([`ParamVariational`]). The
//! corrector takes up to 8 Broyden steps from the previous point's Jacobian (each needs only
//! P^k), then up to `max_corrector_iterations` Newton steps with that integration at every
//! iterate ([`Ctx::correct`]). Because the extended system stays regular at a fold, the branch
//! passes folds and turns back. The step Δs grows by 1.3 after a corrector that converged in ≤ 5
//! iterations (Broyden's and Newton's together), shrinks by 0.7 after one that took more than 7,
//! and halves after one that failed (or turned the tangent by more than ~37°, or moved the state
//! by more than 0.2): near contact changes the map is only piecewise smooth and the corrector
//! struggles, and the step shrinks there. A
//! branch ends with a stated reason: the range end, the point budget, Newton failing at the
//! smallest step, or cancellation; a point that did not converge is never recorded.
//!
//! Between consecutive points, sign changes of test functions detect
//!
//! * period doubling: det(DP^k + I) = Π(μᵢ + 1) (a real multiplier through −1);
//! * fold: the parameter component of the tangent (a turning point; a multiplier through +1);
//! * Neimark–Sacker: Π_{i<j}(μᵢμⱼ − 1) (a complex pair through |μ| = 1; a sign change where no
//!   complex pair is on the circle is a neutral saddle and is discarded);
//! * grazing: max r − 1 over the orbit (it starts or stops touching the stator) and min r − 1
//!   (permanent contact starts to lift off);
//! * contact changes: the number of contact intervals per orbit changes with neither of the above.
//!
//! Each is located by the Illinois variant of regula falsi (bisection for the contact count) on the
//! arclength between the two points, every trial point being a corrected branch point (started on
//! the bracket's chord; for grazing and contact changes without its monodromy), until the bracket
//! is at most `locate_tolerance` wide in the parameter or in arclength (where the map jumps) or 40
//! trials were spent. The reported `accuracy` is the final bracket's half-width in the parameter
//! (never better than the integration tolerance allows: near the zero the test function is as
//! noisy as the map; two branches through different points can place the same doubling 1e-7
//! apart at the default tolerance).
//!
//! At a period doubling the period-2k branch is switched onto by pseudo-arclength along the
//! eigenvector of the multiplier −1 with the parameter free ([`switch_at_period_doubling`]).

use nalgebra::{SMatrix, SVector};
use serde::Serialize;

use super::shoot::{
    FixedPoint, Matrix, PeriodMap, max_norm_diff, newton_fixed_point, period_map,
    period_map_with_sensitivity, real_eigenvector, shorter_period,
};
use super::{MAX_ORBIT_PERIOD, OrbitError, OrbitSettings, Param, check_period, find_orbit};
use crate::model::{DIM, Params, State};
use crate::simulate::{CancelToken, Simulation};

/// Settings of a continuation run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ContinuationSettings {
    /// The parameter continued in.
    pub param: Param,
    /// Where the range starts (the first orbit is found here).
    pub from: f64,
    /// Where the range ends.
    pub to: f64,
    /// Initial step in the scaled arclength (the whole range is 1).
    pub ds: f64,
    /// Smallest step before the branch ends with a Newton failure.
    pub ds_min: f64,
    /// Largest step.
    pub ds_max: f64,
    /// Points per branch.
    pub max_points: usize,
    /// Newton iterations per point, after the corrector's Broyden steps (at most 8).
    pub max_corrector_iterations: usize,
    /// Width (in the parameter) to which bifurcations are located.
    pub locate_tolerance: f64,
    /// Longest period followed through the period-doubling cascade (branch switching stops there,
    /// and a branch whose doubling would exceed it ends at that doubling: [`BranchEnd::CascadeEnd`]).
    pub max_period: usize,
    /// Switch onto the period-2k branch at every period doubling.
    pub switch_branches: bool,
    /// Seed further branches from a coarse up-and-down sweep of this many points (0: none).
    pub seed_steps: usize,
    /// Branches per family.
    pub max_branches: usize,
}

impl Default for ContinuationSettings {
    fn default() -> Self {
        ContinuationSettings {
            param: Param::Omega,
            from: 2.0,
            to: 6.5,
            ds: 0.005,
            ds_min: 1e-5,
            ds_max: 0.02,
            max_points: 2000,
            max_corrector_iterations: 8,
            locate_tolerance: 1e-7,
            max_period: 16,
            switch_branches: true,
            seed_steps: 0,
            max_branches: 24,
        }
    }
}

impl ContinuationSettings {
    /// Check the settings against `base` (the parameters the range applies to); the error names
    /// the setting.
    pub fn validate(&self, base: &Params) -> Result<(), OrbitError> {
        let err = |m: String| Err(OrbitError::Input(m));
        if !self.from.is_finite() || !self.to.is_finite() {
            return err(format!(
                "the range must be finite (got from = {}, to = {})",
                self.from, self.to
            ));
        }
        if self.from == self.to {
            return err(format!(
                "the range is empty (from = to = {}); give two different values",
                self.from
            ));
        }
        for v in [self.from, self.to] {
            self.param.with(base, v).validate().map_err(|e| {
                OrbitError::Input(format!(
                    "the range end {}: {e}",
                    crate::model::short_number(v)
                ))
            })?;
        }
        if !(self.ds_min > 0.0
            && self.ds_min <= self.ds
            && self.ds <= self.ds_max
            && self.ds_max <= 0.5)
        {
            return err(format!(
                "the arclength steps must satisfy 0 < ds_min ≤ ds ≤ ds_max ≤ 0.5 (got {}, {}, {})",
                self.ds_min, self.ds, self.ds_max
            ));
        }
        if self.max_points == 0 || self.max_points > 1_000_000 {
            return err(format!(
                "max_points must be in 1..=1000000 (got {})",
                self.max_points
            ));
        }
        if !(self.locate_tolerance > 0.0 && self.locate_tolerance.is_finite()) {
            return err("locate_tolerance must be > 0".into());
        }
        if self.max_period == 0 || self.max_period > MAX_ORBIT_PERIOD {
            return err(format!(
                "max_period must be in 1..={MAX_ORBIT_PERIOD} (got {})",
                self.max_period
            ));
        }
        if self.seed_steps == 1 || self.seed_steps > 10_000 {
            return err(format!(
                "seed_steps must be 0 or in 2..=10000 (got {})",
                self.seed_steps
            ));
        }
        Ok(())
    }

    fn scale(&self) -> f64 {
        (self.to - self.from).abs()
    }

    fn range(&self) -> (f64, f64) {
        (self.from.min(self.to), self.from.max(self.to))
    }
}

/// One point of a branch: a converged period-k orbit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BranchPoint {
    /// The parameter value.
    pub param: f64,
    /// The first stroboscopic point (x, y, ẋ, ẏ).
    pub state: State,
    /// All k stroboscopic points.
    pub points: Vec<State>,
    /// r of the first point.
    pub r: f64,
    /// All |μ| < 1.
    pub stable: bool,
    /// Floquet multipliers (re, im), largest modulus first.
    pub multipliers: [[f64; 2]; DIM],
    /// Largest |μ|.
    pub mu_max: f64,
    /// Smallest r over the orbit.
    pub min_r: f64,
    /// Largest r over the orbit.
    pub max_r: f64,
    /// Contact intervals per orbit.
    pub contact_intervals: usize,
}

impl BranchPoint {
    /// The point of a branch at parameter value `param` from the fixed point of P^k there.
    pub fn new(param: f64, fp: &FixedPoint) -> Self {
        let s = fp.state();
        BranchPoint {
            param,
            state: s,
            points: fp.points.clone(),
            r: s[0].hypot(s[1]),
            stable: fp.stable(),
            multipliers: fp.multipliers,
            mu_max: fp.mu_max(),
            min_r: fp.min_r,
            max_r: fp.max_r,
            contact_intervals: fp.contact_intervals,
        }
    }
}

/// Why a branch ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "reason", rename_all = "kebab-case")]
pub enum BranchEnd {
    /// The branch left the parameter range.
    RangeEnd { param: f64 },
    /// The point budget was spent.
    PointBudget { points: usize },
    /// The corrector failed at the smallest step (a chaotic region, an orbit that vanished, a
    /// non-smooth point the step cannot pass).
    NewtonFailed { param: f64, detail: String },
    /// The branch ran onto branch `branch` of the family (the same orbits, up to a cyclic shift
    /// of their k points): continuing would compute that branch again.
    Joins { param: f64, branch: usize },
    /// The period-k orbit became a period-`period` orbit (its points repeat after `period`
    /// forcing periods): the branch has reached the period doubling of that orbit it was born at,
    /// where it meets the shorter-period branch.
    ShorterPeriod { param: f64, period: usize },
    /// The branch doubled at `param` onto period `period`, beyond the longest period the cascade
    /// is followed to: past it the orbit is unstable and nothing more of the cascade can be
    /// switched onto, so the branch (of that longest period, whose points each cost k forcing
    /// periods of the variational equations) ends there. Only when branches are switched.
    CascadeEnd { param: f64, period: usize },
    /// The job was cancelled.
    Cancelled,
}

impl BranchEnd {
    /// The reason as one word.
    pub fn reason(&self) -> &'static str {
        match self {
            BranchEnd::RangeEnd { .. } => "range-end",
            BranchEnd::PointBudget { .. } => "point-budget",
            BranchEnd::NewtonFailed { .. } => "newton-failed",
            BranchEnd::Joins { .. } => "joins-branch",
            BranchEnd::ShorterPeriod { .. } => "shorter-period",
            BranchEnd::CascadeEnd { .. } => "cascade-end",
            BranchEnd::Cancelled => "cancelled",
        }
    }
}

impl std::fmt::Display for BranchEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BranchEnd::RangeEnd { param } => write!(f, "range end at {param}"),
            BranchEnd::PointBudget { points } => write!(f, "point budget ({points}) spent"),
            BranchEnd::NewtonFailed { param, detail } => {
                write!(f, "Newton failed beyond {param}: {detail}")
            }
            BranchEnd::Joins { param, branch } => write!(f, "joins branch {branch} at {param}"),
            BranchEnd::ShorterPeriod { param, period } => write!(
                f,
                "the orbit becomes period-{period} at {param} (the period doubling it was born at)"
            ),
            BranchEnd::CascadeEnd { param, period } => write!(
                f,
                "doubles at {param} onto period {period}, beyond the longest period followed"
            ),
            BranchEnd::Cancelled => f.write_str("cancelled"),
        }
    }
}

/// A continued branch of period-k orbits.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Branch {
    /// The parameter continued in.
    pub param: Param,
    /// The period k.
    pub period: usize,
    /// The points in continuation order.
    pub points: Vec<BranchPoint>,
    /// Why it ended.
    pub end: BranchEnd,
    /// Index of the branch this one was switched from at a period doubling.
    pub parent: Option<usize>,
}

/// The kind of a bifurcation point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BifurcationKind {
    /// A real multiplier through −1.
    PeriodDoubling,
    /// A turning point (a multiplier through +1).
    Fold,
    /// A complex pair through |μ| = 1.
    NeimarkSacker,
    /// The orbit starts or stops touching the stator (max r = 1), or permanent contact starts to
    /// lift off (min r = 1).
    Grazing,
    /// The number of contact intervals per orbit changes.
    ContactChange,
}

impl BifurcationKind {
    /// The name used in JSON.
    pub fn name(self) -> &'static str {
        match self {
            BifurcationKind::PeriodDoubling => "period-doubling",
            BifurcationKind::Fold => "fold",
            BifurcationKind::NeimarkSacker => "neimark-sacker",
            BifurcationKind::Grazing => "grazing",
            BifurcationKind::ContactChange => "contact-change",
        }
    }

    /// The short mark (PD, SN, NS, G, C).
    pub fn mark(self) -> &'static str {
        match self {
            BifurcationKind::PeriodDoubling => "PD",
            BifurcationKind::Fold => "SN",
            BifurcationKind::NeimarkSacker => "NS",
            BifurcationKind::Grazing => "G",
            BifurcationKind::ContactChange => "C",
        }
    }
}

/// A located bifurcation point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Bifurcation {
    /// What happens there.
    #[serde(rename = "type")]
    pub kind: BifurcationKind,
    /// Where (the best estimate).
    pub param: f64,
    /// Half-width of the final bracket in the parameter.
    pub accuracy: f64,
    /// Period of the orbit that bifurcates.
    pub period: usize,
    /// Its first stroboscopic point there.
    pub state: State,
    /// Its multipliers there.
    pub multipliers: [[f64; 2]; DIM],
    /// For Neimark–Sacker: arg μ / 2π of the pair on the circle.
    pub angle: Option<f64>,
    /// Index of the branch in its family.
    pub branch: usize,
    /// A human-readable note (e.g. "max r = 1: starts touching").
    pub detail: String,
    #[serde(skip)]
    monodromy: Option<super::shoot::Matrix>,
    /// The index of the branch point after which it was located (so a branch cut short keeps
    /// the events before the cut).
    #[serde(skip)]
    segment: usize,
}

/// A family of branches and their bifurcations.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Family {
    /// The branches, in the order they were computed.
    pub branches: Vec<Branch>,
    /// The located bifurcations, by branch then parameter order along it.
    pub bifurcations: Vec<Bifurcation>,
}

type U = SVector<f64, 5>;

/// Everything a corrector needs.
struct Ctx<'a> {
    base: &'a Params,
    cs: &'a ContinuationSettings,
    os: &'a OrbitSettings,
    cancel: &'a CancelToken,
    k: usize,
}

/// A corrected point with what the tests need.
#[derive(Clone, Debug)]
struct Solved {
    u: U,
    fp: FixedPoint,
    dpdq: State,
    iterations: usize,
}

/// Test-function values at a point.
#[derive(Clone, Copy, Debug)]
struct Tests {
    pd: f64,
    fold: f64,
    ns: f64,
    graze_max: f64,
    graze_min: f64,
    contacts: usize,
}

fn cmul(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]]
}

fn tests_of(fp: &FixedPoint, tangent: &U) -> Tests {
    let mu = fp.multipliers;
    let mut pd = [1.0, 0.0];
    for m in mu {
        pd = cmul(pd, [m[0] + 1.0, m[1]]);
    }
    let mut ns = [1.0, 0.0];
    for i in 0..DIM {
        for j in i + 1..DIM {
            let p = cmul(mu[i], mu[j]);
            ns = cmul(ns, [p[0] - 1.0, p[1]]);
        }
    }
    Tests {
        pd: pd[0],
        fold: tangent[4],
        ns: ns[0],
        graze_max: fp.max_r - 1.0,
        graze_min: fp.min_r - 1.0,
        contacts: fp.contact_intervals,
    }
}

impl Ctx<'_> {
    fn scale(&self) -> f64 {
        self.cs.scale()
    }

    fn params_at(&self, q: f64) -> Params {
        self.cs.param.with(self.base, q * self.scale())
    }

    /// P^k at (x, q) with its monodromy and ∂P^k/∂q (in the scaled parameter q), from one
    /// integration of the variational equations with the parameter sensitivity.
    fn map_with_dpdq(&self, x: &State, q: f64) -> Result<(PeriodMap, State), OrbitError> {
        let params = self.params_at(q);
        params
            .validate()
            .map_err(|e| OrbitError::Input(e.to_string()))?;
        let (map, dpdq) =
            period_map_with_sensitivity(&params, x, self.k, self.cs.param, self.os, self.cancel)?;
        Ok((map, dpdq.map(|v| v * self.scale())))
    }

    /// The unit tangent at a solved point, oriented along `orient`.
    fn tangent(&self, fp: &FixedPoint, dpdq: &State, orient: &U) -> Option<U> {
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
    fn correct(&self, pred: &U, tau: &U, near: &Solved) -> Result<Solved, OrbitError> {
        let ftol = self.os.effective_newton_tolerance();
        let mut u = *pred;
        let (broyden_iterations, _) = self.broyden(&mut u, pred, tau, near, ftol)?;
        self.newton(u, pred, tau, ftol, broyden_iterations)
    }

    /// Broyden iterations from `u` (see [`Ctx::correct`]); leaves `u` at the best iterate and
    /// returns how many steps were taken, with the best iterate's residual and plain map.
    fn broyden(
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
    fn correct_orbit(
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
    fn newton(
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
                    multipliers: super::shoot::floquet_multipliers(&m),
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
fn tangent_of(m: &Matrix, dpdq: &State, orient: &U) -> Option<U> {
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

/// Continue the branch through `start` (a converged period-k orbit, with the parameter at its
/// value in `start.params`) towards `towards`, within `cs`'s range. Returns the branch and the
/// bifurcations located on it (with `branch` set to `index`). `on_point` is called for every
/// accepted point.
#[allow(clippy::too_many_arguments)]
pub fn continue_branch(
    base: &Params,
    start: &FixedPoint,
    towards: f64,
    cs: &ContinuationSettings,
    os: &OrbitSettings,
    index: usize,
    cancel: &CancelToken,
    on_point: &mut dyn FnMut(&BranchPoint),
) -> Result<(Branch, Vec<Bifurcation>), OrbitError> {
    continue_branch_beside(
        base,
        start,
        towards,
        false,
        cs,
        os,
        index,
        cancel,
        on_point,
        &[],
    )
}

/// [`continue_branch`], ending the branch (with [`BranchEnd::Joins`]) at the first point after
/// the start that lies on one of `existing` (see [`lies_on`]), and (with
/// [`BranchEnd::ShorterPeriod`]) where the orbit's points repeat after fewer than k periods.
#[allow(clippy::too_many_arguments)]
fn continue_branch_beside(
    base: &Params,
    start: &FixedPoint,
    towards: f64,
    doubled: bool,
    cs: &ContinuationSettings,
    os: &OrbitSettings,
    index: usize,
    cancel: &CancelToken,
    on_point: &mut dyn FnMut(&BranchPoint),
    existing: &[Branch],
) -> Result<(Branch, Vec<Bifurcation>), OrbitError> {
    cs.validate(base)?;
    os.validate()?;
    check_period(start.period)?;
    let ctx = Ctx {
        base,
        cs,
        os,
        cancel,
        k: start.period,
    };
    let overlap = Overlap {
        base,
        param: cs.param,
        os,
        cancel,
    };
    let scale = cs.scale();
    let (lo, hi) = cs.range();
    let p0 = cs.param.get(&start.params);
    let dir = if towards >= p0 { 1.0 } else { -1.0 };
    let x0 = start.state();
    let mut u = U::from_fn(|i, _| if i < DIM { x0[i] } else { p0 / scale });
    let dpdq = ctx.map_with_dpdq(&x0, u[4])?.1;
    let mut orient = U::zeros();
    orient[4] = dir;
    let mut ds = cs.ds;
    if doubled && start.period.is_multiple_of(2) {
        // Switched onto at a period doubling. Next to the doubling the period-k branch is a
        // parabola with its vertex there, whose radius of curvature is of the order of the
        // orbit's split x − P^{k/2}(x): a first step larger than that leaves Newton's basin of
        // the branch (at the paper's 8 → 16 doubling near ω = 3.2356 a first step of 5e-3 from a
        // split of 9e-4 went through the vertex onto the period-8 orbit, a fixed point of P^16
        // too). The step control grows it from there.
        let half = &start.points[start.period / 2];
        let split = (0..DIM).fold(0.0f64, |m, i| m.max((x0[i] - half[i]).abs()));
        if split > 0.0 {
            ds = ds.min(split).max(4.0 * cs.ds_min);
        }
    }
    let mut tau = ctx
        .tangent(start, &dpdq, &orient)
        .ok_or(OrbitError::Singular)?;
    let mut cur = Solved {
        u,
        fp: start.clone(),
        dpdq,
        iterations: 0,
    };
    let mut tests = tests_of(&cur.fp, &tau);
    let mut points = vec![BranchPoint::new(p0, &cur.fp)];
    on_point(&points[0]);
    let mut bifs = Vec::new();
    let mut creeping = 0usize;
    let mut failed_in_a_row = 0usize;
    let end = loop {
        if cancel.is_cancelled() {
            break BranchEnd::Cancelled;
        }
        if points.len() >= cs.max_points {
            break BranchEnd::PointBudget {
                points: points.len(),
            };
        }
        // Do not step beyond the range end: aim at it when the step would cross it.
        let p_cur = u[4] * scale;
        let bound = if tau[4] * scale >= 0.0 { hi } else { lo };
        let mut step = ds;
        let mut at_end = false;
        if tau[4].abs() > 1e-12 {
            let to_bound = (bound / scale - u[4]) / tau[4];
            if to_bound >= 0.0 && to_bound <= step * 1.0001 {
                step = to_bound.max(cs.ds_min);
                at_end = true;
            }
        }
        let pred = u + tau * step;
        let attempt = ctx.correct(&pred, &tau, &cur);
        let accepted = match attempt {
            Ok(s) => {
                let ntau = ctx.tangent(&s.fp, &s.dpdq, &tau);
                let dx = (0..DIM).fold(0.0f64, |m, i| m.max((s.u[i] - u[i]).abs()));
                // The corrector moves on the hyperplane through the predictor, and on a smooth
                // branch only by about κ·step²/2; a correction longer than the step itself has
                // slid along the hyperplane onto another part of the branch (where the branch
                // is nearly vertical the hyperplane is nearly parallel to the parameter axis).
                let slid = (s.u - pred).norm() > step.max(10.0 * cs.ds_min);
                match ntau {
                    Some(nt) if nt.dot(&tau) > 0.8 && dx < 0.2 && !slid => Some((s, nt)),
                    _ => None,
                }
            }
            Err(OrbitError::Cancelled) => break BranchEnd::Cancelled,
            Err(OrbitError::Input(m)) => {
                break BranchEnd::NewtonFailed {
                    param: p_cur,
                    detail: m,
                };
            }
            Err(_) => None,
        };
        let Some((next, ntau)) = accepted else {
            // Halve once; after failures in a row quarter, so the end of a branch (a chaotic
            // region, a vanished orbit) is found in half the attempts.
            ds *= if failed_in_a_row == 0 { 0.5 } else { 0.25 };
            failed_in_a_row += 1;
            if ds < cs.ds_min {
                break BranchEnd::NewtonFailed {
                    param: p_cur,
                    detail: format!(
                        "the corrector did not converge down to the smallest step {:.1e}",
                        cs.ds_min
                    ),
                };
            }
            continue;
        };
        failed_in_a_row = 0;
        let p_next = next.u[4] * scale;
        if p_next < lo - 1e-9 * scale || p_next > hi + 1e-9 * scale {
            // Overshot the range end after all: aim more carefully.
            ds = (ds * 0.5).max(cs.ds_min);
            if ds <= cs.ds_min {
                break BranchEnd::RangeEnd { param: p_cur };
            }
            continue;
        }
        let ntests = tests_of(&next.fp, &ntau);
        let located = bifs.len();
        locate_all(
            &ctx, &cur, &tau, step, &tests, &next, &ntests, index, &mut bifs,
        );
        let segment = points.len() - 1;
        for b in &mut bifs[located..] {
            b.segment = segment;
        }
        let point = BranchPoint::new(p_next, &next.fp);
        on_point(&point);
        let shorter = shorter_period(&point.points, same_orbit_tolerance(os));
        let joins = overlap
            .lies_on(existing, 0, &point)
            .or_else(|| overlap.on_branch(&points, &point, true).then_some(index));
        points.push(point);
        if let Some(period) = shorter {
            break BranchEnd::ShorterPeriod {
                param: p_next,
                period,
            };
        }
        if let Some(branch) = joins {
            break BranchEnd::Joins {
                param: p_next,
                branch,
            };
        }
        // Only where the orbit is unstable past the doubling: a branch that regains stability
        // there goes on.
        if cs.switch_branches
            && 2 * ctx.k > cs.max_period
            && !next.fp.stable()
            && let Some(pd) = bifs[located..]
                .iter()
                .find(|b| b.kind == BifurcationKind::PeriodDoubling)
        {
            break BranchEnd::CascadeEnd {
                param: pd.param,
                period: 2 * ctx.k,
            };
        }
        // Creeping at the smallest steps through a run of non-smooth points (contact changes
        // one after another) costs without end: stop after 20 such points in a row.
        creeping = if step <= 10.0 * cs.ds_min {
            creeping + 1
        } else {
            0
        };
        if creeping >= 20 {
            break BranchEnd::NewtonFailed {
                param: p_next,
                detail: format!(
                    "20 points in a row at steps ≤ {:.0e}: the map is not smooth enough here",
                    10.0 * cs.ds_min
                ),
            };
        }
        // Grow the step while the corrector needs few iterations (Broyden's and Newton's
        // together: a point typically takes four, most of them Broyden's), shrink it when it
        // needs many.
        ds = if next.iterations <= 5 {
            (ds * 1.3).min(cs.ds_max)
        } else if next.iterations > 7 {
            (ds * 0.7).max(cs.ds_min)
        } else {
            ds
        };
        u = next.u;
        tau = ntau;
        tests = ntests;
        cur = next;
        if at_end || (p_next - bound).abs() <= 1e-9 * scale {
            break BranchEnd::RangeEnd { param: p_next };
        }
    };
    merge_repeated_events(&mut bifs, cs.locate_tolerance);
    Ok((
        Branch {
            param: cs.param,
            period: start.period,
            points,
            end,
            parent: None,
        },
        bifs,
    ))
}

/// One mark per event: of the events of one kind located on one branch closer together in the
/// parameter than the location tolerance (or than their brackets' half-widths together), only
/// the first along the branch is kept. Near contact changes the map is only piecewise smooth
/// and a multiplier can cross a test value several times within one bracket; that is one event.
fn merge_repeated_events(bifs: &mut Vec<Bifurcation>, tolerance: f64) {
    bifs.sort_by(|x, y| x.segment.cmp(&y.segment).then(x.param.total_cmp(&y.param)));
    let mut kept: Vec<Bifurcation> = Vec::with_capacity(bifs.len());
    for b in bifs.drain(..) {
        let repeated = kept.iter().any(|k| {
            k.kind == b.kind
                && k.branch == b.branch
                && (k.param - b.param).abs() <= tolerance.max(k.accuracy + b.accuracy)
        });
        if !repeated {
            kept.push(b);
        }
    }
    kept.sort_by(|x, y| x.param.total_cmp(&y.param));
    *bifs = kept;
}

/// Two orbits closer than this (in the max norm, after the best cyclic shift) are one orbit:
/// 2000× Newton's residual bound, the accuracy to which a converged orbit is known a little
/// away from multipliers at ±1.
fn same_orbit_tolerance(os: &OrbitSettings) -> f64 {
    2e3 * os.effective_newton_tolerance()
}

/// The distance between the period-k orbits `a` and `b` (k points each) as sets of points on a
/// cycle: min over shifts s of max_i |a_i − b_{(i+s) mod k}|∞ (s ≠ 0 only, with `shifted_only`).
fn orbit_distance(a: &[State], b: &[State], shifted_only: bool) -> f64 {
    let k = a.len();
    if k != b.len() || k == 0 {
        return f64::INFINITY;
    }
    (usize::from(shifted_only)..k)
        .map(|s| (0..k).fold(0.0f64, |m, i| m.max(max_norm_diff(&a[i], &b[(i + s) % k]))))
        .fold(f64::INFINITY, f64::min)
}

/// Where orbits are compared, and how.
struct Overlap<'a> {
    base: &'a Params,
    param: Param,
    os: &'a OrbitSettings,
    cancel: &'a CancelToken,
}

impl Overlap<'_> {
    /// Whether the orbit `point` (at its parameter p, with its k points) lies on the branch
    /// `branch` (points of the same period, in continuation order): one of its segments
    /// [pᵢ, pᵢ₊₁] contains p (every such segment is tried, since a branch that folds back covers
    /// p more than once), and the linear interpolation of the segment's orbits at p is within
    /// [`same_orbit_tolerance`] of the orbit up to a cyclic shift, or — when it is only within
    /// the segment's own variation plus 1e-4 (interpolation is coarse where the orbit moves
    /// fast) — Newton on P^k at p from the interpolated orbit converges to the orbit (again
    /// within that tolerance, up to a shift). With `shifted_only`, only a shift s ≠ 0 counts (a
    /// branch compared with its own earlier points: the period-2k branch born at a period
    /// doubling passes the doubling and comes back as itself shifted by k).
    fn on_branch(&self, branch: &[BranchPoint], point: &BranchPoint, shifted_only: bool) -> bool {
        let tol = same_orbit_tolerance(self.os);
        let k = point.points.len();
        let p = point.param;
        if branch.first().is_none_or(|b| b.points.len() != k) {
            return false;
        }
        if let [q] = branch {
            return q.param == p && orbit_distance(&q.points, &point.points, shifted_only) <= tol;
        }
        branch.windows(2).any(|w| {
            let (a, c) = (&w[0], &w[1]);
            if (p - a.param) * (p - c.param) > 0.0 {
                return false;
            }
            let t = if c.param != a.param {
                (p - a.param) / (c.param - a.param)
            } else {
                0.0
            };
            let interp: Vec<State> = a
                .points
                .iter()
                .zip(&c.points)
                .map(|(pa, pc)| std::array::from_fn(|i| pa[i] + t * (pc[i] - pa[i])))
                .collect();
            let spread = a
                .points
                .iter()
                .zip(&c.points)
                .fold(0.0f64, |m, (pa, pc)| m.max(max_norm_diff(pa, pc)));
            let d = orbit_distance(&interp, &point.points, shifted_only);
            if d <= tol {
                return true;
            }
            if d > 1e-4 + spread {
                return false;
            }
            newton_fixed_point(
                &self.param.with(self.base, p),
                &interp[0],
                k,
                self.os,
                self.cancel,
            )
            .is_ok_and(|fp| orbit_distance(&fp.points, &point.points, shifted_only) <= tol)
        })
    }

    /// The index (counted from `first`) of the first of `branches` on which `point` lies.
    fn lies_on(&self, branches: &[Branch], first: usize, point: &BranchPoint) -> Option<usize> {
        branches
            .iter()
            .position(|b| b.period == point.points.len() && self.on_branch(&b.points, point, false))
            .map(|n| first + n)
    }
}

/// Detect and locate every event between `a` (with tangent `ta`) and `b`, `ds` apart.
#[allow(clippy::too_many_arguments)]
fn locate_all(
    ctx: &Ctx,
    a: &Solved,
    ta: &U,
    ds: f64,
    fa: &Tests,
    b: &Solved,
    fb: &Tests,
    branch: usize,
    out: &mut Vec<Bifurcation>,
) {
    let changes = |x: f64, y: f64| (x > 0.0) != (y > 0.0) && x != 0.0 && y != 0.0;
    type Pick = fn(&Tests) -> f64;
    let mut todo: Vec<(BifurcationKind, Pick, &'static str)> = Vec::new();
    if changes(fa.pd, fb.pd) {
        todo.push((BifurcationKind::PeriodDoubling, |t| t.pd, ""));
    }
    if changes(fa.fold, fb.fold) {
        todo.push((BifurcationKind::Fold, |t| t.fold, ""));
    }
    if changes(fa.ns, fb.ns) {
        todo.push((BifurcationKind::NeimarkSacker, |t| t.ns, ""));
    }
    let graze_max = changes(fa.graze_max, fb.graze_max);
    let graze_min = changes(fa.graze_min, fb.graze_min);
    if graze_max {
        todo.push((
            BifurcationKind::Grazing,
            |t| t.graze_max,
            if fa.graze_max < 0.0 {
                "max r = 1: the orbit starts touching the stator"
            } else {
                "max r = 1: the orbit stops touching the stator"
            },
        ));
    }
    if graze_min {
        todo.push((
            BifurcationKind::Grazing,
            |t| t.graze_min,
            if fa.graze_min > 0.0 {
                "min r = 1: permanent contact starts to lift off"
            } else {
                "min r = 1: the orbit settles into permanent contact"
            },
        ));
    }
    let scale = ctx.scale();
    // Every trial point lies on a hyperplane s = const orthogonal to `ta` (as `b` does at s = ds);
    // the corrector starts on the chord between the bracket's ends, which is on that hyperplane
    // too and, as the bracket shrinks, within O(width²) of the branch, so Broyden's steps from the
    // nearer end's Jacobian converge in one or two.
    let chord = |s: f64, lo: &(f64, U), hi: &(f64, U)| -> U {
        let w = if hi.0 > lo.0 {
            ((s - lo.0) / (hi.0 - lo.0)).clamp(0.0, 1.0)
        } else {
            0.5
        };
        lo.1 + (hi.1 - lo.1) * w
    };
    let near = |s: f64| if s <= 0.5 * ds { a } else { b };
    // Located: the bracket's ends are within the tolerance in the parameter, or in arclength
    // (|dq/ds| ≤ 1): where the corrector's solutions still differ then, the map jumps there
    // (a non-smooth point), and halving the bracket further resolves nothing.
    let resolved = |lo: &(f64, U), hi: &(f64, U)| {
        let tol = ctx.cs.locate_tolerance;
        ((hi.1[4] - lo.1[4]) * scale).abs() <= tol || (hi.0 - lo.0) * scale <= tol
    };
    // A trial point's tangent is needed only for the fold test; the grazing and contact tests
    // depend on the orbit alone (no monodromy), the others on its multipliers.
    // A trial solution beyond the bracket's reach is another part of the branch (the corrector
    // jumped): the bracket is not resolved by the points it holds, and the location stops.
    let reach = |lo: &(f64, U), hi: &(f64, U)| (hi.1 - lo.1).amax() + 1e-9;
    let eval = |s: f64, lo: &(f64, U), hi: &(f64, U), kind: Option<BifurcationKind>| {
        let pred = chord(s, lo, hi);
        let within = |u: &U| (u - pred).amax() <= reach(lo, hi);
        if matches!(kind, None | Some(BifurcationKind::Grazing))
            && let Ok(Some((u, map))) = ctx.correct_orbit(&pred, ta, near(s))
            && within(&u)
        {
            let tests = Tests {
                pd: f64::NAN,
                fold: f64::NAN,
                ns: f64::NAN,
                graze_max: map.max_r - 1.0,
                graze_min: map.min_r - 1.0,
                contacts: map.contact_intervals,
            };
            return Some((u, None, tests));
        }
        let sol = ctx.correct(&pred, ta, near(s)).ok()?;
        if !within(&sol.u) {
            return None;
        }
        let t = if kind == Some(BifurcationKind::Fold) {
            ctx.tangent(&sol.fp, &sol.dpdq, ta)?
        } else {
            *ta
        };
        let tests = tests_of(&sol.fp, &t);
        Some((sol.u, Some(sol), tests))
    };
    // The orbit with its monodromy at a located point found by orbit-only trials.
    let solve_at =
        |s: f64, lo: &(f64, U), hi: &(f64, U)| ctx.correct(&chord(s, lo, hi), ta, near(s));
    for (kind, pick, detail) in todo {
        let (mut lo, mut hi) = ((0.0, a.u), (ds, b.u));
        let (mut flo, mut fhi) = (pick(fa), pick(fb));
        let mut best: Option<(f64, U, Option<Solved>)> = None;
        let mut side = 0i8;
        for _ in 0..40 {
            if resolved(&lo, &hi) {
                break;
            }
            let mut m = (lo.0 * fhi - hi.0 * flo) / (fhi - flo);
            if !(m > lo.0 && m < hi.0 && m.is_finite()) {
                m = 0.5 * (lo.0 + hi.0);
            }
            let Some((um, sol, t)) = eval(m, &lo, &hi, Some(kind)) else {
                break;
            };
            let fm = pick(&t);
            if (fm > 0.0) == (flo > 0.0) {
                lo = (m, um);
                flo = fm;
                if side == 1 {
                    fhi *= 0.5;
                }
                side = 1;
            } else {
                hi = (m, um);
                fhi = fm;
                if side == -1 {
                    flo *= 0.5;
                }
                side = -1;
            }
            best = Some((m, um, sol));
            if fm == 0.0 {
                break;
            }
        }
        let (plo, phi) = (lo.1[4] * scale, hi.1[4] * scale);
        let sol = match best {
            Some((_, _, Some(sol))) => sol,
            Some((m, _, None)) => match solve_at(m, &lo, &hi) {
                Ok(sol) => sol,
                Err(_) => continue,
            },
            None => if flo.abs() < fhi.abs() { a } else { b }.clone(),
        };
        let mu = sol.fp.multipliers;
        let mut angle = None;
        let mut note = detail.to_string();
        if kind == BifurcationKind::NeimarkSacker {
            // The pair on the circle: complex, |μ| closest to 1.
            let pair = mu.iter().filter(|m| m[1].abs() > 1e-8).min_by(|x, y| {
                (x[0].hypot(x[1]) - 1.0)
                    .abs()
                    .total_cmp(&(y[0].hypot(y[1]) - 1.0).abs())
            });
            match pair {
                Some(m) if (m[0].hypot(m[1]) - 1.0).abs() < 1e-2 => {
                    angle = Some(m[1].atan2(m[0]).abs() / std::f64::consts::TAU);
                }
                // A neutral saddle (μᵢμⱼ = 1 for real μ), not a bifurcation.
                _ => continue,
            }
        }
        if kind == BifurcationKind::PeriodDoubling {
            let nearest = mu
                .iter()
                .filter(|m| m[1].abs() < 1e-8)
                .map(|m| m[0])
                .min_by(|x, y| (x + 1.0).abs().total_cmp(&(y + 1.0).abs()))
                .unwrap_or(f64::NAN);
            // A sign change of det(DP^k + I) without a multiplier near −1 is a jump of the
            // multipliers across a non-smooth point (a contact change), not a period doubling.
            if (nearest + 1.0).abs().is_nan() || (nearest + 1.0).abs() >= 0.05 {
                continue;
            }
            note = format!("real multiplier {nearest:.6} at the located point");
        }
        out.push(Bifurcation {
            kind,
            param: sol.u[4] * scale,
            accuracy: 0.5 * (phi - plo).abs(),
            period: ctx.k,
            state: sol.fp.state(),
            multipliers: mu,
            angle,
            branch,
            detail: note,
            monodromy: Some(sol.fp.monodromy),
            segment: 0,
        });
    }
    // A change of the contact pattern that no grazing explains: bisection on the count.
    if fa.contacts != fb.contacts && !graze_max && !graze_min {
        let (mut lo, mut hi) = ((0.0, a.u), (ds, b.u));
        for _ in 0..40 {
            if resolved(&lo, &hi) {
                break;
            }
            let m = 0.5 * (lo.0 + hi.0);
            let Some((um, _, t)) = eval(m, &lo, &hi, None) else {
                break;
            };
            if t.contacts == fa.contacts {
                lo = (m, um);
            } else {
                hi = (m, um);
            }
        }
        let (plo, phi) = (lo.1[4] * scale, hi.1[4] * scale);
        // The located point on the far side (the new pattern), with its multipliers.
        let best = if hi.0 < ds {
            solve_at(hi.0, &hi, &hi).unwrap_or_else(|_| b.clone())
        } else {
            b.clone()
        };
        out.push(Bifurcation {
            kind: BifurcationKind::ContactChange,
            param: 0.5 * (plo + phi),
            accuracy: 0.5 * (phi - plo).abs(),
            period: ctx.k,
            state: best.fp.state(),
            multipliers: best.fp.multipliers,
            angle: None,
            branch,
            detail: format!(
                "contact intervals per orbit {} → {}",
                fa.contacts, fb.contacts
            ),
            monodromy: Some(best.fp.monodromy),
            segment: 0,
        });
    }
    out.sort_by(|x, y| x.param.total_cmp(&y.param));
}

/// The period-2k orbit born at a period doubling of a period-k orbit, by the branch switch of
/// pseudo-arclength continuation: at the doubling u* = (x*, q*) the period-2k branch leaves the
/// period-k one along (v, 0), v the eigenvector of the multiplier at −1. With t₂ that direction
/// made orthogonal to the period-k branch's tangent t₁ (so the hyperplane below meets the
/// period-k branch only far away), Newton's method on
///
/// ```text
/// P^{2k}(x; q) − x = 0,   t₂ · (u − u* − ε t₂) = 0      (u = (x, q), q free)
/// ```
///
/// from u* + ε t₂ (ε = 10⁻³, then 10⁻⁴, in the scaled arclength) finds the orbit on whichever
/// side of the doubling it exists, super- or subcritical, in a few iterations, and fails as
/// fast where it does not. A result that is the period-k orbit (|P^k(x) − x| below 1000× Newton's
/// tolerance) is refused. Returns the orbit and the side of the doubling it lies on (±1; 0 when
/// it lies at the doubling's parameter to rounding).
///
/// Newton's basin there is only of the size of the branch's curvature (the Jacobian is
/// singular at u*, and the predictor is O(ε²) off), so where this fails the switch falls back
/// to [`switch_at_fixed_parameter`] at `offset` beyond the doubling on the side `dir`.
#[allow(clippy::too_many_arguments)]
pub fn switch_at_period_doubling(
    base: &Params,
    cs: &ContinuationSettings,
    pd: &Bifurcation,
    dir: f64,
    offset: f64,
    os: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<(FixedPoint, f64), OrbitError> {
    match switch_by_arclength(base, cs, pd, os, cancel) {
        Err(OrbitError::Cancelled) => Err(OrbitError::Cancelled),
        Ok(found) => Ok(found),
        Err(_) => switch_at_fixed_parameter(base, cs.param, pd, dir, offset, os, cancel)
            .map(|fp| (fp, dir)),
    }
}

/// The period-2k orbit born at a period doubling of a period-k orbit, at a parameter `offset`
/// beyond it on the side `dir` (±1): Newton on P^{2k} at that parameter from x_k ± ε·v (x_k the
/// period-k orbit there, v the eigenvector of the multiplier at −1), for ε = 1e-3 … 0.1,
/// accepting the first result that is not the period-k orbit itself (|P^k(x) − x| above 1000×
/// Newton's tolerance). Slower than [`switch_at_period_doubling`]'s arclength switch (up to ten
/// Newton runs), and the fallback where that fails.
fn switch_at_fixed_parameter(
    base: &Params,
    param: Param,
    pd: &Bifurcation,
    dir: f64,
    offset: f64,
    os: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<FixedPoint, OrbitError> {
    let k = pd.period;
    check_period(2 * k)?;
    let (_, v) = doubling_eigenvector(pd)?;
    let ps = pd.param + dir * offset;
    let params = param.with(base, ps);
    let parent = newton_fixed_point(&params, &pd.state, k, os, cancel)?;
    let xk = parent.state();
    let ftol = os.effective_newton_tolerance();
    let mut last = OrbitError::NotConverged {
        iterations: 0,
        residual: f64::NAN,
    };
    for eps in [1e-3, 3e-3, 1e-2, 3e-2, 0.1] {
        for sign in [1.0, -1.0] {
            let guess: State = std::array::from_fn(|i| xk[i] + sign * eps * v[i]);
            match newton_fixed_point(&params, &guess, 2 * k, os, cancel) {
                Ok(fp) if max_norm_diff(&fp.points[k], &fp.points[0]) > 1e3 * ftol => {
                    return Ok(fp);
                }
                Ok(_) => {}
                Err(OrbitError::Cancelled) => return Err(OrbitError::Cancelled),
                Err(e) => last = e,
            }
        }
    }
    Err(last)
}

/// The monodromy at a period doubling and the unit eigenvector of its real multiplier nearest −1.
fn doubling_eigenvector(pd: &Bifurcation) -> Result<(Matrix, State), OrbitError> {
    let m = pd.monodromy.ok_or(OrbitError::Singular)?;
    let mu = pd
        .multipliers
        .iter()
        .filter(|m| m[1].abs() < 1e-8)
        .map(|m| m[0])
        .min_by(|x, y| (x + 1.0).abs().total_cmp(&(y + 1.0).abs()))
        .unwrap_or(-1.0);
    Ok((m, real_eigenvector(&m, mu)))
}

/// The arclength switch of [`switch_at_period_doubling`].
fn switch_by_arclength(
    base: &Params,
    cs: &ContinuationSettings,
    pd: &Bifurcation,
    os: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<(FixedPoint, f64), OrbitError> {
    let k = pd.period;
    check_period(2 * k)?;
    let (m, v) = doubling_eigenvector(pd)?;
    let at = |k| Ctx {
        base,
        cs,
        os,
        cancel,
        k,
    };
    let scale = cs.scale();
    let q0 = pd.param / scale;
    let u0 = U::from_fn(|i, _| if i < DIM { pd.state[i] } else { q0 });
    let (_, dpdq) = at(k).map_with_dpdq(&pd.state, q0)?;
    let mut orient = U::zeros();
    orient[4] = 1.0;
    let t1 = tangent_of(&m, &dpdq, &orient).ok_or(OrbitError::Singular)?;
    let mut t2 = U::from_fn(|i, _| if i < DIM { v[i] } else { 0.0 });
    t2 -= t1 * t1.dot(&t2);
    let n = t2.norm();
    if !(n.is_finite() && n > 1e-6) {
        return Err(OrbitError::Singular);
    }
    t2 /= n;
    let ftol = os.effective_newton_tolerance();
    let doubled = at(2 * k);
    let mut last = OrbitError::NotConverged {
        iterations: 0,
        residual: f64::NAN,
    };
    for eps in [1e-3, 1e-4] {
        let pred = u0 + t2 * eps;
        match doubled.newton(pred, &pred, &t2, ftol, 0) {
            Ok(s) if max_norm_diff(&s.fp.points[k], &s.fp.points[0]) > 1e3 * ftol => {
                let dq = (s.u[4] - q0) * scale;
                let side = if dq.abs() <= 1e-12 * scale {
                    0.0
                } else {
                    dq.signum()
                };
                return Ok((s.fp, side));
            }
            Ok(_) => {}
            Err(OrbitError::Cancelled) => return Err(OrbitError::Cancelled),
            Err(e) => last = e,
        }
    }
    Err(last)
}

/// Progress of a family run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FamilyProgress {
    /// Branches finished.
    pub branches: usize,
    /// Points computed so far (all branches).
    pub points: usize,
    /// The parameter of the latest point.
    pub param: f64,
}

/// A branch waiting to be continued: its first orbit, the range end it heads for, and the
/// branch it was switched from.
#[derive(Clone)]
struct Pending {
    start: FixedPoint,
    towards: f64,
    /// Switched onto at a period doubling.
    doubled: bool,
    parent: Option<usize>,
    seed: SeedHalf,
    /// The period of the orbit that its cascade started from (its own, if not switched).
    root_period: usize,
    /// Which job this is, the same on any number of threads (see [`JobKey`]).
    key: JobKey,
}

/// A job's name in a family run: `[0]` the first orbit, `[1, n, h]` half h of the n-th seed of
/// the sweep, `K ++ [2, c]` the c-th orbit switched onto from job K. A result computed ahead
/// of its wave (see [`run_family`]) is found again under it.
type JobKey = Vec<u32>;

/// The branch index a job computed ahead of its wave names itself by (in a self-join), until
/// its place is known.
const AHEAD: usize = usize::MAX;

impl Pending {
    /// Which branches the branch budget goes to first (smallest first): the period-1 branches
    /// with their period-doubling cascades, then the other branches found directly (the first
    /// orbit, the seeds), then their cascades; shorter periods first within each.
    fn rank(&self) -> (u8, usize) {
        let class = if self.root_period == 1 {
            0
        } else if self.start.period == self.root_period {
            1
        } else {
            2
        };
        (class, self.start.period)
    }
}

/// Whether a pending branch is half of a seed continued both ways.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum SeedHalf {
    /// Not a seed (the first orbit, or a switched one).
    No,
    /// The half towards the range start (its start is checked for both).
    First,
    /// The half towards the range end (kept with the first).
    Second,
}

/// One continued branch, its events, and the period-2k orbits switched onto at its period
/// doublings (each with the branch point index after which its doubling lies, and its target).
struct Continued {
    branch: Branch,
    bifs: Vec<Bifurcation>,
    children: Vec<Child>,
}

/// An orbit switched onto at a period doubling of a branch: its number among the branch's
/// switches (part of its [`JobKey`], the same however the branch is cut later), the branch point
/// index after which its doubling lies, the orbit, and the range end it heads for.
#[derive(Clone)]
struct Child {
    ordinal: usize,
    segment: usize,
    start: FixedPoint,
    towards: f64,
}

/// Continue one pending branch (ending where it joins one of `existing`) and switch at its
/// period doublings.
#[allow(clippy::too_many_arguments)]
fn continue_pending(
    base: &Params,
    job: &Pending,
    cs: &ContinuationSettings,
    os: &OrbitSettings,
    index: usize,
    cancel: &CancelToken,
    existing: &[Branch],
    on_point: &mut dyn FnMut(&BranchPoint),
) -> Result<Continued, OrbitError> {
    let (mut branch, bifs) = continue_branch_beside(
        base,
        &job.start,
        job.towards,
        job.doubled,
        cs,
        os,
        index,
        cancel,
        on_point,
        existing,
    )?;
    branch.parent = job.parent;
    let mut children = Vec::new();
    if cs.switch_branches {
        for pd in bifs
            .iter()
            .filter(|b| b.kind == BifurcationKind::PeriodDoubling)
        {
            if 2 * pd.period > cs.max_period || cancel.is_cancelled() {
                continue;
            }
            // The period-2k orbit exists where the period-k one has lost stability: on the
            // side of the branch point just after the doubling with |μ| > 1.
            let after = branch
                .points
                .iter()
                .find(|p| (p.param - pd.param) * (p.param - branch.points[0].param) > 0.0);
            let before_unstable = !branch.points[0].stable;
            let dir = match after {
                Some(p) if !p.stable || before_unstable => {
                    if (p.param - pd.param) >= 0.0 {
                        1.0
                    } else {
                        -1.0
                    }
                }
                _ => continue,
            };
            let dir = if before_unstable && after.is_some_and(|p| p.stable) {
                -dir
            } else {
                dir
            };
            let offset = (4.0 * pd.accuracy).max(2e-4 * cs.scale());
            if let Ok((child, side)) =
                switch_at_period_doubling(base, cs, pd, dir, offset, os, cancel)
            {
                // Away from the doubling: on the side the orbit was found, or (found at the
                // doubling's parameter) on the side where the period-k orbit is unstable.
                let dir = if side != 0.0 { side } else { dir };
                let target = if dir > 0.0 {
                    cs.range().1
                } else {
                    cs.range().0
                };
                children.push(Child {
                    ordinal: children.len(),
                    segment: pd.segment,
                    start: child,
                    towards: target,
                });
            }
        }
    }
    Ok(Continued {
        branch,
        bifs,
        children,
    })
}

/// The whole family over `cs`'s range: the branch through the orbit reached from `start` at
/// `cs.from` (after a transient of up to 300 periods; period `period`, or the period the motion
/// settles on), every period-doubling cascade from it (while the period is ≤ `cs.max_period`), and,
/// with `cs.seed_steps > 0`, the branches through the periodic attractors of a coarse up-and-down
/// sweep that no branch found yet (continued both ways). `progress` is called for every point.
///
/// No orbit is continued twice: a seed or a switched orbit that lies on a branch already
/// computed is not continued, and a branch ends ([`BranchEnd::Joins`]) where it runs onto one.
/// The branches waiting are continued in waves, in parallel (on as many threads as the current
/// rayon pool has); each compares its points with the branches of the earlier waves as it goes, and
/// after the wave, in queue order, with those earlier in the same wave (cut short where it
/// joins one), so the family does not depend on the number of threads. The wave waits for its
/// last branch only; meanwhile the threads with nothing left of it continue, ahead of their
/// wave, the orbits switched onto in the cascades and the next seed (see [`Exec`]).
pub fn run_family(
    base: &Params,
    start: &State,
    period: Option<usize>,
    cs: &ContinuationSettings,
    os: &OrbitSettings,
    cancel: &CancelToken,
    progress: &mut (dyn FnMut(FamilyProgress) + Send),
) -> Result<Family, OrbitError> {
    run_family_counting(base, start, period, cs, os, cancel, progress).map(|(f, _)| f)
}

/// [`run_family`], with how many of its jobs ran ahead of their wave and were used.
fn run_family_counting(
    base: &Params,
    start: &State,
    period: Option<usize>,
    cs: &ContinuationSettings,
    os: &OrbitSettings,
    cancel: &CancelToken,
    progress: &mut (dyn FnMut(FamilyProgress) + Send),
) -> Result<(Family, usize), OrbitError> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::{Arc, Mutex};

    cs.validate(base)?;
    os.validate()?;
    let overlap = Overlap {
        base,
        param: cs.param,
        os,
        cancel,
    };
    let mut family = Family::default();
    let points = AtomicUsize::new(0);
    let progress = Mutex::new(progress);
    let first = find_orbit(
        &cs.param.with(base, cs.from),
        start,
        period,
        300,
        os,
        cancel,
    )?;
    let first_period = first.period;
    let mut queue: Vec<Pending> = vec![Pending {
        start: first,
        towards: cs.to,
        doubled: false,
        parent: None,
        seed: SeedHalf::No,
        root_period: first_period,
        key: vec![0],
    }];
    let mut used_ahead = 0usize;
    let mut seeds: Vec<Seed> = if cs.seed_steps > 0 {
        sweep_seeds(base, cs, os, cancel)?
            .into_iter()
            .enumerate()
            .map(|(n, (p, x, k))| (n as u32, p, x, k))
            .collect()
    } else {
        Vec::new()
    };
    // A seed is within 1e-4 of periodic: Newton polishes a true orbit in a few iterations, and
    // one that needs more is a slow quasi-periodic return, not worth the budget.
    let seed_os = OrbitSettings {
        max_newton_iterations: os.max_newton_iterations.min(8),
        ..*os
    };
    let exec = Exec::new(rayon::current_num_threads().max(1));
    let branches_done = AtomicUsize::new(0);
    let report = |p: &BranchPoint| {
        let points = points.fetch_add(1, Ordering::Relaxed) + 1;
        if let Ok(mut f) = progress.lock() {
            f(FamilyProgress {
                branches: branches_done.load(Ordering::Relaxed),
                points,
                param: p.param,
            });
        }
    };
    // Work run ahead of its wave stops when the family does.
    let ahead_cancel = cancel.child();
    let run = |job: &Pending, index: usize, existing: &[Branch], ahead: bool| {
        let token = if ahead { &ahead_cancel } else { cancel };
        continue_pending(base, job, cs, os, index, token, existing, &mut |p| {
            report(p)
        })
    };
    let polish = |seed: &Seed| polish_seed(base, cs, seed, &seed_os, &ahead_cancel);
    let ahead_overlap = Overlap {
        base,
        param: cs.param,
        os,
        cancel: &ahead_cancel,
    };
    let known = |point: &BranchPoint, branches: &[Branch]| {
        ahead_overlap.lies_on(branches, 0, point).is_some()
    };
    let outcome = std::thread::scope(|scope| -> Result<(), OrbitError> {
        // However the waves end (an error, a panic), the threads stop, so the scope can end.
        let _stop = StopOnDrop(|| {
            ahead_cancel.cancel();
            exec.finish();
        });
        for _ in 0..exec.threads {
            scope.spawn(|| exec.work(&run, &polish, &known, cs));
        }
        loop {
            if family.branches.len() >= cs.max_branches || cancel.is_cancelled() {
                break;
            }
            // The next seed that no branch has found yet, continued both ways, joins the wave of
            // the branches waiting (so both cores have work); it is checked again after the wave
            // against the branches computed in it before it. A seed of period k waits while a
            // branch waiting has a period j with k = j·2ⁿ (n ≥ 0): it may lie on that branch or on
            // the period-doubling cascade switched from it, and a branch cannot see the others of
            // its wave as it goes. The seeds after it in sweep order do not wait for it (a period-3
            // window need not wait for the period-1 cascade).
            let mut next = 0;
            while let Some(seed) = seeds.get(next).copied() {
                if queue.iter().any(|q| in_cascade_of(q.start.period, seed.3)) {
                    next += 1;
                    continue;
                }
                seeds.remove(next);
                let Some(fp) = polish_seed(base, cs, &seed, &seed_os, cancel) else {
                    continue;
                };
                let point = BranchPoint::new(seed.1, &fp);
                if overlap.lies_on(&family.branches, 0, &point).is_some() {
                    continue;
                }
                queue.extend(seed_halves(fp, seed.0, cs));
                break;
            }
            if queue.is_empty() {
                break;
            }
            let room = cs.max_branches - family.branches.len();
            // Where the budget runs out, the branches of [`Pending::rank`] come first; the cascades
            // of branches that are not period 1 wait while anything else can run (seeds included),
            // so they get only the budget left over. The demand counts the doublings a period-1
            // cascade waiting may still switch onto (up to `max_period`), so its later branches,
            // found only when their parents end, find the budget still there.
            let cascade_room = |k: usize| (1..).take_while(|&n| k << n <= cs.max_period).count();
            let demand = queue.len()
                + 2 * seeds.len()
                + queue
                    .iter()
                    .filter(|p| p.rank().0 == 0)
                    .map(|p| cascade_room(p.start.period))
                    .sum::<usize>();
            let defer =
                demand > room && (!seeds.is_empty() || queue.iter().any(|p| p.rank().0 < 2));
            let (mut wave, mut rest) = select_wave(std::mem::take(&mut queue), room, defer);
            if wave.is_empty() && defer {
                (wave, rest) = select_wave(rest, room, false);
            }
            queue = rest;
            if wave.is_empty() {
                break;
            }
            let wave_start = family.branches.len();
            branches_done.store(wave_start, Ordering::Relaxed);
            let existing = Arc::new(family.branches.clone());
            // Longest first, so the last branch to start is a short one: a point costs about k
            // periods of integration, so the period is the estimate. The results are put back in
            // queue order, so the order of work changes nothing else.
            let mut by_cost: Vec<usize> = (0..wave.len()).collect();
            by_cost.sort_by_key(|&n| std::cmp::Reverse(wave[n].start.period));
            let mut results: Vec<(usize, Result<Continued, OrbitError>)> = exec
                .run_wave(&wave, &by_cost, wave_start, &existing, &seeds)
                .into_iter()
                .enumerate()
                .map(|(n, (result, ahead))| {
                    let result = if ahead {
                        used_ahead += 1;
                        result.map(|c| {
                            settle_ahead(c, &overlap, &existing, wave_start + n, wave[n].parent)
                        })
                    } else {
                        result
                    };
                    (n, result)
                })
                .collect();
            results.sort_by_key(|r| r.0);
            let lengths: Vec<usize> = results
                .iter()
                .map(|r| r.1.as_ref().map_or(0, |c| c.branch.points.len()))
                .collect();
            let results = results.into_iter().map(|r| r.1);
            // In queue order: drop a branch whose start lies on one computed before it (a seed
            // found by a branch of the same wave), cut one short where it runs onto one. Of a
            // seed's halves, one that could not take a step only repeats the seed: it is kept only
            // if the other could not either (then the first half is the seed's one-point branch).
            let mut seed_free = true;
            let mut renumber: Vec<Option<usize>> = Vec::with_capacity(wave.len());
            for (n, (job, result)) in wave.iter().zip(results).enumerate() {
                let Continued {
                    mut branch,
                    mut bifs,
                    mut children,
                } = result?;
                let free = || {
                    overlap
                        .lies_on(&family.branches, 0, &branch.points[0])
                        .is_none()
                };
                let keep = match job.seed {
                    SeedHalf::No => free(),
                    SeedHalf::First => {
                        seed_free = free();
                        let other = lengths.get(n + 1).copied().unwrap_or(0);
                        seed_free && (lengths[n] > 1 || other <= 1)
                    }
                    SeedHalf::Second => seed_free && lengths[n] > 1,
                };
                if !keep {
                    renumber.push(None);
                    continue;
                }
                let index = family.branches.len();
                renumber.push(Some(index));
                let same_wave = &family.branches[wave_start..];
                let cut = (1..branch.points.len()).find_map(|i| {
                    overlap
                        .lies_on(same_wave, wave_start, &branch.points[i])
                        .map(|n| (i, n))
                });
                if let Some((i, n)) = cut {
                    branch.points.truncate(i + 1);
                    branch.end = BranchEnd::Joins {
                        param: branch.points[i].param,
                        branch: n,
                    };
                    bifs.retain(|b| b.segment < i);
                    children.retain(|c| c.segment < i);
                }
                for b in &mut bifs {
                    b.branch = index;
                }
                if let BranchEnd::Joins { branch: n, .. } = &mut branch.end
                    && *n >= wave_start
                {
                    // The in-flight self-join names the branch by its place in the wave.
                    *n = renumber
                        .get(*n - wave_start)
                        .copied()
                        .flatten()
                        .unwrap_or(index);
                }
                family.bifurcations.extend(bifs);
                family.branches.push(branch);
                for Child {
                    ordinal: c,
                    start: child,
                    towards,
                    ..
                } in children
                {
                    let point = BranchPoint::new(cs.param.get(&child.params), &child);
                    if overlap.lies_on(&family.branches, 0, &point).is_none() {
                        queue.push(Pending {
                            start: child,
                            towards,
                            doubled: true,
                            parent: Some(index),
                            seed: SeedHalf::No,
                            root_period: job.root_period,
                            key: child_key(&job.key, c),
                        });
                    }
                }
            }
        }
        Ok(())
    });
    outcome?;
    family
        .bifurcations
        .sort_by(|x, y| x.branch.cmp(&y.branch).then(x.param.total_cmp(&y.param)));
    Ok((family, used_ahead))
}

/// A periodic state of the coarse sweep: its place in the sweep's list, the parameter, the
/// state and its period.
type Seed = (u32, f64, State, usize);

/// The orbit through a seed, polished by Newton's method (`None` where it does not converge).
/// Near a period doubling the sweep's transient decays slowly and a period-j orbit can pass for
/// period k = 2j: it is then the period-j orbit it is. The orbit is returned through its
/// stroboscopic point nearest the stator's centre (see the comment in the body).
fn polish_seed(
    base: &Params,
    cs: &ContinuationSettings,
    seed: &Seed,
    seed_os: &OrbitSettings,
    cancel: &CancelToken,
) -> Option<FixedPoint> {
    let &(_, p, state, k) = seed;
    let params = cs.param.with(base, p);
    let mut fp = newton_fixed_point(&params, &state, k, seed_os, cancel).ok()?;
    if let Some(j) = shorter_period(&fp.points, 1e-3)
        && let Ok(short) = newton_fixed_point(&params, &fp.points[0], j, seed_os, cancel)
    {
        fp = short;
    }
    // Continue the orbit through its stroboscopic point farthest from the stator: which of the
    // k points the sweep's state happened to be depends on the parity of its transient, and one
    // in contact can move several times farther per unit of the parameter (a period-2 branch
    // from ω = 6 was 4.2 long in the state through one point, 0.64 through the other), so its
    // branch takes that many times more points.
    let inner = (0..fp.period)
        .min_by(|&i, &j| {
            let r2 = |s: &State| s[0] * s[0] + s[1] * s[1];
            r2(&fp.points[i]).total_cmp(&r2(&fp.points[j]))
        })
        .unwrap_or(0);
    if inner != 0
        && let Ok(shifted) =
            newton_fixed_point(&params, &fp.points[inner], fp.period, seed_os, cancel)
    {
        fp = shifted;
    }
    Some(fp)
}

/// The two halves of seed `n` (the orbit `fp`), continued towards either end of the range.
fn seed_halves(fp: FixedPoint, n: u32, cs: &ContinuationSettings) -> [Pending; 2] {
    let k = fp.period;
    [
        Pending {
            start: fp.clone(),
            towards: cs.range().0,
            doubled: false,
            parent: None,
            seed: SeedHalf::First,
            root_period: k,
            key: vec![1, n, 0],
        },
        Pending {
            start: fp,
            towards: cs.range().1,
            doubled: false,
            parent: None,
            seed: SeedHalf::Second,
            root_period: k,
            key: vec![1, n, 1],
        },
    ]
}

/// Runs its closure when dropped.
struct StopOnDrop<F: FnMut()>(F);

impl<F: FnMut()> Drop for StopOnDrop<F> {
    fn drop(&mut self) {
        (self.0)()
    }
}

/// The key of the c-th orbit switched onto from job `parent`.
fn child_key(parent: &JobKey, c: usize) -> JobKey {
    let mut key = parent.clone();
    key.extend([2, c as u32]);
    key
}

/// The family's threads and the work they share (see [`run_family`]): the jobs of the current
/// wave, and work that a thread with nothing of the wave left to start runs ahead of its wave
/// instead of waiting at the wave's end: the orbits switched onto in the period-1 cascades, then
/// the next seed that lies on no branch known then, then the orbits switched onto in the other
/// cascades (a later wave runs them anyway, unless the budget or a join drops them). A result computed
/// ahead saw only the branches before the wave it was started in, and is settled against those
/// of its own wave ([`settle_ahead`]), so the family is the same on any number of threads. On one
/// thread nothing runs ahead.
struct Exec {
    threads: usize,
    shared: std::sync::Mutex<Shared>,
    changed: std::sync::Condvar,
}

/// What [`Exec`]'s threads share.
struct Shared {
    /// Jobs of the current wave not yet started: place in the wave, the job, the wave's first
    /// branch index and the branches before it.
    wave: std::collections::VecDeque<(usize, Pending, usize, std::sync::Arc<Vec<Branch>>)>,
    /// Orbits that may run ahead, the most important first ([`Pending::rank`]).
    candidates: Vec<Pending>,
    /// The seeds not yet admitted, in the order they would be: they may run ahead after the
    /// candidates.
    seeds: Vec<Seed>,
    /// Seeds found on a known branch when about to run ahead (not tried again).
    skipped: std::collections::HashSet<u32>,
    /// Jobs started (in a wave or ahead).
    started: std::collections::HashSet<JobKey>,
    /// Results by job, with whether the job ran ahead.
    done: std::collections::HashMap<JobKey, (Result<Continued, OrbitError>, bool)>,
    /// The branches of the family now (for a job run ahead).
    branches: std::sync::Arc<Vec<Branch>>,
    finished: bool,
    /// A thread panicked.
    panicked: bool,
}

/// A job for a thread of [`Exec`].
enum Task {
    /// A job of the wave: its place, the job, the wave's first index, its branches.
    Wave(usize, Pending, usize, std::sync::Arc<Vec<Branch>>),
    /// A job run ahead of its wave, with the branches known now.
    Ahead(Pending, std::sync::Arc<Vec<Branch>>),
    /// A seed's two halves run ahead, with the branches before the wave and those of it ended.
    AheadSeed(Seed, std::sync::Arc<Vec<Branch>>, Vec<Branch>),
}

impl Exec {
    fn new(threads: usize) -> Self {
        Exec {
            threads,
            shared: std::sync::Mutex::new(Shared {
                wave: Default::default(),
                candidates: Vec::new(),
                seeds: Vec::new(),
                skipped: Default::default(),
                started: Default::default(),
                done: Default::default(),
                branches: Default::default(),
                finished: false,
                panicked: false,
            }),
            changed: std::sync::Condvar::new(),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Shared> {
        self.shared.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A thread's loop: jobs of the wave first, then (on more than one thread) jobs ahead, else
    /// wait; until [`Exec::finish`].
    fn work<F, P, K>(&self, run: &F, polish: &P, known: &K, cs: &ContinuationSettings)
    where
        F: Fn(&Pending, usize, &[Branch], bool) -> Result<Continued, OrbitError>,
        P: Fn(&Seed) -> Option<FixedPoint>,
        K: Fn(&BranchPoint, &[Branch]) -> bool,
    {
        // A thread that panics ends the family: the wave stops waiting, the others stop, and
        // the scope passes the panic on.
        let _panic = StopOnDrop(|| {
            if std::thread::panicking() {
                let mut sh = self.lock();
                sh.finished = true;
                sh.panicked = true;
                self.changed.notify_all();
            }
        });
        let mut sh = self.lock();
        loop {
            if sh.finished {
                return;
            }
            let task = if let Some((n, job, start, existing)) = sh.wave.pop_front() {
                Some(Task::Wave(n, job, start, existing))
            } else if self.threads > 1 {
                // Period-1 cascades first, then the next seed, then the other cascades (which
                // the budget may defer or drop).
                let candidate = |sh: &mut Shared, ranks: u8| {
                    let i = sh
                        .candidates
                        .iter()
                        .position(|p| p.rank().0 <= ranks && !sh.started.contains(&p.key))?;
                    let job = sh.candidates.remove(i);
                    sh.started.insert(job.key.clone());
                    Some(Task::Ahead(job, sh.branches.clone()))
                };
                candidate(&mut sh, 0)
                    .or_else(|| {
                        // The next seed that does not lie on a branch known now (before the
                        // wave, or of it and ended): the later ones mostly lie on the branches
                        // it and the waves before it find.
                        let seed = *sh.seeds.iter().find(|s| !sh.skipped.contains(&s.0))?;
                        if sh.started.contains(&vec![1, seed.0, 0]) {
                            return None;
                        }
                        sh.started.insert(vec![1, seed.0, 0]);
                        sh.started.insert(vec![1, seed.0, 1]);
                        let recent: Vec<Branch> = sh
                            .done
                            .values()
                            .filter_map(|r| r.0.as_ref().ok())
                            .map(|c| c.branch.clone())
                            .collect();
                        Some(Task::AheadSeed(seed, sh.branches.clone(), recent))
                    })
                    .or_else(|| candidate(&mut sh, 2))
            } else {
                None
            };
            let Some(task) = task else {
                sh = self.changed.wait(sh).unwrap_or_else(|e| e.into_inner());
                continue;
            };
            drop(sh);
            let (job, result, ahead) = match task {
                Task::Wave(n, job, start, existing) => {
                    let result = run(&job, start + n, &existing, false);
                    (job, result, false)
                }
                Task::Ahead(job, existing) => {
                    let result = run(&job, AHEAD, &existing, true);
                    (job, result, true)
                }
                Task::AheadSeed(seed, existing, recent) => {
                    let fp = polish(&seed);
                    if fp.as_ref().is_some_and(|fp| {
                        let point = BranchPoint::new(seed.1, fp);
                        known(&point, &existing) || known(&point, &recent)
                    }) {
                        sh = self.lock();
                        sh.skipped.insert(seed.0);
                        sh.started.remove(&vec![1, seed.0, 0]);
                        sh.started.remove(&vec![1, seed.0, 1]);
                        // The wave may be waiting for these halves: it runs them itself now.
                        self.changed.notify_all();
                        continue;
                    }
                    let halves = fp.map(|fp| seed_halves(fp, seed.0, cs));
                    let results = halves.map(|[first, second]| {
                        let r = run(&first, AHEAD, &existing, true);
                        [
                            (first, r),
                            (second.clone(), run(&second, AHEAD, &existing, true)),
                        ]
                    });
                    sh = self.lock();
                    let [first, second] = [vec![1, seed.0, 0], vec![1, seed.0, 1]];
                    match results {
                        Some(halves) => {
                            for (job, r) in halves {
                                match r {
                                    Ok(c) => {
                                        sh.done.insert(job.key, (Ok(c), true));
                                    }
                                    Err(_) => {
                                        sh.skipped.insert(seed.0);
                                        sh.started.remove(&job.key);
                                    }
                                }
                            }
                        }
                        None => {
                            // Not tried again ahead; the wave polishes it itself if it comes.
                            sh.skipped.insert(seed.0);
                            sh.started.remove(&first);
                            sh.started.remove(&second);
                        }
                    }
                    self.changed.notify_all();
                    continue;
                }
            };
            sh = self.lock();
            if let Ok(c) = &result {
                for child in &c.children {
                    let key = child_key(&job.key, child.ordinal);
                    if !sh.started.contains(&key) {
                        sh.candidates.push(Pending {
                            start: child.start.clone(),
                            towards: child.towards,
                            doubled: true,
                            parent: None,
                            seed: SeedHalf::No,
                            root_period: job.root_period,
                            key,
                        });
                    }
                }
                sh.candidates.sort_by_key(|p| p.rank());
            }
            if ahead && result.is_err() {
                // Stopped (the family ended) or failed: the wave runs it again if it needs it.
                sh.started.remove(&job.key);
            } else {
                sh.done.insert(job.key, (result, ahead));
            }
            self.changed.notify_all();
        }
    }

    /// Run the jobs of a wave (`order`: their places, the longest first) whose first branch is
    /// `start`, against `existing`, waiting for those already running ahead; their results in
    /// wave order, with whether each ran ahead.
    fn run_wave(
        &self,
        wave: &[Pending],
        order: &[usize],
        start: usize,
        existing: &std::sync::Arc<Vec<Branch>>,
        seeds: &[Seed],
    ) -> Vec<(Result<Continued, OrbitError>, bool)> {
        let mut sh = self.lock();
        sh.branches = existing.clone();
        sh.seeds = seeds.to_vec();
        for &n in order {
            if !sh.started.contains(&wave[n].key) {
                sh.started.insert(wave[n].key.clone());
                sh.wave
                    .push_back((n, wave[n].clone(), start, existing.clone()));
            }
        }
        self.changed.notify_all();
        loop {
            // A job run ahead that failed is started again here.
            for &n in order {
                let key = &wave[n].key;
                if !sh.started.contains(key) && !sh.done.contains_key(key) {
                    sh.started.insert(key.clone());
                    sh.wave
                        .push_back((n, wave[n].clone(), start, existing.clone()));
                    self.changed.notify_all();
                }
            }
            if sh.panicked || wave.iter().all(|j| sh.done.contains_key(&j.key)) {
                break;
            }
            sh = self.changed.wait(sh).unwrap_or_else(|e| e.into_inner());
        }
        wave.iter()
            .map(|j| {
                sh.done
                    .remove(&j.key)
                    .unwrap_or((Err(OrbitError::Cancelled), false))
            })
            .collect()
    }

    /// Stop the threads (after their current job).
    fn finish(&self) {
        self.lock().finished = true;
        self.changed.notify_all();
    }
}

/// A result computed ahead of its wave, as the wave would have computed it: that run saw only
/// the branches before the wave it was started in, and ran on where it now joins one of
/// `existing`. The continuation depends on the branches it is compared with only through where
/// it stops, so cutting it at its first point on one of `existing` (as [`continue_branch_beside`]
/// stops, a shorter period taking precedence) gives the same branch, events and switches.
/// `index` is its place in the family; `parent` the branch it was switched from.
fn settle_ahead(
    mut c: Continued,
    overlap: &Overlap,
    existing: &[Branch],
    index: usize,
    parent: Option<usize>,
) -> Continued {
    let branch = &mut c.branch;
    branch.parent = parent;
    let last = branch.points.len().saturating_sub(1);
    let cut = (1..branch.points.len()).find_map(|i| {
        overlap
            .lies_on(existing, 0, &branch.points[i])
            .map(|n| (i, n))
    });
    if let Some((i, n)) = cut
        && !(i == last && matches!(branch.end, BranchEnd::ShorterPeriod { .. }))
    {
        branch.points.truncate(i + 1);
        branch.end = BranchEnd::Joins {
            param: branch.points[i].param,
            branch: n,
        };
        c.bifs.retain(|b| b.segment < i);
        c.children.retain(|ch| ch.segment < i);
    }
    if let BranchEnd::Joins { branch: n, .. } = &mut c.branch.end
        && *n == AHEAD
    {
        *n = index;
    }
    for b in &mut c.bifs {
        b.branch = index;
    }
    c
}

/// The branches of the next wave, at most `room`, in [`Pending::rank`] order (stable, so a
/// seed's two halves stay together; they are taken both or neither), and the rest. With
/// `defer_cascades`, the cascades of branches that are not period 1 are left for later.
fn select_wave(
    mut queue: Vec<Pending>,
    room: usize,
    defer_cascades: bool,
) -> (Vec<Pending>, Vec<Pending>) {
    queue.sort_by_key(|p| p.rank());
    let (mut wave, mut rest) = (Vec::new(), Vec::new());
    let mut jobs = queue.into_iter();
    while let Some(job) = jobs.next() {
        let deferred = defer_cascades && job.rank().0 == 2;
        let pair: Vec<Pending> = if job.seed == SeedHalf::First {
            let second = jobs.next();
            debug_assert!(second.as_ref().is_some_and(|s| s.seed == SeedHalf::Second));
            std::iter::once(job).chain(second).collect()
        } else {
            vec![job]
        };
        if !deferred && wave.len() + pair.len() <= room {
            wave.extend(pair);
        } else {
            rest.extend(pair);
        }
    }
    (wave, rest)
}

/// Whether period k is in the period-doubling cascade of period j: k = j·2ⁿ, n ≥ 0.
fn in_cascade_of(j: usize, k: usize) -> bool {
    j > 0 && k.is_multiple_of(j) && (k / j).is_power_of_two()
}

/// Settled periodic states of a coarse sweep up and down the range: (p, state, period).
fn sweep_seeds(
    base: &Params,
    cs: &ContinuationSettings,
    os: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<Vec<(f64, State, usize)>, OrbitError> {
    let n = cs.seed_steps;
    let (lo, hi) = cs.range();
    // Seeds only need to be near an orbit (Newton polishes them): a looser tolerance and a
    // short transient from the previous point's state.
    let integ = crate::simulate::IntegratorSettings {
        rtol: os.rtol.max(1e-8),
        atol: os.atol.max(1e-8),
        ..Default::default()
    };
    let sweep = |up: bool| -> Result<Vec<(f64, State, usize)>, OrbitError> {
        let mut out = Vec::new();
        let mut state = crate::model::Rotor::initial_state();
        for i in 0..n {
            let j = if up { i } else { n - 1 - i };
            let p = lo + (hi - lo) * j as f64 / (n - 1) as f64;
            let params = cs.param.with(base, p);
            let mut sim = Simulation::new(&params, &integ, state);
            sim.settle(100, 1e-6, cancel)?;
            let x0 = *sim.state();
            let mut ring = vec![x0];
            for _ in 0..cs.max_period.min(16) {
                sim.run_period(0, |_, _| {})?;
                ring.push(*sim.state());
            }
            state = *sim.state();
            if let Some(k) = (1..ring.len()).find(|&k| max_norm_diff(&ring[k], &x0) < 1e-4) {
                out.push((p, x0, k));
            }
        }
        Ok(out)
    };
    // The two directions are independent: one thread each.
    let (up, down) = rayon::join(|| sweep(true), || sweep(false));
    let mut out = up?;
    out.extend(down?);
    Ok(out)
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Rotor;

    /// The period-2 orbit of the paper's down branch near ω = 3.229 changes fast with ω (its
    /// multiplier goes from −0.70 to −1.06 between 3.226 and 3.230): ∂P²/∂ω by central
    /// differences over ±1.5e-3 gave a tangent so wrong that the corrector converged at rate ½
    /// and the branch ended at 3.22904, just short of its period doubling. With ∂P²/∂ω from the
    /// variational equations it goes through.
    #[test]
    fn a_fast_changing_branch_is_continued_through_its_period_doubling() {
        let base = Params::PAPER;
        let os = OrbitSettings::default();
        let cancel = CancelToken::new();
        // A guess near the period-2 orbit there (from the down sweep), not a result.
        let guess = [-0.2165, -0.9758, 0.1455, -0.3102];
        let start = newton_fixed_point(&base.with_omega(3.2285), &guess, 2, &os, &cancel).unwrap();
        let cs = ContinuationSettings {
            from: 3.2285,
            to: 3.24,
            switch_branches: false,
            ..Default::default()
        };
        let (branch, bifs) =
            continue_branch(&base, &start, 3.24, &cs, &os, 0, &cancel, &mut |_| {}).unwrap();
        assert!(
            matches!(branch.end, BranchEnd::RangeEnd { .. }),
            "ended {:?}",
            branch.end
        );
        let pd: Vec<f64> = bifs
            .iter()
            .filter(|b| b.kind == BifurcationKind::PeriodDoubling)
            .map(|b| b.param)
            .collect();
        assert_eq!(pd.len(), 1, "{bifs:?}");
        // Where the multiplier passes −1 between the orbits solved at 3.229 and 3.2295.
        assert!(pd[0] > 3.229 && pd[0] < 3.2295, "{pd:?}");
        assert!(
            bifs.iter().all(|b| b.kind != BifurcationKind::Fold),
            "{bifs:?}"
        );
    }

    /// The paper's family over ω ∈ [4.5, 5] (the period-doubling cascade from period 1, where
    /// the coarse sweep also finds period-2, period-4 and period-8 orbits that the cascade's
    /// branches cover, and the period-1 orbit at 4.55 looks like period 2 to it), on `threads`
    /// threads.
    fn cascade_family(threads: usize) -> Family {
        cascade_family_counting(threads).0
    }

    fn cascade_family_counting(threads: usize) -> (Family, usize) {
        let cs = ContinuationSettings {
            from: 4.5,
            to: 5.0,
            max_period: 8,
            seed_steps: 11,
            ..Default::default()
        };
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                run_family_counting(
                    &Params::PAPER,
                    &Rotor::initial_state(),
                    None,
                    &cs,
                    &OrbitSettings::default(),
                    &CancelToken::new(),
                    &mut |_| {},
                )
                .unwrap()
            })
    }

    fn one_thread_family() -> &'static Family {
        static FAMILY: std::sync::OnceLock<Family> = std::sync::OnceLock::new();
        FAMILY.get_or_init(|| cascade_family(1))
    }

    /// The linear interpolation of `b`'s orbits at p, on every segment that contains p, with the
    /// segment's variation (the largest change of a point along it).
    fn interpolations(b: &Branch, p: f64) -> Vec<(Vec<State>, f64)> {
        b.points
            .windows(2)
            .filter(|w| (p - w[0].param) * (p - w[1].param) <= 0.0 && w[0].param != w[1].param)
            .map(|w| {
                let t = (p - w[0].param) / (w[1].param - w[0].param);
                let pairs = w[0].points.iter().zip(&w[1].points);
                let spread = pairs
                    .clone()
                    .fold(0.0f64, |m, (a, c)| m.max(max_norm_diff(a, c)));
                let orbit = pairs
                    .map(|(a, c)| std::array::from_fn(|i| a[i] + t * (c[i] - a[i])))
                    .collect();
                (orbit, spread)
            })
            .collect()
    }

    #[test]
    fn the_family_is_the_same_on_one_and_two_threads() {
        let one = serde_json::to_string(one_thread_family()).unwrap();
        let (two, ahead) = cascade_family_counting(2);
        let two = serde_json::to_string(&two).unwrap();
        assert!(one == two, "the family depends on the number of threads");
        // Which jobs run ahead depends on timing; on two threads the idle one takes the next
        // seed or a cascade's orbit at once, and the wave after uses it.
        assert!(ahead > 0, "no job ran ahead of its wave on two threads");
    }

    #[test]
    fn no_two_branches_of_the_family_overlap() {
        let fam = one_thread_family();
        assert!(fam.branches.len() >= 4, "{} branches", fam.branches.len());
        for (i, a) in fam.branches.iter().enumerate() {
            // Not a shorter-period branch traversed k/j times (the period-1 orbit as period 2).
            let last = match a.end {
                BranchEnd::ShorterPeriod { .. } => a.points.len() - 1,
                _ => a.points.len(),
            };
            for q in &a.points[1..last.max(1)] {
                let period = shorter_period(&q.points, 1e-6);
                assert!(
                    period.is_none(),
                    "branch {i} is period {period:?} at {}",
                    q.param
                );
            }
            for (j, b) in fam.branches.iter().enumerate() {
                if i == j || a.period != b.period {
                    continue;
                }
                // Interior points only: a branch may start on another (both halves of a seed)
                // and end where it joins one.
                let inner = &a.points[1..a.points.len().saturating_sub(1).max(1)];
                let shared = inner
                    .iter()
                    .filter(|q| {
                        interpolations(b, q.param)
                            .iter()
                            .any(|(o, _)| orbit_distance(o, &q.points, false) < 1e-4)
                    })
                    .count();
                assert_eq!(
                    shared, 0,
                    "{shared} points of branch {i} (period {}) lie on branch {j}",
                    a.period
                );
            }
        }
    }

    #[test]
    fn every_periodic_window_of_the_coarse_sweep_is_covered_by_a_branch_of_its_period() {
        let fam = one_thread_family();
        let cs = ContinuationSettings {
            from: 4.5,
            to: 5.0,
            max_period: 8,
            seed_steps: 11,
            ..Default::default()
        };
        let os = OrbitSettings::default();
        let cancel = CancelToken::new();
        let seeds = sweep_seeds(&Params::PAPER, &cs, &os, &cancel).unwrap();
        assert!(seeds.len() >= 10, "{seeds:?}");
        for (p, x, k) in seeds {
            let params = Params::PAPER.with_omega(p);
            let Ok(mut fp) = newton_fixed_point(&params, &x, k, &os, &cancel) else {
                continue;
            };
            if let Some(j) = shorter_period(&fp.points, 1e-3) {
                fp = newton_fixed_point(&params, &fp.points[0], j, &os, &cancel).unwrap();
            }
            let covered = fam
                .branches
                .iter()
                .filter(|b| b.period == fp.period)
                .any(|b| {
                    b.points.iter().any(|q| {
                        (q.param - p).abs() < 1e-12
                            && orbit_distance(&q.points, &fp.points, false) < 1e-3
                    }) || interpolations(b, p).iter().any(|(o, spread)| {
                        // Within the segment's own variation: a coarse segment where the orbit
                        // moves fast is only that close to its interpolation.
                        orbit_distance(o, &fp.points, false) < 1e-4 + spread
                    })
                });
            assert!(
                covered,
                "the period-{} orbit at ω = {p} is on no branch",
                fp.period
            );
        }
    }

    fn event(kind: BifurcationKind, param: f64, segment: usize) -> Bifurcation {
        Bifurcation {
            kind,
            param,
            accuracy: 1e-9,
            period: 1,
            state: [0.0; DIM],
            multipliers: [[0.0; 2]; DIM],
            angle: None,
            branch: 0,
            detail: String::new(),
            monodromy: None,
            segment,
        }
    }

    #[test]
    fn events_of_one_kind_closer_than_the_tolerance_are_one() {
        let mut bifs = vec![
            event(BifurcationKind::Fold, 4.0, 3),
            event(BifurcationKind::Fold, 4.0 + 5e-8, 4),
            event(BifurcationKind::PeriodDoubling, 4.0 + 2e-8, 4),
            event(BifurcationKind::Fold, 4.1, 9),
        ];
        merge_repeated_events(&mut bifs, 1e-7);
        let kept: Vec<_> = bifs.iter().map(|b| (b.kind, b.segment)).collect();
        assert_eq!(
            kept,
            [
                (BifurcationKind::Fold, 3),
                (BifurcationKind::PeriodDoubling, 4),
                (BifurcationKind::Fold, 9)
            ]
        );
    }

    fn pending(period: usize, root_period: usize, seed: SeedHalf) -> Pending {
        let fp = FixedPoint {
            params: Params::PAPER,
            period,
            points: vec![[0.0; DIM]; period],
            monodromy: [[0.0; DIM]; DIM],
            multipliers: [[0.0; 2]; DIM],
            min_r: 0.5,
            max_r: 0.5,
            contact_intervals: 0,
            iterations: 0,
            residual: 0.0,
        };
        Pending {
            start: fp,
            towards: 6.5,
            doubled: false,
            parent: None,
            seed,
            root_period,
            key: vec![period as u32, root_period as u32],
        }
    }

    #[test]
    fn the_branch_budget_goes_to_the_period_1_cascade_then_seeds_then_their_cascades() {
        use SeedHalf::{First, No, Second};
        let queue = vec![
            pending(6, 3, No),
            pending(2, 2, First),
            pending(2, 2, Second),
            pending(8, 1, No),
            pending(3, 3, First),
            pending(3, 3, Second),
        ];
        let periods = |v: &[Pending]| v.iter().map(|p| p.start.period).collect::<Vec<_>>();
        // Room for three: the period-1 cascade's period-8 branch and one whole seed.
        let (wave, rest) = select_wave(queue, 3, false);
        assert_eq!(periods(&wave), [8, 2, 2]);
        assert_eq!(periods(&rest), [3, 3, 6]);
        // A seed's halves are never split, and deferred cascades wait.
        let (wave, rest) = select_wave(rest, 1, true);
        assert!(wave.is_empty());
        assert_eq!(periods(&rest), [3, 3, 6]);
        let (wave, rest) = select_wave(rest, 4, true);
        assert_eq!(periods(&wave), [3, 3]);
        assert_eq!(periods(&rest), [6]);
        let (wave, _) = select_wave(rest, 4, false);
        assert_eq!(periods(&wave), [6]);
    }

    #[test]
    fn a_cascade_holds_the_period_and_its_doublings_only() {
        assert!(in_cascade_of(1, 1) && in_cascade_of(1, 16) && in_cascade_of(3, 12));
        assert!(in_cascade_of(2, 8) && !in_cascade_of(2, 6) && !in_cascade_of(1, 3));
        assert!(!in_cascade_of(4, 2) && !in_cascade_of(3, 9) && !in_cascade_of(0, 4));
    }

    /// A branch whose doubling leads beyond the longest period followed ends there, just past
    /// it, saying so; with switching off the same branch is followed to the range end.
    #[test]
    fn a_branch_of_the_longest_period_ends_at_its_doubling() {
        let base = Params::PAPER;
        let os = OrbitSettings::default();
        let cancel = CancelToken::new();
        let start = find_orbit(
            &base.with_omega(4.4),
            &Rotor::initial_state(),
            Some(1),
            300,
            &os,
            &cancel,
        )
        .unwrap();
        let cs = ContinuationSettings {
            from: 4.4,
            to: 4.7,
            max_period: 1,
            ..Default::default()
        };
        let (branch, bifs) =
            continue_branch(&base, &start, 4.7, &cs, &os, 0, &cancel, &mut |_| {}).unwrap();
        let BranchEnd::CascadeEnd { param, period } = branch.end else {
            panic!("{}", branch.end);
        };
        assert_eq!(period, 2);
        assert!((param - 4.5563251).abs() < 1e-6, "{param}");
        assert!(
            bifs.iter()
                .any(|b| b.kind == BifurcationKind::PeriodDoubling)
        );
        let last = branch.points.last().unwrap().param;
        assert!(
            last > param && last < 4.6,
            "ends just past the doubling: {last}"
        );
        let whole = ContinuationSettings {
            switch_branches: false,
            ..cs
        };
        let (branch, _) =
            continue_branch(&base, &start, 4.7, &whole, &os, 0, &cancel, &mut |_| {}).unwrap();
        assert_eq!(branch.end.reason(), "range-end", "{}", branch.end);
    }

    /// The period-2 orbit at ω = 6 (a seed of the paper's family) has one stroboscopic point in
    /// contact and one well inside the clearance; from either, the seed is the orbit through the
    /// inner one.
    #[test]
    fn a_seed_is_the_orbit_through_its_point_nearest_the_centre() {
        let base = Params::PAPER;
        let os = OrbitSettings::default();
        let cancel = CancelToken::new();
        let params = base.with_omega(6.0);
        let fp = find_orbit(&params, &Rotor::initial_state(), Some(2), 300, &os, &cancel).unwrap();
        let r = |s: &State| s[0].hypot(s[1]);
        let (inner, outer) = if r(&fp.points[0]) < r(&fp.points[1]) {
            (fp.points[0], fp.points[1])
        } else {
            (fp.points[1], fp.points[0])
        };
        assert!(r(&outer) > 1.0 && r(&inner) < 0.5, "{inner:?} {outer:?}");
        let cs = ContinuationSettings::default();
        for start in [inner, outer] {
            let seed = (0, 6.0, start, 2);
            let polished = polish_seed(&base, &cs, &seed, &os, &cancel).unwrap();
            assert_eq!(polished.period, 2);
            assert!(
                max_norm_diff(&polished.points[0], &inner) < 1e-7,
                "{polished:?}"
            );
        }
    }

    #[test]
    fn orbits_are_compared_up_to_a_cyclic_shift() {
        let a = [
            [1.0, 0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0, 0.0],
            [3.0, 0.0, 0.0, 0.0],
        ];
        let b = [a[1], a[2], a[0]];
        assert_eq!(orbit_distance(&a, &b, false), 0.0);
        assert_eq!(orbit_distance(&a, &a, true), 2.0);
        let twice = [a[0], a[1], a[0], a[1]];
        assert_eq!(shorter_period(&twice, 1e-12), Some(2));
        assert_eq!(shorter_period(&a, 1e-12), None);
    }
}
