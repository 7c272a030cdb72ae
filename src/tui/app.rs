//! The explorer's state and its only mutation, [`App::update`] (actions from keys) and
//! [`App::apply`] (results from the worker). Both return [`Command`]s for the runtime to carry
//! out (worker requests, file writes), so the state logic is testable without a terminal or
//! threads.

use rubscope::analysis::atlas::{CellClass, classify};
use rubscope::analysis::poincare::{Periodicity, SectionShape, section_shape};
use rubscope::analysis::sweep::Direction;
use rubscope::model::Rotor;
use rubscope::orbit::{Bifurcation, BifurcationKind};
use rubscope::preset::Preset;
use rubscope::worker::{FloquetAtPoint, Job, JobKind, Report, Request, Ticket, Update};

use super::atlas::{AtlasView, Plan};
use super::keys::{Action, Mode};
use super::store::{Branch, Results, StepInfo};
// The K–ω grid size is the store's; `rubscope k-omega` reads it from here.
use super::view::orbits::{self, CursorOrbit, Mark, next_mark, orbit_at};

/// What the runtime must do after an update.
#[derive(Clone, Debug)]
pub enum Command {
    /// Send to the worker.
    Worker(Request),
    /// Write the preset to the user folder under this name; an existing file is replaced only
    /// with `overwrite` (else the runtime asks, see [`InputTarget::Overwrite`]).
    SavePreset { name: String, overwrite: bool },
    /// Write the data as CSV files.
    Export,
    /// Write the panels on screen as SVG figures.
    ExportFigures,
}

/// The view cycled by Tab in the analysis panel (in declaration order); its name is the
/// panel's title.
#[derive(Clone, Copy, Debug, PartialEq, Eq, strum::VariantArray, strum::IntoStaticStr)]
pub enum AnalysisView {
    /// (r, ṙ) orbit with the stroboscopic points (paper Fig. 3a–c).
    #[strum(serialize = "Phase portrait")]
    Phase,
    /// Amplitude spectrum of r(t) (Fig. 3d–f).
    #[strum(serialize = "Spectrum of r")]
    Spectrum,
    /// The 0-1 test: p–q walk and M_c(n) (Fig. 4).
    #[strum(serialize = "0-1 test")]
    ZeroOne,
    /// The orbit in the (x, y) plane with the clearance circle.
    #[strum(serialize = "Orbit x–y")]
    Orbit,
    /// The Floquet multipliers of the periodic orbit at the cursor, with the unit circle.
    #[strum(serialize = "Floquet multipliers")]
    Floquet,
}

impl AnalysisView {
    pub fn title(self) -> &'static str {
        self.into()
    }

    pub fn cycle(self, by: isize) -> Self {
        use strum::VariantArray;
        let all = Self::VARIANTS;
        let i = all.iter().position(|v| *v == self).unwrap_or(0) as isize;
        all[(i + by).rem_euclid(all.len() as isize) as usize]
    }
}

/// How a parameter steps with ←/→.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    /// Add ± this amount.
    Add(f64),
    /// Add ± this whole number.
    Int(f64),
    /// Multiply or divide by 10^(1/this) (one step per 1/this decade).
    Log(f64),
}

/// How a parameter is read from and written into a [`Preset`].
#[derive(Clone, Copy, Debug)]
pub enum Field {
    /// A real number.
    Real {
        get: fn(&Preset) -> f64,
        set: fn(&mut Preset, f64),
    },
    /// A count: typed values are rounded, negative ones refused.
    Whole {
        get: fn(&Preset) -> usize,
        set: fn(&mut Preset, usize),
    },
}

/// How a parameter's value is written in the panel and the editor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// This many decimals.
    Fixed(usize),
    /// A whole number.
    Whole,
    /// A power of ten, as `1e-8`.
    Exponent,
}

/// One editable parameter: the row of the parameter panel, the value editor and the list of
/// changes all read it, so a parameter is added in one place.
#[derive(Clone, Copy, Debug)]
pub struct ParamSpec {
    /// Shown in the panel.
    pub label: &'static str,
    /// The preset key (`section.key`) that `field` reads and writes; the tests check the two
    /// agree against the saved TOML (nothing else needs it: the panel shows `label`).
    #[cfg_attr(not(test), allow(dead_code))]
    pub key: &'static str,
    pub step: Step,
    pub format: Format,
    pub field: Field,
}

/// The parameter panel, top to bottom.
pub const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        label: "ω",
        key: "model.omega",
        step: Step::Add(0.01),
        format: Format::Fixed(3),
        field: Field::Real {
            get: |p| p.model.omega,
            set: |p, v| p.model.omega = v,
        },
    },
    ParamSpec {
        label: "u",
        key: "model.u",
        step: Step::Add(0.005),
        format: Format::Fixed(3),
        field: Field::Real {
            get: |p| p.model.u,
            set: |p, v| p.model.u = v,
        },
    },
    ParamSpec {
        label: "ζ",
        key: "model.zeta",
        step: Step::Add(0.01),
        format: Format::Fixed(3),
        field: Field::Real {
            get: |p| p.model.zeta,
            set: |p, v| p.model.zeta = v,
        },
    },
    ParamSpec {
        label: "g′",
        key: "model.g",
        step: Step::Add(0.02),
        format: Format::Fixed(3),
        field: Field::Real {
            get: |p| p.model.g,
            set: |p, v| p.model.g = v,
        },
    },
    ParamSpec {
        label: "μ",
        key: "model.mu",
        step: Step::Add(0.01),
        format: Format::Fixed(3),
        field: Field::Real {
            get: |p| p.model.mu,
            set: |p, v| p.model.mu = v,
        },
    },
    ParamSpec {
        label: "ω_s",
        key: "model.omega_s",
        step: Step::Add(5.0),
        format: Format::Fixed(1),
        field: Field::Real {
            get: |p| p.model.omega_s,
            set: |p, v| p.model.omega_s = v,
        },
    },
    ParamSpec {
        label: "γ",
        key: "model.gamma",
        step: Step::Add(0.05),
        format: Format::Fixed(3),
        field: Field::Real {
            get: |p| p.model.gamma,
            set: |p, v| p.model.gamma = v,
        },
    },
    ParamSpec {
        label: "ω from",
        key: "sweep.from",
        step: Step::Add(0.1),
        format: Format::Fixed(3),
        field: Field::Real {
            get: |p| p.sweep.from,
            set: |p, v| p.sweep.from = v,
        },
    },
    ParamSpec {
        label: "ω to",
        key: "sweep.to",
        step: Step::Add(0.1),
        format: Format::Fixed(3),
        field: Field::Real {
            get: |p| p.sweep.to,
            set: |p, v| p.sweep.to = v,
        },
    },
    ParamSpec {
        label: "steps",
        key: "sweep.steps",
        step: Step::Int(10.0),
        format: Format::Whole,
        field: Field::Whole {
            get: |p| p.sweep.steps,
            set: |p, v| p.sweep.steps = v,
        },
    },
    ParamSpec {
        label: "transient periods",
        key: "sweep.transient_periods",
        step: Step::Int(10.0),
        format: Format::Whole,
        field: Field::Whole {
            get: |p| p.sweep.transient_periods,
            set: |p, v| p.sweep.transient_periods = v,
        },
    },
    ParamSpec {
        label: "recorded periods",
        key: "sweep.record_periods",
        step: Step::Int(10.0),
        format: Format::Whole,
        field: Field::Whole {
            get: |p| p.sweep.record_periods,
            set: |p, v| p.sweep.record_periods = v,
        },
    },
    ParamSpec {
        label: "tolerance",
        key: "integrator.rtol",
        step: Step::Log(1.0),
        format: Format::Exponent,
        // One tolerance sets both the relative and the absolute one.
        field: Field::Real {
            get: |p| p.integrator.rtol,
            set: |p, v| {
                p.integrator.rtol = v;
                p.integrator.atol = v;
            },
        },
    },
];

/// Index of ω in [`PARAMS`].
pub const OMEGA: usize = 0;

impl ParamSpec {
    /// The value in `preset`.
    pub fn get(&self, p: &Preset) -> f64 {
        match self.field {
            Field::Real { get, .. } => get(p),
            Field::Whole { get, .. } => get(p) as f64,
        }
    }

    /// A copy of `preset` with the value set (whole numbers are rounded), or why it is not
    /// admissible.
    pub fn set(&self, p: &Preset, v: f64) -> Result<Preset, String> {
        if !v.is_finite() {
            return Err(format!("{} must be a finite number", self.label));
        }
        let mut q = p.clone();
        match self.field {
            Field::Real { set, .. } => set(&mut q, v),
            Field::Whole { .. } if v < 0.0 => {
                return Err(format!("{} must not be negative", self.label));
            }
            Field::Whole { set, .. } => set(&mut q, v.round() as usize),
        }
        q.validate()?;
        Ok(q)
    }

    /// The value after `n` steps (negative: down).
    pub fn stepped(&self, v: f64, n: i32) -> f64 {
        match self.step {
            Step::Add(d) => {
                let x = v + d * n as f64;
                // Keep decimal steps on the decimal grid (0.1 + 0.2 shows as 0.3).
                (x / d).round() * d
            }
            Step::Int(d) => (v + d * n as f64).max(0.0),
            Step::Log(per_decade) => v * 10f64.powf(n as f64 / per_decade),
        }
    }

    /// The value as shown in the panel.
    pub fn format(&self, v: f64) -> String {
        match self.format {
            Format::Whole => format!("{}", v as u64),
            Format::Exponent => format!("{v:.0e}"),
            // Never "-0.000" (a value stepped down to zero can land a rounding error below).
            Format::Fixed(decimals) => super::view::fixed(v, decimals),
        }
    }
}

/// The longest text the value editor takes (a number or a preset name needs far fewer): more
/// is refused with a message, so a huge paste costs nothing.
pub const MAX_INPUT: usize = 64;

/// A typed value in progress.
#[derive(Clone, Debug, PartialEq)]
pub struct Input {
    pub target: InputTarget,
    pub text: String,
    /// The text is the pre-filled current value, shown selected: the first typed character
    /// replaces it and Backspace clears it, as in every text field people know.
    pub selected: bool,
}

impl Input {
    /// A field pre-filled with `text`, selected.
    pub fn prefilled(target: InputTarget, text: String) -> Input {
        Input {
            target,
            text,
            selected: true,
        }
    }

    /// Type one character (replacing a selected pre-fill); refused (false) when the text
    /// would be longer than [`MAX_INPUT`] characters.
    pub fn push(&mut self, c: char) -> bool {
        let kept = if self.selected {
            0
        } else {
            self.text.chars().count()
        };
        if kept >= MAX_INPUT {
            return false;
        }
        if std::mem::take(&mut self.selected) {
            self.text.clear();
        }
        self.text.push(c);
        true
    }

    /// Insert pasted text as one edit (replacing a selected pre-fill), its control characters
    /// (line breaks) dropped; refused whole, with why, when the text would be longer than
    /// [`MAX_INPUT`] characters.
    pub fn paste(&mut self, pasted: &str) -> Result<(), String> {
        let kept = if self.selected {
            0
        } else {
            self.text.chars().count()
        };
        // Counting stops past the limit: a megabyte paste costs no more than a short one.
        let typed = pasted
            .chars()
            .filter(|c| !c.is_control())
            .take(MAX_INPUT + 1 - kept.min(MAX_INPUT))
            .count();
        if kept + typed > MAX_INPUT {
            return Err(format!(
                "paste refused: a value is at most {MAX_INPUT} characters"
            ));
        }
        if std::mem::take(&mut self.selected) {
            self.text.clear();
        }
        self.text.extend(pasted.chars().filter(|c| !c.is_control()));
        Ok(())
    }

    /// Delete the character before the cursor (or the whole selected pre-fill).
    pub fn backspace(&mut self) {
        if std::mem::take(&mut self.selected) {
            self.text.clear();
        } else {
            self.text.pop();
        }
    }
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub enum InputTarget {
    /// A parameter of [`PARAMS`].
    Param(usize),
    /// The name of a preset to save.
    PresetName,
    /// A yes/no question: replace the user preset of this name (Enter) or not (Esc).
    Overwrite(String),
}

/// An entry of the preset picker.
#[derive(Clone, Debug, PartialEq)]
pub struct PickerEntry {
    pub name: String,
    pub description: String,
    /// Built-in or the file it lives in.
    pub origin: String,
    pub preset: Option<Box<Preset>>,
    pub error: Option<String>,
}

/// What covers the screen, if anything.
#[derive(Clone, Debug, PartialEq)]
pub enum Overlay {
    None,
    Help,
    Picker {
        entries: Vec<PickerEntry>,
        selected: usize,
    },
}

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

/// Which sweep branches the bifurcation diagram draws (`B` cycles).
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

    fn next(self) -> Self {
        match self {
            ShownBranches::Both => ShownBranches::Up,
            ShownBranches::Up => ShownBranches::Down,
            ShownBranches::Down => ShownBranches::Both,
        }
    }
}

/// Drawing options.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Theme {
    /// False under NO_COLOR.
    pub color: bool,
    pub marker: PlotMarker,
}

/// The plot marker (`--marker`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotMarker {
    Braille,
    Dot,
    Block,
}

/// A transient message in the status area.
#[derive(Clone, Debug, PartialEq)]
pub struct Message {
    pub text: String,
    pub error: bool,
}

/// The explorer's state.
#[derive(Clone, Debug)]
pub struct App {
    /// The current parameters; `preset.model.omega` is the cursor.
    pub preset: Preset,
    /// The preset as it was loaded or last saved: [`App::changes`] compares against it.
    pub baseline: Preset,
    /// Index into [`PARAMS`].
    pub selected: usize,
    pub input: Option<Input>,
    pub view: AnalysisView,
    pub overlay: Overlay,
    /// What has been computed: the zoom levels and the analysis at the cursor.
    pub results: Results,
    /// Which branch the analysis and the K–ω curve follow.
    pub follow: Direction,
    /// Which branches the bifurcation diagram draws.
    pub shown: ShownBranches,
    /// Per job kind (sweep, analysis, K–ω).
    pub jobs: PerJob<JobState>,
    /// The current generation per job kind; updates of other generations are dropped.
    pub generations: PerJob<u64>,
    pub message: Option<Message>,
    pub theme: Theme,
    pub quit: bool,
    /// Number of worker threads for the K–ω sweep and the atlas.
    pub threads: usize,
    /// What the atlas view shows (open or not, y parameter, cursor, size).
    pub atlas_view: AtlasView,
    /// The terminal's size (columns, rows), when known: the atlas is fitted to its panel.
    pub screen: Option<(u16, u16)>,
    /// The folder exports (`e`) and figures (`E`) go into (`--export-dir`, else the current
    /// folder).
    pub export_dir: std::path::PathBuf,
}

impl App {
    /// A new explorer on `preset`. Call [`App::start`] for the initial jobs.
    pub fn new(preset: Preset, theme: Theme) -> Self {
        App {
            results: Results::new(preset.sweep, preset.model.omega),
            baseline: preset.clone(),
            preset,
            selected: OMEGA,
            input: None,
            view: AnalysisView::Phase,
            overlay: Overlay::None,
            follow: Direction::Up,
            shown: ShownBranches::Both,
            jobs: PerJob(std::array::from_fn(|_| JobState::Idle)),
            generations: PerJob([0; JobKind::ALL.len()]),
            message: None,
            theme,
            quit: false,
            threads: rubscope::analysis::zero_one::default_threads(),
            atlas_view: AtlasView::default(),
            screen: None,
            export_dir: std::path::PathBuf::from("."),
        }
    }

    /// The cursor's ω.
    pub fn cursor(&self) -> f64 {
        self.preset.model.omega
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

    /// The preset `s` writes under `name`: the current parameters, described by where they came
    /// from and what changed (the loaded preset's description would no longer be true).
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

    /// Which key table is active.
    pub fn mode(&self) -> Mode {
        match (&self.overlay, &self.input) {
            (Overlay::Help, _) => Mode::Help,
            (Overlay::Picker { .. }, _) => Mode::Picker,
            (Overlay::None, Some(_)) => Mode::Editing,
            (Overlay::None, None) if self.atlas_view.shown => Mode::Atlas,
            (Overlay::None, None) => Mode::Normal,
        }
    }

    /// The sweep step at the cursor on the followed branch, if computed.
    pub fn step_at_cursor(&self) -> Option<&StepInfo> {
        self.results.step_at(self.follow, self.cursor())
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
    pub fn start(&mut self) -> Vec<Command> {
        let mut cmds = self.restart_sweep();
        cmds.extend(self.restart_analysis());
        cmds
    }

    fn restart_sweep(&mut self) -> Vec<Command> {
        let generation = self.next_generation(JobKind::Sweep);
        // The K–ω curve depends on the sweep's states: it restarts when the sweep is done.
        let cancel_k = self.cancel_k_omega();
        let cancel_orbits = self.cancel_orbits();
        let mut preset = self.preset.clone();
        preset.sweep = self.results.level().grid;
        let starts = self.results.seed_states();
        vec![
            cancel_k,
            cancel_orbits,
            Command::Worker(Request {
                generation,
                job: Job::Sweep {
                    preset: Box::new(preset),
                    directions: Direction::BOTH.to_vec(),
                    starts,
                },
            }),
        ]
    }

    fn restart_analysis(&mut self) -> Vec<Command> {
        let generation = self.next_generation(JobKind::Analysis);
        let omega = self.cursor();
        let (start, from_branch) = match self.step_at_cursor() {
            Some(s) => (s.start, true),
            None => (Rotor::initial_state(), false),
        };
        self.results.begin_analysis(omega, from_branch);
        vec![Command::Worker(Request {
            generation,
            job: Job::Analysis {
                preset: Box::new(self.preset.clone()),
                omega,
                start,
            },
        })]
    }

    /// Stop the orbit family job: its family belongs to the sweeps being replaced.
    fn cancel_orbits(&mut self) -> Command {
        self.generations[JobKind::Orbits] += 1;
        self.jobs[JobKind::Orbits] = JobState::Idle;
        Command::Worker(Request::cancel(JobKind::Orbits))
    }

    /// Once both sweeps of the shown level are complete: the periodic-orbit family over its
    /// range, from the state the up sweep settled in at the range start.
    fn start_orbits(&mut self) -> Vec<Command> {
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
        vec![Command::Worker(Request {
            generation,
            job: Job::Orbits {
                preset: Box::new(self.preset.clone()),
                from,
                to,
                start,
            },
        })]
    }

    /// The periodic orbit at the cursor: the one the analysis solved at the cursor's ω (the
    /// settled motion's orbit, by Newton there), else, while that is not known or the motion is
    /// not periodic, the continued orbit nearest it: of the branch points nearest the cursor's
    /// ω, the one nearest the followed sweep's state there (see [`orbit_at`]).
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
        orbit_at(&family.branches, self.cursor(), state).map(|(b, point)| CursorOrbit {
            period: b.period,
            point,
            solved: false,
        })
    }

    /// The located bifurcation the cursor sits on (where `n` / `N` put it: the same ω to 1e-9
    /// relative), of the shown level's family; of several there, the first marked one.
    pub fn bifurcation_at_cursor(&self) -> Option<&Bifurcation> {
        let omega = self.cursor();
        let family = self.results.level().family.as_ref()?;
        family.bifurcations.iter().find(|b| {
            orbits::glyph(b.kind).is_some()
                && (b.param - omega).abs() <= 1e-9 * omega.abs().max(1.0)
        })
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
    fn cancel_k_omega(&mut self) -> Command {
        self.generations[JobKind::KOmega] += 1;
        self.jobs[JobKind::KOmega] = JobState::Idle;
        Command::Worker(Request::cancel(JobKind::KOmega))
    }

    fn start_k_omega(&mut self) -> Vec<Command> {
        let level = self.results.level();
        let branch = level.branch(self.follow);
        let grid = level.k_grid();
        let mut points = Vec::new();
        for pos in rubscope::analysis::k_sweep::coarse_to_fine(grid.len()) {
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
        vec![Command::Worker(Request {
            generation,
            job: Job::KOmega {
                preset: Box::new(self.preset.clone()),
                points,
                threads: self.threads,
            },
        })]
    }

    fn say(&mut self, text: impl Into<String>, error: bool) {
        self.message = Some(Message {
            text: text.into(),
            error,
        });
    }

    /// Apply a parameter set: ω alone moves the cursor (analysis only); anything else restarts
    /// the sweeps (clearing every zoom level's data but keeping the ranges).
    fn set_preset(&mut self, new: Preset) -> Vec<Command> {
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
            return self.restart_analysis();
        }
        let mut cmds = self.restart_all(new);
        cmds.extend(self.sync_atlas());
        cmds
    }

    /// [`App::set_preset`] for anything but the cursor: new sweeps and analysis.
    fn restart_all(&mut self, new: Preset) -> Vec<Command> {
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
        let mut cmds = self.restart_sweep();
        cmds.extend(self.restart_analysis());
        cmds
    }

    /// Bring the atlas in line with the parameters, the followed branch and whether its view is
    /// shown: start, resume, restart or stop its job ([`AtlasView::plan`]).
    fn sync_atlas(&mut self) -> Vec<Command> {
        let running = matches!(self.jobs[JobKind::Atlas], JobState::Running { .. });
        match self.atlas_view.plan(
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
                    vec![Command::Worker(Request::cancel(JobKind::Atlas))]
                } else {
                    Vec::new()
                }
            }
            Plan::Stop => {
                self.generations[JobKind::Atlas] += 1;
                self.jobs[JobKind::Atlas] = JobState::Idle;
                vec![Command::Worker(Request::cancel(JobKind::Atlas))]
            }
            Plan::Start { atlas, rows } => {
                let generation = self.next_generation(JobKind::Atlas);
                vec![Command::Worker(Request {
                    generation,
                    job: Job::Atlas {
                        atlas,
                        rows,
                        threads: self.threads,
                    },
                })]
            }
        }
    }

    /// `a`: show the atlas (fitted to its panel on the terminal, when its size is known) or go
    /// back to the bifurcation diagram.
    fn toggle_atlas(&mut self) -> Vec<Command> {
        if self.atlas_view.shown {
            self.atlas_view.shown = false;
            return self.sync_atlas();
        }
        self.show_atlas(self.atlas_panel())
    }

    /// The atlas's panel on the terminal, when its size is known and the screen is drawn (a
    /// terminal below the minimum size shows only its "too small" message: no panel to fit).
    fn atlas_panel(&self) -> Option<ratatui::layout::Rect> {
        let (w, h) = self.screen?;
        (w >= super::view::MIN_WIDTH && h >= super::view::MIN_HEIGHT)
            .then(|| super::view::atlas_area(ratatui::layout::Rect::new(0, 0, w, h)))
    }

    /// The terminal is now `w` × `h`: a shown atlas is fitted to its new panel (its rows are
    /// computed again at the new size; the same size keeps them).
    pub fn resize(&mut self, w: u16, h: u16) -> Vec<Command> {
        self.screen = Some((w, h));
        let Some(panel) = self.atlas_panel().filter(|_| self.atlas_view.shown) else {
            return Vec::new();
        };
        let grid = self.atlas_view.wanted(&self.preset, self.follow).grid;
        if super::view::atlas::fit_panel(&grid, panel, self.theme.color) == self.atlas_view.size {
            return Vec::new();
        }
        self.show_atlas(Some(panel))
    }

    /// Show the atlas in a panel of `area` (its grid fitted to it; `None` keeps the last size),
    /// its cursor on the cell of the current parameters, and start or resume it.
    pub fn show_atlas(&mut self, area: Option<ratatui::layout::Rect>) -> Vec<Command> {
        let view = &mut self.atlas_view;
        view.shown = true;
        if let Some(area) = area {
            let grid = view.wanted(&self.preset, self.follow).grid;
            view.size = super::view::atlas::fit_panel(&grid, area, self.theme.color);
        }
        if let Some(data) = &self.results.atlas {
            let grid = data.grid().clone();
            view.place_cursor(&grid, &self.preset);
        }
        self.sync_atlas()
    }

    /// The atlas action `action` (the atlas is shown).
    fn atlas_action(&mut self, action: Action) -> Vec<Command> {
        let Some(grid) = self.results.atlas.as_ref().map(|d| d.grid().clone()) else {
            return Vec::new();
        };
        match action {
            Action::AtlasMove(dx, dy) => {
                self.atlas_view.move_cursor(&grid, dx.into(), dy.into());
                Vec::new()
            }
            Action::AtlasApply => match self.atlas_view.apply(&grid, &self.preset) {
                Ok(p) => {
                    let (x, y) = self.atlas_view.at_cursor(&grid);
                    let sym = super::view::atlas::symbol(&grid.y.name);
                    let cmds = self.set_preset(p);
                    self.say(
                        format!(
                            "ω = {x:.3}, {sym} = {y:.3} from the atlas: the diagram (a) and the analysis follow"
                        ),
                        false,
                    );
                    cmds
                }
                Err(e) => {
                    self.say(e, true);
                    Vec::new()
                }
            },
            Action::AtlasNextY => {
                self.atlas_view.next_y();
                self.sync_atlas()
            }
            Action::AtlasLyapunov => {
                self.atlas_view.lyapunov = !self.atlas_view.lyapunov;
                let text = if self.atlas_view.lyapunov {
                    "atlas with λ in every cell: chaotic and quasi-periodic told apart (some 15× slower)"
                } else {
                    "atlas without λ: periods only, the rest aperiodic"
                };
                self.say(text, false);
                self.sync_atlas()
            }
            _ => Vec::new(),
        }
    }

    /// Move the cursor by `n` grid steps of the shown level, snapping to the grid.
    fn move_cursor(&mut self, n: i64) -> Vec<Command> {
        let l = self.results.level();
        let i = l.nearest_index(self.cursor()) as i64 + n;
        let i = i.clamp(0, l.grid.steps as i64 - 1) as usize;
        let omega = l.grid.omega_at(i);
        let mut p = self.preset.clone();
        p.model.omega = omega;
        self.set_preset(p)
    }

    fn step_param(&mut self, n: i32) -> Vec<Command> {
        let spec = PARAMS[self.selected];
        if self.selected == OMEGA {
            return self.move_cursor(n as i64);
        }
        let v = spec.stepped(spec.get(&self.preset), n);
        match spec.set(&self.preset, v) {
            Ok(p) => self.set_preset(p),
            Err(e) => {
                self.say(e, true);
                Vec::new()
            }
        }
    }

    /// Pasted text (one bracketed-paste event): into the value being typed, if any; elsewhere
    /// it is ignored (a paste is never taken as keys).
    pub fn paste(&mut self, text: &str) {
        if let Some(input) = &mut self.input
            && !matches!(input.target, InputTarget::Overwrite(_))
            && let Err(why) = input.paste(text)
        {
            self.say(why, true);
        }
    }

    /// Handle one user action.
    pub fn update(&mut self, action: Action) -> Vec<Command> {
        if !matches!(action, Action::InputChar(_) | Action::InputBackspace) {
            self.message = None;
        }
        match action {
            Action::Quit => {
                self.quit = true;
                Vec::new()
            }
            Action::ToggleHelp => {
                self.overlay = Overlay::Help;
                Vec::new()
            }
            Action::Close => {
                self.overlay = Overlay::None;
                Vec::new()
            }
            Action::SelectPrev => {
                self.selected = (self.selected + PARAMS.len() - 1) % PARAMS.len();
                Vec::new()
            }
            Action::SelectNext => {
                self.selected = (self.selected + 1) % PARAMS.len();
                Vec::new()
            }
            Action::Decrease => self.step_param(-1),
            Action::Increase => self.step_param(1),
            Action::DecreaseMore => self.step_param(-10),
            Action::IncreaseMore => self.step_param(10),
            Action::StartEdit => {
                let spec = PARAMS[self.selected];
                self.input = Some(Input::prefilled(
                    InputTarget::Param(self.selected),
                    spec.format(spec.get(&self.preset)),
                ));
                Vec::new()
            }
            Action::InputChar(c) => {
                if let Some(input) = &mut self.input
                    && !input.push(c)
                {
                    self.say(format!("a value is at most {MAX_INPUT} characters"), true);
                }
                Vec::new()
            }
            Action::InputBackspace => {
                if let Some(input) = &mut self.input {
                    input.backspace();
                }
                Vec::new()
            }
            Action::InputCancel => {
                self.input = None;
                Vec::new()
            }
            Action::InputConfirm => self.confirm_input(),
            Action::CursorLeft => self.move_cursor(-1),
            Action::CursorRight => self.move_cursor(1),
            Action::NextView => {
                self.view = self.view.cycle(1);
                Vec::new()
            }
            Action::PrevView => {
                self.view = self.view.cycle(-1);
                Vec::new()
            }
            Action::CycleShownBranches => {
                self.shown = self.shown.next();
                let text = match self.shown {
                    ShownBranches::Both => "the diagram shows both branches",
                    ShownBranches::Up => "the diagram shows the up branch only",
                    ShownBranches::Down => "the diagram shows the down branch only",
                };
                self.say(text, false);
                Vec::new()
            }
            Action::ToggleBranch => {
                self.follow = match self.follow {
                    Direction::Up => Direction::Down,
                    Direction::Down => Direction::Up,
                };
                self.results.clear_k_omega();
                let mut cmds = self.restart_analysis();
                cmds.push(self.cancel_k_omega());
                cmds.extend(self.start_k_omega());
                cmds.extend(self.sync_atlas());
                cmds
            }
            Action::OpenPresets => {
                let entries = picker_entries();
                // Open on the preset the parameters came from, not on the first one.
                let selected = entries
                    .iter()
                    .position(|e| e.name == self.baseline.name)
                    .unwrap_or(0);
                self.overlay = Overlay::Picker { entries, selected };
                Vec::new()
            }
            Action::ListUp | Action::ListDown => {
                if let Overlay::Picker { entries, selected } = &mut self.overlay {
                    let n = entries.len().max(1);
                    *selected = if action == Action::ListUp {
                        (*selected + n - 1) % n
                    } else {
                        (*selected + 1) % n
                    };
                }
                Vec::new()
            }
            Action::ListConfirm => {
                let Overlay::Picker { entries, selected } = &self.overlay else {
                    return Vec::new();
                };
                let Some(entry) = entries.get(*selected).cloned() else {
                    return Vec::new();
                };
                self.overlay = Overlay::None;
                match entry.preset {
                    Some(p) => self.load_preset(*p),
                    None => {
                        self.say(
                            format!(
                                "cannot load {}: {}",
                                entry.name,
                                entry.error.unwrap_or_default()
                            ),
                            true,
                        );
                        Vec::new()
                    }
                }
            }
            Action::SavePreset => {
                let base = if self.preset.name.is_empty() || is_builtin(&self.preset.name) {
                    format!("{}-custom", self.preset.name)
                } else {
                    self.preset.name.clone()
                };
                self.input = Some(Input::prefilled(InputTarget::PresetName, base));
                Vec::new()
            }
            Action::Export => vec![Command::Export],
            Action::NextBifurcation => self.jump_to_bifurcation(true),
            Action::PrevBifurcation => self.jump_to_bifurcation(false),
            Action::ExportFigures => vec![Command::ExportFigures],
            Action::ToggleAtlas => self.toggle_atlas(),
            Action::AtlasMove(..)
            | Action::AtlasApply
            | Action::AtlasNextY
            | Action::AtlasLyapunov => self.atlas_action(action),
            Action::ZoomIn => self.zoom_in(),
            Action::ZoomOut => self.zoom_out(),
            Action::Recompute => {
                // The computation is deterministic: with every job done and nothing changed, a
                // recomputation would draw the same pixels after a minute of work.
                // (The atlas counts only while shown: it is not computed otherwise.)
                let current = |(kind, j): (JobKind, &JobState)| {
                    *j == JobState::Done
                        || (kind == JobKind::Atlas
                            && !self.atlas_view.shown
                            && *j == JobState::Idle)
                };
                if JobKind::ALL.into_iter().zip(&self.jobs).all(current) {
                    self.say(
                        "nothing changed: the results on screen are current (change a parameter to recompute)",
                        false,
                    );
                    return Vec::new();
                }
                // The atlas's rows are kept (they are as deterministic as the rest); a failed
                // or paused atlas resumes its missing rows if it is shown.
                self.results.clear();
                let mut cmds = self.start();
                cmds.extend(self.sync_atlas());
                cmds
            }
        }
    }

    /// Replace everything with a preset (the cursor goes to its ω). A preset that computes the
    /// same diagram as the one on screen (the paper's ω = 3.6 / 4.5 / 5.5 cases differ only in
    /// ω) keeps the sweeps, zoom levels and K–ω curve and only moves the cursor.
    pub fn load_preset(&mut self, preset: Preset) -> Vec<Command> {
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
            let cmds = self.restart_analysis();
            self.say(
                format!(
                    "loaded preset {name}: same parameters, so the diagrams are kept and the cursor moved to ω = {omega:.3}"
                ),
                false,
            );
            return cmds;
        }
        self.results.reset(preset.sweep);
        self.preset = preset;
        let mut cmds = self.start();
        cmds.extend(self.sync_atlas());
        self.say(format!("loaded preset {name}"), false);
        cmds
    }

    fn confirm_input(&mut self) -> Vec<Command> {
        let Some(input) = self.input.take() else {
            return Vec::new();
        };
        match input.target {
            InputTarget::PresetName => {
                let name = input.text.trim().to_string();
                if name.is_empty()
                    || !name
                        .chars()
                        .all(|c| c.is_alphanumeric() || matches!(c, '-' | '_' | '.'))
                {
                    self.say("a preset name is letters, digits, - _ and . only", true);
                    return Vec::new();
                }
                if is_builtin(&name) {
                    self.say(
                        format!("{name} is a built-in preset; choose another name"),
                        true,
                    );
                    return Vec::new();
                }
                vec![Command::SavePreset {
                    name,
                    overwrite: false,
                }]
            }
            InputTarget::Overwrite(name) => vec![Command::SavePreset {
                name,
                overwrite: true,
            }],
            InputTarget::Param(i) => {
                let spec = PARAMS[i];
                let Ok(v) = input.text.trim().parse::<f64>() else {
                    self.say(
                        format!("{}: `{}` is not a number", spec.label, input.text),
                        true,
                    );
                    return Vec::new();
                };
                match spec.set(&self.preset, v) {
                    Ok(p) => self.set_preset(p),
                    Err(e) => {
                        self.say(e, true);
                        Vec::new()
                    }
                }
            }
        }
    }

    /// Move the cursor to the next (`forward`) or previous marked bifurcation point of the shown
    /// level's orbit family, exactly where it was located (off the sweep grid).
    fn jump_to_bifurcation(&mut self, forward: bool) -> Vec<Command> {
        let Some(family) = self.results.level().family.as_ref() else {
            let text = match &self.jobs[JobKind::Orbits] {
                JobState::Failed(m) => format!("no orbit family: {m}"),
                _ => "the periodic orbits are not computed yet (they follow the sweeps)".into(),
            };
            self.say(text, true);
            return Vec::new();
        };
        let marks: Vec<Mark> = family.bifurcations.iter().map(Mark::from).collect();
        let target = next_mark(
            &marks,
            self.results.level().range(),
            self.cursor(),
            forward,
            1e-6,
        );
        let Some(omega) = target else {
            let side = if forward { "right" } else { "left" };
            self.say(
                format!("no bifurcation point to the {side} of the cursor"),
                true,
            );
            return Vec::new();
        };
        let what: Vec<String> = family
            .bifurcations
            .iter()
            .filter(|b| (b.param - omega).abs() <= 1e-6 && orbits::glyph(b.kind).is_some())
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
        let cmds = self.set_preset(p);
        self.say(text, false);
        cmds
    }

    fn zoom_in(&mut self) -> Vec<Command> {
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

    fn zoom_out(&mut self) -> Vec<Command> {
        if !self.results.zoom_out() {
            self.say("not zoomed in", true);
            return Vec::new();
        }
        let mut cmds = vec![self.cancel_k_omega()];
        let complete = self.results.level().branches.iter().all(Branch::complete);
        if complete {
            // The cached level is whole: only the K–ω curve may need finishing.
            let generation = self.next_generation(JobKind::Sweep);
            self.jobs[JobKind::Sweep] = JobState::Done;
            let _ = generation;
            cmds.push(Command::Worker(Request::cancel(JobKind::Sweep)));
            // The outer level's K–ω points are kept: only the missing ones are computed, and
            // a whole curve is simply done again.
            cmds.extend(self.start_k_omega());
            if self.results.level().k_omega.iter().all(Option::is_some) {
                self.jobs[JobKind::KOmega] = JobState::Done;
            }
            cmds.push(self.cancel_orbits());
            cmds.extend(self.start_orbits());
            if self.results.level().family.is_some() {
                self.jobs[JobKind::Orbits] = JobState::Done;
            }
        } else {
            self.results.clear_shown();
            cmds.extend(self.restart_sweep());
        }
        cmds
    }

    /// Handle one result from the worker. Results of stale generations are dropped; the data
    /// of current ones goes into [`App::results`], and the job states and follow-up jobs are
    /// decided here.
    pub fn apply(&mut self, update: Update) -> Vec<Command> {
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
                let mut cmds = self.start_orbits();
                if direction == self.follow {
                    cmds.extend(self.start_k_omega());
                }
                cmds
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
            data => {
                self.results.eat(data);
                Vec::new()
            }
        }
    }
}

/// The class of the motion as the explorer says it: "period-k", "quasi-periodic" (not periodic,
/// λ ≈ 0, or K small while λ is not known, and the section on invariant closed curves),
/// "chaotic" (λ > 0, or K ≈ 1), "converging slowly to period-k" (the section's |P_{n+k} − P_n|
/// decays geometrically), else "not periodic" (the rules of [`classify`], shared with the chaos
/// atlas; `shape` is `None` while the section's points are not known).
pub fn motion(
    p: Periodicity,
    shape: Option<SectionShape>,
    lambda: Option<f64>,
    k: Option<f64>,
) -> String {
    match classify(p, shape, lambda, k) {
        CellClass::Periodic(k) => format!("period-{k}"),
        CellClass::QuasiPeriodic => "quasi-periodic".into(),
        CellClass::Chaotic => "chaotic".into(),
        _ => match (p, shape) {
            (Periodicity::Unknown, _) => "unknown".into(),
            (_, Some(converging @ SectionShape::Converging(_))) => converging.to_string(),
            _ => "not periodic".into(),
        },
    }
}

fn is_builtin(name: &str) -> bool {
    rubscope::preset::BUILTIN.iter().any(|(n, _)| *n == name)
}

/// The preset list, loaded (built-in and user presets; broken files listed with their error).
pub fn picker_entries() -> Vec<PickerEntry> {
    rubscope::preset::list_presets()
        .into_iter()
        .map(|e| {
            let (origin, preset) = match &e.source {
                rubscope::preset::Source::Builtin => {
                    ("built-in".to_string(), Preset::builtin(&e.name))
                }
                rubscope::preset::Source::File(p) => {
                    (p.display().to_string(), Preset::from_file(p).ok())
                }
            };
            PickerEntry {
                name: e.name,
                description: e.description,
                origin,
                preset: preset.map(Box::new),
                error: e.error,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rubscope::analysis::atlas::AtlasRow;
    use rubscope::analysis::k_sweep::KPoint;
    use rubscope::analysis::poincare::PoincareSection;
    use rubscope::analysis::sweep::SweepStep;
    use rubscope::worker::OrbitData;
    use rubscope::worker::Request;

    fn app() -> App {
        let mut a = App::new(
            Preset::default(),
            Theme {
                color: true,
                marker: PlotMarker::Braille,
            },
        );
        a.start();
        a
    }

    fn requests(cmds: &[Command]) -> Vec<&'static str> {
        cmds.iter()
            .filter_map(|c| match c {
                Command::Worker(Request {
                    job: Job::Sweep { .. },
                    ..
                }) => Some("sweep"),
                Command::Worker(Request {
                    job: Job::Analysis { .. },
                    ..
                }) => Some("analysis"),
                Command::Worker(Request {
                    job: Job::KOmega { .. },
                    ..
                }) => Some("k-omega"),
                Command::Worker(Request {
                    job: Job::Orbits { .. },
                    ..
                }) => Some("orbits"),
                Command::Worker(Request {
                    job: Job::Atlas { .. },
                    ..
                }) => Some("atlas"),
                _ => None,
            })
            .collect()
    }

    fn select(a: &mut App, key: &str) {
        a.selected = PARAMS.iter().position(|p| p.key == key).unwrap();
    }

    /// An update under the current generation of `kind`.
    fn update(a: &App, kind: JobKind, report: Report) -> Update {
        Update {
            ticket: Ticket {
                kind,
                generation: a.generations[kind],
            },
            report,
        }
    }

    fn step(a: &App, direction: Direction, index: usize) -> Update {
        let omega = a.results.level().grid.omega_at(index);
        update(
            a,
            JobKind::Sweep,
            Report::SweepStep(Box::new(SweepStep {
                direction,
                index,
                order: index,
                omega,
                start: [0.5, -0.5, 0.0, 0.0],
                end: [0.6, -0.5, 0.0, 0.0],
                section: PoincareSection {
                    points: vec![(0.9, 0.1); 10],
                },
                periodicity: Periodicity::Period(1),
            })),
        )
    }

    #[test]
    fn selection_wraps_both_ways() {
        let mut a = app();
        assert_eq!(a.selected, OMEGA);
        a.update(Action::SelectPrev);
        assert_eq!(a.selected, PARAMS.len() - 1);
        a.update(Action::SelectNext);
        a.update(Action::SelectNext);
        assert_eq!(a.selected, 1);
    }

    #[test]
    fn changing_a_model_parameter_restarts_the_sweep_and_drops_stale_results() {
        let mut a = app();
        let old = a.generations;
        let stale = step(&a, Direction::Up, 0);
        select(&mut a, "model.mu");
        let cmds = a.update(Action::Increase);
        assert!((a.preset.model.mu - 0.21).abs() < 1e-12);
        assert_eq!(requests(&cmds), vec!["sweep", "analysis"]);
        assert!(
            a.generations[JobKind::Sweep] > old[JobKind::Sweep]
                && a.generations[JobKind::Analysis] > old[JobKind::Analysis]
        );
        a.apply(stale);
        assert_eq!(
            a.results.level().branches[Direction::Up].done,
            0,
            "a cancelled generation's step is dropped"
        );
        a.apply(step(&a, Direction::Up, 0));
        assert_eq!(a.results.level().branches[Direction::Up].done, 1);
        // Ten steps at once, and back.
        select(&mut a, "model.zeta");
        a.update(Action::DecreaseMore);
        assert!((a.preset.model.zeta - 0.5).abs() < 1e-12);
        a.update(Action::IncreaseMore);
        assert!((a.preset.model.zeta - 0.6).abs() < 1e-12);
    }

    #[test]
    fn the_cursor_moves_on_the_grid_without_restarting_the_sweep() {
        let mut a = app();
        let sweep_gen = a.generations[JobKind::Sweep];
        let cmds = a.update(Action::CursorRight);
        assert!((a.cursor() - 3.61).abs() < 1e-9);
        assert_eq!(requests(&cmds), vec!["analysis"]);
        a.update(Action::CursorLeft);
        a.update(Action::CursorLeft);
        assert!((a.cursor() - 3.59).abs() < 1e-9);
        // ω selected: ←/→ move the cursor too.
        a.selected = OMEGA;
        a.update(Action::IncreaseMore);
        assert!((a.cursor() - 3.69).abs() < 1e-9);
        assert_eq!(a.generations[JobKind::Sweep], sweep_gen);
    }

    #[test]
    fn the_first_typed_character_replaces_the_prefilled_value() {
        let mut a = app();
        select(&mut a, "model.omega");
        a.update(Action::StartEdit);
        let prefill = a.input.as_ref().map(|i| i.text.clone()).unwrap_or_default();
        assert!(
            prefill.starts_with("3.6"),
            "pre-filled with the value: {prefill}"
        );
        for c in "4.5".chars() {
            a.update(Action::InputChar(c));
        }
        assert_eq!(a.input.as_ref().map(|i| i.text.as_str()), Some("4.5"));
        a.update(Action::InputConfirm);
        assert!((a.cursor() - 4.5).abs() < 1e-9, "cursor at {}", a.cursor());
        // Backspace on a selected pre-fill clears it; after that it deletes one character.
        select(&mut a, "model.mu");
        a.update(Action::StartEdit);
        a.update(Action::InputBackspace);
        assert_eq!(a.input.as_ref().map(|i| i.text.as_str()), Some(""));
        for c in "0.31".chars() {
            a.update(Action::InputChar(c));
        }
        a.update(Action::InputBackspace);
        assert_eq!(a.input.as_ref().map(|i| i.text.as_str()), Some("0.3"));
        // The preset name prompt behaves the same.
        a.update(Action::InputCancel);
        a.update(Action::SavePreset);
        a.update(Action::InputChar('x'));
        assert_eq!(a.input.as_ref().map(|i| i.text.as_str()), Some("x"));
    }

    #[test]
    fn typing_a_value_sets_it_and_bad_input_is_refused() {
        let mut a = app();
        select(&mut a, "model.gamma");
        a.update(Action::StartEdit);
        assert_eq!(a.mode(), Mode::Editing);
        for _ in 0..10 {
            a.update(Action::InputBackspace);
        }
        for c in "0.6".chars() {
            a.update(Action::InputChar(c));
        }
        let cmds = a.update(Action::InputConfirm);
        assert_eq!(a.preset.model.gamma, 0.6);
        assert_eq!(requests(&cmds), vec!["sweep", "analysis"]);
        assert_eq!(a.mode(), Mode::Normal);
        // Not a number; out of range; cancelled.
        for text in ["abc", "-1"] {
            a.update(Action::StartEdit);
            a.input.as_mut().unwrap().text = text.into();
            assert!(a.update(Action::InputConfirm).is_empty());
            assert!(a.message.as_ref().unwrap().error, "{text}");
            assert_eq!(a.preset.model.gamma, 0.6);
        }
        a.update(Action::StartEdit);
        a.update(Action::InputChar('9'));
        a.update(Action::InputCancel);
        assert_eq!(a.preset.model.gamma, 0.6);
        assert!(a.input.is_none());
    }

    #[test]
    fn every_row_writes_its_own_key_and_reads_back_what_it_wrote() {
        let p = Preset::default();
        for spec in PARAMS {
            let v = spec.stepped(spec.get(&p), 1);
            assert_ne!(v, spec.get(&p), "{}", spec.key);
            let q = spec
                .set(&p, v)
                .unwrap_or_else(|e| panic!("{}: {e}", spec.key));
            assert_eq!(spec.get(&q), v, "{}", spec.key);
            for other in PARAMS.iter().filter(|o| o.key != spec.key) {
                assert_eq!(
                    other.get(&q),
                    other.get(&p),
                    "{} moved {}",
                    spec.key,
                    other.key
                );
            }
            // The key names the preset field the row writes: the saved TOML has the value there.
            let toml: toml::Table = q.to_toml().parse().unwrap();
            let (section, key) = spec.key.split_once('.').unwrap();
            let saved = &toml[section][key];
            let saved = saved
                .as_float()
                .or_else(|| saved.as_integer().map(|i| i as f64))
                .unwrap_or_else(|| panic!("{}: {saved:?}", spec.key));
            assert_eq!(saved, v, "{}", spec.key);
        }
    }

    #[test]
    fn tolerance_steps_by_decades() {
        let mut a = app();
        select(&mut a, "integrator.rtol");
        a.update(Action::Decrease);
        assert!((a.preset.integrator.rtol / 1e-9 - 1.0).abs() < 1e-9);
        assert_eq!(a.preset.integrator.atol, a.preset.integrator.rtol);
    }

    #[test]
    fn views_cycle_with_tab() {
        let mut a = app();
        let mut seen = vec![a.view];
        for _ in 0..5 {
            a.update(Action::NextView);
            seen.push(a.view);
        }
        assert_eq!(seen[0], seen[5]);
        assert_eq!(
            seen[..5].to_vec(),
            <AnalysisView as strum::VariantArray>::VARIANTS.to_vec()
        );
        a.update(Action::PrevView);
        assert_eq!(a.view, AnalysisView::Floquet);
    }

    #[test]
    fn zoom_in_seeds_the_fine_sweep_from_the_outer_branches_and_zoom_out_restores() {
        let mut a = app();
        for i in 0..451 {
            a.apply(step(&a, Direction::Up, i));
            a.apply(step(&a, Direction::Down, i));
        }
        let cmds = a.update(Action::ZoomIn);
        assert_eq!(a.results.depth() + 1, 2);
        let (lo, hi) = a.results.level().range();
        assert!((hi - lo - 4.5 / 4.0).abs() < 1e-9 && lo <= 3.6 && 3.6 <= hi);
        let seeded = cmds.iter().any(|c| {
            matches!(c, Command::Worker(Request { job: Job::Sweep { starts: Some(_), preset, .. }, .. })
                if (preset.sweep.from - lo).abs() < 1e-12)
        });
        assert!(seeded, "the fine sweep starts from the outer branch states");
        a.update(Action::ZoomOut);
        assert_eq!(a.results.depth() + 1, 1);
        assert_eq!(
            a.results.level().branches[Direction::Up].done,
            451,
            "the outer level was kept"
        );
        a.update(Action::ZoomOut);
        assert!(a.message.as_ref().unwrap().error);
    }

    #[test]
    fn finished_up_sweep_starts_k_omega_coarse_to_fine_and_points_land_in_place() {
        let mut a = app();
        for i in 0..451 {
            a.apply(step(&a, Direction::Up, i));
        }
        let cmds = a.apply(update(
            &a,
            JobKind::Sweep,
            Report::SweepFinished {
                direction: Direction::Up,
                summary: Default::default(),
            },
        ));
        let Some(Command::Worker(Request {
            job: Job::KOmega { points, .. },
            ..
        })) = cmds.first()
        else {
            panic!("expected a K–ω request, got {cmds:?}");
        };
        assert_eq!(points.len(), crate::tui::store::K_POINTS);
        assert!(points[..12].iter().all(|p| p.0 % 8 == 0), "coarse first");
        let (pos, omega, _) = points[3];
        a.apply(update(
            &a,
            JobKind::KOmega,
            Report::KPoint {
                grid_index: pos,
                point: KPoint {
                    index: 3,
                    omega,
                    k: 0.9,
                    summary: [0.0; 5],
                    lambda: None,
                    warnings: vec![],
                    from_cycle: None,
                },
            },
        ));
        assert_eq!(
            a.results.level().k_omega[pos].as_ref().map(|p| p.k),
            Some(0.9)
        );
    }

    #[test]
    fn k_points_of_a_zoomed_level_or_the_other_branch_never_land_in_the_shown_curve() {
        let mut a = app();
        for i in 0..451 {
            a.apply(step(&a, Direction::Up, i));
            a.apply(step(&a, Direction::Down, i));
        }
        let k_point = |a: &App, k: f64| {
            update(
                a,
                JobKind::KOmega,
                Report::KPoint {
                    grid_index: 0,
                    point: KPoint {
                        index: 0,
                        omega: 2.0,
                        k,
                        summary: [0.0; 5],
                        lambda: None,
                        warnings: vec![],
                        from_cycle: None,
                    },
                },
            )
        };
        a.apply(k_point(&a, 0.0));
        a.update(Action::ZoomIn);
        let inner = k_point(&a, 0.99);
        a.update(Action::ZoomOut);
        a.apply(inner);
        assert_eq!(
            a.results.level().k_omega[0].as_ref().map(|p| p.k),
            Some(0.0)
        );
        let up = k_point(&a, 0.5);
        a.update(Action::ToggleBranch);
        a.apply(up);
        assert_eq!(
            a.results.level().k_omega[0],
            None,
            "the up branch's late point is dropped"
        );
    }

    #[test]
    fn the_value_editor_takes_at_most_max_input_characters_and_a_paste_whole() {
        let mut a = app();
        a.update(Action::StartEdit);
        for _ in 0..MAX_INPUT {
            a.update(Action::InputChar('1'));
        }
        assert_eq!(a.input.as_ref().map(|i| i.text.len()), Some(MAX_INPUT));
        assert!(a.message.is_none());
        a.update(Action::InputChar('1'));
        assert_eq!(a.input.as_ref().map(|i| i.text.len()), Some(MAX_INPUT));
        assert!(
            a.message
                .as_ref()
                .is_some_and(|m| m.error && m.text.contains("64"))
        );
        // A paste replaces the selected pre-fill, without its line break; one too long (a
        // megabyte) is refused whole and leaves the text as it was.
        let mut b = app();
        b.update(Action::StartEdit);
        b.paste("4.25\n");
        assert_eq!(b.input.as_ref().map(|i| i.text.as_str()), Some("4.25"));
        b.paste(&"9".repeat(1 << 20));
        assert_eq!(b.input.as_ref().map(|i| i.text.as_str()), Some("4.25"));
        assert!(b.message.as_ref().is_some_and(|m| m.error));
        b.paste(&"0".repeat(MAX_INPUT - 4));
        assert_eq!(b.input.as_ref().map(|i| i.text.len()), Some(MAX_INPUT));
        // Not editing: a paste does nothing.
        let mut c = app();
        let before = c.preset.clone();
        c.paste("q");
        assert!(!c.quit && c.preset == before && c.input.is_none());
    }

    #[test]
    fn zooming_out_reuses_the_outer_k_omega_curve() {
        let mut a = app();
        for i in 0..451 {
            a.apply(step(&a, Direction::Up, i));
            a.apply(step(&a, Direction::Down, i));
        }
        let n = a.results.level().k_omega.len();
        for pos in 0..n {
            let omega = a
                .results
                .level()
                .grid
                .omega_at(a.results.level().k_grid()[pos]);
            a.apply(update(
                &a,
                JobKind::KOmega,
                Report::KPoint {
                    grid_index: pos,
                    point: KPoint {
                        index: pos,
                        omega,
                        k: 0.5,
                        summary: [0.0; 5],
                        lambda: None,
                        warnings: vec![],
                        from_cycle: None,
                    },
                },
            ));
        }
        a.update(Action::ZoomIn);
        let cmds = a.update(Action::ZoomOut);
        let k_jobs = cmds
            .iter()
            .filter(|c| {
                matches!(
                    c,
                    Command::Worker(Request {
                        job: Job::KOmega { .. },
                        ..
                    })
                )
            })
            .count();
        assert_eq!(k_jobs, 0, "no K–ω job after zooming back out: {cmds:?}");
        assert_eq!(a.jobs[JobKind::KOmega], JobState::Done);
        assert!(a.results.level().k_omega.iter().all(Option::is_some));
    }

    #[test]
    fn the_picker_opens_on_the_loaded_preset_and_a_save_names_the_omega_change() {
        let mut a = app();
        a.update(Action::OpenPresets);
        let Overlay::Picker { entries, selected } = &a.overlay else {
            panic!("no picker");
        };
        assert_eq!(entries[*selected].name, "paper");
        // Loaded from the preset at ω = 5.5: the picker opens there.
        let mut b = App::new(
            Preset::builtin("omega-5.5").expect("built-in omega-5.5"),
            a.theme,
        );
        b.update(Action::OpenPresets);
        let Overlay::Picker { entries, selected } = &b.overlay else {
            panic!("no picker");
        };
        assert_eq!(entries[*selected].name, b.baseline.name);
        // μ and ω changed together: the saved preset has both, and its description says both.
        let mut p = a.preset.clone();
        p.model.mu = 0.3;
        p.model.omega = 4.5;
        a.set_preset(p);
        let saved = a.preset_to_save("mine");
        assert_eq!((saved.model.mu, saved.model.omega), (0.3, 4.5));
        assert!(
            saved.description.contains("ω 3.600 → 4.500") && saved.description.contains("μ"),
            "{}",
            saved.description
        );
    }

    #[test]
    fn analysis_reruns_on_the_branch_once_the_sweep_reaches_the_cursor() {
        let mut a = app();
        assert!(!a.results.analysis.from_branch);
        let i = a.results.level().nearest_index(a.cursor());
        assert!(requests(&a.apply(step(&a, Direction::Up, i - 1))).is_empty());
        let cmds = a.apply(step(&a, Direction::Up, i));
        assert_eq!(requests(&cmds), vec!["analysis"]);
        assert!(a.results.analysis.from_branch);
    }

    #[test]
    fn the_orbit_family_starts_after_both_sweeps_and_a_new_sweep_drops_it() {
        let mut a = app();
        for i in 0..451 {
            a.apply(step(&a, Direction::Up, i));
        }
        let finished = |a: &App, direction| {
            update(
                a,
                JobKind::Sweep,
                Report::SweepFinished {
                    direction,
                    summary: Default::default(),
                },
            )
        };
        let is_orbits = |c: &&Command| {
            matches!(
                c,
                Command::Worker(Request {
                    job: Job::Orbits { .. },
                    ..
                })
            )
        };
        let cmds = a.apply(finished(&a, Direction::Up));
        assert!(
            !cmds.iter().any(|c| is_orbits(&c)),
            "the down sweep is not done yet"
        );
        for i in 0..451 {
            a.apply(step(&a, Direction::Down, i));
        }
        let cmds = a.apply(finished(&a, Direction::Down));
        let Some(Command::Worker(Request {
            job: Job::Orbits {
                from, to, start, ..
            },
            ..
        })) = cmds.iter().find(is_orbits)
        else {
            panic!("expected an orbit family request, got {cmds:?}");
        };
        assert_eq!((*from, *to), (2.0, 6.5));
        assert_eq!(
            *start,
            [0.6, -0.5, 0.0, 0.0],
            "the up sweep's settled state at ω = 2"
        );
        assert!(matches!(a.jobs[JobKind::Orbits], JobState::Running { .. }));
        // The result lands in the level; after a parameter change a late one is dropped.
        let family = crate::tui::view::orbits::first_doubling_family().clone();
        a.apply(update(
            &a,
            JobKind::Orbits,
            Report::Orbits(Box::new(family.clone())),
        ));
        assert!(a.results.level().family.as_ref().is_some());
        let stale = update(&a, JobKind::Orbits, Report::Orbits(Box::new(family)));
        select(&mut a, "model.mu");
        let cmds = a.update(Action::Increase);
        assert!(cmds.iter().any(|c| matches!(
            c,
            Command::Worker(Request {
                job: Job::Cancel(JobKind::Orbits),
                ..
            })
        )));
        a.apply(stale);
        assert!(
            a.results.level().family.as_ref().is_none(),
            "a cancelled family never lands"
        );
    }

    #[test]
    fn n_and_shift_n_jump_to_the_located_bifurcations() {
        let mut a = app();
        assert!(a.update(Action::NextBifurcation).is_empty());
        assert!(
            a.message
                .as_ref()
                .unwrap()
                .text
                .contains("not computed yet")
        );
        let family = crate::tui::view::orbits::first_doubling_family().clone();
        let pd = family
            .bifurcations
            .iter()
            .find(|b| b.kind == rubscope::orbit::BifurcationKind::PeriodDoubling)
            .map(|b| b.param)
            .unwrap();
        a.results.root.family = Some(family);
        // From ω = 3.6 the next point is the doubling, at its located ω (off the grid).
        let cmds = a.update(Action::NextBifurcation);
        assert_eq!(requests(&cmds), vec!["analysis"]);
        assert_eq!(a.cursor(), pd);
        assert!(
            a.message
                .as_ref()
                .unwrap()
                .text
                .contains("period-doubling (PD)")
        );
        let o = a.orbit_at_cursor().unwrap();
        let p = o.point;
        assert!(!o.solved && o.period == 1 && (p.param - pd).abs() < 0.05 && p.mu_max > 0.9);
        // Past it nothing to the right (within the family's range), back to it from the right.
        a.update(Action::CursorRight);
        a.update(Action::CursorRight);
        a.update(Action::NextBifurcation);
        assert!(a.message.as_ref().unwrap().error);
        a.update(Action::PrevBifurcation);
        assert_eq!(a.cursor(), pd);
    }

    #[test]
    fn the_orbit_at_the_cursor_is_the_one_solved_there_once_the_analysis_has_it() {
        let mut a = app();
        a.results.root.family = Some(crate::tui::view::orbits::first_doubling_family().clone());
        // A cursor inside the family's range, analysed there.
        a.preset.model.omega = 4.55;
        a.results.analysis.omega = 4.55;
        let continued = a.orbit_at_cursor().expect("the family spans the cursor");
        assert!(!continued.solved);
        let mut solved = continued.point.clone();
        solved.param = a.cursor();
        solved.mu_max = 0.25;
        let floquet = |f: FloquetAtPoint| Report::Floquet(Box::new(f));
        let orbit = FloquetAtPoint::Orbit {
            period: 1,
            point: solved.clone(),
        };
        a.apply(update(&a, JobKind::Analysis, floquet(orbit.clone())));
        let o = a.orbit_at_cursor().unwrap();
        assert!(o.solved && o.period == 1 && *o.point == solved);
        // Not periodic at the cursor: the nearest continued orbit again.
        a.apply(update(
            &a,
            JobKind::Analysis,
            floquet(FloquetAtPoint::NotPeriodic),
        ));
        assert!(!a.orbit_at_cursor().unwrap().solved);
        // A solve for another ω (the analysis of a cursor since moved) is not the cursor's.
        a.results.analysis.floquet = Some(orbit);
        a.results.analysis.omega = a.cursor() + 0.1;
        assert!(!a.orbit_at_cursor().unwrap().solved);
    }

    #[test]
    fn the_class_tells_periodic_quasi_periodic_and_chaotic_apart() {
        let np = Periodicity::NotPeriodic;
        let torus = Some(SectionShape::InvariantCurve(1));
        assert_eq!(
            motion(Periodicity::Period(2), torus, Some(0.3), Some(1.0)),
            "period-2"
        );
        assert_eq!(motion(np, torus, Some(0.45), Some(0.99)), "chaotic");
        assert_eq!(motion(np, torus, Some(0.001), Some(0.02)), "quasi-periodic");
        // λ ≈ 0 is no torus by itself.
        assert_eq!(motion(np, None, Some(0.001), Some(0.02)), "not periodic");
        assert_eq!(
            motion(np, Some(SectionShape::Converging(2)), Some(-0.001), None),
            "converging slowly to period-2"
        );
        assert_eq!(
            motion(np, None, None, Some(0.97)),
            "chaotic",
            "K alone while λ is computing"
        );
        assert_eq!(motion(np, torus, None, None), "not periodic");
        assert_eq!(motion(np, torus, Some(-0.2), None), "not periodic");
        let mut a = app();
        a.results.analysis.orbit = Some(OrbitData {
            omega: 3.6,
            phase: vec![],
            poincare: vec![],
            poincare_xy: vec![],
            xy: vec![],
            trajectory: vec![],
            periodicity: np,
        });
        a.results.analysis.lambda = Some(0.5);
        assert_eq!(a.motion_at_cursor().as_deref(), Some("chaotic"));
    }

    #[test]
    fn at_a_located_period_doubling_the_motion_says_so() {
        let mut a = app();
        a.results.root.family = Some(crate::tui::view::orbits::first_doubling_family().clone());
        a.update(Action::NextBifurcation);
        // The section there converges slowly (multiplier ≈ −1) and λ ≈ 0.
        let poincare: Vec<(f64, f64)> = (0..200)
            .map(|n| (1.02 + 0.01 * (-0.995f64).powi(n), -0.3))
            .collect();
        a.results.analysis.orbit = Some(OrbitData {
            omega: a.cursor(),
            phase: vec![],
            poincare,
            poincare_xy: vec![],
            xy: vec![],
            trajectory: vec![],
            periodicity: Periodicity::NotPeriodic,
        });
        a.results.analysis.lambda = Some(-0.001);
        assert_eq!(
            a.motion_at_cursor().as_deref(),
            Some("at a period doubling (period-1)")
        );
        // Away from it, the section's own evidence.
        a.preset.model.omega += 0.01;
        assert_eq!(
            a.motion_at_cursor().as_deref(),
            Some("converging slowly to period-1")
        );
    }

    #[test]
    fn failures_are_reported_not_drawn() {
        let mut a = app();
        a.apply(update(
            &a,
            JobKind::Sweep,
            Report::Failed {
                message: "simulation failed at ω = 2.0000: the state diverged".into(),
            },
        ));
        assert!(matches!(a.jobs[JobKind::Sweep], JobState::Failed(_)));
        assert!(a.message.as_ref().unwrap().text.contains("diverged"));
    }

    #[test]
    fn a_preset_with_other_parameters_restarts_the_sweeps() {
        let mut a = app();
        let mut other = Preset::builtin("omega-5.5").unwrap();
        other.model.mu = 0.3;
        let cmds = a.load_preset(other);
        assert_eq!(requests(&cmds), vec!["sweep", "analysis"]);
        assert!(!a.modified(), "a freshly loaded preset is not modified");
    }

    #[test]
    fn changed_parameters_are_listed_marked_and_described_on_save() {
        let mut a = app();
        assert!(!a.modified() && a.changes().is_empty());
        a.update(Action::CursorRight);
        assert!(!a.modified(), "moving the cursor is not a change");
        select(&mut a, "model.mu");
        a.update(Action::Increase);
        assert!(a.modified());
        assert_eq!(a.changes(), vec!["μ 0.200 → 0.210".to_string()]);
        let saved = a.preset_to_save("mine");
        assert_eq!(saved.name, "mine");
        assert!(
            // The cursor's move is saved too (it is the preset's ω), so it is named.
            saved
                .description
                .contains("paper with ω 3.600 → 3.610, μ 0.200 → 0.210"),
            "{}",
            saved.description
        );
        a.saved_as("mine");
        assert!(!a.modified() && a.preset.name == "mine");
        // An existing file: the runtime asks, and Enter on the question overwrites.
        a.input = Some(Input::prefilled(
            InputTarget::Overwrite("mine".into()),
            String::new(),
        ));
        let cmds = a.update(Action::InputConfirm);
        assert!(
            matches!(&cmds[..], [Command::SavePreset { name, overwrite: true }] if name == "mine")
        );
        a.input = Some(Input::prefilled(
            InputTarget::Overwrite("mine".into()),
            String::new(),
        ));
        assert!(a.update(Action::InputCancel).is_empty() && a.input.is_none());
    }

    #[test]
    fn recompute_with_nothing_changed_says_so_instead_of_working() {
        let mut a = app();
        a.jobs = PerJob(std::array::from_fn(|_| JobState::Done));
        a.jobs[JobKind::Atlas] = JobState::Idle; // never opened
        assert!(a.update(Action::Recompute).is_empty());
        assert!(a.message.as_ref().unwrap().text.contains("nothing changed"));
        a.jobs[JobKind::KOmega] = JobState::Failed("diverged".into());
        a.jobs[JobKind::Orbits] = JobState::Done;
        assert!(
            !a.update(Action::Recompute).is_empty(),
            "a failed job is rerun"
        );
    }

    #[test]
    fn presets_help_save_export_quit() {
        let mut a = app();
        a.update(Action::ToggleHelp);
        assert_eq!(a.mode(), Mode::Help);
        a.update(Action::Close);
        assert_eq!(a.mode(), Mode::Normal);
        a.update(Action::OpenPresets);
        assert_eq!(a.mode(), Mode::Picker);
        a.update(Action::ListDown); // paper → omega-3.6
        a.update(Action::ListDown); // → omega-4.5
        let cmds = a.update(Action::ListConfirm);
        assert_eq!(a.preset.name, "omega-4.5");
        assert_eq!(a.cursor(), 4.5);
        assert_eq!(
            requests(&cmds),
            vec!["analysis"],
            "omega-4.5 differs from paper only in ω: the sweeps are kept"
        );
        assert!(a.message.as_ref().unwrap().text.contains("cursor moved"));
        a.update(Action::SavePreset);
        assert_eq!(a.input.as_ref().unwrap().text, "omega-4.5-custom");
        let cmds = a.update(Action::InputConfirm);
        assert!(
            matches!(&cmds[..], [Command::SavePreset { name, overwrite: false }] if name == "omega-4.5-custom")
        );
        a.update(Action::SavePreset);
        a.input.as_mut().unwrap().text = "paper".into();
        assert!(
            a.update(Action::InputConfirm).is_empty(),
            "built-in names are reserved"
        );
        assert!(matches!(&a.update(Action::Export)[..], [Command::Export]));
        a.update(Action::Quit);
        assert!(a.quit);
    }

    /// The atlas request among `cmds`: (its atlas, its rows).
    fn atlas_request(cmds: &[Command]) -> Option<(&rubscope::analysis::atlas::Atlas, &[usize])> {
        cmds.iter().find_map(|c| match c {
            Command::Worker(Request {
                job: Job::Atlas { atlas, rows, .. },
                ..
            }) => Some((&**atlas, rows.as_slice())),
            _ => None,
        })
    }

    fn atlas_row(atlas: &rubscope::analysis::atlas::Atlas, j: usize) -> AtlasRow {
        use rubscope::analysis::atlas::{Cell, CellClass};
        AtlasRow {
            index: j,
            y: atlas.grid.y.value_at(j),
            cells: (0..atlas.grid.x.count)
                .map(|i| Cell {
                    x: atlas.grid.x.value_at(i),
                    class: CellClass::Periodic(1 + i % 3),
                    r_range: Some((1.0, 1.01)),
                    lambda: None,
                    k: None,
                    failure: None,
                })
                .collect(),
        }
    }

    #[test]
    fn the_atlas_runs_while_shown_fitted_to_its_panel_and_its_rows_land_in_the_store() {
        let mut a = app();
        a.screen = Some((80, 24));
        assert_eq!(a.mode(), Mode::Normal);
        let cmds = a.update(Action::ToggleAtlas);
        assert_eq!(a.mode(), Mode::Atlas);
        let (atlas, rows) = atlas_request(&cmds).expect("opening the atlas starts it");
        let atlas = atlas.clone();
        // Fitted to the panel at 80×24: one cell per column, two rows per character (colour).
        let area = crate::tui::view::atlas_area(ratatui::layout::Rect::new(0, 0, 80, 24));
        let fitted = crate::tui::view::atlas::fit_panel(&atlas.grid, area, true);
        assert_eq!((atlas.grid.x.count, atlas.grid.y.count), fitted);
        assert!(fitted.0 > 30 && fitted.1 >= 8, "{fitted:?}");
        assert_eq!((atlas.grid.x.from, atlas.grid.x.to), (2.0, 6.5));
        assert_eq!(
            (
                atlas.grid.y.name.as_str(),
                atlas.grid.y.from,
                atlas.grid.y.to
            ),
            ("mu", 0.0, 0.4)
        );
        assert_eq!(rows[..2], [0, 8], "coarse to fine");
        // Its rows land in the store; a stale generation's do not.
        a.apply(update(
            &a,
            JobKind::Atlas,
            Report::AtlasRow(Box::new(atlas_row(&atlas, 8))),
        ));
        let stale = Update {
            ticket: Ticket {
                kind: JobKind::Atlas,
                generation: a.generations[JobKind::Atlas] - 1,
            },
            report: Report::AtlasRow(Box::new(atlas_row(&atlas, 0))),
        };
        a.apply(stale);
        let data = a.results.atlas.as_ref().unwrap();
        assert_eq!(data.rows_done(), 1);
        assert!(data.cell(0, 8).is_some() && data.cell(0, 0).is_none());
        // Closing stops it (idle: no CPU); reopening asks only for the missing rows.
        let cmds = a.update(Action::ToggleAtlas);
        assert_eq!(a.mode(), Mode::Normal);
        assert!(cmds.iter().any(|c| matches!(
            c,
            Command::Worker(Request {
                job: Job::Cancel(JobKind::Atlas),
                ..
            })
        )));
        let cmds = a.update(Action::ToggleAtlas);
        let (_, rows) = atlas_request(&cmds).unwrap();
        assert_eq!(rows.len(), atlas.grid.y.count - 1);
        assert!(!rows.contains(&8));
    }

    #[test]
    fn switching_the_atlas_y_or_lambda_back_shows_the_rows_computed_before() {
        let mut a = app();
        a.screen = Some((80, 24));
        let cmds = a.update(Action::ToggleAtlas);
        let mu = atlas_request(&cmds).unwrap().0.clone();
        let ny = mu.grid.y.count;
        for j in [0, 8] {
            a.apply(update(
                &a,
                JobKind::Atlas,
                Report::AtlasRow(Box::new(atlas_row(&mu, j))),
            ));
        }
        // `y`: γ, a new atlas with nothing in; one row of it arrives.
        let cmds = a.update(Action::AtlasNextY);
        let (gamma, rows) = atlas_request(&cmds).unwrap();
        let gamma = gamma.clone();
        assert_eq!((gamma.grid.y.name.as_str(), rows.len()), ("gamma", ny));
        assert_eq!(a.results.atlas.as_ref().unwrap().rows_done(), 0);
        a.apply(update(
            &a,
            JobKind::Atlas,
            Report::AtlasRow(Box::new(atlas_row(&gamma, 0))),
        ));
        // Round the other y parameters back to μ: its rows at once, only the missing asked for.
        let mut cmds = Vec::new();
        for _ in 1..rubscope::worker::atlas::Y_CHOICES.len() {
            cmds = a.update(Action::AtlasNextY);
        }
        let data = a.results.atlas.as_ref().unwrap();
        assert_eq!((data.atlas(), data.rows_done()), (&mu, 2));
        let (atlas, rows) = atlas_request(&cmds).expect("the missing rows of μ");
        assert_eq!(atlas, &mu);
        assert_eq!(rows.len(), ny - 2);
        assert!(!rows.contains(&0) && !rows.contains(&8));
        // `c` twice: λ per cell and back, the same.
        a.update(Action::AtlasLyapunov);
        assert_eq!(a.results.atlas.as_ref().unwrap().rows_done(), 0);
        let cmds = a.update(Action::AtlasLyapunov);
        assert_eq!(a.results.atlas.as_ref().unwrap().rows_done(), 2);
        assert_eq!(atlas_request(&cmds).unwrap().1.len(), ny - 2);
        // γ kept its row too.
        a.update(Action::AtlasNextY);
        assert_eq!(a.results.atlas.as_ref().unwrap().atlas(), &gamma);
        assert_eq!(a.results.atlas.as_ref().unwrap().rows_done(), 1);
        // A complete atlas switched back to: shown whole, its job done, the running one stopped.
        for _ in 1..rubscope::worker::atlas::Y_CHOICES.len() {
            a.update(Action::AtlasNextY);
        }
        for j in 0..ny {
            a.apply(update(
                &a,
                JobKind::Atlas,
                Report::AtlasRow(Box::new(atlas_row(&mu, j))),
            ));
        }
        assert!(a.results.atlas.as_ref().unwrap().complete());
        a.update(Action::AtlasNextY);
        assert!(matches!(a.jobs[JobKind::Atlas], JobState::Running { .. }));
        let mut cmds = Vec::new();
        for _ in 1..rubscope::worker::atlas::Y_CHOICES.len() {
            cmds = a.update(Action::AtlasNextY);
        }
        assert!(a.results.atlas.as_ref().unwrap().complete());
        assert!(atlas_request(&cmds).is_none(), "nothing to compute");
        assert!(cmds.iter().any(|c| matches!(
            c,
            Command::Worker(Request {
                job: Job::Cancel(JobKind::Atlas),
                ..
            })
        )));
        assert_eq!(a.jobs[JobKind::Atlas], JobState::Done);
    }

    #[test]
    fn a_resize_refits_a_shown_atlas_and_a_too_small_terminal_fits_nothing() {
        let mut a = app();
        // Opened while the terminal is below the minimum: no 1-column atlas.
        a.screen = Some((20, 8));
        a.update(Action::ToggleAtlas);
        let tiny = a.results.atlas.as_ref().unwrap().grid().clone();
        assert!(tiny.x.count > 10 && tiny.y.count > 4, "{tiny:?}");
        // Back at 80 × 24: fitted to the panel, and a new atlas job at that size.
        let cmds = a.resize(80, 24);
        let (atlas, rows) = atlas_request(&cmds).expect("a refitted atlas");
        let panel = crate::tui::view::atlas_area(ratatui::layout::Rect::new(0, 0, 80, 24));
        let fitted = crate::tui::view::atlas::fit_panel(&atlas.grid, panel, true);
        assert_eq!((atlas.grid.x.count, atlas.grid.y.count), fitted);
        assert_eq!(rows.len(), atlas.grid.y.count);
        // The same size again keeps it; a larger one refits; hidden, nothing happens.
        assert!(a.resize(80, 24).is_empty());
        let cmds = a.resize(200, 60);
        let (big, _) = atlas_request(&cmds).expect("refitted at 200 × 60");
        assert!(big.grid.x.count > atlas.grid.x.count && big.grid.y.count > atlas.grid.y.count);
        a.update(Action::ToggleAtlas);
        assert!(a.resize(120, 40).is_empty());
    }

    #[test]
    fn the_atlas_cursor_moves_in_omega_and_y_and_enter_sets_both() {
        let mut a = app();
        a.screen = Some((80, 24));
        a.update(Action::ToggleAtlas);
        let grid = a.results.atlas.as_ref().unwrap().grid().clone();
        // It opens on the cell of the current parameters (ω = 3.6, μ = 0.2).
        let (i, j) = a.atlas_view.cursor;
        assert!(
            (grid.x.value_at(i) - 3.6).abs()
                <= (grid.x.to - grid.x.from) / (grid.x.count - 1) as f64
        );
        assert!((grid.y.value_at(j) - 0.2).abs() <= 0.4 / (grid.y.count - 1) as f64);
        a.update(Action::AtlasMove(3, 0));
        a.update(Action::AtlasMove(0, -2));
        assert_eq!(a.atlas_view.cursor, (i + 3, j - 2));
        let (x, y) = (grid.x.value_at(i + 3), grid.y.value_at(j - 2));
        let cmds = a.update(Action::AtlasApply);
        assert_eq!((a.preset.model.omega, a.preset.model.mu), (x, y));
        // μ changed: new sweeps and analysis on the cell's row; the atlas keeps running.
        assert_eq!(requests(&cmds), vec!["sweep", "analysis"]);
        assert!(a.message.as_ref().unwrap().text.contains("from the atlas"));
        // Another y parameter: γ, a new atlas.
        let cmds = a.update(Action::AtlasNextY);
        let (atlas, _) = atlas_request(&cmds).expect("a new atlas over γ");
        assert_eq!(atlas.grid.y.name, "gamma");
        assert!(
            atlas.grid.y.from <= a.preset.model.gamma && a.preset.model.gamma <= atlas.grid.y.to
        );
        // λ per cell: another atlas again.
        let cmds = a.update(Action::AtlasLyapunov);
        assert!(atlas_request(&cmds).unwrap().0.lyapunov.is_some());
        // A parameter it does not vary (ζ) makes it stale: restarted, rows dropped.
        a.update(Action::ToggleAtlas);
        select(&mut a, "model.zeta");
        a.update(Action::Increase);
        assert_eq!(a.results.atlas.as_ref().unwrap().rows_done(), 0);
        assert_eq!(
            a.results.atlas.as_ref().unwrap().atlas().params.zeta,
            a.preset.model.zeta
        );
    }
}
