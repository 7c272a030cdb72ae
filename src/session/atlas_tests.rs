//! The session's atlas: rows landing, the plan after a change, the cache, the cursor, the policy.

use super::*;
use crate::analysis::atlas::CellClass;

fn row(atlas: &Atlas, j: usize, class: CellClass) -> AtlasRow {
    AtlasRow {
        index: j,
        y: atlas.grid.y.value_at(j),
        cells: (0..atlas.grid.x.count)
            .map(|i| Cell {
                x: atlas.grid.x.value_at(i),
                class,
                r_range: Some((1.0, 1.0)),
                lambda: None,
                k: None,
                failure: None,
                contact: None,
            })
            .collect(),
    }
}

fn view(nx: usize, ny: usize) -> AtlasSettings {
    AtlasSettings {
        size: (nx, ny),
        ..Default::default()
    }
}

#[test]
fn rows_land_in_place_once_and_foreign_rows_are_ignored() {
    let atlas = view(4, 10).wanted(&Preset::default(), Direction::Up);
    let mut data = AtlasData::new(atlas.clone());
    assert_eq!(data.missing_rows()[..2], [0, 8]);
    assert!(data.insert(row(&atlas, 8, CellClass::Chaotic)));
    assert!(
        !data.insert(row(&atlas, 8, CellClass::Periodic(1))),
        "twice"
    );
    assert!(
        !data.insert(row(&atlas, 10, CellClass::Chaotic)),
        "off the grid"
    );
    let mut short = row(&atlas, 2, CellClass::Chaotic);
    short.cells.pop();
    assert!(!data.insert(short), "too few cells");
    assert_eq!(data.rows_done(), 1);
    assert!(!data.complete());
    let classes: Vec<_> = data.cells().iter().map(|c| c.map(|c| c.class)).collect();
    assert_eq!(classes[8 * 4..9 * 4], [Some(CellClass::Chaotic); 4]);
    assert!(classes[..8 * 4].iter().all(Option::is_none));
    assert_eq!(data.cell(3, 8).unwrap().class, CellClass::Chaotic);
    assert!(data.cell(3, 7).is_none());
    assert!(!data.missing_rows().contains(&8));
    for j in data.missing_rows() {
        data.insert(row(&atlas, j, CellClass::Periodic(1)));
    }
    assert!(data.complete());
    let order: Vec<usize> = data.rows().map(|r| r.index).collect();
    assert_eq!(order, (0..10).collect::<Vec<_>>());
}

#[test]
fn the_cursor_maps_to_the_cells_omega_and_y_and_applies_both() {
    let preset = Preset::default(); // ω = 3.6, μ = 0.2, sweep 2 … 6.5
    let mut v = view(10, 5); // ω 2, 2.5, …, 6.5; μ 0, 0.1, …, 0.4
    let mut c = AtlasCursor::default();
    let g = v.wanted(&preset, Direction::Up).grid;
    c.place(&g, &preset);
    // ω = 3.6 is nearest 3.5 (index 3); μ = 0.2 is index 2.
    assert_eq!(c.cell, (3, 2));
    assert_eq!(c.at(&g), (3.5, 0.2));
    c.move_by(&g, 2, 1);
    // μ of row 3 as the grid computes it (0 + 3 · 0.1, one rounding above 0.3).
    assert_eq!(c.at(&g), (4.5, g.y.value_at(3)));
    assert!((g.y.value_at(3) - 0.3).abs() < 1e-15);
    c.move_by(&g, 100, -100);
    assert_eq!(c.cell, (9, 0));
    assert_eq!(c.at(&g), (6.5, 0.0));
    let p = c.apply(&g, &preset).unwrap();
    assert_eq!((p.model.omega, p.model.mu), (6.5, 0.0));
    assert_eq!(p.model.gamma, preset.model.gamma);
    // Applying a cell does not change the atlas: its rows stay valid.
    assert_eq!(
        v.wanted(&p, Direction::Up),
        v.wanted(&preset, Direction::Up)
    );
    // Another y parameter: γ, the cursor's row is γ's.
    v.next_y();
    assert_eq!(v.choice().param.name(), "gamma");
    let g = v.wanted(&preset, Direction::Up).grid;
    assert_eq!(g.y.name, "gamma");
    c.place(&g, &preset);
    c.move_by(&g, 0, 1);
    let p = c.apply(&g, &preset).unwrap();
    assert_eq!(p.model.gamma, g.y.value_at(c.cell.1));
    assert_eq!(p.model.mu, preset.model.mu);
}

#[test]
fn the_job_runs_only_while_shown_resumes_missing_rows_and_restarts_when_stale() {
    let p = Preset::default();
    let mut v = view(6, 12);
    let mut data = None;
    let mut kept = AtlasCache::default();
    // Closed: nothing runs, but the data is ready for the view (and the cursor placed).
    assert_eq!(
        v.plan(&mut data, &mut kept, &p, Direction::Up, false),
        Plan::Keep
    );
    assert_eq!(data.as_ref().unwrap().rows_done(), 0);
    let mut c = AtlasCursor::default();
    c.place(data.as_ref().unwrap().grid(), &p);
    assert_eq!(c.cell, (2, 6)); // ω 3.6 → 3.8 of 2, 2.9, 3.8, …; μ 0.2 → 0.218
    v.shown = true;
    let Plan::Start { atlas, rows } = v.plan(&mut data, &mut kept, &p, Direction::Up, false) else {
        panic!("opening starts the atlas");
    };
    assert_eq!(rows[..2], [0, 8]);
    assert_eq!(rows.len(), 12);
    // While it runs, a change that keeps the atlas (the cursor's ω, μ) changes nothing.
    let mut q = p.clone();
    q.model.omega = 5.0;
    q.model.mu = 0.1;
    assert_eq!(
        v.plan(&mut data, &mut kept, &q, Direction::Up, true),
        Plan::Keep
    );
    data.as_mut()
        .unwrap()
        .insert(row(&atlas, 0, CellClass::Chaotic));
    data.as_mut()
        .unwrap()
        .insert(row(&atlas, 8, CellClass::Chaotic));
    // Closing stops it, keeping the rows; reopening asks only for the missing ones.
    v.shown = false;
    assert_eq!(
        v.plan(&mut data, &mut kept, &q, Direction::Up, true),
        Plan::Stop
    );
    v.shown = true;
    let Plan::Start { rows, .. } = v.plan(&mut data, &mut kept, &q, Direction::Up, false) else {
        panic!("reopening resumes");
    };
    assert_eq!(rows.len(), 10);
    assert!(!rows.contains(&0) && !rows.contains(&8));
    // Another γ: a new atlas from scratch, which replaces the running job.
    let mut g = q.clone();
    g.model.gamma = 1.1;
    let Plan::Start { atlas, rows } = v.plan(&mut data, &mut kept, &g, Direction::Up, true) else {
        panic!("a stale atlas restarts");
    };
    assert_eq!(rows.len(), 12);
    assert_eq!(atlas.params.gamma, 1.1);
    assert_eq!(data.as_ref().unwrap().rows_done(), 0);
    // Complete: nothing to run, ever (idle is idle).
    for j in 0..12 {
        data.as_mut()
            .unwrap()
            .insert(row(&atlas, j, CellClass::Periodic(1)));
    }
    assert_eq!(
        v.plan(&mut data, &mut kept, &g, Direction::Up, false),
        Plan::Keep
    );
}

#[test]
fn the_cache_keeps_the_last_atlases_with_rows_once_each() {
    let p = Preset::default();
    let mut kept = AtlasCache::default();
    // One atlas per γ: different parameters, so different atlases of one grid.
    let atlas = |k: usize| {
        let mut q = p.clone();
        q.model.gamma = 0.5 + 0.05 * k as f64;
        view(4, 6).wanted(&q, Direction::Up)
    };
    let with_row = |k: usize, j: usize| {
        let a = atlas(k);
        let mut d = AtlasData::new(a.clone());
        d.insert(row(&a, j, CellClass::Chaotic));
        d
    };
    kept.keep(AtlasData::new(atlas(0)));
    assert!(kept.take(&atlas(0)).is_none(), "no rows: nothing to keep");
    kept.keep(with_row(0, 1));
    kept.keep(with_row(0, 2)); // the same atlas again: replaces the first copy
    let back = kept.take(&atlas(0)).unwrap();
    assert_eq!(back.rows().map(|r| r.index).collect::<Vec<_>>(), [2]);
    assert!(kept.take(&atlas(0)).is_none(), "taken out");
    // Beyond the capacity the oldest goes.
    for k in 0..=AtlasCache::CAPACITY {
        kept.keep(with_row(k, 0));
    }
    assert!(kept.take(&atlas(0)).is_none(), "the oldest was dropped");
    for k in 1..=AtlasCache::CAPACITY {
        assert!(kept.take(&atlas(k)).is_some(), "atlas {k} is kept");
    }
}

#[test]
fn switching_back_to_an_atlas_shows_its_rows_and_computes_only_the_missing() {
    let p = Preset::default();
    let mut v = view(6, 12);
    v.shown = true;
    let (mut data, mut kept) = (None, AtlasCache::default());
    let Plan::Start { atlas: mu, .. } = v.plan(&mut data, &mut kept, &p, Direction::Up, false)
    else {
        panic!("opening starts the atlas");
    };
    for j in [0, 8] {
        data.as_mut()
            .unwrap()
            .insert(row(&mu, j, CellClass::Chaotic));
    }
    // γ while μ's job runs: a new atlas, from scratch.
    v.next_y();
    let Plan::Start { atlas: gamma, rows } = v.plan(&mut data, &mut kept, &p, Direction::Up, true)
    else {
        panic!("another y parameter starts another atlas");
    };
    assert_eq!((gamma.grid.y.name.as_str(), rows.len()), ("gamma", 12));
    // Back to μ: its two rows at once, the ten others to compute.
    while v.choice().param.name() != "mu" {
        v.next_y();
    }
    let Plan::Start { atlas, rows } = v.plan(&mut data, &mut kept, &p, Direction::Up, true) else {
        panic!("the missing rows of μ's atlas");
    };
    assert_eq!(atlas, mu);
    assert_eq!(data.as_ref().unwrap().rows_done(), 2);
    assert_eq!(rows.len(), 10);
    assert!(!rows.contains(&0) && !rows.contains(&8));
    // Complete, then λ on and off again: nothing to compute, a running job is stopped.
    for j in rows {
        data.as_mut()
            .unwrap()
            .insert(row(&mu, j, CellClass::Chaotic));
    }
    v.lyapunov = true;
    assert!(matches!(
        v.plan(&mut data, &mut kept, &p, Direction::Up, false),
        Plan::Start { .. }
    ));
    v.lyapunov = false;
    assert_eq!(
        v.plan(&mut data, &mut kept, &p, Direction::Up, true),
        Plan::Complete
    );
    assert!(data.as_ref().unwrap().complete());
    // Another parameter and back: the same.
    let mut q = p.clone();
    q.model.zeta = 0.5;
    assert!(matches!(
        v.plan(&mut data, &mut kept, &q, Direction::Up, false),
        Plan::Start { .. }
    ));
    assert_eq!(
        v.plan(&mut data, &mut kept, &p, Direction::Up, false),
        Plan::Complete
    );
}

#[test]
fn what_the_atlas_computes_changes_with_the_model_the_branch_lambda_and_size() {
    let p = Preset::default();
    let v = view(10, 5);
    let base = v.wanted(&p, Direction::Up);
    let mut q = p.clone();
    q.model.gamma = 1.0;
    assert_ne!(v.wanted(&q, Direction::Up), base);
    assert_ne!(v.wanted(&p, Direction::Down), base);
    let with_lambda = AtlasSettings {
        lyapunov: true,
        ..v.clone()
    };
    assert!(with_lambda.wanted(&p, Direction::Up).lyapunov.is_some());
    assert_ne!(view(12, 5).wanted(&p, Direction::Up), base);
}

#[test]
fn the_y_range_contains_the_current_value_and_every_choice_is_admissible() {
    let mu = &Y_CHOICES[0];
    assert_eq!(y_range(mu, 0.2), (0.0, 0.4));
    assert_eq!(y_range(mu, 0.7), (0.0, 0.7));
    let p = Preset::default();
    for c in &Y_CHOICES {
        let g = grid(&p, c, 50, 30);
        g.validate().unwrap();
        let v = c.param.get(&p.model);
        assert!(g.y.from <= v && v <= g.y.to, "{}: {v}", c.param);
    }
    let g = grid(&p, mu, 1, 10_000);
    assert_eq!((g.x.count, g.y.count), (2, MAX_ROWS));
    assert_eq!((g.x.from, g.x.to), (p.sweep.from, p.sweep.to));
}

#[test]
fn rows_go_coarse_to_fine_without_those_done() {
    let mut done = vec![false; 20];
    assert_eq!(&row_order(&done)[..3], &[0, 8, 16]);
    done[8] = true;
    done[3] = true;
    let order = row_order(&done);
    assert_eq!(order.len(), 18);
    assert_eq!(&order[..3], &[0, 16, 4]);
    assert!(!order.contains(&8) && !order.contains(&3));
}

#[test]
fn the_atlas_does_not_depend_on_the_cursor_or_the_y_value() {
    let p = Preset::default();
    let g = grid(&p, &Y_CHOICES[0], 10, 10);
    let mut q = p.clone();
    q.model.omega = 5.1;
    q.model.mu = 0.3;
    assert_eq!(
        explorer_atlas(&p, g.clone(), Direction::Up, false),
        explorer_atlas(&q, g.clone(), Direction::Up, false)
    );
    q.model.gamma = 1.0;
    assert_ne!(
        explorer_atlas(&p, g.clone(), Direction::Up, false),
        explorer_atlas(&q, g, Direction::Up, false)
    );
}

#[test]
fn the_field_cycles_through_all_and_changes_nothing_computed() {
    use crate::analysis::atlas::AtlasField;
    let p = Preset::default();
    let mut v = view(6, 12);
    v.shown = true;
    let mut data = None;
    let mut kept = AtlasCache::default();
    let Plan::Start { .. } = v.plan(&mut data, &mut kept, &p, Direction::Up, false) else {
        panic!("opening starts the atlas");
    };
    let mut seen = vec![v.field];
    for _ in 0..AtlasField::ALL.len() {
        v.next_field();
        // Running on the same atlas: nothing to start or stop, the rows stay.
        assert_eq!(
            v.plan(&mut data, &mut kept, &p, Direction::Up, true),
            Plan::Keep,
            "{:?}",
            v.field
        );
        seen.push(v.field);
    }
    assert_eq!(seen[0], AtlasField::Class);
    assert_eq!(seen.last(), Some(&AtlasField::Class), "round");
    assert_eq!(seen[..5], AtlasField::ALL);
    assert_eq!(
        v.wanted(&p, Direction::Up),
        view(6, 12).wanted(&p, Direction::Up)
    );
}
