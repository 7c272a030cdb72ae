//! The orbit family is complete (issue 21, item 4): every periodic ω of the paper's up and down
//! sweeps lies on a stable continued branch of its period when the family is seeded from the
//! sweeps' attractors (`run_family_seeded` with `sweep_attractors`, as `rubscope continue
//! --sweep-seeds`).
//!
//! The truth is checked independently of the family's own bookkeeping: the sweep's state is
//! polished by Newton on P^d for the least period d its record repeats with (a transient that
//! ended without settling next to a multiplier −1 counts 2d: the "period 4" over
//! 5.56–5.77 is a slowly converging period-2 orbit, and `least_period_orbit` says so), and the
//! orbit is on a branch when a segment of a branch of period d brackets ω, one of its ends is
//! stable, and Newton on P^d at ω from the segment's linear interpolation converges to the same
//! orbit (the same d points up to a cyclic shift, 1e-6 in the max norm).

use rubscope::analysis::sweep::{Sweep, SweepSettings};
use rubscope::model::{Params, Rotor, State};
use rubscope::orbit::continuation::{run_family_seeded, sweep_attractors};
use rubscope::orbit::{
    ContinuationSettings, Family, FixedPoint, OrbitSettings, Param, least_period_orbit,
    newton_fixed_point,
};
use rubscope::preset::Preset;
use rubscope::simulate::CancelToken;

/// The distance between two orbits of d points as sets on a cycle: the best cyclic shift's
/// largest max-norm difference.
fn orbit_distance(a: &[State], b: &[State]) -> f64 {
    let d = a.len();
    if d != b.len() {
        return f64::INFINITY;
    }
    (0..d)
        .map(|s| {
            (0..d).fold(0.0f64, |m, i| {
                (0..4).fold(m, |m, j| m.max((a[i][j] - b[(i + s) % d][j]).abs()))
            })
        })
        .fold(f64::INFINITY, f64::min)
}

/// Whether the orbit `fp` at ω lies on a stable branch of its period in `family` (the module
/// documentation's rule).
fn on_a_stable_branch(family: &Family, omega: f64, fp: &FixedPoint, os: &OrbitSettings) -> bool {
    let d = fp.period;
    family.branches.iter().filter(|b| b.period == d).any(|b| {
        b.points.windows(2).any(|w| {
            let (a, c) = (&w[0], &w[1]);
            if (omega - a.param) * (omega - c.param) > 0.0 || !(a.stable || c.stable) {
                return false;
            }
            let t = if c.param != a.param {
                (omega - a.param) / (c.param - a.param)
            } else {
                0.0
            };
            let interp: Vec<State> = a
                .points
                .iter()
                .zip(&c.points)
                .map(|(p, q)| std::array::from_fn(|i| p[i] + t * (q[i] - p[i])))
                .collect();
            if orbit_distance(&interp, &fp.points) > 0.05 {
                return false;
            }
            let params = Params { omega, ..fp.params };
            newton_fixed_point(&params, &interp[0], d, os, &CancelToken::new())
                .is_ok_and(|g| orbit_distance(&g.points, &fp.points) < 1e-6)
        })
    })
}

/// The sweeps' periodic points that lie on no stable branch of their period, as
/// (direction, ω, counted period, least period), and how many periodic points there are; the
/// family is seeded from the sweeps over `sweep`'s range with periods up to `max_period`.
fn gaps(sweep: &Sweep, max_period: usize) -> (Vec<(String, f64, usize, usize)>, usize) {
    let cancel = CancelToken::new();
    let os = OrbitSettings::default();
    let attractors = sweep_attractors(sweep, &cancel).unwrap();
    let cs = ContinuationSettings {
        param: Param::Omega,
        from: sweep.settings.from,
        to: sweep.settings.to,
        max_period,
        max_branches: 400,
        ..Default::default()
    };
    let family = run_family_seeded(
        &sweep.params,
        &Rotor::initial_state(),
        None,
        &cs,
        &os,
        &attractors,
        &cancel,
        &mut |_| {},
    )
    .unwrap();
    assert!(family.dropped.is_empty(), "{:?}", family.dropped);
    let mut missing = Vec::new();
    // The attractors are listed up sweep first, each in ω order; the direction is only named.
    let ups = attractors.windows(2).position(|w| w[1].0 < w[0].0);
    for (n, &(omega, z, k)) in attractors.iter().enumerate() {
        let direction = if ups.is_some_and(|u| n > u) {
            "down"
        } else {
            "up"
        };
        let params = Params {
            omega,
            ..sweep.params
        };
        // The least period the record converges to. A settled state is within 1e-3 of its
        // orbit; where the sweep decided the class by shooting (a slowly converging orbit, e.g.
        // up 5.57–5.58 with |μ| near 1) its own state is still up to a few 1e-2 away.
        let fp = least_period_orbit(&params, &z, k, 0.05, &os, &cancel).unwrap();
        match fp {
            Some(fp) if on_a_stable_branch(&family, omega, &fp, &os) => {}
            Some(fp) => missing.push((direction.into(), omega, k, fp.period)),
            None => missing.push((direction.into(), omega, k, 0)),
        }
    }
    (missing, attractors.len())
}

/// The paper's sweeps (the preset's parameters, integrator and sweep settings) over
/// [from, to] on the paper's grid Δω = 0.01.
fn paper_sweep(from: f64, to: f64) -> Sweep {
    let preset = Preset::default();
    Sweep {
        params: preset.model,
        integrator: preset.integrator,
        settings: SweepSettings {
            from,
            to,
            steps: ((to - from) / 0.01).round() as usize + 1,
            ..preset.sweep
        },
    }
}

#[test]
fn every_periodic_omega_of_the_sweeps_over_5_5_to_5_8_lies_on_a_stable_branch_of_its_period() {
    // Where `continue --seeds 91` missed the period-4 points of both sweeps (5.56–5.77: a
    // slowly converging period-2 orbit).
    let (missing, periodic) = gaps(&paper_sweep(5.5, 5.8), 8);
    assert!(periodic > 20, "{periodic} periodic points");
    assert!(missing.is_empty(), "{missing:?} of {periodic}");
}

#[test]
#[ignore = "the paper's two full sweeps and their complete family: about a minute in release"]
fn every_periodic_omega_of_the_papers_two_sweeps_lies_on_a_stable_branch_of_its_period() {
    let (missing, periodic) = gaps(&paper_sweep(2.0, 6.5), 8);
    assert!(periodic > 600, "{periodic} periodic points");
    assert!(missing.is_empty(), "{missing:?} of {periodic}");
}

#[test]
fn the_period_1_branch_from_omega_2_ends_grazing_where_permanent_contact_ends() {
    // From rest at ω = 2 the rotor rolls on the stator in permanent contact (min r > 1 over
    // the orbit); the branch ends near ω ≈ 2.99 where the corrector gives up. What the orbit does
    // there, from the branch's own points: min r has come down to 1 (contact about to lift off),
    // so the end is a grazing, not a bare Newton failure.
    let cs = ContinuationSettings {
        param: Param::Omega,
        from: 2.0,
        to: 3.2,
        ..Default::default()
    };
    let family = rubscope::orbit::run_family(
        &Params::PAPER,
        &Rotor::initial_state(),
        None,
        &cs,
        &OrbitSettings::default(),
        &CancelToken::new(),
        &mut |_| {},
    )
    .unwrap();
    let b = &family.branches[0];
    let last = b.points.last().unwrap();
    assert!(last.param < 3.1, "{}", b.end);
    assert!(
        b.points[..b.points.len() / 2].iter().all(|p| p.min_r > 1.0),
        "permanent contact before the end"
    );
    assert!((last.min_r - 1.0).abs() < 1e-3, "min r {}", last.min_r);
    assert_eq!(b.end.reason(), "grazing", "{}", b.end);
}
