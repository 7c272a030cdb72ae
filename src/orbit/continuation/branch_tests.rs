//! Tests of the queries on a family: the orbit nearest a parameter value and a state, and the
//! bifurcations at and next to a parameter value (the explorer's cursor and its `n` / `N`).

use super::*;

fn point(param: f64, r: &[f64], stable: bool) -> BranchPoint {
    let points: Vec<State> = r.iter().map(|&r| [r, 0.0, 0.0, 0.0]).collect();
    let mu = if stable { 0.5 } else { 1.5 };
    BranchPoint {
        param,
        state: points[0],
        r: r[0],
        points,
        stable,
        multipliers: [[-mu, 0.0], [0.2, 0.1], [0.2, -0.1], [0.1, 0.0]],
        mu_max: mu,
        min_r: 0.5,
        max_r: 1.1,
        contact_intervals: 1,
    }
}

fn bifurcation(kind: BifurcationKind, param: f64, branch: usize) -> Bifurcation {
    Bifurcation {
        kind,
        param,
        accuracy: 1e-7,
        period: 1,
        state: [0.5, 0.0, 0.0, 0.0],
        multipliers: [[-1.0, 0.0], [0.2, 0.1], [0.2, -0.1], [0.1, 0.0]],
        angle: None,
        branch,
        detail: String::new(),
        monodromy: None,
        segment: 0,
    }
}

/// A period-1 branch at r = 0.5 over ω ∈ [2, 6], stable up to ω = 4 and unstable beyond, and the
/// period-2 branch from the doubling at ω = 4 with its points at r = 0.5 ± (ω − 4)/5 (the
/// explorer's test family), with a doubling at 4, a grazing at 5, a contact change at 4.5 and
/// a fold at 5 + 1e-7.
fn family() -> Family {
    let p1 = Branch {
        param: Param::Omega,
        period: 1,
        points: (0..=40)
            .map(|i| {
                let w = 2.0 + 0.1 * f64::from(i);
                point(w, &[0.5], w <= 4.0 + 1e-9)
            })
            .collect(),
        end: BranchEnd::RangeEnd { param: 6.0 },
        parent: None,
    };
    let p2 = Branch {
        param: Param::Omega,
        period: 2,
        points: (0..=20)
            .map(|i| {
                let w = 4.0 + 0.1 * f64::from(i);
                let d = (w - 4.0) / 5.0;
                point(w, &[0.5 + d, 0.5 - d], true)
            })
            .collect(),
        end: BranchEnd::RangeEnd { param: 6.0 },
        parent: Some(0),
    };
    Family {
        branches: vec![p1, p2],
        bifurcations: vec![
            bifurcation(BifurcationKind::PeriodDoubling, 4.0, 0),
            bifurcation(BifurcationKind::ContactChange, 4.5, 0),
            bifurcation(BifurcationKind::Grazing, 5.0, 0),
            bifurcation(BifurcationKind::Fold, 5.0 + 1e-7, 1),
        ],
        dropped: Vec::new(),
    }
}

#[test]
fn the_point_nearest_the_cursor_is_the_one_nearest_the_sweep_state() {
    let f = family();
    // Past the doubling: the stable period-2 orbit without a state, the unstable period-1
    // when the state sits on it.
    let (b, p) = f.nearest_point(5.0, None).unwrap();
    assert_eq!((b.period, p.stable), (2, true));
    let (b, p) = f.nearest_point(5.0, Some(&[0.5, 0.0, 0.0, 0.0])).unwrap();
    assert_eq!((b.period, p.stable), (1, false));
    let (b, _) = f.nearest_point(5.0, Some(&[0.3, 0.0, 0.0, 0.0])).unwrap();
    assert_eq!(b.period, 2);
    // The point nearest in the parameter, on a branch that reaches the cursor only.
    assert!((f.nearest_point(3.04, None).unwrap().1.param - 3.0).abs() < 1e-9);
    assert_eq!(f.nearest_point(3.04, None).unwrap().0.period, 1);
    assert!(f.nearest_point(7.0, None).is_none());
    assert!(f.nearest_point(6.0 + 1e-10, None).is_some());
    assert!(Family::default().nearest_point(5.0, None).is_none());
}

#[test]
fn the_next_bifurcation_is_strictly_beyond_and_marked() {
    let f = family();
    let next = |from: f64, forward: bool, range: (f64, f64)| {
        f.next_bifurcation(from, forward, range, 1e-9)
            .map(|b| (b.kind, b.param))
    };
    let full = (2.0, 6.0);
    assert_eq!(
        next(3.0, true, full),
        Some((BifurcationKind::PeriodDoubling, 4.0))
    );
    // The contact change at 4.5 is not marked: the grazing at 5 is next.
    assert_eq!(next(4.0, true, full), Some((BifurcationKind::Grazing, 5.0)));
    assert_eq!(
        next(5.0, true, full),
        Some((BifurcationKind::Fold, 5.0 + 1e-7))
    );
    assert_eq!(next(5.0 + 1e-7, true, full), None);
    assert_eq!(
        next(5.0, false, full),
        Some((BifurcationKind::PeriodDoubling, 4.0))
    );
    assert_eq!(next(4.0, false, full), None);
    assert_eq!(next(4.0, true, (2.0, 4.5)), None);
    // Within `eps` of the cursor is not beyond it.
    assert_eq!(
        f.next_bifurcation(4.0, true, full, 1e-6).map(|b| b.kind),
        Some(BifurcationKind::Grazing)
    );
    assert_eq!(
        f.next_bifurcation(4.9999995, true, full, 1e-6)
            .map(|b| b.param),
        None
    );
}

#[test]
fn the_bifurcations_at_a_parameter_are_the_marked_ones_within_the_tolerance() {
    let f = family();
    let at = |p: f64, tol: f64| {
        f.bifurcations_at(p, tol)
            .map(|b| b.kind)
            .collect::<Vec<_>>()
    };
    assert_eq!(at(4.0, 1e-9), [BifurcationKind::PeriodDoubling]);
    assert!(at(4.5, 1e-9).is_empty(), "contact changes are not marked");
    assert_eq!(at(5.0, 1e-9), [BifurcationKind::Grazing]);
    assert_eq!(
        at(5.0, 1e-6),
        [BifurcationKind::Grazing, BifurcationKind::Fold]
    );
    assert!(at(3.0, 1e-6).is_empty());
}
