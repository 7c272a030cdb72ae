//! The basins job: the basin maps of a list of [`BasinProblem`]s (the explorer's coarse map,
//! then its fine one), each the computation of `rubscope basins --omega W`: the probes' seeds,
//! the rows on a pool of threads (each streamed as it finishes), then the rows assembled into
//! one [`BasinMap`] (its attractors described, fractions, entropy, integrity). Which problems,
//! in which order, is the session's policy ([`crate::session::basins`]).

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::analysis::basins::{BasinMap, BasinProblem, BasinRow, assemble};
use crate::analysis::k_sweep::coarse_to_fine;
use crate::simulate::{CancelToken, SimError};

/// What the basins job reports, stage by stage (a stage is the index of its problem).
pub trait BasinSink: Sync {
    /// Row `row` of stage `stage` is in; `done` rows of the stage so far.
    fn row(&self, stage: usize, row: BasinRow, done: usize);
    /// Stage `stage` is assembled.
    fn map(&self, stage: usize, map: BasinMap);
}

/// Map `problems` one after the other on `threads` threads (0: all cores). The rows of each go
/// coarse to fine (every 8th row first, then those between, …), so a map fills in evenly.
/// Cancellation is polled inside every forcing period: a stale job stops within milliseconds
/// and assembles nothing.
pub fn run(
    problems: &[BasinProblem],
    threads: usize,
    cancel: &CancelToken,
    sink: &dyn BasinSink,
) -> Result<(), SimError> {
    for (stage, problem) in problems.iter().enumerate() {
        let seeds = problem.seeds(cancel)?;
        let order = coarse_to_fine(problem.slice.y.count);
        let rows: Mutex<Vec<BasinRow>> = Mutex::new(Vec::with_capacity(order.len()));
        let done = AtomicUsize::new(0);
        problem.run_rows(&order, &seeds, threads, cancel, &|row| {
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Ok(mut r) = rows.lock() {
                r.push(row.clone());
            }
            sink.row(stage, row, d);
        })?;
        let rows = rows.into_inner().unwrap_or_default();
        let refs: Vec<&BasinRow> = rows.iter().collect();
        let map = assemble(problem, &refs, cancel)?;
        sink.map(stage, map);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::basins::{BasinSettings, Coord, Slice, SliceAxis};
    use crate::preset::Preset;
    use crate::worker::{Job, JobKind, Report, Request, Ticket, run_job};

    /// A tiny map at ω = 2.5 near the origin, where every start goes to the period-1 orbit.
    pub(crate) fn tiny(count: usize) -> BasinProblem {
        let p = Preset::default();
        let axis = |coord| SliceAxis {
            coord,
            from: -0.3,
            to: 0.3,
            count,
        };
        BasinProblem {
            params: p.model.with_omega(2.5),
            integrator: p.integrator,
            settings: BasinSettings::default(),
            slice: Slice {
                x: axis(Coord::X),
                y: axis(Coord::Y),
                at: [0.0; 4],
            },
        }
    }

    fn request(problems: Vec<BasinProblem>) -> Request {
        Request {
            generation: 7,
            job: Job::Basins {
                problems,
                threads: 2,
            },
        }
    }

    #[test]
    fn the_job_streams_every_row_then_the_map_of_the_library_per_stage() {
        let problems = vec![tiny(3), tiny(5)];
        let updates = Mutex::new(Vec::new());
        run_job(request(problems.clone()), &CancelToken::new(), &|u| {
            updates.lock().unwrap().push(u);
            true
        });
        let updates = updates.into_inner().unwrap();
        let ticket = Ticket {
            kind: JobKind::Basins,
            generation: 7,
        };
        assert!(updates.iter().all(|u| u.ticket == ticket));
        assert!(matches!(updates.last().unwrap().report, Report::Finished));
        for (stage, problem) in problems.iter().enumerate() {
            let mut rows: Vec<usize> = updates
                .iter()
                .filter_map(|u| match &u.report {
                    Report::BasinRow { stage: s, row } if *s == stage => Some(row.row),
                    _ => None,
                })
                .collect();
            rows.sort_unstable();
            assert_eq!(rows, (0..problem.slice.y.count).collect::<Vec<_>>());
            let map = updates
                .iter()
                .find_map(|u| match &u.report {
                    Report::BasinMap { stage: s, map } if *s == stage => Some(map),
                    _ => None,
                })
                .expect("the stage's map");
            // The same map as `rubscope basins` computes: seeds, every row, assemble.
            let cancel = CancelToken::new();
            let seeds = problem.seeds(&cancel).unwrap();
            let direct: Vec<BasinRow> = (0..problem.slice.y.count)
                .map(|j| problem.row(j, &seeds, &cancel).unwrap())
                .collect();
            let refs: Vec<&BasinRow> = direct.iter().collect();
            assert_eq!(**map, assemble(problem, &refs, &cancel).unwrap());
        }
        // The coarse stage's map arrives before any row of the fine one.
        let first_map = updates
            .iter()
            .position(|u| matches!(u.report, Report::BasinMap { stage: 0, .. }))
            .unwrap();
        let first_fine = updates
            .iter()
            .position(|u| matches!(u.report, Report::BasinRow { stage: 1, .. }))
            .unwrap();
        assert!(first_map < first_fine);
    }

    #[test]
    fn a_cancelled_job_assembles_nothing_and_does_not_finish() {
        let cancel = CancelToken::new();
        let updates = Mutex::new(Vec::new());
        run_job(request(vec![tiny(4), tiny(6)]), &cancel, &|u| {
            if matches!(u.report, Report::BasinRow { .. }) {
                cancel.cancel();
            }
            updates.lock().unwrap().push(u);
            true
        });
        let updates = updates.into_inner().unwrap();
        assert!(
            !updates.iter().any(|u| matches!(
                u.report,
                Report::BasinMap { .. } | Report::Finished | Report::Failed { .. }
            )),
            "a cancelled job reports no map, no end and no failure"
        );
        let rows = updates
            .iter()
            .filter(|u| matches!(u.report, Report::BasinRow { .. }))
            .count();
        assert!(rows <= 2, "at most the rows in flight on 2 threads: {rows}");
    }
}
