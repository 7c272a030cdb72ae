//! Why a branch ended, in terms of the dynamics, where the corrector gave up: what the orbit did
//! between the last accepted point u and the last predictor tried beyond it, u + Δs·τ (a step of
//! at most a few `ds_min`). One integration of P^k with its monodromy at that predictor
//! ([`probe_beyond`]) is compared with the last point ([`classify`]):
//!
//! * grazing: max r − 1 changes sign between the two, or |max r − 1| < [`GRAZE`] at the last
//!   point (the orbit starts or stops touching the stator); likewise min r − 1 (permanent
//!   contact lifts off);
//! * contact-count change: the number of contact intervals per orbit differs;
//! * fold: a real multiplier of the last point within [`FOLD`] of +1 (det(DP^k − I) → 0: the
//!   orbit meets another and both vanish);
//! * non-smooth boundary: the monodromy jumps, ‖DP^k(beyond) − DP^k(u)‖ > [`KINK`]·max(1,
//!   ‖DP^k(u)‖) (max norms) over a step on which a smooth map changes by O(Δs), or the last step
//!   was refused because the tangent turned by more than ~37° at the smallest step (a corner);
//!
//! in that order (a grazing or a contact change is itself non-smooth, and is the more specific
//! name). Where none of these is seen the branch keeps [`BranchEnd::NewtonFailed`].

use super::branch::BranchEnd;
use super::corrector::{Ctx, Solved, U};
use crate::model::{DIM, State};
use crate::orbit::shoot::Matrix;

/// A max r or min r within this of 1 at the last point is a grazing.
pub(super) const GRAZE: f64 = 1e-3;
/// A real multiplier within this of +1 at the last point is a fold.
pub(super) const FOLD: f64 = 0.05;
/// A relative jump of the monodromy larger than this over the last step is a kink of the map.
pub(super) const KINK: f64 = 0.05;

/// What an orbit looks like on one side of the end: its extremes of r, its contact intervals
/// and (when integrated) its monodromy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Side {
    pub(super) max_r: f64,
    pub(super) min_r: f64,
    pub(super) contacts: usize,
    pub(super) monodromy: Option<Matrix>,
}

/// What the corrector saw where it gave up: the last accepted point (`at`, with its
/// multipliers (re, im)), the map at the last predictor beyond it (`beyond`, `None` where it
/// could not be integrated), and whether the last step was refused for turning the tangent.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Evidence {
    pub(super) at: Side,
    pub(super) multipliers: [[f64; 2]; DIM],
    pub(super) beyond: Option<Side>,
    pub(super) turned: bool,
}

/// The cause [`classify`] names, with a human-readable detail.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Cause {
    Grazing(String),
    ContactChange(String),
    Fold(String),
    NonSmooth(String),
    Unknown,
}

/// The cause of the end from the evidence (the rules of the module documentation).
pub(super) fn classify(e: &Evidence) -> Cause {
    let at = &e.at;
    let crosses = |a: f64, b: Option<f64>| b.is_some_and(|b| (a - 1.0) * (b - 1.0) <= 0.0);
    let beyond_max = e.beyond.map(|b| b.max_r);
    let beyond_min = e.beyond.map(|b| b.min_r);
    if crosses(at.max_r, beyond_max) || (at.max_r - 1.0).abs() < GRAZE {
        return Cause::Grazing(format!(
            "max r = {:.6}{}: the orbit {} the stator",
            at.max_r,
            beyond_max.map_or(String::new(), |b| format!(" → {b:.6}")),
            match beyond_max {
                Some(b) if at.max_r > 1.0 && b <= 1.0 => "stops touching",
                Some(b) if at.max_r <= 1.0 && b > 1.0 => "starts touching",
                _ => "just touches",
            }
        ));
    }
    if crosses(at.min_r, beyond_min) || (at.min_r - 1.0).abs() < GRAZE {
        return Cause::Grazing(format!(
            "min r = {:.6}{}: {}",
            at.min_r,
            beyond_min.map_or(String::new(), |b| format!(" → {b:.6}")),
            match beyond_min {
                Some(b) if at.min_r > 1.0 && b <= 1.0 => "permanent contact lifts off",
                Some(b) if at.min_r <= 1.0 && b > 1.0 => "the contact becomes permanent",
                _ => "the orbit is at the edge of permanent contact",
            }
        ));
    }
    if let Some(b) = e.beyond
        && b.contacts != at.contacts
    {
        return Cause::ContactChange(format!(
            "contact intervals per orbit {} → {}",
            at.contacts, b.contacts
        ));
    }
    if let Some(m) = e
        .multipliers
        .iter()
        .filter(|m| m[1].abs() <= 1e-9 * (1.0 + m[0].abs()))
        .map(|m| m[0])
        .find(|re| (re - 1.0).abs() < FOLD)
    {
        return Cause::Fold(format!("a real multiplier μ = {m:.4} at +1"));
    }
    if let (Some(ma), Some(mb)) = (at.monodromy, e.beyond.and_then(|b| b.monodromy)) {
        let norm = |m: &Matrix| m.iter().flatten().fold(0.0f64, |s, v| s.max(v.abs()));
        let diff: Matrix = std::array::from_fn(|i| std::array::from_fn(|j| mb[i][j] - ma[i][j]));
        let jump = norm(&diff) / norm(&ma).max(1.0);
        if jump > KINK {
            return Cause::NonSmooth(format!(
                "the monodromy jumps by {:.0} % over the last step: a kink of the map",
                100.0 * jump
            ));
        }
    }
    if e.turned {
        return Cause::NonSmooth(
            "the tangent turns by more than 37° at the smallest step: a corner of the branch"
                .into(),
        );
    }
    Cause::Unknown
}

/// The last accepted point as a [`Side`].
pub(super) fn side_of(s: &Solved) -> Side {
    Side {
        max_r: s.fp.max_r,
        min_r: s.fp.min_r,
        contacts: s.fp.contact_intervals,
        monodromy: Some(s.fp.monodromy).filter(|m| m.iter().flatten().all(|v| v.is_finite())),
    }
}

/// P^k with its monodromy at the predictor `pred` (`None` where it cannot be integrated).
pub(super) fn probe_beyond(ctx: &Ctx, pred: &U) -> Option<Side> {
    let x: State = std::array::from_fn(|i| pred[i]);
    let (map, _) = ctx.map_with_dpdq(&x, pred[4]).ok()?;
    Some(Side {
        max_r: map.max_r,
        min_r: map.min_r,
        contacts: map.contact_intervals,
        monodromy: map.monodromy,
    })
}

/// The end of a branch whose corrector gave up at `param` (after the last accepted point
/// `cur`, the last predictor tried being `pred`, refused for turning with `turned`): the cause
/// [`classify`] finds, else `fallback`.
pub(super) fn diagnose(
    ctx: &Ctx,
    cur: &Solved,
    pred: Option<&U>,
    turned: bool,
    param: f64,
    fallback: BranchEnd,
) -> BranchEnd {
    let evidence = Evidence {
        at: side_of(cur),
        multipliers: cur.fp.multipliers,
        beyond: pred.and_then(|p| probe_beyond(ctx, p)),
        turned,
    };
    named(classify(&evidence), param, fallback)
}

/// The branch end of a cause at `param` (`fallback` for [`Cause::Unknown`]).
pub(super) fn named(cause: Cause, param: f64, fallback: BranchEnd) -> BranchEnd {
    match cause {
        Cause::Grazing(detail) => BranchEnd::Grazing { param, detail },
        Cause::ContactChange(detail) => BranchEnd::ContactChange { param, detail },
        Cause::Fold(detail) => BranchEnd::Fold { param, detail },
        Cause::NonSmooth(detail) => BranchEnd::NonSmooth { param, detail },
        Cause::Unknown => fallback,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const I: Matrix = [
        [0.5, 0.0, 0.0, 0.0],
        [0.0, 0.4, 0.0, 0.0],
        [0.0, 0.0, 0.3, 0.0],
        [0.0, 0.0, 0.0, 0.2],
    ];

    fn side(max_r: f64, min_r: f64, contacts: usize, m: Matrix) -> Side {
        Side {
            max_r,
            min_r,
            contacts,
            monodromy: Some(m),
        }
    }

    /// A smooth, hyperbolic, impacting orbit on both sides: multipliers 0.5, 0.4, 0.3, 0.2.
    fn smooth() -> Evidence {
        Evidence {
            at: side(1.02, 0.9, 2, I),
            multipliers: [[0.5, 0.0], [0.4, 0.0], [0.3, 0.0], [0.2, 0.0]],
            beyond: Some(side(1.02, 0.9, 2, I)),
            turned: false,
        }
    }

    #[test]
    fn a_smooth_hyperbolic_orbit_has_no_cause() {
        assert_eq!(classify(&smooth()), Cause::Unknown);
    }

    #[test]
    fn max_r_through_one_is_grazing() {
        let mut e = smooth();
        e.beyond = Some(side(0.9999, 0.9, 0, I));
        assert!(matches!(classify(&e), Cause::Grazing(d) if d.contains("stops touching")));
        e.at.max_r = 0.998;
        e.beyond = Some(side(1.0001, 0.9, 1, I));
        assert!(matches!(classify(&e), Cause::Grazing(d) if d.contains("starts touching")));
        // At the last point itself (the predictor could not be integrated).
        let mut e = smooth();
        e.at.max_r = 1.0004;
        e.beyond = None;
        assert!(matches!(classify(&e), Cause::Grazing(_)));
    }

    #[test]
    fn min_r_at_one_is_permanent_contact_lifting_off() {
        // The paper's period-1 branch from ω = 2 ends at 2.9888 with min r = 0.99997.
        let mut e = smooth();
        e.at = side(1.002, 0.99997, 1, I);
        e.beyond = Some(side(1.002, 0.99990, 1, I));
        assert!(matches!(classify(&e), Cause::Grazing(d) if d.contains("edge of permanent")));
        e.at.min_r = 1.0001;
        assert!(matches!(classify(&e), Cause::Grazing(d) if d.contains("lifts off")));
    }

    #[test]
    fn a_different_contact_count_beyond_is_a_contact_change() {
        let mut e = smooth();
        e.beyond = Some(side(1.02, 0.9, 3, I));
        assert_eq!(
            classify(&e),
            Cause::ContactChange("contact intervals per orbit 2 → 3".into())
        );
    }

    #[test]
    fn a_real_multiplier_at_plus_one_is_a_fold_and_a_complex_pair_is_not() {
        let mut e = smooth();
        e.multipliers[0] = [0.98, 0.0];
        assert!(matches!(classify(&e), Cause::Fold(_)));
        let mut e = smooth();
        e.multipliers[0] = [0.98, 0.2];
        e.multipliers[1] = [0.98, -0.2];
        assert_eq!(classify(&e), Cause::Unknown);
        // A flip (μ → −1) is no fold.
        let mut e = smooth();
        e.multipliers[0] = [-0.99, 0.0];
        assert_eq!(classify(&e), Cause::Unknown);
    }

    #[test]
    fn a_jump_of_the_monodromy_or_a_turned_tangent_is_a_non_smooth_boundary() {
        let mut e = smooth();
        let mut m = I;
        m[0][1] = 0.2; // 0.2 / max(1, 0.5) = 20 % > 5 %
        e.beyond = Some(side(1.02, 0.9, 2, m));
        assert!(matches!(classify(&e), Cause::NonSmooth(d) if d.contains("20 %")));
        // A small change is smooth.
        m[0][1] = 0.01;
        e.beyond = Some(side(1.02, 0.9, 2, m));
        assert_eq!(classify(&e), Cause::Unknown);
        let mut e = smooth();
        e.turned = true;
        assert!(matches!(classify(&e), Cause::NonSmooth(d) if d.contains("tangent")));
    }

    #[test]
    fn grazing_comes_before_the_contact_count_it_changes() {
        let mut e = smooth();
        e.beyond = Some(side(0.99, 0.9, 0, I));
        assert!(matches!(classify(&e), Cause::Grazing(_)));
    }

    #[test]
    fn an_unknown_cause_keeps_the_fallback() {
        let fallback = BranchEnd::NewtonFailed {
            param: 1.0,
            detail: "x".into(),
        };
        assert_eq!(named(Cause::Unknown, 1.0, fallback.clone()), fallback);
        assert_eq!(
            named(Cause::Fold("f".into()), 2.0, fallback).reason(),
            "fold"
        );
    }
}
