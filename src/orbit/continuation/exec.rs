//! The family's threads and the work they share ([`Exec`]): the jobs of the current wave, and
//! the jobs a thread with nothing of the wave left runs ahead of their wave (the orbits switched
//! onto in the cascades, the next seed), whose results a later wave uses.

use super::branch::{Branch, BranchPoint};
use super::family::{AHEAD, Continued, JobKey, Pending, Seed, SeedHalf, child_key, seed_halves};
use super::settings::ContinuationSettings;
use crate::orbit::OrbitError;
use crate::orbit::shoot::FixedPoint;

/// Runs its closure when dropped.
pub(super) struct StopOnDrop<F: FnMut()>(pub(super) F);

impl<F: FnMut()> Drop for StopOnDrop<F> {
    fn drop(&mut self) {
        (self.0)()
    }
}

/// The family's threads and the work they share (see [`run_family`](super::run_family)): the jobs of the current
/// wave, and work that a thread with nothing of the wave left to start runs ahead of its wave
/// instead of waiting at the wave's end: the orbits switched onto in the period-1 cascades, then
/// the next seed that lies on no branch known then, then the orbits switched onto in the other
/// cascades (a later wave runs them anyway, unless the budget or a join drops them). A result computed
/// ahead saw only the branches before the wave it was started in, and is settled against those
/// of its own wave (`settle_ahead` in the family), so the family is the same on any number of threads. On one
/// thread nothing runs ahead.
pub(super) struct Exec {
    pub(super) threads: usize,
    shared: std::sync::Mutex<Shared>,
    changed: std::sync::Condvar,
}

/// What [`Exec`]'s threads share.
struct Shared {
    /// Jobs of the current wave not yet started: place in the wave, the job, the wave's first
    /// branch index and the branches before it.
    wave: std::collections::VecDeque<(usize, Pending, usize, std::sync::Arc<Vec<Branch>>)>,
    /// Orbits that may run ahead, the most important first ([`Pending::rank`]).
    candidates: Vec<Pending>,
    /// The seeds not yet admitted, in the order they would be: they may run ahead after the
    /// candidates.
    seeds: Vec<Seed>,
    /// Seeds found on a known branch when about to run ahead (not tried again).
    skipped: std::collections::HashSet<u32>,
    /// Jobs started (in a wave or ahead).
    started: std::collections::HashSet<JobKey>,
    /// Results by job, with whether the job ran ahead.
    done: std::collections::HashMap<JobKey, (Result<Continued, OrbitError>, bool)>,
    /// The branches of the family now (for a job run ahead).
    branches: std::sync::Arc<Vec<Branch>>,
    finished: bool,
    /// A thread panicked.
    panicked: bool,
}

/// A job for a thread of [`Exec`].
enum Task {
    /// A job of the wave: its place, the job, the wave's first index, its branches.
    Wave(usize, Pending, usize, std::sync::Arc<Vec<Branch>>),
    /// A job run ahead of its wave, with the branches known now.
    Ahead(Pending, std::sync::Arc<Vec<Branch>>),
    /// A seed's two halves run ahead, with the branches before the wave and those of it ended.
    AheadSeed(Seed, std::sync::Arc<Vec<Branch>>, Vec<Branch>),
}

impl Exec {
    pub(super) fn new(threads: usize) -> Self {
        Exec {
            threads,
            shared: std::sync::Mutex::new(Shared {
                wave: Default::default(),
                candidates: Vec::new(),
                seeds: Vec::new(),
                skipped: Default::default(),
                started: Default::default(),
                done: Default::default(),
                branches: Default::default(),
                finished: false,
                panicked: false,
            }),
            changed: std::sync::Condvar::new(),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Shared> {
        self.shared.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A thread's loop: jobs of the wave first, then (on more than one thread) jobs ahead, else
    /// wait; until [`Exec::finish`].
    pub(super) fn work<F, P, K>(&self, run: &F, polish: &P, known: &K, cs: &ContinuationSettings)
    where
        F: Fn(&Pending, usize, &[Branch], bool) -> Result<Continued, OrbitError>,
        P: Fn(&Seed) -> Option<FixedPoint>,
        K: Fn(&BranchPoint, &[Branch]) -> bool,
    {
        // A thread that panics ends the family: the wave stops waiting, the others stop, and
        // the scope passes the panic on.
        let _panic = StopOnDrop(|| {
            if std::thread::panicking() {
                let mut sh = self.lock();
                sh.finished = true;
                sh.panicked = true;
                self.changed.notify_all();
            }
        });
        let mut sh = self.lock();
        loop {
            if sh.finished {
                return;
            }
            let Some(task) = self.next_task(&mut sh) else {
                sh = self.changed.wait(sh).unwrap_or_else(|e| e.into_inner());
                continue;
            };
            drop(sh);
            sh = match task {
                Task::Wave(n, job, start, existing) => {
                    let result = run(&job, start + n, &existing, false);
                    self.record(job, result, false)
                }
                Task::Ahead(job, existing) => {
                    let result = run(&job, AHEAD, &existing, true);
                    self.record(job, result, true)
                }
                Task::AheadSeed(seed, existing, recent) => {
                    self.run_seed_ahead(seed, &existing, &recent, run, polish, known, cs)
                }
            };
        }
    }

    /// The next task for a thread: a job of the wave, else (on more than one thread) the
    /// period-1 cascades first, then the next seed, then the other cascades (which the budget
    /// may defer or drop).
    fn next_task(&self, sh: &mut Shared) -> Option<Task> {
        if let Some((n, job, start, existing)) = sh.wave.pop_front() {
            Some(Task::Wave(n, job, start, existing))
        } else if self.threads > 1 {
            candidate_ahead(sh, 0)
                .or_else(|| seed_ahead(sh))
                .or_else(|| candidate_ahead(sh, 2))
        } else {
            None
        }
    }

    /// Record the result of `job` (run ahead, with `ahead`), queue the orbits it switched onto
    /// as candidates to run ahead, and wake the others; returns the lock.
    fn record(
        &self,
        job: Pending,
        result: Result<Continued, OrbitError>,
        ahead: bool,
    ) -> std::sync::MutexGuard<'_, Shared> {
        let mut sh = self.lock();
        if let Ok(c) = &result {
            for child in &c.children {
                let key = child_key(&job.key, child.ordinal);
                if !sh.started.contains(&key) {
                    sh.candidates.push(Pending {
                        start: child.start.clone(),
                        towards: child.towards,
                        doubled: true,
                        parent: None,
                        seed: SeedHalf::No,
                        root_period: job.root_period,
                        key,
                    });
                }
            }
            sh.candidates.sort_by_key(|p| p.rank());
        }
        if ahead && result.is_err() {
            // Stopped (the family ended) or failed: the wave runs it again if it needs it.
            sh.started.remove(&job.key);
        } else {
            sh.done.insert(job.key, (result, ahead));
        }
        self.changed.notify_all();
        sh
    }

    /// Run a seed's two halves ahead of their wave, against the branches before the wave
    /// (`existing`) and those of it ended (`recent`): not where the polished seed lies on one of
    /// them, nor tried again where it does not converge; returns the lock.
    #[allow(clippy::too_many_arguments)]
    fn run_seed_ahead<F, P, K>(
        &self,
        seed: Seed,
        existing: &[Branch],
        recent: &[Branch],
        run: &F,
        polish: &P,
        known: &K,
        cs: &ContinuationSettings,
    ) -> std::sync::MutexGuard<'_, Shared>
    where
        F: Fn(&Pending, usize, &[Branch], bool) -> Result<Continued, OrbitError>,
        P: Fn(&Seed) -> Option<FixedPoint>,
        K: Fn(&BranchPoint, &[Branch]) -> bool,
    {
        let fp = polish(&seed);
        if fp.as_ref().is_some_and(|fp| {
            let point = BranchPoint::new(seed.1, fp);
            known(&point, existing) || known(&point, recent)
        }) {
            let mut sh = self.lock();
            sh.skipped.insert(seed.0);
            sh.started.remove(&vec![1, seed.0, 0]);
            sh.started.remove(&vec![1, seed.0, 1]);
            // The wave may be waiting for these halves: it runs them itself now.
            self.changed.notify_all();
            return sh;
        }
        let halves = fp.map(|fp| seed_halves(fp, seed.0, cs));
        let results = halves.map(|[first, second]| {
            let r = run(&first, AHEAD, existing, true);
            [
                (first, r),
                (second.clone(), run(&second, AHEAD, existing, true)),
            ]
        });
        let mut sh = self.lock();
        let [first, second] = [vec![1, seed.0, 0], vec![1, seed.0, 1]];
        match results {
            Some(halves) => {
                for (job, r) in halves {
                    match r {
                        Ok(c) => {
                            sh.done.insert(job.key, (Ok(c), true));
                        }
                        Err(_) => {
                            sh.skipped.insert(seed.0);
                            sh.started.remove(&job.key);
                        }
                    }
                }
            }
            None => {
                // Not tried again ahead; the wave polishes it itself if it comes.
                sh.skipped.insert(seed.0);
                sh.started.remove(&first);
                sh.started.remove(&second);
            }
        }
        self.changed.notify_all();
        sh
    }

    /// Run the jobs of a wave (`order`: their places, the longest first) whose first branch is
    /// `start`, against `existing`, waiting for those already running ahead; their results in
    /// wave order, with whether each ran ahead.
    pub(super) fn run_wave(
        &self,
        wave: &[Pending],
        order: &[usize],
        start: usize,
        existing: &std::sync::Arc<Vec<Branch>>,
        seeds: &[Seed],
    ) -> Vec<(Result<Continued, OrbitError>, bool)> {
        let mut sh = self.lock();
        sh.branches = existing.clone();
        sh.seeds = seeds.to_vec();
        for &n in order {
            if !sh.started.contains(&wave[n].key) {
                sh.started.insert(wave[n].key.clone());
                sh.wave
                    .push_back((n, wave[n].clone(), start, existing.clone()));
            }
        }
        self.changed.notify_all();
        loop {
            // A job run ahead that failed is started again here.
            for &n in order {
                let key = &wave[n].key;
                if !sh.started.contains(key) && !sh.done.contains_key(key) {
                    sh.started.insert(key.clone());
                    sh.wave
                        .push_back((n, wave[n].clone(), start, existing.clone()));
                    self.changed.notify_all();
                }
            }
            if sh.panicked || wave.iter().all(|j| sh.done.contains_key(&j.key)) {
                break;
            }
            sh = self.changed.wait(sh).unwrap_or_else(|e| e.into_inner());
        }
        wave.iter()
            .map(|j| {
                sh.done
                    .remove(&j.key)
                    .unwrap_or((Err(OrbitError::Cancelled), false))
            })
            .collect()
    }

    /// Stop the threads (after their current job).
    pub(super) fn finish(&self) {
        self.lock().finished = true;
        self.changed.notify_all();
    }
}

/// The first candidate of rank class ≤ `ranks` ([`Pending::rank`]) not yet started, to run
/// ahead with the branches known now.
fn candidate_ahead(sh: &mut Shared, ranks: u8) -> Option<Task> {
    let i = sh
        .candidates
        .iter()
        .position(|p| p.rank().0 <= ranks && !sh.started.contains(&p.key))?;
    let job = sh.candidates.remove(i);
    sh.started.insert(job.key.clone());
    Some(Task::Ahead(job, sh.branches.clone()))
}

/// The next seed that does not lie on a branch known now (before the wave, or of it and ended),
/// to run ahead: the later ones mostly lie on the branches it and the waves before it find.
fn seed_ahead(sh: &mut Shared) -> Option<Task> {
    let seed = *sh.seeds.iter().find(|s| !sh.skipped.contains(&s.0))?;
    if sh.started.contains(&vec![1, seed.0, 0]) {
        return None;
    }
    sh.started.insert(vec![1, seed.0, 0]);
    sh.started.insert(vec![1, seed.0, 1]);
    let recent: Vec<Branch> = sh
        .done
        .values()
        .filter_map(|r| r.0.as_ref().ok())
        .map(|c| c.branch.clone())
        .collect();
    Some(Task::AheadSeed(seed, sh.branches.clone(), recent))
}
