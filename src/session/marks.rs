//! What the bifurcation diagram marks and draws of an orbit family, as plain data: the glyph
//! of each bifurcation kind, the located bifurcations as marks ([`Mark`]), the strands of a
//! branch (one per stroboscopic point, split by stability), the next mark from the cursor and
//! the continued orbit at a parameter ([`orbit_at`]). The explorer's diagram, its `n`/`N` jumps
//! and the figures all read these.

use crate::orbit::{Bifurcation, BifurcationKind, Branch, BranchPoint};

/// The mark of a bifurcation kind in the diagram; contact changes are not marked (they are not
/// announced by a multiplier and there are many of them).
pub fn glyph(kind: BifurcationKind) -> Option<&'static str> {
    match kind {
        BifurcationKind::PeriodDoubling => Some("◆"),
        BifurcationKind::Fold => Some("■"),
        BifurcationKind::NeimarkSacker => Some("○"),
        BifurcationKind::Grazing => Some("×"),
        BifurcationKind::ContactChange => None,
    }
}

/// r = √(x² + y²) of a stroboscopic state.
pub fn radius(s: &[f64; 4]) -> f64 {
    s[0].hypot(s[1])
}

/// Whether a point's parameter lies in [lo, hi].
pub fn inside(p: f64, (lo, hi): (f64, f64)) -> bool {
    p >= lo && p <= hi
}

/// A located bifurcation as the diagram draws it: what, where, and r of the orbit's first
/// stroboscopic point there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mark {
    pub kind: BifurcationKind,
    pub param: f64,
    pub r: f64,
}

impl From<&Bifurcation> for Mark {
    fn from(b: &Bifurcation) -> Self {
        Mark {
            kind: b.kind,
            param: b.param,
            r: radius(&b.state),
        }
    }
}

/// The marked bifurcations with the parameter in `range`.
pub fn marked(bifurcations: &[Mark], range: (f64, f64)) -> impl Iterator<Item = &Mark> + '_ {
    bifurcations
        .iter()
        .filter(move |b| glyph(b.kind).is_some() && inside(b.param, range))
}

/// The strands of a branch: for each of its k stroboscopic points, the runs of (param, r) with
/// one stability, as (stable, points); consecutive runs share their end point.
pub fn strands(branch: &Branch) -> Vec<(bool, Vec<(f64, f64)>)> {
    let mut out = Vec::new();
    for i in 0..branch.period {
        let at = |p: &BranchPoint| p.points.get(i).map(|s| (p.param, radius(s)));
        let mut run: Vec<(f64, f64)> = Vec::new();
        let mut run_stable = None;
        for w in branch.points.windows(2) {
            let (Some(a), Some(b)) = (at(&w[0]), at(&w[1])) else {
                continue;
            };
            // A segment across a change of stability counts as unstable.
            let stable = w[0].stable && w[1].stable;
            if run_stable != Some(stable) {
                if run.len() > 1 {
                    out.push((run_stable.unwrap_or(stable), std::mem::take(&mut run)));
                }
                run.clear();
                run.push(a);
                run_stable = Some(stable);
            }
            run.push(b);
        }
        if run.len() > 1 {
            out.push((run_stable.unwrap_or(true), run));
        } else if branch.points.len() == 1
            && let Some(a) = at(&branch.points[0])
        {
            out.push((branch.points[0].stable, vec![a, a]));
        }
    }
    out
}

/// The index of the next (`forward`) or previous marked bifurcation from `omega` in `range`:
/// strictly beyond `omega` by more than `eps`, by parameter order.
pub fn next_mark(
    bifurcations: &[Mark],
    range: (f64, f64),
    omega: f64,
    forward: bool,
    eps: f64,
) -> Option<f64> {
    let cands = marked(bifurcations, range).map(|b| b.param);
    if forward {
        cands
            .filter(|&p| p > omega + eps)
            .min_by(|a, b| a.total_cmp(b))
    } else {
        cands
            .filter(|&p| p < omega - eps)
            .max_by(|a, b| a.total_cmp(b))
    }
}

/// The periodic orbit shown at the cursor: solved at the cursor's ω from the analysed motion
/// (`solved`), else the nearest point of a continued branch ([`orbit_at`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CursorOrbit<'a> {
    /// The period k.
    pub period: usize,
    /// The orbit and its multipliers (`point.param` is the ω it is at).
    pub point: &'a BranchPoint,
    /// Solved at the cursor by Newton from the motion analysed there (else continued).
    pub solved: bool,
}

/// The continued orbit at parameter `omega`: on each branch whose points bracket `omega`, the
/// point nearest in the parameter; of those, the one nearest `state` (the followed sweep's
/// state there, when known: the orbit the motion is on or near), else the stable one with the
/// lowest period. Returns the branch and the point.
pub fn orbit_at<'a>(
    branches: &'a [Branch],
    omega: f64,
    state: Option<&[f64; 4]>,
) -> Option<(&'a Branch, &'a BranchPoint)> {
    let candidates = branches.iter().filter_map(|b| {
        let (lo, hi) = b
            .points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |m, p| {
                (m.0.min(p.param), m.1.max(p.param))
            });
        // Half a typical step beyond the ends still counts (the range ends are rounded).
        let slack = 1e-9 * (1.0 + omega.abs());
        if !(lo - slack <= omega && omega <= hi + slack) {
            return None;
        }
        b.points
            .iter()
            .min_by(|p, q| (p.param - omega).abs().total_cmp(&(q.param - omega).abs()))
            .map(|p| (b, p))
    });
    let distance = |p: &BranchPoint, s: &[f64; 4]| {
        p.points
            .iter()
            .map(|x| (0..4).fold(0.0f64, |m, i| m.max((x[i] - s[i]).abs())))
            .fold(f64::INFINITY, f64::min)
    };
    match state {
        Some(s) => candidates.min_by(|a, b| distance(a.1, s).total_cmp(&distance(b.1, s))),
        None => candidates.min_by_key(|(b, p)| (!p.stable, b.period)),
    }
}
