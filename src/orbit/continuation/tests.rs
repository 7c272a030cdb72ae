//! Tests of continuation: a branch through a fast-changing doubling, the family on one and two
//! threads (the same), no overlapping branches, every periodic window covered, the merging of
//! repeated events, the branch budget, the end of a cascade, seeds and the orbit distance.

use super::budget::{in_cascade_of, select_wave};
use super::events::merge_repeated_events;
use super::family::{Pending, SeedHalf, polish_seed, run_family_counting};
use super::overlap::orbit_distance;
use super::*;
use crate::model::{DIM, Params, Rotor, State};
use crate::orbit::OrbitSettings;
use crate::orbit::seeds::sweep_seeds;
use crate::orbit::shoot::{
    FixedPoint, find_orbit, max_norm_diff, newton_fixed_point, period_map, shorter_period,
};
use crate::simulate::CancelToken;

/// The period-2 orbit of the paper's down branch near ω = 3.229 changes fast with ω (its
/// multiplier goes from −0.70 to −1.06 between 3.226 and 3.230): ∂P²/∂ω by central
/// differences over ±1.5e-3 gave a tangent so wrong that the corrector converged at rate ½
/// and the branch ended at 3.22904, just short of its period doubling. With ∂P²/∂ω from the
/// variational equations it goes through.
#[test]
fn a_fast_changing_branch_is_continued_through_its_period_doubling() {
    let base = Params::PAPER;
    let os = OrbitSettings::default();
    let cancel = CancelToken::new();
    // A guess near the period-2 orbit there (from the down sweep), not a result.
    let guess = [-0.2165, -0.9758, 0.1455, -0.3102];
    let start = newton_fixed_point(&base.with_omega(3.2285), &guess, 2, &os, &cancel).unwrap();
    let cs = ContinuationSettings {
        from: 3.2285,
        to: 3.24,
        switch_branches: false,
        ..Default::default()
    };
    let (branch, bifs) =
        continue_branch(&base, &start, 3.24, &cs, &os, 0, &cancel, &mut |_| {}).unwrap();
    assert!(
        matches!(branch.end, BranchEnd::RangeEnd { .. }),
        "ended {:?}",
        branch.end
    );
    let pd: Vec<f64> = bifs
        .iter()
        .filter(|b| b.kind == BifurcationKind::PeriodDoubling)
        .map(|b| b.param)
        .collect();
    assert_eq!(pd.len(), 1, "{bifs:?}");
    // Where the multiplier passes −1 between the orbits solved at 3.229 and 3.2295.
    assert!(pd[0] > 3.229 && pd[0] < 3.2295, "{pd:?}");
    assert!(
        bifs.iter().all(|b| b.kind != BifurcationKind::Fold),
        "{bifs:?}"
    );
}

/// The paper's family over ω ∈ [4.5, 5] (the period-doubling cascade from period 1, where
/// the coarse sweep also finds period-2, period-4 and period-8 orbits that the cascade's
/// branches cover, and the period-1 orbit at 4.55 looks like period 2 to it), on `threads`
/// threads, with how many of its jobs ran ahead of their wave and were used.
fn cascade_family_counting(threads: usize) -> (Family, usize) {
    let cs = ContinuationSettings {
        from: 4.5,
        to: 5.0,
        max_period: 8,
        seed_steps: 11,
        ..Default::default()
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| {
            run_family_counting(
                &Params::PAPER,
                &Rotor::initial_state(),
                None,
                &cs,
                &OrbitSettings::default(),
                &[],
                &CancelToken::new(),
                &mut |_| {},
            )
            .unwrap()
        })
}

/// The family on one thread, and how many of its jobs ran ahead of their wave (none: on one
/// thread nothing runs ahead).
fn one_thread_family_counting() -> &'static (Family, usize) {
    static FAMILY: std::sync::OnceLock<(Family, usize)> = std::sync::OnceLock::new();
    FAMILY.get_or_init(|| cascade_family_counting(1))
}

fn one_thread_family() -> &'static Family {
    &one_thread_family_counting().0
}

/// The linear interpolation of `b`'s orbits at p, on every segment that contains p, with the
/// segment's variation (the largest change of a point along it).
fn interpolations(b: &Branch, p: f64) -> Vec<(Vec<State>, f64)> {
    b.points
        .windows(2)
        .filter(|w| (p - w[0].param) * (p - w[1].param) <= 0.0 && w[0].param != w[1].param)
        .map(|w| {
            let t = (p - w[0].param) / (w[1].param - w[0].param);
            let pairs = w[0].points.iter().zip(&w[1].points);
            let spread = pairs
                .clone()
                .fold(0.0f64, |m, (a, c)| m.max(max_norm_diff(a, c)));
            let orbit = pairs
                .map(|(a, c)| std::array::from_fn(|i| a[i] + t * (c[i] - a[i])))
                .collect();
            (orbit, spread)
        })
        .collect()
}

/// The family (branch order, points, located bifurcations: its whole JSON) does not depend on
/// the number of threads, whichever jobs ran ahead of their wave on two.
#[test]
fn the_family_is_the_same_on_one_and_two_threads() {
    let (one, ahead_on_one) = one_thread_family_counting();
    assert_eq!(
        *ahead_on_one, 0,
        "a job ran ahead of its wave on one thread"
    );
    let one = serde_json::to_string(one).unwrap();
    let (two, ahead) = cascade_family_counting(2);
    let two = serde_json::to_string(&two).unwrap();
    assert!(one == two, "the family depends on the number of threads");
    // Which jobs run ahead depends on timing (on two threads the idle one usually takes the
    // next seed or a cascade's orbit at once, and the wave after uses it): reported, not
    // asserted.
    eprintln!("{ahead} jobs ran ahead of their wave on two threads and were used");
}

#[test]
fn no_two_branches_of_the_family_overlap() {
    let fam = one_thread_family();
    assert!(fam.branches.len() >= 4, "{} branches", fam.branches.len());
    for (i, a) in fam.branches.iter().enumerate() {
        // Not a shorter-period branch traversed k/j times (the period-1 orbit as period 2).
        let last = match a.end {
            BranchEnd::ShorterPeriod { .. } => a.points.len() - 1,
            _ => a.points.len(),
        };
        for q in &a.points[1..last.max(1)] {
            let period = shorter_period(&q.points, 1e-6);
            assert!(
                period.is_none(),
                "branch {i} is period {period:?} at {}",
                q.param
            );
        }
        for (j, b) in fam.branches.iter().enumerate() {
            if i == j || a.period != b.period {
                continue;
            }
            // Interior points only: a branch may start on another (both halves of a seed)
            // and end where it joins one.
            let inner = &a.points[1..a.points.len().saturating_sub(1).max(1)];
            let shared = inner
                .iter()
                .filter(|q| {
                    interpolations(b, q.param)
                        .iter()
                        .any(|(o, _)| orbit_distance(o, &q.points, false) < 1e-4)
                })
                .count();
            assert_eq!(
                shared, 0,
                "{shared} points of branch {i} (period {}) lie on branch {j}",
                a.period
            );
        }
    }
}

#[test]
fn every_periodic_window_of_the_coarse_sweep_is_covered_by_a_branch_of_its_period() {
    let fam = one_thread_family();
    let cs = ContinuationSettings {
        from: 4.5,
        to: 5.0,
        max_period: 8,
        seed_steps: 11,
        ..Default::default()
    };
    let os = OrbitSettings::default();
    let cancel = CancelToken::new();
    let seeds = sweep_seeds(&Params::PAPER, &cs, &os, &cancel).unwrap();
    assert!(seeds.len() >= 10, "{seeds:?}");
    for (p, x, k) in seeds {
        let params = Params::PAPER.with_omega(p);
        let Ok(mut fp) = newton_fixed_point(&params, &x, k, &os, &cancel) else {
            continue;
        };
        if let Some(j) = shorter_period(&fp.points, 1e-3) {
            fp = newton_fixed_point(&params, &fp.points[0], j, &os, &cancel).unwrap();
        }
        let covered = fam
            .branches
            .iter()
            .filter(|b| b.period == fp.period)
            .any(|b| {
                b.points.iter().any(|q| {
                    (q.param - p).abs() < 1e-12
                        && orbit_distance(&q.points, &fp.points, false) < 1e-3
                }) || interpolations(b, p).iter().any(|(o, spread)| {
                    // Within the segment's own variation: a coarse segment where the orbit
                    // moves fast is only that close to its interpolation.
                    orbit_distance(o, &fp.points, false) < 1e-4 + spread
                })
            });
        assert!(
            covered,
            "the period-{} orbit at ω = {p} is on no branch",
            fp.period
        );
    }
}

fn event(kind: BifurcationKind, param: f64, segment: usize) -> Bifurcation {
    Bifurcation {
        kind,
        param,
        accuracy: 1e-9,
        period: 1,
        state: [0.0; DIM],
        multipliers: [[0.0; 2]; DIM],
        angle: None,
        branch: 0,
        detail: String::new(),
        monodromy: None,
        segment,
    }
}

#[test]
fn events_of_one_kind_closer_than_the_tolerance_are_one() {
    let mut bifs = vec![
        event(BifurcationKind::Fold, 4.0, 3),
        event(BifurcationKind::Fold, 4.0 + 5e-8, 4),
        event(BifurcationKind::PeriodDoubling, 4.0 + 2e-8, 4),
        event(BifurcationKind::Fold, 4.1, 9),
    ];
    merge_repeated_events(&mut bifs, 1e-7);
    let kept: Vec<_> = bifs.iter().map(|b| (b.kind, b.segment)).collect();
    assert_eq!(
        kept,
        [
            (BifurcationKind::Fold, 3),
            (BifurcationKind::PeriodDoubling, 4),
            (BifurcationKind::Fold, 9)
        ]
    );
}

fn pending(period: usize, root_period: usize, seed: SeedHalf) -> Pending {
    let fp = FixedPoint {
        params: Params::PAPER,
        period,
        points: vec![[0.0; DIM]; period],
        monodromy: [[0.0; DIM]; DIM],
        multipliers: [[0.0; 2]; DIM],
        min_r: 0.5,
        max_r: 0.5,
        contact_intervals: 0,
        iterations: 0,
        residual: 0.0,
    };
    Pending {
        start: fp,
        towards: 6.5,
        doubled: false,
        parent: None,
        seed,
        root_period,
        key: vec![period as u32, root_period as u32],
    }
}

#[test]
fn the_branch_budget_goes_to_the_period_1_cascade_then_seeds_then_their_cascades() {
    use SeedHalf::{First, No, Second};
    let queue = vec![
        pending(6, 3, No),
        pending(2, 2, First),
        pending(2, 2, Second),
        pending(8, 1, No),
        pending(3, 3, First),
        pending(3, 3, Second),
    ];
    let periods = |v: &[Pending]| v.iter().map(|p| p.start.period).collect::<Vec<_>>();
    // Room for three: the period-1 cascade's period-8 branch and one whole seed.
    let (wave, rest) = select_wave(queue, 3, false);
    assert_eq!(periods(&wave), [8, 2, 2]);
    assert_eq!(periods(&rest), [3, 3, 6]);
    // A seed's halves are never split, and deferred cascades wait.
    let (wave, rest) = select_wave(rest, 1, true);
    assert!(wave.is_empty());
    assert_eq!(periods(&rest), [3, 3, 6]);
    let (wave, rest) = select_wave(rest, 4, true);
    assert_eq!(periods(&wave), [3, 3]);
    assert_eq!(periods(&rest), [6]);
    let (wave, _) = select_wave(rest, 4, false);
    assert_eq!(periods(&wave), [6]);
}

#[test]
fn a_cascade_holds_the_period_and_its_doublings_only() {
    assert!(in_cascade_of(1, 1) && in_cascade_of(1, 16) && in_cascade_of(3, 12));
    assert!(in_cascade_of(2, 8) && !in_cascade_of(2, 6) && !in_cascade_of(1, 3));
    assert!(!in_cascade_of(4, 2) && !in_cascade_of(3, 9) && !in_cascade_of(0, 4));
}

/// A branch whose doubling leads beyond the longest period followed ends there, just past
/// it, saying so; with switching off the same branch is followed to the range end.
///
/// The doubling's ω = 4.5563251 (±1e-6) is a regression pin of this program's own value (the
/// period-1 branch of `Params::PAPER` from ω = 4.4 with the default `OrbitSettings` and
/// `ContinuationSettings`, located to `locate_tolerance` = 1e-7), not an independent truth.
/// Beside it, an independent check: Newton on P at fixed ω (not the continuation) 1e-5 either
/// side of the located value finds multipliers on either side of −1 from their monodromies.
#[test]
fn a_branch_of_the_longest_period_ends_at_its_doubling() {
    let base = Params::PAPER;
    let os = OrbitSettings::default();
    let cancel = CancelToken::new();
    let start = find_orbit(
        &base.with_omega(4.4),
        &Rotor::initial_state(),
        Some(1),
        300,
        &os,
        &cancel,
    )
    .unwrap();
    let cs = ContinuationSettings {
        from: 4.4,
        to: 4.7,
        max_period: 1,
        ..Default::default()
    };
    let (branch, bifs) =
        continue_branch(&base, &start, 4.7, &cs, &os, 0, &cancel, &mut |_| {}).unwrap();
    let BranchEnd::CascadeEnd { param, period } = branch.end else {
        panic!("{}", branch.end);
    };
    assert_eq!(period, 2);
    assert!((param - 4.5563251).abs() < 1e-6, "{param}");
    let pd = bifs
        .iter()
        .find(|b| b.kind == BifurcationKind::PeriodDoubling)
        .unwrap();
    assert_eq!(pd.param, param);
    let real_nearest_minus_one = |omega: f64| {
        let fp = newton_fixed_point(&base.with_omega(omega), &pd.state, 1, &os, &cancel).unwrap();
        let m = period_map(&fp.params, &fp.state(), 1, true, &os, &cancel)
            .unwrap()
            .monodromy
            .unwrap();
        crate::orbit::shoot::floquet_multipliers(&m)
            .iter()
            .filter(|m| m[1].abs() < 1e-8)
            .map(|m| m[0])
            .min_by(|x, y| (x + 1.0).abs().total_cmp(&(y + 1.0).abs()))
            .unwrap()
    };
    let (below, above) = (
        real_nearest_minus_one(param - 1e-5),
        real_nearest_minus_one(param + 1e-5),
    );
    assert!(
        (below + 1.0) * (above + 1.0) < 0.0,
        "no multiplier through −1 within 1e-5 of {param}: {below} and {above}"
    );
    assert!(
        bifs.iter()
            .any(|b| b.kind == BifurcationKind::PeriodDoubling)
    );
    let last = branch.points.last().unwrap().param;
    assert!(
        last > param && last < 4.6,
        "ends just past the doubling: {last}"
    );
    let whole = ContinuationSettings {
        switch_branches: false,
        ..cs
    };
    let (branch, _) =
        continue_branch(&base, &start, 4.7, &whole, &os, 0, &cancel, &mut |_| {}).unwrap();
    assert_eq!(branch.end.reason(), "range-end", "{}", branch.end);
}

/// The period-2 orbit at ω = 6 (a seed of the paper's family) has one stroboscopic point in
/// contact and one well inside the clearance; from either, the seed is the orbit through the
/// inner one.
#[test]
fn a_seed_is_the_orbit_through_its_point_nearest_the_centre() {
    let base = Params::PAPER;
    let os = OrbitSettings::default();
    let cancel = CancelToken::new();
    let params = base.with_omega(6.0);
    let fp = find_orbit(&params, &Rotor::initial_state(), Some(2), 300, &os, &cancel).unwrap();
    let r = |s: &State| s[0].hypot(s[1]);
    let (inner, outer) = if r(&fp.points[0]) < r(&fp.points[1]) {
        (fp.points[0], fp.points[1])
    } else {
        (fp.points[1], fp.points[0])
    };
    assert!(r(&outer) > 1.0 && r(&inner) < 0.5, "{inner:?} {outer:?}");
    let cs = ContinuationSettings::default();
    for start in [inner, outer] {
        let seed = (0, 6.0, start, 2);
        let polished = polish_seed(&base, &cs, &seed, &os, &cancel).unwrap();
        assert_eq!(polished.period, 2);
        assert!(
            max_norm_diff(&polished.points[0], &inner) < 1e-7,
            "{polished:?}"
        );
    }
}

#[test]
fn orbits_are_compared_up_to_a_cyclic_shift() {
    let a = [
        [1.0, 0.0, 0.0, 0.0],
        [2.0, 0.0, 0.0, 0.0],
        [3.0, 0.0, 0.0, 0.0],
    ];
    let b = [a[1], a[2], a[0]];
    assert_eq!(orbit_distance(&a, &b, false), 0.0);
    assert_eq!(orbit_distance(&a, &a, true), 2.0);
    let twice = [a[0], a[1], a[0], a[1]];
    assert_eq!(shorter_period(&twice, 1e-12), Some(2));
    assert_eq!(shorter_period(&a, 1e-12), None);
}
