//! The session's basins: the basin map of the default slice (x, y ∈ [−1.3, 1.3], ẋ = ẏ = 0 at
//! forcing phase 0) at the cursor's ω, computed coarse ([`COARSE`]², shown at once) then fine
//! (the slice of `rubscope basins --omega W`, [`Slice::default`]: its map and files are the
//! command line's), only while the basins view is shown, and what the view draws of it.
//!
//! Cell (i, j) of the fine grid starts at z = (x_i, y_j, 0, 0) with x_i = −1.3 + 2.6 i/(n − 1);
//! it shows its fine row's attractor once that row is in, else the attractor of the coarse cell
//! nearest it, else nothing yet. Each attractor gets a *slot* (its colour and letter) the first
//! time it is seen, and keeps it from the coarse map to the fine rows and the fine map: two
//! descriptions are one attractor when [`Found::same_as`] says so (the rule `assemble` matches
//! rows by). A moved ω or any changed parameter asks for another map: the stale job is cancelled
//! and the new one starts; complete maps are kept ([`KEPT`]) so going back shows one at once,
//! and the ω of every kept map with more than one attractor is marked on the diagram.
//!
//! On request (`f` in the view), once both sweeps are complete, the basin fractions across the
//! K–ω grid of the shown level ([`FRACTION_SAMPLES`] seeded starts per ω, each ω's mapper first
//! given the up and down sweeps' states there: `rubscope basins --omega A:B:N --samples M`) mark
//! every ω where more than one attractor is found (sampled or followed by a sweep).

use crate::analysis::basins::fractions::{FractionProblem, FractionsAt};
use crate::analysis::basins::{
    Attractor, AttractorKind, BasinMap, BasinProblem, BasinRow, BasinSettings, Found, Slice,
    SliceAxis,
};
use crate::model::Params;
use crate::preset::Preset;
use crate::simulate::{CancelToken, IntegratorSettings};
use crate::worker::{Job, JobKind, Report, Request, run_job};

use super::{JobState, Session};

/// Cells per axis of the coarse map (shown while the fine one computes).
pub const COARSE: usize = 26;

/// Complete maps kept for going back to an ω (each some 10⁴ cells and its attractors).
pub const KEPT: usize = 12;

/// Samples per ω of the explorer's fractions: a cheap look, a few seconds a dozen ω on two
/// cores (`rubscope basins --samples` for the converged fractions).
pub const FRACTION_SAMPLES: usize = 24;

/// What fractions are of: the parameters (ω aside, the grid is the level's) and the integrator.
pub type FractionKey = (Params, IntegratorSettings);

/// The [`FractionKey`] of `preset`.
pub fn fraction_key(preset: &Preset) -> FractionKey {
    (preset.model.with_omega(0.0), preset.integrator)
}

/// The attractors at one ω of a fractions run that have section points and were sampled or
/// followed by a sweep, the dry-whip runaway aside (it holds the window's corners at nearly every
/// ω: counted, it would mark coexistence everywhere).
pub fn present(at: &FractionsAt) -> usize {
    at.attractors
        .iter()
        .filter(|a| {
            a.kind.has_points()
                && !a.is_dry_whip()
                && (a.fraction > 0.0 || at.followed.iter().any(|(_, id)| *id == a.id))
        })
        .count()
}

/// The fine map of `preset` at its ω: `rubscope basins --omega W` with its defaults.
pub fn fine_problem(preset: &Preset) -> BasinProblem {
    BasinProblem {
        params: preset.model,
        integrator: preset.integrator,
        settings: BasinSettings::default(),
        slice: Slice::default(),
    }
}

/// The coarse map over the same window as `fine`, [`COARSE`] cells per axis.
pub fn coarse_problem(fine: &BasinProblem) -> BasinProblem {
    let axis = |a: SliceAxis| SliceAxis { count: COARSE, ..a };
    BasinProblem {
        slice: Slice {
            x: axis(fine.slice.x),
            y: axis(fine.slice.y),
            at: fine.slice.at,
        },
        ..fine.clone()
    }
}

/// The description of a described attractor that [`Found::same_as`] compares.
fn found_of(a: &Attractor) -> Found {
    Found {
        kind: a.kind,
        period: a.period,
        points: a.points.clone(),
        shooting_mu: None,
        why: a.why.clone(),
    }
}

/// One map's data as it arrives.
#[derive(Clone, Debug, PartialEq)]
pub struct BasinsData {
    fine_problem: BasinProblem,
    coarse: Option<BasinMap>,
    /// The coarse map's cells as slots, row-major.
    coarse_cells: Vec<u32>,
    /// By fine row index.
    rows: Vec<Option<BasinRow>>,
    rows_done: usize,
    fine: Option<BasinMap>,
    /// The fine grid's cells as slots, row-major, `None` where the row is not in.
    cells: Vec<Option<u32>>,
    /// One description per slot, in order of first sight.
    slots: Vec<Found>,
    /// The index of the fine problem in the job's list (0 when the coarse map was in before).
    fine_stage: usize,
}

/// One line of the legend: a slot and what is known of its attractor.
#[derive(Clone, Debug, PartialEq)]
pub struct LegendEntry<'a> {
    pub slot: u32,
    pub kind: AttractorKind,
    pub period: Option<usize>,
    /// The described attractor (of the fine map once assembled, else of the coarse one).
    pub attractor: Option<&'a Attractor>,
    /// Its share of the cells of the map it is described in.
    pub fraction: Option<f64>,
    pub integrity: Option<f64>,
}

impl BasinsData {
    /// Nothing computed yet of the map `fine`.
    pub fn new(fine: BasinProblem) -> BasinsData {
        let (nx, ny) = (fine.slice.x.count, fine.slice.y.count);
        BasinsData {
            fine_problem: fine,
            coarse: None,
            coarse_cells: Vec::new(),
            rows: vec![None; ny],
            rows_done: 0,
            fine: None,
            cells: vec![None; nx * ny],
            slots: Vec::new(),
            fine_stage: 1,
        }
    }

    /// What the map is of (its fine problem).
    pub fn problem(&self) -> &BasinProblem {
        &self.fine_problem
    }

    /// The ω of the map.
    pub fn omega(&self) -> f64 {
        self.fine_problem.params.omega
    }

    /// The fine map, once assembled.
    pub fn fine(&self) -> Option<&BasinMap> {
        self.fine.as_ref()
    }

    /// The coarse map, once assembled.
    pub fn coarse(&self) -> Option<&BasinMap> {
        self.coarse.as_ref()
    }

    /// The best assembled map: the fine one, else the coarse one.
    pub fn best(&self) -> Option<&BasinMap> {
        self.fine.as_ref().or(self.coarse.as_ref())
    }

    /// Fine rows in so far (of the fine grid's).
    pub fn rows_done(&self) -> (usize, usize) {
        (self.rows_done, self.rows.len())
    }

    /// Whether the fine map is assembled.
    pub fn complete(&self) -> bool {
        self.fine.is_some()
    }

    /// The slot of `found`, a new one if no slot's attractor is the same.
    fn slot_of(&mut self, found: &Found) -> u32 {
        let at = self
            .slots
            .iter()
            .position(|s| s.same_as(found))
            .unwrap_or_else(|| {
                self.slots.push(found.clone());
                self.slots.len() - 1
            });
        at as u32
    }

    /// The slots of a map's attractors, by id.
    fn slots_of_map(&mut self, map: &BasinMap) -> Vec<u32> {
        map.attractors
            .iter()
            .map(|a| self.slot_of(&found_of(a)))
            .collect()
    }

    /// Take a report of stage `stage` of the job; rows of the coarse stage are not kept (its
    /// map is), a row or map not of this data's grids is ignored.
    pub fn insert(&mut self, stage: usize, report: Report) {
        match report {
            Report::BasinRow { row, .. } if stage == self.fine_stage => self.insert_row(*row),
            Report::BasinMap { map, .. } => self.insert_map(*map),
            _ => {}
        }
    }

    fn insert_row(&mut self, row: BasinRow) {
        let nx = self.fine_problem.slice.x.count;
        let j = row.row;
        if row.cells.len() != nx || self.rows.get(j).is_none_or(Option::is_some) {
            return;
        }
        let slots: Vec<u32> = row.attractors.iter().map(|f| self.slot_of(f)).collect();
        if self.fine.is_none() {
            for (cell, &c) in self.cells[j * nx..(j + 1) * nx].iter_mut().zip(&row.cells) {
                *cell = slots.get(c as usize).copied();
            }
        }
        self.rows[j] = Some(row);
        self.rows_done += 1;
    }

    fn insert_map(&mut self, map: BasinMap) {
        let slots = self.slots_of_map(&map);
        let of = |labels: &[u32]| -> Vec<u32> {
            labels
                .iter()
                .map(|&l| slots.get(l as usize).copied().unwrap_or(0))
                .collect()
        };
        if map.problem == self.fine_problem {
            self.cells = of(&map.labels).into_iter().map(Some).collect();
            self.rows_done = self.rows.len();
            self.fine = Some(map);
        } else if map.problem == coarse_problem(&self.fine_problem) {
            self.coarse_cells = of(&map.labels);
            self.coarse = Some(map);
        }
    }

    /// The fine grid's size (nx, ny).
    pub fn size(&self) -> (usize, usize) {
        let s = &self.fine_problem.slice;
        (s.x.count, s.y.count)
    }

    /// Every slot's description, in order of first sight (the view's colours and letters).
    pub fn slots(&self) -> &[Found] {
        &self.slots
    }

    /// The slot of fine cell (i, j), once its row is in.
    pub fn fine_cell(&self, i: usize, j: usize) -> Option<u32> {
        let (nx, _) = self.size();
        self.cells
            .get(j * nx + i)
            .copied()
            .flatten()
            .filter(|_| i < nx)
    }

    /// The slot shown at fine cell (i, j): its fine row's, else the nearest coarse cell's.
    pub fn cell(&self, i: usize, j: usize) -> Option<u32> {
        let (nx, ny) = self.size();
        if i >= nx || j >= ny {
            return None;
        }
        if let Some(s) = self.cells[j * nx + i] {
            return Some(s);
        }
        let coarse = self.coarse.as_ref()?;
        let (cx, cy) = (coarse.problem.slice.x.count, coarse.problem.slice.y.count);
        let near = |k: usize, n: usize, m: usize| {
            ((k as f64) * (m - 1) as f64 / (n - 1).max(1) as f64).round() as usize
        };
        self.coarse_cells
            .get(near(j, ny, cy) * cx + near(i, nx, cx))
            .copied()
    }

    /// The slot of a described attractor of the best map.
    fn described(&self, slot: u32) -> Option<(&BasinMap, &Attractor)> {
        let map = self.best()?;
        map.attractors
            .iter()
            .find(|a| self.slots[slot as usize].same_as(&found_of(a)))
            .map(|a| (map, a))
    }

    /// The attractor of slot `slot`, described, if a map describing it is in.
    pub fn attractor(&self, slot: u32) -> Option<&Attractor> {
        self.described(slot).map(|(_, a)| a)
    }

    /// The legend: every slot shown in the map, in slot order.
    pub fn legend(&self) -> Vec<LegendEntry<'_>> {
        let (nx, ny) = self.size();
        let mut shown = vec![false; self.slots.len()];
        for j in 0..ny {
            for i in 0..nx {
                if let Some(s) = self.cell(i, j) {
                    shown[s as usize] = true;
                }
            }
        }
        (0..self.slots.len() as u32)
            .filter(|&s| shown[s as usize])
            .map(|slot| {
                let found = &self.slots[slot as usize];
                let described = self.described(slot);
                let attractor = described.map(|(_, a)| a);
                LegendEntry {
                    slot,
                    kind: attractor.map_or(found.kind, |a| a.kind),
                    period: found.period,
                    attractor,
                    fraction: attractor.map(|a| a.fraction),
                    integrity: described.and_then(|(m, a)| {
                        m.integrity.iter().find(|(id, _)| *id == a.id).map(|p| p.1)
                    }),
                }
            })
            .collect()
    }

    /// Whether the best map holds the dry-whip runaway (with a share of its cells).
    pub fn has_dry_whip(&self) -> bool {
        self.best().is_some_and(|m| {
            m.attractors
                .iter()
                .any(|a| a.is_dry_whip() && a.fraction > 0.0)
        })
    }

    /// How many attractors the best map holds (labels without points, diverged and
    /// unresolved, and the dry-whip runaway do not count).
    pub fn attractor_count(&self) -> Option<usize> {
        self.best().map(|m| {
            m.attractors
                .iter()
                .filter(|a| a.kind.has_points() && !a.is_dry_whip() && a.fraction > 0.0)
                .count()
        })
    }
}

/// What the basins job should do after a change (see [`BasinsState::plan`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Plan {
    Keep,
    /// Start a new generation computing these problems (the fine one at `fine_stage`).
    Start(Vec<BasinProblem>),
    /// Stop the running job (the view closed or its map is complete).
    Stop,
}

/// The basins the session holds: whether the view is shown, the map at the cursor's ω, the
/// complete maps kept, and the view's cursor on the fine grid's cells.
#[derive(Clone, Debug, PartialEq)]
pub struct BasinsState {
    pub shown: bool,
    pub data: Option<BasinsData>,
    kept: Vec<BasinsData>,
    /// (i, j) on the fine grid: the initial condition the view follows.
    pub cursor: (usize, usize),
    /// The last fractions run, and what it is of.
    pub fractions: Option<(FractionKey, Vec<FractionsAt>)>,
    /// What the running fractions job is of.
    fractions_asked: Option<FractionKey>,
}

impl Default for BasinsState {
    fn default() -> Self {
        let s = Slice::default();
        BasinsState {
            shown: false,
            data: None,
            kept: Vec::new(),
            cursor: (s.x.count / 2, s.y.count / 2),
            fractions: None,
            fractions_asked: None,
        }
    }
}

impl BasinsState {
    /// Bring the data in line with `preset` (the map at its ω) and say what the job must do,
    /// `running` telling whether it runs now. The map is computed only while shown.
    pub fn plan(&mut self, preset: &Preset, running: bool) -> Plan {
        let wanted = fine_problem(preset);
        let stale = self.data.as_ref().is_none_or(|d| d.problem() != &wanted);
        if stale {
            let i = self.kept.iter().position(|d| d.problem() == &wanted);
            let now = i.map_or_else(|| BasinsData::new(wanted), |i| self.kept.remove(i));
            if let Some(before) = self.data.replace(now) {
                self.keep(before);
            }
        }
        let Some(d) = self.data.as_mut() else {
            return Plan::Keep;
        };
        match (self.shown, running, d.complete()) {
            (_, true, true) | (false, true, _) => Plan::Stop,
            (true, true, false) if !stale => Plan::Keep,
            (true, _, false) => {
                let fine = d.problem().clone();
                if d.coarse.is_some() {
                    d.fine_stage = 0;
                    Plan::Start(vec![fine])
                } else {
                    d.fine_stage = 1;
                    Plan::Start(vec![coarse_problem(&fine), fine])
                }
            }
            _ => Plan::Keep,
        }
    }

    /// Keep a map with at least its coarse stage for later, the oldest going beyond [`KEPT`].
    fn keep(&mut self, data: BasinsData) {
        if data.best().is_none() {
            return;
        }
        self.kept.retain(|d| d.problem() != data.problem());
        self.kept.push(data);
        if self.kept.len() > KEPT {
            self.kept.remove(0);
        }
    }

    /// The ω of every map computed for `preset`'s parameters (any ω) that holds more than one
    /// attractor, with their count, in ω order.
    pub fn coexisting(&self, preset: &Preset) -> Vec<(f64, usize)> {
        let mut out: Vec<(f64, usize)> = self
            .kept
            .iter()
            .chain(self.data.as_ref())
            .filter(|d| {
                let mut p = preset.clone();
                p.model.omega = d.omega();
                d.problem() == &fine_problem(&p)
            })
            .filter_map(|d| d.attractor_count().map(|n| (d.omega(), n)))
            .filter(|&(_, n)| n > 1)
            .collect();
        if let Some((key, all)) = &self.fractions
            && *key == fraction_key(preset)
        {
            out.extend(
                all.iter()
                    .map(|at| (at.omega, present(at)))
                    .filter(|&(_, n)| n > 1),
            );
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out.dedup_by(|a, b| a.0 == b.0);
        out
    }

    /// Move the cursor by (dx, dy) cells (y upward), staying on the grid.
    pub fn move_cursor(&mut self, dx: i64, dy: i64) {
        let s = Slice::default();
        let (nx, ny) = self
            .data
            .as_ref()
            .map_or((s.x.count, s.y.count), BasinsData::size);
        let step = |at: usize, d: i64, n: usize| {
            (at as i64 + d).clamp(0, n.saturating_sub(1) as i64) as usize
        };
        self.cursor = (step(self.cursor.0, dx, nx), step(self.cursor.1, dy, ny));
    }
}

impl Session {
    /// Bring the basins in line with the parameters and whether the view is shown: start,
    /// restart (a moved ω, a changed parameter: the stale job is cancelled by the new one) or
    /// stop their job ([`BasinsState::plan`]).
    pub fn sync_basins(&mut self) -> Vec<Request> {
        let mut requests = Vec::new();
        if matches!(self.jobs[JobKind::Fractions], JobState::Running { .. })
            && self.basins.fractions_asked != Some(fraction_key(&self.preset))
        {
            // The fractions of other parameters: stopped.
            self.generations[JobKind::Fractions] += 1;
            self.jobs[JobKind::Fractions] = JobState::Idle;
            requests.push(Request::cancel(JobKind::Fractions));
        }
        requests.extend(self.sync_basin_map());
        requests
    }

    /// [`Session::sync_basins`] for the map.
    fn sync_basin_map(&mut self) -> Vec<Request> {
        let running = matches!(self.jobs[JobKind::Basins], JobState::Running { .. });
        match self.basins.plan(&self.preset, running) {
            Plan::Keep => {
                if self.basins.data.as_ref().is_some_and(BasinsData::complete) {
                    self.jobs[JobKind::Basins] = JobState::Done;
                }
                Vec::new()
            }
            Plan::Stop => {
                self.generations[JobKind::Basins] += 1;
                let done = self.basins.data.as_ref().is_some_and(BasinsData::complete);
                self.jobs[JobKind::Basins] = if done { JobState::Done } else { JobState::Idle };
                vec![Request::cancel(JobKind::Basins)]
            }
            Plan::Start(problems) => {
                let generation = self.next_generation(JobKind::Basins);
                vec![Request {
                    generation,
                    job: Job::Basins {
                        problems,
                        threads: self.threads,
                    },
                }]
            }
        }
    }

    /// The basin fractions across the K–ω grid of the shown level (once both sweeps are
    /// complete), or why not.
    pub fn start_fractions(&mut self) -> Vec<Request> {
        let level = self.results.level();
        let [up, down] = [&level.branches.0[0], &level.branches.0[1]];
        if !(up.complete() && down.complete()) {
            self.say(
                "the basin fractions start from the sweeps' states: wait for both sweeps",
                true,
            );
            return Vec::new();
        }
        let indices = crate::analysis::k_sweep::k_grid_indices(&level.grid);
        let extra: Vec<Vec<(String, crate::model::State)>> = indices
            .iter()
            .map(|&i| {
                [up, down]
                    .iter()
                    .filter_map(|b| {
                        let s = b.steps.get(i)?.as_ref()?;
                        Some((b.direction.to_string(), s.end))
                    })
                    .collect()
            })
            .collect();
        let problem = FractionProblem {
            params: self.preset.model,
            integrator: self.preset.integrator,
            settings: BasinSettings::default(),
            slice: Slice::default(),
            omegas: indices.iter().map(|&i| level.grid.omega_at(i)).collect(),
            samples: FRACTION_SAMPLES,
            seed: 1,
        };
        let n = problem.omegas.len();
        self.basins.fractions_asked = Some(fraction_key(&self.preset));
        let generation = self.next_generation(JobKind::Fractions);
        self.say(
            format!(
                "basin fractions at {n} ω, {FRACTION_SAMPLES} starts each: ▾ on the diagram where attractors coexist"
            ),
            false,
        );
        vec![Request {
            generation,
            job: Job::Fractions {
                problem: Box::new(problem),
                extra,
                threads: self.threads,
            },
        }]
    }

    /// Show or hide the basins view (their job runs only while shown).
    pub fn show_basins(&mut self, shown: bool) -> Vec<Request> {
        self.basins.shown = shown;
        self.sync_basins()
    }

    /// Take a report of the current basins job (the generation is checked by the caller).
    pub(super) fn eat_basins(&mut self, report: Report) {
        let stage = match report {
            Report::BasinRow { stage, .. } | Report::BasinMap { stage, .. } => stage,
            Report::Fractions(all) => {
                if let Some(key) = self.basins.fractions_asked.take() {
                    self.basins.fractions = Some((key, all));
                }
                return;
            }
            _ => return,
        };
        if let Some(d) = &mut self.basins.data {
            d.insert(stage, report);
        }
    }
}

/// A session on `preset` with the basins at its ω computed on the calling thread (what
/// `rubscope render basins` draws): the explorer's own requests, run in place.
pub fn compute(preset: Preset) -> Result<Session, String> {
    let mut session = Session::new(preset);
    let mut queue = session.show_basins(true);
    while let Some(request) = queue.pop() {
        if matches!(request.job, Job::Cancel(_)) {
            continue;
        }
        let updates = std::sync::Mutex::new(Vec::new());
        run_job(request, &CancelToken::new(), &|u| {
            if let Ok(mut v) = updates.lock() {
                v.push(u);
            }
            true
        });
        for u in updates.into_inner().unwrap_or_default() {
            if let Report::Failed { message } = &u.report {
                return Err(message.clone());
            }
            queue.extend(session.apply(u));
        }
    }
    Ok(session)
}

/// A synthetic map for the faces' tests (not used by the program): attractor 0 a period-1
/// orbit on the left half (its point at (x, y) = (−0.9, −0.9)), 1 a chaotic set on the right
/// half, and
/// cell (nx − 1, 0) diverged (id 2).
#[doc(hidden)]
pub mod fixture {
    use super::*;
    use crate::analysis::basins::Entropy;

    /// An attractor with only what the faces draw.
    pub fn attractor(
        id: u32,
        kind: AttractorKind,
        period: Option<usize>,
        points: Vec<crate::model::State>,
        label: &str,
    ) -> Attractor {
        Attractor {
            id,
            kind,
            period,
            fraction: 0.0,
            r_min: None,
            r_max: None,
            points,
            multipliers: None,
            lambda: None,
            slowly_converging: false,
            regime: None,
            whirl: None,
            label: label.into(),
            why: None,
        }
    }

    /// The map of the module documentation over `problem`'s slice.
    pub fn two_halves(problem: &BasinProblem) -> BasinMap {
        let s = &problem.slice;
        let (nx, ny) = (s.x.count, s.y.count);
        let mut labels: Vec<u32> = (0..nx * ny).map(|c| u32::from(c % nx >= nx / 2)).collect();
        labels[nx - 1] = 2;
        let period_1 = attractor(
            0,
            AttractorKind::Periodic,
            Some(1),
            vec![[-0.9, -0.9, 0.1, 0.2]],
            "period-1 · partial rub · forward whirl",
        );
        let chaotic = attractor(
            1,
            AttractorKind::Chaotic,
            None,
            vec![[0.9, 0.0, 0.0, 0.0], [0.0, 0.9, 0.0, 0.0]],
            "chaotic · full annular rub · mixed whirl",
        );
        let diverged = attractor(2, AttractorKind::Diverged, None, Vec::new(), "diverged");
        let mut attractors = vec![period_1, chaotic, diverged];
        for a in &mut attractors {
            let n = labels.iter().filter(|&&l| l == a.id).count();
            a.fraction = n as f64 / labels.len() as f64;
        }
        BasinMap {
            problem: problem.clone(),
            labels,
            attractors,
            entropy: Entropy {
                s_b: 0.1,
                s_bb: 0.8,
                box_cells: 5,
                boxes: 400,
                boundary_boxes: 40,
            },
            integrity: vec![(0, 0.25), (1, 0.1)],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::worker::{Ticket, Update};

    /// The fine problem of the default preset at ω on a small 8 × 6 slice.
    fn small(omega: f64) -> BasinProblem {
        let mut p = Preset::default();
        p.model.omega = omega;
        let mut fine = fine_problem(&p);
        fine.slice.x.count = 8;
        fine.slice.y.count = 6;
        fine
    }

    fn found(a: &Attractor) -> Found {
        found_of(a)
    }

    #[test]
    fn the_coarse_map_shows_until_fine_rows_replace_it_and_an_attractor_keeps_its_slot() {
        let fine = small(3.35);
        let mut d = BasinsData::new(fine.clone());
        assert_eq!(d.cell(0, 0), None, "nothing computed yet");
        // The coarse map numbers the attractors the other way round: chaotic first.
        let mut coarse = fixture::two_halves(&coarse_problem(&fine));
        coarse.attractors.swap(0, 1);
        for (id, a) in coarse.attractors.iter_mut().enumerate() {
            a.id = id as u32;
        }
        for l in &mut coarse.labels {
            *l = match *l {
                0 => 1,
                1 => 0,
                other => other,
            };
        }
        d.insert(
            1,
            Report::BasinMap {
                stage: 0,
                map: Box::new(coarse.clone()),
            },
        );
        let (chaotic, periodic) = (0, 1);
        assert_eq!(d.slots()[chaotic as usize].kind, AttractorKind::Chaotic);
        // Fine (0, 2) shows coarse (0, 10): the left half, the period-1 orbit.
        assert_eq!(d.cell(0, 2), Some(periodic));
        assert_eq!(d.cell(7, 2), Some(chaotic));
        assert_eq!(d.fine_cell(0, 2), None);
        // A fine row of the chaotic set only replaces the coarse cells of its row.
        let row = BasinRow {
            row: 3,
            y: fine.slice.y.value_at(3),
            attractors: vec![found(&coarse.attractors[0])],
            cells: vec![0; 8],
            periods: 0,
        };
        d.insert(
            1,
            Report::BasinRow {
                stage: 1,
                row: Box::new(row.clone()),
            },
        );
        assert_eq!(
            (d.cell(0, 3), d.cell(0, 2)),
            (Some(chaotic), Some(periodic))
        );
        assert_eq!(d.rows_done(), (1, 6));
        // A row of the coarse stage, or of another grid, is not the fine map's.
        d.insert(
            0,
            Report::BasinRow {
                stage: 0,
                row: Box::new(BasinRow {
                    row: 4,
                    ..row.clone()
                }),
            },
        );
        assert_eq!(d.fine_cell(0, 4), None);
        // The fine map (period-1 as id 0) keeps the coarse map's slots.
        let map = fixture::two_halves(&fine);
        d.insert(
            1,
            Report::BasinMap {
                stage: 1,
                map: Box::new(map.clone()),
            },
        );
        assert!(d.complete());
        assert_eq!(
            (d.cell(0, 3), d.cell(7, 3)),
            (Some(periodic), Some(chaotic))
        );
        assert_eq!(
            d.slots()[d.cell(7, 0).unwrap() as usize].kind,
            AttractorKind::Diverged
        );
        let legend = d.legend();
        assert_eq!(
            legend.iter().map(|e| e.slot).collect::<Vec<_>>(),
            vec![0, 1, 2],
            "every slot shown, in slot order"
        );
        let p1 = &legend[1];
        assert_eq!(
            p1.attractor.map(|a| a.label.as_str()),
            Some("period-1 · partial rub · forward whirl")
        );
        assert_eq!(p1.fraction, Some(24.0 / 48.0));
        assert_eq!(p1.integrity, Some(0.25));
        assert_eq!(legend[2].integrity, None, "a label has no integrity");
        assert_eq!(d.attractor_count(), Some(2), "diverged is no attractor");
    }

    fn update(s: &Session, generation: u64, report: Report) -> Update {
        let _ = s;
        Update {
            ticket: Ticket {
                kind: JobKind::Basins,
                generation,
            },
            report,
        }
    }

    fn basins_job(requests: &[Request]) -> Option<(u64, Vec<BasinProblem>)> {
        requests.iter().find_map(|r| match &r.job {
            Job::Basins { problems, .. } => Some((r.generation, problems.clone())),
            _ => None,
        })
    }

    #[test]
    fn a_moved_omega_or_parameter_cancels_the_stale_job_and_its_late_reports_are_dropped() {
        let mut s = Session::new(Preset::default());
        let w0 = s.cursor();
        assert!(s.sync_basins().is_empty(), "not shown: nothing computed");
        let (g1, problems) = basins_job(&s.show_basins(true)).expect("shown: a job");
        assert_eq!(problems.len(), 2, "coarse, then fine");
        assert_eq!(problems[1], fine_problem(&s.preset));
        assert_eq!(problems[0].slice.x.count, COARSE);
        // The cursor moves: a new generation for the new ω (the worker cancels the old job).
        let (g2, moved) = basins_job(&s.move_cursor(1)).expect("a job at the new ω");
        assert!(g2 > g1);
        assert_ne!(moved[1].params.omega, w0);
        assert_eq!(moved[1], fine_problem(&s.preset));
        // The stale job's late map changes nothing; the current one's is taken.
        let stale = fixture::two_halves(&coarse_problem(&problems[1]));
        s.apply(update(
            &s,
            g1,
            Report::BasinMap {
                stage: 0,
                map: Box::new(stale),
            },
        ));
        assert!(s.basins.data.as_ref().unwrap().best().is_none());
        let current = fixture::two_halves(&moved[1]);
        s.apply(update(
            &s,
            g2,
            Report::BasinMap {
                stage: 1,
                map: Box::new(current),
            },
        ));
        s.apply(update(&s, g2, Report::Finished));
        assert!(s.basins.data.as_ref().unwrap().complete());
        assert_eq!(s.jobs[JobKind::Basins], JobState::Done);
        assert_eq!(s.basins.coexisting(&s.preset), vec![(s.cursor(), 2)]);
        // A parameter: a new job; back to the complete map: kept, nothing to compute.
        let mut p = s.preset.clone();
        p.model.mu += 0.01;
        let (g3, changed) = basins_job(&s.set_preset(p)).expect("a job for the new μ");
        assert!(g3 > g2 && changed[1].params.mu != moved[1].params.mu);
        assert!(
            s.basins.coexisting(&s.preset).is_empty(),
            "marks are of these parameters"
        );
        let mut back = s.preset.clone();
        back.model = moved[1].params;
        let requests = s.set_preset(back);
        assert!(basins_job(&requests).is_none());
        assert!(
            requests
                .iter()
                .any(|r| matches!(r.job, Job::Cancel(JobKind::Basins))),
            "the job on the other map stops"
        );
        assert!(s.basins.data.as_ref().unwrap().complete());
        // Hidden while running: the job stops.
        s.move_cursor(1);
        let hidden = s.show_basins(false);
        assert!(
            hidden
                .iter()
                .any(|r| matches!(r.job, Job::Cancel(JobKind::Basins)))
        );
        assert_eq!(s.jobs[JobKind::Basins], JobState::Idle);
        assert!(s.all_done() || s.jobs[JobKind::Sweep] != JobState::Done);
    }

    #[test]
    fn fractions_mark_where_attractors_coexist_for_their_parameters_only() {
        use crate::analysis::basins::fractions::FractionsAt;
        let mut s = Session::new(Preset::default());
        assert!(s.start_fractions().is_empty(), "not before the sweeps");
        assert!(s.message.as_ref().is_some_and(|m| m.error));
        let fine = small(3.35);
        let map = fixture::two_halves(&fine);
        let mut only_followed = map.attractors.clone();
        only_followed[1].fraction = 0.0; // the chaotic set: no sample, but the down sweep on it
        let all = vec![
            FractionsAt {
                omega: 3.3,
                attractors: map.attractors.clone(),
                followed: vec![("up".into(), 0)],
            },
            FractionsAt {
                omega: 3.4,
                attractors: only_followed.clone(),
                followed: vec![("up".into(), 0), ("down".into(), 1)],
            },
            FractionsAt {
                omega: 3.5,
                attractors: only_followed,
                followed: vec![("up".into(), 0), ("down".into(), 0)],
            },
        ];
        assert_eq!(all.iter().map(present).collect::<Vec<_>>(), vec![2, 2, 1]);
        s.basins.fractions_asked = Some(fraction_key(&s.preset));
        s.jobs[JobKind::Fractions] = JobState::Running {
            label: "ω".into(),
            done: 0,
            total: 3,
        };
        let g = s.generations[JobKind::Fractions];
        s.apply(Update {
            ticket: Ticket {
                kind: JobKind::Fractions,
                generation: g,
            },
            report: Report::Fractions(all),
        });
        assert_eq!(s.basins.coexisting(&s.preset), vec![(3.3, 2), (3.4, 2)]);
        // Another μ: not its marks, and a running fractions job stops.
        s.jobs[JobKind::Fractions] = JobState::Running {
            label: "ω".into(),
            done: 0,
            total: 3,
        };
        s.basins.fractions_asked = Some(fraction_key(&s.preset));
        let mut p = s.preset.clone();
        p.model.mu += 0.01;
        let requests = s.set_preset(p);
        assert!(s.basins.coexisting(&s.preset).is_empty());
        assert!(
            requests
                .iter()
                .any(|r| matches!(r.job, Job::Cancel(JobKind::Fractions)))
        );
    }

    #[test]
    fn the_fractions_job_reports_every_omega_matched() {
        use crate::analysis::basins::fractions::FractionProblem;
        let p = Preset::default();
        let problem = FractionProblem {
            params: p.model,
            integrator: p.integrator,
            settings: BasinSettings::default(),
            slice: small(2.5).slice,
            omegas: vec![2.5, 2.52],
            samples: 3,
            seed: 1,
        };
        let updates = std::sync::Mutex::new(Vec::new());
        let request = Request {
            generation: 4,
            job: Job::Fractions {
                problem: Box::new(problem.clone()),
                extra: vec![vec![("up".into(), [0.0; 4])]; 2],
                threads: 2,
            },
        };
        run_job(request, &CancelToken::new(), &|u| {
            updates.lock().unwrap().push(u);
            true
        });
        let updates = updates.into_inner().unwrap();
        let all = updates
            .iter()
            .find_map(|u| match &u.report {
                Report::Fractions(all) => Some(all.clone()),
                _ => None,
            })
            .expect("the fractions");
        assert_eq!(
            all.iter().map(|a| a.omega).collect::<Vec<_>>(),
            vec![2.5, 2.52]
        );
        for at in &all {
            let total: f64 = at.attractors.iter().map(|a| a.fraction).sum();
            assert!(
                (total - 1.0).abs() < 1e-12,
                "the samples' shares add up: {total}"
            );
            assert_eq!(at.followed.len(), 1, "the up start is followed");
        }
        assert!(matches!(updates.last().unwrap().report, Report::Finished));
    }

    #[test]
    fn the_cursor_stays_on_the_grid() {
        let mut b = BasinsState::default();
        assert_eq!(b.cursor, (50, 50), "the middle of 101 × 101: at rest");
        b.move_cursor(-1000, 7);
        assert_eq!(b.cursor, (0, 57));
        b.move_cursor(2000, 2000);
        assert_eq!(b.cursor, (100, 100));
    }
}
