//! The class of a motion in words, as the explorer says it: the atlas's class ([`classify`])
//! with the section's own word where the class is only "aperiodic" (unknown, or converging
//! slowly to period-k).

use crate::analysis::atlas::{CellClass, classify};
use crate::analysis::poincare::{Periodicity, SectionShape};

/// The class of the motion as the explorer says it: "period-k", "quasi-periodic" (not periodic,
/// λ ≈ 0, or K small while λ is not known, and the section on invariant closed curves),
/// "chaotic" (λ > 0, or K ≈ 1), "converging slowly to period-k" (the section's |P_{n+k} − P_n|
/// decays geometrically), else "not periodic" (the rules of [`classify`], shared with the chaos
/// atlas; `shape` is `None` while the section's points are not known).
pub fn motion(
    p: Periodicity,
    shape: Option<SectionShape>,
    lambda: Option<f64>,
    k: Option<f64>,
) -> String {
    match classify(p, shape, lambda, k) {
        CellClass::Periodic(k) => format!("period-{k}"),
        CellClass::QuasiPeriodic => "quasi-periodic".into(),
        CellClass::Chaotic => "chaotic".into(),
        _ => match (p, shape) {
            (Periodicity::Unknown, _) => "unknown".into(),
            (_, Some(converging @ SectionShape::Converging(_))) => converging.to_string(),
            _ => "not periodic".into(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_class_tells_periodic_quasi_periodic_and_chaotic_apart() {
        let np = Periodicity::NotPeriodic;
        let torus = Some(SectionShape::InvariantCurve(1));
        assert_eq!(
            motion(Periodicity::Period(2), torus, Some(0.3), Some(1.0)),
            "period-2"
        );
        assert_eq!(motion(np, torus, Some(0.45), Some(0.99)), "chaotic");
        assert_eq!(motion(np, torus, Some(0.001), Some(0.02)), "quasi-periodic");
        // λ ≈ 0 is no torus by itself.
        assert_eq!(motion(np, None, Some(0.001), Some(0.02)), "not periodic");
        assert_eq!(
            motion(np, Some(SectionShape::Converging(2)), Some(-0.001), None),
            "converging slowly to period-2"
        );
        assert_eq!(
            motion(np, None, None, Some(0.97)),
            "chaotic",
            "K alone while λ is computing"
        );
        assert_eq!(motion(np, torus, None, None), "not periodic");
        assert_eq!(motion(np, torus, Some(-0.2), None), "not periodic");
        assert_eq!(motion(Periodicity::Unknown, None, None, None), "unknown");
    }
}
