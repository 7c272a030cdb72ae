//! The worker layer: jobs in, results out over channels, off the UI thread.
//!
//! ```text
//!   UI ──Request{generation, job}──▶ manager thread ──spawns──▶ job threads
//!   UI ◀────────────────── Update{ticket, report} ───────────────────┘
//! ```
//!
//! There are three kinds of job — the continuation sweep, the analysis at the cursor's ω and the
//! K–ω sweep — and at most one job of each kind runs. A new request of a kind cancels the running
//! job of that kind (cooperatively: the job polls its [`CancelToken`] every forcing period). The
//! manager drains every pending request before acting, so a burst of key repeats starts one job,
//! not a queue of them. Every request carries the caller's generation number and every update
//! echoes it in its [`Ticket`] (kind and generation): the caller drops updates of stale
//! generations, so a cancelled job's late results never reach its state. A failed send means the
//! receiver is gone: jobs then stop. What a job computes lives in the analysis layer (the analysis
//! at one ω is [`analyse_at`]); this module only runs it and forwards its results.

use std::sync::mpsc::{self, Receiver, Sender};
use std::thread::JoinHandle;

use crate::analysis::k_sweep::{KOmega, KPoint};
use crate::analysis::point::{Found, Stage, analyse_at};
pub use crate::analysis::point::{
    ORBIT_PERIODS, ORBIT_SAMPLES_PER_PERIOD, OrbitData, SpectrumData, ZeroOneData,
};
use crate::analysis::rotor::AnalysisError;
use crate::analysis::sweep::{Direction, Sweep, SweepStep, SweepSummary};
use crate::model::{Rotor, State};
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
}

impl JobKind {
    pub const ALL: [JobKind; 3] = [JobKind::Sweep, JobKind::Analysis, JobKind::KOmega];

    /// Position in [`JobKind::ALL`] (for per-kind arrays).
    pub fn index(self) -> usize {
        match self {
            JobKind::Sweep => 0,
            JobKind::Analysis => 1,
            JobKind::KOmega => 2,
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

/// The manager of the job threads. Dropping it cancels every job and joins the threads.
pub struct Worker {
    requests: Option<Sender<Request>>,
    manager: Option<JoinHandle<()>>,
}

impl Worker {
    /// Start the manager thread; updates are sent as `T::from(update)` into `sink`.
    pub fn spawn<T: From<Update> + Send + 'static>(sink: Sink<T>) -> Worker {
        let (tx, rx) = mpsc::channel();
        let manager = std::thread::Builder::new()
            .name("rubscope-worker".into())
            .spawn(move || manage(rx, sink))
            .ok();
        Worker {
            requests: Some(tx),
            manager,
        }
    }

    /// Queue a request. Returns false if the worker has stopped.
    pub fn send(&self, request: Request) -> bool {
        self.requests
            .as_ref()
            .is_some_and(|tx| tx.send(request).is_ok())
    }

    /// Cancel every job and wait for the threads to end.
    pub fn shutdown(&mut self) {
        self.requests = None; // the manager sees the channel close, cancels and joins
        if let Some(h) = self.manager.take() {
            let _ = h.join();
        }
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        self.shutdown();
    }
}

struct Running {
    cancel: CancelToken,
    handle: JoinHandle<()>,
}

fn manage<T: From<Update> + Send + 'static>(rx: Receiver<Request>, sink: Sink<T>) {
    let mut running: [Option<Running>; 3] = [None, None, None];
    while let Ok(first) = rx.recv() {
        // Coalesce: only the newest request of each kind matters.
        let mut latest: [Option<Request>; 3] = [None, None, None];
        let k = first.kind().index();
        latest[k] = Some(first);
        while let Ok(more) = rx.try_recv() {
            let k = more.kind().index();
            latest[k] = Some(more);
        }
        for (k, request) in latest.into_iter().enumerate() {
            let Some(request) = request else { continue };
            if let Some(job) = running[k].take() {
                job.cancel.cancel();
                // Joining keeps at most one thread per kind alive; a job notices the
                // cancellation within one forcing period.
                let _ = job.handle.join();
            }
            if matches!(request.job, Job::Cancel(_)) {
                continue;
            }
            let cancel = CancelToken::new();
            let token = cancel.clone();
            let sink = sink.clone();
            let handle = std::thread::Builder::new()
                .name(format!("rubscope-{:?}", request.kind()).to_lowercase())
                .spawn(move || {
                    lower_priority();
                    run_job(request, &token, &|u| sink.send(T::from(u)).is_ok())
                });
            if let Ok(handle) = handle {
                running[k] = Some(Running { cancel, handle });
            }
        }
    }
    for job in running.into_iter().flatten() {
        job.cancel.cancel();
        let _ = job.handle.join();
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn quick_preset() -> Preset {
        let mut p = Preset::default();
        p.sweep.from = 3.6;
        p.sweep.to = 3.8;
        p.sweep.steps = 5;
        p.sweep.transient_periods = 20;
        p.sweep.record_periods = 5;
        p.zero_one.samples = 3000;
        p.zero_one.n_cut = 300;
        p.zero_one.c_count = 8;
        p.zero_one.transient_periods = 10;
        p
    }

    #[test]
    fn a_new_request_cancels_the_old_generation() {
        let (tx, rx) = mpsc::channel::<Update>();
        let mut worker = Worker::spawn(tx);
        let mut slow = Preset::default(); // 451 steps: will not finish before being replaced
        slow.sweep.transient_periods = 100_000;
        slow.sweep.settle_tolerance = 0.0;
        assert!(worker.send(Request {
            generation: 1,
            job: Job::Sweep {
                preset: Box::new(slow),
                directions: vec![Direction::Up],
                starts: None,
            },
        }));
        std::thread::sleep(Duration::from_millis(50));
        assert!(worker.send(Request {
            generation: 2,
            job: Job::Sweep {
                preset: Box::new(quick_preset()),
                directions: Direction::BOTH.to_vec(),
                starts: None,
            },
        }));
        let mut steps = 0;
        let mut finished = false;
        while let Ok(u) = rx.recv_timeout(Duration::from_secs(30)) {
            let Ticket { kind, generation } = u.ticket;
            assert_eq!(kind, JobKind::Sweep);
            assert_eq!(
                generation, 2,
                "generation 1 was cancelled before its first step"
            );
            match u.report {
                Report::SweepStep(_) => steps += 1,
                Report::Finished => {
                    finished = true;
                    break;
                }
                Report::Failed { message } => panic!("{message}"),
                _ => {}
            }
        }
        assert!(finished);
        assert_eq!(steps, 10, "5 ω values in each direction");
        worker.shutdown();
    }

    #[test]
    fn bursts_of_requests_are_coalesced() {
        let (tx, rx) = mpsc::channel::<Update>();
        let (rtx, rrx) = mpsc::channel();
        // Queue twenty analyses before the manager runs, then let it go.
        for g in 1..=20 {
            rtx.send(Request {
                generation: g,
                job: Job::Analysis {
                    preset: Box::new(quick_preset()),
                    omega: 3.6,
                    start: [0.0; 4],
                },
            })
            .unwrap();
        }
        let manager = std::thread::spawn(move || manage(rrx, tx));
        let mut generations = std::collections::BTreeSet::new();
        while let Ok(u) = rx.recv_timeout(Duration::from_secs(30)) {
            generations.insert(u.ticket.generation);
            if let Report::Finished = u.report {
                break;
            }
        }
        drop(rtx);
        manager.join().unwrap();
        assert_eq!(generations.into_iter().collect::<Vec<_>>(), vec![20]);
    }

    #[test]
    fn analysis_streams_every_result_and_shuts_down_cleanly() {
        let (tx, rx) = mpsc::channel::<Update>();
        let mut worker = Worker::spawn(tx);
        worker.send(Request {
            generation: 7,
            job: Job::Analysis {
                preset: Box::new(quick_preset()),
                omega: 3.6,
                start: [0.0; 4],
            },
        });
        let mut seen = (false, false, false, false);
        while let Ok(u) = rx.recv_timeout(Duration::from_secs(30)) {
            assert_eq!(
                u.ticket,
                Ticket {
                    kind: JobKind::Analysis,
                    generation: 7
                }
            );
            match u.report {
                Report::Orbit(data) => {
                    assert!(!data.phase.is_empty());
                    assert_eq!(data.poincare.len(), 5);
                    seen.0 = true
                }
                Report::Spectrum(_) => seen.1 = true,
                Report::Lyapunov { lambda, .. } => {
                    assert!(lambda < 0.0, "ω = 3.6 is regular: λ = {lambda}");
                    seen.2 = true
                }
                Report::ZeroOne(_) => seen.3 = true,
                Report::Finished => break,
                Report::Failed { message } => panic!("{message}"),
                _ => {}
            }
        }
        assert_eq!(seen, (true, true, true, true));
        // Start a long job and quit: shutdown must return promptly.
        let mut slow = Preset::default();
        slow.sweep.transient_periods = 1_000_000;
        slow.sweep.settle_tolerance = 0.0;
        worker.send(Request {
            generation: 8,
            job: Job::Sweep {
                preset: Box::new(slow),
                directions: vec![Direction::Up],
                starts: None,
            },
        });
        std::thread::sleep(Duration::from_millis(20));
        let t0 = std::time::Instant::now();
        worker.shutdown();
        assert!(t0.elapsed() < Duration::from_secs(2));
    }
}
