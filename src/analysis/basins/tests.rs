//! Checks of the basin machinery against independent truths: the linear rotor's steady state
//! and Floquet multipliers, the orbit solver, the sweeps, and a finer grid.

use std::sync::{Mutex, OnceLock};

use super::*;
use crate::analysis::sweep::{Sweep, SweepSettings};
use crate::model::{Params, State};
use crate::orbit::{OrbitSettings, find_orbit};
use crate::simulate::{CancelToken, IntegratorSettings};

fn problem(omega: f64, slice: Slice) -> BasinProblem {
    BasinProblem {
        params: Params::PAPER.with_omega(omega),
        integrator: IntegratorSettings::default(),
        settings: BasinSettings::default(),
        slice,
    }
}

fn square(from: f64, to: f64, n: usize) -> Slice {
    let axis = |coord| SliceAxis {
        coord,
        from,
        to,
        count: n,
    };
    Slice {
        x: axis(Coord::X),
        y: axis(Coord::Y),
        at: [0.0; 4],
    }
}

fn rows_of(p: &BasinProblem, threads: usize) -> Vec<BasinRow> {
    let cancel = CancelToken::new();
    let seeds = p.seeds(&cancel).unwrap();
    let rows = Mutex::new(Vec::new());
    let all: Vec<usize> = (0..p.slice.y.count).collect();
    p.run_rows(&all, &seeds, threads, &cancel, &|r| {
        rows.lock().unwrap().push(r)
    })
    .unwrap();
    let mut rows = rows.into_inner().unwrap();
    rows.sort_by_key(|r| r.row);
    rows
}

fn map_of(p: &BasinProblem) -> BasinMap {
    let rows = rows_of(p, 0);
    let refs: Vec<&BasinRow> = rows.iter().collect();
    assemble(p, &refs, &CancelToken::new()).unwrap()
}

/// The linear rotor (no contact: u = 0.01, g′ = 0 keep r ≈ 0.012): the steady state at phase
/// 0 is z = A − 0, ż = iωA with A = uω²/(1 − ω² + 2iζω), z = x + iy.
fn linear(zeta: f64) -> (Params, State) {
    let p = Params {
        u: 0.01,
        g: 0.0,
        zeta,
        omega: 2.5,
        ..Params::PAPER
    };
    let w = p.omega;
    let (dr, di) = (1.0 - w * w, 2.0 * zeta * w);
    let f = p.u * w * w / (dr * dr + di * di);
    let (ar, ai) = (f * dr, -f * di);
    (p, [ar, ai, -w * ai, w * ar])
}

#[test]
fn the_linear_rotor_has_one_attractor_its_steady_state() {
    let (params, steady) = linear(0.6);
    let p = BasinProblem {
        params,
        ..problem(2.5, square(-0.5, 0.5, 7))
    };
    let map = map_of(&p);
    assert_eq!(map.attractors.len(), 1, "{:?}", map.attractors);
    let a = &map.attractors[0];
    assert_eq!(
        (a.kind, a.period, a.fraction),
        (AttractorKind::Periodic, Some(1), 1.0)
    );
    assert!(
        attractor::distance(&a.points[0], &steady) < 1e-8,
        "{:?} vs {steady:?}",
        a.points[0]
    );
    // Its multipliers: the damped oscillator's e^{(−ζ ± i√(1−ζ²))T}, twice (x and y).
    let t = params.period();
    let modulus = (-0.6 * t).exp();
    for m in a.multipliers.as_ref().unwrap() {
        assert!(
            (m[0].hypot(m[1]) - modulus).abs() < 1e-7,
            "{m:?} vs |μ| = {modulus}"
        );
    }
    assert_eq!(map.entropy.s_b, 0.0);
    assert_eq!(a.regime.as_deref(), Some("no-contact"));
}

/// ζ = 0.001: |μ| = e^{−ζT} = 0.9975, so a transient from 0.3 away needs ~5 000 periods to
/// repeat to 1e-6 — beyond the budget. The stationary record is decided by shooting: period 1,
/// slowly converging, with the analytic modulus.
#[test]
fn a_slowly_converging_orbit_is_decided_by_shooting_with_its_multipliers() {
    let (params, steady) = linear(0.001);
    let settings = BasinSettings::default();
    let mut mapper = Mapper::new(&params, &IntegratorSettings::default(), &settings);
    let o = mapper
        .map(&[0.3, 0.0, 0.0, 0.0], &CancelToken::new())
        .unwrap();
    assert!(o.periods < settings.max_periods, "{o:?}");
    let found = &mapper.table()[o.attractor].found;
    assert_eq!(
        (found.kind, found.period),
        (AttractorKind::Periodic, Some(1))
    );
    let mu = found.shooting_mu.expect("decided by shooting");
    let expected = (-0.001 * params.period()).exp();
    assert!((mu - expected).abs() < 1e-6, "|μ| {mu} vs {expected}");
    assert!(attractor::distance(&found.points[0], &steady) < 1e-7);
    let a = describe(
        &params,
        &IntegratorSettings::default(),
        found,
        0,
        &CancelToken::new(),
    )
    .unwrap();
    assert!(
        a.slowly_converging && a.label.starts_with("period-1 (slowly converging)"),
        "{}",
        a.label
    );
}

#[test]
fn failures_are_labels_of_their_own() {
    let params = Params::PAPER.with_omega(2.5);
    let tight = BasinSettings {
        max_periods: 20,
        ..BasinSettings::default()
    };
    let cancel = CancelToken::new();
    let mut mapper = Mapper::new(&params, &IntegratorSettings::default(), &tight);
    let far = mapper.map(&[2e6, 0.0, 0.0, 0.0], &cancel).unwrap();
    let slow = mapper.map(&[1.3, 1.3, 0.0, 0.0], &cancel).unwrap();
    let kinds: Vec<AttractorKind> = mapper.table().iter().map(|k| k.found.kind).collect();
    assert_eq!(kinds[far.attractor], AttractorKind::Diverged);
    assert_eq!(kinds[slow.attractor], AttractorKind::Unresolved);
    assert_ne!(far.attractor, slow.attractor);
}

#[test]
fn the_map_does_not_depend_on_the_threads_and_rows_stand_alone() {
    let p = problem(3.35, square(-1.3, 1.3, 9));
    let one = rows_of(&p, 1);
    let two = rows_of(&p, 2);
    assert_eq!(one, two);
    let seeds = p.seeds(&CancelToken::new()).unwrap();
    assert_eq!(p.row(4, &seeds, &CancelToken::new()).unwrap(), one[4]);
}

/// ω = 2.5 on x, y ∈ [−1, 1]: one attractor, the period-1 orbit that `orbit --floquet` finds
/// from rest, with its multipliers.
#[test]
fn at_2_5_one_attractor_is_the_orbit_from_rest_with_its_multipliers() {
    let p = problem(2.5, square(-1.0, 1.0, 11));
    let map = map_of(&p);
    assert_eq!(map.attractors.len(), 1, "{:?}", map.attractors);
    let a = &map.attractors[0];
    assert_eq!(
        (a.kind, a.period, a.fraction),
        (AttractorKind::Periodic, Some(1), 1.0)
    );
    let fp = find_orbit(
        &p.params,
        &[0.0; 4],
        None,
        2000,
        &OrbitSettings::default(),
        &CancelToken::new(),
    )
    .unwrap();
    assert!(attractor::distance(&fp.points[0], &a.points[0]) < 1e-7);
    for (m, n) in fp.multipliers.iter().zip(a.multipliers.as_ref().unwrap()) {
        assert!(
            (m[0] - n[0]).abs() < 1e-6 && (m[1] - n[1]).abs() < 1e-6,
            "{m:?} {n:?}"
        );
    }
}

/// The default window at ω = 2.5: the corners (r ≥ 1.6) go to the dry-whip runaway far inside
/// the stator (r ≈ 1 772, backward whirl), found and kept as an attractor of its own.
#[test]
fn at_2_5_the_dry_whip_runaway_is_an_attractor_of_its_own() {
    let p = problem(2.5, square(-1.3, 1.3, 13));
    let map = map_of(&p);
    let whip: Vec<&Attractor> = map
        .attractors
        .iter()
        .filter(|a| a.r_min.is_some_and(|r| r > 100.0))
        .collect();
    assert_eq!(whip.len(), 1, "{:?}", map.attractors);
    let w = whip[0];
    assert!(w.kind.has_points() && w.fraction > 0.0);
    assert_eq!(w.regime.as_deref(), Some("full-annular-rub"));
    assert_eq!(w.whirl.as_deref(), Some("backward"));
    assert!(w.label.starts_with("dry whip"), "{}", w.label);
    assert!((w.r_min.unwrap() - 1772.0).abs() < 5.0);
    // The corner cell (1.3, 1.3) is the runaway's; the centre the period-1 orbit's.
    let n = p.slice.x.count;
    assert_eq!(map.labels[n * n - 1], w.id);
    assert_ne!(map.labels[(n / 2) * n + n / 2], w.id);
}

/// The paper's sweeps at ω = 3.35, where they differ, and the 101 × 101 map there (shared by
/// two tests: a few seconds).
type SweptMap = (BasinProblem, BasinMap, Vec<(String, State)>);

fn at_3_35() -> &'static SweptMap {
    static CELL: OnceLock<SweptMap> = OnceLock::new();
    CELL.get_or_init(|| {
        let p = problem(3.35, Slice::default());
        let sweep = Sweep {
            params: Params::PAPER,
            integrator: IntegratorSettings::default(),
            settings: SweepSettings::default(),
        };
        let states = fractions::sweep_states(&sweep, &CancelToken::new(), &|| {}).unwrap();
        let w = (0..sweep.settings.steps)
            .find(|&i| (sweep.settings.omega_at(i) - 3.35).abs() < 1e-9)
            .expect("3.35 on the paper's grid");
        (p.clone(), map_of(&p), states[w].clone())
    })
}

/// Each sweep's state at 3.35, followed by a mapper that knows the map's attractors, ends on
/// one of the map's attractors (one each: the up sweep's chaotic set, the down sweep's period-1
/// orbit), and both have a basin on the slice.
#[test]
fn at_3_35_the_map_holds_both_sweeps_attractors() {
    let (p, map, states) = at_3_35();
    let cancel = CancelToken::new();
    let mut ids = Vec::new();
    for (name, state) in states {
        let mut mapper = Mapper::new(&p.params, &p.integrator, &p.settings);
        let o = mapper.map(state, &cancel).unwrap();
        let found = &mapper.table()[o.attractor].found;
        let on: Vec<&Attractor> = map
            .attractors
            .iter()
            .filter(|a| {
                let f = Found {
                    kind: if a.kind.is_aperiodic() {
                        AttractorKind::Aperiodic
                    } else {
                        a.kind
                    },
                    period: a.period,
                    points: a.points.clone(),
                    shooting_mu: None,
                    why: None,
                };
                f.same_as(found)
            })
            .collect();
        assert_eq!(on.len(), 1, "{name}: {found:?} in {:?}", map.attractors);
        assert!(on[0].fraction > 0.05, "{name}: {:?}", on[0]);
        ids.push((name.clone(), on[0].id, on[0].kind));
    }
    assert_eq!(ids.len(), 2);
    assert_ne!(
        ids[0].1, ids[1].1,
        "the sweeps are on different attractors: {ids:?}"
    );
}

/// The fractions converge with the grid: 51 × 51 against 101 × 101 within 0.03 for every
/// attractor above 5 %.
#[test]
fn at_3_35_the_fractions_converge_with_the_grid() {
    let (p, fine, _) = at_3_35();
    let coarse_problem = BasinProblem {
        slice: Slice {
            x: SliceAxis {
                count: 51,
                ..p.slice.x
            },
            y: SliceAxis {
                count: 51,
                ..p.slice.y
            },
            ..p.slice
        },
        ..p.clone()
    };
    let coarse = map_of(&coarse_problem);
    for a in fine.attractors.iter().filter(|a| a.fraction > 0.05) {
        let b = coarse
            .attractors
            .iter()
            .find(|b| b.kind == a.kind && b.period == a.period)
            .unwrap_or_else(|| panic!("{} missing on 51 × 51", a.label));
        assert!(
            (a.fraction - b.fraction).abs() < 0.03,
            "{}: {} vs {}",
            a.label,
            a.fraction,
            b.fraction
        );
    }
    assert!(fine.entropy.s_bb > 0.0);
}

#[test]
fn fractions_across_omega_follow_an_attractor_and_say_which_sweep_is_on_it() {
    let fp = fractions::FractionProblem {
        params: Params::PAPER,
        integrator: IntegratorSettings::default(),
        settings: BasinSettings::default(),
        slice: square(-1.0, 1.0, 2),
        omegas: vec![2.4, 2.45, 2.5],
        samples: 10,
        seed: 5,
    };
    let cancel = CancelToken::new();
    let extra = |_: usize| vec![("up".to_string(), [0.0; 4])];
    let all = fp.run(&extra, 2, &cancel, &|_| {}).unwrap();
    for at in &all {
        assert_eq!(at.attractors.len(), 1, "{at:?}");
        assert_eq!(at.attractors[0].id, 0, "one attractor continued across ω");
        assert_eq!(at.attractors[0].fraction, 1.0);
        assert_eq!(at.followed, vec![("up".to_string(), 0)]);
    }
    // Reproducible: the same seed gives the same samples and fractions.
    assert_eq!(fp.run(&extra, 1, &cancel, &|_| {}).unwrap(), all);
}

/// The share of cells on which the map with the row's basin grid (rule 3, a shortcut) and the
/// map that follows every start until it is near its attractor agree (the same kind and period),
/// and the periods each integrated.
fn shortcut_agreement(w: f64, n: usize) -> (f64, u64, u64, BasinMap) {
    let p = problem(w, square(-1.3, 1.3, n));
    let direct = BasinProblem {
        settings: BasinSettings {
            basin_hits: usize::MAX,
            ..BasinSettings::default()
        },
        ..p.clone()
    };
    let (a, b) = (map_of(&p), map_of(&direct));
    let agree = a
        .labels
        .iter()
        .zip(&b.labels)
        .filter(|&(x, y)| {
            let (x, y) = (&a.attractors[*x as usize], &b.attractors[*y as usize]);
            x.kind == y.kind
                && x.period == y.period
                && attractor::hausdorff(&x.points, &y.points) < 0.05
        })
        .count();
    let periods = |p: &BasinProblem| rows_of(p, 0).iter().map(|r| r.periods).sum::<u64>();
    (
        agree as f64 / a.labels.len() as f64,
        periods(&p),
        periods(&direct),
        a,
    )
}

/// The basin grid's shortcut against following every start, at ω = 3.35 (a chaotic set and a
/// period-1 orbit with an intertwined boundary).
#[test]
fn the_basin_grid_shortcut_agrees_with_following_every_start() {
    let (agree, with, without, _) = shortcut_agreement(3.35, 21);
    assert!(agree >= 0.98, "agreement {agree}");
    assert!(
        with < without,
        "the shortcut saves periods: {with} vs {without}"
    );
}

/// The same at five ω on 41 × 41 (measured: agreement 1.0000 at each, 20–57 % fewer periods).
#[test]
#[ignore = "slow (a minute): the basin grid's shortcut at five ω on 41 × 41"]
fn the_basin_grid_shortcut_agrees_at_five_omegas() {
    for w in [2.5, 3.35, 4.5, 5.05, 5.55] {
        let (agree, with, without, map) = shortcut_agreement(w, 41);
        let found: Vec<(String, f64)> = map
            .attractors
            .iter()
            .map(|a| (a.label.clone(), a.fraction))
            .collect();
        eprintln!("ω {w}: agreement {agree:.4}, periods {with} vs {without}; {found:?}");
        assert!(agree >= 0.98, "ω {w}: agreement {agree}");
    }
}
