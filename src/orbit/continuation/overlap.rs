//! Whether two orbits are the same orbit: the distance between period-k orbits as sets of points
//! on a cycle (min over cyclic shifts s of max_i |a_i − b_{(i+s) mod k}|∞, [`orbit_distance`]),
//! and whether an orbit lies on a branch already computed ([`Overlap`]), so no orbit is continued
//! twice.

use super::branch::{Branch, BranchPoint};
use crate::model::{Params, State};
use crate::orbit::shoot::{max_norm_diff, newton_fixed_point};
use crate::orbit::{OrbitSettings, Param};
use crate::simulate::CancelToken;

/// Two orbits closer than this (in the max norm, after the best cyclic shift) are one orbit:
/// 2000× Newton's residual bound, the accuracy to which a converged orbit is known a little
/// away from multipliers at ±1.
pub(super) fn same_orbit_tolerance(os: &OrbitSettings) -> f64 {
    2e3 * os.effective_newton_tolerance()
}

/// The distance between the period-k orbits `a` and `b` (k points each) as sets of points on a
/// cycle: min over shifts s of max_i |a_i − b_{(i+s) mod k}|∞ (s ≠ 0 only, with `shifted_only`).
pub(super) fn orbit_distance(a: &[State], b: &[State], shifted_only: bool) -> f64 {
    let k = a.len();
    if k != b.len() || k == 0 {
        return f64::INFINITY;
    }
    (usize::from(shifted_only)..k)
        .map(|s| (0..k).fold(0.0f64, |m, i| m.max(max_norm_diff(&a[i], &b[(i + s) % k]))))
        .fold(f64::INFINITY, f64::min)
}

/// Where orbits are compared, and how.
pub(super) struct Overlap<'a> {
    pub(super) base: &'a Params,
    pub(super) param: Param,
    pub(super) os: &'a OrbitSettings,
    pub(super) cancel: &'a CancelToken,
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
    pub(super) fn on_branch(
        &self,
        branch: &[BranchPoint],
        point: &BranchPoint,
        shifted_only: bool,
    ) -> bool {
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
    pub(super) fn lies_on(
        &self,
        branches: &[Branch],
        first: usize,
        point: &BranchPoint,
    ) -> Option<usize> {
        branches
            .iter()
            .position(|b| b.period == point.points.len() && self.on_branch(&b.points, point, false))
            .map(|n| first + n)
    }
}
