//! The arclength step along one branch of period-k orbits: from a point u = (x, q) with unit
//! tangent τ, the predictor u + Δs·τ, the corrector (`Ctx::correct`), the acceptance of its
//! solution, the step control (Δs × 1.3 after ≤ 5 iterations, × 0.7 after more than 7, halved
//! after a failure), the location of the events between consecutive points, and the reasons a
//! branch ends ([`BranchEnd`]).

use super::branch::{Bifurcation, BifurcationKind, Branch, BranchEnd, BranchPoint};
use super::corrector::{Ctx, Solved, U};
use super::ending::{diagnose, named};
use super::events::{locate_all, merge_repeated_events, tests_of};
use super::overlap::{Overlap, same_orbit_tolerance};
use super::settings::ContinuationSettings;
use crate::model::{DIM, Params};
use crate::orbit::shoot::{FixedPoint, shorter_period};
use crate::orbit::{OrbitError, OrbitSettings, check_period};
use crate::simulate::CancelToken;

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
/// the start that lies on one of `existing` (see [`Overlap::lies_on`]), and (with
/// [`BranchEnd::ShorterPeriod`]) where the orbit's points repeat after fewer than k periods.
#[allow(clippy::too_many_arguments)]
pub(super) fn continue_branch_beside(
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
    let (mut u, mut tau, mut cur, mut ds) = first_point(&ctx, start, towards, doubled)?;
    let mut tests = tests_of(&cur.fp, &tau);
    let mut points = vec![BranchPoint::new(p0, &cur.fp)];
    on_point(&points[0]);
    let mut bifs = Vec::new();
    let mut creeping = 0usize;
    let mut failed_in_a_row = 0usize;
    let end = loop {
        if let Some(end) = out_of_budget(cancel, points.len(), cs) {
            break end;
        }
        let p_cur = u[4] * scale;
        let (step, at_end, bound) = step_within_range(&u, &tau, ds, scale, (lo, hi), cs.ds_min);
        let pred = u + tau * step;
        let accepted = match correct_step(&ctx, &pred, &tau, &cur, &u, step, p_cur) {
            Ok(accepted) => accepted,
            Err(end) => break end,
        };
        let (next, ntau) = match accepted {
            Ok(accepted) => accepted,
            // Given up at the smallest step: named by what the orbit does towards `pred`.
            Err(turned) => match shrink_after_failure(&mut ds, &mut failed_in_a_row, cs, p_cur) {
                Some(end) => break diagnose(&ctx, &cur, Some(&pred), turned, p_cur, end),
                None => continue,
            },
        };
        failed_in_a_row = 0;
        let p_next = next.u[4] * scale;
        if p_next < lo - 1e-9 * scale || p_next > hi + 1e-9 * scale {
            // Overshot the range end after all: aim more carefully.
            match shrink_after_overshoot(&mut ds, cs, p_cur) {
                Some(end) => break end,
                None => continue,
            }
        }
        let ntests = tests_of(&next.fp, &ntau);
        let located = bifs.len();
        locate_all(
            &ctx, &cur, &tau, step, &tests, &next, &ntests, index, &mut bifs,
        );
        number_segment(&mut bifs[located..], points.len() - 1);
        let point = BranchPoint::new(p_next, &next.fp);
        on_point(&point);
        let shorter = shorter_period(&point.points, same_orbit_tolerance(os));
        let joins = overlap
            .lies_on(existing, 0, &point)
            .or_else(|| overlap.on_branch(&points, &point, true).then_some(index));
        points.push(point);
        if let Some(end) = end_at_point(&ctx, &next, p_next, shorter, joins, &bifs[located..]) {
            break end;
        }
        if let Some(end) = creeping_end(&mut creeping, step, cs, p_next) {
            break creeping_cause(&cur, &next, p_next, end);
        }
        ds = next_step(ds, next.iterations, cs);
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

/// The branch's first point u = (x₀, p₀/s) with its unit tangent (oriented towards `towards`),
/// as a solved point, and the first step.
fn first_point(
    ctx: &Ctx,
    start: &FixedPoint,
    towards: f64,
    doubled: bool,
) -> Result<(U, U, Solved, f64), OrbitError> {
    let cs = ctx.cs;
    let scale = cs.scale();
    let p0 = cs.param.get(&start.params);
    let dir = if towards >= p0 { 1.0 } else { -1.0 };
    let x0 = start.state();
    let u = U::from_fn(|i, _| if i < DIM { x0[i] } else { p0 / scale });
    let dpdq = ctx.map_with_dpdq(&x0, u[4])?.1;
    let mut orient = U::zeros();
    orient[4] = dir;
    let ds = first_step(cs, start, doubled);
    let tau = ctx
        .tangent(start, &dpdq, &orient)
        .ok_or(OrbitError::Singular)?;
    let cur = Solved {
        u,
        fp: start.clone(),
        dpdq,
        iterations: 0,
    };
    Ok((u, tau, cur, ds))
}

/// The first arclength step: `cs.ds`, or, switched onto at a period doubling, at most the
/// orbit's split.
fn first_step(cs: &ContinuationSettings, start: &FixedPoint, doubled: bool) -> f64 {
    let mut ds = cs.ds;
    if doubled && start.period.is_multiple_of(2) {
        // Switched onto at a period doubling. Next to the doubling the period-k branch is a
        // parabola with its vertex there, whose radius of curvature is of the order of the
        // orbit's split x − P^{k/2}(x): a first step larger than that leaves Newton's basin of
        // the branch (at the paper's 8 → 16 doubling near ω = 3.2356 a first step of 5e-3 from a
        // split of 9e-4 went through the vertex onto the period-8 orbit, a fixed point of P^16
        // too). The step control grows it from there.
        let x0 = start.state();
        let half = &start.points[start.period / 2];
        let split = (0..DIM).fold(0.0f64, |m, i| m.max((x0[i] - half[i]).abs()));
        if split > 0.0 {
            ds = ds.min(split).max(4.0 * cs.ds_min);
        }
    }
    ds
}

/// The end of a branch before its next step: cancelled, or the point budget spent.
fn out_of_budget(
    cancel: &CancelToken,
    points: usize,
    cs: &ContinuationSettings,
) -> Option<BranchEnd> {
    if cancel.is_cancelled() {
        return Some(BranchEnd::Cancelled);
    }
    if points >= cs.max_points {
        return Some(BranchEnd::PointBudget { points });
    }
    None
}

/// The step from u along τ, not beyond the range end: aimed at it when `ds` would cross it.
/// Returns the step, whether it aims at the end, and that end (`lo` or `hi`, by the direction).
fn step_within_range(
    u: &U,
    tau: &U,
    ds: f64,
    scale: f64,
    (lo, hi): (f64, f64),
    ds_min: f64,
) -> (f64, bool, f64) {
    let bound = if tau[4] * scale >= 0.0 { hi } else { lo };
    let mut step = ds;
    let mut at_end = false;
    if tau[4].abs() > 1e-12 {
        let to_bound = (bound / scale - u[4]) / tau[4];
        if to_bound >= 0.0 && to_bound <= step * 1.0001 {
            step = to_bound.max(ds_min);
            at_end = true;
        }
    }
    (step, at_end, bound)
}

/// The corrector from the predictor `pred` (a step `step` from u, tangent τ, the solved point
/// `cur`), and whether its solution is accepted, with its tangent (`Ok(Err(turned))` where it is
/// not: `turned` when the corrector converged but the tangent turned too far). The branch ends
/// (`Err`) where the job was cancelled or the parameters left the admissible ones (at `p_cur`).
fn correct_step(
    ctx: &Ctx,
    pred: &U,
    tau: &U,
    cur: &Solved,
    u: &U,
    step: f64,
    p_cur: f64,
) -> Result<Result<(Solved, U), bool>, BranchEnd> {
    match ctx.correct(pred, tau, cur) {
        Ok(s) => {
            let ntau = ctx.tangent(&s.fp, &s.dpdq, tau);
            let dx = (0..DIM).fold(0.0f64, |m, i| m.max((s.u[i] - u[i]).abs()));
            // The corrector moves on the hyperplane through the predictor, and on a smooth
            // branch only by about κ·step²/2; a correction longer than the step itself has
            // slid along the hyperplane onto another part of the branch (where the branch
            // is nearly vertical the hyperplane is nearly parallel to the parameter axis).
            let slid = (s.u - pred).norm() > step.max(10.0 * ctx.cs.ds_min);
            Ok(match ntau {
                Some(nt) if nt.dot(tau) > 0.8 && dx < 0.2 && !slid => Ok((s, nt)),
                Some(nt) => Err(nt.dot(tau) <= 0.8),
                None => Err(false),
            })
        }
        Err(OrbitError::Cancelled) => Err(BranchEnd::Cancelled),
        Err(OrbitError::Input(m)) => Err(BranchEnd::NewtonFailed {
            param: p_cur,
            detail: m,
        }),
        Err(_) => Ok(Err(false)),
    }
}

/// After a step that was not accepted: halve the step once; after failures in a row quarter it,
/// so the end of a branch (a chaotic region, a vanished orbit) is found in half the attempts.
/// The branch ends below the smallest step.
fn shrink_after_failure(
    ds: &mut f64,
    failed_in_a_row: &mut usize,
    cs: &ContinuationSettings,
    p_cur: f64,
) -> Option<BranchEnd> {
    *ds *= if *failed_in_a_row == 0 { 0.5 } else { 0.25 };
    *failed_in_a_row += 1;
    if *ds < cs.ds_min {
        return Some(BranchEnd::NewtonFailed {
            param: p_cur,
            detail: format!(
                "the corrector did not converge down to the smallest step {:.1e}",
                cs.ds_min
            ),
        });
    }
    None
}

/// After a step whose solution overshot the range end: halve the step (not below the smallest);
/// at the smallest step the branch ends at the range end, at `p_cur`.
fn shrink_after_overshoot(
    ds: &mut f64,
    cs: &ContinuationSettings,
    p_cur: f64,
) -> Option<BranchEnd> {
    *ds = (*ds * 0.5).max(cs.ds_min);
    if *ds <= cs.ds_min {
        return Some(BranchEnd::RangeEnd { param: p_cur });
    }
    None
}

/// Mark the events just located as lying after branch point `segment`.
fn number_segment(new: &mut [Bifurcation], segment: usize) {
    for b in new {
        b.segment = segment;
    }
}

/// Creeping at the smallest steps through a run of non-smooth points (contact changes one after
/// another) costs without end: the branch ends (at `p_next`) after 20 points in a row at steps
/// ≤ 10·ds_min. `creeping` counts them.
fn creeping_end(
    creeping: &mut usize,
    step: f64,
    cs: &ContinuationSettings,
    p_next: f64,
) -> Option<BranchEnd> {
    *creeping = if step <= 10.0 * cs.ds_min {
        *creeping + 1
    } else {
        0
    };
    if *creeping >= 20 {
        return Some(BranchEnd::NewtonFailed {
            param: p_next,
            detail: format!(
                "20 points in a row at steps ≤ {:.0e}: the map is not smooth enough here",
                10.0 * cs.ds_min
            ),
        });
    }
    None
}

/// The end of a branch that crept at the smallest steps (`end`), named by what the orbit did
/// between its last two points `cur` and `next` (see `ending`); a non-smooth boundary where
/// they show nothing more specific, as creeping is itself the sign of a map that is not smooth.
fn creeping_cause(cur: &Solved, next: &Solved, p_next: f64, end: BranchEnd) -> BranchEnd {
    use super::ending::{Cause, Evidence, classify, side_of};
    let evidence = Evidence {
        at: side_of(cur),
        multipliers: cur.fp.multipliers,
        beyond: Some(side_of(next)),
        turned: false,
    };
    let cause = match classify(&evidence) {
        Cause::Unknown => Cause::NonSmooth(match &end {
            BranchEnd::NewtonFailed { detail, .. } => detail.clone(),
            other => other.to_string(),
        }),
        cause => cause,
    };
    named(cause, p_next, end)
}

/// The end of the branch at its new point `next` (at `p_next`): the orbit became a
/// shorter-period one, it joins a branch, or (with branch switching, past a doubling onto a
/// period beyond the longest followed, `new` holding the events just located) the cascade ends.
fn end_at_point(
    ctx: &Ctx,
    next: &Solved,
    p_next: f64,
    shorter: Option<usize>,
    joins: Option<usize>,
    new: &[Bifurcation],
) -> Option<BranchEnd> {
    let cs = ctx.cs;
    if let Some(period) = shorter {
        return Some(BranchEnd::ShorterPeriod {
            param: p_next,
            period,
        });
    }
    if let Some(branch) = joins {
        return Some(BranchEnd::Joins {
            param: p_next,
            branch,
        });
    }
    // Only where the orbit is unstable past the doubling: a branch that regains stability
    // there goes on.
    if cs.switch_branches
        && 2 * ctx.k > cs.max_period
        && !next.fp.stable()
        && let Some(pd) = new
            .iter()
            .find(|b| b.kind == BifurcationKind::PeriodDoubling)
    {
        return Some(BranchEnd::CascadeEnd {
            param: pd.param,
            period: 2 * ctx.k,
        });
    }
    None
}

/// The next step: grown while the corrector needs few iterations (Broyden's and Newton's
/// together: a point typically takes four, most of them Broyden's), shrunk when it needs many.
fn next_step(ds: f64, iterations: usize, cs: &ContinuationSettings) -> f64 {
    if iterations <= 5 {
        (ds * 1.3).min(cs.ds_max)
    } else if iterations > 7 {
        (ds * 0.7).max(cs.ds_min)
    } else {
        ds
    }
}
