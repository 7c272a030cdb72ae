//! The worker layer: jobs in, results out over channels, off the UI thread.
//!
//! ```text
//!   UI ──Request{kind, generation}──▶ manager thread ──spawns──▶ job threads
//!   UI ◀──────────────── Update{kind, generation} ──────────────────┘
//! ```
//!
//! There are three kinds of job — the continuation sweep, the analysis at the cursor's ω and the
//! K–ω sweep — and at most one current job of each kind. A new request of a kind cancels the
//! running job of that kind (cooperatively: the integrator polls the [`CancelToken`] every few
//! dozen steps) and starts the new one at once, without waiting for the old one to end; at most
//! [`MAX_CANCELLED_RUNNING`] cancelled jobs may still be ending. Quitting never waits on a job.
//! The manager drains every pending request before acting, so a burst of key repeats starts one
//! job, not a queue of them. Every request carries the caller's generation number and every update
//! echoes it: the caller drops updates of stale generations, so a cancelled job's late results
//! never reach its state. A failed send means the receiver is gone: jobs then stop.

use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::analysis::k_sweep::{KOmega, KPoint};
use crate::analysis::lyapunov::LyapunovSettings;
use crate::analysis::poincare::{DEFAULT_TOLERANCE, Periodicity, PoincareSection};
use crate::analysis::rotor::{
    AnalysisError, SpectrumSettings, lyapunov_of_rotor, spectrum_of_r, zero_one_of_r,
};
use crate::analysis::sweep::{Direction, Sweep, SweepStep, SweepSummary};
use crate::analysis::zero_one::{self, ZeroOneError};
use crate::model::{Polar, Rotor, State};
use crate::preset::Preset;
use crate::simulate::{CancelToken, Simulation};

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

/// A job to run.
#[derive(Clone, Debug)]
pub enum Request {
    /// Continuation sweeps in the given directions (concurrently).
    Sweep {
        generation: u64,
        preset: Box<Preset>,
        directions: Vec<Direction>,
        /// Start states (up, down); `None`: from rest.
        starts: Option<[State; 2]>,
    },
    /// Everything shown for one ω, from `start` (the branch state, or rest).
    Analysis {
        generation: u64,
        preset: Box<Preset>,
        omega: f64,
        start: State,
    },
    /// K at each (grid index, ω, start state), in the order given.
    KOmega {
        generation: u64,
        preset: Box<Preset>,
        points: Vec<(usize, f64, State)>,
        threads: usize,
    },
    /// Stop the job of this kind.
    Cancel(JobKind),
}

impl Request {
    fn kind(&self) -> JobKind {
        match self {
            Request::Sweep { .. } => JobKind::Sweep,
            Request::Analysis { .. } => JobKind::Analysis,
            Request::KOmega { .. } => JobKind::KOmega,
            Request::Cancel(k) => *k,
        }
    }
}

/// The orbit at one ω: phase portrait, stroboscopic points and the (x, y) path.
#[derive(Clone, Debug, PartialEq)]
pub struct OrbitData {
    pub omega: f64,
    /// (r, ṙ) samples along the orbit.
    pub phase: Vec<(f64, f64)>,
    /// (r, ṙ) at t = t₀ + kT.
    pub poincare: Vec<(f64, f64)>,
    /// (x, y) samples along the orbit.
    pub xy: Vec<(f64, f64)>,
    pub periodicity: Periodicity,
}

/// The spectrum of r(t) at one ω.
#[derive(Clone, Debug, PartialEq)]
pub struct SpectrumData {
    pub omega: f64,
    /// (frequency in multiples of the forcing frequency ω/2π, amplitude).
    pub points: Vec<(f64, f64)>,
    /// The largest peaks as (f/f_ω, amplitude), largest first.
    pub peaks: Vec<(f64, f64)>,
    /// Fraction of power outside the largest peaks (≈0 discrete, large broadband).
    pub broadband: f64,
}

/// The 0-1 test at one ω.
#[derive(Clone, Debug, PartialEq)]
pub struct ZeroOneData {
    pub omega: f64,
    /// Median K over the random c.
    pub k: f64,
    /// min, q1, median, q3, max of K_c.
    pub summary: [f64; 5],
    /// The c of the plotted walk and M_c.
    pub c: f64,
    /// The p–q walk at c.
    pub pq: Vec<(f64, f64)>,
    /// (n, M_c(n)) at c.
    pub mc: Vec<(f64, f64)>,
    /// K'_c = ln M_c(n_cut)/ln n_cut at c.
    pub k_loglog: f64,
    pub warnings: Vec<String>,
}

/// A result streamed back from a job.
#[derive(Clone, Debug)]
pub enum Update {
    SweepStep {
        generation: u64,
        step: Box<SweepStep>,
    },
    SweepFinished {
        generation: u64,
        direction: Direction,
        summary: SweepSummary,
    },
    Orbit {
        generation: u64,
        data: Box<OrbitData>,
    },
    Spectrum {
        generation: u64,
        data: Box<SpectrumData>,
    },
    Lyapunov {
        generation: u64,
        omega: f64,
        lambda: f64,
    },
    ZeroOne {
        generation: u64,
        data: Box<ZeroOneData>,
    },
    KPoint {
        generation: u64,
        grid_index: usize,
        point: KPoint,
    },
    /// Progress of a long job: `done` of `total` units of what `label` names.
    Progress {
        kind: JobKind,
        generation: u64,
        label: &'static str,
        done: usize,
        total: usize,
    },
    /// The job ended normally.
    Finished { kind: JobKind, generation: u64 },
    /// The job failed (e.g. the simulation diverged); the message is one line.
    Failed {
        kind: JobKind,
        generation: u64,
        message: String,
    },
}

impl Update {
    /// The job kind and generation this update belongs to.
    pub fn ticket(&self) -> (JobKind, u64) {
        match self {
            Update::SweepStep { generation, .. } | Update::SweepFinished { generation, .. } => {
                (JobKind::Sweep, *generation)
            }
            Update::Orbit { generation, .. }
            | Update::Spectrum { generation, .. }
            | Update::Lyapunov { generation, .. }
            | Update::ZeroOne { generation, .. } => (JobKind::Analysis, *generation),
            Update::KPoint { generation, .. } => (JobKind::KOmega, *generation),
            Update::Progress {
                kind, generation, ..
            }
            | Update::Finished { kind, generation }
            | Update::Failed {
                kind, generation, ..
            } => (*kind, *generation),
        }
    }
}

/// Where updates go: any channel whose message type can wrap an [`Update`].
pub type Sink<T> = Sender<T>;

/// The manager of the job threads. Dropping it cancels every job without waiting for them.
pub struct Worker {
    requests: Option<Sender<Request>>,
    manager: Option<JoinHandle<()>>,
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
        let manager = std::thread::Builder::new()
            .name("rubscope-worker".into())
            .spawn(move || manage(rx, sink, runner))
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

fn manage<T: From<Update> + Send + 'static>(rx: Receiver<Request>, sink: Sink<T>, runner: Runner) {
    let mut running: [Option<Running>; 3] = [None, None, None];
    // Jobs that were cancelled and have not ended yet; their late updates carry old generations
    // and are dropped by the receiver.
    let mut cancelled: Vec<JoinHandle<()>> = Vec::new();
    // The newest request of each kind not started yet (held back while too many cancelled jobs
    // are still running).
    let mut pending: [Option<Request>; 3] = [None, None, None];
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
            if matches!(pending[k], Some(Request::Cancel(_))) {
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
/// false once nobody listens; the job then cancels itself).
pub fn run_job(request: Request, cancel: &CancelToken, send: &(dyn Fn(Update) -> bool + Sync)) {
    let send_or_cancel = |u: Update| {
        if !send(u) {
            cancel.cancel();
        }
    };
    let kind = request.kind();
    let (generation, outcome) = match request {
        Request::Sweep {
            generation,
            preset,
            directions,
            starts,
        } => (
            generation,
            sweep_job(
                generation,
                &preset,
                &directions,
                starts,
                cancel,
                &send_or_cancel,
            ),
        ),
        Request::Analysis {
            generation,
            preset,
            omega,
            start,
        } => (
            generation,
            analysis_job(generation, &preset, omega, start, cancel, &send_or_cancel),
        ),
        Request::KOmega {
            generation,
            preset,
            points,
            threads,
        } => (
            generation,
            k_omega_job(
                generation,
                &preset,
                &points,
                threads,
                cancel,
                &send_or_cancel,
            ),
        ),
        Request::Cancel(_) => return,
    };
    match outcome {
        Ok(()) => send_or_cancel(Update::Finished { kind, generation }),
        Err(e) if e.is_cancelled() => {}
        Err(e) => send_or_cancel(Update::Failed {
            kind,
            generation,
            message: e.to_string(),
        }),
    }
}

fn sweep_job(
    generation: u64,
    preset: &Preset,
    directions: &[Direction],
    starts: Option<[State; 2]>,
    cancel: &CancelToken,
    send: &(dyn Fn(Update) + Sync),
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
        send(Update::SweepStep {
            generation,
            step: Box::new(step),
        })
    });
    for (&direction, r) in directions.iter().zip(results) {
        let summary = r?;
        send(Update::SweepFinished {
            generation,
            direction,
            summary,
        });
    }
    Ok(())
}

/// Samples per period of the phase portrait and (x, y) orbit.
pub const ORBIT_SAMPLES_PER_PERIOD: usize = 48;

/// Periods of orbit drawn in the phase portrait and the (x, y) view.
pub const ORBIT_PERIODS: usize = 25;

fn analysis_job(
    generation: u64,
    preset: &Preset,
    omega: f64,
    start: State,
    cancel: &CancelToken,
    send: &(dyn Fn(Update) + Sync),
) -> Result<(), AnalysisError> {
    let params = preset.model.with_omega(omega);
    let progress = |label, done, total| {
        send(Update::Progress {
            kind: JobKind::Analysis,
            generation,
            label,
            done,
            total,
        })
    };
    let stages = 4;
    progress("orbit", 0, stages);
    // The same trajectory as the sweep's step at ω: transient, then the recorded periods.
    let mut sim = Simulation::new(&params, &preset.integrator, start);
    sim.settle(
        preset.sweep.transient_periods,
        preset.sweep.settle_tolerance,
        cancel,
    )?;
    let m = ORBIT_SAMPLES_PER_PERIOD;
    let samples = sim.sample(preset.sweep.record_periods.max(1), m, cancel, |_, s| {
        (Polar::from_state(s), s[0], s[1])
    })?;
    // The orbit is drawn over the last ORBIT_PERIODS periods only (a chaotic orbit over 200
    // periods fills the plane and hides its structure); the section keeps every period.
    let tail = samples.len().saturating_sub(ORBIT_PERIODS * m);
    let phase = samples[tail..]
        .iter()
        .map(|(p, _, _)| (p.r, p.rdot))
        .collect();
    let xy = samples[tail..].iter().map(|&(_, x, y)| (x, y)).collect();
    let poincare: Vec<(f64, f64)> = samples
        .iter()
        .skip(m - 1)
        .step_by(m)
        .map(|(p, _, _)| (p.r, p.rdot))
        .collect();
    let periodicity = PoincareSection {
        points: poincare.clone(),
    }
    .classify(DEFAULT_TOLERANCE);
    send(Update::Orbit {
        generation,
        data: Box::new(OrbitData {
            omega,
            phase,
            poincare,
            xy,
            periodicity,
        }),
    });
    let on_attractor = *sim.state();

    progress("spectrum", 1, stages);
    let mut spec_sim = sim.clone();
    let spectrum = spectrum_of_r(&mut spec_sim, 0, &SpectrumSettings::default(), cancel)?;
    let f_omega = omega / std::f64::consts::TAU;
    send(Update::Spectrum {
        generation,
        data: Box::new(SpectrumData {
            omega,
            points: spectrum
                .freq
                .iter()
                .zip(&spectrum.amplitude)
                .map(|(f, a)| (f / f_omega, *a))
                .collect(),
            peaks: spectrum
                .peaks(6)
                .iter()
                .map(|p| (p.freq / f_omega, p.amplitude))
                .collect(),
            broadband: spectrum.broadband_fraction(),
        }),
    });

    progress("Lyapunov exponent", 2, stages);
    let ly = lyapunov_of_rotor(
        &params,
        &preset.integrator,
        on_attractor,
        0,
        &LyapunovSettings {
            transient_intervals: 20,
            intervals: 400,
            separation: 1e-7,
        },
        cancel,
        |_, _| {},
    )?;
    send(Update::Lyapunov {
        generation,
        omega,
        lambda: ly.lambda,
    });

    progress("0-1 test", 3, stages);
    let mut zo_sim = Simulation::new(&params, &preset.integrator, on_attractor);
    let zo = &preset.zero_one;
    let threads = zero_one::default_threads();
    let data = match zero_one_of_r(&mut zo_sim, zo, threads, cancel) {
        Ok((result, series)) => {
            let c = zero_one::LOGLOG_C;
            let (pq, mc) = match zero_one::standardize(&series) {
                Ok(phi) => {
                    let (p, q) = zero_one::pq_walk(&phi, c);
                    let mc =
                        zero_one::mean_square_displacement(&phi, c, zo.n_cut.min(phi.len() / 2));
                    (
                        p.into_iter().zip(q).collect(),
                        mc.into_iter()
                            .enumerate()
                            .map(|(i, m)| ((i + 1) as f64, m))
                            .collect(),
                    )
                }
                Err(_) => (Vec::new(), Vec::new()),
            };
            ZeroOneData {
                omega,
                k: result.k,
                summary: result.summary,
                c,
                pq,
                mc,
                k_loglog: result.k_loglog,
                warnings: result.warnings,
            }
        }
        Err(AnalysisError::ZeroOne(ZeroOneError::ConstantSeries { .. })) => ZeroOneData {
            omega,
            k: 0.0,
            summary: [0.0; 5],
            c: zero_one::LOGLOG_C,
            pq: Vec::new(),
            mc: Vec::new(),
            k_loglog: f64::NAN,
            warnings: vec!["r is constant: regular motion".into()],
        },
        Err(e) => return Err(e),
    };
    send(Update::ZeroOne {
        generation,
        data: Box::new(data),
    });
    progress("done", stages, stages);
    Ok(())
}

fn k_omega_job(
    generation: u64,
    preset: &Preset,
    points: &[(usize, f64, State)],
    threads: usize,
    cancel: &CancelToken,
    send: &(dyn Fn(Update) + Sync),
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
        send(Update::KPoint {
            generation,
            grid_index,
            point,
        });
        let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        send(Update::Progress {
            kind: JobKind::KOmega,
            generation,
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
        assert!(worker.send(Request::Sweep {
            generation: 1,
            preset: Box::new(slow),
            directions: vec![Direction::Up],
            starts: None,
        }));
        std::thread::sleep(Duration::from_millis(50));
        assert!(worker.send(Request::Sweep {
            generation: 2,
            preset: Box::new(quick_preset()),
            directions: Direction::BOTH.to_vec(),
            starts: None,
        }));
        let mut steps = 0;
        let mut finished = false;
        while let Ok(u) = rx.recv_timeout(Duration::from_secs(30)) {
            let (kind, generation) = u.ticket();
            assert_eq!(kind, JobKind::Sweep);
            assert_eq!(
                generation, 2,
                "generation 1 was cancelled before its first step"
            );
            match u {
                Update::SweepStep { .. } => steps += 1,
                Update::Finished { .. } => {
                    finished = true;
                    break;
                }
                Update::Failed { message, .. } => panic!("{message}"),
                _ => {}
            }
        }
        assert!(finished);
        assert_eq!(steps, 10, "5 ω values in each direction");
        worker.shutdown();
    }

    /// A job that reports its start and then ignores cancellation until `RELEASE` is set.
    fn stuck_job(request: Request, _cancel: &CancelToken, send: &(dyn Fn(Update) -> bool + Sync)) {
        let generation = match &request {
            Request::Sweep { generation, .. }
            | Request::Analysis { generation, .. }
            | Request::KOmega { generation, .. } => *generation,
            Request::Cancel(_) => return,
        };
        STARTED.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        send(Update::Progress {
            kind: request.kind(),
            generation,
            label: "started",
            done: 0,
            total: 1,
        });
        if generation % 100 != 0 {
            // Generations that are not multiples of 100 never end (until the test process does).
            loop {
                std::thread::park();
            }
        }
        send(Update::Finished {
            kind: request.kind(),
            generation,
        });
    }

    static STARTED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

    fn analysis(generation: u64) -> Request {
        Request::Analysis {
            generation,
            preset: Box::new(quick_preset()),
            omega: 3.6,
            start: [0.0; 4],
        }
    }

    fn wait_for(rx: &mpsc::Receiver<Update>, want: impl Fn(&Update) -> bool) {
        while let Ok(u) = rx.recv_timeout(Duration::from_secs(30)) {
            if want(&u) {
                return;
            }
        }
        panic!("the awaited update never came");
    }

    /// Neither quitting nor starting the next job waits for a job that ignores cancellation,
    /// and the cancelled jobs that are still running are bounded.
    #[test]
    fn stuck_jobs_never_block_the_next_job_nor_quitting() {
        let (tx, rx) = mpsc::channel::<Update>();
        let mut worker = Worker::spawn_with(tx, stuck_job);
        let started = |g| move |u: &Update| matches!(u, Update::Progress { generation, .. } if *generation == g);
        worker.send(analysis(1));
        wait_for(&rx, started(1));
        // Replacing the stuck job starts the new one at once.
        worker.send(analysis(200));
        wait_for(&rx, |u| {
            matches!(
                u,
                Update::Finished {
                    generation: 200,
                    ..
                }
            )
        });
        // Stuck cancelled jobs pile up to the bound, then new requests wait.
        for g in 2..=MAX_CANCELLED_RUNNING as u64 {
            worker.send(analysis(g));
            wait_for(&rx, started(g));
        }
        let before = STARTED.load(std::sync::atomic::Ordering::SeqCst);
        worker.send(analysis(300));
        std::thread::sleep(Duration::from_millis(200));
        assert_eq!(
            STARTED.load(std::sync::atomic::Ordering::SeqCst),
            before,
            "held back while {MAX_CANCELLED_RUNNING} cancelled jobs still run"
        );
        let t0 = std::time::Instant::now();
        worker.shutdown();
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "shutdown waited for a stuck job"
        );
    }

    #[test]
    fn bursts_of_requests_are_coalesced() {
        let (tx, rx) = mpsc::channel::<Update>();
        let (rtx, rrx) = mpsc::channel();
        // Queue twenty analyses before the manager runs, then let it go.
        for g in 1..=20 {
            rtx.send(Request::Analysis {
                generation: g,
                preset: Box::new(quick_preset()),
                omega: 3.6,
                start: [0.0; 4],
            })
            .unwrap();
        }
        let manager = std::thread::spawn(move || manage(rrx, tx, run_job));
        let mut generations = std::collections::BTreeSet::new();
        while let Ok(u) = rx.recv_timeout(Duration::from_secs(30)) {
            generations.insert(u.ticket().1);
            if let Update::Finished { .. } = u {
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
        worker.send(Request::Analysis {
            generation: 7,
            preset: Box::new(quick_preset()),
            omega: 3.6,
            start: [0.0; 4],
        });
        let mut seen = (false, false, false, false);
        while let Ok(u) = rx.recv_timeout(Duration::from_secs(30)) {
            match u {
                Update::Orbit { data, .. } => {
                    assert!(!data.phase.is_empty());
                    assert_eq!(data.poincare.len(), 5);
                    seen.0 = true
                }
                Update::Spectrum { .. } => seen.1 = true,
                Update::Lyapunov { lambda, .. } => {
                    assert!(lambda < 0.0, "ω = 3.6 is regular: λ = {lambda}");
                    seen.2 = true
                }
                Update::ZeroOne { .. } => seen.3 = true,
                Update::Finished { .. } => break,
                Update::Failed { message, .. } => panic!("{message}"),
                _ => {}
            }
        }
        assert_eq!(seen, (true, true, true, true));
        // Start a long job and quit: shutdown must return promptly.
        let mut slow = Preset::default();
        slow.sweep.transient_periods = 1_000_000;
        slow.sweep.settle_tolerance = 0.0;
        worker.send(Request::Sweep {
            generation: 8,
            preset: Box::new(slow),
            directions: vec![Direction::Up],
            starts: None,
        });
        std::thread::sleep(Duration::from_millis(20));
        let t0 = std::time::Instant::now();
        worker.shutdown();
        assert!(t0.elapsed() < Duration::from_secs(2));
    }
}
