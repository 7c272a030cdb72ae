//! What the bifurcation diagram marks and draws of an orbit family, as plain data: the glyph
//! of each bifurcation kind, the located bifurcations as marks ([`Mark`]), the strands of a
//! branch (one per stroboscopic point, split by stability). The explorer's diagram and the
//! figures read these; the queries on the family itself (the orbit nearest the cursor, the next
//! bifurcation) are [`Family`](crate::orbit::Family)'s.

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

/// The periodic orbit shown at the cursor: solved at the cursor's ω from the analysed motion
/// (`solved`), else the nearest point of a continued branch
/// ([`Family::nearest_point`](crate::orbit::Family::nearest_point)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CursorOrbit<'a> {
    /// The period k.
    pub period: usize,
    /// The orbit and its multipliers (`point.param` is the ω it is at).
    pub point: &'a BranchPoint,
    /// Solved at the cursor by Newton from the motion analysed there (else continued).
    pub solved: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kinds_with_a_glyph_are_the_marked_kinds() {
        use BifurcationKind::*;
        for kind in [PeriodDoubling, Fold, NeimarkSacker, Grazing, ContactChange] {
            assert_eq!(glyph(kind).is_some(), kind.is_marked(), "{kind:?}");
        }
    }
}
