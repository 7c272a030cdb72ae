//! The chaos atlas job: the rows of an [`Atlas`] (the computation of `rubscope atlas`), on a
//! pool of threads, each streamed as it finishes. Which atlas and which rows — the explorer's
//! grid fitted to its panel, coarse to fine — is the session's policy
//! ([`crate::session::atlas`]).

use crate::analysis::atlas::{Atlas, AtlasRow};
use crate::simulate::{CancelToken, SimError};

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
    use crate::analysis::atlas::{AtlasGrid, Axis};
    use crate::analysis::sweep::Direction;
    use crate::preset::Preset;

    /// An atlas of 4 ω × `rows` μ values over a short range, continued upwards.
    fn quick_atlas(rows: usize) -> Atlas {
        let axis = |name: &str, from, to, count| Axis {
            name: name.into(),
            from,
            to,
            count,
        };
        let grid = AtlasGrid {
            x: axis("omega", 3.4, 6.0, 4),
            y: axis("mu", 0.0, 0.4, rows),
        };
        Atlas::of_preset(&quick_preset(), grid, Direction::Up, None, false)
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
        let atlas = quick_atlas(5);
        let order = vec![0, 4, 2, 1, 3];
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
        let atlas = quick_atlas(6);
        let cancel = CancelToken::new();
        let updates = std::sync::Mutex::new(Vec::new());
        // One thread: the first finished row cancels; the other five rows never start.
        run_job(request(atlas, (0..6).collect(), 1), &cancel, &|u| {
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
        let atlas = quick_atlas(6);
        let rows = std::sync::atomic::AtomicUsize::new(0);
        run_job(request(atlas, vec![0, 1, 2], 2), &cancel, &|u| {
            if matches!(u.report, Report::AtlasRow(_)) {
                rows.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
            true
        });
        assert_eq!(rows.into_inner(), 0);
    }
}
