//! The view: draws an [`App`] and nothing else (it never computes dynamics, it never mutates).
//!
//! ```text
//! ┌Parameters┐┌Bifurcation diagram  up ━ down ━─────────────┐
//! │ω    3.600││ r(ω) stroboscopic, cursor line at ω          │
//! │…         ││                                              │
//! │status    │└──────────────────────────────────────────────┘
//! │          │┌Phase portrait / Spectrum / 0-1 / Orbit┐┌K–ω──┐
//! │message   ││ (Tab cycles)                          ││     │
//! └──────────┘└───────────────────────────────────────┘└─────┘
//!  key hints from keys::footer
//! ```
//!
//! Each panel is one file with a `render(data, area, buf)` whose `data` is a small struct of
//! what it draws (borrowed from the app); [`render_panel`] is the one place that picks that data
//! from an [`App`], and draws any one panel alone exactly as the full screen does (`rubscope
//! render VIEW`, the README pictures).

mod analysis;
pub mod atlas;
pub mod basins;
mod bifurcation;
mod cascade;
mod floquet;
mod k_omega;
pub mod orbits;
mod overlay;
mod params;
mod plot;
#[cfg(test)]
mod tests;
mod time_series;

use ratatui::Frame;
use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::Span;

use super::app::{AnalysisView, App, Overlay};
use super::keys;
use rubscope::worker::JobKind;

/// The smallest terminal the explorer draws its panels in.
pub const MIN_WIDTH: u16 = 80;
/// See [`MIN_WIDTH`].
pub const MIN_HEIGHT: u16 = 24;

/// One panel of the screen; Phase, Spectrum, ZeroOne and Orbit are the four faces of the analysis
/// panel. Its name (what `rubscope render` parses) is `<&str>::from(panel)`; the variants are
/// in screen order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, strum::VariantArray, strum::IntoStaticStr)]
#[strum(serialize_all = "lowercase")]
pub enum Panel {
    Params,
    Bifurcation,
    Phase,
    Spectrum,
    #[strum(serialize = "full-spectrum")]
    FullSpectrum,
    Time,
    #[strum(serialize = "pq")]
    ZeroOne,
    Orbit,
    Floquet,
    #[strum(serialize = "k-omega")]
    KOmega,
    /// The chaos atlas (in the bifurcation diagram's place, `a`).
    Atlas,
    /// The full-spectrum cascade (in the bifurcation diagram's place, `w`).
    Cascade,
    /// The basins of attraction at the cursor's ω (in the bifurcation diagram's place, `m`).
    Basins,
}

/// Hand-written rather than derived: the error lists the names (strum's `ParseError` does not).
impl std::str::FromStr for Panel {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        use strum::VariantArray;
        let key = s.trim().to_ascii_lowercase();
        let name = |p: &Panel| -> &'static str { p.into() };
        Panel::VARIANTS
            .iter()
            .find(|p| name(p) == key)
            .copied()
            .ok_or_else(|| {
                let names: Vec<&str> = Panel::VARIANTS.iter().map(name).collect();
                format!("unknown view `{s}` (one of {})", names.join(", "))
            })
    }
}

impl Panel {
    /// The analysis face of this panel, if it is one.
    fn analysis_view(self) -> Option<AnalysisView> {
        match self {
            Panel::Phase => Some(AnalysisView::Phase),
            Panel::Spectrum => Some(AnalysisView::Spectrum),
            Panel::FullSpectrum => Some(AnalysisView::FullSpectrum),
            Panel::Time => Some(AnalysisView::Time),
            Panel::ZeroOne => Some(AnalysisView::ZeroOne),
            Panel::Orbit => Some(AnalysisView::Orbit),
            Panel::Floquet => Some(AnalysisView::Floquet),
            Panel::Params
            | Panel::Bifurcation
            | Panel::KOmega
            | Panel::Atlas
            | Panel::Cascade
            | Panel::Basins => None,
        }
    }

    fn of_view(view: AnalysisView) -> Self {
        match view {
            AnalysisView::Phase => Panel::Phase,
            AnalysisView::Spectrum => Panel::Spectrum,
            AnalysisView::FullSpectrum => Panel::FullSpectrum,
            AnalysisView::Time => Panel::Time,
            AnalysisView::ZeroOne => Panel::ZeroOne,
            AnalysisView::Orbit => Panel::Orbit,
            AnalysisView::Floquet => Panel::Floquet,
        }
    }
}

/// The whole screen.
pub fn draw(frame: &mut Frame, app: &App) {
    let area = frame.area();
    render_screen(app, area, frame.buffer_mut());
}

/// The whole screen into a buffer (what [`draw`] does, without a terminal).
fn render_screen(app: &App, area: Rect, buf: &mut Buffer) {
    let area = area.intersection(*buf.area());
    if area.width < MIN_WIDTH || area.height < MIN_HEIGHT {
        overlay::too_small(area, buf);
        return;
    }
    let footer = footer_lines(&keys::footer(app.mode()), area.width);
    let s = Screen::of(area, footer.len() as u16);
    // A tall screen has room under the parameters for a second analysis view: the next one in
    // the Tab cycle (under the phase portrait, its spectrum: the paper's Fig. 3 column).
    if s.params.height >= PARAMS_H + 16 {
        let [params, second] =
            Layout::vertical([Constraint::Length(PARAMS_H), Constraint::Min(0)]).areas(s.params);
        render_panel(Panel::Params, app, params, buf);
        render_panel(Panel::of_view(app.view.cycle(1)), app, second, buf);
    } else {
        render_panel(Panel::Params, app, s.params, buf);
    }
    let top = if app.session.basins.shown {
        Panel::Basins
    } else if app.session.atlas.shown {
        Panel::Atlas
    } else if app.session.cascade_shown {
        Panel::Cascade
    } else {
        Panel::Bifurcation
    };
    render_panel(top, app, s.bifurcation, buf);
    render_panel(Panel::of_view(app.view), app, s.analysis, buf);
    render_panel(Panel::KOmega, app, s.k_omega, buf);
    for (i, line) in footer.iter().enumerate() {
        plot::put(
            buf,
            s.footer.x,
            s.footer.y + i as u16,
            line,
            s.footer.width,
            Default::default(),
        );
    }
    match &app.overlay {
        Overlay::None => {}
        Overlay::Help => {
            let screen = if app.session.basins.shown {
                keys::Mode::Basins
            } else if app.session.atlas.shown {
                keys::Mode::Atlas
            } else {
                keys::Mode::Normal
            };
            overlay::help(app.theme, screen, s.body, buf);
        }
        Overlay::Picker { entries, selected } => {
            overlay::picker(app.theme, entries, *selected, s.body, buf);
        }
    }
}

/// Where the atlas panel goes on a screen of `area` (the bifurcation diagram's place).
pub fn atlas_area(area: Rect) -> Rect {
    let footer = footer_lines(&keys::footer(keys::Mode::Atlas), area.width);
    Screen::of(area, footer.len() as u16).bifurcation
}

/// The atlas panel with the data of the store and the view state of the app.
fn render_atlas(app: &App, area: Rect, buf: &mut Buffer) {
    use crate::tui::app::JobState;
    use rubscope::worker::JobKind;
    let Some(data) = &app.session.results.atlas else {
        return;
    };
    let (i, j) = app.atlas_cursor.cell;
    let direction = data.atlas().direction.to_string();
    let panel = atlas::AtlasPanel {
        map: atlas::AtlasMap {
            grid: data.grid(),
            cells: data.cells(),
            field: app.session.atlas.field,
            cursor: Some((i, j)),
            color: app.theme.color,
            symbols: true,
        },
        rows_done: data.rows_done(),
        direction: &direction,
        lyapunov: data.atlas().lyapunov.is_some(),
        progress: match &app.session.jobs[JobKind::Atlas] {
            JobState::Running { .. } => atlas::Progress::Running,
            JobState::Done => atlas::Progress::Done,
            JobState::Failed(m) => atlas::Progress::Failed(m),
            JobState::Idle => atlas::Progress::Idle,
        },
        cursor_cell: data.cell(i, j),
    };
    panel.render(area, buf);
}

/// Rows the parameter panel needs with its status and extras (on a tall screen the rest of the
/// left column holds a second analysis view).
const PARAMS_H: u16 = 34;

/// The footer hints on one line of width `w`, else on two (wrapped at hint boundaries), so every
/// key of the footer stays visible at 80 columns; only where two lines are not enough the first
/// line is cut with `…` before the last two hints (help, quit).
fn footer_lines(text: &str, w: u16) -> Vec<String> {
    if plot::width(text) <= w {
        return vec![text.to_string()];
    }
    // Two lines of about equal length (not a full first line and a stray last hint).
    let hints: Vec<&str> = text.split("  ").collect();
    let best = (1..hints.len())
        .map(|k| (hints[..k].join("  "), hints[k..].join("  ")))
        .filter(|(a, b)| plot::width(a) <= w && plot::width(b) <= w)
        .min_by_key(|(a, b)| plot::width(a).max(plot::width(b)));
    match best {
        Some((a, b)) => vec![a, b],
        None => vec![footer_line(text, w)],
    }
}

/// The footer hint cut to `w` at hint boundaries, keeping the last two hints (help, quit).
fn footer_line(text: &str, w: u16) -> String {
    if plot::width(text) <= w {
        return text.to_string();
    }
    let hints: Vec<&str> = text.split("  ").collect();
    let keep = hints.len().min(2);
    let tail = hints[hints.len() - keep..].join("  ");
    let mut head = String::new();
    for h in &hints[..hints.len() - keep] {
        let candidate = if head.is_empty() {
            h.to_string()
        } else {
            format!("{head}  {h}")
        };
        if plot::width(&candidate) + plot::width(&tail) + 5 > w {
            break;
        }
        head = candidate;
    }
    if head.is_empty() {
        tail
    } else {
        format!("{head}  …  {tail}")
    }
}

/// One panel, exactly as the full screen draws it.
pub fn render_panel(panel: Panel, app: &App, area: Rect, buf: &mut Buffer) {
    let area = area.intersection(*buf.area());
    if area.is_empty() {
        return;
    }
    let level = app.session.results.level();
    match panel {
        Panel::Params => {
            let data = params::ParamsPanel {
                preset: &app.session.preset,
                modified: app.session.modified(),
                selected: app.selected,
                input: app.input.as_ref(),
                message: app.session.message.as_ref(),
                jobs: &app.session.jobs,
                follow: app.session.follow,
                level,
                analysis: &app.session.results.analysis,
                cursor: app.session.cursor(),
                motion: app.session.motion_at_cursor(),
                orbit: app.session.orbit_at_cursor(),
                bifurcation: app.session.bifurcation_at_cursor(),
                step: app.session.step_at_cursor(),
                contact: app.session.contact_at_cursor(),
                loaded: (
                    &app.session.baseline.name,
                    app.session.preset == app.session.baseline,
                ),
                theme: app.theme,
            };
            params::render(&data, area, buf);
        }
        Panel::Bifurcation => {
            let data = bifurcation::BifurcationPanel {
                level,
                depth: app.session.results.depth(),
                shown: app.shown,
                job: &app.session.jobs[JobKind::Sweep],
                cursor: app.session.cursor(),
                theme: app.theme,
                coexisting: app.session.basins.coexisting(&app.session.preset),
            };
            bifurcation::render(&data, area, buf);
        }
        Panel::Atlas => render_atlas(app, area, buf),
        Panel::Basins => {
            let s = &app.session;
            basins::BasinsPanel {
                data: s.basins.data.as_ref(),
                cursor: s.basins.cursor,
                job: &s.jobs[JobKind::Basins],
                fractions: &s.jobs[JobKind::Fractions],
                omega: s.cursor(),
                color: app.theme.color,
            }
            .render(area, buf);
        }
        Panel::Cascade => {
            let data = cascade::CascadePanel {
                cascade: level.cascade.as_ref(),
                follow: app.session.follow,
                job: &app.session.jobs[JobKind::Cascade],
                cursor: app.session.cursor(),
                range: level.range(),
                theme: app.theme,
            };
            cascade::render(&data, area, buf);
        }
        Panel::KOmega => {
            let data = k_omega::KOmegaPanel {
                level,
                follow: app.session.follow,
                job: &app.session.jobs[JobKind::KOmega],
                cursor: app.session.cursor(),
                theme: app.theme,
            };
            k_omega::render(&data, area, buf);
        }
        _ => {
            if let Some(view) = panel.analysis_view() {
                let data = analysis::AnalysisPanel {
                    analysis: &app.session.results.analysis,
                    motion: app.session.motion_at_cursor(),
                    orbit: app.session.orbit_at_cursor(),
                    family_computed: level.family.is_some(),
                    job: &app.session.jobs[JobKind::Analysis],
                    orbits_job: &app.session.jobs[JobKind::Orbits],
                    c_count: app.session.preset.zero_one.c_count,
                    cursor: app.session.cursor(),
                    theme: app.theme,
                };
                analysis::render(&data, view, area, buf);
            }
        }
    }
}

/// The buffer as plain text: one line per row, trailing spaces trimmed, no styles.
pub fn buffer_to_text(buf: &Buffer) -> String {
    let a = *buf.area();
    let mut out = String::with_capacity(usize::from(a.width + 1) * usize::from(a.height));
    for y in a.top()..a.bottom() {
        let mut line = String::with_capacity(usize::from(a.width));
        let mut skip = 0usize;
        for x in a.left()..a.right() {
            if skip > 0 {
                // The cell is covered by the wide symbol before it.
                skip -= 1;
                continue;
            }
            let sym = buf.cell((x, y)).map_or(" ", |c| c.symbol());
            line.push_str(sym);
            skip = Span::raw(sym).width().saturating_sub(1);
        }
        out.push_str(line.trim_end());
        if y + 1 < a.bottom() {
            out.push('\n');
        }
    }
    out
}

/// The panels' rectangles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Screen {
    /// Everything above the footer (where overlays go).
    body: Rect,
    params: Rect,
    bifurcation: Rect,
    analysis: Rect,
    k_omega: Rect,
    footer: Rect,
}

impl Screen {
    /// Parameters on the left (22%, at least 28 columns); on the right the bifurcation diagram
    /// on top (55% of the height) and the analysis (60%) and K–ω panels below; the footer of
    /// `footer_h` lines.
    fn of(area: Rect, footer_h: u16) -> Self {
        let [body, footer] =
            Layout::vertical([Constraint::Min(0), Constraint::Length(footer_h)]).areas(area);
        let share = u16::try_from(u32::from(area.width) * 22 / 100).unwrap_or(u16::MAX);
        // At least 28 columns, and at most 36: beyond that the parameters gain nothing and the
        // plots lose room (at 200 columns 22% left half of the column empty).
        let left_w = share.clamp(28, 36).min(area.width / 2);
        let [params, right] =
            Layout::horizontal([Constraint::Length(left_w), Constraint::Min(0)]).areas(body);
        let [bifurcation, bottom] =
            Layout::vertical([Constraint::Percentage(55), Constraint::Min(0)]).areas(right);
        let [analysis, k_omega] =
            Layout::horizontal([Constraint::Percentage(60), Constraint::Min(0)]).areas(bottom);
        Screen {
            body,
            params,
            bifurcation,
            analysis,
            k_omega,
            footer,
        }
    }
}
