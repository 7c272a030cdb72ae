//! Classes confirmed by shooting (issue 21, item 3): where a sweep's (or an atlas row's)
//! transient runs in full without settling, the continuation solves the orbit the record
//! converges to (Newton on P^d from its last state) and reports it with its multipliers; an ω
//! that settles by itself and a chaotic ω are what the count says.
//!
//! ω = 5.65 on the paper's up sweep: the count says period 4 (the period-2 orbit's multiplier
//! −0.990 leaves an alternation that decays by 1 % a period), the only stable orbit there is
//! period 2. A continuation from rest over 5.60 … 5.65 (6 ω instead of the sweep's 366) reaches
//! the same orbit as the whole up sweep: checked by hand against `rubscope sweep --direction up`,
//! whose step at 5.65 has the section points r = 1.0668658 and 0.3295331, |μ| = 0.99027.

use rubscope::analysis::atlas::{Atlas, AtlasGrid, Axis, CellClass};
use rubscope::analysis::poincare::{DEFAULT_TOLERANCE, Periodicity, PoincareSection};
use rubscope::analysis::sweep::{
    Direction, Recording, RunOptions, StepEnding, Sweep, SweepSettings, SweepStep,
};
use rubscope::io::sweep::{Endings, sweep_csv_rows, sweep_json};
use rubscope::model::{Params, Rotor, radius_and_rate};
use rubscope::orbit::{OrbitSettings, find_orbit};
use rubscope::preset::Preset;
use rubscope::simulate::{CancelToken, IntegratorSettings, Simulation};

/// The paper's sweep over `from`..`to` at Δω = 0.01 (its grid's spacing), from rest.
fn sweep(from: f64, to: f64) -> Sweep {
    Sweep {
        params: Params::PAPER,
        integrator: IntegratorSettings::default(),
        settings: SweepSettings {
            from,
            to,
            steps: ((to - from) / 0.01).round() as usize + 1,
            ..Default::default()
        },
    }
}

/// The steps of the up sweep recorded as `recording` says, with how each ended.
fn run_up(s: &Sweep, recording: Recording) -> Vec<(SweepStep, StepEnding)> {
    let mut steps = Vec::new();
    s.run_with(
        Direction::Up,
        RunOptions::recording(recording),
        &CancelToken::new(),
        |step, ending| steps.push((step, ending)),
    )
    .unwrap();
    steps
}

#[test]
fn at_omega_5_65_up_the_class_is_the_period_2_orbit_with_its_multipliers() {
    let s = sweep(5.60, 5.65);
    let steps = run_up(&s, Recording::Speculative);
    let (step, ending) = steps.last().unwrap();
    assert!((step.omega - 5.65).abs() < 1e-12);
    let StepEnding::Shooting {
        period,
        after,
        mu_max,
        multipliers,
    } = *ending
    else {
        panic!("5.65 is not decided by shooting: {ending:?}");
    };
    assert_eq!((period, after), (2, s.settings.transient_periods));
    assert_eq!(step.periodicity, Periodicity::Period(2));

    // The count alone: the same transient and record from the step's start, integrated
    // directly, repeat best with period 4 (the alternation decays too slowly for period 2).
    let params = Params::PAPER.with_omega(step.omega);
    let cancel = CancelToken::new();
    let mut sim = Simulation::new(&params, &s.integrator, step.start);
    let t = sim
        .settle(
            s.settings.transient_periods,
            s.settings.settle_tolerance,
            &cancel,
        )
        .unwrap();
    assert_eq!(t, s.settings.transient_periods, "the transient settled");
    let counted = PoincareSection::record(&mut sim, 0, s.settings.record_periods, &cancel).unwrap();
    assert_eq!(counted.classify(DEFAULT_TOLERANCE), Periodicity::Period(4));

    // An independent solution: 3000 periods from the step's start, then Newton on P².
    let fp = find_orbit(
        &params,
        &step.start,
        Some(2),
        3000,
        &OrbitSettings::default(),
        &cancel,
    )
    .unwrap();
    assert!(fp.stable());
    assert!((fp.mu_max() - 0.990).abs() < 2e-3, "{}", fp.mu_max());
    assert!(
        (mu_max - fp.mu_max()).abs() < 1e-4,
        "{mu_max} vs {}",
        fp.mu_max()
    );
    // μ is real and negative: the alternation that passed for period 4.
    assert!(multipliers[0][0] < -0.98 && multipliers[0][1] == 0.0);

    // The 200 recorded points are the orbit's: they repeat with period 2, and the two points are
    // those of the independent orbit (to the integrators' tolerances).
    let p = &step.section.points;
    assert_eq!(p.len(), s.settings.record_periods);
    assert!((2..p.len()).all(|i| p[i] == p[i - 2]));
    assert!((p[0].0 - p[1].0).abs() > 0.5, "{:?}", &p[..2]);
    assert_eq!(
        step.section.classify(DEFAULT_TOLERANCE),
        Periodicity::Period(2)
    );
    for q in &p[..2] {
        let d = fp
            .points
            .iter()
            .map(|y| {
                let (r, rdot) = radius_and_rate(y);
                (r - q.0).abs().max((rdot - q.1).abs())
            })
            .fold(f64::INFINITY, f64::min);
        assert!(d < 1e-5, "{q:?} is on no point of the orbit: {d}");
    }
    // The state handed on is the one the rotor reached (within the record's decay of the orbit).
    let (r_end, _) = radius_and_rate(&step.end);
    assert!((r_end - p[p.len() - 1].0).abs() < 1e-4);
}

#[test]
fn the_files_say_which_omega_shooting_decided() {
    let s = sweep(5.63, 5.65);
    let steps = run_up(&s, Recording::Speculative);
    let endings: Endings = steps
        .iter()
        .map(|(st, e)| ((st.direction, st.index), *e))
        .collect();
    let (last, _) = steps.last().unwrap();
    let mut csv = String::new();
    sweep_csv_rows(&mut csv, last, &endings);
    assert_eq!(csv.lines().count(), s.settings.record_periods);
    assert!(
        csv.lines().all(|l| l.split(',').nth(4) == Some("shooting")),
        "{csv}"
    );
    let only: Vec<SweepStep> = steps.iter().map(|(st, _)| st.clone()).collect();
    let json = sweep_json(&Preset::default(), &s.settings, &only, &endings, None);
    let e = &json["steps"][only.len() - 1]["ending"];
    assert_eq!(e["ended"], "shooting");
    assert_eq!(e["period"], 2);
    let mu = e["mu_max"].as_f64().unwrap();
    assert!((mu - 0.990).abs() < 2e-3, "{e}");
    let m = e["multipliers"].as_array().unwrap();
    assert_eq!(m.len(), 4);
    let modulus = m[0][0].as_f64().unwrap().hypot(m[0][1].as_f64().unwrap());
    assert!((modulus - mu).abs() < 1e-12);
}

/// An atlas row in ω is the sweep's continuation recorded every period: its cell at 5.65 gets
/// the class shooting decided.
#[test]
fn the_atlas_cell_at_5_65_is_period_2() {
    let atlas = Atlas {
        params: Params::PAPER,
        integrator: IntegratorSettings::default(),
        sweep: SweepSettings::default(),
        grid: AtlasGrid {
            x: Axis {
                name: "omega".into(),
                from: 5.60,
                to: 5.65,
                count: 6,
            },
            y: Axis {
                name: "mu".into(),
                from: 0.2,
                to: 0.3,
                count: 1,
            },
        },
        direction: Direction::Up,
        lyapunov: None,
        zero_one: None,
        analysis_transient: 0,
    };
    let row = atlas.row(0, &CancelToken::new()).unwrap();
    let cell = row.cells.last().unwrap();
    assert!((cell.x - 5.65).abs() < 1e-12);
    assert_eq!(cell.class, CellClass::Periodic(2), "{cell:?}");
    let (lo, hi) = cell.r_range.unwrap();
    assert!(
        (lo - 0.3295).abs() < 1e-3 && (hi - 1.0669).abs() < 1e-3,
        "{lo} {hi}"
    );
}

/// ω = 3.6 settles on period 1 by itself: the step is the plain transient and record, bit for
/// bit what a simulation from rest gives (no shooting).
#[test]
fn an_omega_that_settles_is_unchanged() {
    let s = sweep(3.60, 3.61);
    let steps = run_up(&s, Recording::EveryPeriod);
    let (first, ending) = &steps[0];
    assert!(
        matches!(ending, StepEnding::SettledEarly { .. }),
        "{ending:?}"
    );
    let params = Params::PAPER.with_omega(3.60);
    let cancel = CancelToken::new();
    let mut sim = Simulation::new(&params, &s.integrator, Rotor::initial_state());
    sim.settle(
        s.settings.transient_periods,
        s.settings.settle_tolerance,
        &cancel,
    )
    .unwrap();
    let direct = PoincareSection::record(&mut sim, 0, s.settings.record_periods, &cancel).unwrap();
    assert_eq!(first.section, direct);
    assert_eq!(first.periodicity, Periodicity::Period(1));
    assert_eq!(first.end, *sim.state());
}

/// ω = 5.5, the paper's chaotic case: its record repeats with no period, and shooting does not
/// make it periodic.
#[test]
fn a_chaotic_omega_is_not_turned_periodic() {
    let s = sweep(5.49, 5.50);
    for (step, ending) in run_up(&s, Recording::EveryPeriod) {
        assert!(
            matches!(ending, StepEnding::FullTransient { .. }),
            "{}: {ending:?}",
            step.omega
        );
        assert_eq!(step.periodicity, Periodicity::NotPeriodic);
        let (lo, hi) = step
            .section
            .points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.0), b.max(p.0))
            });
        assert!(hi - lo > 0.1, "a spread-out chaotic section: {lo}..{hi}");
    }
}
