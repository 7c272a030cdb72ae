//! The headless session: the one engine behind every face. It holds the parameters, decides the
//! jobs they need (kinds, generations, cancellation, the follow-up jobs a result leads to, the
//! atlas's plan) and keeps what the worker reports in a results store. It has no terminal: the
//! explorer (the binary's `App`) keeps only what a screen needs (selection, editor, overlays,
//! view, theme) and reads the session; `rubscope render` and `rubscope figure` compute through
//! the same session with [`drive`], so what a file shows is what the explorer shows, by
//! construction.
//!
//! Every mutation returns the worker [`Request`]s it implies, for the caller to send (the
//! explorer's runtime sends them to the worker thread; [`drive`] runs them in place), so the
//! logic is testable without threads.
//!
//! ```text
//!   parameters ──▶ Session ──Request──▶ worker ──Update──▶ Session::apply ──▶ Results
//!                    ▲                                                          │
//!                    └──────────── faces read (explorer, render, figure) ◀──────┘
//! ```

pub mod atlas;
pub mod basins;
pub mod drive;
pub mod figures;
#[doc(hidden)]
pub mod fixtures;
pub mod marks;
pub mod orbits;
pub mod params;
pub mod regime_band;
pub mod store;

use crate::analysis::atlas::{CellClass, classify};
use crate::analysis::contact::ContactStats;
use crate::analysis::motion::motion;
use crate::analysis::poincare::{Periodicity, section_shape};
use crate::analysis::sweep::Direction;
use crate::model::Rotor;
use crate::orbit::{Bifurcation, BifurcationKind};
use crate::preset::Preset;
use crate::worker::{FloquetAtPoint, Job, JobKind, Report, Request, Ticket, Update};

use atlas::{AtlasSettings, Plan};
use marks::CursorOrbit;
use params::{OMEGA, PARAMS};
use store::{Branch, Results, StepInfo};

/// One value per job kind, indexed by [`JobKind`] (in [`JobKind::ALL`] order).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PerJob<T>(pub [T; JobKind::ALL.len()]);

impl<T> std::ops::Index<JobKind> for PerJob<T> {
    type Output = T;
    fn index(&self, kind: JobKind) -> &T {
        &self.0[kind.index()]
    }
}

impl<T> std::ops::IndexMut<JobKind> for PerJob<T> {
    fn index_mut(&mut self, kind: JobKind) -> &mut T {
        &mut self.0[kind.index()]
    }
}

impl<T> PerJob<T> {
    /// The values in [`JobKind::ALL`] order.
    pub fn iter(&self) -> std::slice::Iter<'_, T> {
        self.0.iter()
    }
}

impl<'a, T> IntoIterator for &'a PerJob<T> {
    type Item = &'a T;
    type IntoIter = std::slice::Iter<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

/// State of one job kind, for the status area.
#[derive(Clone, Debug, PartialEq)]
pub enum JobState {
    Idle,
    Running {
        label: String,
        done: usize,
        total: usize,
    },
    Done,
    Failed(String),
}

/// Which sweep branches the bifurcation diagram draws (the explorer's `B` cycles them; a figure
/// of the screen draws the same).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ShownBranches {
    #[default]
    Both,
    Up,
    Down,
}

impl ShownBranches {
    /// Whether the branch of direction `d` is drawn.
    pub fn shows(self, d: Direction) -> bool {
        match self {
            ShownBranches::Both => true,
            ShownBranches::Up => d == Direction::Up,
            ShownBranches::Down => d == Direction::Down,
        }
    }

    /// The next setting: both → up → down → both.
    pub fn next(self) -> Self {
        match self {
            ShownBranches::Both => ShownBranches::Up,
            ShownBranches::Up => ShownBranches::Down,
            ShownBranches::Down => ShownBranches::Both,
        }
    }
}

/// A message for the user: what an action did, or why it could not.
#[derive(Clone, Debug, PartialEq)]
pub struct Message {
    pub text: String,
    pub error: bool,
}

/// The parameters, the jobs they need and what has been computed.
#[derive(Clone, Debug)]
pub struct Session {
    /// The current parameters; `preset.model.omega` is the cursor.
    pub preset: Preset,
    /// The preset as it was loaded or last saved: [`Session::changes`] compares against it.
    pub baseline: Preset,
    /// What has been computed: the zoom levels and the analysis at the cursor.
    pub results: Results,
    /// Which branch the analysis and the K–ω curve follow.
    pub follow: Direction,
    /// Per job kind.
    pub jobs: PerJob<JobState>,
    /// The current generation per job kind; updates of other generations are dropped.
    pub generations: PerJob<u64>,
    /// The last message for the user (the explorer shows it in its status line).
    pub message: Option<Message>,
    /// Number of worker threads for the K–ω sweep and the atlas.
    pub threads: usize,
    /// Which chaos atlas is asked for, and whether it is shown (it is computed only then).
    pub atlas: AtlasSettings,
    /// Whether the full-spectrum cascade is shown (it is computed only then, after the sweeps).
    pub cascade_shown: bool,
    /// The basin map at the cursor's ω, whether it is shown (it is computed only then).
    pub basins: basins::BasinsState,
}

impl Session {
    /// A new session on `preset` (also its baseline). Call [`Session::start`] for the initial
    /// jobs.
    pub fn new(preset: Preset) -> Self {
        Session {
            results: Results::new(preset.sweep, preset.model.omega),
            baseline: preset.clone(),
            preset,
            follow: Direction::Up,
            jobs: PerJob(std::array::from_fn(|_| JobState::Idle)),
            generations: PerJob([0; JobKind::ALL.len()]),
            message: None,
            threads: crate::analysis::zero_one::default_threads(),
            atlas: AtlasSettings::default(),
            cascade_shown: false,
            basins: basins::BasinsState::default(),
        }
    }

    /// The cursor's ω.
    pub fn cursor(&self) -> f64 {
        self.preset.model.omega
    }

    /// Say `text` to the user.
    pub fn say(&mut self, text: impl Into<String>, error: bool) {
        self.message = Some(Message {
            text: text.into(),
            error,
        });
    }

    /// The parameters changed since the preset was loaded or saved, as "μ 0.200 → 0.300" (the
    /// cursor ω does not count: it is where one looks, not what is computed).
    pub fn changes(&self) -> Vec<String> {
        PARAMS
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != OMEGA)
            .filter_map(|(_, spec)| {
                let (was, now) = (spec.get(&self.baseline), spec.get(&self.preset));
                (was != now)
                    .then(|| format!("{} {} → {}", spec.label, spec.format(was), spec.format(now)))
            })
            .collect()
    }

    /// Whether the parameters differ from the loaded preset's in anything but the cursor ω.
    pub fn modified(&self) -> bool {
        let mut a = self.preset.clone();
        a.model.omega = self.baseline.model.omega;
        a != self.baseline
    }

    /// Where the parameters come from, for a caption: "preset paper", or once changed "preset
    /// paper modified in the explorer (μ 0.200 → 0.300)" ([`Session::changes`]).
    pub fn origin(&self) -> String {
        let changes = self.changes();
        match (changes.is_empty(), self.modified()) {
            (true, false) => format!("preset {}", self.baseline.name),
            (true, true) => format!("preset {} modified in the explorer", self.baseline.name),
            (false, _) => format!(
                "preset {} modified in the explorer ({})",
                self.baseline.name,
                changes.join(", ")
            ),
        }
    }

    /// The preset a save writes under `name`: the current parameters, described by where they
    /// came from and what changed (the loaded preset's description would no longer be true).
    pub fn preset_to_save(&self, name: &str) -> Preset {
        let mut p = self.preset.clone();
        p.name = name.to_string();
        let mut changes = self.changes();
        // The cursor ω is saved too (it is the preset's ω): say so when it moved with the
        // other changes, so the description tells the whole change.
        let (was, now) = (self.baseline.model.omega, self.preset.model.omega);
        if self.modified() && was != now {
            let spec = &PARAMS[OMEGA];
            changes.insert(
                0,
                format!("{} {} → {}", spec.label, spec.format(was), spec.format(now)),
            );
        }
        p.description = if changes.is_empty() && !self.modified() {
            format!(
                "saved from the explorer: the parameters of {} at ω = {:.3}",
                self.baseline.name,
                self.cursor()
            )
        } else if changes.is_empty() {
            format!(
                "saved from the explorer: {} with changes",
                self.baseline.name
            )
        } else {
            format!(
                "saved from the explorer: {} with {}",
                self.baseline.name,
                changes.join(", ")
            )
        };
        p
    }

    /// After a successful save under `name`: that is now the loaded preset.
    pub fn saved_as(&mut self, name: &str) {
        self.preset = self.preset_to_save(name);
        self.baseline = self.preset.clone();
    }

    /// The sweep step at the cursor on the followed branch, if computed.
    pub fn step_at_cursor(&self) -> Option<&StepInfo> {
        self.results.step_at(self.follow, self.cursor())
    }

    /// The contact statistics, rub regime and whirl at the cursor: from the analysis orbit (its
    /// recorded periods), else from the sweep step; `None` before either has measured a period.
    pub fn contact_at_cursor(&self) -> Option<ContactStats> {
        self.results
            .analysis
            .orbit
            .as_ref()
            .map(|o| o.contact)
            .or_else(|| self.step_at_cursor().map(|s| s.contact))
            .filter(|c| c.periods > 0.0)
    }

    /// The periodicity at the cursor: from the analysis orbit, else from the sweep.
    pub fn periodicity_at_cursor(&self) -> Option<Periodicity> {
        self.results
            .analysis
            .orbit
            .as_ref()
            .map(|o| o.periodicity)
            .or_else(|| self.step_at_cursor().map(|s| s.periodicity))
    }

    /// Whether every job the session wants is done (the atlas counts only while shown: it is
    /// not computed otherwise).
    pub fn all_done(&self) -> bool {
        JobKind::ALL.into_iter().zip(&self.jobs).all(|(kind, j)| {
            *j == JobState::Done
                || (kind == JobKind::Atlas && !self.atlas.shown && *j == JobState::Idle)
                || (kind == JobKind::Cascade && !self.cascade_shown && *j == JobState::Idle)
                || (kind == JobKind::Basins && !self.basins.shown && *j == JobState::Idle)
                || (kind == JobKind::Fractions && *j == JobState::Idle)
        })
    }

    fn next_generation(&mut self, kind: JobKind) -> u64 {
        self.generations[kind] += 1;
        self.jobs[kind] = JobState::Running {
            label: "starting".into(),
            done: 0,
            total: 0,
        };
        self.generations[kind]
    }

    /// The jobs for a fresh start: sweeps of the shown level and the analysis at the cursor.
    pub fn start(&mut self) -> Vec<Request> {
        let mut requests = self.restart_sweep();
        requests.extend(self.restart_analysis());
        requests
    }

    fn restart_sweep(&mut self) -> Vec<Request> {
        let generation = self.next_generation(JobKind::Sweep);
        // The K–ω curve depends on the sweep's states: it restarts when the sweep is done.
        let cancel_k = self.cancel_k_omega();
        let cancel_orbits = self.cancel_orbits();
        let cancel_cascade = self.cancel_cascade();
        let mut preset = self.preset.clone();
        preset.sweep = self.results.level().grid;
        let starts = self.results.seed_states();
        vec![
            cancel_k,
            cancel_orbits,
            cancel_cascade,
            Request {
                generation,
                job: Job::Sweep {
                    preset: Box::new(preset),
                    directions: Direction::BOTH.to_vec(),
                    starts,
                },
            },
        ]
    }

    fn restart_analysis(&mut self) -> Vec<Request> {
        let generation = self.next_generation(JobKind::Analysis);
        let omega = self.cursor();
        let (start, from_branch) = match self.step_at_cursor() {
            Some(s) => (s.start, true),
            None => (Rotor::initial_state(), false),
        };
        self.results.begin_analysis(omega, from_branch);
        vec![Request {
            generation,
            job: Job::Analysis {
                preset: Box::new(self.preset.clone()),
                omega,
                start,
            },
        }]
    }

    /// Stop the cascade job: its cascade belongs to the sweeps being replaced.
    fn cancel_cascade(&mut self) -> Request {
        self.generations[JobKind::Cascade] += 1;
        self.jobs[JobKind::Cascade] = JobState::Idle;
        Request::cancel(JobKind::Cascade)
    }

    /// Once both sweeps of the shown level are complete and the cascade is shown: the
    /// full-spectrum cascade at every ω of both, from each step's end state (up, then down, in
    /// the order each sweep visits its grid). A level that has its cascade is done.
    fn start_cascade(&mut self) -> Vec<Request> {
        use crate::analysis::cascade::CASCADE_SPECTRUM;
        let level = self.results.level();
        if level.cascade.is_some() {
            self.jobs[JobKind::Cascade] = JobState::Done;
            return Vec::new();
        }
        if !self.cascade_shown || !level.branches.iter().all(Branch::complete) {
            return Vec::new();
        }
        let points = Direction::BOTH
            .iter()
            .flat_map(|&d| {
                level.grid.grid(d).filter_map(move |(i, _)| {
                    let s = level.branch(d).steps[i].as_ref()?;
                    Some(crate::analysis::cascade::CascadePoint {
                        direction: d,
                        index: i,
                        omega: s.omega,
                        start: s.end,
                    })
                })
            })
            .collect::<Vec<_>>();
        let bins = 2 * crate::analysis::cascade::bins_per_side(&CASCADE_SPECTRUM);
        if points.len() * bins > crate::analysis::cascade::MAX_CASCADE_CELLS {
            // Its memory bound (as `rubscope cascade` refuses the grid).
            let most = crate::analysis::cascade::MAX_CASCADE_CELLS / (2 * bins);
            self.jobs[JobKind::Cascade] = JobState::Failed(format!(
                "a cascade of {} ω per sweep is too large (at most {most})",
                level.grid.steps
            ));
            return Vec::new();
        }
        let generation = self.next_generation(JobKind::Cascade);
        vec![Request {
            generation,
            job: Job::Cascade {
                preset: Box::new(self.preset.clone()),
                points,
                threads: self.threads,
            },
        }]
    }

    /// Show or hide the full-spectrum cascade: shown, it is computed once the sweeps are done
    /// (at once if they are); hidden, a running cascade job stops.
    pub fn show_cascade(&mut self, shown: bool) -> Vec<Request> {
        self.cascade_shown = shown;
        if shown {
            return self.start_cascade();
        }
        if matches!(self.jobs[JobKind::Cascade], JobState::Running { .. }) {
            return vec![self.cancel_cascade()];
        }
        Vec::new()
    }

    /// Stop the orbit family job: its family belongs to the sweeps being replaced.
    fn cancel_orbits(&mut self) -> Request {
        self.generations[JobKind::Orbits] += 1;
        self.jobs[JobKind::Orbits] = JobState::Idle;
        Request::cancel(JobKind::Orbits)
    }

    /// Once both sweeps of the shown level are complete: the periodic-orbit family over its
    /// range, from the state the up sweep settled in at the range start.
    fn start_orbits(&mut self) -> Vec<Request> {
        let level = self.results.level();
        if level.family.is_some() || !level.branches.iter().all(Branch::complete) {
            return Vec::new();
        }
        let (from, to) = level.range();
        let start = level
            .branch(Direction::Up)
            .steps
            .first()
            .and_then(|s| s.as_ref())
            .map_or(Rotor::initial_state(), |s| s.end);
        let generation = self.next_generation(JobKind::Orbits);
        vec![Request {
            generation,
            job: Job::Orbits {
                params: self.preset.model,
                settings: Box::new(orbits::family_settings(from, to)),
                start,
            },
        }]
    }

    /// The periodic orbit at the cursor: the one the analysis solved at the cursor's ω (the
    /// settled motion's orbit, by Newton there), else, while that is not known or the motion is
    /// not periodic, the continued orbit nearest it: of the branch points nearest the cursor's
    /// ω, the one nearest the followed sweep's state there ([`Family::nearest_point`]).
    ///
    /// [`Family::nearest_point`]: crate::orbit::Family::nearest_point
    pub fn orbit_at_cursor(&self) -> Option<CursorOrbit<'_>> {
        let analysis = &self.results.analysis;
        if analysis.omega == self.cursor()
            && let Some(FloquetAtPoint::Orbit { period, point }) = &analysis.floquet
        {
            return Some(CursorOrbit {
                period: *period,
                point,
                solved: true,
            });
        }
        let state = self.step_at_cursor().map(|s| &s.end);
        let family = self.results.level().family.as_ref()?;
        family
            .nearest_point(self.cursor(), state)
            .map(|(b, point)| CursorOrbit {
                period: b.period,
                point,
                solved: false,
            })
    }

    /// The located bifurcation the cursor sits on (where [`Session::jump_to_bifurcation`] puts
    /// it: the same ω to 1e-9 relative), of the shown level's family; of several there, the
    /// first marked one.
    pub fn bifurcation_at_cursor(&self) -> Option<&Bifurcation> {
        let omega = self.cursor();
        let family = self.results.level().family.as_ref()?;
        family
            .bifurcations_at(omega, 1e-9 * omega.abs().max(1.0))
            .next()
    }

    /// What the motion at the cursor is ([`motion`] from the section, its shape, λ and K), or
    /// "at a period doubling" (fold, Neimark–Sacker) where the family has located one at the
    /// cursor and the section is not periodic: there the section converges slowly and λ ≈ 0.
    pub fn motion_at_cursor(&self) -> Option<String> {
        let p = self.periodicity_at_cursor()?;
        let a = &self.results.analysis;
        // Drawn every frame: the shape (at most SHAPE_POINTS points) only where it is read, for a
        // section that is not periodic.
        let shape = match p {
            Periodicity::Period(_) => None,
            _ => a.orbit.as_ref().map(|o| section_shape(&o.poincare)),
        };
        let k = a.zero_one.as_ref().map(|z| z.k);
        let located = || {
            let family = self.results.level().family.as_ref()?;
            family.bifurcations.iter().find_map(|b| {
                let name = match b.kind {
                    BifurcationKind::PeriodDoubling => "a period doubling",
                    BifurcationKind::Fold => "a fold",
                    BifurcationKind::NeimarkSacker => "a Neimark–Sacker bifurcation",
                    BifurcationKind::Grazing | BifurcationKind::ContactChange => return None,
                };
                ((b.param - self.cursor()).abs() <= b.accuracy.max(1e-6))
                    .then(|| format!("at {name} (period-{})", b.period))
            })
        };
        if classify(p, shape, a.lambda, k) == CellClass::Aperiodic
            && let Some(at) = located()
        {
            return Some(at);
        }
        Some(motion(p, shape, a.lambda, k))
    }

    /// Stop the K–ω job: its late points must not land in another level or branch.
    fn cancel_k_omega(&mut self) -> Request {
        self.generations[JobKind::KOmega] += 1;
        self.jobs[JobKind::KOmega] = JobState::Idle;
        Request::cancel(JobKind::KOmega)
    }

    fn start_k_omega(&mut self) -> Vec<Request> {
        let level = self.results.level();
        let branch = level.branch(self.follow);
        let grid = level.k_grid();
        let mut points = Vec::new();
        for pos in crate::analysis::k_sweep::coarse_to_fine(grid.len()) {
            if level.k_omega[pos].is_some() {
                continue;
            }
            let Some(step) = branch.steps[grid[pos]].as_ref() else {
                return Vec::new();
            };
            points.push((pos, step.omega, step.start));
        }
        if points.is_empty() {
            return Vec::new();
        }
        let generation = self.next_generation(JobKind::KOmega);
        vec![Request {
            generation,
            job: Job::KOmega {
                preset: Box::new(self.preset.clone()),
                points,
                threads: self.threads,
            },
        }]
    }

    /// Apply a parameter set: ω alone moves the cursor (analysis only); anything else restarts
    /// the sweeps (clearing every zoom level's data but keeping the ranges).
    pub fn set_preset(&mut self, new: Preset) -> Vec<Request> {
        let only_cursor = {
            let mut a = new.clone();
            a.model.omega = self.preset.model.omega;
            a == self.preset
        };
        if only_cursor {
            if new.model.omega == self.preset.model.omega {
                return Vec::new();
            }
            self.preset = new;
            let mut requests = self.restart_analysis();
            requests.extend(self.sync_basins());
            return requests;
        }
        let mut requests = self.restart_all(new);
        requests.extend(self.sync_atlas());
        requests.extend(self.sync_basins());
        requests
    }

    /// [`Session::set_preset`] for anything but the cursor: new sweeps and analysis.
    fn restart_all(&mut self, new: Preset) -> Vec<Request> {
        let grid_changed = new.sweep != self.preset.sweep;
        self.preset = new;
        if grid_changed {
            // A new grid invalidates the zoom ranges.
            self.results.reset(self.preset.sweep);
        } else {
            self.results.clear();
            // The outer levels are recomputed when zoomed back out to; the shown one starts now.
            self.results.level_mut().seeded = false;
        }
        let mut requests = self.restart_sweep();
        requests.extend(self.restart_analysis());
        requests
    }

    /// Bring the atlas in line with the parameters, the followed branch and whether it is
    /// shown: start, resume, restart or stop its job ([`AtlasSettings::plan`]).
    pub fn sync_atlas(&mut self) -> Vec<Request> {
        let running = matches!(self.jobs[JobKind::Atlas], JobState::Running { .. });
        match self.atlas.plan(
            &mut self.results.atlas,
            &mut self.results.atlas_kept,
            &self.preset,
            self.follow,
            running,
        ) {
            Plan::Keep => Vec::new(),
            Plan::Complete => {
                // The atlas shown was computed before: done, and a job on another one stops.
                self.jobs[JobKind::Atlas] = JobState::Done;
                if running {
                    self.generations[JobKind::Atlas] += 1;
                    vec![Request::cancel(JobKind::Atlas)]
                } else {
                    Vec::new()
                }
            }
            Plan::Stop => {
                self.generations[JobKind::Atlas] += 1;
                self.jobs[JobKind::Atlas] = JobState::Idle;
                vec![Request::cancel(JobKind::Atlas)]
            }
            Plan::Start { atlas, rows } => {
                let generation = self.next_generation(JobKind::Atlas);
                vec![Request {
                    generation,
                    job: Job::Atlas {
                        atlas,
                        rows,
                        threads: self.threads,
                    },
                }]
            }
        }
    }

    /// Move the cursor by `n` grid steps of the shown level, snapping to the grid.
    pub fn move_cursor(&mut self, n: i64) -> Vec<Request> {
        let l = self.results.level();
        let i = l.nearest_index(self.cursor()) as i64 + n;
        let i = i.clamp(0, l.grid.steps as i64 - 1) as usize;
        let omega = l.grid.omega_at(i);
        let mut p = self.preset.clone();
        p.model.omega = omega;
        self.set_preset(p)
    }

    /// Follow the other branch (up ↔ down): the analysis and K–ω start over on it, and the
    /// atlas's rows continue it.
    pub fn toggle_follow(&mut self) -> Vec<Request> {
        self.follow = match self.follow {
            Direction::Up => Direction::Down,
            Direction::Down => Direction::Up,
        };
        self.results.clear_k_omega();
        let mut requests = self.restart_analysis();
        requests.push(self.cancel_k_omega());
        requests.extend(self.start_k_omega());
        requests.extend(self.sync_atlas());
        requests
    }

    /// Recompute what is not current. The computation is deterministic: with every job done
    /// and nothing changed, a recomputation would draw the same pixels after a minute of work,
    /// so it only says so. Otherwise the results are cleared and the jobs start again; the
    /// atlas's rows are kept (they are as deterministic as the rest), and a failed or paused
    /// atlas resumes its missing rows if it is shown.
    pub fn recompute(&mut self) -> Vec<Request> {
        if self.all_done() {
            self.say(
                "nothing changed: the results on screen are current (change a parameter to recompute)",
                false,
            );
            return Vec::new();
        }
        self.results.clear();
        let mut requests = self.start();
        requests.extend(self.sync_atlas());
        requests.extend(self.sync_basins());
        requests
    }

    /// Replace everything with a preset (the cursor goes to its ω). A preset that computes the
    /// same diagram as the one on screen (the paper's ω = 3.6 / 4.5 / 5.5 cases differ only in
    /// ω) keeps the sweeps, zoom levels and K–ω curve and only moves the cursor.
    pub fn load_preset(&mut self, preset: Preset) -> Vec<Request> {
        let name = preset.name.clone();
        let same_diagram = {
            let mut a = preset.clone();
            a.model.omega = self.preset.model.omega;
            a.name.clone_from(&self.preset.name);
            a.description.clone_from(&self.preset.description);
            a == self.preset
        };
        self.baseline = preset.clone();
        if same_diagram {
            self.preset = preset;
            let omega = self.cursor();
            let mut requests = self.restart_analysis();
            requests.extend(self.sync_basins());
            self.say(
                format!(
                    "loaded preset {name}: same parameters, so the diagrams are kept and the cursor moved to ω = {omega:.3}"
                ),
                false,
            );
            return requests;
        }
        self.results.reset(preset.sweep);
        self.preset = preset;
        let mut requests = self.start();
        requests.extend(self.sync_atlas());
        requests.extend(self.sync_basins());
        self.say(format!("loaded preset {name}"), false);
        requests
    }

    /// Move the cursor to the next (`forward`) or previous marked bifurcation point of the shown
    /// level's orbit family, exactly where it was located (off the sweep grid).
    pub fn jump_to_bifurcation(&mut self, forward: bool) -> Vec<Request> {
        let Some(family) = self.results.level().family.as_ref() else {
            let text = match &self.jobs[JobKind::Orbits] {
                JobState::Failed(m) => format!("no orbit family: {m}"),
                _ => "the periodic orbits are not computed yet (they follow the sweeps)".into(),
            };
            self.say(text, true);
            return Vec::new();
        };
        let target =
            family.next_bifurcation(self.cursor(), forward, self.results.level().range(), 1e-6);
        let Some(omega) = target.map(|b| b.param) else {
            let side = if forward { "right" } else { "left" };
            self.say(
                format!("no bifurcation point to the {side} of the cursor"),
                true,
            );
            return Vec::new();
        };
        let what: Vec<String> = family
            .bifurcations_at(omega, 1e-6)
            .map(|b| {
                format!(
                    "{} ({}) of the period-{} orbit, ±{:.0e}",
                    b.kind.name(),
                    b.kind.mark(),
                    b.period,
                    b.accuracy
                )
            })
            .collect();
        let text = format!(
            "ω = {omega:.6}: {}",
            what.first().cloned().unwrap_or_default()
        );
        let mut p = self.preset.clone();
        p.model.omega = omega;
        let requests = self.set_preset(p);
        self.say(text, false);
        requests
    }

    /// Zoom into ω around the cursor: a quarter of the shown range, sweeps continuing the
    /// outer branches.
    pub fn zoom_in(&mut self) -> Vec<Request> {
        let l = self.results.level();
        let (lo, hi) = l.range();
        let width = (hi - lo) / 4.0;
        if width < 1e-3 {
            self.say("zoomed in as far as is useful", true);
            return Vec::new();
        }
        let c = self.cursor().clamp(lo, hi);
        let (mut a, mut b) = (c - width / 2.0, c + width / 2.0);
        if a < lo {
            (a, b) = (lo, lo + width);
        }
        if b > hi {
            (a, b) = (hi - width, hi);
        }
        let mut grid = l.grid;
        grid.from = a;
        grid.to = b;
        self.results.zoom_in(grid);
        self.restart_sweep()
    }

    /// Back to the outer level: its kept data, with only what is missing computed.
    pub fn zoom_out(&mut self) -> Vec<Request> {
        if !self.results.zoom_out() {
            self.say("not zoomed in", true);
            return Vec::new();
        }
        let mut requests = vec![self.cancel_k_omega()];
        let complete = self.results.level().branches.iter().all(Branch::complete);
        if complete {
            // The cached level is whole: only the K–ω curve may need finishing.
            self.next_generation(JobKind::Sweep);
            self.jobs[JobKind::Sweep] = JobState::Done;
            requests.push(Request::cancel(JobKind::Sweep));
            // The outer level's K–ω points are kept: only the missing ones are computed, and
            // a whole curve is simply done again.
            requests.extend(self.start_k_omega());
            if self.results.level().k_omega.iter().all(Option::is_some) {
                self.jobs[JobKind::KOmega] = JobState::Done;
            }
            requests.push(self.cancel_orbits());
            requests.extend(self.start_orbits());
            requests.push(self.cancel_cascade());
            requests.extend(self.start_cascade());
            if self.results.level().family.is_some() {
                self.jobs[JobKind::Orbits] = JobState::Done;
            }
        } else {
            self.results.clear_shown();
            requests.extend(self.restart_sweep());
        }
        requests
    }

    /// Handle one result from the worker. Results of stale generations are dropped; the data
    /// of current ones goes into [`Session::results`], and the job states and follow-up jobs
    /// are decided here.
    pub fn apply(&mut self, update: Update) -> Vec<Request> {
        let Ticket { kind, generation } = update.ticket;
        if generation != self.generations[kind] {
            return Vec::new();
        }
        match update.report {
            Report::SweepStep(step) => {
                let (direction, index) = (step.direction, step.index);
                let cursor_index = self.results.level().nearest_index(self.cursor());
                self.results.eat(Report::SweepStep(step));
                let level = self.results.level();
                self.jobs[kind] = JobState::Running {
                    label: "sweep".into(),
                    done: level.branches.iter().map(|b| b.done).sum(),
                    total: 2 * level.grid.steps,
                };
                // The analysis ran from rest because the branch had not reached the cursor yet:
                // run it again on the branch.
                if direction == self.follow
                    && index == cursor_index
                    && !self.results.analysis.from_branch
                {
                    return self.restart_analysis();
                }
                Vec::new()
            }
            Report::SweepFinished { direction, .. } => {
                let mut requests = self.start_orbits();
                requests.extend(self.start_cascade());
                if direction == self.follow {
                    requests.extend(self.start_k_omega());
                }
                requests
            }
            Report::Progress { label, done, total } => {
                if kind != JobKind::Sweep {
                    self.jobs[kind] = JobState::Running {
                        label: label.to_string(),
                        done,
                        total,
                    };
                }
                Vec::new()
            }
            Report::Finished => {
                self.jobs[kind] = JobState::Done;
                Vec::new()
            }
            Report::Failed { message } => {
                self.say(message.clone(), true);
                self.jobs[kind] = JobState::Failed(message);
                Vec::new()
            }
            report @ (Report::BasinRow { .. } | Report::BasinMap { .. } | Report::Fractions(_)) => {
                self.eat_basins(report);
                Vec::new()
            }
            data => {
                self.results.eat(data);
                Vec::new()
            }
        }
    }
}

#[cfg(test)]
mod tests;
