//! Which attractor a start goes to: the stroboscopic map P iterated from it until the motion is
//! known, with a table of the attractors found so far (after Attractors.jl's recurrence
//! mapper, with the periodic case decided by the orbit's own recurrence and by shooting).
//!
//! From z₀, z_{n+1} = P(z_n) is taken period by period. The run ends at the first of
//!
//! 1. **a known periodic attractor**: z_n within `match_tol`·(1 + |p|∞) of one of its points p
//!    for `match_periods` periods in a row;
//! 2. **a known aperiodic attractor**: z_n in its box set (the boxes of its recorded points,
//!    widened by one box) for `aperiodic_hits` periods in a row, visiting at least
//!    min(12, half its own boxes) different boxes of its own (a periodic motion that converges
//!    inside a chaotic set's hull visits few);
//! 3. **a known basin**: z_n in boxes of the row's *basin grid* (the boxes every earlier run of
//!    this mapper passed through on its way to its attractor, edges `basin_box` in x, y and
//!    `basin_box`·ω in ẋ, ẏ) of one attractor for `basin_hits` periods in a row;
//! 4. **a new periodic attractor**: |z_n − z_{n−k}| and |z_{n−k} − z_{n−2k}| both at most
//!    `settle_tol`·(1 + |z_n|∞) for some k ≤ `max_period`, its least period and points then
//!    found by Newton on P^d for the divisors d of k ([`least_period_orbit`]: a multiplier near
//!    −1 makes the motion repeat with 2k first);
//! 5. **a record of the motion**, every `record` periods from `aperiodic_after` on: the last
//!    `record` points, stationary when ≥ 90 % of the second half lies in the box set of the first
//!    half. A stationary record is first offered to shooting ([`crate::orbit::confirm_orbit`]:
//!    a slowly converging periodic orbit is periodic with its multipliers, not a long record);
//!    otherwise it is a new aperiodic attractor (or a known one, [`Found::same_as`]);
//! 6. **a failure**: a non-finite state, |z|∞ > `diverge_radius` or an integration failure is
//!    `diverged`; `max_periods` without any of the above is `unresolved`.
//!
//! A mapper runs its starts one after another: its table and basin grid grow with each, so the
//! result of a start depends on the starts before it. Pieces of work (a row of a basin map, a
//! chunk of samples) each have their own mapper started from the same seeds, so the result does
//! not depend on threads, shards or interruptions.

use std::collections::{HashMap, HashSet};

use super::attractor::{AttractorKind, Found, KEPT_POINTS, distance, magnitude, nearest};
use crate::model::{Params, State};
use crate::orbit::{OrbitSettings, confirm_orbit, least_period_orbit};
use crate::simulate::{CancelToken, IntegratorSettings, SimError, Simulation};

/// The mapper's budgets and tolerances (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BasinSettings {
    pub max_periods: usize,
    pub settle_tol: f64,
    pub max_period: usize,
    pub match_tol: f64,
    pub match_periods: usize,
    pub aperiodic_after: usize,
    pub record: usize,
    pub aperiodic_hits: usize,
    pub basin_box: f64,
    pub basin_hits: usize,
    pub diverge_radius: f64,
}

impl Default for BasinSettings {
    fn default() -> Self {
        BasinSettings {
            max_periods: 4000,
            settle_tol: 1e-6,
            max_period: 32,
            match_tol: 1e-3,
            match_periods: 3,
            aperiodic_after: 400,
            record: 600,
            aperiodic_hits: 30,
            basin_box: 0.01,
            basin_hits: 10,
            diverge_radius: 1e6,
        }
    }
}

/// The boxes per coordinate over an aperiodic set's extent: coarse enough that a few hundred
/// points of a chaotic set cover it (the second half of a 600-point record then lies ≥ 90 % in
/// the first half's widened boxes), fine enough to keep coexisting sets apart.
const BOXES_PER_EXTENT: f64 = 12.0;

/// Boxes of edge `edge[d]` in coordinate d, keyed by ⌊z_d / edge_d⌋.
#[derive(Clone, Debug)]
struct Boxes {
    edge: [f64; 4],
}

impl Boxes {
    fn key(&self, z: &State) -> [i64; 4] {
        std::array::from_fn(|d| (z[d] / self.edge[d]).floor().clamp(-9e18, 9e18) as i64)
    }
}

/// An aperiodic set as boxes: each recorded point's box and its 3⁴ − 1 neighbours.
#[derive(Clone, Debug)]
struct BoxSet {
    boxes: Boxes,
    /// The widened set.
    wide: HashSet<[i64; 4]>,
    /// The number of boxes the points themselves occupy.
    own: usize,
}

impl BoxSet {
    /// The box set of `points` with edges of 1/[`BOXES_PER_EXTENT`] of their extent in each coordinate (at least
    /// 1e-9·(1 + |z|∞)).
    fn of(points: &[State]) -> BoxSet {
        let scale = points.iter().map(magnitude).fold(0.0, f64::max);
        let edge = std::array::from_fn(|d| {
            let v = points.iter().map(|p| p[d]);
            let extent =
                v.clone().fold(f64::NEG_INFINITY, f64::max) - v.fold(f64::INFINITY, f64::min);
            (extent / BOXES_PER_EXTENT).max(1e-9 * (1.0 + scale))
        });
        let boxes = Boxes { edge };
        let own: HashSet<[i64; 4]> = points.iter().map(|p| boxes.key(p)).collect();
        let mut wide = HashSet::with_capacity(own.len() * 81);
        for k in &own {
            for n in 0..81 {
                let mut c = *k;
                let mut m = n;
                for v in &mut c {
                    *v += (m % 3) as i64 - 1;
                    m /= 3;
                }
                wide.insert(c);
            }
        }
        BoxSet {
            boxes,
            wide,
            own: own.len(),
        }
    }

    fn contains(&self, z: &State) -> bool {
        self.wide.contains(&self.boxes.key(z))
    }
}

/// An attractor in the mapper's table.
#[derive(Clone, Debug)]
pub struct Known {
    pub found: Found,
    /// An aperiodic attractor's box set (built from its whole record).
    set: Option<BoxSet>,
}

impl Known {
    fn new(found: Found, record: Option<&[State]>) -> Known {
        let set = match record {
            Some(r) if found.kind.is_aperiodic() => Some(BoxSet::of(r)),
            _ => None,
        };
        Known { found, set }
    }
}

/// A label in the basin grid that two attractors claimed.
const CONFLICT: u32 = u32::MAX;

/// Which attractor each start goes to, for one piece of work (see the module documentation).
#[derive(Clone, Debug)]
pub struct Mapper {
    params: Params,
    integrator: IntegratorSettings,
    settings: BasinSettings,
    orbit: OrbitSettings,
    table: Vec<Known>,
    grid: Boxes,
    basin: HashMap<[i64; 4], u32>,
}

/// What a run from one start found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Outcome {
    /// The attractor's index in the mapper's table.
    pub attractor: usize,
    /// Periods integrated.
    pub periods: usize,
}

impl Mapper {
    /// A mapper with an empty table.
    pub fn new(
        params: &Params,
        integrator: &IntegratorSettings,
        settings: &BasinSettings,
    ) -> Mapper {
        let b = settings.basin_box;
        let w = params.omega;
        Mapper {
            params: *params,
            integrator: *integrator,
            settings: *settings,
            orbit: OrbitSettings::default(),
            table: Vec::new(),
            grid: Boxes {
                edge: [b, b, b * w, b * w],
            },
            basin: HashMap::new(),
        }
    }

    /// The same mapper with a table to start from (the seeds' attractors, found by another
    /// mapper; its basin grid is not taken over).
    pub fn with_table(mut self, table: Vec<Known>) -> Mapper {
        self.table = table;
        self
    }

    /// The attractors found so far, in the order found.
    pub fn table(&self) -> &[Known] {
        &self.table
    }

    /// The table's attractors.
    pub fn found(&self) -> Vec<Found> {
        self.table.iter().map(|k| k.found.clone()).collect()
    }

    /// The parameters mapped.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Run from `start` until its attractor is known (the rules of the module documentation).
    /// Only cancellation is an error; failures are `diverged` labels.
    pub fn map(&mut self, start: &State, cancel: &CancelToken) -> Result<Outcome, SimError> {
        let mut trajectory = vec![*start];
        let found = self.run(start, &mut trajectory, cancel)?;
        let periods = trajectory.len() - 1;
        let attractor = match found {
            Decided::Known(a) => a,
            Decided::New(found, record) => self.insert(found, record.as_deref()),
        };
        if self.table[attractor].found.kind.has_points() {
            let label = attractor as u32;
            for z in &trajectory {
                let key = self.grid.key(z);
                let slot = self.basin.entry(key).or_insert(label);
                if *slot != label {
                    *slot = CONFLICT;
                }
            }
        }
        Ok(Outcome { attractor, periods })
    }

    /// The index of `found` in the table: a known one it is the same as, else appended.
    fn insert(&mut self, found: Found, record: Option<&[State]>) -> usize {
        if let Some(a) = self.table.iter().position(|k| k.found.same_as(&found)) {
            return a;
        }
        self.table.push(Known::new(found, record));
        self.table.len() - 1
    }

    fn run(
        &self,
        start: &State,
        trajectory: &mut Vec<State>,
        cancel: &CancelToken,
    ) -> Result<Decided, SimError> {
        let s = &self.settings;
        if let Some(d) = self.diverged(start) {
            return Ok(d);
        }
        let mut sim = Simulation::new(&self.params, &self.integrator, *start);
        let mut streaks = Streaks::default();
        let mut next_record = s.aperiodic_after + s.record;
        for n in 1..=s.max_periods {
            match sim.run_period_cancellable(0, cancel, |_, _| {}) {
                Ok(()) => {}
                Err(SimError::Cancelled) => return Err(SimError::Cancelled),
                Err(e) => {
                    return Ok(Decided::New(
                        Found::label(AttractorKind::Diverged, e.to_string()),
                        None,
                    ));
                }
            }
            let z = *sim.state();
            trajectory.push(z);
            if let Some(d) = self.diverged(&z) {
                return Ok(d);
            }
            if let Some(a) = self.known_near(&z, &mut streaks) {
                return Ok(Decided::Known(a));
            }
            if let Some(found) = self.repeats(trajectory) {
                return Ok(Decided::New(self.least_period(found, cancel)?, None));
            }
            if n == next_record {
                next_record += s.record;
                let record = &trajectory[trajectory.len() - s.record..];
                if let Some(d) = self.recorded(record, cancel)? {
                    return Ok(d);
                }
            }
        }
        Ok(Decided::New(
            Found::label(
                AttractorKind::Unresolved,
                format!("no attractor within {} periods", s.max_periods),
            ),
            None,
        ))
    }

    fn diverged(&self, z: &State) -> Option<Decided> {
        let ok = z.iter().all(|v| v.is_finite()) && magnitude(z) <= self.settings.diverge_radius;
        (!ok).then(|| {
            Decided::New(
                Found::label(
                    AttractorKind::Diverged,
                    format!("|state| beyond {:e}", self.settings.diverge_radius),
                ),
                None,
            )
        })
    }

    /// Rules 1–3: the attractor whose neighbourhood, set or basin z has been in long enough.
    fn known_near(&self, z: &State, st: &mut Streaks) -> Option<usize> {
        let s = &self.settings;
        let mut periodic = None;
        let mut aperiodic = None;
        for (a, known) in self.table.iter().enumerate() {
            let f = &known.found;
            if f.kind == AttractorKind::Periodic && periodic.is_none() {
                if nearest(z, &f.points) <= s.match_tol * (1.0 + magnitude(z)) {
                    periodic = Some(a);
                }
            } else if let Some(set) = &known.set
                && aperiodic.is_none()
                && set.contains(z)
            {
                aperiodic = Some(a);
            }
        }
        if st.periodic.bump(periodic) >= s.match_periods {
            return periodic;
        }
        if let Some(a) = aperiodic {
            let set = self.table[a].set.as_ref().expect("aperiodic with a set");
            let own = set.boxes.key(z);
            if st.aperiodic.bump(Some(a)) == 1 {
                st.visited.clear();
            }
            if !st.visited.contains(&own) {
                st.visited.push(own);
            }
            let distinct = 12.min(set.own.div_ceil(2));
            if st.aperiodic.count >= s.aperiodic_hits && st.visited.len() >= distinct {
                return Some(a);
            }
        } else {
            st.aperiodic.bump(None);
        }
        let label = self
            .basin
            .get(&self.grid.key(z))
            .copied()
            .filter(|&l| l != CONFLICT)
            .map(|l| l as usize);
        if st.basin.bump(label) >= s.basin_hits {
            return label;
        }
        None
    }

    /// Rule 4: a period-k repetition of the last points, twice in a row.
    fn repeats(&self, t: &[State]) -> Option<Found> {
        let n = t.len() - 1;
        let z = &t[n];
        let tol = self.settings.settle_tol * (1.0 + magnitude(z));
        let k = (1..=self.settings.max_period)
            .take_while(|&k| n >= 2 * k)
            .find(|&k| {
                distance(z, &t[n - k]) <= tol && distance(&t[n - k], &t[n - 2 * k]) <= tol
            })?;
        Some(Found {
            kind: AttractorKind::Periodic,
            period: Some(k),
            points: t[n + 1 - k..=n].to_vec(),
            shooting_mu: None,
            why: None,
        })
    }

    /// A counted period-k orbit reduced to its least period by Newton
    /// ([`least_period_orbit`]; the counted points where Newton finds no stable orbit near).
    fn least_period(&self, found: Found, cancel: &CancelToken) -> Result<Found, SimError> {
        let (Some(k), Some(z)) = (found.period, found.points.last()) else {
            return Ok(found);
        };
        let near = self.settings.match_tol * (1.0 + magnitude(z));
        Ok(
            match least_period_orbit(&self.params, z, k, near, &self.orbit, cancel)? {
                Some(fp) => Found {
                    period: Some(fp.period),
                    points: fp.points,
                    ..found
                },
                None => found,
            },
        )
    }

    /// Rule 5: a stationary record is a periodic orbit by shooting, or an aperiodic set.
    fn recorded(
        &self,
        record: &[State],
        cancel: &CancelToken,
    ) -> Result<Option<Decided>, SimError> {
        let half = record.len() / 2;
        let first = BoxSet::of(&record[..half]);
        let inside = record[half..].iter().filter(|z| first.contains(z)).count();
        if (inside as f64) < 0.9 * (record.len() - half) as f64 {
            return Ok(None);
        }
        match confirm_orbit(
            &self.params,
            record,
            self.settings.max_period,
            &self.orbit,
            cancel,
        ) {
            Ok(Some(fp)) => {
                return Ok(Some(Decided::New(
                    Found {
                        kind: AttractorKind::Periodic,
                        period: Some(fp.period),
                        shooting_mu: Some(fp.mu_max()),
                        points: fp.points,
                        why: None,
                    },
                    None,
                )));
            }
            Ok(None) => {}
            Err(SimError::Cancelled) => return Err(SimError::Cancelled),
            Err(_) => {}
        }
        let step = record.len().div_ceil(KEPT_POINTS);
        let kept: Vec<State> = record.iter().step_by(step).copied().collect();
        let found = Found {
            kind: AttractorKind::Aperiodic,
            period: None,
            points: kept,
            shooting_mu: None,
            why: None,
        };
        if let Some(a) = self.table.iter().position(|k| k.found.same_as(&found)) {
            return Ok(Some(Decided::Known(a)));
        }
        Ok(Some(Decided::New(found, Some(record.to_vec()))))
    }
}

/// How a run ended: at a table entry, or with something new (with its record, for a set).
enum Decided {
    Known(usize),
    New(Found, Option<Vec<State>>),
}

/// A count of consecutive periods with the same label.
#[derive(Default)]
struct Streak {
    label: Option<usize>,
    count: usize,
}

impl Streak {
    /// Count `label` (a miss resets); returns the count (0 on a miss).
    fn bump(&mut self, label: Option<usize>) -> usize {
        match label {
            Some(l) if self.label == Some(l) => self.count += 1,
            Some(_) => self.count = 1,
            None => self.count = 0,
        }
        self.label = label;
        self.count
    }
}

#[derive(Default)]
struct Streaks {
    periodic: Streak,
    aperiodic: Streak,
    basin: Streak,
    visited: Vec<[i64; 4]>,
}
