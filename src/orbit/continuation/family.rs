//! The whole family of branches over a range: the first orbit's branch, the period-doubling
//! cascades switched onto from it, and the branches through the seeds of a coarse sweep and
//! through the periodic attractors given (those of the full sweeps: [`run_family_seeded`]),
//! continued wave by wave ([`run_family`]); the orbits the branch cap leaves out are listed
//! ([`Family::dropped`]). A job (`Pending`) continues one branch and
//! switches at its doublings (`continue_pending`); a wave's results are added to the family in
//! queue order (`add_wave`), so the family is the same on any number of threads; results
//! computed ahead of their wave are settled as the wave would have computed them
//! (`settle_ahead`).

use super::arclength::continue_branch_beside;
use super::branch::{
    Bifurcation, BifurcationKind, Branch, BranchEnd, BranchPoint, Dropped, Family,
};
use super::budget::{in_cascade_of, next_wave};
use super::exec::{Exec, StopOnDrop};
use super::overlap::Overlap;
use super::settings::ContinuationSettings;
use super::switch::switch_at_period_doubling;
use crate::model::{Params, State};
use crate::orbit::seeds::sweep_seeds;
use crate::orbit::shoot::{FixedPoint, find_orbit, newton_fixed_point, shorter_period};
use crate::orbit::{OrbitError, OrbitSettings};
use crate::simulate::CancelToken;

/// Progress of a family run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FamilyProgress {
    /// Branches finished.
    pub branches: usize,
    /// Points computed so far (all branches).
    pub points: usize,
    /// The parameter of the latest point.
    pub param: f64,
}

/// A branch waiting to be continued: its first orbit, the range end it heads for, and the
/// branch it was switched from.
#[derive(Clone)]
pub(super) struct Pending {
    pub(super) start: FixedPoint,
    pub(super) towards: f64,
    /// Switched onto at a period doubling.
    pub(super) doubled: bool,
    pub(super) parent: Option<usize>,
    pub(super) seed: SeedHalf,
    /// The period of the orbit that its cascade started from (its own, if not switched).
    pub(super) root_period: usize,
    /// Which job this is, the same on any number of threads (see [`JobKey`]).
    pub(super) key: JobKey,
}

/// A job's name in a family run: `[0]` the first orbit, `[1, n, h]` half h of the n-th seed of
/// the sweep, `K ++ [2, c]` the c-th orbit switched onto from job K. A result computed ahead
/// of its wave (see [`run_family`]) is found again under it.
pub(super) type JobKey = Vec<u32>;

/// The branch index a job computed ahead of its wave names itself by (in a self-join), until
/// its place is known.
pub(super) const AHEAD: usize = usize::MAX;

/// Whether a pending branch is half of a seed continued both ways.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum SeedHalf {
    /// Not a seed (the first orbit, or a switched one).
    No,
    /// The half towards the range start (its start is checked for both).
    First,
    /// The half towards the range end (kept with the first).
    Second,
}

/// One continued branch, its events, and the period-2k orbits switched onto at its period
/// doublings (each with the branch point index after which its doubling lies, and its target).
pub(super) struct Continued {
    pub(super) branch: Branch,
    pub(super) bifs: Vec<Bifurcation>,
    pub(super) children: Vec<Child>,
}

/// An orbit switched onto at a period doubling of a branch: its number among the branch's
/// switches (part of its [`JobKey`], the same however the branch is cut later), the branch point
/// index after which its doubling lies, the orbit, and the range end it heads for.
#[derive(Clone)]
pub(super) struct Child {
    pub(super) ordinal: usize,
    pub(super) segment: usize,
    pub(super) start: FixedPoint,
    pub(super) towards: f64,
}

/// Continue one pending branch (ending where it joins one of `existing`) and switch at its
/// period doublings.
#[allow(clippy::too_many_arguments)]
fn continue_pending(
    base: &Params,
    job: &Pending,
    cs: &ContinuationSettings,
    os: &OrbitSettings,
    index: usize,
    cancel: &CancelToken,
    existing: &[Branch],
    on_point: &mut dyn FnMut(&BranchPoint),
) -> Result<Continued, OrbitError> {
    let (mut branch, bifs) = continue_branch_beside(
        base,
        &job.start,
        job.towards,
        job.doubled,
        cs,
        os,
        index,
        cancel,
        on_point,
        existing,
    )?;
    branch.parent = job.parent;
    let mut children = Vec::new();
    if cs.switch_branches {
        for pd in bifs
            .iter()
            .filter(|b| b.kind == BifurcationKind::PeriodDoubling)
        {
            if 2 * pd.period > cs.max_period || cancel.is_cancelled() {
                continue;
            }
            // The period-2k orbit exists where the period-k one has lost stability: on the
            // side of the branch point just after the doubling with |μ| > 1.
            let after = branch
                .points
                .iter()
                .find(|p| (p.param - pd.param) * (p.param - branch.points[0].param) > 0.0);
            let before_unstable = !branch.points[0].stable;
            let dir = match after {
                Some(p) if !p.stable || before_unstable => {
                    if (p.param - pd.param) >= 0.0 {
                        1.0
                    } else {
                        -1.0
                    }
                }
                _ => continue,
            };
            let dir = if before_unstable && after.is_some_and(|p| p.stable) {
                -dir
            } else {
                dir
            };
            let offset = (4.0 * pd.accuracy).max(2e-4 * cs.scale());
            if let Ok((child, side)) =
                switch_at_period_doubling(base, cs, pd, dir, offset, os, cancel)
            {
                // Away from the doubling: on the side the orbit was found, or (found at the
                // doubling's parameter) on the side where the period-k orbit is unstable.
                let dir = if side != 0.0 { side } else { dir };
                let target = if dir > 0.0 {
                    cs.range().1
                } else {
                    cs.range().0
                };
                children.push(Child {
                    ordinal: children.len(),
                    segment: pd.segment,
                    start: child,
                    towards: target,
                });
            }
        }
    }
    Ok(Continued {
        branch,
        bifs,
        children,
    })
}

/// The whole family over `cs`'s range: the branch through the orbit reached from `start` at
/// `cs.from` (after a transient of up to 300 periods; period `period`, or the period the motion
/// settles on), every period-doubling cascade from it (while the period is ≤ `cs.max_period`), and,
/// with `cs.seed_steps > 0`, the branches through the periodic attractors of a coarse up-and-down
/// sweep that no branch found yet (continued both ways). `progress` is called for every point.
///
/// No orbit is continued twice: a seed or a switched orbit that lies on a branch already
/// computed is not continued, and a branch ends ([`BranchEnd::Joins`]) where it runs onto one.
/// The branches waiting are continued in waves, in parallel (on as many threads as the current
/// rayon pool has); each compares its points with the branches of the earlier waves as it goes, and
/// after the wave, in queue order, with those earlier in the same wave (cut short where it
/// joins one), so the family does not depend on the number of threads. The wave waits for its
/// last branch only; meanwhile the threads with nothing left of it continue, ahead of their
/// wave, the orbits switched onto in the cascades and the next seed (see `Exec`).
pub fn run_family(
    base: &Params,
    start: &State,
    period: Option<usize>,
    cs: &ContinuationSettings,
    os: &OrbitSettings,
    cancel: &CancelToken,
    progress: &mut (dyn FnMut(FamilyProgress) + Send),
) -> Result<Family, OrbitError> {
    run_family_counting(base, start, period, cs, os, &[], cancel, progress).map(|(f, _)| f)
}

/// [`run_family`], with further seeds: `attractors`, periodic states (p, state, period) found
/// elsewhere (every periodic ω of the up and down sweeps, [`sweep_attractors`](super::sweep_attractors); the
/// attractors of a basin map), each polished by Newton and continued both ways unless it lies
/// on a branch already computed (so the family has a branch through every one of them, the
/// branch cap permitting: those it leaves out are listed in [`Family::dropped`]). They come after
/// the coarse sweep's seeds, in the order given; those outside the range are ignored.
#[allow(clippy::too_many_arguments)]
pub fn run_family_seeded(
    base: &Params,
    start: &State,
    period: Option<usize>,
    cs: &ContinuationSettings,
    os: &OrbitSettings,
    attractors: &[(f64, State, usize)],
    cancel: &CancelToken,
    progress: &mut (dyn FnMut(FamilyProgress) + Send),
) -> Result<Family, OrbitError> {
    run_family_counting(base, start, period, cs, os, attractors, cancel, progress).map(|(f, _)| f)
}

/// [`run_family_seeded`], with how many of its jobs ran ahead of their wave and were used.
#[allow(clippy::too_many_arguments)]
pub(super) fn run_family_counting(
    base: &Params,
    start: &State,
    period: Option<usize>,
    cs: &ContinuationSettings,
    os: &OrbitSettings,
    attractors: &[(f64, State, usize)],
    cancel: &CancelToken,
    progress: &mut (dyn FnMut(FamilyProgress) + Send),
) -> Result<(Family, usize), OrbitError> {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};

    cs.validate(base)?;
    os.validate()?;
    let overlap = Overlap {
        base,
        param: cs.param,
        os,
        cancel,
    };
    let mut family = Family::default();
    let points = AtomicUsize::new(0);
    let progress = Mutex::new(progress);
    let mut queue: Vec<Pending> = vec![first_job(base, start, period, cs, os, cancel)?];
    let mut used_ahead = 0usize;
    let mut seeds = family_seeds(base, cs, os, attractors, cancel)?;
    let coarse = seeds.len() - attractors_in_range(attractors, cs).count();
    let seed_os = seed_settings(os);
    let exec = Exec::new(rayon::current_num_threads().max(1));
    let branches_done = AtomicUsize::new(0);
    let report = |p: &BranchPoint| {
        let points = points.fetch_add(1, Ordering::Relaxed) + 1;
        if let Ok(mut f) = progress.lock() {
            f(FamilyProgress {
                branches: branches_done.load(Ordering::Relaxed),
                points,
                param: p.param,
            });
        }
    };
    // Work run ahead of its wave stops when the family does.
    let ahead_cancel = cancel.child();
    let run = |job: &Pending, index: usize, existing: &[Branch], ahead: bool| {
        let token = if ahead { &ahead_cancel } else { cancel };
        continue_pending(base, job, cs, os, index, token, existing, &mut |p| {
            report(p)
        })
    };
    let polish = |seed: &Seed| polish_seed(base, cs, seed, &seed_os, &ahead_cancel);
    let ahead_overlap = Overlap {
        base,
        param: cs.param,
        os,
        cancel: &ahead_cancel,
    };
    let known = |point: &BranchPoint, branches: &[Branch]| {
        ahead_overlap.lies_on(branches, 0, point).is_some()
    };
    let outcome = std::thread::scope(|scope| -> Result<(), OrbitError> {
        // However the waves end (an error, a panic), the threads stop, so the scope can end.
        let _stop = StopOnDrop(|| {
            ahead_cancel.cancel();
            exec.finish();
        });
        for _ in 0..exec.threads {
            scope.spawn(|| exec.work(&run, &polish, &known, cs));
        }
        let waves = Waves {
            base,
            cs,
            seed_os: &seed_os,
            cancel,
            overlap: &overlap,
            exec: &exec,
            branches_done: &branches_done,
        };
        run_waves(&waves, &mut family, &mut queue, &mut seeds, &mut used_ahead)
    });
    outcome?;
    // Work left over means the cap stopped the family (at it, or one short of a seed's two
    // halves): nothing else leaves any.
    if (!queue.is_empty() || !seeds.is_empty()) && !cancel.is_cancelled() {
        family.dropped = dropped_by_cap(
            &family, &queue, &seeds, coarse, &overlap, base, cs, &seed_os,
        );
    }
    family
        .bifurcations
        .sort_by(|x, y| x.branch.cmp(&y.branch).then(x.param.total_cmp(&y.param)));
    Ok((family, used_ahead))
}

/// What the waves of a family share: the settings, the comparison of orbits with the family's
/// branches, the threads, and the count of branches finished (for the progress).
struct Waves<'a> {
    base: &'a Params,
    cs: &'a ContinuationSettings,
    seed_os: &'a OrbitSettings,
    cancel: &'a CancelToken,
    overlap: &'a Overlap<'a>,
    exec: &'a Exec,
    branches_done: &'a std::sync::atomic::AtomicUsize,
}

/// The family's waves, until the branch budget is spent, the job is cancelled, or nothing is
/// left to continue: each admits the next seed ([`admit_next_seed`]), takes the branches the
/// budget goes to first ([`next_wave`]), runs them ([`run_wave`]) and adds them to the family
/// (`add_wave`).
fn run_waves(
    w: &Waves,
    family: &mut Family,
    queue: &mut Vec<Pending>,
    seeds: &mut Vec<Seed>,
    used_ahead: &mut usize,
) -> Result<(), OrbitError> {
    loop {
        if family.branches.len() >= w.cs.max_branches || w.cancel.is_cancelled() {
            break;
        }
        admit_next_seed(
            seeds, queue, family, w.overlap, w.base, w.cs, w.seed_os, w.cancel,
        );
        if queue.is_empty() {
            break;
        }
        let room = w.cs.max_branches - family.branches.len();
        let wave;
        (wave, *queue) = next_wave(std::mem::take(queue), seeds.len(), room, w.cs);
        if wave.is_empty() {
            break;
        }
        let wave_start = family.branches.len();
        w.branches_done
            .store(wave_start, std::sync::atomic::Ordering::Relaxed);
        let existing = std::sync::Arc::new(family.branches.clone());
        let (results, lengths) = run_wave(
            w.exec, &wave, wave_start, &existing, seeds, w.overlap, used_ahead,
        );
        add_wave(
            family, queue, &wave, results, &lengths, wave_start, w.overlap, w.cs,
        )?;
    }
    Ok(())
}

/// The first job of a family: the orbit reached from `start` at `cs.from` (after a transient of
/// up to 300 periods), continued towards `cs.to`.
fn first_job(
    base: &Params,
    start: &State,
    period: Option<usize>,
    cs: &ContinuationSettings,
    os: &OrbitSettings,
    cancel: &CancelToken,
) -> Result<Pending, OrbitError> {
    let first = find_orbit(
        &cs.param.with(base, cs.from),
        start,
        period,
        300,
        os,
        cancel,
    )?;
    let first_period = first.period;
    Ok(Pending {
        start: first,
        towards: cs.to,
        doubled: false,
        parent: None,
        seed: SeedHalf::No,
        root_period: first_period,
        key: vec![0],
    })
}

/// The seeds of a family, numbered in order: the periodic states of the coarse sweep
/// ([`sweep_seeds`], none without `cs.seed_steps`), then the `attractors` within the range.
fn family_seeds(
    base: &Params,
    cs: &ContinuationSettings,
    os: &OrbitSettings,
    attractors: &[(f64, State, usize)],
    cancel: &CancelToken,
) -> Result<Vec<Seed>, OrbitError> {
    let coarse = if cs.seed_steps > 0 {
        sweep_seeds(base, cs, os, cancel)?
    } else {
        Vec::new()
    };
    Ok(coarse
        .into_iter()
        .chain(attractors_in_range(attractors, cs).copied())
        .enumerate()
        .map(|(n, (p, x, k))| (n as u32, p, x, k))
        .collect())
}

/// The attractors given to a family that lie in its range with a period it can follow.
fn attractors_in_range<'a>(
    attractors: &'a [(f64, State, usize)],
    cs: &ContinuationSettings,
) -> impl Iterator<Item = &'a (f64, State, usize)> {
    let (lo, hi) = cs.range();
    let slack = 1e-9 * cs.scale();
    attractors.iter().filter(move |(p, x, k)| {
        (lo - slack..=hi + slack).contains(p)
            && x.iter().all(|v| v.is_finite())
            && (1..=crate::orbit::MAX_ORBIT_PERIOD).contains(k)
    })
}

/// The orbits the branch cap left out ([`Family::dropped`]): the seeds not yet admitted (the
/// first `coarse` of the numbering are the coarse sweep's, the rest the attractors given) and
/// the branches still waiting, each polished (seeds) and kept where it lies on no branch of the
/// family; one entry per orbit (a seed's two halves, two seeds of one orbit are one).
#[allow(clippy::too_many_arguments)]
fn dropped_by_cap(
    family: &Family,
    queue: &[Pending],
    seeds: &[Seed],
    coarse: usize,
    overlap: &Overlap,
    base: &Params,
    cs: &ContinuationSettings,
    seed_os: &OrbitSettings,
) -> Vec<Dropped> {
    let mut out: Vec<(Dropped, Option<BranchPoint>)> = Vec::new();
    let mut keep = |param: f64, fp: Option<&FixedPoint>, fallback: (&State, usize), source| {
        let point = fp.map(|fp| BranchPoint::new(param, fp));
        if let Some(point) = &point {
            let known = |q: &Option<BranchPoint>| {
                q.as_ref().is_some_and(|q| {
                    q.param == point.param
                        && super::overlap::orbit_distance(&q.points, &point.points, false)
                            <= super::overlap::same_orbit_tolerance(overlap.os)
                })
            };
            if overlap.lies_on(&family.branches, 0, point).is_some()
                || out.iter().any(|(_, q)| known(q))
            {
                return;
            }
        }
        out.push((
            Dropped {
                param,
                period: fp.map_or(fallback.1, |fp| fp.period),
                state: fp.map_or(*fallback.0, |fp| fp.state()),
                stable: fp.map(|fp| fp.stable()),
                source,
            },
            point,
        ));
    };
    for job in queue {
        if job.seed == SeedHalf::Second {
            continue;
        }
        let source = match job.seed {
            SeedHalf::No if job.doubled => "switched",
            SeedHalf::No => "first",
            _ if job.key.get(1).is_some_and(|&n| (n as usize) >= coarse) => "attractor",
            _ => "seed",
        };
        let p = cs.param.get(&job.start.params);
        keep(
            p,
            Some(&job.start),
            (&job.start.state(), job.start.period),
            source,
        );
    }
    for seed in seeds {
        let fp = polish_seed(base, cs, seed, seed_os, overlap.cancel);
        let source = if (seed.0 as usize) >= coarse {
            "attractor"
        } else {
            "seed"
        };
        keep(seed.1, fp.as_ref(), (&seed.2, seed.3), source);
    }
    out.into_iter().map(|(d, _)| d).collect()
}

/// The settings seeds are polished with. A seed is within 1e-4 of periodic: Newton polishes a
/// true orbit in a few iterations, and one that needs more is a slow quasi-periodic return, not
/// worth the budget.
fn seed_settings(os: &OrbitSettings) -> OrbitSettings {
    OrbitSettings {
        max_newton_iterations: os.max_newton_iterations.min(8),
        ..*os
    }
}

/// The next seed that no branch has found yet, continued both ways, joins the wave of the
/// branches waiting (so both cores have work); it is checked again after the wave against the
/// branches computed in it before it. A seed of period k waits while a branch waiting has a
/// period j with k = j·2ⁿ (n ≥ 0): it may lie on that branch or on the period-doubling cascade
/// switched from it, and a branch cannot see the others of its wave as it goes. The seeds after
/// it in sweep order do not wait for it (a period-3 window need not wait for the period-1
/// cascade). Seeds that do not converge or lie on a branch of `family` are dropped on the way.
#[allow(clippy::too_many_arguments)]
fn admit_next_seed(
    seeds: &mut Vec<Seed>,
    queue: &mut Vec<Pending>,
    family: &Family,
    overlap: &Overlap,
    base: &Params,
    cs: &ContinuationSettings,
    seed_os: &OrbitSettings,
    cancel: &CancelToken,
) {
    let mut next = 0;
    while let Some(seed) = seeds.get(next).copied() {
        if queue.iter().any(|q| in_cascade_of(q.start.period, seed.3)) {
            next += 1;
            continue;
        }
        seeds.remove(next);
        if near_a_branch(&family.branches, &seed) {
            continue;
        }
        let Some(fp) = polish_seed(base, cs, &seed, seed_os, cancel) else {
            continue;
        };
        let point = BranchPoint::new(seed.1, &fp);
        if overlap.lies_on(&family.branches, 0, &point).is_some() {
            continue;
        }
        queue.extend(seed_halves(fp, seed.0, cs));
        break;
    }
}

/// A seed's state this close (max norm) to a point of a branch's orbit, interpolated at its
/// parameter, lies on that branch: the sweep that found it settled to far less, and distinct
/// orbits are much farther apart.
const SEED_ON_BRANCH: f64 = 1e-4;

/// Whether the seed (p, x, k) lies on one of `branches` without polishing it: x within
/// [`SEED_ON_BRANCH`] of one of the points of the linear interpolation at p of a segment of a
/// branch whose period d divides k (a count of k may be a multiple of the least period, see
/// [`polish_seed`]). Where interpolation is too coarse to tell, the seed is polished and
/// compared as before ([`Overlap::lies_on`]); this only spares a Newton solve per seed on a
/// branch (most of a full sweep's periodic points).
fn near_a_branch(branches: &[Branch], seed: &Seed) -> bool {
    let &(_, p, x, k) = seed;
    branches
        .iter()
        .filter(|b| b.period > 0 && k.is_multiple_of(b.period))
        .any(|b| {
            b.points.windows(2).any(|w| {
                let (a, c) = (&w[0], &w[1]);
                if (p - a.param) * (p - c.param) > 0.0 || a.param == c.param {
                    return false;
                }
                let t = (p - a.param) / (c.param - a.param);
                a.points.iter().zip(&c.points).any(|(pa, pc)| {
                    let y: State = std::array::from_fn(|i| pa[i] + t * (pc[i] - pa[i]));
                    crate::orbit::shoot::max_norm_diff(&x, &y) < SEED_ON_BRANCH
                })
            })
        })
}

/// Run a wave whose first branch is `wave_start` on `exec`, against the branches before it
/// (`existing`), with the seeds not yet admitted (which may run ahead). Longest first, so the
/// last branch to start is a short one: a point costs about k periods of integration, so the
/// period is the estimate. The results are put back in queue order, so the order of work
/// changes nothing else; a result computed ahead is settled as the wave would have computed it
/// ([`settle_ahead`]) and counted in `used_ahead`. Returns the results in wave order and the
/// number of points of each branch (0 for a failed one).
fn run_wave(
    exec: &Exec,
    wave: &[Pending],
    wave_start: usize,
    existing: &std::sync::Arc<Vec<Branch>>,
    seeds: &[Seed],
    overlap: &Overlap,
    used_ahead: &mut usize,
) -> (Vec<Result<Continued, OrbitError>>, Vec<usize>) {
    let mut by_cost: Vec<usize> = (0..wave.len()).collect();
    by_cost.sort_by_key(|&n| std::cmp::Reverse(wave[n].start.period));
    let mut results: Vec<(usize, Result<Continued, OrbitError>)> = exec
        .run_wave(wave, &by_cost, wave_start, existing, seeds)
        .into_iter()
        .enumerate()
        .map(|(n, (result, ahead))| {
            let result = if ahead {
                *used_ahead += 1;
                result.map(|c| settle_ahead(c, overlap, existing, wave_start + n, wave[n].parent))
            } else {
                result
            };
            (n, result)
        })
        .collect();
    results.sort_by_key(|r| r.0);
    let lengths: Vec<usize> = results
        .iter()
        .map(|r| r.1.as_ref().map_or(0, |c| c.branch.points.len()))
        .collect();
    (results.into_iter().map(|r| r.1).collect(), lengths)
}

/// Add the results of a wave to the family, in queue order: drop a branch whose start lies on
/// one computed before it (a seed found by a branch of the same wave), cut one short where it
/// runs onto one, and queue the orbits switched onto at its doublings that lie on no branch.
/// `lengths` are the branches' numbers of points ([`run_wave`]). The first error ends the family.
#[allow(clippy::too_many_arguments)]
fn add_wave(
    family: &mut Family,
    queue: &mut Vec<Pending>,
    wave: &[Pending],
    results: Vec<Result<Continued, OrbitError>>,
    lengths: &[usize],
    wave_start: usize,
    overlap: &Overlap,
    cs: &ContinuationSettings,
) -> Result<(), OrbitError> {
    let mut seed_free = true;
    let mut renumber: Vec<Option<usize>> = Vec::with_capacity(wave.len());
    for (n, (job, result)) in wave.iter().zip(results).enumerate() {
        let mut c = result?;
        let free = || {
            overlap
                .lies_on(&family.branches, 0, &c.branch.points[0])
                .is_none()
        };
        if !keeps(job.seed, n, lengths, &mut seed_free, free) {
            renumber.push(None);
            continue;
        }
        let index = family.branches.len();
        renumber.push(Some(index));
        let same_wave = &family.branches[wave_start..];
        if let Some((i, n)) = first_join(&c.branch, overlap, same_wave, wave_start) {
            cut_at(&mut c, i, n);
        }
        for b in &mut c.bifs {
            b.branch = index;
        }
        if let BranchEnd::Joins { branch: n, .. } = &mut c.branch.end
            && *n >= wave_start
        {
            // The in-flight self-join names the branch by its place in the wave.
            *n = renumber
                .get(*n - wave_start)
                .copied()
                .flatten()
                .unwrap_or(index);
        }
        let Continued {
            branch,
            bifs,
            children,
        } = c;
        family.bifurcations.extend(bifs);
        family.branches.push(branch);
        queue_children(queue, children, job, index, family, overlap, cs);
    }
    Ok(())
}

/// Whether the n-th branch of a wave (of the kind `seed`) is kept, its start lying on no branch
/// before it (`free`). Of a seed's halves, one that could not take a step only repeats the seed:
/// it is kept only if the other could not either (then the first half is the seed's one-point
/// branch). `seed_free` carries the first half's answer to the second.
fn keeps(
    seed: SeedHalf,
    n: usize,
    lengths: &[usize],
    seed_free: &mut bool,
    free: impl Fn() -> bool,
) -> bool {
    match seed {
        SeedHalf::No => free(),
        SeedHalf::First => {
            *seed_free = free();
            let other = lengths.get(n + 1).copied().unwrap_or(0);
            *seed_free && (lengths[n] > 1 || other <= 1)
        }
        SeedHalf::Second => *seed_free && lengths[n] > 1,
    }
}

/// Queue the orbits switched onto at the doublings of branch `index` (continued by `job`) that
/// lie on no branch of `family`.
fn queue_children(
    queue: &mut Vec<Pending>,
    children: Vec<Child>,
    job: &Pending,
    index: usize,
    family: &Family,
    overlap: &Overlap,
    cs: &ContinuationSettings,
) {
    for Child {
        ordinal: c,
        start: child,
        towards,
        ..
    } in children
    {
        let point = BranchPoint::new(cs.param.get(&child.params), &child);
        if overlap.lies_on(&family.branches, 0, &point).is_none() {
            queue.push(Pending {
                start: child,
                towards,
                doubled: true,
                parent: Some(index),
                seed: SeedHalf::No,
                root_period: job.root_period,
                key: child_key(&job.key, c),
            });
        }
    }
}

/// The first point after the start of `branch` that lies on one of `branches` (numbered from
/// `first`): its index, and that branch's.
fn first_join(
    branch: &Branch,
    overlap: &Overlap,
    branches: &[Branch],
    first: usize,
) -> Option<(usize, usize)> {
    (1..branch.points.len()).find_map(|i| {
        overlap
            .lies_on(branches, first, &branch.points[i])
            .map(|n| (i, n))
    })
}

/// Cut a continued branch at its point `i`, where it joins branch `n`, with the events and
/// switches before it.
fn cut_at(c: &mut Continued, i: usize, n: usize) {
    c.branch.points.truncate(i + 1);
    c.branch.end = BranchEnd::Joins {
        param: c.branch.points[i].param,
        branch: n,
    };
    c.bifs.retain(|b| b.segment < i);
    c.children.retain(|ch| ch.segment < i);
}

/// A periodic state of the coarse sweep: its place in the sweep's list, the parameter, the
/// state and its period.
pub(super) type Seed = (u32, f64, State, usize);

/// The orbit through a seed, polished by Newton's method (`None` where it does not converge).
/// Near a period doubling the sweep's transient decays slowly and a period-j orbit can pass for
/// period k = 2j: it is then the period-j orbit it is. The orbit is returned through its
/// stroboscopic point nearest the stator's centre (see the comment in the body).
pub(super) fn polish_seed(
    base: &Params,
    cs: &ContinuationSettings,
    seed: &Seed,
    seed_os: &OrbitSettings,
    cancel: &CancelToken,
) -> Option<FixedPoint> {
    let &(_, p, state, k) = seed;
    let params = cs.param.with(base, p);
    let mut fp = newton_fixed_point(&params, &state, k, seed_os, cancel).ok()?;
    if let Some(j) = shorter_period(&fp.points, 1e-3)
        && let Ok(short) = newton_fixed_point(&params, &fp.points[0], j, seed_os, cancel)
    {
        fp = short;
    }
    // Continue the orbit through its stroboscopic point farthest from the stator: which of the
    // k points the sweep's state happened to be depends on the parity of its transient, and one
    // in contact can move several times farther per unit of the parameter (a period-2 branch
    // from ω = 6 was 4.2 long in the state through one point, 0.64 through the other), so its
    // branch takes that many times more points.
    let inner = (0..fp.period)
        .min_by(|&i, &j| {
            let r2 = |s: &State| s[0] * s[0] + s[1] * s[1];
            r2(&fp.points[i]).total_cmp(&r2(&fp.points[j]))
        })
        .unwrap_or(0);
    if inner != 0
        && let Ok(shifted) =
            newton_fixed_point(&params, &fp.points[inner], fp.period, seed_os, cancel)
    {
        fp = shifted;
    }
    Some(fp)
}

/// The two halves of seed `n` (the orbit `fp`), continued towards either end of the range.
pub(super) fn seed_halves(fp: FixedPoint, n: u32, cs: &ContinuationSettings) -> [Pending; 2] {
    let k = fp.period;
    [
        Pending {
            start: fp.clone(),
            towards: cs.range().0,
            doubled: false,
            parent: None,
            seed: SeedHalf::First,
            root_period: k,
            key: vec![1, n, 0],
        },
        Pending {
            start: fp,
            towards: cs.range().1,
            doubled: false,
            parent: None,
            seed: SeedHalf::Second,
            root_period: k,
            key: vec![1, n, 1],
        },
    ]
}

/// The key of the c-th orbit switched onto from job `parent`.
pub(super) fn child_key(parent: &JobKey, c: usize) -> JobKey {
    let mut key = parent.clone();
    key.extend([2, c as u32]);
    key
}

/// A result computed ahead of its wave, as the wave would have computed it: that run saw only
/// the branches before the wave it was started in, and ran on where it now joins one of
/// `existing`. The continuation depends on the branches it is compared with only through where
/// it stops, so cutting it at its first point on one of `existing` (as [`continue_branch_beside`]
/// stops, a shorter period taking precedence) gives the same branch, events and switches.
/// `index` is its place in the family; `parent` the branch it was switched from.
fn settle_ahead(
    mut c: Continued,
    overlap: &Overlap,
    existing: &[Branch],
    index: usize,
    parent: Option<usize>,
) -> Continued {
    c.branch.parent = parent;
    let last = c.branch.points.len().saturating_sub(1);
    if let Some((i, n)) = first_join(&c.branch, overlap, existing, 0)
        && !(i == last && matches!(c.branch.end, BranchEnd::ShorterPeriod { .. }))
    {
        cut_at(&mut c, i, n);
    }
    if let BranchEnd::Joins { branch: n, .. } = &mut c.branch.end
        && *n == AHEAD
    {
        *n = index;
    }
    for b in &mut c.bifs {
        b.branch = index;
    }
    c
}
