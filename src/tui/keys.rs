//! The key table: every binding is data (keys, action, help text). Input handling, the help
//! overlay and the footer hint all read this one table, so they cannot drift apart.

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

/// Everything the user can ask for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    Quit,
    ToggleHelp,
    SelectPrev,
    SelectNext,
    Decrease,
    Increase,
    DecreaseMore,
    IncreaseMore,
    StartEdit,
    CursorLeft,
    CursorRight,
    NextView,
    PrevView,
    OpenPresets,
    SavePreset,
    Export,
    ExportFigures,
    ZoomIn,
    ZoomOut,
    Recompute,
    ToggleBranch,
    CycleShownBranches,
    NextBifurcation,
    PrevBifurcation,
    /// Show the chaos atlas instead of the bifurcation diagram, or back.
    ToggleAtlas,
    /// Show the full-spectrum cascade instead of the bifurcation diagram, or back.
    ToggleCascade,
    /// Move the atlas cursor by (columns in ω, rows in y; up is +).
    AtlasMove(i8, i8),
    /// Set ω and the y parameter to the cell under the atlas cursor.
    AtlasApply,
    /// The next y parameter of the atlas.
    AtlasNextY,
    /// λ in every atlas cell, or not.
    AtlasLyapunov,
    /// The next field of the atlas map (class, regime, whirl, contact fraction, penetration).
    AtlasNextField,
    /// Show the basins of attraction at the cursor's ω instead of the diagram, or back.
    ToggleBasins,
    /// Move the basins' start cursor by (cells in x, cells in y; up is +).
    BasinsMove(i8, i8),
    /// The basin fractions across the sweep's ω (few samples), to mark where attractors coexist.
    BasinsFractions,
    // Text entry (exact value).
    InputChar(char),
    InputBackspace,
    InputConfirm,
    InputCancel,
    // Lists (preset picker) and overlays.
    ListUp,
    ListDown,
    ListConfirm,
    Close,
}

/// Which table is active.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Normal,
    /// The atlas is shown: the arrows move its cursor.
    Atlas,
    /// The basins are shown: the arrows move the start cursor.
    Basins,
    Editing,
    Picker,
    Help,
}

/// A key as written in the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Key {
    pub code: KeyCode,
    pub shift: bool,
    pub ctrl: bool,
}

const fn k(code: KeyCode) -> Key {
    Key {
        code,
        shift: false,
        ctrl: false,
    }
}
const fn c(ch: char) -> Key {
    k(KeyCode::Char(ch))
}
const fn shift(code: KeyCode) -> Key {
    Key {
        code,
        shift: true,
        ctrl: false,
    }
}
const fn ctrl(ch: char) -> Key {
    Key {
        code: KeyCode::Char(ch),
        shift: false,
        ctrl: true,
    }
}

/// One row of the key table.
#[derive(Clone, Copy, Debug)]
pub struct Binding {
    pub keys: &'static [Key],
    /// How the keys are shown, e.g. "↑ k".
    pub label: &'static str,
    pub action: Action,
    /// What it does (help overlay).
    pub help: &'static str,
    /// Short form for the footer, if it appears there.
    pub hint: Option<&'static str>,
}

const fn b(
    keys: &'static [Key],
    label: &'static str,
    action: Action,
    help: &'static str,
    hint: Option<&'static str>,
) -> Binding {
    Binding {
        keys,
        label,
        action,
        help,
        hint,
    }
}

/// Keys of the main screen.
pub const NORMAL: &[Binding] = &[
    b(
        &[k(KeyCode::Up), c('k')],
        "↑ k",
        Action::SelectPrev,
        "select the previous parameter",
        Some("select"),
    ),
    b(
        &[k(KeyCode::Down), c('j')],
        "↓ j",
        Action::SelectNext,
        "select the next parameter",
        None,
    ),
    b(
        &[k(KeyCode::Left), c('h')],
        "← h",
        Action::Decrease,
        "decrease by one step",
        Some("change"),
    ),
    b(
        &[k(KeyCode::Right), c('l')],
        "→ l",
        Action::Increase,
        "increase by one step",
        None,
    ),
    b(
        &[shift(KeyCode::Left), c('H')],
        "⇧← H",
        Action::DecreaseMore,
        "decrease by ten steps",
        None,
    ),
    b(
        &[shift(KeyCode::Right), c('L')],
        "⇧→ L",
        Action::IncreaseMore,
        "increase by ten steps",
        None,
    ),
    b(
        &[k(KeyCode::Enter)],
        "Enter",
        Action::StartEdit,
        "type an exact value",
        Some("edit"),
    ),
    b(
        &[c('['), c(',')],
        "[ ,",
        Action::CursorLeft,
        "move the ω cursor left",
        Some("ω cursor"),
    ),
    b(
        &[c(']'), c('.')],
        "] .",
        Action::CursorRight,
        "move the ω cursor right",
        None,
    ),
    b(
        &[k(KeyCode::Tab)],
        "Tab",
        Action::NextView,
        "next analysis view (7 in all)",
        Some("view"),
    ),
    b(
        &[k(KeyCode::BackTab)],
        "⇧Tab",
        Action::PrevView,
        "previous analysis view",
        None,
    ),
    b(
        &[c('z')],
        "z",
        Action::ZoomIn,
        "zoom into ω around the cursor",
        Some("zoom"),
    ),
    b(
        &[c('Z'), k(KeyCode::Backspace)],
        "Z ⌫",
        Action::ZoomOut,
        "zoom back out (one level)",
        None,
    ),
    b(
        &[c('n')],
        "n",
        Action::NextBifurcation,
        "cursor to next bifurcation",
        Some("bif."),
    ),
    b(
        &[c('N')],
        "N",
        Action::PrevBifurcation,
        "cursor to previous bifurcation",
        None,
    ),
    b(
        &[c('a')],
        "a",
        Action::ToggleAtlas,
        "chaos atlas ω × μ (and back)",
        Some("atlas"),
    ),
    b(
        &[c('w')],
        "w",
        Action::ToggleCascade,
        "full-spectrum cascade (and back)",
        None,
    ),
    b(
        &[c('m')],
        "m",
        Action::ToggleBasins,
        "basins at ω (▾: ≥ 2 attractors)",
        None,
    ),
    b(
        &[c('p')],
        "p",
        Action::OpenPresets,
        "choose a preset",
        Some("presets"),
    ),
    b(
        &[c('s')],
        "s",
        Action::SavePreset,
        "save the parameters as preset",
        Some("save"),
    ),
    b(
        &[c('e')],
        "e",
        Action::Export,
        "export the data as CSV files",
        Some("export"),
    ),
    b(
        &[c('E')],
        "E",
        Action::ExportFigures,
        "diagrams on screen as SVG files",
        Some("figures"),
    ),
    b(
        &[c('b')],
        "b",
        Action::ToggleBranch,
        "analysis, K–ω follow up or down",
        Some("branch"),
    ),
    b(
        &[c('B')],
        "B",
        Action::CycleShownBranches,
        "diagram shows both, up or down",
        None,
    ),
    b(
        &[c('r')],
        "r",
        Action::Recompute,
        "recompute everything",
        None,
    ),
    b(
        &[c('?')],
        "?",
        Action::ToggleHelp,
        "show or hide this help",
        Some("help"),
    ),
    b(
        &[c('q'), ctrl('c')],
        "q ^C",
        Action::Quit,
        "quit",
        Some("quit"),
    ),
];

/// Keys with the chaos atlas shown (instead of the bifurcation diagram).
pub const ATLAS: &[Binding] = &[
    b(
        &[k(KeyCode::Left), c('h')],
        "← h",
        Action::AtlasMove(-1, 0),
        "atlas cursor left in ω",
        Some("ω"),
    ),
    b(
        &[k(KeyCode::Right), c('l')],
        "→ l",
        Action::AtlasMove(1, 0),
        "atlas cursor right in ω",
        None,
    ),
    b(
        &[k(KeyCode::Up), c('k')],
        "↑ k",
        Action::AtlasMove(0, 1),
        "atlas cursor up in y",
        Some("y"),
    ),
    b(
        &[k(KeyCode::Down), c('j')],
        "↓ j",
        Action::AtlasMove(0, -1),
        "atlas cursor down in y",
        None,
    ),
    b(
        &[shift(KeyCode::Left), c('H')],
        "⇧← H",
        Action::AtlasMove(-10, 0),
        "ten columns left",
        None,
    ),
    b(
        &[shift(KeyCode::Right), c('L')],
        "⇧→ L",
        Action::AtlasMove(10, 0),
        "ten columns right",
        None,
    ),
    b(
        &[shift(KeyCode::Up), c('K')],
        "⇧↑ K",
        Action::AtlasMove(0, 8),
        "eight rows up",
        None,
    ),
    b(
        &[shift(KeyCode::Down), c('J')],
        "⇧↓ J",
        Action::AtlasMove(0, -8),
        "eight rows down",
        None,
    ),
    b(
        &[k(KeyCode::Enter)],
        "Enter",
        Action::AtlasApply,
        "set ω and y to the cell",
        Some("apply"),
    ),
    b(
        &[c('y')],
        "y",
        Action::AtlasNextY,
        "y parameter: μ γ u ζ g′",
        Some("param"),
    ),
    b(
        &[c('c')],
        "c",
        Action::AtlasLyapunov,
        "λ per cell: chaos vs quasi-periodic",
        Some("λ"),
    ),
    b(
        &[c('f')],
        "f",
        Action::AtlasNextField,
        "map: class regime whirl contact r−1",
        Some("field"),
    ),
    b(
        &[k(KeyCode::Tab)],
        "Tab",
        Action::NextView,
        "next analysis view",
        None,
    ),
    b(
        &[k(KeyCode::BackTab)],
        "⇧Tab",
        Action::PrevView,
        "previous analysis view",
        None,
    ),
    b(
        &[c('b')],
        "b",
        Action::ToggleBranch,
        "rows follow up or down sweeps",
        None,
    ),
    b(
        &[c('e')],
        "e",
        Action::Export,
        "export the data (with the atlas)",
        Some("export"),
    ),
    b(
        &[c('E')],
        "E",
        Action::ExportFigures,
        "diagrams on screen as SVG files",
        None,
    ),
    b(
        &[c('a'), k(KeyCode::Esc)],
        "a Esc",
        Action::ToggleAtlas,
        "back to the bifurcation diagram",
        Some("back"),
    ),
    b(
        &[c('?')],
        "?",
        Action::ToggleHelp,
        "show or hide this help",
        Some("help"),
    ),
    b(
        &[c('q'), ctrl('c')],
        "q ^C",
        Action::Quit,
        "quit",
        Some("quit"),
    ),
];

/// Keys with the basins of attraction shown (instead of the bifurcation diagram).
pub const BASINS: &[Binding] = &[
    b(
        &[k(KeyCode::Left), c('h')],
        "← h",
        Action::BasinsMove(-1, 0),
        "start cursor left in x",
        Some("x"),
    ),
    b(
        &[k(KeyCode::Right), c('l')],
        "→ l",
        Action::BasinsMove(1, 0),
        "start cursor right in x",
        None,
    ),
    b(
        &[k(KeyCode::Up), c('k')],
        "↑ k",
        Action::BasinsMove(0, 1),
        "start cursor up in y",
        Some("y"),
    ),
    b(
        &[k(KeyCode::Down), c('j')],
        "↓ j",
        Action::BasinsMove(0, -1),
        "start cursor down in y",
        None,
    ),
    b(
        &[shift(KeyCode::Left), c('H')],
        "⇧← H",
        Action::BasinsMove(-10, 0),
        "ten cells left",
        None,
    ),
    b(
        &[shift(KeyCode::Right), c('L')],
        "⇧→ L",
        Action::BasinsMove(10, 0),
        "ten cells right",
        None,
    ),
    b(
        &[shift(KeyCode::Up), c('K')],
        "⇧↑ K",
        Action::BasinsMove(0, 10),
        "ten cells up",
        None,
    ),
    b(
        &[shift(KeyCode::Down), c('J')],
        "⇧↓ J",
        Action::BasinsMove(0, -10),
        "ten cells down",
        None,
    ),
    b(
        &[c('['), c(',')],
        "[ ,",
        Action::CursorLeft,
        "ω cursor left: the basins there",
        Some("ω"),
    ),
    b(
        &[c(']'), c('.')],
        "] .",
        Action::CursorRight,
        "ω cursor right",
        None,
    ),
    b(
        &[c('f')],
        "f",
        Action::BasinsFractions,
        "fractions across ω: ▾ where ≥ 2",
        Some("fractions"),
    ),
    b(
        &[k(KeyCode::Tab)],
        "Tab",
        Action::NextView,
        "next analysis view",
        None,
    ),
    b(
        &[k(KeyCode::BackTab)],
        "⇧Tab",
        Action::PrevView,
        "previous analysis view",
        None,
    ),
    b(
        &[c('e')],
        "e",
        Action::Export,
        "export the data (with the basins)",
        Some("export"),
    ),
    b(
        &[c('E')],
        "E",
        Action::ExportFigures,
        "diagrams on screen as SVG files",
        None,
    ),
    b(
        &[c('m'), k(KeyCode::Esc)],
        "m Esc",
        Action::ToggleBasins,
        "back to the bifurcation diagram",
        Some("back"),
    ),
    b(
        &[c('?')],
        "?",
        Action::ToggleHelp,
        "show or hide this help",
        Some("help"),
    ),
    b(
        &[c('q'), ctrl('c')],
        "q ^C",
        Action::Quit,
        "quit",
        Some("quit"),
    ),
];

/// Keys while typing a value.
pub const EDITING: &[Binding] = &[
    b(
        &[k(KeyCode::Enter)],
        "Enter",
        Action::InputConfirm,
        "set the value",
        Some("set"),
    ),
    b(
        &[k(KeyCode::Esc)],
        "Esc",
        Action::InputCancel,
        "cancel",
        Some("cancel"),
    ),
    b(
        &[k(KeyCode::Backspace)],
        "⌫",
        Action::InputBackspace,
        "delete a character",
        None,
    ),
    b(&[ctrl('c')], "^C", Action::Quit, "quit", None),
];

/// Keys in the preset list.
pub const PICKER: &[Binding] = &[
    b(
        &[k(KeyCode::Up), c('k')],
        "↑ k",
        Action::ListUp,
        "previous preset",
        Some("move"),
    ),
    b(
        &[k(KeyCode::Down), c('j')],
        "↓ j",
        Action::ListDown,
        "next preset",
        None,
    ),
    b(
        &[k(KeyCode::Enter)],
        "Enter",
        Action::ListConfirm,
        "load the preset",
        Some("load"),
    ),
    b(
        &[k(KeyCode::Esc), c('p'), c('q')],
        "Esc",
        Action::Close,
        "close the list",
        Some("close"),
    ),
    b(&[ctrl('c')], "^C", Action::Quit, "quit", None),
];

/// Keys with the help overlay open.
pub const HELP: &[Binding] = &[
    b(
        &[k(KeyCode::Esc), c('?'), c('q')],
        "Esc ? q",
        Action::Close,
        "close the help",
        Some("close"),
    ),
    b(&[ctrl('c')], "^C", Action::Quit, "quit", None),
];

/// The table of a mode.
pub fn table(mode: Mode) -> &'static [Binding] {
    match mode {
        Mode::Normal => NORMAL,
        Mode::Atlas => ATLAS,
        Mode::Basins => BASINS,
        Mode::Editing => EDITING,
        Mode::Picker => PICKER,
        Mode::Help => HELP,
    }
}

/// The action a key press means in `mode`, if any.
pub fn action_for(mode: Mode, key: KeyEvent) -> Option<Action> {
    let ctrl_down = key.modifiers.contains(KeyModifiers::CONTROL);
    // ⇧Tab is its own key code, and crossterm reports it *with* SHIFT (`ESC [ Z` in its unix
    // decoder) while some terminals send it without: the shift is part of the key, not a modifier.
    let shift_down = key.modifiers.contains(KeyModifiers::SHIFT) && key.code != KeyCode::BackTab;
    let matches = |kk: &Key| {
        kk.code == key.code
            && kk.ctrl == ctrl_down
            // Characters carry their case; Shift only matters for non-character keys.
            && (matches!(kk.code, KeyCode::Char(_)) || kk.shift == shift_down)
    };
    if let Some(bind) = table(mode)
        .iter()
        .find(|bind| bind.keys.iter().any(matches))
    {
        return Some(bind.action);
    }
    match (mode, key.code) {
        (Mode::Editing, KeyCode::Char(ch)) if !ctrl_down => Some(Action::InputChar(ch)),
        _ => None,
    }
}

/// The one-line hint for the footer: "key hint · key hint · …".
pub fn footer(mode: Mode) -> String {
    table(mode)
        .iter()
        .filter_map(|bind| {
            bind.hint
                .map(|h| format!("{} {h}", short_label(bind, mode)))
        })
        .collect::<Vec<_>>()
        .join("  ")
}

fn short_label(bind: &Binding, mode: Mode) -> String {
    // Pair up the two directions of a movement so the footer stays short.
    let paired = |a: Action| {
        table(mode)
            .iter()
            .find(|x| x.action == a)
            .map(|x| x.label.split(' ').next().unwrap_or(x.label).to_string())
    };
    let first = bind
        .label
        .split(' ')
        .next()
        .unwrap_or(bind.label)
        .to_string();
    let partner = match bind.action {
        Action::SelectPrev => paired(Action::SelectNext),
        Action::Decrease => paired(Action::Increase),
        Action::CursorLeft => paired(Action::CursorRight),
        Action::NextBifurcation => paired(Action::PrevBifurcation),
        Action::ListUp => paired(Action::ListDown),
        Action::AtlasMove(-1, 0) => paired(Action::AtlasMove(1, 0)),
        Action::AtlasMove(0, 1) => paired(Action::AtlasMove(0, -1)),
        Action::BasinsMove(-1, 0) => paired(Action::BasinsMove(1, 0)),
        Action::BasinsMove(0, 1) => paired(Action::BasinsMove(0, -1)),
        _ => None,
    };
    match partner {
        Some(p) => format!("{first}{p}"),
        None => first,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ratatui::crossterm::event::KeyEventKind;

    fn press(code: KeyCode, modifiers: KeyModifiers) -> KeyEvent {
        KeyEvent {
            code,
            modifiers,
            kind: KeyEventKind::Press,
            state: ratatui::crossterm::event::KeyEventState::NONE,
        }
    }

    #[test]
    fn vim_keys_and_arrows_agree() {
        let n = KeyModifiers::NONE;
        for (a, b2) in [
            (KeyCode::Up, KeyCode::Char('k')),
            (KeyCode::Down, KeyCode::Char('j')),
            (KeyCode::Left, KeyCode::Char('h')),
            (KeyCode::Right, KeyCode::Char('l')),
        ] {
            assert_eq!(
                action_for(Mode::Normal, press(a, n)),
                action_for(Mode::Normal, press(b2, n))
            );
        }
        assert_eq!(
            action_for(Mode::Normal, press(KeyCode::Left, KeyModifiers::SHIFT)),
            Some(Action::DecreaseMore)
        );
        assert_eq!(
            action_for(Mode::Normal, press(KeyCode::Char('H'), KeyModifiers::SHIFT)),
            Some(Action::DecreaseMore)
        );
        assert_eq!(
            action_for(
                Mode::Normal,
                press(KeyCode::Char('c'), KeyModifiers::CONTROL)
            ),
            Some(Action::Quit)
        );
        assert_eq!(action_for(Mode::Normal, press(KeyCode::Char('c'), n)), None);
        assert_eq!(
            action_for(Mode::Editing, press(KeyCode::Char('4'), n)),
            Some(Action::InputChar('4'))
        );
        assert_eq!(
            action_for(Mode::Editing, press(KeyCode::Char('q'), n)),
            Some(Action::InputChar('q')),
            "q types, it does not quit, while editing"
        );
    }

    /// The event crossterm's unix decoder (`event/sys/unix/parse.rs`) produces for a key of the
    /// table: upper-case characters and ⇧Tab (`ESC [ Z`) come with SHIFT, Ctrl+letter as the
    /// lower-case letter with CONTROL, shifted arrows (`ESC [ 1 ; 2 D`) with SHIFT.
    fn as_decoded(key: &Key) -> KeyEvent {
        let mut m = KeyModifiers::NONE;
        if key.ctrl {
            m |= KeyModifiers::CONTROL;
        }
        let shifted = match key.code {
            KeyCode::Char(ch) => ch.is_uppercase(),
            KeyCode::BackTab => true,
            _ => key.shift,
        };
        if shifted {
            m |= KeyModifiers::SHIFT;
        }
        press(key.code, m)
    }

    #[test]
    fn every_listed_key_does_what_the_table_says_as_the_terminal_reports_it() {
        for mode in [
            Mode::Normal,
            Mode::Atlas,
            Mode::Basins,
            Mode::Editing,
            Mode::Picker,
            Mode::Help,
        ] {
            for bind in table(mode) {
                for key in bind.keys {
                    assert_eq!(
                        action_for(mode, as_decoded(key)),
                        Some(bind.action),
                        "{mode:?}: {} ({key:?}) as crossterm reports it",
                        bind.label
                    );
                }
            }
        }
        // ⇧Tab also from terminals that send it without the modifier.
        assert_eq!(
            action_for(Mode::Normal, press(KeyCode::BackTab, KeyModifiers::NONE)),
            Some(Action::PrevView)
        );
    }

    #[test]
    fn no_key_is_bound_twice_in_a_mode() {
        for mode in [
            Mode::Normal,
            Mode::Atlas,
            Mode::Basins,
            Mode::Editing,
            Mode::Picker,
            Mode::Help,
        ] {
            let keys: Vec<&Key> = table(mode).iter().flat_map(|b| b.keys).collect();
            for (i, a) in keys.iter().enumerate() {
                assert!(!keys[i + 1..].contains(a), "{a:?} bound twice in {mode:?}");
            }
        }
    }

    #[test]
    fn footer_comes_from_the_table() {
        let f = footer(Mode::Normal);
        assert!(
            f.contains("↑↓ select") && f.contains("? help") && f.contains("q quit"),
            "{f}"
        );
        assert!(f.chars().count() < 160, "two lines of 80 columns: {f}");
    }
}
