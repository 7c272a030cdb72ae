//! Branch switching at a period doubling: the period-2k orbit born where a real multiplier of
//! the period-k orbit passes −1, found by pseudo-arclength along the eigenvector v of that
//! multiplier with the parameter free (P^{2k}(x; q) − x = 0, t₂·(u − u* − ε t₂) = 0), or, where
//! that fails, by Newton on P^{2k} from x_k ± ε v at a parameter just beyond the doubling.

use super::branch::Bifurcation;
use super::corrector::{Ctx, U, tangent_of};
use super::settings::ContinuationSettings;
use crate::model::{DIM, Params, State};
use crate::orbit::shoot::{
    FixedPoint, Matrix, max_norm_diff, newton_fixed_point, real_eigenvector,
};
use crate::orbit::{OrbitError, OrbitSettings, Param, check_period};
use crate::simulate::CancelToken;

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
/// to `switch_at_fixed_parameter` at `offset` beyond the doubling on the side `dir`.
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
