//! The basins view (`m`, in the bifurcation diagram's place): the basin map of the default
//! slice at the cursor's ω — each start z₀ = (x, y, 0, 0) at forcing phase 0 coloured by the
//! attractor it goes to ([`rubscope::session::basins`]) — with a legend per attractor and a
//! cursor on the starts.
//!
//! ```text
//!  y 1.3 ▀▀▄▄▀▀▄▄▀▀    A period-1 · partial rub · forward whirl
//!        ▀▀▄▄+▀▄▄▀      52.0 %  integrity 0.31
//!   -1.3 ▀▀▄▄▀▀▄▄▀▀    B chaotic · full annular rub · mixed whirl  46.2 %
//!        x -1.3  1.3   + x 0.000  y 0.000 → A period-1 · …   • its section points
//! ```
//!
//! With colour the map is drawn in half blocks (two grid rows per character row, so a cell is
//! about square), one colour per attractor (its class's colour in the atlas where free:
//! period-1 blue, chaotic red, quasi-periodic magenta, …); under NO_COLOR one letter per cell,
//! `A`, `B`, … per attractor, `x` diverged and `!` unresolved (the atlas's letters for a failed
//! run), `·` not computed. A grid larger than the map shows the cell nearest each character's centre. The
//! cursor is a reversed `+`; the section points of the attractor under it, projected on the
//! slice, are `•`. Pure drawing: the session owns the data.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Widget};

use rubscope::analysis::atlas::CellClass;
use rubscope::analysis::basins::{AttractorKind, Found};
use rubscope::session::basins::{BasinsData, LegendEntry};

use super::atlas;
use super::plot;
use crate::tui::app::JobState;

/// The colours an attractor gets when its class's colour is taken (first the ones no class of
/// the atlas uses).
pub const FALLBACK: [Color; 12] = [
    Color::LightRed,
    Color::LightGreen,
    Color::LightBlue,
    Color::LightMagenta,
    Color::LightCyan,
    Color::LightYellow,
    Color::Blue,
    Color::Cyan,
    Color::Green,
    Color::Yellow,
    Color::Magenta,
    Color::Red,
];

/// How a slot is drawn: its letter (NO_COLOR) and its colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Glyph {
    pub letter: char,
    pub colour: Color,
}

/// The atlas's class of an attractor's kind (and period).
fn class_of(f: &Found) -> CellClass {
    match f.kind {
        AttractorKind::Periodic => CellClass::Periodic(f.period.unwrap_or(0)),
        AttractorKind::Chaotic => CellClass::Chaotic,
        AttractorKind::QuasiPeriodic => CellClass::QuasiPeriodic,
        AttractorKind::Aperiodic => CellClass::Aperiodic,
        AttractorKind::Diverged => CellClass::Diverged,
        AttractorKind::Unresolved => CellClass::Failed,
    }
}

/// The glyph of every slot, in order of first sight. An attractor's colour is its class's in
/// the atlas (period-1 blue, chaotic red, …) unless an earlier attractor has it, then the first
/// free one of [`FALLBACK`]; its letter is `A`, `B`, … Diverged and unresolved runs take the
/// atlas's letters and colours of a diverged and a failed cell. A slot's glyph depends only on
/// the slots before it, so it never changes as more attractors are found.
pub fn glyphs(slots: &[Found]) -> Vec<Glyph> {
    let mut next = 0usize;
    let mut used: Vec<Color> = Vec::new();
    slots
        .iter()
        .map(|f| {
            let class = class_of(f);
            if !f.kind.has_points() {
                return Glyph {
                    letter: atlas::letter(Some(class)),
                    colour: atlas::colour(class),
                };
            }
            let letters = b"ABCDEFGHIJKLMNOPQRSTUVWYZ";
            let letter = char::from(letters[next % letters.len()]);
            next += 1;
            let preferred = atlas::colour(class);
            let colour = if used.contains(&preferred) {
                FALLBACK
                    .into_iter()
                    .find(|c| !used.contains(c))
                    .unwrap_or(FALLBACK[next % FALLBACK.len()])
            } else {
                preferred
            };
            used.push(colour);
            Glyph { letter, colour }
        })
        .collect()
}

/// What the basins panel draws.
pub struct BasinsPanel<'a> {
    /// The map at the cursor's ω (`None` before the view was first shown).
    pub data: Option<&'a BasinsData>,
    /// The cursor on the fine grid (i, j).
    pub cursor: (usize, usize),
    /// The basins job.
    pub job: &'a JobState,
    /// The fractions job (`f`).
    pub fractions: &'a JobState,
    /// The cursor's ω (the map's, once it is computed).
    pub omega: f64,
    /// False under NO_COLOR.
    pub color: bool,
}

/// Where the parts go inside the panel's border.
struct Layout {
    /// The map's cells.
    map: Rect,
    /// The y labels' column left of the map.
    gutter: Rect,
    /// Legend and cursor text.
    text: Rect,
    /// Grid rows per character row (2: half blocks).
    per_char: usize,
}

/// The widths the y labels need.
const GUTTER: u16 = 6;
/// The legend's width beside the map where the panel has room for it.
const MIN_TEXT: u16 = 44;
/// The narrowest legend beside the map; narrower panels put it under the map.
const NARROW_TEXT: u16 = 24;

impl Layout {
    /// The parts for a grid of `nx` × `ny` cells: a square window, columns = 2 × text rows
    /// (a character is about twice as tall as wide), no larger than the grid.
    fn of(inner: Rect, color: bool, (nx, ny): (usize, usize)) -> Option<Layout> {
        let per_char: u16 = if color { 2 } else { 1 };
        let fit = |rows: u16| {
            let h = rows.min(u16::try_from(ny).unwrap_or(u16::MAX).div_ceil(per_char));
            (h, (2 * rows).min(u16::try_from(nx).unwrap_or(u16::MAX)))
        };
        // Beside the map: a roomy legend, else a narrow one beside a map of some size.
        let beside = |text: u16| {
            let side = inner.width.saturating_sub(GUTTER + 1 + text) / 2;
            inner.height.saturating_sub(1).min(side)
        };
        let rows = Some(beside(MIN_TEXT))
            .filter(|&r| r >= 8 || r == inner.height.saturating_sub(1))
            .unwrap_or_else(|| beside(NARROW_TEXT));
        if rows >= 6 {
            let (h, w) = fit(rows);
            return Some(Layout {
                gutter: Rect::new(inner.x, inner.y, GUTTER, h + 1),
                map: Rect::new(inner.x + GUTTER, inner.y, w, h),
                text: Rect::new(
                    inner.x + GUTTER + w + 2,
                    inner.y,
                    inner.width - GUTTER - w - 2,
                    inner.height,
                ),
                per_char: per_char.into(),
            });
        }
        // Narrow: the map on top, the text under it.
        let rows = (inner.height / 2).min(inner.width.saturating_sub(GUTTER) / 2);
        let (h, w) = fit(rows);
        (rows >= 3).then(|| Layout {
            gutter: Rect::new(inner.x, inner.y, GUTTER, h + 1),
            map: Rect::new(inner.x + GUTTER, inner.y, w, h),
            text: Rect::new(inner.x, inner.y + h + 1, inner.width, inner.height - h - 1),
            per_char: per_char.into(),
        })
    }
}

/// The grid index nearest the centre of screen slot `k` of `slots` over `n` values.
fn index(k: usize, slots: usize, n: usize) -> usize {
    (((2 * k + 1) * n) / (2 * slots.max(1))).min(n.saturating_sub(1))
}

/// The screen slot (of `slots`) that shows grid index `i` of `n`.
fn slot_of(i: usize, slots: usize, n: usize) -> usize {
    (0..slots)
        .min_by_key(|&k| index(k, slots, n).abs_diff(i))
        .unwrap_or(0)
}

/// "0.5", "-1.3": at most two decimals.
fn short(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

impl BasinsPanel<'_> {
    /// Draw the panel into `area`.
    pub fn render(&self, area: Rect, buf: &mut Buffer) {
        let titles = self.titles();
        let block = Block::bordered().title(plot::fit(&titles, area.width.saturating_sub(2)));
        let inner = block.inner(area);
        block.render(area, buf);
        let size = self.data.map_or((101, 101), BasinsData::size);
        let Some(layout) = Layout::of(inner, self.color, size) else {
            plot::put(
                buf,
                inner.x,
                inner.y,
                "basins: too small",
                inner.width,
                Style::default(),
            );
            return;
        };
        let glyphs = self.data.map_or_else(Vec::new, |d| glyphs(d.slots()));
        self.put_map(&layout, &glyphs, buf);
        self.put_axes(&layout, buf);
        let lines = self.text_lines(&glyphs, layout.text.width);
        for (k, line) in lines
            .iter()
            .take(usize::from(layout.text.height))
            .enumerate()
        {
            buf.set_line(
                layout.text.x,
                layout.text.y + k as u16,
                line,
                layout.text.width,
            );
        }
    }

    /// The title candidates, widest first.
    fn titles(&self) -> [Line<'static>; 3] {
        let omega = self.data.map_or(self.omega, BasinsData::omega);
        let state = match (self.job, self.data) {
            (JobState::Failed(_), _) => " · failed".to_string(),
            (_, Some(d)) if d.complete() => {
                let whip = if d.has_dry_whip() { " + dry whip" } else { "" };
                match d.attractor_count() {
                    Some(n) if n > 1 => format!(" · {n} attractors coexist{whip}"),
                    Some(n) => format!(" · {n} attractor{whip}"),
                    None => String::new(),
                }
            }
            (JobState::Running { .. }, Some(d)) if d.coarse().is_none() => " · coarse…".into(),
            (JobState::Running { .. }, Some(d)) => {
                let (done, total) = d.rows_done();
                format!(" · rows {done}/{total}")
            }
            (_, Some(d)) if d.best().is_some() => " · paused".into(),
            _ => String::new(),
        };
        [
            Line::raw(format!(
                "Basins of attraction at ω = {omega:.3} · starts (x, y), ẋ = ẏ = 0{state}"
            )),
            Line::raw(format!("Basins ω = {omega:.3}{state}")),
            Line::raw("Basins".to_string()),
        ]
    }

    /// The slot at fine cell (i, j).
    fn slot(&self, i: usize, j: usize) -> Option<u32> {
        self.data?.cell(i, j)
    }

    /// The screen cells of the cursor's attractor's section points, as (column, grid row slot).
    fn point_marks(&self, cols: usize, rows: usize) -> Vec<(usize, usize)> {
        let Some(d) = self.data else {
            return Vec::new();
        };
        let Some(slot) = d.cell(self.cursor.0, self.cursor.1) else {
            return Vec::new();
        };
        let s = &d.problem().slice;
        let points = d
            .attractor(slot)
            .map_or(&d.slots()[slot as usize].points, |a| &a.points);
        let (nx, ny) = d.size();
        points
            .iter()
            .filter_map(|z| {
                let (u, v) = s.project(z);
                let fi = ((u - s.x.from) / s.x.step()).round();
                let fj = ((v - s.y.from) / s.y.step()).round();
                let inside = (0.0..nx as f64).contains(&fi) && (0.0..ny as f64).contains(&fj);
                inside.then(|| {
                    (
                        slot_of(fi as usize, cols, nx),
                        slot_of(fj as usize, rows, ny),
                    )
                })
            })
            .collect()
    }

    /// The map's cells, the cursor and the cursor's attractor's points.
    fn put_map(&self, l: &Layout, glyphs: &[Glyph], buf: &mut Buffer) {
        let (nx, ny) = self.data.map_or((101, 101), BasinsData::size);
        let cols = usize::from(l.map.width).min(nx);
        let rows = (usize::from(l.map.height) * l.per_char).min(ny);
        let cursor = (
            slot_of(self.cursor.0, cols, nx),
            slot_of(self.cursor.1, rows, ny),
        );
        let marks = self.point_marks(cols, rows);
        let pending = atlas::letter(None);
        let colour = |s: Option<u32>| s.and_then(|s| glyphs.get(s as usize)).map(|g| g.colour);
        for t in 0..rows.div_ceil(l.per_char) {
            // Slots count from the bottom (y.from) up, text rows from the top down.
            let upper = rows - 1 - t * l.per_char;
            let lower = (l.per_char == 2 && upper > 0).then(|| upper - 1);
            for c in 0..cols {
                let i = index(c, cols, nx);
                let at = |slot: usize| self.slot(i, index(slot, rows, ny));
                let Some(cell) = buf.cell_mut((l.map.x + c as u16, l.map.y + t as u16)) else {
                    continue;
                };
                let here = |slot: usize| slot == upper || Some(slot) == lower;
                let top = colour(at(upper));
                let bottom = lower.and_then(|s| colour(at(s)));
                if cursor.0 == c && here(cursor.1) {
                    let fg = self.color.then(|| colour(at(cursor.1))).flatten();
                    let style = fg.map_or(Style::default(), |f| Style::default().fg(f));
                    cell.set_char('+')
                        .set_style(style.add_modifier(Modifier::REVERSED | Modifier::BOLD));
                } else if marks.iter().any(|&(mc, ms)| mc == c && here(ms)) {
                    let style = match top.or(bottom) {
                        Some(bg) if self.color => Style::default().fg(Color::Black).bg(bg),
                        _ => Style::default(),
                    };
                    cell.set_char('•')
                        .set_style(style.add_modifier(Modifier::BOLD));
                } else if self.color {
                    match (top, bottom) {
                        (Some(t), Some(b)) => {
                            cell.set_symbol("▀").set_style(Style::default().fg(t).bg(b));
                        }
                        (Some(t), None) => {
                            cell.set_symbol("▀").set_style(Style::default().fg(t));
                        }
                        (None, Some(b)) => {
                            cell.set_symbol("▄").set_style(Style::default().fg(b));
                        }
                        (None, None) => {
                            cell.set_char(pending)
                                .set_style(Style::default().fg(Color::DarkGray));
                        }
                    }
                } else {
                    let letter = at(upper)
                        .and_then(|s| glyphs.get(s as usize))
                        .map_or(pending, |g| g.letter);
                    cell.set_char(letter).set_style(Style::default());
                }
            }
        }
    }

    /// The y labels left of the map and the x axis under it.
    fn put_axes(&self, l: &Layout, buf: &mut Buffer) {
        let s = self
            .data
            .map_or_else(rubscope::analysis::basins::Slice::default, |d| {
                d.problem().slice
            });
        let plain = Style::default();
        let (x, y) = (s.x.coord.name(), s.y.coord.name());
        plot::put(
            buf,
            l.gutter.x,
            l.map.y,
            &format!("{y} {}", short(s.y.to)),
            GUTTER - 1,
            plain,
        );
        plot::put(
            buf,
            l.gutter.x,
            l.map.bottom() - 1,
            &short(s.y.from),
            GUTTER - 1,
            plain,
        );
        let axis = l.map.bottom();
        let from = format!("{x} {}", short(s.x.from));
        let to = short(s.x.to);
        plot::put(buf, l.map.x, axis, &from, l.map.width, plain);
        let to_x = l.map.right().saturating_sub(plot::width(&to));
        if to_x > l.map.x + plot::width(&from) {
            plot::put(buf, to_x, axis, &to, plot::width(&to), plain);
        }
    }

    /// The legend, the entropy and the cursor's start, fitted to `width` columns.
    fn text_lines(&self, glyphs: &[Glyph], width: u16) -> Vec<Line<'static>> {
        let mut lines = Vec::new();
        if let JobState::Failed(m) = self.job {
            lines.push(Line::styled(
                format!("basins failed: {m}"),
                Style::default().add_modifier(Modifier::BOLD),
            ));
        }
        let Some(d) = self.data else {
            lines.push(Line::raw(
                "the basins are computed while this view is shown",
            ));
            return lines;
        };
        let legend = d.legend();
        if legend.is_empty() {
            lines.push(Line::raw("computing the coarse map…"));
        }
        for e in &legend {
            lines.extend(entry_lines(e, glyphs, self.color, width));
        }
        if let Some(m) = d.best() {
            let fractal = if m.entropy.fractal() {
                " > ln 2: fractal boundary"
            } else {
                ""
            };
            lines.push(Line::raw(format!(
                "S_b {:.3}  S_bb {:.3}{fractal}",
                m.entropy.s_b, m.entropy.s_bb
            )));
        }
        lines.push(Line::raw(""));
        lines.extend(self.cursor_lines(glyphs, width));
        let fractions = match self.fractions {
            JobState::Running { done, total, .. } if *total > 0 => {
                format!("fractions across ω: {done}/{total}")
            }
            JobState::Running { .. } => "fractions across ω: starting".into(),
            JobState::Done => "fractions across ω: done (▾ on the diagram)".into(),
            JobState::Failed(m) => format!("fractions failed: {m}"),
            JobState::Idle => String::new(),
        };
        if !fractions.is_empty() {
            lines.push(Line::raw(""));
            lines.push(Line::raw(fractions));
        }
        lines
    }

    /// "+ x 0.050  y −0.400 → B period-1 · …" and what the `•` are.
    fn cursor_lines(&self, glyphs: &[Glyph], width: u16) -> Vec<Line<'static>> {
        let Some(d) = self.data else {
            return Vec::new();
        };
        let s = &d.problem().slice;
        let (i, j) = self.cursor;
        let at = format!(
            "+ start {} {:.3}  {} {:.3}",
            s.x.coord.name(),
            s.x.value_at(i),
            s.y.coord.name(),
            s.y.value_at(j)
        );
        let Some(slot) = d.cell(i, j) else {
            return vec![Line::raw(format!("{at}: not computed yet"))];
        };
        let g = glyphs.get(slot as usize).copied();
        let what = d.attractor(slot).map_or_else(
            || provisional(&d.slots()[slot as usize]),
            |a| a.label.clone(),
        );
        let mut out = vec![Line::raw(format!("{at} goes to"))];
        let mut head = vec![Span::raw("  ")];
        head.extend(marker(g, self.color));
        out.extend(glyph_lines(head, &what, "", width));
        if d.fine_cell(i, j).is_none() {
            out.push(Line::raw("  (so far from the coarse map)"));
        }
        if d.slots()[slot as usize].kind.has_points() {
            out.push(Line::raw("  • its section points, (x, y) projected"));
        }
        out
    }
}

/// A slot's swatch (colour) or letter (NO_COLOR).
fn marker(g: Option<Glyph>, color: bool) -> Vec<Span<'static>> {
    match (g, color) {
        (Some(g), true) => vec![
            Span::styled("█", Style::default().fg(g.colour)),
            Span::raw(format!(" {}", g.letter)),
        ],
        (Some(g), false) => vec![Span::raw(g.letter.to_string())],
        (None, _) => vec![Span::raw("?")],
    }
}

/// What is known of an attractor before its map is assembled: "period-2 …", "chaotic …".
fn provisional(f: &Found) -> String {
    match (f.kind, f.period) {
        (AttractorKind::Periodic, Some(k)) => format!("period-{k} (describing…)"),
        (kind, _) => format!("{} (describing…)", kind.name()),
    }
}

/// The legend line(s) of one attractor: its glyph and label, then its fraction and integrity.
fn entry_lines(e: &LegendEntry, glyphs: &[Glyph], color: bool, width: u16) -> Vec<Line<'static>> {
    let g = glyphs.get(e.slot as usize).copied();
    let label = e.attractor.map_or_else(
        || {
            provisional(&Found {
                kind: e.kind,
                period: e.period,
                points: Vec::new(),
                shooting_mu: None,
                why: None,
            })
        },
        |a| a.label.clone(),
    );
    let mut figures = Vec::new();
    if let Some(f) = e.fraction {
        figures.push(format!("{:.1} %", 100.0 * f));
    }
    if let Some(i) = e.integrity {
        figures.push(format!("integrity {i:.2}"));
    }
    glyph_lines(marker(g, color), &label, &figures.join("  "), width)
}

/// `head` (a glyph) and `label` wrapped to `width` at its ` · ` parts, continuation lines
/// indented under the label, then `figures` on the last line where they fit, else under it.
fn glyph_lines(
    mut head: Vec<Span<'static>>,
    label: &str,
    figures: &str,
    width: u16,
) -> Vec<Line<'static>> {
    let lead = head.iter().map(Span::width).sum::<usize>() + 1;
    let room = width.saturating_sub(lead as u16).max(1);
    let parts: Vec<&str> = label.split(" · ").collect();
    let mut text = plot::pack(&parts, " · ", room);
    if !figures.is_empty() {
        match text.last_mut() {
            Some(last) if plot::width(last) + 2 + plot::width(figures) <= room => {
                last.push_str("  ");
                last.push_str(figures);
            }
            _ => text.push(figures.to_string()),
        }
    }
    let indent = " ".repeat(lead);
    text.into_iter()
        .enumerate()
        .map(|(k, t)| {
            if k == 0 {
                head.push(Span::raw(format!(" {t}")));
                Line::from(std::mem::take(&mut head))
            } else {
                Line::raw(format!("{indent}{t}"))
            }
        })
        .collect()
}

#[cfg(test)]
#[path = "basins_tests.rs"]
mod tests;
