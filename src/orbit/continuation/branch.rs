//! What a continuation computes: the points of a branch ([`BranchPoint`]), the branch and why it
//! ended ([`Branch`], [`BranchEnd`]), the located bifurcations ([`Bifurcation`],
//! [`BifurcationKind`]), and the family of branches ([`Family`]) with the queries on it (the
//! orbit nearest a parameter value and state, the bifurcations at or next to a parameter value).

use serde::Serialize;

use crate::model::{DIM, State};
use crate::orbit::Param;
use crate::orbit::shoot::{FixedPoint, Matrix};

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
    /// The corrector failed at the smallest step where the orbit grazes the stator: max r (or
    /// min r) passes 1 between the last point and the last predictor, or is within 10⁻³ of 1
    /// there (see `ending`).
    Grazing { param: f64, detail: String },
    /// The corrector failed at the smallest step where the number of contact intervals per
    /// orbit changes.
    ContactChange { param: f64, detail: String },
    /// The corrector failed at the smallest step next to a fold: a real multiplier within 0.05
    /// of +1.
    Fold { param: f64, detail: String },
    /// The corrector failed at the smallest step (or crept along at it) where the map is not
    /// smooth: its monodromy jumps across the last step, or the tangent turns at a corner.
    NonSmooth { param: f64, detail: String },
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
            BranchEnd::Grazing { .. } => "grazing",
            BranchEnd::ContactChange { .. } => "contact-count-change",
            BranchEnd::Fold { .. } => "fold",
            BranchEnd::NonSmooth { .. } => "non-smooth-boundary",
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
            BranchEnd::Grazing { param, detail } => write!(f, "grazing beyond {param}: {detail}"),
            BranchEnd::ContactChange { param, detail } => {
                write!(f, "contact-count change beyond {param}: {detail}")
            }
            BranchEnd::Fold { param, detail } => write!(f, "fold beyond {param}: {detail}"),
            BranchEnd::NonSmooth { param, detail } => {
                write!(f, "non-smooth boundary beyond {param}: {detail}")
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

    /// Whether the kind is marked in a bifurcation diagram and stepped to by
    /// [`Family::next_bifurcation`]: every kind but contact changes (no multiplier announces
    /// them, and there are many).
    pub fn is_marked(self) -> bool {
        self != BifurcationKind::ContactChange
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
    pub(super) monodromy: Option<Matrix>,
    /// The index of the branch point after which it was located (so a branch cut short keeps
    /// the events before the cut).
    #[serde(skip)]
    pub(super) segment: usize,
}

/// A family of branches and their bifurcations.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Family {
    /// The branches, in the order they were computed.
    pub branches: Vec<Branch>,
    /// The located bifurcations, by branch then parameter order along it.
    pub bifurcations: Vec<Bifurcation>,
    /// The orbits the branch cap left out: seeds and switched orbits still waiting when the
    /// family reached `max_branches` (or one short of it, a seed taking two), that lie on none
    /// of its branches (empty when the cap was not reached).
    pub dropped: Vec<Dropped>,
}

/// An orbit the family did not continue because its branch cap was reached.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Dropped {
    /// The parameter value it was found at.
    pub param: f64,
    /// Its period (after Newton: the least period of the polished orbit).
    pub period: usize,
    /// Its first stroboscopic point (the seed's state where Newton did not converge).
    pub state: State,
    /// All |μ| < 1 (`None` where Newton did not converge).
    pub stable: Option<bool>,
    /// Where it came from: `attractor` (a periodic attractor given to the family, e.g. of the
    /// sweeps), `seed` (the coarse sweep) or `switched` (at a period doubling).
    pub source: &'static str,
}

impl Family {
    /// The continued orbit at parameter `param`: on each branch whose points bracket `param`
    /// (to 1e-9·(1 + |param|), the rounding of the range ends), the point nearest in the
    /// parameter; of those, the one nearest `state` (in the max norm, to the nearest of the
    /// orbit's k points: the followed sweep's state there, when known, is on or near the orbit
    /// the motion follows), else the stable one of the lowest period (the first such in branch
    /// order). Returns the branch and the point; `None` where no branch reaches `param`.
    pub fn nearest_point(
        &self,
        param: f64,
        state: Option<&State>,
    ) -> Option<(&Branch, &BranchPoint)> {
        let candidates = self.branches.iter().filter_map(|b| {
            let (lo, hi) = b
                .points
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |m, p| {
                    (m.0.min(p.param), m.1.max(p.param))
                });
            let slack = 1e-9 * (1.0 + param.abs());
            if !(lo - slack <= param && param <= hi + slack) {
                return None;
            }
            b.points
                .iter()
                .min_by(|p, q| (p.param - param).abs().total_cmp(&(q.param - param).abs()))
                .map(|p| (b, p))
        });
        let distance = |p: &BranchPoint, s: &State| {
            p.points
                .iter()
                .map(|x| (0..DIM).fold(0.0f64, |m, i| m.max((x[i] - s[i]).abs())))
                .fold(f64::INFINITY, f64::min)
        };
        match state {
            Some(s) => candidates.min_by(|a, b| distance(a.1, s).total_cmp(&distance(b.1, s))),
            None => candidates.min_by_key(|(b, p)| (!p.stable, b.period)),
        }
    }

    /// The marked bifurcations ([`BifurcationKind::is_marked`]) located within `tol` of `param`,
    /// in the family's order (by branch, then parameter). The explorer's cursor sits on one
    /// with `tol` = 1e-9·max(|ω|, 1), and names the one it jumped to with `tol` = 1e-6.
    pub fn bifurcations_at(&self, param: f64, tol: f64) -> impl Iterator<Item = &Bifurcation> {
        self.bifurcations
            .iter()
            .filter(move |b| b.kind.is_marked() && (b.param - param).abs() <= tol)
    }

    /// The next (`forward`) or previous marked bifurcation from `from`, with its parameter in
    /// `range` (lower end, upper end) and strictly beyond `from` by more than `eps`: the one of
    /// the smallest (`forward`) or largest parameter; of several at that parameter, the first
    /// (`forward`) or last in the family's order. The explorer steps with `eps` = 1e-6 in the
    /// shown range; several events at one ω are named with [`Family::bifurcations_at`].
    pub fn next_bifurcation(
        &self,
        from: f64,
        forward: bool,
        range: (f64, f64),
        eps: f64,
    ) -> Option<&Bifurcation> {
        let (lo, hi) = range;
        let marked = self
            .bifurcations
            .iter()
            .filter(move |b| b.kind.is_marked() && b.param >= lo && b.param <= hi);
        if forward {
            marked
                .filter(|b| b.param > from + eps)
                .min_by(|a, b| a.param.total_cmp(&b.param))
        } else {
            marked
                .filter(|b| b.param < from - eps)
                .max_by(|a, b| a.param.total_cmp(&b.param))
        }
    }
}

#[cfg(test)]
#[path = "branch_tests.rs"]
mod tests;
