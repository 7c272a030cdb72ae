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
    /// Full spectrum of z = x + iy: forward whirl at positive, backward at negative frequencies.
    #[strum(serialize = "Full spectrum of z")]
    FullSpectrum,
    /// x(t), y(t), r(t) and θ̇(t) over the last periods, the contact intervals shaded.
    #[strum(serialize = "Time series")]
    Time,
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
            (Overlay::None, None) if self.session.basins.shown => Mode::Basins,
            (Overlay::None, None) if self.session.atlas.shown => Mode::Atlas,
            (Overlay::None, None) => Mode::Normal,
        }
    }

    /// The figures of the screen's analysis view (the 0-1 test has two).
    pub fn analysis_figures(&self) -> &'static [FigureName] {
        match self.view {
            AnalysisView::Phase => &[FigureName::Phase],
            AnalysisView::Spectrum => &[FigureName::Spectrum],
            AnalysisView::FullSpectrum => &[FigureName::FullSpectrum],
            AnalysisView::Time => &[FigureName::Time],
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
            Action::AtlasNextField => {
                s.atlas.next_field();
                let f = s.atlas.field;
                s.say(
                    format!(
                        "the atlas shows the {} of every cell (f: the next field)",
                        f.words()
                    ),
                    false,
                );
                Vec::new()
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

    /// `m`: show the basins of attraction at the cursor's ω in the diagram's place (the atlas
    /// closes: one map at a time), or go back to the diagram.
    fn toggle_basins(&mut self) -> Vec<Command> {
        let shown = !self.session.basins.shown;
        let mut requests = Vec::new();
        if shown && self.session.atlas.shown {
            self.session.atlas.shown = false;
            requests.extend(self.session.sync_atlas());
        }
        requests.extend(self.session.show_basins(shown));
        send(requests)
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
            Action::ToggleCascade => {
                let shown = !self.session.cascade_shown;
                send(self.session.show_cascade(shown))
            }
            Action::AtlasMove(..)
            | Action::AtlasApply
            | Action::AtlasNextY
            | Action::AtlasNextField
            | Action::AtlasLyapunov => self.atlas_action(action),
            Action::ToggleBasins => self.toggle_basins(),
            Action::BasinsFractions => send(self.session.start_fractions()),
            Action::BasinsMove(dx, dy) => {
                self.session.basins.move_cursor(dx.into(), dy.into());
                Vec::new()
            }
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
#[path = "app_tests.rs"]
mod tests;
