//! The bifurcation diagram (the paper's Fig. 2): the stroboscopic r of both continuation sweeps
//! against ω, drawn progressively as the steps arrive, with the ω cursor.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::Points;
use ratatui::widgets::{Block, Widget};

use super::orbits;
use super::plot::{self, Axis, DOWN, Palette, Plot, UP};
use rubscope::analysis::rub::{RubRegime, Whirl};
use rubscope::analysis::sweep::Direction;
use rubscope::orbit::Branch as OrbitBranch;
use rubscope::session::marks::Mark;
use rubscope::session::regime_band::{RegimeRun, backward_within, regime_runs, run_at};

use crate::tui::app::{JobState, ShownBranches, Theme};
use rubscope::session::store::Level;

/// y range of an empty diagram.
const EMPTY_R: (f64, f64) = (0.0, 1.2);

/// The shown points (ω, r) of the up and the down sweep.
type Sweeps<'a> = (&'a [(f64, f64)], &'a [(f64, f64)]);

/// What the bifurcation diagram draws.
pub struct BifurcationPanel<'a> {
    /// The shown level: its sweeps, its orbit family and its ω range.
    pub level: &'a Level,
    /// How many times the shown level is zoomed in (0: the preset's range).
    pub depth: usize,
    pub shown: ShownBranches,
    /// The sweep job.
    pub job: &'a JobState,
    pub cursor: f64,
    pub theme: Theme,
    /// (ω, attractors) where a basin map found more than one attractor: a `▾` on the top row.
    pub coexisting: Vec<(f64, usize)>,
}

pub(super) fn render(panel: &BifurcationPanel, area: Rect, buf: &mut Buffer) {
    let pal = Palette::new(panel.theme);
    let level = panel.level;
    let empty = Vec::new();
    let shown = |d: Direction| {
        if panel.shown.shows(d) {
            &level.branch(d).points
        } else {
            &empty
        }
    };
    let (up, down): Sweeps = (shown(Direction::Up), shown(Direction::Down));
    // Without colour the branches are told apart by marker: up in the plot's marker, down in the
    // bold one, drawn only where it differs from up (elsewhere the two coincide).
    let mono_both = !panel.theme.color && panel.shown == ShownBranches::Both;
    // The continued periodic orbits, once computed, and their located bifurcations.
    let (branches, marks): (&[OrbitBranch], Vec<Mark>) = match level.family.as_ref() {
        Some(f) => (&f.branches, f.bifurcations.iter().map(Mark::from).collect()),
        None => (&[], Vec::new()),
    };
    let titles = titles(panel, pal, (up, down), mono_both, branches, &marks);
    let block = Block::bordered().title(plot::fit(&titles, area.width.saturating_sub(2)));
    let mut inner = block.inner(area);
    block.render(area, buf);
    if inner.is_empty() {
        return;
    }
    if let JobState::Failed(msg) = panel.job {
        plot::put(
            buf,
            inner.x,
            inner.y,
            &format!("sweep failed: {msg}"),
            inner.width,
            pal.error(),
        );
        inner.y += 1;
        inner.height -= 1;
    }
    // The rub regime of each shown sweep along the ω axis, a row each under the diagram, where
    // the panel is tall enough to keep the diagram readable.
    let bands: Vec<(Direction, Vec<RegimeRun>)> = [Direction::Up, Direction::Down]
        .into_iter()
        .filter(|&d| panel.shown.shows(d))
        .map(|d| (d, regime_runs(level.branch(d))))
        .filter(|(_, runs)| !runs.is_empty())
        .collect();
    let band_rows = if inner.height >= MIN_HEIGHT_FOR_BAND {
        bands.len() as u16
    } else {
        0
    };
    let plot_area = Rect {
        height: inner.height - band_rows,
        ..inner
    };
    let canvas = draw_diagram(
        panel,
        pal,
        (up, down),
        mono_both,
        (branches, &marks),
        plot_area,
        buf,
    );
    for (i, (direction, runs)) in bands.iter().take(band_rows.into()).enumerate() {
        let y = plot_area.bottom() + i as u16;
        put_band(buf, (inner.x, canvas), y, *direction, runs, panel, pal);
    }
    put_progress(panel, pal, (up, down), canvas, buf);
}

/// The smallest inner height at which the regime bands are drawn.
const MIN_HEIGHT_FOR_BAND: u16 = 12;

/// The colour of a rub regime in the band.
fn regime_colour(regime: RubRegime) -> Color {
    match regime {
        RubRegime::NoContact => Color::Green,
        RubRegime::PartialRub => Color::Yellow,
        RubRegime::FullAnnularRub => Color::Red,
        RubRegime::RestingContact => Color::Blue,
    }
}

/// One sweep's regime band on row `y` under the canvas (columns as the canvas's ω): the
/// direction in the gutter, the regime's letter (N, P, F, R: `RubRegime::letter`) where it
/// starts, then a line in its colour whose style is the whirl: solid forward, dotted mixed, ◂
/// backward (in the warning style: it is flagged wherever it appears).
fn put_band(
    buf: &mut Buffer,
    (gutter_x, canvas): (u16, Rect),
    y: u16,
    direction: Direction,
    runs: &[RegimeRun],
    panel: &BifurcationPanel,
    pal: Palette,
) {
    let label = match direction {
        Direction::Up => "up",
        Direction::Down => "dn",
    };
    let gutter = canvas.x.saturating_sub(gutter_x);
    if gutter >= 3 {
        plot::put(buf, gutter_x, y, label, gutter, pal.dim());
    }
    let (lo, hi) = panel.level.range();
    let forward = if panel.theme.color { "━" } else { "─" };
    let mut previous: Option<RubRegime> = None;
    let at = |x: f64| lo + x / f64::from(canvas.width) * (hi - lo);
    for c in 0..canvas.width {
        let x = f64::from(c);
        let run = run_at(runs, at(x + 0.5));
        let (text, style) = match run {
            None => (" ", Style::default()),
            Some(r)
                if previous == Some(r.regime) && backward_within(runs, (at(x), at(x + 1.0))) =>
            {
                ("◂", pal.warning())
            }
            Some(r) if previous != Some(r.regime) => (
                r.regime.letter_str(),
                pal.fg(regime_colour(r.regime)).add_modifier(Modifier::BOLD),
            ),
            Some(r) => match r.whirl {
                Whirl::Backward => ("◂", pal.warning()),
                Whirl::Mixed => ("┄", pal.fg(regime_colour(r.regime))),
                Whirl::Forward => (forward, pal.fg(regime_colour(r.regime))),
            },
        };
        plot::put(buf, canvas.x + c, y, text, 1, style);
        previous = run.map(|r| r.regime);
    }
}

/// The title candidates, widest first: (name, zoom shown, orbit legend: (without "orbits",
/// [line styles, marks])); the first that fits wins, so a narrow panel drops whole items (the
/// zoom, the line styles, the marks), never the word of a glyph it keeps (the help names them
/// all).
fn titles(
    panel: &BifurcationPanel,
    pal: Palette,
    (up, down): Sweeps,
    mono_both: bool,
    branches: &[OrbitBranch],
    marks: &[Mark],
) -> [Line<'static>; 8] {
    let (lo, hi) = panel.level.range();
    let legend = |d: Direction, color, pts: &[(f64, f64)]| -> Vec<Span<'static>> {
        if !panel.shown.shows(d) {
            return Vec::new();
        }
        let mark = if pts.is_empty() {
            " …"
        } else if panel.theme.color {
            " ━"
        } else {
            match (d, mono_both) {
                (Direction::Down, true) => marker_symbol(pal.bold_marker()),
                _ => marker_symbol(pal.marker),
            }
        };
        vec![
            Span::raw(format!("  {d}")),
            Span::styled(mark, pal.fg(color)),
        ]
    };
    let zoom = (panel.depth > 0).then(|| {
        let depth = panel.depth;
        Span::styled(
            format!("  zoom {depth}: ω {lo:.3}–{hi:.3}"),
            Style::default().add_modifier(Modifier::BOLD),
        )
    });
    let orbit_legend = |short, parts| orbits::legend(branches, marks, (lo, hi), pal, short, parts);
    let title = |name: &'static str, with_zoom: bool, orbit: Option<(bool, [bool; 2])>| {
        let mut spans = vec![Span::raw(name)];
        spans.extend(legend(Direction::Up, UP, up));
        spans.extend(legend(Direction::Down, DOWN, down));
        if let Some((short, parts)) = orbit {
            spans.extend(orbit_legend(short, parts));
        }
        if with_zoom && let Some(z) = &zoom {
            spans.push(z.clone());
        }
        Line::from(spans)
    };
    let all = [true, true];
    [
        title("Bifurcation diagram r(ω)", true, Some((false, all))),
        title("Bifurcation diagram", true, Some((false, all))),
        title("Bifurcation", true, Some((false, all))),
        title("Bifurcation", true, Some((true, all))),
        title("Bifurcation", false, Some((true, all))),
        title("Bifurcation", false, Some((true, [false, true]))),
        title("Bifurcation", false, Some((true, [true, false]))),
        title("Bifurcation", false, None),
    ]
}

/// The sweeps (down, without colour, only where it differs from up), the continued orbits and
/// their marks on a plot in `inner`; the canvas's area.
fn draw_diagram(
    panel: &BifurcationPanel,
    pal: Palette,
    (up, down): Sweeps,
    mono_both: bool,
    (branches, marks): (&[OrbitBranch], &[Mark]),
    inner: Rect,
    buf: &mut Buffer,
) -> Rect {
    let level = panel.level;
    let (lo, hi) = level.range();
    let inside = |p: &&(f64, f64)| p.0 >= lo && p.0 <= hi;
    let (y_lo, y_hi) = plot::extent(
        up.iter()
            .filter(inside)
            .chain(down.iter().filter(inside))
            .map(|p| p.1)
            .chain(orbits::r_values(branches, (lo, hi))),
        0.05,
    )
    .unwrap_or(EMPTY_R);
    let plot = Plot {
        x: Axis::new("ω", lo, hi),
        y: Axis::new("r", y_lo, y_hi),
        palette: pal,
        cursor: Some(panel.cursor),
    };
    let (c_up, c_down) = (pal.ink(UP), pal.ink(DOWN));
    let down_where_it_differs: Vec<(f64, f64)> = if mono_both {
        down.iter()
            .copied()
            .filter(|p| level.differ.get(level.nearest_index(p.0)) == Some(&Some(true)))
            .collect()
    } else {
        Vec::new()
    };
    let canvas = plot.render(inner, buf, |ctx| {
        ctx.draw(&Points::new(up, c_up));
        if mono_both {
            ctx.layer();
            ctx.marker(pal.bold_marker());
            ctx.draw(&Points::new(&down_where_it_differs, c_down));
            ctx.layer();
            ctx.marker(pal.marker);
        } else {
            ctx.draw(&Points::new(down, c_down));
        }
        if panel.theme.color {
            orbits::paint(ctx, branches, pal);
        }
    });
    if !panel.theme.color {
        orbits::put_strands(buf, canvas, &plot, branches);
    }
    orbits::put_marks(buf, canvas, &plot, marks);
    put_coexisting(buf, canvas, &plot, &panel.coexisting);
    canvas
}

/// `▾` on the canvas's top row at every ω where a basin map found several attractors.
fn put_coexisting(buf: &mut Buffer, canvas: Rect, plot: &Plot, at: &[(f64, usize)]) {
    let (dx, _) = plot::dots(plot.palette.marker);
    let style = orbits::mark_style(plot.palette);
    for &(omega, _) in at {
        if let Some(col) = plot::cell_of(omega, plot.x.bounds, canvas.width, dx, false) {
            plot::put(buf, canvas.x + col, canvas.y, "▾", 1, style);
        }
    }
}

/// While the sweeps are computing: the progress in the middle of an empty diagram, or which
/// one is still computing in the top-right corner.
fn put_progress(
    panel: &BifurcationPanel,
    pal: Palette,
    (up, down): Sweeps,
    canvas: Rect,
    buf: &mut Buffer,
) {
    if up.is_empty() && down.is_empty() {
        let progress = match panel.job {
            JobState::Running { done, total, .. } if *total > 0 => {
                format!("computing… {}%", done.saturating_mul(100) / total)
            }
            JobState::Failed(_) => String::new(),
            _ => "computing…".to_string(),
        };
        plot::centred(buf, canvas, &progress, pal.dim());
    } else if panel.shown == ShownBranches::Both && (up.is_empty() || down.is_empty()) {
        let which = if up.is_empty() { "up" } else { "down" };
        let text = format!("{which}: computing…");
        let w = plot::width(&text);
        plot::put(
            buf,
            canvas.right().saturating_sub(w),
            canvas.y,
            &text,
            w,
            pal.dim(),
        );
    }
}

/// How a marker looks in the legend.
fn marker_symbol(m: ratatui::symbols::Marker) -> &'static str {
    use ratatui::symbols::Marker;
    match m {
        Marker::Dot => " •",
        Marker::Block | Marker::Bar | Marker::HalfBlock => " █",
        _ => " ⣿",
    }
}
