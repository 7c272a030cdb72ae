//! The family's branch budget: which branches waiting get it first ([`Pending::rank`]: the
//! period-1 cascades, then the branches found directly, then their cascades) and which of them
//! make the next wave ([`next_wave`]), within `max_branches`.

use super::family::{Pending, SeedHalf};
use super::settings::ContinuationSettings;

impl Pending {
    /// Which branches the branch budget goes to first (smallest first): the period-1 branches
    /// with their period-doubling cascades, then the other branches found directly (the first
    /// orbit, the seeds), then their cascades; shorter periods first within each.
    pub(super) fn rank(&self) -> (u8, usize) {
        let class = if self.root_period == 1 {
            0
        } else if self.start.period == self.root_period {
            1
        } else {
            2
        };
        (class, self.start.period)
    }
}

/// The next wave from the branches waiting (`queue`), with `seeds` seeds not yet admitted and
/// `room` branches left in the budget, and the rest of the queue. Where the budget runs out, the
/// branches of [`Pending::rank`] come first; the cascades of branches that are not period 1 wait
/// while anything else can run (seeds included), so they get only the budget left over. The
/// demand counts the doublings a period-1 cascade waiting may still switch onto (up to
/// `max_period`), so its later branches, found only when their parents end, find the budget
/// still there.
pub(super) fn next_wave(
    queue: Vec<Pending>,
    seeds: usize,
    room: usize,
    cs: &ContinuationSettings,
) -> (Vec<Pending>, Vec<Pending>) {
    let cascade_room = |k: usize| (1..).take_while(|&n| k << n <= cs.max_period).count();
    let demand = queue.len()
        + 2 * seeds
        + queue
            .iter()
            .filter(|p| p.rank().0 == 0)
            .map(|p| cascade_room(p.start.period))
            .sum::<usize>();
    let defer = demand > room && (seeds > 0 || queue.iter().any(|p| p.rank().0 < 2));
    let (mut wave, mut rest) = select_wave(queue, room, defer);
    if wave.is_empty() && defer {
        (wave, rest) = select_wave(rest, room, false);
    }
    (wave, rest)
}

/// The branches of the next wave, at most `room`, in [`Pending::rank`] order (stable, so a
/// seed's two halves stay together; they are taken both or neither), and the rest. With
/// `defer_cascades`, the cascades of branches that are not period 1 are left for later.
pub(super) fn select_wave(
    mut queue: Vec<Pending>,
    room: usize,
    defer_cascades: bool,
) -> (Vec<Pending>, Vec<Pending>) {
    queue.sort_by_key(|p| p.rank());
    let (mut wave, mut rest) = (Vec::new(), Vec::new());
    let mut jobs = queue.into_iter();
    while let Some(job) = jobs.next() {
        let deferred = defer_cascades && job.rank().0 == 2;
        let pair: Vec<Pending> = if job.seed == SeedHalf::First {
            let second = jobs.next();
            debug_assert!(second.as_ref().is_some_and(|s| s.seed == SeedHalf::Second));
            std::iter::once(job).chain(second).collect()
        } else {
            vec![job]
        };
        if !deferred && wave.len() + pair.len() <= room {
            wave.extend(pair);
        } else {
            rest.extend(pair);
        }
    }
    (wave, rest)
}

/// Whether period k is in the period-doubling cascade of period j: k = j·2ⁿ, n ≥ 0.
pub(super) fn in_cascade_of(j: usize, k: usize) -> bool {
    j > 0 && k.is_multiple_of(j) && (k / j).is_power_of_two()
}
