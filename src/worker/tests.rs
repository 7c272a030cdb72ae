//! The worker: jobs run, replaced, cancelled and shut down; results under their tickets.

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

/// Generations [`run_job_signalled`] has started.
static RAN: std::sync::Mutex<Vec<u64>> = std::sync::Mutex::new(Vec::new());

/// [`run_job`] that first records its generation in [`RAN`], so a test can wait until a job
/// is running instead of sleeping and hoping it is.
fn run_job_signalled(
    request: Request,
    cancel: &CancelToken,
    send: &(dyn Fn(Update) -> bool + Sync),
) {
    if !matches!(request.job, Job::Cancel(_)) {
        RAN.lock().unwrap().push(request.generation);
    }
    run_job(request, cancel, send)
}

/// Wait (at most a generous minute) until [`run_job_signalled`] has started `generation`.
fn wait_until_running(generation: u64) {
    let t0 = Instant::now();
    while !RAN.lock().unwrap().contains(&generation) {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "generation {generation} never started"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn a_new_request_cancels_the_old_generation() {
    let (tx, rx) = mpsc::channel::<Update>();
    let mut worker = Worker::spawn_with(tx, run_job_signalled);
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
    // Generation 1 is running (not merely queued and coalesced away) when 2 replaces it.
    wait_until_running(1);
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

/// A job that reports its start and then ignores cancellation until `RELEASE` is set.
fn stuck_job(request: Request, _cancel: &CancelToken, send: &(dyn Fn(Update) -> bool + Sync)) {
    if matches!(request.job, Job::Cancel(_)) {
        return;
    }
    let ticket = request.ticket();
    let generation = ticket.generation;
    STARTED.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    send(Update {
        ticket,
        report: Report::Progress {
            label: "started",
            done: 0,
            total: 1,
        },
    });
    if !generation.is_multiple_of(100) {
        // Generations that are not multiples of 100 never end (until the test process does).
        loop {
            std::thread::park();
        }
    }
    send(Update {
        ticket,
        report: Report::Finished,
    });
}

static STARTED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

fn analysis(generation: u64) -> Request {
    Request {
        generation,
        job: Job::Analysis {
            preset: Box::new(quick_preset()),
            omega: 3.6,
            start: [0.0; 4],
        },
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
    let started = |g| {
        move |u: &Update| matches!(u.report, Report::Progress { .. }) && u.ticket.generation == g
    };
    worker.send(analysis(1));
    wait_for(&rx, started(1));
    // Replacing the stuck job starts the new one at once.
    worker.send(analysis(200));
    wait_for(&rx, |u| {
        matches!(u.report, Report::Finished) && u.ticket.generation == 200
    });
    // Stuck cancelled jobs pile up to the bound, then new requests wait.
    for g in 2..=MAX_CANCELLED_RUNNING as u64 {
        worker.send(analysis(g));
        wait_for(&rx, started(g));
    }
    let before = STARTED.load(std::sync::atomic::Ordering::SeqCst);
    assert_eq!(worker.held_back(), 0);
    worker.send(analysis(300));
    // Wait until the manager has taken the request and decided (a generous bound), then: it is
    // held back, not started.
    let t0 = std::time::Instant::now();
    while worker.held_back() == 0 {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the manager never held the request back"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
    assert_eq!(
        STARTED.load(std::sync::atomic::Ordering::SeqCst),
        before,
        "held back while {MAX_CANCELLED_RUNNING} cancelled jobs still run"
    );
    // A liveness bound, not a speed claim: the stuck jobs never end.
    let t0 = std::time::Instant::now();
    worker.shutdown();
    assert!(
        t0.elapsed() < Duration::from_secs(20),
        "shutdown waited for a stuck job"
    );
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
    let manager = std::thread::spawn(move || manage(rrx, tx, run_job, &AtomicUsize::new(0)));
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
    // Quitting must not wait for it: a liveness bound (the job alone takes minutes), not a
    // speed claim.
    let t0 = std::time::Instant::now();
    worker.shutdown();
    assert!(t0.elapsed() < Duration::from_secs(20));
}

#[test]
fn the_orbit_family_job_reports_progress_then_the_family_under_its_ticket() {
    let updates = std::sync::Mutex::new(Vec::new());
    let job = |start| Request {
        generation: 5,
        job: Job::Orbits {
            params: Preset::default().model,
            settings: Box::new(ContinuationSettings {
                param: crate::orbit::Param::Omega,
                from: 3.55,
                to: 3.65,
                ..Default::default()
            }),
            start,
        },
    };
    run_job(job(Rotor::initial_state()), &CancelToken::new(), &|u| {
        updates.lock().unwrap().push(u);
        true
    });
    let updates = updates.into_inner().unwrap();
    let ticket = Ticket {
        kind: JobKind::Orbits,
        generation: 5,
    };
    assert!(updates.iter().all(|u| u.ticket == ticket));
    assert!(matches!(updates[0].report, Report::Progress { .. }));
    let n = updates.len();
    assert!(
        matches!(&updates[n - 2].report, Report::Orbits(family) if family.branches[0].period == 1)
    );
    assert!(matches!(updates[n - 1].report, Report::Finished));
    // A start that is not finite: a one-line failure, not a panic.
    let failed = std::sync::Mutex::new(None);
    run_job(job([f64::NAN; 4]), &CancelToken::new(), &|u| {
        if let Report::Failed { message } = u.report {
            *failed.lock().unwrap() = Some(message);
        }
        true
    });
    let message = failed.into_inner().unwrap().unwrap_or_default();
    assert!(message.starts_with("periodic orbits: "), "{message}");
}
