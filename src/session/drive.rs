//! The headless driver: a [`Session`] run to completion on the calling thread, without a
//! terminal or worker threads. `rubscope render`, `rubscope figure` and the tests compute
//! through it: the same jobs the explorer sends, the same order of results, so the data is what
//! the explorer shows.

use crate::analysis::sweep::Direction;
use crate::preset::Preset;
use crate::simulate::CancelToken;
use crate::worker::{Job, JobKind, Report, Request, run_job};

use super::{JobState, Session};

/// What a headless run computes (see [`compute`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Needs {
    /// Both continuation sweeps over the whole grid.
    pub sweeps: bool,
    /// The analysis at the cursor (orbit, spectrum, λ, 0-1 test).
    pub analysis: bool,
    /// K against ω along the followed branch.
    pub k_omega: bool,
    /// The periodic-orbit family over the range (after both sweeps; the slowest job): the
    /// continued branches and bifurcation marks of the diagram, the Floquet view's nearest orbit.
    pub orbits: bool,
    /// The chaos atlas (on its own: it needs no sweep).
    pub atlas: bool,
    /// The full-spectrum cascade over both sweeps (after them; needs `sweeps`).
    pub cascade: bool,
}

/// Compute what `needs` asks for without threads or a terminal, by the explorer's own state
/// machine: the same jobs, the same order of results, so the data is what the explorer shows.
/// `branch` is the branch the analysis and K–ω follow (the explorer's default is up); `None`
/// starts the analysis at the cursor from rest instead (without the sweeps).
///
/// When only the analysis is needed, only the followed sweep runs, and only until it has
/// reached the cursor (the analysis starts from its state there, as in the explorer).
pub fn compute(preset: Preset, branch: Option<Direction>, needs: Needs) -> Result<Session, String> {
    if branch.is_none() && (needs.sweeps || needs.k_omega) && needs.analysis {
        return Err(
            "--branch rest applies to the analysis views (phase, spectrum, pq, orbit) only".into(),
        );
    }
    if branch.is_none() && needs.k_omega {
        return Err("K–ω follows a continuation branch: use --branch up or down".into());
    }
    let mut session = Session::new(preset);
    if let Some(d) = branch {
        session.follow = d;
    }
    session.cascade_shown = needs.cascade;
    let requests = session.start();
    drive(&mut session, requests, branch, needs)?;
    Ok(session)
}

/// The analysis of `session` moved to `omega` on its followed branch, reusing its sweeps (which
/// must have passed ω): what the explorer shows after moving the cursor there.
pub fn compute_analysis_at(session: &Session, omega: f64) -> Result<Session, String> {
    let mut moved = session.clone();
    moved.preset.model.omega = omega;
    if moved.step_at_cursor().is_none() {
        return Err(format!(
            "the {} sweep has not reached ω = {omega}",
            session.follow
        ));
    }
    let requests = moved.start();
    let needs = Needs {
        analysis: true,
        ..Needs::default()
    };
    drive(&mut moved, requests, Some(session.follow), needs)?;
    Ok(moved)
}

/// Run the requests (and those their results lead to) that `needs` asks for, sweeps first.
pub fn drive(
    session: &mut Session,
    requests: Vec<Request>,
    branch: Option<Direction>,
    needs: Needs,
) -> Result<(), String> {
    use std::collections::VecDeque;
    let mut queue: VecDeque<Request> = requests.into();
    while let Some(pos) = queue
        .iter()
        .position(|c| {
            matches!(
                c,
                Request {
                    job: Job::Sweep { .. },
                    ..
                }
            )
        })
        .or(if queue.is_empty() { None } else { Some(0) })
    {
        let Some(mut request) = queue.remove(pos) else {
            continue;
        };
        // Only the newest request of each kind counts (the worker drops the others too).
        if matches!(request.job, Job::Cancel(_)) {
            continue;
        }
        let ticket = request.ticket();
        if ticket.generation != session.generations[ticket.kind] {
            continue;
        }
        // With only the analysis wanted: the followed sweep up to the cursor, unless it is there.
        let mut stop_at = None;
        let wanted = match &mut request.job {
            Job::Sweep { directions, .. } => {
                if needs.sweeps {
                    true
                } else if let (true, Some(d), None) =
                    (needs.analysis, branch, session.step_at_cursor())
                {
                    *directions = vec![d];
                    stop_at = Some((d, session.results.level().nearest_index(session.cursor())));
                    true
                } else {
                    false
                }
            }
            Job::Analysis { .. } => needs.analysis,
            Job::KOmega { .. } => needs.k_omega,
            Job::Orbits { .. } => needs.orbits,
            Job::Atlas { .. } => needs.atlas,
            Job::Cascade { .. } => needs.cascade,
            // The basins view is driven by `basins::compute` (`render basins`).
            Job::Basins { .. } | Job::Fractions { .. } => false,
            Job::Cancel(_) => false,
        };
        if !wanted {
            // Never run here: its gauge says so ("–"), not "starting 0%".
            session.jobs[ticket.kind] = JobState::Idle;
            continue;
        }
        let cancel = CancelToken::new();
        let updates = std::sync::Mutex::new(Vec::new());
        run_job(request, &cancel, &|u| {
            let reached = matches!((&u.report, stop_at), (Report::SweepStep(step), Some((d, i)))
                if step.direction == d && step.index == i);
            if let Ok(mut v) = updates.lock() {
                v.push(u);
            }
            !reached
        });
        for u in updates.into_inner().unwrap_or_default() {
            // The orbit family is drawn over the sweeps: its failure is shown (as the explorer
            // shows it), the rest stands; any other job's failure ends the run.
            if let Report::Failed { message } = &u.report
                && u.ticket.kind != JobKind::Orbits
            {
                return Err(message.clone());
            }
            queue.extend(session.apply(u));
        }
    }
    Ok(())
}
