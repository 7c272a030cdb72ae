//! Basin fractions across ω (Attractors.jl's global continuation, by sampling): at each ω of a
//! grid, M seeded starts drawn uniformly over a slice's window are mapped, their attractors
//! described, and the attractors of consecutive ω matched into one numbering.
//!
//! The samples of ω index w come from a generator seeded with (seed, w), so every ω is
//! reproducible by itself and the ω are mapped in parallel. Before the samples, the mapper runs
//! from `extra` starts (the states the up and down sweeps settled on at that ω): they put the
//! attractors the sweeps follow in the table even where their basin is small, and say which
//! attractor each sweep is on. They do not count in the fractions (f_a = samples on a / M).
//!
//! **Matching across ω.** Attractor a at ω_w and b at an earlier ω are the same when the
//! Hausdorff distance of their section points, relative to 1 + their magnitude, is below
//! [`MATCH_NEXT`] for b at ω_{w−1}, or [`MATCH_ACROSS`] with the same kind and period for b
//! seen further back (for two aperiodic sets, of their shadows (r, ṙ) on the paper's section
//! plane: a record covers its set only in part, and a rotation about the stator covers
//! different arcs at different ω); pairs are taken greedily from the closest, each attractor at most once.
//! The candidates are every id's latest appearance at any earlier ω, so an attractor that no
//! sample found at one ω keeps its id when found again. A period doubling continues its
//! attractor (period 1 and period 2 points are close), but a periodic attractor and an
//! aperiodic one are never the same (chaos born of an orbit is an attractor of its own, named
//! by what it is); labels (diverged, unresolved) continue their own kind. An attractor that matches nothing gets the next free id.

use rand::{RngExt, SeedableRng, rngs::StdRng};
use rayon::prelude::*;
use serde::Serialize;

use super::assemble::{Attractor, describe};
use super::attractor::{AttractorKind, hausdorff};
use super::mapper::{BasinSettings, Mapper};
use super::slice::Slice;
use std::sync::Mutex;

use crate::analysis::sweep::{Direction, Sweep, SweepStep};
use crate::model::{Params, State};
use crate::simulate::{CancelToken, IntegratorSettings, SimError};

/// The largest relative Hausdorff distance between an attractor and its continuation at the
/// next ω of the grid (a period-1 orbit's ẏ moves by 0.4–0.6 per Δω = 0.05 on the paper's
/// down branch: 0.15 relative).
pub const MATCH_NEXT: f64 = 0.3;

/// The same for an attractor last seen further back (missed by the samples in between): it must
/// also be of the same kind and period.
pub const MATCH_ACROSS: f64 = 0.15;

/// The largest number of samples per ω.
pub const MAX_SAMPLES: usize = 100_000;

/// Fractions across ω: the rotor, the mapper, the window sampled and the ω grid.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FractionProblem {
    pub params: Params,
    pub integrator: IntegratorSettings,
    pub settings: BasinSettings,
    /// The window the samples are drawn from (its counts are not used).
    pub slice: Slice,
    pub omegas: Vec<f64>,
    pub samples: usize,
    pub seed: u64,
}

/// The attractors at one ω.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FractionsAt {
    pub omega: f64,
    /// Its attractors (ids across ω after [`match_across`]), fraction of the samples each.
    pub attractors: Vec<Attractor>,
    /// For each extra start, (its name, the id of the attractor it went to).
    pub followed: Vec<(String, u32)>,
}

impl FractionProblem {
    /// Sample `s` of ω index `w`.
    pub fn sample(&self, w: usize, rng: &mut StdRng) -> State {
        let (x, y) = (&self.slice.x, &self.slice.y);
        let _ = w;
        self.slice.state_at(
            x.from + (x.to - x.from) * rng.random::<f64>(),
            y.from + (y.to - y.from) * rng.random::<f64>(),
        )
    }

    /// The attractors at ω index `w`, after the `extra` starts (named), numbered as found.
    pub fn at(
        &self,
        w: usize,
        extra: &[(String, State)],
        cancel: &CancelToken,
    ) -> Result<FractionsAt, SimError> {
        let params = self.params.with_omega(self.omegas[w]);
        let mut mapper = Mapper::new(&params, &self.integrator, &self.settings);
        let mut followed = Vec::with_capacity(extra.len());
        for (name, z) in extra {
            let o = mapper.map(z, cancel)?;
            followed.push((name.clone(), o.attractor as u32));
        }
        let mut rng =
            StdRng::seed_from_u64(self.seed ^ (w as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let mut counts = Vec::new();
        for _ in 0..self.samples {
            let z = self.sample(w, &mut rng);
            let a = mapper.map(&z, cancel)?.attractor;
            if counts.len() <= a {
                counts.resize(a + 1, 0usize);
            }
            counts[a] += 1;
        }
        let table = mapper.found();
        counts.resize(table.len(), 0);
        let mut attractors = Vec::with_capacity(table.len());
        for (id, found) in table.iter().enumerate() {
            let mut a = describe(&params, &self.integrator, found, id as u32, cancel)?;
            a.fraction = counts[id] as f64 / self.samples.max(1) as f64;
            attractors.push(a);
        }
        Ok(FractionsAt {
            omega: self.omegas[w],
            attractors,
            followed,
        })
    }

    /// Every ω (in parallel on `threads`, 0: all cores), `extra(w)` giving each ω's extra
    /// starts, matched across ω. `progress(done)` after each ω.
    pub fn run(
        &self,
        extra: &(dyn Fn(usize) -> Vec<(String, State)> + Sync),
        threads: usize,
        cancel: &CancelToken,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<FractionsAt>, SimError> {
        let threads = if threads == 0 {
            crate::analysis::parallel::default_threads()
        } else {
            threads
        };
        let pool = crate::analysis::parallel::pool(threads)
            .map_err(|e| SimError::Internal(format!("cannot start the basin threads: {e}")))?;
        let done = std::sync::atomic::AtomicUsize::new(0);
        let mut all = pool.install(|| {
            (0..self.omegas.len())
                .into_par_iter()
                .with_max_len(1)
                .map(|w| {
                    let r = self.at(w, &extra(w), cancel);
                    progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
                    r
                })
                .collect::<Result<Vec<_>, _>>()
        })?;
        match_across(&mut all);
        Ok(all)
    }
}

/// The states the up and the down sweep of `sweep` settled on at each ω of its grid (its grid is
/// the fractions' ω grid), named `up` and `down`: the extra starts of [`FractionProblem::run`].
/// `on_step` is called as each sweep step finishes.
pub fn sweep_states(
    sweep: &Sweep,
    cancel: &CancelToken,
    on_step: &(dyn Fn() + Sync),
) -> Result<Vec<Vec<(String, State)>>, SimError> {
    let collected: Mutex<Vec<SweepStep>> = Mutex::new(Vec::new());
    for r in sweep.run_concurrently(&Direction::BOTH, cancel, &|s| {
        if let Ok(mut c) = collected.lock() {
            c.push(s);
        }
        on_step();
    }) {
        r?;
    }
    let steps = collected.into_inner().unwrap_or_default();
    let mut per_omega = vec![Vec::new(); sweep.settings.steps];
    for d in Direction::BOTH {
        for s in steps.iter().filter(|s| s.direction == d) {
            if let Some(v) = per_omega.get_mut(s.index) {
                v.push((d.to_string(), s.end));
            }
        }
    }
    Ok(per_omega)
}

/// The points' shadows on the paper's section plane, (r, ṙ, 0, 0): rotation-invariant, so two
/// records of a rotation about the stator that cover different arcs of it (a near-resonant
/// dry-whip runaway at r ≈ 1 772) still match.
fn section_shadow(points: &[State]) -> Vec<State> {
    points
        .iter()
        .map(|p| {
            let (r, rdot) = crate::model::radius_and_rate(p);
            [r, rdot, 0.0, 0.0]
        })
        .collect()
}

/// Renumber the attractors of consecutive ω so that an attractor keeps its id along ω (the
/// rules of the module documentation). The attractors at each ω are left sorted by id.
pub fn match_across(list: &mut [FractionsAt]) {
    let mut next = 0u32;
    // Every id's latest appearance, with the index of the ω it was seen at.
    let mut previous: Vec<(usize, Attractor)> = Vec::new();
    for (w, at) in list.iter_mut().enumerate() {
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for (c, a) in at.attractors.iter().enumerate() {
            for (p, (seen, b)) in previous.iter().enumerate() {
                let adjacent = *seen + 1 == w;
                let d = if a.kind.is_aperiodic() && b.kind.is_aperiodic() {
                    hausdorff(&section_shadow(&a.points), &section_shadow(&b.points))
                } else if a.kind == AttractorKind::Periodic && b.kind == AttractorKind::Periodic {
                    if adjacent || a.period == b.period {
                        hausdorff(&a.points, &b.points)
                    } else {
                        f64::INFINITY
                    }
                } else if a.kind == b.kind {
                    0.0
                } else {
                    f64::INFINITY
                };
                let bound = if adjacent { MATCH_NEXT } else { MATCH_ACROSS };
                if d < bound {
                    // The same period first: a period doubling continues an attractor only
                    // where no orbit of its own period does.
                    let rank = d + if a.period == b.period { 0.0 } else { 1.0 };
                    pairs.push((rank, c, p));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let mut ids: Vec<Option<u32>> = vec![None; at.attractors.len()];
        let mut taken = vec![false; previous.len()];
        for (_, c, p) in pairs {
            if ids[c].is_none() && !taken[p] {
                ids[c] = Some(previous[p].1.id);
                taken[p] = true;
            }
        }
        let local: Vec<u32> = at.attractors.iter().map(|a| a.id).collect();
        for (a, id) in at.attractors.iter_mut().zip(ids) {
            a.id = id.unwrap_or_else(|| {
                next += 1;
                next - 1
            });
            next = next.max(a.id + 1);
        }
        for f in &mut at.followed {
            if let Some(c) = local.iter().position(|&l| l == f.1) {
                f.1 = at.attractors[c].id;
            }
        }
        at.attractors.sort_by_key(|a| a.id);
        // An attractor no sample landed on at one ω (a basin of 1 % and 200 samples) keeps its
        // id when it is found again.
        previous.retain(|(_, b)| at.attractors.iter().all(|a| a.id != b.id));
        previous.extend(at.attractors.iter().map(|a| (w, a.clone())));
        previous.sort_by_key(|(_, a)| a.id);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn attractor(id: u32, kind: AttractorKind, points: Vec<State>) -> Attractor {
        Attractor {
            id,
            kind,
            period: (kind == AttractorKind::Periodic).then_some(points.len()),
            fraction: 0.5,
            r_min: None,
            r_max: None,
            points,
            multipliers: None,
            lambda: None,
            slowly_converging: false,
            regime: None,
            whirl: None,
            label: String::new(),
            why: None,
        }
    }

    /// Points on a circle of radius r about the stator's centre, covering the arc
    /// [a, a + span) (a rotation about the stator, seen over one record).
    fn arc(r: f64, a: f64, span: f64) -> Vec<State> {
        (0..64)
            .map(|i| {
                let t = a + span * i as f64 / 64.0;
                [
                    r * t.cos(),
                    r * t.sin(),
                    -6.0 * r * t.sin(),
                    6.0 * r * t.cos(),
                ]
            })
            .collect()
    }

    #[test]
    fn an_attractor_keeps_its_id_across_an_omega_without_samples_and_across_arcs() {
        let orbit = |x: f64| vec![[x, 0.5, 0.0, 1.0]];
        let at = |omega: f64, attractors: Vec<Attractor>| FractionsAt {
            omega,
            followed: vec![("up".into(), attractors[0].id)],
            attractors,
        };
        let mut list = vec![
            at(
                1.0,
                vec![
                    attractor(0, AttractorKind::Periodic, orbit(0.9)),
                    attractor(1, AttractorKind::QuasiPeriodic, arc(1772.0, 0.0, 2.0)),
                ],
            ),
            // The runaway missed by every sample here.
            at(
                1.1,
                vec![attractor(0, AttractorKind::Periodic, orbit(0.91))],
            ),
            // Found again on another arc, and a new orbit far from the first.
            at(
                1.2,
                vec![
                    attractor(0, AttractorKind::QuasiPeriodic, arc(1772.3, 3.5, 2.0)),
                    attractor(1, AttractorKind::Periodic, orbit(0.92)),
                    attractor(2, AttractorKind::Periodic, orbit(-3.0)),
                ],
            ),
        ];
        match_across(&mut list);
        let ids = |w: usize| -> Vec<(u32, f64)> {
            list[w]
                .attractors
                .iter()
                .map(|a| (a.id, a.points[0][0]))
                .collect()
        };
        assert_eq!(ids(1), vec![(0, 0.91)]);
        let last = ids(2);
        assert!(last.contains(&(0, 0.92)), "the orbit continues: {last:?}");
        assert!(
            last.iter().any(|&(id, x)| id == 1 && x.abs() > 1000.0),
            "the runaway keeps id 1: {last:?}"
        );
        assert!(
            last.contains(&(2, -3.0)),
            "a new attractor gets the next id: {last:?}"
        );
        // The sweep that followed the runaway's local index at 1.2 now names its id.
        assert_eq!(list[2].followed, vec![("up".to_string(), 1)]);
    }
}
