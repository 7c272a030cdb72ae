//! The session on its own, without a screen: generations, follow-up jobs, recompute, and the
//! headless driver.

use super::*;
use crate::analysis::poincare::PoincareSection;
use crate::analysis::sweep::SweepStep;
use crate::worker::Ticket;

/// What kind of job each request asks for (cancellations left out).
fn kinds(requests: &[Request]) -> Vec<JobKind> {
    requests
        .iter()
        .filter(|r| !matches!(r.job, Job::Cancel(_)))
        .map(|r| r.job.kind())
        .collect()
}

/// An update under the current generation of `kind`.
fn update(s: &Session, kind: JobKind, report: Report) -> Update {
    Update {
        ticket: Ticket {
            kind,
            generation: s.generations[kind],
        },
        report,
    }
}

/// Step `index` of the sweep in `direction`, on a period-1 section.
fn step(s: &Session, direction: Direction, index: usize) -> Update {
    let omega = s.results.level().grid.omega_at(index);
    update(
        s,
        JobKind::Sweep,
        Report::SweepStep(Box::new(SweepStep {
            direction,
            index,
            order: index,
            omega,
            start: [0.5, -0.5, 0.0, 0.0],
            end: [0.6, -0.5, 0.0, 0.0],
            section: PoincareSection {
                points: vec![(0.9, 0.1); 10],
            },
            periodicity: Periodicity::Period(1),
            contact: Default::default(),
        })),
    )
}

/// Both sweeps of the shown level, step by step, then their ends: the requests the last one
/// leads to.
fn complete_both_sweeps(s: &mut Session) -> Vec<Request> {
    let steps = s.results.level().grid.steps;
    let mut requests = Vec::new();
    for direction in Direction::BOTH {
        for i in 0..steps {
            s.apply(step(s, direction, i));
        }
        let end = Report::SweepFinished {
            direction,
            summary: Default::default(),
        };
        requests = s.apply(update(s, JobKind::Sweep, end));
    }
    requests
}

#[test]
fn a_start_asks_for_the_sweeps_and_the_analysis_and_a_new_parameter_drops_stale_results() {
    let mut s = Session::new(Preset::default());
    assert_eq!(kinds(&s.start()), [JobKind::Sweep, JobKind::Analysis]);
    let stale = step(&s, Direction::Up, 0);
    let mut p = s.preset.clone();
    p.model.mu = 0.3;
    assert_eq!(kinds(&s.set_preset(p)), [JobKind::Sweep, JobKind::Analysis]);
    assert!(s.apply(stale).is_empty());
    assert_eq!(s.results.level().branches[Direction::Up].done, 0, "dropped");
    s.apply(step(&s, Direction::Up, 0));
    assert_eq!(s.results.level().branches[Direction::Up].done, 1, "current");
    // Moving the cursor alone reruns only the analysis.
    let mut p = s.preset.clone();
    p.model.omega = 4.0;
    assert_eq!(kinds(&s.set_preset(p)), [JobKind::Analysis]);
}

#[test]
fn the_family_and_k_omega_follow_the_sweeps_and_recompute_says_when_nothing_is_stale() {
    let mut s = Session::new(Preset::default());
    s.start();
    let follow_ups = complete_both_sweeps(&mut s);
    // The up sweep's end started K–ω; the down sweep's end, with both complete, the family.
    assert_eq!(kinds(&follow_ups), [JobKind::Orbits]);
    assert!(matches!(s.jobs[JobKind::KOmega], JobState::Running { .. }));
    let Some(Request {
        job: Job::Orbits { settings, .. },
        ..
    }) = follow_ups.first()
    else {
        panic!("no family request: {follow_ups:?}");
    };
    assert_eq!((settings.from, settings.to), (2.0, 6.5));
    // With a job still running, r recomputes.
    assert!(!s.recompute().is_empty());
    // With every job done (the atlas not shown), it only says so.
    for kind in JobKind::ALL {
        if kind != JobKind::Atlas {
            s.jobs[kind] = JobState::Done;
        }
    }
    assert!(s.all_done());
    assert!(s.recompute().is_empty());
    let said = s.message.as_ref().map(|m| m.text.as_str()).unwrap_or("");
    assert!(said.starts_with("nothing changed"), "{said}");
}

#[test]
fn the_headless_driver_computes_the_analysis_at_the_cursor_from_rest() {
    let mut p = Preset::default();
    p.model.omega = 3.6;
    p.zero_one.samples = 3000;
    p.zero_one.n_cut = 300;
    p.zero_one.c_count = 8;
    let needs = drive::Needs {
        analysis: true,
        ..Default::default()
    };
    let s = drive::compute(p, None, needs).unwrap();
    let a = &s.results.analysis;
    assert_eq!(a.omega, 3.6);
    assert!(!a.from_branch, "from rest");
    // The paper's ω = 3.6 is period 1 (Fig. 3a), λ < 0 (regular).
    assert_eq!(
        a.orbit.as_ref().map(|o| o.periodicity),
        Some(Periodicity::Period(1))
    );
    assert!(a.lambda.is_some_and(|l| l < 0.0), "{:?}", a.lambda);
    assert_eq!(s.jobs[JobKind::Analysis], JobState::Done);
    assert_eq!(
        s.jobs[JobKind::Sweep],
        JobState::Idle,
        "no sweep was needed"
    );
    // Asking for the sweeps from rest with the analysis is refused, as `render` says.
    let both = drive::Needs {
        sweeps: true,
        analysis: true,
        ..Default::default()
    };
    assert!(drive::compute(Preset::default(), None, both).is_err());
}

/// A small grid (7 ω in [3, 4.5], short transients) for the cascade's plumbing.
fn small_preset() -> Preset {
    let mut p = Preset::default();
    p.sweep.from = 3.0;
    p.sweep.to = 4.5;
    p.sweep.steps = 7;
    p.sweep.transient_periods = 30;
    p.sweep.record_periods = 8;
    p
}

#[test]
fn the_cascade_follows_both_sweeps_when_shown_and_goes_with_them() {
    let needs = drive::Needs {
        sweeps: true,
        cascade: true,
        ..Default::default()
    };
    let mut s = drive::compute(small_preset(), Some(Direction::Up), needs).unwrap();
    assert_eq!(s.jobs[JobKind::Cascade], JobState::Done);
    let level = s.results.level();
    let c = level.cascade.as_ref().expect("computed after the sweeps");
    // Both sweeps, each in the order it visits the grid.
    let order: Vec<(Direction, usize)> = c.rows.iter().map(|r| (r.direction, r.index)).collect();
    let want: Vec<(Direction, usize)> = Direction::BOTH
        .iter()
        .flat_map(|&d| level.grid.grid(d).map(move |(i, _)| (d, i)))
        .collect();
    assert_eq!(order, want);
    // One data path: a row is the core's spectrum from the stored step's end state.
    let step = level.branch(Direction::Down).steps[2].as_ref().unwrap();
    let point = crate::analysis::cascade::CascadePoint {
        direction: Direction::Down,
        index: 2,
        omega: step.omega,
        start: step.end,
    };
    let direct = crate::analysis::cascade::cascade_row(
        &s.preset.model,
        &s.preset.integrator,
        &point,
        &crate::analysis::cascade::CASCADE_SPECTRUM,
        &crate::simulate::CancelToken::new(),
    )
    .unwrap();
    let row = c.rows_of(Direction::Down).find(|r| r.index == 2).unwrap();
    assert_eq!(row, &direct);
    // New parameters: the sweeps start again and the cascade with them (cancelled, cleared).
    let before = s.generations[JobKind::Cascade];
    let mut p = s.preset.clone();
    p.model.mu = 0.25;
    let requests = s.set_preset(p);
    assert!(
        requests
            .iter()
            .any(|r| matches!(r.job, Job::Cancel(JobKind::Cascade)))
    );
    assert!(s.generations[JobKind::Cascade] > before);
    assert_eq!(s.jobs[JobKind::Cascade], JobState::Idle);
    assert!(s.results.level().cascade.is_none());
}

#[test]
fn a_hidden_cascade_is_not_computed_and_does_not_keep_the_session_busy() {
    let needs = drive::Needs {
        sweeps: true,
        ..Default::default()
    };
    let mut s = drive::compute(small_preset(), Some(Direction::Up), needs).unwrap();
    assert!(s.results.level().cascade.is_none());
    assert_eq!(s.jobs[JobKind::Cascade], JobState::Idle);
    // Shown once the sweeps are complete: it starts at once, on both sweeps' steps.
    let requests = s.show_cascade(true);
    let Some(Request {
        job: Job::Cascade { points, .. },
        ..
    }) = requests.first()
    else {
        panic!("no cascade request: {requests:?}");
    };
    assert_eq!(points.len(), 2 * 7);
    // Hidden while running: its job stops.
    let requests = s.show_cascade(false);
    assert!(matches!(
        requests.as_slice(),
        [Request {
            job: Job::Cancel(JobKind::Cascade),
            ..
        }]
    ));
    assert_eq!(s.jobs[JobKind::Cascade], JobState::Idle);
}
