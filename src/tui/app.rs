//! The explorer's screen state around its [`Session`] and its only mutation, [`App::update`]
//! (actions from keys) and [`App::apply`] (results from the worker, handed to the session).
//! Both return [`Command`]s for the runtime to carry out (worker requests, file writes), so the
//! state logic is testable without a terminal or threads. What is computed, and which jobs
//! that needs, is the session's; the app holds the selection, the editor, the overlays, the
//! view and the theme.

use rubscope::analysis::atlas::Atlas;
use rubscope::preset::Preset;
use rubscope::session::atlas::AtlasCursor;
use rubscope::session::figures::FigureName;
pub use rubscope::session::params::{OMEGA, PARAMS};
pub use rubscope::session::{JobState, Message, PerJob, Session, ShownBranches};
use rubscope::worker::{Request, Update};

use super::keys::{Action, Mode};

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

/// The explorer's state: the session (parameters, jobs, results) and what only a screen needs.
#[derive(Clone, Debug)]
pub struct App {
    /// The parameters, the jobs and what has been computed: the same engine `render` and
    /// `figure` drive headless.
    pub session: Session,
    /// Index into [`PARAMS`].
    pub selected: usize,
    pub input: Option<Input>,
    pub view: AnalysisView,
    pub overlay: Overlay,
    /// Which branches the bifurcation diagram draws.
    pub shown: ShownBranches,
    pub theme: Theme,
    pub quit: bool,
    /// The cursor on the atlas's cells.
    pub atlas_cursor: AtlasCursor,
    /// The atlas the cursor was last placed on: a new atlas puts it on the cell of the
    /// current parameters.
    atlas_placed: Option<Atlas>,
    /// The terminal's size (columns, rows), when known: the atlas is fitted to its panel.
    pub screen: Option<(u16, u16)>,
    /// The folder exports (`e`) and figures (`E`) go into (`--export-dir`, else the current
    /// folder).
    pub export_dir: std::path::PathBuf,
}

/// The worker requests as commands for the runtime.
fn send(requests: Vec<Request>) -> Vec<Command> {
    requests.into_iter().map(Command::Worker).collect()
}

impl App {
    /// A new explorer on `preset`. Call [`App::start`] for the initial jobs.
    pub fn new(preset: Preset, theme: Theme) -> Self {
        App {
            session: Session::new(preset),
            selected: OMEGA,
            input: None,
            view: AnalysisView::Phase,
            overlay: Overlay::None,
            shown: ShownBranches::Both,
            theme,
            quit: false,
            atlas_cursor: AtlasCursor::default(),
            atlas_placed: None,
            screen: None,
            export_dir: std::path::PathBuf::from("."),
        }
    }

    /// The jobs for a fresh start.
    pub fn start(&mut self) -> Vec<Command> {
        send(self.session.start())
    }

    /// Which key table is active.
    pub fn mode(&self) -> Mode {
        match (&self.overlay, &self.input) {
            (Overlay::Help, _) => Mode::Help,
            (Overlay::Picker { .. }, _) => Mode::Picker,
            (Overlay::None, Some(_)) => Mode::Editing,
            (Overlay::None, None) if self.session.atlas.shown => Mode::Atlas,
            (Overlay::None, None) => Mode::Normal,
        }
    }

    /// The figures of the screen's analysis view (the 0-1 test has two).
    pub fn analysis_figures(&self) -> &'static [FigureName] {
        match self.view {
            AnalysisView::Phase => &[FigureName::Phase],
            AnalysisView::Spectrum => &[FigureName::Spectrum],
            AnalysisView::ZeroOne => &[FigureName::Pq, FigureName::Msd],
            AnalysisView::Orbit => &[FigureName::OrbitXy],
            AnalysisView::Floquet => &[FigureName::Floquet],
        }
    }

    /// A new atlas in the session (other parameters, y, λ or size) puts the cursor on the cell
    /// of the current parameters.
    fn place_atlas_cursor(&mut self) {
        let Some(data) = &self.session.results.atlas else {
            return;
        };
        if self.atlas_placed.as_ref() != Some(data.atlas()) {
            self.atlas_cursor.place(data.grid(), &self.session.preset);
            self.atlas_placed = Some(data.atlas().clone());
        }
    }

    /// `a`: show the atlas (fitted to its panel on the terminal, when its size is known) or go
    /// back to the bifurcation diagram.
    fn toggle_atlas(&mut self) -> Vec<Command> {
        if self.session.atlas.shown {
            self.session.atlas.shown = false;
            return send(self.session.sync_atlas());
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
        let Some(panel) = self.atlas_panel().filter(|_| self.session.atlas.shown) else {
            return Vec::new();
        };
        let s = &self.session;
        let grid = s.atlas.wanted(&s.preset, s.follow).grid;
        if super::view::atlas::fit_panel(&grid, panel, self.theme.color) == s.atlas.size {
            return Vec::new();
        }
        self.show_atlas(Some(panel))
    }

    /// Show the atlas in a panel of `area` (its grid fitted to it; `None` keeps the last size),
    /// its cursor on the cell of the current parameters, and start or resume it.
    pub fn show_atlas(&mut self, area: Option<ratatui::layout::Rect>) -> Vec<Command> {
        let s = &mut self.session;
        s.atlas.shown = true;
        if let Some(area) = area {
            let grid = s.atlas.wanted(&s.preset, s.follow).grid;
            s.atlas.size = super::view::atlas::fit_panel(&grid, area, self.theme.color);
        }
        if let Some(data) = &s.results.atlas {
            self.atlas_cursor.place(data.grid(), &s.preset);
        }
        let cmds = send(self.session.sync_atlas());
        self.place_atlas_cursor();
        cmds
    }

    /// The atlas action `action` (the atlas is shown).
    fn atlas_action(&mut self, action: Action) -> Vec<Command> {
        let Some(grid) = self
            .session
            .results
            .atlas
            .as_ref()
            .map(|d| d.grid().clone())
        else {
            return Vec::new();
        };
        let s = &mut self.session;
        match action {
            Action::AtlasMove(dx, dy) => {
                self.atlas_cursor.move_by(&grid, dx.into(), dy.into());
                Vec::new()
            }
            Action::AtlasApply => match self.atlas_cursor.apply(&grid, &s.preset) {
                Ok(p) => {
                    let (x, y) = self.atlas_cursor.at(&grid);
                    let sym = super::view::atlas::symbol(&grid.y.name);
                    let cmds = send(s.set_preset(p));
                    s.say(
                        format!(
                            "ω = {x:.3}, {sym} = {y:.3} from the atlas: the diagram (a) and the analysis follow"
                        ),
                        false,
                    );
                    cmds
                }
                Err(e) => {
                    s.say(e, true);
                    Vec::new()
                }
            },
            Action::AtlasNextY => {
                s.atlas.next_y();
                send(s.sync_atlas())
            }
            Action::AtlasLyapunov => {
                s.atlas.lyapunov = !s.atlas.lyapunov;
                let text = if s.atlas.lyapunov {
                    "atlas with λ in every cell: chaotic and quasi-periodic told apart (some 15× slower)"
                } else {
                    "atlas without λ: periods only, the rest aperiodic"
                };
                s.say(text, false);
                send(s.sync_atlas())
            }
            _ => Vec::new(),
        }
    }

    fn step_param(&mut self, n: i32) -> Vec<Command> {
        let spec = PARAMS[self.selected];
        if self.selected == OMEGA {
            return send(self.session.move_cursor(n as i64));
        }
        let v = spec.stepped(spec.get(&self.session.preset), n);
        match spec.set(&self.session.preset, v) {
            Ok(p) => send(self.session.set_preset(p)),
            Err(e) => {
                self.session.say(e, true);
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
            self.session.say(why, true);
        }
    }

    /// Handle one user action.
    pub fn update(&mut self, action: Action) -> Vec<Command> {
        if !matches!(action, Action::InputChar(_) | Action::InputBackspace) {
            self.session.message = None;
        }
        let cmds = self.act(action);
        self.place_atlas_cursor();
        cmds
    }

    fn act(&mut self, action: Action) -> Vec<Command> {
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
            Action::StartEdit
            | Action::InputChar(_)
            | Action::InputBackspace
            | Action::InputCancel
            | Action::InputConfirm => self.edit(action),
            Action::CursorLeft => send(self.session.move_cursor(-1)),
            Action::CursorRight => send(self.session.move_cursor(1)),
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
                self.session.say(text, false);
                Vec::new()
            }
            Action::ToggleBranch => send(self.session.toggle_follow()),
            Action::OpenPresets
            | Action::ListUp
            | Action::ListDown
            | Action::ListConfirm
            | Action::SavePreset => self.presets(action),
            Action::Export => vec![Command::Export],
            Action::NextBifurcation => send(self.session.jump_to_bifurcation(true)),
            Action::PrevBifurcation => send(self.session.jump_to_bifurcation(false)),
            Action::ExportFigures => vec![Command::ExportFigures],
            Action::ToggleAtlas => self.toggle_atlas(),
            Action::AtlasMove(..)
            | Action::AtlasApply
            | Action::AtlasNextY
            | Action::AtlasLyapunov => self.atlas_action(action),
            Action::ZoomIn => send(self.session.zoom_in()),
            Action::ZoomOut => send(self.session.zoom_out()),
            Action::Recompute => send(self.session.recompute()),
        }
    }

    /// The value editor's actions.
    fn edit(&mut self, action: Action) -> Vec<Command> {
        match action {
            Action::StartEdit => {
                let spec = PARAMS[self.selected];
                self.input = Some(Input::prefilled(
                    InputTarget::Param(self.selected),
                    spec.format(spec.get(&self.session.preset)),
                ));
                Vec::new()
            }
            Action::InputChar(c) => {
                if let Some(input) = &mut self.input
                    && !input.push(c)
                {
                    self.session
                        .say(format!("a value is at most {MAX_INPUT} characters"), true);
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
            _ => Vec::new(),
        }
    }

    /// The preset picker's and the save's actions.
    fn presets(&mut self, action: Action) -> Vec<Command> {
        match action {
            Action::OpenPresets => {
                let entries = picker_entries();
                // Open on the preset the parameters came from, not on the first one.
                let selected = entries
                    .iter()
                    .position(|e| e.name == self.session.baseline.name)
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
                        self.session.say(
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
                let name = &self.session.preset.name;
                let base = if name.is_empty() || is_builtin(name) {
                    format!("{name}-custom")
                } else {
                    name.clone()
                };
                self.input = Some(Input::prefilled(InputTarget::PresetName, base));
                Vec::new()
            }
            _ => Vec::new(),
        }
    }

    /// Replace everything with a preset ([`Session::load_preset`]).
    pub fn load_preset(&mut self, preset: Preset) -> Vec<Command> {
        let cmds = send(self.session.load_preset(preset));
        self.place_atlas_cursor();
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
                    self.session
                        .say("a preset name is letters, digits, - _ and . only", true);
                    return Vec::new();
                }
                if is_builtin(&name) {
                    self.session.say(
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
                    self.session.say(
                        format!("{}: `{}` is not a number", spec.label, input.text),
                        true,
                    );
                    return Vec::new();
                };
                match spec.set(&self.session.preset, v) {
                    Ok(p) => send(self.session.set_preset(p)),
                    Err(e) => {
                        self.session.say(e, true);
                        Vec::new()
                    }
                }
            }
        }
    }

    /// Handle one result from the worker ([`Session::apply`]).
    pub fn apply(&mut self, update: Update) -> Vec<Command> {
        let cmds = send(self.session.apply(update));
        self.place_atlas_cursor();
        cmds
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
    use rubscope::analysis::poincare::{Periodicity, PoincareSection, SectionShape};
    use rubscope::analysis::sweep::{Direction, SweepStep};
    use rubscope::session::motion;
    use rubscope::worker::{FloquetAtPoint, Job, JobKind, OrbitData, Report, Ticket};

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
                generation: a.session.generations[kind],
            },
            report,
        }
    }

    fn step(a: &App, direction: Direction, index: usize) -> Update {
        let omega = a.session.results.level().grid.omega_at(index);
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
        let old = a.session.generations;
        let stale = step(&a, Direction::Up, 0);
        select(&mut a, "model.mu");
        let cmds = a.update(Action::Increase);
        assert!((a.session.preset.model.mu - 0.21).abs() < 1e-12);
        assert_eq!(requests(&cmds), vec!["sweep", "analysis"]);
        assert!(
            a.session.generations[JobKind::Sweep] > old[JobKind::Sweep]
                && a.session.generations[JobKind::Analysis] > old[JobKind::Analysis]
        );
        a.apply(stale);
        assert_eq!(
            a.session.results.level().branches[Direction::Up].done,
            0,
            "a cancelled generation's step is dropped"
        );
        a.apply(step(&a, Direction::Up, 0));
        assert_eq!(a.session.results.level().branches[Direction::Up].done, 1);
        // Ten steps at once, and back.
        select(&mut a, "model.zeta");
        a.update(Action::DecreaseMore);
        assert!((a.session.preset.model.zeta - 0.5).abs() < 1e-12);
        a.update(Action::IncreaseMore);
        assert!((a.session.preset.model.zeta - 0.6).abs() < 1e-12);
    }

    #[test]
    fn the_cursor_moves_on_the_grid_without_restarting_the_sweep() {
        let mut a = app();
        let sweep_gen = a.session.generations[JobKind::Sweep];
        let cmds = a.update(Action::CursorRight);
        assert!((a.session.cursor() - 3.61).abs() < 1e-9);
        assert_eq!(requests(&cmds), vec!["analysis"]);
        a.update(Action::CursorLeft);
        a.update(Action::CursorLeft);
        assert!((a.session.cursor() - 3.59).abs() < 1e-9);
        // ω selected: ←/→ move the cursor too.
        a.selected = OMEGA;
        a.update(Action::IncreaseMore);
        assert!((a.session.cursor() - 3.69).abs() < 1e-9);
        assert_eq!(a.session.generations[JobKind::Sweep], sweep_gen);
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
        assert!(
            (a.session.cursor() - 4.5).abs() < 1e-9,
            "cursor at {}",
            a.session.cursor()
        );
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
        assert_eq!(a.session.preset.model.gamma, 0.6);
        assert_eq!(requests(&cmds), vec!["sweep", "analysis"]);
        assert_eq!(a.mode(), Mode::Normal);
        // Not a number; out of range; cancelled.
        for text in ["abc", "-1"] {
            a.update(Action::StartEdit);
            a.input.as_mut().unwrap().text = text.into();
            assert!(a.update(Action::InputConfirm).is_empty());
            assert!(a.session.message.as_ref().unwrap().error, "{text}");
            assert_eq!(a.session.preset.model.gamma, 0.6);
        }
        a.update(Action::StartEdit);
        a.update(Action::InputChar('9'));
        a.update(Action::InputCancel);
        assert_eq!(a.session.preset.model.gamma, 0.6);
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
        assert!((a.session.preset.integrator.rtol / 1e-9 - 1.0).abs() < 1e-9);
        assert_eq!(
            a.session.preset.integrator.atol,
            a.session.preset.integrator.rtol
        );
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
        assert_eq!(a.session.results.depth() + 1, 2);
        let (lo, hi) = a.session.results.level().range();
        assert!((hi - lo - 4.5 / 4.0).abs() < 1e-9 && lo <= 3.6 && 3.6 <= hi);
        let seeded = cmds.iter().any(|c| {
            matches!(c, Command::Worker(Request { job: Job::Sweep { starts: Some(_), preset, .. }, .. })
                if (preset.sweep.from - lo).abs() < 1e-12)
        });
        assert!(seeded, "the fine sweep starts from the outer branch states");
        a.update(Action::ZoomOut);
        assert_eq!(a.session.results.depth() + 1, 1);
        assert_eq!(
            a.session.results.level().branches[Direction::Up].done,
            451,
            "the outer level was kept"
        );
        a.update(Action::ZoomOut);
        assert!(a.session.message.as_ref().unwrap().error);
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
        assert_eq!(points.len(), rubscope::session::store::K_POINTS);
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
            a.session.results.level().k_omega[pos].as_ref().map(|p| p.k),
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
            a.session.results.level().k_omega[0].as_ref().map(|p| p.k),
            Some(0.0)
        );
        let up = k_point(&a, 0.5);
        a.update(Action::ToggleBranch);
        a.apply(up);
        assert_eq!(
            a.session.results.level().k_omega[0],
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
        assert!(a.session.message.is_none());
        a.update(Action::InputChar('1'));
        assert_eq!(a.input.as_ref().map(|i| i.text.len()), Some(MAX_INPUT));
        assert!(
            a.session
                .message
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
        assert!(b.session.message.as_ref().is_some_and(|m| m.error));
        b.paste(&"0".repeat(MAX_INPUT - 4));
        assert_eq!(b.input.as_ref().map(|i| i.text.len()), Some(MAX_INPUT));
        // Not editing: a paste does nothing.
        let mut c = app();
        let before = c.session.preset.clone();
        c.paste("q");
        assert!(!c.quit && c.session.preset == before && c.input.is_none());
    }

    #[test]
    fn zooming_out_reuses_the_outer_k_omega_curve() {
        let mut a = app();
        for i in 0..451 {
            a.apply(step(&a, Direction::Up, i));
            a.apply(step(&a, Direction::Down, i));
        }
        let n = a.session.results.level().k_omega.len();
        for pos in 0..n {
            let omega = a
                .session
                .results
                .level()
                .grid
                .omega_at(a.session.results.level().k_grid()[pos]);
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
        assert_eq!(a.session.jobs[JobKind::KOmega], JobState::Done);
        assert!(
            a.session
                .results
                .level()
                .k_omega
                .iter()
                .all(Option::is_some)
        );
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
        assert_eq!(entries[*selected].name, b.session.baseline.name);
        // μ and ω changed together: the saved preset has both, and its description says both.
        let mut p = a.session.preset.clone();
        p.model.mu = 0.3;
        p.model.omega = 4.5;
        a.session.set_preset(p);
        let saved = a.session.preset_to_save("mine");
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
        assert!(!a.session.results.analysis.from_branch);
        let i = a.session.results.level().nearest_index(a.session.cursor());
        assert!(requests(&a.apply(step(&a, Direction::Up, i - 1))).is_empty());
        let cmds = a.apply(step(&a, Direction::Up, i));
        assert_eq!(requests(&cmds), vec!["analysis"]);
        assert!(a.session.results.analysis.from_branch);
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
                settings, start, ..
            },
            ..
        })) = cmds.iter().find(is_orbits)
        else {
            panic!("expected an orbit family request, got {cmds:?}");
        };
        assert_eq!((settings.from, settings.to), (2.0, 6.5));
        assert_eq!(
            *start,
            [0.6, -0.5, 0.0, 0.0],
            "the up sweep's settled state at ω = 2"
        );
        assert!(matches!(
            a.session.jobs[JobKind::Orbits],
            JobState::Running { .. }
        ));
        // The result lands in the level; after a parameter change a late one is dropped.
        let family = crate::tui::view::orbits::first_doubling_family().clone();
        a.apply(update(
            &a,
            JobKind::Orbits,
            Report::Orbits(Box::new(family.clone())),
        ));
        assert!(a.session.results.level().family.as_ref().is_some());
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
            a.session.results.level().family.as_ref().is_none(),
            "a cancelled family never lands"
        );
    }

    #[test]
    fn n_and_shift_n_jump_to_the_located_bifurcations() {
        let mut a = app();
        assert!(a.update(Action::NextBifurcation).is_empty());
        assert!(
            a.session
                .message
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
        a.session.results.root.family = Some(family);
        // From ω = 3.6 the next point is the doubling, at its located ω (off the grid).
        let cmds = a.update(Action::NextBifurcation);
        assert_eq!(requests(&cmds), vec!["analysis"]);
        assert_eq!(a.session.cursor(), pd);
        assert!(
            a.session
                .message
                .as_ref()
                .unwrap()
                .text
                .contains("period-doubling (PD)")
        );
        let o = a.session.orbit_at_cursor().unwrap();
        let p = o.point;
        assert!(!o.solved && o.period == 1 && (p.param - pd).abs() < 0.05 && p.mu_max > 0.9);
        // Past it nothing to the right (within the family's range), back to it from the right.
        a.update(Action::CursorRight);
        a.update(Action::CursorRight);
        a.update(Action::NextBifurcation);
        assert!(a.session.message.as_ref().unwrap().error);
        a.update(Action::PrevBifurcation);
        assert_eq!(a.session.cursor(), pd);
    }

    #[test]
    fn the_orbit_at_the_cursor_is_the_one_solved_there_once_the_analysis_has_it() {
        let mut a = app();
        a.session.results.root.family =
            Some(crate::tui::view::orbits::first_doubling_family().clone());
        // A cursor inside the family's range, analysed there.
        a.session.preset.model.omega = 4.55;
        a.session.results.analysis.omega = 4.55;
        let continued = a
            .session
            .orbit_at_cursor()
            .expect("the family spans the cursor");
        assert!(!continued.solved);
        let mut solved = continued.point.clone();
        solved.param = a.session.cursor();
        solved.mu_max = 0.25;
        let floquet = |f: FloquetAtPoint| Report::Floquet(Box::new(f));
        let orbit = FloquetAtPoint::Orbit {
            period: 1,
            point: solved.clone(),
        };
        a.apply(update(&a, JobKind::Analysis, floquet(orbit.clone())));
        let o = a.session.orbit_at_cursor().unwrap();
        assert!(o.solved && o.period == 1 && *o.point == solved);
        // Not periodic at the cursor: the nearest continued orbit again.
        a.apply(update(
            &a,
            JobKind::Analysis,
            floquet(FloquetAtPoint::NotPeriodic),
        ));
        assert!(!a.session.orbit_at_cursor().unwrap().solved);
        // A solve for another ω (the analysis of a cursor since moved) is not the cursor's.
        a.session.results.analysis.floquet = Some(orbit);
        a.session.results.analysis.omega = a.session.cursor() + 0.1;
        assert!(!a.session.orbit_at_cursor().unwrap().solved);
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
        a.session.results.analysis.orbit = Some(OrbitData {
            omega: 3.6,
            phase: vec![],
            poincare: vec![],
            poincare_xy: vec![],
            xy: vec![],
            trajectory: vec![],
            periodicity: np,
        });
        a.session.results.analysis.lambda = Some(0.5);
        assert_eq!(a.session.motion_at_cursor().as_deref(), Some("chaotic"));
    }

    #[test]
    fn at_a_located_period_doubling_the_motion_says_so() {
        let mut a = app();
        a.session.results.root.family =
            Some(crate::tui::view::orbits::first_doubling_family().clone());
        a.update(Action::NextBifurcation);
        // The section there converges slowly (multiplier ≈ −1) and λ ≈ 0.
        let poincare: Vec<(f64, f64)> = (0..200)
            .map(|n| (1.02 + 0.01 * (-0.995f64).powi(n), -0.3))
            .collect();
        a.session.results.analysis.orbit = Some(OrbitData {
            omega: a.session.cursor(),
            phase: vec![],
            poincare,
            poincare_xy: vec![],
            xy: vec![],
            trajectory: vec![],
            periodicity: Periodicity::NotPeriodic,
        });
        a.session.results.analysis.lambda = Some(-0.001);
        assert_eq!(
            a.session.motion_at_cursor().as_deref(),
            Some("at a period doubling (period-1)")
        );
        // Away from it, the section's own evidence.
        a.session.preset.model.omega += 0.01;
        assert_eq!(
            a.session.motion_at_cursor().as_deref(),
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
        assert!(matches!(
            a.session.jobs[JobKind::Sweep],
            JobState::Failed(_)
        ));
        assert!(
            a.session
                .message
                .as_ref()
                .unwrap()
                .text
                .contains("diverged")
        );
    }

    #[test]
    fn a_preset_with_other_parameters_restarts_the_sweeps() {
        let mut a = app();
        let mut other = Preset::builtin("omega-5.5").unwrap();
        other.model.mu = 0.3;
        let cmds = a.load_preset(other);
        assert_eq!(requests(&cmds), vec!["sweep", "analysis"]);
        assert!(
            !a.session.modified(),
            "a freshly loaded preset is not modified"
        );
    }

    #[test]
    fn changed_parameters_are_listed_marked_and_described_on_save() {
        let mut a = app();
        assert!(!a.session.modified() && a.session.changes().is_empty());
        a.update(Action::CursorRight);
        assert!(!a.session.modified(), "moving the cursor is not a change");
        select(&mut a, "model.mu");
        a.update(Action::Increase);
        assert!(a.session.modified());
        assert_eq!(a.session.changes(), vec!["μ 0.200 → 0.210".to_string()]);
        let saved = a.session.preset_to_save("mine");
        assert_eq!(saved.name, "mine");
        assert!(
            // The cursor's move is saved too (it is the preset's ω), so it is named.
            saved
                .description
                .contains("paper with ω 3.600 → 3.610, μ 0.200 → 0.210"),
            "{}",
            saved.description
        );
        a.session.saved_as("mine");
        assert!(!a.session.modified() && a.session.preset.name == "mine");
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
        a.session.jobs = PerJob(std::array::from_fn(|_| JobState::Done));
        a.session.jobs[JobKind::Atlas] = JobState::Idle; // never opened
        assert!(a.update(Action::Recompute).is_empty());
        assert!(
            a.session
                .message
                .as_ref()
                .unwrap()
                .text
                .contains("nothing changed")
        );
        a.session.jobs[JobKind::KOmega] = JobState::Failed("diverged".into());
        a.session.jobs[JobKind::Orbits] = JobState::Done;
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
        assert_eq!(a.session.preset.name, "omega-4.5");
        assert_eq!(a.session.cursor(), 4.5);
        assert_eq!(
            requests(&cmds),
            vec!["analysis"],
            "omega-4.5 differs from paper only in ω: the sweeps are kept"
        );
        assert!(
            a.session
                .message
                .as_ref()
                .unwrap()
                .text
                .contains("cursor moved")
        );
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
                generation: a.session.generations[JobKind::Atlas] - 1,
            },
            report: Report::AtlasRow(Box::new(atlas_row(&atlas, 0))),
        };
        a.apply(stale);
        let data = a.session.results.atlas.as_ref().unwrap();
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
        assert_eq!(a.session.results.atlas.as_ref().unwrap().rows_done(), 0);
        a.apply(update(
            &a,
            JobKind::Atlas,
            Report::AtlasRow(Box::new(atlas_row(&gamma, 0))),
        ));
        // Round the other y parameters back to μ: its rows at once, only the missing asked for.
        let mut cmds = Vec::new();
        for _ in 1..rubscope::session::atlas::Y_CHOICES.len() {
            cmds = a.update(Action::AtlasNextY);
        }
        let data = a.session.results.atlas.as_ref().unwrap();
        assert_eq!((data.atlas(), data.rows_done()), (&mu, 2));
        let (atlas, rows) = atlas_request(&cmds).expect("the missing rows of μ");
        assert_eq!(atlas, &mu);
        assert_eq!(rows.len(), ny - 2);
        assert!(!rows.contains(&0) && !rows.contains(&8));
        // `c` twice: λ per cell and back, the same.
        a.update(Action::AtlasLyapunov);
        assert_eq!(a.session.results.atlas.as_ref().unwrap().rows_done(), 0);
        let cmds = a.update(Action::AtlasLyapunov);
        assert_eq!(a.session.results.atlas.as_ref().unwrap().rows_done(), 2);
        assert_eq!(atlas_request(&cmds).unwrap().1.len(), ny - 2);
        // γ kept its row too.
        a.update(Action::AtlasNextY);
        assert_eq!(a.session.results.atlas.as_ref().unwrap().atlas(), &gamma);
        assert_eq!(a.session.results.atlas.as_ref().unwrap().rows_done(), 1);
        // A complete atlas switched back to: shown whole, its job done, the running one stopped.
        for _ in 1..rubscope::session::atlas::Y_CHOICES.len() {
            a.update(Action::AtlasNextY);
        }
        for j in 0..ny {
            a.apply(update(
                &a,
                JobKind::Atlas,
                Report::AtlasRow(Box::new(atlas_row(&mu, j))),
            ));
        }
        assert!(a.session.results.atlas.as_ref().unwrap().complete());
        a.update(Action::AtlasNextY);
        assert!(matches!(
            a.session.jobs[JobKind::Atlas],
            JobState::Running { .. }
        ));
        let mut cmds = Vec::new();
        for _ in 1..rubscope::session::atlas::Y_CHOICES.len() {
            cmds = a.update(Action::AtlasNextY);
        }
        assert!(a.session.results.atlas.as_ref().unwrap().complete());
        assert!(atlas_request(&cmds).is_none(), "nothing to compute");
        assert!(cmds.iter().any(|c| matches!(
            c,
            Command::Worker(Request {
                job: Job::Cancel(JobKind::Atlas),
                ..
            })
        )));
        assert_eq!(a.session.jobs[JobKind::Atlas], JobState::Done);
    }

    #[test]
    fn a_resize_refits_a_shown_atlas_and_a_too_small_terminal_fits_nothing() {
        let mut a = app();
        // Opened while the terminal is below the minimum: no 1-column atlas.
        a.screen = Some((20, 8));
        a.update(Action::ToggleAtlas);
        let tiny = a.session.results.atlas.as_ref().unwrap().grid().clone();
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
        let grid = a.session.results.atlas.as_ref().unwrap().grid().clone();
        // It opens on the cell of the current parameters (ω = 3.6, μ = 0.2).
        let (i, j) = a.atlas_cursor.cell;
        assert!(
            (grid.x.value_at(i) - 3.6).abs()
                <= (grid.x.to - grid.x.from) / (grid.x.count - 1) as f64
        );
        assert!((grid.y.value_at(j) - 0.2).abs() <= 0.4 / (grid.y.count - 1) as f64);
        a.update(Action::AtlasMove(3, 0));
        a.update(Action::AtlasMove(0, -2));
        assert_eq!(a.atlas_cursor.cell, (i + 3, j - 2));
        let (x, y) = (grid.x.value_at(i + 3), grid.y.value_at(j - 2));
        let cmds = a.update(Action::AtlasApply);
        assert_eq!(
            (a.session.preset.model.omega, a.session.preset.model.mu),
            (x, y)
        );
        // μ changed: new sweeps and analysis on the cell's row; the atlas keeps running.
        assert_eq!(requests(&cmds), vec!["sweep", "analysis"]);
        assert!(
            a.session
                .message
                .as_ref()
                .unwrap()
                .text
                .contains("from the atlas")
        );
        // Another y parameter: γ, a new atlas.
        let cmds = a.update(Action::AtlasNextY);
        let (atlas, _) = atlas_request(&cmds).expect("a new atlas over γ");
        assert_eq!(atlas.grid.y.name, "gamma");
        assert!(
            atlas.grid.y.from <= a.session.preset.model.gamma
                && a.session.preset.model.gamma <= atlas.grid.y.to
        );
        // λ per cell: another atlas again.
        let cmds = a.update(Action::AtlasLyapunov);
        assert!(atlas_request(&cmds).unwrap().0.lyapunov.is_some());
        // A parameter it does not vary (ζ) makes it stale: restarted, rows dropped.
        a.update(Action::ToggleAtlas);
        select(&mut a, "model.zeta");
        a.update(Action::Increase);
        assert_eq!(a.session.results.atlas.as_ref().unwrap().rows_done(), 0);
        assert_eq!(
            a.session
                .results
                .atlas
                .as_ref()
                .unwrap()
                .atlas()
                .params
                .zeta,
            a.session.preset.model.zeta
        );
    }
}
