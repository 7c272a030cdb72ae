use super::*;

fn short_sweep(from: f64, to: f64, steps: usize) -> Sweep {
    Sweep {
        params: Params::PAPER,
        integrator: IntegratorSettings::default(),
        settings: SweepSettings {
            from,
            to,
            steps,
            transient_periods: 150,
            record_periods: 20,
            ..Default::default()
        },
    }
}

#[test]
fn grid_covers_the_range_in_both_directions() {
    let s = SweepSettings::default();
    let up: Vec<_> = s.grid(Direction::Up).collect();
    let down: Vec<_> = s.grid(Direction::Down).collect();
    assert_eq!(up.len(), 451);
    assert_eq!(up[0], (0, 2.0));
    assert_eq!(up[450], (450, 6.5));
    assert!((up[160].1 - 3.6).abs() < 1e-12);
    assert_eq!(down[0], up[450]);
    assert_eq!(down[450], up[0]);
}

#[test]
fn continuation_hands_the_final_state_to_the_next_step() {
    let sweep = short_sweep(3.6, 3.7, 3);
    let mut steps = Vec::new();
    sweep
        .run(Direction::Up, &CancelToken::new(), |s| steps.push(s))
        .unwrap();
    assert_eq!(steps.len(), 3);
    assert_eq!(steps[0].start, Rotor::initial_state());
    for w in steps.windows(2) {
        assert_eq!(w[1].start, w[0].end);
        assert!(w[1].omega > w[0].omega);
    }
}

#[test]
fn up_and_down_agree_where_there_is_no_hysteresis() {
    let sweep = short_sweep(3.6, 4.3, 8);
    let results = std::sync::Mutex::new(Vec::new());
    let outcome = sweep.run_concurrently(&Direction::BOTH, &CancelToken::new(), &|s| {
        results.lock().unwrap().push(s)
    });
    assert!(outcome.iter().all(|r| r.is_ok()));
    let results = results.into_inner().unwrap();
    assert_eq!(results.len(), 16);
    for i in 0..8 {
        let find = |d| {
            results
                .iter()
                .find(|s| s.index == i && s.direction == d)
                .unwrap()
        };
        let (up, down) = (find(Direction::Up), find(Direction::Down));
        assert_eq!(up.periodicity, Periodicity::Period(1), "ω = {}", up.omega);
        let (a, b) = (up.section.points[0], down.section.points[0]);
        println!("ω {:.2}: up {:?} down {:?}", up.omega, a, b);
        assert!((a.0 - b.0).abs() < 1e-6 && (a.1 - b.1).abs() < 1e-6);
    }
}

#[test]
fn state_at_reproduces_the_sweeps_start_state() {
    let sweep = short_sweep(3.6, 3.7, 3);
    let mut steps = Vec::new();
    for d in Direction::BOTH {
        sweep
            .run(d, &CancelToken::new(), |s| steps.push(s))
            .unwrap();
    }
    for s in &steps {
        let state = sweep
            .state_at(s.direction, s.omega, &CancelToken::new(), |_, _| {})
            .unwrap();
        assert_eq!(state, s.start, "{} ω = {}", s.direction, s.omega);
    }
}

#[test]
fn differing_branches_are_grouped_into_ranges() {
    let section = |r: &[f64]| PoincareSection {
        points: r.iter().map(|&x| (x, 0.0)).collect(),
    };
    let p1 = Periodicity::Period(1);
    let np = Periodicity::NotPeriodic;
    assert_eq!(
        Some(false),
        sections_differ(&section(&[0.9]), p1, &section(&[0.9 + 1e-5]), p1)
    );
    assert_eq!(
        Some(true),
        sections_differ(&section(&[0.9]), p1, &section(&[0.7]), p1)
    );
    assert_eq!(
        Some(true),
        sections_differ(&section(&[0.9]), p1, &section(&[0.5, 0.9]), np)
    );
    let chaos_a = section(&[0.5, 0.7, 1.0, 0.6]);
    let chaos_b = section(&[0.51, 0.99, 0.8]);
    assert_eq!(Some(false), sections_differ(&chaos_a, np, &chaos_b, np));
    assert_eq!(
        Some(true),
        sections_differ(&chaos_a, np, &section(&[0.2, 0.4]), np)
    );
    let s = SweepSettings {
        from: 1.0,
        to: 2.0,
        steps: 11,
        ..Default::default()
    };
    let t = Some(true);
    let f = Some(false);
    let d = [f, t, t, f, None, t, f, f, f, t, t];
    let unknown = Periodicity::Unknown;
    assert_eq!(
        sections_differ(&section(&[0.9]), unknown, &section(&[0.7]), p1),
        None
    );
    let r = hysteresis_ranges(&s, &d);
    assert_eq!(r.len(), 3);
    assert!((r[0].0 - 1.1).abs() < 1e-12 && (r[0].1 - 1.2).abs() < 1e-12);
    assert!((r[1].0 - 1.5).abs() < 1e-12 && (r[1].1 - 1.5).abs() < 1e-12);
    assert!((r[2].0 - 1.9).abs() < 1e-12 && (r[2].1 - 2.0).abs() < 1e-12);
}

#[test]
fn cancelling_stops_a_sweep_inside_a_step() {
    let sweep = short_sweep(2.0, 6.5, 451);
    let cancel = CancelToken::new();
    let mut n = 0;
    let r = sweep.run(Direction::Up, &cancel, |_| {
        n += 1;
        if n == 2 {
            cancel.cancel();
        }
    });
    assert_eq!(r, Err(SimError::Cancelled));
    assert_eq!(n, 2);
}

/// Recording a settled stable orbit from one cycle gives the classification that recording
/// every period gives, at every ω of the paper's up and down sweeps where the two sweeps'
/// steps start from the same state (elsewhere a chaotic transient before a multistable
/// window has amplified the settling tolerance into a different attractor: counted, printed).
#[test]
#[ignore]
fn one_cycle_recording_keeps_the_classification_where_the_steps_start_alike() {
    let sweep = Sweep {
        params: Params::PAPER,
        integrator: IntegratorSettings::default(),
        settings: SweepSettings::default(),
    };
    let cancel = CancelToken::new();
    for d in Direction::BOTH {
        let mut before = Vec::new();
        let t0 = std::time::Instant::now();
        let a = sweep
            .run_with(
                d,
                RunOptions::recording(Recording::EveryPeriod),
                &cancel,
                |s, _| before.push((s.periodicity, s.start)),
            )
            .unwrap();
        let t_before = t0.elapsed();
        let mut after = Vec::new();
        let mut settled = 0;
        let t1 = std::time::Instant::now();
        let b = sweep
            .run_with(
                d,
                RunOptions::recording(Recording::OneCycle),
                &cancel,
                |s, e| {
                    after.push((s.periodicity, s.start));
                    settled += matches!(e, StepEnding::Settled { .. }) as usize;
                },
            )
            .unwrap();
        let t_after = t1.elapsed();
        println!(
            "{d}: {} → {} periods, {t_before:.2?} → {t_after:.2?}, {settled} of 451 settled",
            a.periods, b.periods
        );
        let alike = |i: usize| (0..4).all(|c| (before[i].1[c] - after[i].1[c]).abs() < 1e-6);
        let diverged: Vec<_> = (0..before.len())
            .filter(|&i| !alike(i) && before[i].0 != after[i].0)
            .map(|i| (i, before[i].0, after[i].0))
            .collect();
        println!(
            "{d}: {} ω with other start states and classes: {diverged:?}",
            diverged.len()
        );
        let differ: Vec<_> = (0..before.len())
            .filter(|&i| alike(i) && before[i].0 != after[i].0)
            .map(|i| (i, before[i].0, after[i].0))
            .collect();
        assert!(differ.is_empty(), "{d}: {differ:?}");
    }
}

/// The classes a sweep of `sweep` in `d` finds, recorded as `recording` says, with its
/// steps in order and its summary.
fn classes(
    sweep: &Sweep,
    d: Direction,
    start: State,
    recording: Recording,
) -> (Vec<SweepStep>, SweepSummary) {
    let mut steps = Vec::new();
    let summary = sweep
        .run_with(
            d,
            RunOptions {
                start,
                recording: Some(recording),
            },
            &CancelToken::new(),
            |s, _| steps.push(s),
        )
        .unwrap();
    (steps, summary)
}

/// Around the first period doubling (ω ≈ 4.56) the transients slow down (|μ| → 1), so some
/// speculations are undone; the speculative sweep must classify every ω as the sweep that
/// integrates every recorded period does, hand each step's end to the next, report the steps
/// in order, and `state_at` must reproduce its start states.
#[test]
fn speculative_sweep_classifies_like_every_period_around_the_first_doubling() {
    let sweep = Sweep {
        params: Params::PAPER,
        integrator: IntegratorSettings::default(),
        settings: SweepSettings {
            from: 4.3,
            to: 4.75,
            steps: 46,
            ..Default::default()
        },
    };
    for d in Direction::BOTH {
        let (reference, r) = classes(&sweep, d, Rotor::initial_state(), Recording::EveryPeriod);
        let (fast, f) = classes(&sweep, d, Rotor::initial_state(), Recording::Speculative);
        println!(
            "{d}: {} → {} periods, {} from the cycle, {} undone",
            r.periods, f.periods, f.from_cycle, f.undone
        );
        assert!(f.from_cycle > 10 && f.undone >= 1, "{d}: {f:?}");
        assert!(f.periods < r.periods, "{d}: {f:?} vs {r:?}");
        assert_eq!(fast.len(), 46);
        for (i, (a, b)) in reference.iter().zip(&fast).enumerate() {
            assert_eq!(b.order, i);
            assert_eq!(a.index, b.index);
            assert_eq!(a.periodicity, b.periodicity, "{d} ω = {}", a.omega);
        }
        for w in fast.windows(2) {
            assert_eq!(w[1].start, w[0].end, "{d} ω = {}", w[1].omega);
        }
        for step in [&fast[5], &fast[25], &fast[45]] {
            let cancel = CancelToken::new();
            let state = sweep
                .state_at_recording(d, step.omega, Recording::Speculative, &cancel, |_, _| {})
                .unwrap();
            assert_eq!(state, step.start, "{d} ω = {}", step.omega);
        }
    }
}

/// The paper's up and down sweeps (902 ω) recorded speculatively (the default), against the
/// sweep that integrates every recorded period. Not every class can be kept: at some ω the
/// reference's own class is decided by rounding (a chaotic transient chooses between
/// coexisting attractors), so any hand-off that is not bit for bit the reference's may change
/// it. Those ω are found by running the reference again with g′, u, ζ or atol moved by a
/// relative 1e-12 (24 ω of 902); the speculative sweep may differ from the reference only
/// there (at 6 of them). About a minute: `cargo test --release -- --ignored
/// speculative_sweep_changes_only`.
#[test]
#[ignore]
fn speculative_sweep_changes_only_classes_a_nudge_changes() {
    let base = Sweep {
        params: Params::PAPER,
        integrator: IntegratorSettings::default(),
        settings: SweepSettings::default(),
    };
    let nudged = |name: &str, f: f64| {
        let mut s = base.clone();
        match name {
            "g" => s.params.g *= f,
            "u" => s.params.u *= f,
            "zeta" => s.params.zeta *= f,
            _ => s.integrator.atol *= f,
        }
        s
    };
    let nudges = [
        ("g", 1.0 + 1e-12),
        ("g", 1.0 - 1e-12),
        ("u", 1.0 + 1e-12),
        ("zeta", 1.0 + 1e-12),
        ("atol", 1.0 + 1e-12),
    ];
    for d in Direction::BOTH {
        let rest = Rotor::initial_state();
        let t = std::time::Instant::now();
        let (reference, r) = classes(&base, d, rest, Recording::EveryPeriod);
        let t_ref = t.elapsed();
        let t = std::time::Instant::now();
        let (fast, f) = classes(&base, d, rest, Recording::Speculative);
        let t_fast = t.elapsed();
        println!(
            "{d}: {} → {} periods ({:.2}×), {t_ref:.2?} → {t_fast:.2?}, {} from the cycle, {} undone",
            r.periods,
            f.periods,
            r.periods as f64 / f.periods as f64,
            f.from_cycle,
            f.undone
        );
        let differ = |other: &[SweepStep]| -> Vec<usize> {
            (0..reference.len())
                .filter(|&i| reference[i].periodicity != other[i].periodicity)
                .collect()
        };
        let mut fragile = std::collections::BTreeSet::new();
        for (name, factor) in nudges {
            let (moved, _) = classes(&nudged(name, factor), d, rest, Recording::EveryPeriod);
            let changed = differ(&moved);
            println!("{d}: {name} × {factor}: {} ω change class", changed.len());
            fragile.extend(changed);
        }
        let changed = differ(&fast);
        let omega = |i: &usize| format!("{:.2}", reference[*i].omega);
        println!(
            "{d}: {} ω decided by rounding: {:?}",
            fragile.len(),
            fragile.iter().map(omega).collect::<Vec<_>>()
        );
        println!(
            "{d}: recorded speculatively, {} ω change class: {:?}",
            changed.len(),
            changed.iter().map(omega).collect::<Vec<_>>()
        );
        let kept: Vec<String> = changed
            .iter()
            .filter(|i| !fragile.contains(i))
            .map(|i| {
                format!(
                    "ω = {}: {} → {}",
                    omega(i),
                    reference[*i].periodicity,
                    fast[*i].periodicity
                )
            })
            .collect();
        assert!(
            kept.is_empty(),
            "{d}: reproducible classes changed: {kept:?}"
        );
    }
}
