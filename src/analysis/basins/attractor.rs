//! What a basin map knows of an attractor: its kind, its section points and how two
//! descriptions are told to be the same attractor.
//!
//! Two periodic descriptions are the same attractor when they have the same period and every
//! point of each lies within [`SAME_PERIODIC`]·(1 + |p|∞) of a point of the other (the
//! stroboscopic points as sets: the cycle may be entered at any phase). Two aperiodic ones are
//! the same when each has at least half its points within ε = [`SAME_APERIODIC`]·(extent of
//! both) of a point of the other ([`overlap`]). A periodic and an aperiodic description are
//! never the same attractor, and `diverged` / `unresolved` are labels of their own that only
//! ever match their own kind.

use serde::{Deserialize, Serialize};

use crate::model::State;

/// Relative tolerance of "the same periodic orbit" (the counted points converge to 1e-6).
pub const SAME_PERIODIC: f64 = 1e-4;

/// Relative radius of "the same aperiodic set" (a fraction of the sets' joint extent).
pub const SAME_APERIODIC: f64 = 0.08;

/// The number of section points an aperiodic description keeps (evenly spaced in time over its
/// record).
pub const KEPT_POINTS: usize = 128;

/// The kind of an attractor (or of a label that is not one).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "kebab-case")]
pub enum AttractorKind {
    /// The section repeats with a period k.
    Periodic,
    /// Aperiodic with λ > 0.
    Chaotic,
    /// Aperiodic with λ ≈ 0.
    QuasiPeriodic,
    /// Aperiodic, λ not (yet) telling: before λ is computed, or λ < 0 without a period.
    Aperiodic,
    /// The run failed: a non-finite state, an integration error or a period's work budget.
    Diverged,
    /// The cell's budget of periods ran out before its motion was known.
    Unresolved,
}

impl AttractorKind {
    /// `periodic`, `chaotic`, …: the files' name.
    pub const fn name(self) -> &'static str {
        match self {
            AttractorKind::Periodic => "periodic",
            AttractorKind::Chaotic => "chaotic",
            AttractorKind::QuasiPeriodic => "quasi-periodic",
            AttractorKind::Aperiodic => "aperiodic",
            AttractorKind::Diverged => "diverged",
            AttractorKind::Unresolved => "unresolved",
        }
    }

    /// Whether this is an attractor with section points (not diverged or unresolved).
    pub const fn has_points(self) -> bool {
        !matches!(self, AttractorKind::Diverged | AttractorKind::Unresolved)
    }

    /// Whether its points are an aperiodic set.
    pub const fn is_aperiodic(self) -> bool {
        matches!(
            self,
            AttractorKind::Chaotic | AttractorKind::QuasiPeriodic | AttractorKind::Aperiodic
        )
    }
}

/// An attractor as one piece of a basin computation found it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Found {
    pub kind: AttractorKind,
    /// The least period k of a periodic attractor.
    pub period: Option<usize>,
    /// A periodic attractor's k section points in order; an aperiodic one's
    /// ≤ [`KEPT_POINTS`] points; none for diverged and unresolved.
    pub points: Vec<State>,
    /// Decided by shooting (Newton on P^k from a transient that had not settled): the orbit's
    /// largest |μ|. `None` when the section repeated by itself.
    pub shooting_mu: Option<f64>,
    /// Why the run failed (diverged), or how far it got (unresolved).
    pub why: Option<String>,
}

impl Found {
    /// A label without points.
    pub fn label(kind: AttractorKind, why: String) -> Found {
        Found {
            kind,
            period: None,
            points: Vec::new(),
            shooting_mu: None,
            why: Some(why),
        }
    }

    /// Whether `self` and `other` are the same attractor (the rules of the module
    /// documentation).
    pub fn same_as(&self, other: &Found) -> bool {
        match (self.kind.is_aperiodic(), other.kind.is_aperiodic()) {
            (true, true) => overlap(&self.points, &other.points, SAME_APERIODIC) >= 0.5,
            (false, false) if self.kind.has_points() && other.kind.has_points() => {
                self.period == other.period
                    && same_points(&self.points, &other.points, SAME_PERIODIC)
            }
            (false, false) => self.kind == other.kind,
            _ => false,
        }
    }

    /// min and max of r = √(x² + y²) over the points.
    pub fn r_range(&self) -> Option<(f64, f64)> {
        let r = self.points.iter().map(|p| p[0].hypot(p[1]));
        let lo = r.clone().fold(f64::INFINITY, f64::min);
        let hi = r.fold(f64::NEG_INFINITY, f64::max);
        (lo <= hi).then_some((lo, hi))
    }
}

/// max-norm |a − b|∞.
pub fn distance(a: &State, b: &State) -> f64 {
    a.iter()
        .zip(b)
        .map(|(u, v)| (u - v).abs())
        .fold(0.0, f64::max)
}

/// |a|∞.
pub fn magnitude(a: &State) -> f64 {
    a.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// The distance from `z` to the nearest of `points`.
pub fn nearest(z: &State, points: &[State]) -> f64 {
    points
        .iter()
        .map(|p| distance(z, p))
        .fold(f64::INFINITY, f64::min)
}

/// Every point of each set within tol·(1 + |p|∞) of a point of the other.
fn same_points(a: &[State], b: &[State], tol: f64) -> bool {
    let within = |from: &[State], to: &[State]| {
        from.iter()
            .all(|p| nearest(p, to) <= tol * (1.0 + magnitude(p)))
    };
    !a.is_empty() && !b.is_empty() && within(a, b) && within(b, a)
}

/// The largest extent (max − min) over the four coordinates of the points of both sets.
pub fn joint_extent(a: &[State], b: &[State]) -> f64 {
    (0..4)
        .map(|d| {
            let v = a.iter().chain(b).map(|p| p[d]);
            v.clone().fold(f64::NEG_INFINITY, f64::max) - v.fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

/// min over both directions of the share of one set's points within
/// ε = `radius`·(joint extent) + 1e-9·(1 + |p|∞) of a point of the other.
pub fn overlap(a: &[State], b: &[State], radius: f64) -> f64 {
    if a.is_empty() || b.is_empty() {
        return 0.0;
    }
    let eps = radius * joint_extent(a, b);
    let share = |from: &[State], to: &[State]| {
        let near = from
            .iter()
            .filter(|p| nearest(p, to) <= eps + 1e-9 * (1.0 + magnitude(p)))
            .count();
        near as f64 / from.len() as f64
    };
    share(a, b).min(share(b, a))
}

/// The symmetric Hausdorff distance between two point sets, relative to 1 + the larger
/// magnitude: max(sup_a inf_b |a − b|, sup_b inf_a |a − b|) / (1 + max |p|∞).
pub fn hausdorff(a: &[State], b: &[State]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return f64::INFINITY;
    }
    let one =
        |from: &[State], to: &[State]| from.iter().map(|p| nearest(p, to)).fold(0.0, f64::max);
    let scale = a.iter().chain(b).map(magnitude).fold(0.0, f64::max);
    one(a, b).max(one(b, a)) / (1.0 + scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn periodic(points: Vec<State>) -> Found {
        Found {
            kind: AttractorKind::Periodic,
            period: Some(points.len()),
            points,
            shooting_mu: None,
            why: None,
        }
    }

    #[test]
    fn a_cycle_entered_at_another_phase_is_the_same_orbit() {
        let a = periodic(vec![[1.0, 0.0, 0.0, 1.0], [-1.0, 0.0, 0.0, -1.0]]);
        let b = periodic(vec![[-1.0, 0.0, 0.0, -1.0 + 1e-6], [1.0, 0.0, 0.0, 1.0]]);
        assert!(a.same_as(&b));
        let c = periodic(vec![[-1.0, 0.0, 0.0, -1.0 + 1e-2], [1.0, 0.0, 0.0, 1.0]]);
        assert!(!a.same_as(&c));
        let one = periodic(vec![[1.0, 0.0, 0.0, 1.0]]);
        assert!(!a.same_as(&one), "another period");
    }

    #[test]
    fn aperiodic_sets_match_by_overlap_and_never_match_a_label() {
        let circle = |phase: f64, r: f64, n: usize| -> Vec<State> {
            (0..n)
                .map(|i| {
                    let a = phase + i as f64 * 2.399;
                    [r * a.cos(), r * a.sin(), 0.0, 0.0]
                })
                .collect()
        };
        let set = |points| Found {
            kind: AttractorKind::Chaotic,
            period: None,
            points,
            shooting_mu: None,
            why: None,
        };
        assert!(set(circle(0.0, 1.0, 128)).same_as(&set(circle(0.3, 1.0, 128))));
        assert!(!set(circle(0.0, 1.0, 128)).same_as(&set(circle(0.0, 2.0, 128))));
        let diverged = Found::label(AttractorKind::Diverged, "nan".into());
        assert!(diverged.same_as(&Found::label(AttractorKind::Diverged, "x".into())));
        assert!(!diverged.same_as(&Found::label(AttractorKind::Unresolved, "x".into())));
        assert!(!diverged.same_as(&set(circle(0.0, 1.0, 4))));
        assert!(hausdorff(&circle(0.0, 1.0, 64), &circle(0.0, 1.0, 64)) == 0.0);
        let h = hausdorff(&[[1.0, 0.0, 0.0, 0.0]], &[[1.5, 0.0, 0.0, 0.0]]);
        assert!((h - 0.5 / 2.5).abs() < 1e-15);
    }
}
