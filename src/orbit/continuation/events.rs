//! The events along a branch and their location. Between consecutive points, sign changes of
//! test functions detect a period doubling (det(DP^k + I) = Π(μᵢ + 1)), a fold (the parameter
//! component of the tangent), a Neimark–Sacker point (Π_{i<j}(μᵢμⱼ − 1), with a complex pair on
//! the circle), a grazing (max r − 1 and min r − 1 over the orbit) and a change of the number of
//! contact intervals; each is located by the Illinois variant of regula falsi (bisection for the
//! contact count) on the arclength between the two points, every trial point a corrected branch
//! point ([`locate_all`]). Repeated marks of one event are merged ([`merge_repeated_events`]).

use super::branch::{Bifurcation, BifurcationKind};
use super::corrector::{Ctx, Solved, U};
use crate::model::DIM;
use crate::orbit::OrbitError;
use crate::orbit::shoot::FixedPoint;

/// Test-function values at a point.
#[derive(Clone, Copy, Debug)]
pub(super) struct Tests {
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

pub(super) fn tests_of(fp: &FixedPoint, tangent: &U) -> Tests {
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

/// One mark per event: of the events of one kind located on one branch closer together in the
/// parameter than the location tolerance (or than their brackets' half-widths together), only
/// the first along the branch is kept. Near contact changes the map is only piecewise smooth
/// and a multiplier can cross a test value several times within one bracket; that is one event.
pub(super) fn merge_repeated_events(bifs: &mut Vec<Bifurcation>, tolerance: f64) {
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

/// What a test function is read from a point's [`Tests`] by.
type Pick = fn(&Tests) -> f64;

/// An end of a bracket: the arclength from the bracket's first point, and the corrected point
/// there.
type End = (f64, U);

/// Whether a test function changes sign from x to y (neither zero).
fn changes(x: f64, y: f64) -> bool {
    (x > 0.0) != (y > 0.0) && x != 0.0 && y != 0.0
}

/// The events whose test functions change sign between `fa` and `fb`, each with the test
/// function and a note; and whether max r − 1 and min r − 1 changed sign (a grazing).
fn sign_changes(
    fa: &Tests,
    fb: &Tests,
) -> (Vec<(BifurcationKind, Pick, &'static str)>, bool, bool) {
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
    (todo, graze_max, graze_min)
}

/// Detect and locate every event between `a` (with tangent `ta`) and `b`, `ds` apart.
#[allow(clippy::too_many_arguments)]
pub(super) fn locate_all(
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
    let (todo, graze_max, graze_min) = sign_changes(fa, fb);
    let seg = Segment {
        ctx,
        a,
        ta,
        ds,
        b,
        scale: ctx.scale(),
    };
    for (kind, pick, detail) in todo {
        if let Some(bif) = seg.locate(kind, pick, detail, fa, fb, branch) {
            out.push(bif);
        }
    }
    // A change of the contact pattern that no grazing explains: bisection on the count.
    if fa.contacts != fb.contacts && !graze_max && !graze_min {
        out.push(seg.locate_contact_change(fa, fb, branch));
    }
    out.sort_by(|x, y| x.param.total_cmp(&y.param));
}

/// The stretch of a branch between two consecutive points `a` (with tangent `ta`) and `b`, `ds`
/// apart in arclength, on which events are located.
struct Segment<'s, 'c> {
    ctx: &'s Ctx<'c>,
    a: &'s Solved,
    ta: &'s U,
    ds: f64,
    b: &'s Solved,
    scale: f64,
}

impl Segment<'_, '_> {
    /// Every trial point lies on a hyperplane s = const orthogonal to `ta` (as `b` does at
    /// s = ds); the corrector starts on the chord between the bracket's ends, which is on that
    /// hyperplane too and, as the bracket shrinks, within O(width²) of the branch, so Broyden's
    /// steps from the nearer end's Jacobian converge in one or two.
    fn chord(s: f64, lo: &End, hi: &End) -> U {
        let w = if hi.0 > lo.0 {
            ((s - lo.0) / (hi.0 - lo.0)).clamp(0.0, 1.0)
        } else {
            0.5
        };
        lo.1 + (hi.1 - lo.1) * w
    }

    /// The end of the segment nearer arclength s (whose Jacobian Broyden starts from).
    fn near(&self, s: f64) -> &Solved {
        if s <= 0.5 * self.ds { self.a } else { self.b }
    }

    /// Located: the bracket's ends are within the tolerance in the parameter, or in arclength
    /// (|dq/ds| ≤ 1): where the corrector's solutions still differ then, the map jumps there
    /// (a non-smooth point), and halving the bracket further resolves nothing.
    fn resolved(&self, lo: &End, hi: &End) -> bool {
        let tol = self.ctx.cs.locate_tolerance;
        ((hi.1[4] - lo.1[4]) * self.scale).abs() <= tol || (hi.0 - lo.0) * self.scale <= tol
    }

    /// A trial solution beyond the bracket's reach is another part of the branch (the corrector
    /// jumped): the bracket is not resolved by the points it holds, and the location stops.
    fn reach(lo: &End, hi: &End) -> f64 {
        (hi.1 - lo.1).amax() + 1e-9
    }

    /// The trial point at arclength s in the bracket [lo, hi], with its solution (when it has
    /// its monodromy) and test values. A trial point's tangent is needed only for the fold
    /// test; the grazing and contact tests depend on the orbit alone (no monodromy), the others
    /// on its multipliers.
    fn eval(
        &self,
        s: f64,
        lo: &End,
        hi: &End,
        kind: Option<BifurcationKind>,
    ) -> Option<(U, Option<Solved>, Tests)> {
        let ctx = self.ctx;
        let ta = self.ta;
        let pred = Self::chord(s, lo, hi);
        let within = |u: &U| (u - pred).amax() <= Self::reach(lo, hi);
        if matches!(kind, None | Some(BifurcationKind::Grazing))
            && let Ok(Some((u, map))) = ctx.correct_orbit(&pred, ta, self.near(s))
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
        let sol = ctx.correct(&pred, ta, self.near(s)).ok()?;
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
    }

    /// The orbit with its monodromy at a located point found by orbit-only trials.
    fn solve_at(&self, s: f64, lo: &End, hi: &End) -> Result<Solved, OrbitError> {
        self.ctx
            .correct(&Self::chord(s, lo, hi), self.ta, self.near(s))
    }

    /// The Illinois variant of regula falsi on the test function `pick` of `kind` over the
    /// segment, for at most 40 trials: the final bracket with its test values, and the last trial
    /// (its arclength, point and solution).
    #[allow(clippy::type_complexity)]
    fn illinois(
        &self,
        kind: BifurcationKind,
        pick: Pick,
        fa: &Tests,
        fb: &Tests,
    ) -> (End, End, f64, f64, Option<(f64, U, Option<Solved>)>) {
        let (mut lo, mut hi) = ((0.0, self.a.u), (self.ds, self.b.u));
        let (mut flo, mut fhi) = (pick(fa), pick(fb));
        let mut best: Option<(f64, U, Option<Solved>)> = None;
        let mut side = 0i8;
        for _ in 0..40 {
            if self.resolved(&lo, &hi) {
                break;
            }
            let mut m = (lo.0 * fhi - hi.0 * flo) / (fhi - flo);
            if !(m > lo.0 && m < hi.0 && m.is_finite()) {
                m = 0.5 * (lo.0 + hi.0);
            }
            let Some((um, sol, t)) = self.eval(m, &lo, &hi, Some(kind)) else {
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
        (lo, hi, flo, fhi, best)
    }

    /// The event of `kind` (test function `pick`, note `detail`) located on the segment, on
    /// branch `branch`; `None` where the located point is no such event (see
    /// [`multiplier_check`]) or its orbit could not be solved.
    fn locate(
        &self,
        kind: BifurcationKind,
        pick: Pick,
        detail: &'static str,
        fa: &Tests,
        fb: &Tests,
        branch: usize,
    ) -> Option<Bifurcation> {
        let (lo, hi, flo, fhi, best) = self.illinois(kind, pick, fa, fb);
        let (plo, phi) = (lo.1[4] * self.scale, hi.1[4] * self.scale);
        let sol = match best {
            Some((_, _, Some(sol))) => sol,
            Some((m, _, None)) => self.solve_at(m, &lo, &hi).ok()?,
            None => if flo.abs() < fhi.abs() {
                self.a
            } else {
                self.b
            }
            .clone(),
        };
        let mu = sol.fp.multipliers;
        let (angle, note) = multiplier_check(kind, &mu, detail)?;
        Some(Bifurcation {
            kind,
            param: sol.u[4] * self.scale,
            accuracy: 0.5 * (phi - plo).abs(),
            period: self.ctx.k,
            state: sol.fp.state(),
            multipliers: mu,
            angle,
            branch,
            detail: note,
            monodromy: Some(sol.fp.monodromy),
            segment: 0,
        })
    }

    /// A change of the number of contact intervals between the segment's ends, located by
    /// bisection on the count (at most 40 trials).
    fn locate_contact_change(&self, fa: &Tests, fb: &Tests, branch: usize) -> Bifurcation {
        let (mut lo, mut hi) = ((0.0, self.a.u), (self.ds, self.b.u));
        for _ in 0..40 {
            if self.resolved(&lo, &hi) {
                break;
            }
            let m = 0.5 * (lo.0 + hi.0);
            let Some((um, _, t)) = self.eval(m, &lo, &hi, None) else {
                break;
            };
            if t.contacts == fa.contacts {
                lo = (m, um);
            } else {
                hi = (m, um);
            }
        }
        let (plo, phi) = (lo.1[4] * self.scale, hi.1[4] * self.scale);
        // The located point on the far side (the new pattern), with its multipliers.
        let best = if hi.0 < self.ds {
            self.solve_at(hi.0, &hi, &hi)
                .unwrap_or_else(|_| self.b.clone())
        } else {
            self.b.clone()
        };
        Bifurcation {
            kind: BifurcationKind::ContactChange,
            param: 0.5 * (plo + phi),
            accuracy: 0.5 * (phi - plo).abs(),
            period: self.ctx.k,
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
        }
    }
}

/// Whether the multipliers `mu` at a located point of `kind` confirm it, with the
/// Neimark–Sacker angle and the note (`detail`, or for a period doubling the multiplier
/// there). `None` for a Neimark–Sacker sign change without a complex pair on the circle (a
/// neutral saddle) or a period-doubling one without a real multiplier near −1 (a jump of the
/// multipliers across a non-smooth point).
fn multiplier_check(
    kind: BifurcationKind,
    mu: &[[f64; 2]; DIM],
    detail: &'static str,
) -> Option<(Option<f64>, String)> {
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
            _ => return None,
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
            return None;
        }
        note = format!("real multiplier {nearest:.6} at the located point");
    }
    Some((angle, note))
}
