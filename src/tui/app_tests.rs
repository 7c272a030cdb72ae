//! The explorer's state machine: actions and worker results in, commands out.

use super::*;
use rubscope::analysis::atlas::AtlasRow;
use rubscope::analysis::k_sweep::KPoint;
use rubscope::analysis::poincare::{Periodicity, PoincareSection};
use rubscope::analysis::sweep::{Direction, SweepStep};
use rubscope::worker::{FloquetAtPoint, Job, JobKind, OrbitData, Report, Ticket};

fn app() -> App {
    let mut a = App::new(
        Preset::default(),
        Theme {
            color: true,
            marker: PlotMarker::Braille,
        },
    );
    a.start();
    a
}

fn requests(cmds: &[Command]) -> Vec<&'static str> {
    cmds.iter()
        .filter_map(|c| match c {
            Command::Worker(Request {
                job: Job::Sweep { .. },
                ..
            }) => Some("sweep"),
            Command::Worker(Request {
                job: Job::Analysis { .. },
                ..
            }) => Some("analysis"),
            Command::Worker(Request {
                job: Job::KOmega { .. },
                ..
            }) => Some("k-omega"),
            Command::Worker(Request {
                job: Job::Orbits { .. },
                ..
            }) => Some("orbits"),
            Command::Worker(Request {
                job: Job::Atlas { .. },
                ..
            }) => Some("atlas"),
            _ => None,
        })
        .collect()
}

fn select(a: &mut App, key: &str) {
    a.selected = PARAMS.iter().position(|p| p.key == key).unwrap();
}

/// An update under the current generation of `kind`.
fn update(a: &App, kind: JobKind, report: Report) -> Update {
    Update {
        ticket: Ticket {
            kind,
            generation: a.session.generations[kind],
        },
        report,
    }
}

fn step(a: &App, direction: Direction, index: usize) -> Update {
    let omega = a.session.results.level().grid.omega_at(index);
    update(
        a,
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

#[test]
fn selection_wraps_both_ways() {
    let mut a = app();
    assert_eq!(a.selected, OMEGA);
    a.update(Action::SelectPrev);
    assert_eq!(a.selected, PARAMS.len() - 1);
    a.update(Action::SelectNext);
    a.update(Action::SelectNext);
    assert_eq!(a.selected, 1);
}

#[test]
fn changing_a_model_parameter_restarts_the_sweep_and_drops_stale_results() {
    let mut a = app();
    let old = a.session.generations;
    let stale = step(&a, Direction::Up, 0);
    select(&mut a, "model.mu");
    let cmds = a.update(Action::Increase);
    assert!((a.session.preset.model.mu - 0.21).abs() < 1e-12);
    assert_eq!(requests(&cmds), vec!["sweep", "analysis"]);
    assert!(
        a.session.generations[JobKind::Sweep] > old[JobKind::Sweep]
            && a.session.generations[JobKind::Analysis] > old[JobKind::Analysis]
    );
    a.apply(stale);
    assert_eq!(
        a.session.results.level().branches[Direction::Up].done,
        0,
        "a cancelled generation's step is dropped"
    );
    a.apply(step(&a, Direction::Up, 0));
    assert_eq!(a.session.results.level().branches[Direction::Up].done, 1);
    // Ten steps at once, and back.
    select(&mut a, "model.zeta");
    a.update(Action::DecreaseMore);
    assert!((a.session.preset.model.zeta - 0.5).abs() < 1e-12);
    a.update(Action::IncreaseMore);
    assert!((a.session.preset.model.zeta - 0.6).abs() < 1e-12);
}

#[test]
fn the_cursor_moves_on_the_grid_without_restarting_the_sweep() {
    let mut a = app();
    let sweep_gen = a.session.generations[JobKind::Sweep];
    let cmds = a.update(Action::CursorRight);
    assert!((a.session.cursor() - 3.61).abs() < 1e-9);
    assert_eq!(requests(&cmds), vec!["analysis"]);
    a.update(Action::CursorLeft);
    a.update(Action::CursorLeft);
    assert!((a.session.cursor() - 3.59).abs() < 1e-9);
    // ω selected: ←/→ move the cursor too.
    a.selected = OMEGA;
    a.update(Action::IncreaseMore);
    assert!((a.session.cursor() - 3.69).abs() < 1e-9);
    assert_eq!(a.session.generations[JobKind::Sweep], sweep_gen);
}

#[test]
fn the_first_typed_character_replaces_the_prefilled_value() {
    let mut a = app();
    select(&mut a, "model.omega");
    a.update(Action::StartEdit);
    let prefill = a.input.as_ref().map(|i| i.text.clone()).unwrap_or_default();
    assert!(
        prefill.starts_with("3.6"),
        "pre-filled with the value: {prefill}"
    );
    for c in "4.5".chars() {
        a.update(Action::InputChar(c));
    }
    assert_eq!(a.input.as_ref().map(|i| i.text.as_str()), Some("4.5"));
    a.update(Action::InputConfirm);
    assert!(
        (a.session.cursor() - 4.5).abs() < 1e-9,
        "cursor at {}",
        a.session.cursor()
    );
    // Backspace on a selected pre-fill clears it; after that it deletes one character.
    select(&mut a, "model.mu");
    a.update(Action::StartEdit);
    a.update(Action::InputBackspace);
    assert_eq!(a.input.as_ref().map(|i| i.text.as_str()), Some(""));
    for c in "0.31".chars() {
        a.update(Action::InputChar(c));
    }
    a.update(Action::InputBackspace);
    assert_eq!(a.input.as_ref().map(|i| i.text.as_str()), Some("0.3"));
    // The preset name prompt behaves the same.
    a.update(Action::InputCancel);
    a.update(Action::SavePreset);
    a.update(Action::InputChar('x'));
    assert_eq!(a.input.as_ref().map(|i| i.text.as_str()), Some("x"));
}

#[test]
fn typing_a_value_sets_it_and_bad_input_is_refused() {
    let mut a = app();
    select(&mut a, "model.gamma");
    a.update(Action::StartEdit);
    assert_eq!(a.mode(), Mode::Editing);
    for _ in 0..10 {
        a.update(Action::InputBackspace);
    }
    for c in "0.6".chars() {
        a.update(Action::InputChar(c));
    }
    let cmds = a.update(Action::InputConfirm);
    assert_eq!(a.session.preset.model.gamma, 0.6);
    assert_eq!(requests(&cmds), vec!["sweep", "analysis"]);
    assert_eq!(a.mode(), Mode::Normal);
    // Not a number; out of range; cancelled.
    for text in ["abc", "-1"] {
        a.update(Action::StartEdit);
        a.input.as_mut().unwrap().text = text.into();
        assert!(a.update(Action::InputConfirm).is_empty());
        assert!(a.session.message.as_ref().unwrap().error, "{text}");
        assert_eq!(a.session.preset.model.gamma, 0.6);
    }
    a.update(Action::StartEdit);
    a.update(Action::InputChar('9'));
    a.update(Action::InputCancel);
    assert_eq!(a.session.preset.model.gamma, 0.6);
    assert!(a.input.is_none());
}

#[test]
fn every_row_writes_its_own_key_and_reads_back_what_it_wrote() {
    let p = Preset::default();
    for spec in PARAMS {
        let v = spec.stepped(spec.get(&p), 1);
        assert_ne!(v, spec.get(&p), "{}", spec.key);
        let q = spec
            .set(&p, v)
            .unwrap_or_else(|e| panic!("{}: {e}", spec.key));
        assert_eq!(spec.get(&q), v, "{}", spec.key);
        for other in PARAMS.iter().filter(|o| o.key != spec.key) {
            assert_eq!(
                other.get(&q),
                other.get(&p),
                "{} moved {}",
                spec.key,
                other.key
            );
        }
        // The key names the preset field the row writes: the saved TOML has the value there.
        let toml: toml::Table = q.to_toml().parse().unwrap();
        let (section, key) = spec.key.split_once('.').unwrap();
        let saved = &toml[section][key];
        let saved = saved
            .as_float()
            .or_else(|| saved.as_integer().map(|i| i as f64))
            .unwrap_or_else(|| panic!("{}: {saved:?}", spec.key));
        assert_eq!(saved, v, "{}", spec.key);
    }
}

#[test]
fn tolerance_steps_by_decades() {
    let mut a = app();
    select(&mut a, "integrator.rtol");
    a.update(Action::Decrease);
    assert!((a.session.preset.integrator.rtol / 1e-9 - 1.0).abs() < 1e-9);
    assert_eq!(
        a.session.preset.integrator.atol,
        a.session.preset.integrator.rtol
    );
}

#[test]
fn views_cycle_with_tab() {
    let mut a = app();
    let mut seen = vec![a.view];
    let n = <AnalysisView as strum::VariantArray>::VARIANTS.len();
    for _ in 0..n {
        a.update(Action::NextView);
        seen.push(a.view);
    }
    assert_eq!(seen[0], seen[n]);
    assert_eq!(
        seen[..n].to_vec(),
        <AnalysisView as strum::VariantArray>::VARIANTS.to_vec()
    );
    a.update(Action::PrevView);
    assert_eq!(a.view, AnalysisView::Floquet);
}

#[test]
fn zoom_in_seeds_the_fine_sweep_from_the_outer_branches_and_zoom_out_restores() {
    let mut a = app();
    for i in 0..451 {
        a.apply(step(&a, Direction::Up, i));
        a.apply(step(&a, Direction::Down, i));
    }
    let cmds = a.update(Action::ZoomIn);
    assert_eq!(a.session.results.depth() + 1, 2);
    let (lo, hi) = a.session.results.level().range();
    assert!((hi - lo - 4.5 / 4.0).abs() < 1e-9 && lo <= 3.6 && 3.6 <= hi);
    let seeded = cmds.iter().any(|c| {
        matches!(c, Command::Worker(Request { job: Job::Sweep { starts: Some(_), preset, .. }, .. })
            if (preset.sweep.from - lo).abs() < 1e-12)
    });
    assert!(seeded, "the fine sweep starts from the outer branch states");
    a.update(Action::ZoomOut);
    assert_eq!(a.session.results.depth() + 1, 1);
    assert_eq!(
        a.session.results.level().branches[Direction::Up].done,
        451,
        "the outer level was kept"
    );
    a.update(Action::ZoomOut);
    assert!(a.session.message.as_ref().unwrap().error);
}

#[test]
fn finished_up_sweep_starts_k_omega_coarse_to_fine_and_points_land_in_place() {
    let mut a = app();
    for i in 0..451 {
        a.apply(step(&a, Direction::Up, i));
    }
    let cmds = a.apply(update(
        &a,
        JobKind::Sweep,
        Report::SweepFinished {
            direction: Direction::Up,
            summary: Default::default(),
        },
    ));
    let Some(Command::Worker(Request {
        job: Job::KOmega { points, .. },
        ..
    })) = cmds.first()
    else {
        panic!("expected a K–ω request, got {cmds:?}");
    };
    assert_eq!(points.len(), rubscope::analysis::k_sweep::K_POINTS);
    assert!(points[..12].iter().all(|p| p.0 % 8 == 0), "coarse first");
    let (pos, omega, _) = points[3];
    a.apply(update(
        &a,
        JobKind::KOmega,
        Report::KPoint {
            grid_index: pos,
            point: KPoint {
                index: 3,
                omega,
                k: 0.9,
                summary: [0.0; 5],
                lambda: None,
                warnings: vec![],
                from_cycle: None,
            },
        },
    ));
    assert_eq!(
        a.session.results.level().k_omega[pos].as_ref().map(|p| p.k),
        Some(0.9)
    );
}

#[test]
fn k_points_of_a_zoomed_level_or_the_other_branch_never_land_in_the_shown_curve() {
    let mut a = app();
    for i in 0..451 {
        a.apply(step(&a, Direction::Up, i));
        a.apply(step(&a, Direction::Down, i));
    }
    let k_point = |a: &App, k: f64| {
        update(
            a,
            JobKind::KOmega,
            Report::KPoint {
                grid_index: 0,
                point: KPoint {
                    index: 0,
                    omega: 2.0,
                    k,
                    summary: [0.0; 5],
                    lambda: None,
                    warnings: vec![],
                    from_cycle: None,
                },
            },
        )
    };
    a.apply(k_point(&a, 0.0));
    a.update(Action::ZoomIn);
    let inner = k_point(&a, 0.99);
    a.update(Action::ZoomOut);
    a.apply(inner);
    assert_eq!(
        a.session.results.level().k_omega[0].as_ref().map(|p| p.k),
        Some(0.0)
    );
    let up = k_point(&a, 0.5);
    a.update(Action::ToggleBranch);
    a.apply(up);
    assert_eq!(
        a.session.results.level().k_omega[0],
        None,
        "the up branch's late point is dropped"
    );
}

#[test]
fn the_value_editor_takes_at_most_max_input_characters_and_a_paste_whole() {
    let mut a = app();
    a.update(Action::StartEdit);
    for _ in 0..MAX_INPUT {
        a.update(Action::InputChar('1'));
    }
    assert_eq!(a.input.as_ref().map(|i| i.text.len()), Some(MAX_INPUT));
    assert!(a.session.message.is_none());
    a.update(Action::InputChar('1'));
    assert_eq!(a.input.as_ref().map(|i| i.text.len()), Some(MAX_INPUT));
    assert!(
        a.session
            .message
            .as_ref()
            .is_some_and(|m| m.error && m.text.contains("64"))
    );
    // A paste replaces the selected pre-fill, without its line break; one too long (a
    // megabyte) is refused whole and leaves the text as it was.
    let mut b = app();
    b.update(Action::StartEdit);
    b.paste("4.25\n");
    assert_eq!(b.input.as_ref().map(|i| i.text.as_str()), Some("4.25"));
    b.paste(&"9".repeat(1 << 20));
    assert_eq!(b.input.as_ref().map(|i| i.text.as_str()), Some("4.25"));
    assert!(b.session.message.as_ref().is_some_and(|m| m.error));
    b.paste(&"0".repeat(MAX_INPUT - 4));
    assert_eq!(b.input.as_ref().map(|i| i.text.len()), Some(MAX_INPUT));
    // Not editing: a paste does nothing.
    let mut c = app();
    let before = c.session.preset.clone();
    c.paste("q");
    assert!(!c.quit && c.session.preset == before && c.input.is_none());
}

#[test]
fn zooming_out_reuses_the_outer_k_omega_curve() {
    let mut a = app();
    for i in 0..451 {
        a.apply(step(&a, Direction::Up, i));
        a.apply(step(&a, Direction::Down, i));
    }
    let n = a.session.results.level().k_omega.len();
    for pos in 0..n {
        let omega = a
            .session
            .results
            .level()
            .grid
            .omega_at(a.session.results.level().k_grid()[pos]);
        a.apply(update(
            &a,
            JobKind::KOmega,
            Report::KPoint {
                grid_index: pos,
                point: KPoint {
                    index: pos,
                    omega,
                    k: 0.5,
                    summary: [0.0; 5],
                    lambda: None,
                    warnings: vec![],
                    from_cycle: None,
                },
            },
        ));
    }
    a.update(Action::ZoomIn);
    let cmds = a.update(Action::ZoomOut);
    let k_jobs = cmds
        .iter()
        .filter(|c| {
            matches!(
                c,
                Command::Worker(Request {
                    job: Job::KOmega { .. },
                    ..
                })
            )
        })
        .count();
    assert_eq!(k_jobs, 0, "no K–ω job after zooming back out: {cmds:?}");
    assert_eq!(a.session.jobs[JobKind::KOmega], JobState::Done);
    assert!(
        a.session
            .results
            .level()
            .k_omega
            .iter()
            .all(Option::is_some)
    );
}

#[test]
fn the_picker_opens_on_the_loaded_preset_and_a_save_names_the_omega_change() {
    let mut a = app();
    a.update(Action::OpenPresets);
    let Overlay::Picker { entries, selected } = &a.overlay else {
        panic!("no picker");
    };
    assert_eq!(entries[*selected].name, "paper");
    // Loaded from the preset at ω = 5.5: the picker opens there.
    let mut b = App::new(
        Preset::builtin("omega-5.5").expect("built-in omega-5.5"),
        a.theme,
    );
    b.update(Action::OpenPresets);
    let Overlay::Picker { entries, selected } = &b.overlay else {
        panic!("no picker");
    };
    assert_eq!(entries[*selected].name, b.session.baseline.name);
    // μ and ω changed together: the saved preset has both, and its description says both.
    let mut p = a.session.preset.clone();
    p.model.mu = 0.3;
    p.model.omega = 4.5;
    a.session.set_preset(p);
    let saved = a.session.preset_to_save("mine");
    assert_eq!((saved.model.mu, saved.model.omega), (0.3, 4.5));
    assert!(
        saved.description.contains("ω 3.600 → 4.500") && saved.description.contains("μ"),
        "{}",
        saved.description
    );
}

#[test]
fn analysis_reruns_on_the_branch_once_the_sweep_reaches_the_cursor() {
    let mut a = app();
    assert!(!a.session.results.analysis.from_branch);
    let i = a.session.results.level().nearest_index(a.session.cursor());
    assert!(requests(&a.apply(step(&a, Direction::Up, i - 1))).is_empty());
    let cmds = a.apply(step(&a, Direction::Up, i));
    assert_eq!(requests(&cmds), vec!["analysis"]);
    assert!(a.session.results.analysis.from_branch);
}

#[test]
fn the_orbit_family_starts_after_both_sweeps_and_a_new_sweep_drops_it() {
    let mut a = app();
    for i in 0..451 {
        a.apply(step(&a, Direction::Up, i));
    }
    let finished = |a: &App, direction| {
        update(
            a,
            JobKind::Sweep,
            Report::SweepFinished {
                direction,
                summary: Default::default(),
            },
        )
    };
    let is_orbits = |c: &&Command| {
        matches!(
            c,
            Command::Worker(Request {
                job: Job::Orbits { .. },
                ..
            })
        )
    };
    let cmds = a.apply(finished(&a, Direction::Up));
    assert!(
        !cmds.iter().any(|c| is_orbits(&c)),
        "the down sweep is not done yet"
    );
    for i in 0..451 {
        a.apply(step(&a, Direction::Down, i));
    }
    let cmds = a.apply(finished(&a, Direction::Down));
    let Some(Command::Worker(Request {
        job: Job::Orbits {
            settings, start, ..
        },
        ..
    })) = cmds.iter().find(is_orbits)
    else {
        panic!("expected an orbit family request, got {cmds:?}");
    };
    assert_eq!((settings.from, settings.to), (2.0, 6.5));
    assert_eq!(
        *start,
        [0.6, -0.5, 0.0, 0.0],
        "the up sweep's settled state at ω = 2"
    );
    assert!(matches!(
        a.session.jobs[JobKind::Orbits],
        JobState::Running { .. }
    ));
    // The result lands in the level; after a parameter change a late one is dropped.
    let family = crate::tui::view::orbits::first_doubling_family().clone();
    a.apply(update(
        &a,
        JobKind::Orbits,
        Report::Orbits(Box::new(family.clone())),
    ));
    assert!(a.session.results.level().family.as_ref().is_some());
    let stale = update(&a, JobKind::Orbits, Report::Orbits(Box::new(family)));
    select(&mut a, "model.mu");
    let cmds = a.update(Action::Increase);
    assert!(cmds.iter().any(|c| matches!(
        c,
        Command::Worker(Request {
            job: Job::Cancel(JobKind::Orbits),
            ..
        })
    )));
    a.apply(stale);
    assert!(
        a.session.results.level().family.as_ref().is_none(),
        "a cancelled family never lands"
    );
}

#[test]
fn n_and_shift_n_jump_to_the_located_bifurcations() {
    let mut a = app();
    assert!(a.update(Action::NextBifurcation).is_empty());
    assert!(
        a.session
            .message
            .as_ref()
            .unwrap()
            .text
            .contains("not computed yet")
    );
    let family = crate::tui::view::orbits::first_doubling_family().clone();
    let pd = family
        .bifurcations
        .iter()
        .find(|b| b.kind == rubscope::orbit::BifurcationKind::PeriodDoubling)
        .map(|b| b.param)
        .unwrap();
    a.session.results.root.family = Some(family);
    // From ω = 3.6 the next point is the doubling, at its located ω (off the grid).
    let cmds = a.update(Action::NextBifurcation);
    assert_eq!(requests(&cmds), vec!["analysis"]);
    assert_eq!(a.session.cursor(), pd);
    assert!(
        a.session
            .message
            .as_ref()
            .unwrap()
            .text
            .contains("period-doubling (PD)")
    );
    let o = a.session.orbit_at_cursor().unwrap();
    let p = o.point;
    assert!(!o.solved && o.period == 1 && (p.param - pd).abs() < 0.05 && p.mu_max > 0.9);
    // Past it nothing to the right (within the family's range), back to it from the right.
    a.update(Action::CursorRight);
    a.update(Action::CursorRight);
    a.update(Action::NextBifurcation);
    assert!(a.session.message.as_ref().unwrap().error);
    a.update(Action::PrevBifurcation);
    assert_eq!(a.session.cursor(), pd);
}

#[test]
fn the_orbit_at_the_cursor_is_the_one_solved_there_once_the_analysis_has_it() {
    let mut a = app();
    a.session.results.root.family = Some(crate::tui::view::orbits::first_doubling_family().clone());
    // A cursor inside the family's range, analysed there.
    a.session.preset.model.omega = 4.55;
    a.session.results.analysis.omega = 4.55;
    let continued = a
        .session
        .orbit_at_cursor()
        .expect("the family spans the cursor");
    assert!(!continued.solved);
    let mut solved = continued.point.clone();
    solved.param = a.session.cursor();
    solved.mu_max = 0.25;
    let floquet = |f: FloquetAtPoint| Report::Floquet(Box::new(f));
    let orbit = FloquetAtPoint::Orbit {
        period: 1,
        point: solved.clone(),
    };
    a.apply(update(&a, JobKind::Analysis, floquet(orbit.clone())));
    let o = a.session.orbit_at_cursor().unwrap();
    assert!(o.solved && o.period == 1 && *o.point == solved);
    // Not periodic at the cursor: the nearest continued orbit again.
    a.apply(update(
        &a,
        JobKind::Analysis,
        floquet(FloquetAtPoint::NotPeriodic),
    ));
    assert!(!a.session.orbit_at_cursor().unwrap().solved);
    // A solve for another ω (the analysis of a cursor since moved) is not the cursor's.
    a.session.results.analysis.floquet = Some(orbit);
    a.session.results.analysis.omega = a.session.cursor() + 0.1;
    assert!(!a.session.orbit_at_cursor().unwrap().solved);
}

#[test]
fn the_cursor_names_the_motion_as_the_analysis_classes_it() {
    // The words themselves are analysis::motion's (tested there); here: λ > 0 on a section
    // that is not periodic is "chaotic" at the cursor.
    let np = Periodicity::NotPeriodic;
    let mut a = app();
    a.session.results.analysis.orbit = Some(OrbitData {
        omega: 3.6,
        phase: vec![],
        poincare: vec![],
        poincare_xy: vec![],
        xy: vec![],
        trajectory: vec![],
        periodicity: np,
        contact: Default::default(),
        contact_intervals: Vec::new(),
    });
    a.session.results.analysis.lambda = Some(0.5);
    assert_eq!(a.session.motion_at_cursor().as_deref(), Some("chaotic"));
}

#[test]
fn at_a_located_period_doubling_the_motion_says_so() {
    let mut a = app();
    a.session.results.root.family = Some(crate::tui::view::orbits::first_doubling_family().clone());
    a.update(Action::NextBifurcation);
    // The section there converges slowly (multiplier ≈ −1) and λ ≈ 0.
    let poincare: Vec<(f64, f64)> = (0..200)
        .map(|n| (1.02 + 0.01 * (-0.995f64).powi(n), -0.3))
        .collect();
    a.session.results.analysis.orbit = Some(OrbitData {
        omega: a.session.cursor(),
        phase: vec![],
        poincare,
        poincare_xy: vec![],
        xy: vec![],
        trajectory: vec![],
        periodicity: Periodicity::NotPeriodic,
        contact: Default::default(),
        contact_intervals: Vec::new(),
    });
    a.session.results.analysis.lambda = Some(-0.001);
    assert_eq!(
        a.session.motion_at_cursor().as_deref(),
        Some("at a period doubling (period-1)")
    );
    // Away from it, the section's own evidence.
    a.session.preset.model.omega += 0.01;
    assert_eq!(
        a.session.motion_at_cursor().as_deref(),
        Some("converging slowly to period-1")
    );
}

#[test]
fn failures_are_reported_not_drawn() {
    let mut a = app();
    a.apply(update(
        &a,
        JobKind::Sweep,
        Report::Failed {
            message: "simulation failed at ω = 2.0000: the state diverged".into(),
        },
    ));
    assert!(matches!(
        a.session.jobs[JobKind::Sweep],
        JobState::Failed(_)
    ));
    assert!(
        a.session
            .message
            .as_ref()
            .unwrap()
            .text
            .contains("diverged")
    );
}

#[test]
fn a_preset_with_other_parameters_restarts_the_sweeps() {
    let mut a = app();
    let mut other = Preset::builtin("omega-5.5").unwrap();
    other.model.mu = 0.3;
    let cmds = a.load_preset(other);
    assert_eq!(requests(&cmds), vec!["sweep", "analysis"]);
    assert!(
        !a.session.modified(),
        "a freshly loaded preset is not modified"
    );
}

#[test]
fn changed_parameters_are_listed_marked_and_described_on_save() {
    let mut a = app();
    assert!(!a.session.modified() && a.session.changes().is_empty());
    a.update(Action::CursorRight);
    assert!(!a.session.modified(), "moving the cursor is not a change");
    select(&mut a, "model.mu");
    a.update(Action::Increase);
    assert!(a.session.modified());
    assert_eq!(a.session.changes(), vec!["μ 0.200 → 0.210".to_string()]);
    let saved = a.session.preset_to_save("mine");
    assert_eq!(saved.name, "mine");
    assert!(
        // The cursor's move is saved too (it is the preset's ω), so it is named.
        saved
            .description
            .contains("paper with ω 3.600 → 3.610, μ 0.200 → 0.210"),
        "{}",
        saved.description
    );
    a.session.saved_as("mine");
    assert!(!a.session.modified() && a.session.preset.name == "mine");
    // An existing file: the runtime asks, and Enter on the question overwrites.
    a.input = Some(Input::prefilled(
        InputTarget::Overwrite("mine".into()),
        String::new(),
    ));
    let cmds = a.update(Action::InputConfirm);
    assert!(matches!(&cmds[..], [Command::SavePreset { name, overwrite: true }] if name == "mine"));
    a.input = Some(Input::prefilled(
        InputTarget::Overwrite("mine".into()),
        String::new(),
    ));
    assert!(a.update(Action::InputCancel).is_empty() && a.input.is_none());
}

#[test]
fn recompute_with_nothing_changed_says_so_instead_of_working() {
    let mut a = app();
    a.session.jobs = PerJob(std::array::from_fn(|_| JobState::Done));
    a.session.jobs[JobKind::Atlas] = JobState::Idle; // never opened
    assert!(a.update(Action::Recompute).is_empty());
    assert!(
        a.session
            .message
            .as_ref()
            .unwrap()
            .text
            .contains("nothing changed")
    );
    a.session.jobs[JobKind::KOmega] = JobState::Failed("diverged".into());
    a.session.jobs[JobKind::Orbits] = JobState::Done;
    assert!(
        !a.update(Action::Recompute).is_empty(),
        "a failed job is rerun"
    );
}

#[test]
fn presets_help_save_export_quit() {
    let mut a = app();
    a.update(Action::ToggleHelp);
    assert_eq!(a.mode(), Mode::Help);
    a.update(Action::Close);
    assert_eq!(a.mode(), Mode::Normal);
    a.update(Action::OpenPresets);
    assert_eq!(a.mode(), Mode::Picker);
    a.update(Action::ListDown); // paper → omega-3.6
    a.update(Action::ListDown); // → omega-4.5
    let cmds = a.update(Action::ListConfirm);
    assert_eq!(a.session.preset.name, "omega-4.5");
    assert_eq!(a.session.cursor(), 4.5);
    assert_eq!(
        requests(&cmds),
        vec!["analysis"],
        "omega-4.5 differs from paper only in ω: the sweeps are kept"
    );
    assert!(
        a.session
            .message
            .as_ref()
            .unwrap()
            .text
            .contains("cursor moved")
    );
    a.update(Action::SavePreset);
    assert_eq!(a.input.as_ref().unwrap().text, "omega-4.5-custom");
    let cmds = a.update(Action::InputConfirm);
    assert!(
        matches!(&cmds[..], [Command::SavePreset { name, overwrite: false }] if name == "omega-4.5-custom")
    );
    a.update(Action::SavePreset);
    a.input.as_mut().unwrap().text = "paper".into();
    assert!(
        a.update(Action::InputConfirm).is_empty(),
        "built-in names are reserved"
    );
    assert!(matches!(&a.update(Action::Export)[..], [Command::Export]));
    a.update(Action::Quit);
    assert!(a.quit);
}

/// The atlas request among `cmds`: (its atlas, its rows).
fn atlas_request(cmds: &[Command]) -> Option<(&rubscope::analysis::atlas::Atlas, &[usize])> {
    cmds.iter().find_map(|c| match c {
        Command::Worker(Request {
            job: Job::Atlas { atlas, rows, .. },
            ..
        }) => Some((&**atlas, rows.as_slice())),
        _ => None,
    })
}

fn atlas_row(atlas: &rubscope::analysis::atlas::Atlas, j: usize) -> AtlasRow {
    use rubscope::analysis::atlas::{Cell, CellClass};
    AtlasRow {
        index: j,
        y: atlas.grid.y.value_at(j),
        cells: (0..atlas.grid.x.count)
            .map(|i| Cell {
                x: atlas.grid.x.value_at(i),
                class: CellClass::Periodic(1 + i % 3),
                r_range: Some((1.0, 1.01)),
                lambda: None,
                k: None,
                failure: None,
                contact: None,
            })
            .collect(),
    }
}

#[test]
fn the_atlas_runs_while_shown_fitted_to_its_panel_and_its_rows_land_in_the_store() {
    let mut a = app();
    a.screen = Some((80, 24));
    assert_eq!(a.mode(), Mode::Normal);
    let cmds = a.update(Action::ToggleAtlas);
    assert_eq!(a.mode(), Mode::Atlas);
    let (atlas, rows) = atlas_request(&cmds).expect("opening the atlas starts it");
    let atlas = atlas.clone();
    // Fitted to the panel at 80×24: one cell per column, two rows per character (colour).
    let area = crate::tui::view::atlas_area(ratatui::layout::Rect::new(0, 0, 80, 24));
    let fitted = crate::tui::view::atlas::fit_panel(&atlas.grid, area, true);
    assert_eq!((atlas.grid.x.count, atlas.grid.y.count), fitted);
    assert!(fitted.0 > 30 && fitted.1 >= 8, "{fitted:?}");
    assert_eq!((atlas.grid.x.from, atlas.grid.x.to), (2.0, 6.5));
    assert_eq!(
        (
            atlas.grid.y.name.as_str(),
            atlas.grid.y.from,
            atlas.grid.y.to
        ),
        ("mu", 0.0, 0.4)
    );
    assert_eq!(rows[..2], [0, 8], "coarse to fine");
    // Its rows land in the store; a stale generation's do not.
    a.apply(update(
        &a,
        JobKind::Atlas,
        Report::AtlasRow(Box::new(atlas_row(&atlas, 8))),
    ));
    let stale = Update {
        ticket: Ticket {
            kind: JobKind::Atlas,
            generation: a.session.generations[JobKind::Atlas] - 1,
        },
        report: Report::AtlasRow(Box::new(atlas_row(&atlas, 0))),
    };
    a.apply(stale);
    let data = a.session.results.atlas.as_ref().unwrap();
    assert_eq!(data.rows_done(), 1);
    assert!(data.cell(0, 8).is_some() && data.cell(0, 0).is_none());
    // Closing stops it (idle: no CPU); reopening asks only for the missing rows.
    let cmds = a.update(Action::ToggleAtlas);
    assert_eq!(a.mode(), Mode::Normal);
    assert!(cmds.iter().any(|c| matches!(
        c,
        Command::Worker(Request {
            job: Job::Cancel(JobKind::Atlas),
            ..
        })
    )));
    let cmds = a.update(Action::ToggleAtlas);
    let (_, rows) = atlas_request(&cmds).unwrap();
    assert_eq!(rows.len(), atlas.grid.y.count - 1);
    assert!(!rows.contains(&8));
}

#[test]
fn switching_the_atlas_y_or_lambda_back_shows_the_rows_computed_before() {
    let mut a = app();
    a.screen = Some((80, 24));
    let cmds = a.update(Action::ToggleAtlas);
    let mu = atlas_request(&cmds).unwrap().0.clone();
    let ny = mu.grid.y.count;
    for j in [0, 8] {
        a.apply(update(
            &a,
            JobKind::Atlas,
            Report::AtlasRow(Box::new(atlas_row(&mu, j))),
        ));
    }
    // `y`: γ, a new atlas with nothing in; one row of it arrives.
    let cmds = a.update(Action::AtlasNextY);
    let (gamma, rows) = atlas_request(&cmds).unwrap();
    let gamma = gamma.clone();
    assert_eq!((gamma.grid.y.name.as_str(), rows.len()), ("gamma", ny));
    assert_eq!(a.session.results.atlas.as_ref().unwrap().rows_done(), 0);
    a.apply(update(
        &a,
        JobKind::Atlas,
        Report::AtlasRow(Box::new(atlas_row(&gamma, 0))),
    ));
    // Round the other y parameters back to μ: its rows at once, only the missing asked for.
    let mut cmds = Vec::new();
    for _ in 1..rubscope::session::atlas::Y_CHOICES.len() {
        cmds = a.update(Action::AtlasNextY);
    }
    let data = a.session.results.atlas.as_ref().unwrap();
    assert_eq!((data.atlas(), data.rows_done()), (&mu, 2));
    let (atlas, rows) = atlas_request(&cmds).expect("the missing rows of μ");
    assert_eq!(atlas, &mu);
    assert_eq!(rows.len(), ny - 2);
    assert!(!rows.contains(&0) && !rows.contains(&8));
    // `c` twice: λ per cell and back, the same.
    a.update(Action::AtlasLyapunov);
    assert_eq!(a.session.results.atlas.as_ref().unwrap().rows_done(), 0);
    let cmds = a.update(Action::AtlasLyapunov);
    assert_eq!(a.session.results.atlas.as_ref().unwrap().rows_done(), 2);
    assert_eq!(atlas_request(&cmds).unwrap().1.len(), ny - 2);
    // γ kept its row too.
    a.update(Action::AtlasNextY);
    assert_eq!(a.session.results.atlas.as_ref().unwrap().atlas(), &gamma);
    assert_eq!(a.session.results.atlas.as_ref().unwrap().rows_done(), 1);
    // A complete atlas switched back to: shown whole, its job done, the running one stopped.
    for _ in 1..rubscope::session::atlas::Y_CHOICES.len() {
        a.update(Action::AtlasNextY);
    }
    for j in 0..ny {
        a.apply(update(
            &a,
            JobKind::Atlas,
            Report::AtlasRow(Box::new(atlas_row(&mu, j))),
        ));
    }
    assert!(a.session.results.atlas.as_ref().unwrap().complete());
    a.update(Action::AtlasNextY);
    assert!(matches!(
        a.session.jobs[JobKind::Atlas],
        JobState::Running { .. }
    ));
    let mut cmds = Vec::new();
    for _ in 1..rubscope::session::atlas::Y_CHOICES.len() {
        cmds = a.update(Action::AtlasNextY);
    }
    assert!(a.session.results.atlas.as_ref().unwrap().complete());
    assert!(atlas_request(&cmds).is_none(), "nothing to compute");
    assert!(cmds.iter().any(|c| matches!(
        c,
        Command::Worker(Request {
            job: Job::Cancel(JobKind::Atlas),
            ..
        })
    )));
    assert_eq!(a.session.jobs[JobKind::Atlas], JobState::Done);
}

#[test]
fn a_resize_refits_a_shown_atlas_and_a_too_small_terminal_fits_nothing() {
    let mut a = app();
    // Opened while the terminal is below the minimum: no 1-column atlas.
    a.screen = Some((20, 8));
    a.update(Action::ToggleAtlas);
    let tiny = a.session.results.atlas.as_ref().unwrap().grid().clone();
    assert!(tiny.x.count > 10 && tiny.y.count > 4, "{tiny:?}");
    // Back at 80 × 24: fitted to the panel, and a new atlas job at that size.
    let cmds = a.resize(80, 24);
    let (atlas, rows) = atlas_request(&cmds).expect("a refitted atlas");
    let panel = crate::tui::view::atlas_area(ratatui::layout::Rect::new(0, 0, 80, 24));
    let fitted = crate::tui::view::atlas::fit_panel(&atlas.grid, panel, true);
    assert_eq!((atlas.grid.x.count, atlas.grid.y.count), fitted);
    assert_eq!(rows.len(), atlas.grid.y.count);
    // The same size again keeps it; a larger one refits; hidden, nothing happens.
    assert!(a.resize(80, 24).is_empty());
    let cmds = a.resize(200, 60);
    let (big, _) = atlas_request(&cmds).expect("refitted at 200 × 60");
    assert!(big.grid.x.count > atlas.grid.x.count && big.grid.y.count > atlas.grid.y.count);
    a.update(Action::ToggleAtlas);
    assert!(a.resize(120, 40).is_empty());
}

#[test]
fn the_atlas_cursor_moves_in_omega_and_y_and_enter_sets_both() {
    let mut a = app();
    a.screen = Some((80, 24));
    a.update(Action::ToggleAtlas);
    let grid = a.session.results.atlas.as_ref().unwrap().grid().clone();
    // It opens on the cell of the current parameters (ω = 3.6, μ = 0.2).
    let (i, j) = a.atlas_cursor.cell;
    assert!(
        (grid.x.value_at(i) - 3.6).abs() <= (grid.x.to - grid.x.from) / (grid.x.count - 1) as f64
    );
    assert!((grid.y.value_at(j) - 0.2).abs() <= 0.4 / (grid.y.count - 1) as f64);
    a.update(Action::AtlasMove(3, 0));
    a.update(Action::AtlasMove(0, -2));
    assert_eq!(a.atlas_cursor.cell, (i + 3, j - 2));
    let (x, y) = (grid.x.value_at(i + 3), grid.y.value_at(j - 2));
    let cmds = a.update(Action::AtlasApply);
    assert_eq!(
        (a.session.preset.model.omega, a.session.preset.model.mu),
        (x, y)
    );
    // μ changed: new sweeps and analysis on the cell's row; the atlas keeps running.
    assert_eq!(requests(&cmds), vec!["sweep", "analysis"]);
    assert!(
        a.session
            .message
            .as_ref()
            .unwrap()
            .text
            .contains("from the atlas")
    );
    // Another y parameter: γ, a new atlas.
    let (i, _) = a.atlas_cursor.cell;
    a.update(Action::AtlasMove(0, 3)); // off the current parameters' row
    let cmds = a.update(Action::AtlasNextY);
    let (atlas, _) = atlas_request(&cmds).expect("a new atlas over γ");
    assert_eq!(atlas.grid.y.name, "gamma");
    assert!(
        atlas.grid.y.from <= a.session.preset.model.gamma
            && a.session.preset.model.gamma <= atlas.grid.y.to
    );
    // The cursor goes to the new atlas's cell of the current parameters: the same ω column,
    // the row nearest γ = 0.75.
    let g = &atlas.grid;
    let (ci, cj) = a.atlas_cursor.cell;
    assert_eq!(ci, i);
    let nearest = (0..g.y.count)
        .min_by(|&p, &q| {
            let d = |j: usize| (g.y.value_at(j) - a.session.preset.model.gamma).abs();
            d(p).total_cmp(&d(q))
        })
        .unwrap();
    assert_eq!(cj, nearest, "γ rows: {} … {}", g.y.from, g.y.to);
    // λ per cell: another atlas again.
    let cmds = a.update(Action::AtlasLyapunov);
    assert!(atlas_request(&cmds).unwrap().0.lyapunov.is_some());
    // A parameter it does not vary (ζ) makes it stale: restarted, rows dropped.
    a.update(Action::ToggleAtlas);
    select(&mut a, "model.zeta");
    a.update(Action::Increase);
    assert_eq!(a.session.results.atlas.as_ref().unwrap().rows_done(), 0);
    assert_eq!(
        a.session
            .results
            .atlas
            .as_ref()
            .unwrap()
            .atlas()
            .params
            .zeta,
        a.session.preset.model.zeta
    );
}
