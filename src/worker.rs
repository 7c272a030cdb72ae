//! The worker layer: jobs in, results out over channels, off the UI thread.
//!
//! ```text
//!   UI ──Request{generation, job}──▶ manager thread ──spawns──▶ job threads
//!   UI ◀────────────────── Update{ticket, report} ───────────────────┘
//! ```
//!
//! There are six kinds of job — the continuation sweep, the analysis at the cursor’s ω, the
//! K–ω sweep, the periodic-orbit family ([`run_family`]) and the chaos atlas ([`atlas`]) — and at
//! most one current job of each kind. A new request of a kind cancels the running job of that kind (cooperatively: the
//! integrator polls the [`CancelToken`] every few dozen steps) and starts the new one at once,
//! without waiting for the old one to end; at most
//! [`MAX_CANCELLED_RUNNING`] cancelled jobs may still be ending. Quitting never waits on a job.
//! The manager drains every pending request before acting, so a burst of key repeats starts one
//! job, not a queue of them. Every request carries the caller's generation number and every update
//! echoes it in its [`Ticket`] (kind and generation): the caller drops updates of stale
//! generations, so a cancelled job's late results never reach its state. A failed send means the
//! receiver is gone: jobs then stop. What a job computes lives in the analysis layer (the analysis
//! at one ω is [`analyse_at`]); this module only runs it and forwards its results.

pub mod atlas;
pub mod basins;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::analysis::atlas::{Atlas, AtlasRow};
use crate::analysis::basins::fractions::{FractionProblem, FractionsAt};
use crate::analysis::basins::{BasinMap, BasinProblem, BasinRow};
use crate::analysis::cascade::{Cascade, CascadePoint};
use crate::analysis::k_sweep::{KOmega, KPoint};
pub use crate::analysis::point_analysis::{
    FloquetAtPoint, ORBIT_PERIODS, ORBIT_SAMPLES_PER_PERIOD, OrbitData, SpectrumData, ZeroOneData,
};
use crate::analysis::point_analysis::{Found, Stage, analyse_at};
use crate::analysis::run_analyses::AnalysisError;
use crate::analysis::sweep::{Direction, Sweep, SweepStep, SweepSummary};
use crate::model::{Params, Rotor, State};
use crate::orbit::continuation::FamilyProgress;
use crate::orbit::{ContinuationSettings, Family, OrbitError, OrbitSettings, run_family};
use crate::preset::Preset;
use crate::simulate::CancelToken;

/// The kinds of job; one of each runs at a time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JobKind {
    /// Continuation sweeps up and down.
    Sweep,
    /// Orbit, spectrum, Lyapunov exponent and 0-1 test at the cursor's ω.
    Analysis,
    /// K against ω.
    KOmega,
    /// The periodic-orbit family over the shown ω range (after the sweeps).
    Orbits,
    /// The chaos atlas over ω × a second parameter (while the atlas view is shown).
    Atlas,
    /// The full-spectrum cascade over the sweeps' ω (after the sweeps, while it is shown).
    Cascade,
    /// The basin maps at the cursor's ω, coarse then fine (while the basins view is shown).
    Basins,
    /// The basin fractions across the sweep's ω (on request, after the sweeps).
    Fractions,
}

impl JobKind {
    pub const ALL: [JobKind; 8] = [
        JobKind::Sweep,
        JobKind::Analysis,
        JobKind::KOmega,
        JobKind::Orbits,
        JobKind::Atlas,
        JobKind::Cascade,
        JobKind::Basins,
        JobKind::Fractions,
    ];

    /// Position in [`JobKind::ALL`] (for per-kind arrays).
    pub fn index(self) -> usize {
        match self {
            JobKind::Sweep => 0,
            JobKind::Analysis => 1,
            JobKind::KOmega => 2,
            JobKind::Orbits => 3,
            JobKind::Atlas => 4,
            JobKind::Cascade => 5,
            JobKind::Basins => 6,
            JobKind::Fractions => 7,
        }
    }
}

/// Which job a request or an update belongs to: its kind and the caller's generation number.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ticket {
    pub kind: JobKind,
    pub generation: u64,
}

/// A job to run under the caller's generation number.
#[derive(Clone, Debug)]
pub struct Request {
    pub generation: u64,
    pub job: Job,
}

/// What a [`Request`] asks for.
#[derive(Clone, Debug)]
pub enum Job {
    /// Continuation sweeps in the given directions (concurrently).
    Sweep {
        preset: Box<Preset>,
        directions: Vec<Direction>,
        /// Start states (up, down); `None`: from rest.
        starts: Option<[State; 2]>,
    },
    /// Everything shown for one ω, from `start` (the branch state, or rest).
    Analysis {
        preset: Box<Preset>,
        omega: f64,
        start: State,
    },
    /// K at each (grid index, ω, start state), in the order given.
    KOmega {
        preset: Box<Preset>,
        points: Vec<(usize, f64, State)>,
        threads: usize,
    },
    /// The periodic-orbit family of `params` continued as `settings` say, from `start` at
    /// `settings.from` ([`run_family`] with the default orbit tolerances).
    Orbits {
        params: Params,
        settings: Box<ContinuationSettings>,
        start: State,
    },
    /// The rows `rows` (y indices, computed in this order) of `atlas` on `threads` threads
    /// (0: all cores), each streamed as it finishes ([`atlas::run`]).
    Atlas {
        atlas: Box<Atlas>,
        rows: Vec<usize>,
        threads: usize,
    },
    /// The full-spectrum cascade at `points` (each from its sweep end state) on `threads`
    /// threads ([`cascade`](crate::analysis::cascade::cascade) at
    /// [`CASCADE_SPECTRUM`](crate::analysis::cascade::CASCADE_SPECTRUM)).
    Cascade {
        preset: Box<Preset>,
        points: Vec<CascadePoint>,
        threads: usize,
    },
    /// The basin maps of `problems`, one after the other (coarse, then fine), on `threads`
    /// threads, each row streamed as it finishes and each map once assembled ([`basins::run`]).
    Basins {
        problems: Vec<BasinProblem>,
        threads: usize,
    },
    /// The basin fractions of `problem`, each ω's mapper first given `extra[w]` (the sweeps'
    /// states there), on `threads` threads ([`FractionProblem::run`]).
    Fractions {
        problem: Box<FractionProblem>,
        extra: Vec<Vec<(String, State)>>,
        threads: usize,
    },
    /// Stop the job of this kind.
    Cancel(JobKind),
}

impl Job {
    /// The kind of job this is (or cancels).
    pub fn kind(&self) -> JobKind {
        match self {
            Job::Sweep { .. } => JobKind::Sweep,
            Job::Analysis { .. } => JobKind::Analysis,
            Job::KOmega { .. } => JobKind::KOmega,
            Job::Orbits { .. } => JobKind::Orbits,
            Job::Atlas { .. } => JobKind::Atlas,
            Job::Cascade { .. } => JobKind::Cascade,
            Job::Basins { .. } => JobKind::Basins,
            Job::Fractions { .. } => JobKind::Fractions,
            Job::Cancel(k) => *k,
        }
    }
}

impl Request {
    /// The request's kind and generation.
    pub fn ticket(&self) -> Ticket {
        Ticket {
            kind: self.job.kind(),
            generation: self.generation,
        }
    }

    /// Stop the job of `kind`. (A cancellation belongs to no generation: it stops whichever job
    /// of the kind runs.)
    pub fn cancel(kind: JobKind) -> Request {
        Request {
            generation: 0,
            job: Job::Cancel(kind),
        }
    }

    fn kind(&self) -> JobKind {
        self.job.kind()
    }
}

/// A result streamed back from a job, under the ticket of the request that started it.
#[derive(Clone, Debug)]
pub struct Update {
    pub ticket: Ticket,
    pub report: Report,
}

/// What an [`Update`] reports.
#[derive(Clone, Debug)]
pub enum Report {
    SweepStep(Box<SweepStep>),
    SweepFinished {
        direction: Direction,
        summary: SweepSummary,
    },
    Orbit(Box<OrbitData>),
    /// The periodic orbit solved at the analysed ω, with its multipliers.
    Floquet(Box<FloquetAtPoint>),
    Spectrum(Box<SpectrumData>),
    Lyapunov {
        omega: f64,
        lambda: f64,
    },
    ZeroOne(Box<ZeroOneData>),
    KPoint {
        grid_index: usize,
        point: KPoint,
    },
    /// The periodic-orbit family of a [`Job::Orbits`].
    Orbits(Box<Family>),
    /// One finished row of a [`Job::Atlas`].
    AtlasRow(Box<AtlasRow>),
    /// The whole cascade of a [`Job::Cascade`].
    Cascade(Box<Cascade>),
    /// One finished row of stage `stage` (the index of its problem) of a [`Job::Basins`].
    BasinRow {
        stage: usize,
        row: Box<BasinRow>,
    },
    /// The assembled map of stage `stage` of a [`Job::Basins`].
    BasinMap {
        stage: usize,
        map: Box<BasinMap>,
    },
    /// The fractions of a [`Job::Fractions`], matched across ω.
    Fractions(Vec<FractionsAt>),
    /// Progress of a long job: `done` of `total` units of what `label` names.
    Progress {
        label: &'static str,
        done: usize,
        total: usize,
    },
    /// The job ended normally.
    Finished,
    /// The job failed (e.g. the simulation diverged); the message is one line.
    Failed {
        message: String,
    },
}

/// Where updates go: any channel whose message type can wrap an [`Update`].
pub type Sink<T> = Sender<T>;

/// The manager of the job threads. Dropping it cancels every job without waiting for them.
pub struct Worker {
    requests: Option<Sender<Request>>,
    manager: Option<JoinHandle<()>>,
    /// Requests the manager has received and holds back ([`Worker::held_back`]).
    held: std::sync::Arc<AtomicUsize>,
}

/// How long [`Worker::shutdown`] waits for the manager to cancel the jobs. The manager never
/// waits on a job, so it ends at once; the bound only guards the UI against a scheduler stall.
const SHUTDOWN_WAIT: Duration = Duration::from_millis(50);

/// Cancelled jobs that may still be running (a job notices cancellation within a few steps of
/// the integrator, but a stage that does not poll may take longer). Beyond this the manager
/// holds new requests back until one of them has ended, so the cancelled threads never pile up.
pub const MAX_CANCELLED_RUNNING: usize = 6;

impl Worker {
    /// Start the manager thread; updates are sent as `T::from(update)` into `sink`.
    pub fn spawn<T: From<Update> + Send + 'static>(sink: Sink<T>) -> Worker {
        Worker::spawn_with(sink, run_job)
    }

    /// [`Worker::spawn`] with another job runner (tests use runners that ignore cancellation).
    pub fn spawn_with<T: From<Update> + Send + 'static>(sink: Sink<T>, runner: Runner) -> Worker {
        let (tx, rx) = mpsc::channel();
        let held = std::sync::Arc::new(AtomicUsize::new(0));
        let counter = held.clone();
        let manager = std::thread::Builder::new()
            .name("rubscope-worker".into())
            .spawn(move || manage(rx, sink, runner, &counter))
            .ok();
        Worker {
            requests: Some(tx),
            manager,
            held,
        }
    }

    /// How many requests the manager has received and holds back, not started, while
    /// [`MAX_CANCELLED_RUNNING`] cancelled jobs are still running (one per job kind at most).
    pub fn held_back(&self) -> usize {
        self.held.load(Ordering::SeqCst)
    }

    /// Queue a request. Returns false if the worker has stopped.
    pub fn send(&self, request: Request) -> bool {
        self.requests
            .as_ref()
            .is_some_and(|tx| tx.send(request).is_ok())
    }

    /// Cancel every job and return, without waiting for the job threads: a job stuck in a long
    /// computation must not keep the user from quitting (the process exit ends the threads). Waits
    /// at most [`SHUTDOWN_WAIT`] for the manager to pass the cancellation on.
    pub fn shutdown(&mut self) {
        self.requests = None; // the manager sees the channel close and cancels every job
        if let Some(h) = self.manager.take() {
            let deadline = Instant::now() + SHUTDOWN_WAIT;
            while !h.is_finished() && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(1));
            }
            if h.is_finished() {
                let _ = h.join();
            }
        }
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// What runs a job: [`run_job`], or a stand-in in tests.
pub type Runner = fn(Request, &CancelToken, &(dyn Fn(Update) -> bool + Sync));

struct Running {
    cancel: CancelToken,
    handle: JoinHandle<()>,
}

/// The manager loop: start, replace and cancel jobs as requests arrive, keeping `held` at the
/// number of requests held back.
fn manage<T: From<Update> + Send + 'static>(
    rx: Receiver<Request>,
    sink: Sink<T>,
    runner: Runner,
    held: &AtomicUsize,
) {
    let mut running: [Option<Running>; JobKind::ALL.len()] = Default::default();
    // Jobs that were cancelled and have not ended yet; their late updates carry old generations
    // and are dropped by the receiver.
    let mut cancelled: Vec<JoinHandle<()>> = Vec::new();
    // The newest request of each kind not started yet (held back while too many cancelled jobs
    // are still running).
    let mut pending: [Option<Request>; JobKind::ALL.len()] = Default::default();
    loop {
        let waiting = pending.iter().any(Option::is_some);
        let first = if waiting {
            match rx.recv_timeout(Duration::from_millis(5)) {
                Ok(r) => Some(r),
                Err(RecvTimeoutError::Timeout) => None,
                Err(RecvTimeoutError::Disconnected) => break,
            }
        } else {
            match rx.recv() {
                Ok(r) => Some(r),
                Err(_) => break,
            }
        };
        // Coalesce: only the newest request of each kind matters.
        if let Some(first) = first {
            let k = first.kind().index();
            pending[k] = Some(first);
            while let Ok(more) = rx.try_recv() {
                let k = more.kind().index();
                pending[k] = Some(more);
            }
        }
        for k in 0..pending.len() {
            if pending[k].is_none() {
                continue;
            }
            // Cancel the old job of this kind and let it end on its own.
            if let Some(job) = running[k].take() {
                job.cancel.cancel();
                cancelled.push(job.handle);
            }
            if matches!(
                pending[k],
                Some(Request {
                    job: Job::Cancel(_),
                    ..
                })
            ) {
                pending[k] = None;
                continue;
            }
            cancelled.retain(|h| !h.is_finished());
            if cancelled.len() >= MAX_CANCELLED_RUNNING {
                continue; // retried when a cancelled job has ended
            }
            let Some(request) = pending[k].take() else {
                continue;
            };
            let cancel = CancelToken::new();
            let token = cancel.clone();
            let sink = sink.clone();
            let handle = std::thread::Builder::new()
                .name(format!("rubscope-{:?}", request.kind()).to_lowercase())
                .spawn(move || {
                    lower_priority();
                    runner(request, &token, &|u| sink.send(T::from(u)).is_ok())
                });
            if let Ok(handle) = handle {
                running[k] = Some(Running { cancel, handle });
            }
        }
        held.store(pending.iter().flatten().count(), Ordering::SeqCst);
    }
    // Cancel, do not join: the caller is quitting.
    for job in running.into_iter().flatten() {
        job.cancel.cancel();
    }
}

/// Give the calling thread (and the threads it starts, which inherit it) a lower scheduling
/// priority, so the UI thread, the input thread and the terminal (or the SSH session) stay
/// responsive while every core computes.
fn lower_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: setpriority only reads its arguments; on Linux, PRIO_PROCESS with who = 0 sets the
    // nice value of the calling thread. A failure (e.g. a restricted sandbox) is harmless.
    unsafe {
        libc::setpriority(libc::PRIO_PROCESS, 0, 10);
    }
}

/// Run one job to completion, cancellation or failure, reporting through `send` (which returns
/// false once nobody listens; the job then cancels itself). Every update carries the request's
/// ticket.
pub fn run_job(request: Request, cancel: &CancelToken, send: &(dyn Fn(Update) -> bool + Sync)) {
    let ticket = request.ticket();
    let report = |report: Report| {
        if !send(Update { ticket, report }) {
            cancel.cancel();
        }
    };
    let outcome = match request.job {
        Job::Sweep {
            preset,
            directions,
            starts,
        } => sweep_job(&preset, &directions, starts, cancel, &report),
        Job::Analysis {
            preset,
            omega,
            start,
        } => analysis_job(&preset, omega, start, cancel, &report),
        Job::KOmega {
            preset,
            points,
            threads,
        } => k_omega_job(&preset, &points, threads, cancel, &report),
        Job::Orbits {
            params,
            settings,
            start,
        } => {
            // Its errors are the orbit solvers' (e.g. Newton failing on the first orbit).
            match orbits_job(&params, &settings, &start, cancel, &report) {
                Ok(()) => report(Report::Finished),
                Err(OrbitError::Cancelled) => {}
                Err(e) => report(Report::Failed {
                    message: format!("periodic orbits: {e}"),
                }),
            }
            return;
        }
        Job::Atlas {
            atlas,
            rows,
            threads,
        } => atlas_job(&atlas, &rows, threads, cancel, &report).map_err(AnalysisError::from),
        Job::Cascade {
            preset,
            points,
            threads,
        } => cascade_job(&preset, &points, threads, cancel, &report),
        Job::Basins { problems, threads } => {
            basins_job(&problems, threads, cancel, &report).map_err(AnalysisError::from)
        }
        Job::Fractions {
            problem,
            extra,
            threads,
        } => fractions_job(&problem, &extra, threads, cancel, &report),
        Job::Cancel(_) => return,
    };
    match outcome {
        Ok(()) => report(Report::Finished),
        Err(e) if e.is_cancelled() => {}
        Err(e) => report(Report::Failed {
            message: e.to_string(),
        }),
    }
}

fn sweep_job(
    preset: &Preset,
    directions: &[Direction],
    starts: Option<[State; 2]>,
    cancel: &CancelToken,
    report: &(dyn Fn(Report) + Sync),
) -> Result<(), AnalysisError> {
    let sweep = Sweep {
        params: preset.model,
        integrator: preset.integrator,
        settings: preset.sweep,
    };
    let starts: Vec<State> = directions
        .iter()
        .map(|&d| starts.map_or(Rotor::initial_state(), |s| s[d as usize]))
        .collect();
    let results = sweep.run_concurrently_from(directions, &starts, cancel, &|step| {
        report(Report::SweepStep(Box::new(step)))
    });
    for (&direction, r) in directions.iter().zip(results) {
        let summary = r?;
        report(Report::SweepFinished { direction, summary });
    }
    Ok(())
}

/// [`analyse_at`], each result forwarded as it is found, with progress by stage.
fn analysis_job(
    preset: &Preset,
    omega: f64,
    start: State,
    cancel: &CancelToken,
    report: &(dyn Fn(Report) + Sync),
) -> Result<(), AnalysisError> {
    let total = Stage::ALL.len();
    let progress = |label, done| report(Report::Progress { label, done, total });
    analyse_at(
        preset,
        omega,
        start,
        cancel,
        |stage| progress(stage.label(), stage as usize),
        |found| {
            report(match found {
                Found::Orbit(o) => Report::Orbit(Box::new(o.clone())),
                Found::Floquet(f) => Report::Floquet(Box::new(f.clone())),
                Found::Spectrum(s) => Report::Spectrum(Box::new(s.clone())),
                Found::Lyapunov(lambda) => Report::Lyapunov { omega, lambda },
                Found::ZeroOne(z) => Report::ZeroOne(Box::new(z.clone())),
            })
        },
    )?;
    progress("done", total);
    Ok(())
}

fn k_omega_job(
    preset: &Preset,
    points: &[(usize, f64, State)],
    threads: usize,
    cancel: &CancelToken,
    report: &(dyn Fn(Report) + Sync),
) -> Result<(), AnalysisError> {
    let job = KOmega {
        params: preset.model,
        integrator: preset.integrator,
        zero_one: preset.zero_one,
        lyapunov: None,
    };
    let list: Vec<(f64, State)> = points.iter().map(|&(_, w, s)| (w, s)).collect();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let total = list.len();
    job.run(&list, threads, cancel, &|point| {
        let grid_index = points[point.index].0;
        report(Report::KPoint { grid_index, point });
        let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        report(Report::Progress {
            label: "K–ω",
            done: d,
            total,
        });
    })
}

fn cascade_job(
    preset: &Preset,
    points: &[CascadePoint],
    threads: usize,
    cancel: &CancelToken,
    report: &(dyn Fn(Report) + Sync),
) -> Result<(), AnalysisError> {
    let progress = |done, total| {
        report(Report::Progress {
            label: "cascade",
            done,
            total,
        })
    };
    progress(0, points.len());
    let c = crate::analysis::cascade::cascade(
        &preset.model,
        &preset.integrator,
        points,
        &crate::analysis::cascade::CASCADE_SPECTRUM,
        threads,
        cancel,
        &progress,
    )?;
    report(Report::Cascade(Box::new(c)));
    Ok(())
}

fn atlas_job(
    atlas: &Atlas,
    rows: &[usize],
    threads: usize,
    cancel: &CancelToken,
    report: &(dyn Fn(Report) + Sync),
) -> Result<(), crate::simulate::SimError> {
    let total = rows.len();
    report(Report::Progress {
        label: "rows",
        done: 0,
        total,
    });
    atlas::run(atlas, rows, threads, cancel, &|row, done| {
        report(Report::AtlasRow(Box::new(row)));
        report(Report::Progress {
            label: "rows",
            done,
            total,
        });
    })
}

/// [`basins::run`], its rows, maps and progress (rows of the stage) forwarded.
fn basins_job(
    problems: &[BasinProblem],
    threads: usize,
    cancel: &CancelToken,
    report: &(dyn Fn(Report) + Sync),
) -> Result<(), crate::simulate::SimError> {
    struct Forward<'a> {
        report: &'a (dyn Fn(Report) + Sync),
        totals: Vec<usize>,
    }
    impl basins::BasinSink for Forward<'_> {
        fn row(&self, stage: usize, row: BasinRow, done: usize) {
            (self.report)(Report::BasinRow {
                stage,
                row: Box::new(row),
            });
            (self.report)(Report::Progress {
                label: if stage + 1 < self.totals.len() {
                    "coarse rows"
                } else {
                    "rows"
                },
                done,
                total: self.totals[stage],
            });
        }
        fn map(&self, stage: usize, map: BasinMap) {
            (self.report)(Report::BasinMap {
                stage,
                map: Box::new(map),
            });
        }
    }
    let sink = Forward {
        report,
        totals: problems.iter().map(|p| p.slice.y.count).collect(),
    };
    basins::run(problems, threads, cancel, &sink)
}

fn fractions_job(
    problem: &FractionProblem,
    extra: &[Vec<(String, State)>],
    threads: usize,
    cancel: &CancelToken,
    report: &(dyn Fn(Report) + Sync),
) -> Result<(), AnalysisError> {
    let total = problem.omegas.len();
    let extra = |w: usize| extra.get(w).cloned().unwrap_or_default();
    let all = problem.run(&extra, threads, cancel, &|done| {
        report(Report::Progress {
            label: "ω",
            done,
            total,
        })
    })?;
    report(Report::Fractions(all));
    Ok(())
}

fn orbits_job(
    params: &Params,
    settings: &ContinuationSettings,
    start: &State,
    cancel: &CancelToken,
    report: &(dyn Fn(Report) + Sync),
) -> Result<(), OrbitError> {
    let total = settings.max_branches;
    let family = run_family(
        params,
        start,
        None,
        settings,
        &OrbitSettings::default(),
        cancel,
        &mut |p: FamilyProgress| {
            report(Report::Progress {
                label: "branches",
                done: p.branches,
                total,
            })
        },
    )?;
    report(Report::Orbits(Box::new(family)));
    Ok(())
}

#[cfg(test)]
mod tests;
