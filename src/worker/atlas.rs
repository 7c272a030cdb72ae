//! The explorer's chaos atlas job: the cells of an ω × y atlas ([`Atlas`], the computation of
//! `rubscope atlas`) for the explorer's parameters, at a resolution fitted to the panel, rows
//! streamed as they finish.
//!
//! x is ω over the preset's sweep range; y is one of [`Y_CHOICES`] (μ by default) over a range
//! around the paper's value that always contains the current one ([`y_range`]). The atlas is
//! built by [`Atlas::of_preset`], as the command line builds it, so the explorer's rows are the
//! command line's rows for the same grid. Rows are handed to the pool coarse to fine
//! ([`row_order`]: every 8th row first, as the K–ω curve), so the map's shape appears early;
//! rows already computed are not asked for again.

use crate::analysis::atlas::{Atlas, AtlasGrid, AtlasRow, Axis};
use crate::analysis::k_sweep::coarse_to_fine;
use crate::analysis::lyapunov::LyapunovSettings;
use crate::analysis::sweep::Direction;
use crate::preset::Preset;
use crate::simulate::{CancelToken, SimError};

/// A parameter the explorer's atlas can put on its y axis, with its default range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct YChoice {
    /// The atlas's name for it (a `[model]` key).
    pub name: &'static str,
    /// How the explorer writes it.
    pub symbol: &'static str,
    /// Default range: around the paper's value (μ = 0.2, γ = 0.75, u = 0.125, ζ = 0.6,
    /// g′ = 1.962), inside the admissible range.
    pub from: f64,
    pub to: f64,
}

/// The y parameters `y` cycles through, μ first.
pub const Y_CHOICES: [YChoice; 5] = [
    YChoice {
        name: "mu",
        symbol: "μ",
        from: 0.0,
        to: 0.4,
    },
    YChoice {
        name: "gamma",
        symbol: "γ",
        from: 0.5,
        to: 1.5,
    },
    YChoice {
        name: "u",
        symbol: "u",
        from: 0.05,
        to: 0.25,
    },
    YChoice {
        name: "zeta",
        symbol: "ζ",
        from: 0.1,
        to: 1.0,
    },
    YChoice {
        name: "g",
        symbol: "g′",
        from: 0.0,
        to: 4.0,
    },
];

/// At most this many ω values per row (wider panels sample the grid).
pub const MAX_COLUMNS: usize = 400;
/// At most this many rows.
pub const MAX_ROWS: usize = 200;

/// The range of `choice` on the y axis: its default range, widened to contain `value` (the
/// explorer's current value), so that the row of the current parameters is on the map.
pub fn y_range(choice: &YChoice, value: f64) -> (f64, f64) {
    (choice.from.min(value), choice.to.max(value))
}

/// The grid of the explorer's atlas: ω over the preset's sweep range in `columns` values, the
/// y parameter over [`y_range`] in `rows` values (both clamped to 2..=[`MAX_COLUMNS`] and
/// 2..=[`MAX_ROWS`]).
pub fn grid(preset: &Preset, y: &YChoice, columns: usize, rows: usize) -> AtlasGrid {
    let value = crate::analysis::atlas::parameter(&preset.model, y.name);
    let (from, to) = y_range(y, value);
    AtlasGrid {
        x: Axis {
            name: "omega".into(),
            from: preset.sweep.from,
            to: preset.sweep.to,
            count: columns.clamp(2, MAX_COLUMNS),
        },
        y: Axis {
            name: y.name.into(),
            from,
            to,
            count: rows.clamp(2, MAX_ROWS),
        },
    }
}

/// The atlas the explorer computes over `grid` for `preset` (continued in `direction`, with λ
/// per cell when `lyapunov`): [`Atlas::of_preset`] with the default Lyapunov settings of
/// `rubscope atlas --lyapunov`. The grid's two parameters are set to the axes' starts in the
/// model (every cell overrides them), so two atlases compare equal exactly when they compute
/// the same cells: moving the cursor or applying an atlas cell does not make the atlas stale.
pub fn explorer_atlas(
    preset: &Preset,
    grid: AtlasGrid,
    direction: Direction,
    lyapunov: bool,
) -> Atlas {
    let mut atlas = Atlas::of_preset(
        preset,
        grid,
        direction,
        lyapunov.then(LyapunovSettings::default),
        false,
    );
    for axis in [&atlas.grid.x, &atlas.grid.y] {
        atlas.params = crate::analysis::atlas::set_parameter(&atlas.params, &axis.name, axis.from);
    }
    atlas
}

/// The rows still to compute, coarse to fine (every 8th row first, then the rows halfway
/// between, …), leaving out those `done`.
pub fn row_order(done: &[bool]) -> Vec<usize> {
    coarse_to_fine(done.len())
        .into_iter()
        .filter(|&j| !done[j])
        .collect()
}

/// Compute `rows` of `atlas` on `threads` threads (0: all cores), in the order given, calling
/// `on_row` with each finished row and the number of rows finished so far. Cancellation is
/// polled inside every forcing period, so a stale atlas stops within milliseconds.
pub fn run(
    atlas: &Atlas,
    rows: &[usize],
    threads: usize,
    cancel: &CancelToken,
    on_row: &(dyn Fn(AtlasRow, usize) + Sync),
) -> Result<(), SimError> {
    let done = std::sync::atomic::AtomicUsize::new(0);
    atlas.run_rows(rows, threads, cancel, &|row| {
        let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        on_row(row, d);
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_y_range_contains_the_current_value_and_every_choice_is_admissible() {
        let mu = &Y_CHOICES[0];
        assert_eq!(y_range(mu, 0.2), (0.0, 0.4));
        assert_eq!(y_range(mu, 0.7), (0.0, 0.7));
        let p = Preset::default();
        for c in &Y_CHOICES {
            let g = grid(&p, c, 50, 30);
            g.validate().unwrap();
            let v = crate::analysis::atlas::parameter(&p.model, c.name);
            assert!(g.y.from <= v && v <= g.y.to, "{}: {v}", c.name);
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

    fn quick_preset() -> Preset {
        let mut p = Preset::default();
        p.sweep.from = 3.4;
        p.sweep.to = 6.0;
        p.sweep.transient_periods = 40;
        p.sweep.record_periods = 16;
        p
    }

    fn request(atlas: Atlas, rows: Vec<usize>, threads: usize) -> crate::worker::Request {
        crate::worker::Request {
            generation: 3,
            job: crate::worker::Job::Atlas {
                atlas: Box::new(atlas),
                rows,
                threads,
            },
        }
    }

    #[test]
    fn the_job_streams_the_rows_of_the_library_atlas_under_its_ticket() {
        use crate::worker::{JobKind, Report, Ticket, run_job};
        let p = quick_preset();
        let atlas = explorer_atlas(&p, grid(&p, &Y_CHOICES[0], 4, 5), Direction::Up, false);
        let order = row_order(&[false; 5]);
        let updates = std::sync::Mutex::new(Vec::new());
        run_job(
            request(atlas.clone(), order, 2),
            &CancelToken::new(),
            &|u| {
                updates.lock().unwrap().push(u);
                true
            },
        );
        let updates = updates.into_inner().unwrap();
        let ticket = Ticket {
            kind: JobKind::Atlas,
            generation: 3,
        };
        assert!(updates.iter().all(|u| u.ticket == ticket));
        assert!(matches!(updates.last().unwrap().report, Report::Finished));
        let mut rows: Vec<AtlasRow> = updates
            .iter()
            .filter_map(|u| match &u.report {
                Report::AtlasRow(r) => Some((**r).clone()),
                _ => None,
            })
            .collect();
        rows.sort_by_key(|r| r.index);
        assert_eq!(rows.len(), 5);
        for r in &rows {
            assert_eq!(r, &atlas.row(r.index, &CancelToken::new()).unwrap());
        }
        let last_progress = updates.iter().rev().find_map(|u| match u.report {
            Report::Progress { done, total, .. } => Some((done, total)),
            _ => None,
        });
        assert_eq!(last_progress, Some((5, 5)));
    }

    #[test]
    fn a_cancelled_job_starts_no_more_rows_and_does_not_finish() {
        use crate::worker::{Report, run_job};
        let p = quick_preset();
        let atlas = explorer_atlas(&p, grid(&p, &Y_CHOICES[0], 4, 6), Direction::Up, false);
        let cancel = CancelToken::new();
        let updates = std::sync::Mutex::new(Vec::new());
        // One thread: the first finished row cancels; the other five rows never start.
        run_job(request(atlas, row_order(&[false; 6]), 1), &cancel, &|u| {
            if matches!(u.report, Report::AtlasRow(_)) {
                cancel.cancel();
            }
            updates.lock().unwrap().push(u);
            true
        });
        let updates = updates.into_inner().unwrap();
        let rows = updates
            .iter()
            .filter(|u| matches!(u.report, Report::AtlasRow(_)))
            .count();
        assert_eq!(rows, 1);
        assert!(
            !updates
                .iter()
                .any(|u| matches!(u.report, Report::Finished | Report::Failed { .. })),
            "a cancelled job reports neither an end nor a failure"
        );
        // Cancelled before it starts: no row at all.
        let cancel = CancelToken::new();
        cancel.cancel();
        let p = quick_preset();
        let atlas = explorer_atlas(&p, grid(&p, &Y_CHOICES[0], 4, 6), Direction::Up, false);
        let rows = std::sync::atomic::AtomicUsize::new(0);
        run_job(request(atlas, vec![0, 1, 2], 2), &cancel, &|u| {
            if matches!(u.report, Report::AtlasRow(_)) {
                rows.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
            true
        });
        assert_eq!(rows.into_inner(), 0);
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
}
