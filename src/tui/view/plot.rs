//! What every plot shares: the colour palette, axes with labelled ticks around a [`Canvas`],
//! shapes that draw borrowed data without copying it, and small text helpers.
//!
//! ```text
//!  r    ┤          the y title sits in the top-left corner of the label column
//!  0.8  ┤ ⠒⠒⠒⠒
//!  0.4  ┤     ⠑⠢⠤
//!       └──┴────┴──▲─┴─     tick marks ┴, the cursor ▲
//!      ω   2    3    4      the x title sits in the bottom-left corner
//! ```
//!
//! Tick positions use the canvas's own mapping from values to dots (`Painter::get_point`), so a
//! label sits in exactly the row or column where a point of that value is drawn.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::Widget;
use ratatui::widgets::canvas::{self, Canvas, Context, Painter, Shape};

use crate::tui::app::{PlotMarker, Theme};
use rubscope::figure::scale;

/// The colours of the explorer: the 16 ANSI colours only, and none at all under NO_COLOR.
#[derive(Clone, Copy, Debug)]
pub(super) struct Palette {
    color: bool,
    pub marker: Marker,
}

/// The up branch (and the first series of a plot).
pub(super) const UP: Color = Color::Cyan;
/// The down branch.
pub(super) const DOWN: Color = Color::Magenta;
/// The ω cursor, the stroboscopic points and the clearance circle.
pub(super) const ACCENT: Color = Color::Red;
/// The glyph of the ω cursor's line without colour (with colour it is a red canvas line).
pub(super) const CURSOR_LINE: &str = "│";
/// K against ω and the spectrum.
pub(super) const SERIES: Color = Color::Green;
/// Reference lines.
pub(super) const FAINT: Color = Color::DarkGray;

impl Palette {
    pub fn new(theme: Theme) -> Self {
        Palette {
            color: theme.color,
            marker: match theme.marker {
                PlotMarker::Braille => Marker::Braille,
                PlotMarker::Dot => Marker::Dot,
                PlotMarker::Block => Marker::Block,
            },
        }
    }

    /// A colour for a canvas shape (the terminal's default under NO_COLOR).
    pub fn ink(self, c: Color) -> Color {
        if self.color { c } else { Color::Reset }
    }

    /// A foreground style, or no style under NO_COLOR.
    pub fn fg(self, c: Color) -> Style {
        if self.color {
            Style::default().fg(c)
        } else {
            Style::default()
        }
    }

    /// Errors: red, or bold under NO_COLOR.
    pub fn error(self) -> Style {
        if self.color {
            Style::default().fg(Color::Red)
        } else {
            Style::default().add_modifier(Modifier::BOLD)
        }
    }

    /// Warnings: magenta (readable on light and dark backgrounds), or bold.
    pub fn warning(self) -> Style {
        if self.color {
            Style::default().fg(Color::Magenta)
        } else {
            Style::default().add_modifier(Modifier::BOLD)
        }
    }

    /// Secondary text: dark grey, or dim.
    pub fn dim(self) -> Style {
        if self.color {
            Style::default().fg(Color::DarkGray)
        } else {
            Style::default().add_modifier(Modifier::DIM)
        }
    }

    /// The marker that stands out on top of data drawn with [`Palette::marker`].
    pub fn bold_marker(self) -> Marker {
        match self.marker {
            Marker::Dot => Marker::Block,
            _ => Marker::Dot,
        }
    }
}

/// One axis: its title, its range and whether the values are log10 of the quantity.
#[derive(Clone, Copy, Debug)]
pub(super) struct Axis<'a> {
    pub title: &'a str,
    pub bounds: [f64; 2],
    /// The values are log10 of the quantity: ticks at whole decades, labelled "1e-3".
    pub log: bool,
}

impl<'a> Axis<'a> {
    pub fn new(title: &'a str, lo: f64, hi: f64) -> Self {
        Axis {
            title,
            bounds: sane_bounds(lo, hi),
            log: false,
        }
    }

    pub fn log(title: &'a str, lo: f64, hi: f64) -> Self {
        Axis {
            log: true,
            ..Axis::new(title, lo, hi)
        }
    }
}

/// Finite bounds with lo < hi.
fn sane_bounds(lo: f64, hi: f64) -> [f64; 2] {
    let (lo, hi) = match (lo.is_finite(), hi.is_finite()) {
        (true, true) => (lo.min(hi), lo.max(hi)),
        (true, false) => (lo, lo + 1.0),
        (false, true) => (hi - 1.0, hi),
        (false, false) => (0.0, 1.0),
    };
    if hi - lo > 1e-12 * (lo.abs() + hi.abs()).max(1e-300) {
        [lo, hi]
    } else {
        let d = (lo.abs() * 0.1).max(0.5);
        [lo - d, hi + d]
    }
}

/// The range of finite values with a margin of `margin` of the span on each side, if any.
/// A flat range (all values equal) is widened by a tenth of its value, at least 0.05.
pub(super) fn extent(values: impl Iterator<Item = f64>, margin: f64) -> Option<(f64, f64)> {
    scale::padded_range(values, margin, |lo| (lo.abs() * 0.1).max(0.05))
}

/// Axes around a canvas.
#[derive(Clone, Copy, Debug)]
pub(super) struct Plot<'a> {
    pub x: Axis<'a>,
    pub y: Axis<'a>,
    pub palette: Palette,
    /// A vertical line at this x (the ω cursor), marked ▲ on the axis.
    pub cursor: Option<f64>,
}

/// Where the parts of a plot go.
#[derive(Clone, Debug, PartialEq)]
struct Geometry {
    canvas: Rect,
    /// (row, label) of the y ticks.
    y_labels: Vec<(u16, String)>,
    /// (canvas column, label) of the x ticks.
    x_labels: Vec<(u16, String)>,
    /// Width of the y label column (left of the axis line).
    label_w: u16,
    /// Whether there is room for axes at all.
    axes: bool,
}

/// Dots per cell (x, y) of a marker.
pub(super) fn dots(marker: Marker) -> (u16, u16) {
    match marker {
        Marker::Braille | Marker::Octant => (2, 4),
        Marker::HalfBlock => (1, 2),
        Marker::Quadrant => (2, 2),
        Marker::Sextant => (2, 3),
        _ => (1, 1),
    }
}

/// The cell (from the start of `cells`) where the canvas draws value `v` of `[lo, hi]`, as
/// `Painter::get_point` maps it; `flip` for y (row 0 at the top).
pub(super) fn cell_of(
    v: f64,
    [lo, hi]: [f64; 2],
    cells: u16,
    per_cell: u16,
    flip: bool,
) -> Option<u16> {
    if !(lo..=hi).contains(&v) || cells == 0 {
        return None;
    }
    let res = f64::from(cells) * f64::from(per_cell);
    let t = if flip { hi - v } else { v - lo };
    let dot = (t * (res - 1.0) / (hi - lo)).round();
    if !(0.0..res).contains(&dot) {
        return None;
    }
    Some((dot as u16) / per_cell.max(1))
}

/// Candidate tick steps, finest first.
fn steps(span: f64, log: bool) -> Vec<f64> {
    if log {
        return vec![1.0, 2.0, 3.0, 4.0, 5.0, 10.0, 20.0, 50.0, 100.0];
    }
    if !(span.is_finite() && span > 0.0) {
        return Vec::new();
    }
    let e0 = (span / 100.0).log10().floor() as i32;
    let e1 = span.log10().ceil() as i32;
    (e0..=e1)
        .flat_map(|e| [1.0, 2.0, 2.5, 5.0].map(|m| m * 10f64.powi(e)))
        .collect()
}

/// The multiples of `step` inside `[lo, hi]`, if there are 1 to 6 of them.
fn ticks(lo: f64, hi: f64, step: f64) -> Option<Vec<f64>> {
    let (first, last) = scale::multiples(lo, hi, step);
    let n = last - first + 1.0;
    if !(1.0..=6.0).contains(&n) {
        return None;
    }
    Some(
        (0..n as i64)
            .map(|i| {
                let v = (first + i as f64) * step;
                if v.abs() < step * 1e-9 { 0.0 } else { v }
            })
            .collect(),
    )
}

/// A short tick label: "2", "3.5", "0.25", "-1", "2e5", and "1e-3" on a log axis.
pub(super) fn format_tick(v: f64, step: f64, log: bool) -> String {
    if log {
        return match v.round() as i64 {
            0 => "1".into(),
            1 => "10".into(),
            n => format!("1e{n}"),
        };
    }
    let magnitude = v.abs().max(step.abs());
    if magnitude >= 1e5 || (step.abs() < 1e-3 && magnitude < 1e-2) {
        let s = format!("{v:.1e}");
        return s.replace(".0e", "e");
    }
    let decimals = (0..6)
        .find(|&d| {
            let x = step * 10f64.powi(d);
            (x - x.round()).abs() < 1e-6 * x.abs().max(1.0)
        })
        .unwrap_or(6) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s.as_str()
    };
    if s == "-0" { "0".into() } else { s.to_string() }
}

/// Display width of a string.
pub(super) fn width(s: &str) -> u16 {
    u16::try_from(Span::raw(s).width()).unwrap_or(u16::MAX)
}

/// The first candidate no wider than `w`, else the last one (the caller's shortest).
pub(super) fn fit<'a>(candidates: &'a [Line<'a>], w: u16) -> Line<'a> {
    candidates
        .iter()
        .find(|l| l.width() <= usize::from(w))
        .or(candidates.last())
        .cloned()
        .unwrap_or_default()
}

/// Write `text` at (x, y), at most `max_w` cells, never outside the buffer.
pub(super) fn put(buf: &mut Buffer, x: u16, y: u16, text: &str, max_w: u16, style: Style) {
    let a = *buf.area();
    if y < a.top() || y >= a.bottom() || x < a.left() || x >= a.right() || max_w == 0 {
        return;
    }
    buf.set_stringn(x, y, text, usize::from(max_w), style);
}

/// Write a line at (x, y), at most `max_w` cells, never outside the buffer.
pub(super) fn put_line(buf: &mut Buffer, x: u16, y: u16, line: &Line, max_w: u16) {
    let a = *buf.area();
    if y < a.top() || y >= a.bottom() || x < a.left() || x >= a.right() || max_w == 0 {
        return;
    }
    buf.set_line(x, y, line, max_w);
}

/// Greedy word wrap to `w` cells (a word longer than `w` gets a line of its own).
pub(super) fn wrap(text: &str, w: u16) -> Vec<String> {
    let mut lines = Vec::new();
    let mut cur = String::new();
    // A word longer than the line (a path) is broken into pieces of the line's width.
    let pieces = text.split_whitespace().flat_map(|word| {
        let mut parts = Vec::new();
        let mut part = String::new();
        for ch in word.chars() {
            if w > 0 && width(&part) + width(&ch.to_string()) > w {
                parts.push(std::mem::take(&mut part));
            }
            part.push(ch);
        }
        parts.push(part);
        parts
    });
    for word in pieces {
        let candidate = if cur.is_empty() {
            word.to_string()
        } else {
            format!("{cur} {word}")
        };
        if width(&candidate) <= w || cur.is_empty() {
            cur = candidate;
        } else {
            lines.push(std::mem::take(&mut cur));
            cur = word.to_string();
        }
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    lines
}

/// `fields` joined by `sep` into lines of at most `w` cells, a new line where the next field
/// would not fit, so no field is ever split or cut (a field wider than `w` is wrapped at its
/// spaces by [`wrap`]).
pub(super) fn pack(fields: &[&str], sep: &str, w: u16) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for field in fields {
        let candidate = if cur.is_empty() {
            field.to_string()
        } else {
            format!("{cur}{sep}{field}")
        };
        if width(&candidate) <= w {
            cur = candidate;
            continue;
        }
        if !cur.is_empty() {
            lines.push(std::mem::take(&mut cur));
        }
        if width(field) <= w {
            cur = field.to_string();
        } else {
            lines.extend(wrap(field, w));
        }
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    lines
}

pub use rubscope::session::params::fixed;

/// Text centred in `area` (one line, truncated), on its middle row.
pub(super) fn centred(buf: &mut Buffer, area: Rect, text: &str, style: Style) {
    if area.is_empty() {
        return;
    }
    let w = width(text).min(area.width);
    let x = area.x + (area.width - w) / 2;
    put(
        buf,
        x,
        area.y + area.height / 2,
        text,
        area.width - (x - area.x),
        style,
    );
}

impl Plot<'_> {
    fn geometry(&self, area: Rect) -> Geometry {
        let (dx, dy) = dots(self.palette.marker);
        let no_axes = Geometry {
            canvas: area,
            y_labels: Vec::new(),
            x_labels: Vec::new(),
            label_w: 0,
            axes: false,
        };
        if area.width < 12 || area.height < 5 {
            return no_axes;
        }
        let rows = area.height - 2;
        // y ticks: distinct rows, a free row between labels when there is room.
        let gap = if rows >= 7 { 2 } else { 1 };
        let y = self.y;
        let y_rows = |ticks: &[f64]| -> Option<Vec<u16>> {
            let rs: Option<Vec<u16>> = ticks
                .iter()
                .map(|&v| cell_of(v, y.bounds, rows, dy, true))
                .collect();
            let rs = rs?;
            // Values ascend, rows descend.
            rs.windows(2).all(|w| w[0] >= w[1] + gap).then_some(rs)
        };
        let y_labels = choose(self.y, |ticks, step| {
            y_rows(ticks).map(|rs| {
                rs.into_iter()
                    .zip(ticks)
                    .map(|(r, &v)| (r, format_tick(v, step, y.log)))
                    .collect::<Vec<_>>()
            })
        })
        .unwrap_or_default();
        let title_w = width(self.y.title);
        let mut label_w = y_labels.iter().map(|(_, s)| width(s)).max().unwrap_or(0);
        label_w = label_w.max(title_w).max(width(self.x.title));
        if let Some((_, s)) = y_labels.iter().find(|(r, _)| *r == 0)
            && title_w > 0
        {
            label_w = label_w.max(title_w + 1 + width(s));
        }
        if label_w + 1 + 6 > area.width {
            return no_axes;
        }
        let canvas = Rect {
            x: area.x + label_w + 1,
            y: area.y,
            width: area.width - label_w - 1,
            height: rows,
        };
        // x labels: centred on their column, inside [axis column, right edge), apart by a space.
        let x = self.x;
        let lo_x = canvas.x - 1;
        let hi_x = area.right();
        let x_spans = |ticks: &[f64], step: f64| -> Option<Vec<(u16, String)>> {
            let mut end = lo_x;
            let mut out = Vec::with_capacity(ticks.len());
            for &v in ticks {
                let col = cell_of(v, x.bounds, canvas.width, dx, false)?;
                let s = format_tick(v, step, x.log);
                let w = width(&s);
                let centre = canvas.x + col;
                let start = centre
                    .saturating_sub(w / 2)
                    .max(lo_x)
                    .min(hi_x.saturating_sub(w));
                if start < end || start < lo_x {
                    return None;
                }
                end = start + w + 1;
                out.push((col, s));
            }
            Some(out)
        };
        let x_labels = choose(self.x, |ticks, step| x_spans(ticks, step)).unwrap_or_default();
        Geometry {
            canvas,
            y_labels,
            x_labels,
            label_w,
            axes: true,
        }
    }

    /// The rectangle the data is drawn in when the plot fills `area`.
    pub fn canvas_area(&self, area: Rect) -> Rect {
        self.geometry(area).canvas
    }

    /// Draw the axes and the canvas (with `paint`, then the cursor on top); returns the canvas
    /// rectangle.
    pub fn render<F: Fn(&mut Context)>(&self, area: Rect, buf: &mut Buffer, paint: F) -> Rect {
        let area = area.intersection(*buf.area());
        if area.is_empty() {
            return area;
        }
        let g = self.geometry(area);
        let c = g.canvas;
        let pal = self.palette;
        let cursor_colour = pal.ink(ACCENT);
        let [y_lo, y_hi] = self.y.bounds;
        Canvas::default()
            .x_bounds(self.x.bounds)
            .y_bounds(self.y.bounds)
            .marker(pal.marker)
            .paint(|ctx| {
                paint(ctx);
                if let Some(x) = self.cursor
                    && pal.color
                {
                    ctx.layer();
                    ctx.draw(&canvas::Line::new(x, y_lo, x, y_hi, cursor_colour));
                }
            })
            .render(c, buf);
        // Without colour a braille cursor line would read as data: a column of `│` instead.
        if !pal.color
            && let Some(col) = self
                .cursor
                .and_then(|x| cell_of(x, self.x.bounds, c.width, dots(pal.marker).0, false))
        {
            for row in 0..c.height {
                put(buf, c.x + col, c.y + row, CURSOR_LINE, 1, Style::default());
            }
        }
        if !g.axes {
            return c;
        }
        let (dx, _) = dots(pal.marker);
        let axis_x = c.x - 1;
        let axis_y = c.bottom();
        let plain = Style::default();
        for r in 0..c.height {
            let tick = g.y_labels.iter().any(|(row, _)| *row == r);
            put(buf, axis_x, c.y + r, if tick { "┤" } else { "│" }, 1, plain);
        }
        for (r, s) in &g.y_labels {
            let w = width(s);
            put(
                buf,
                area.x + g.label_w.saturating_sub(w),
                c.y + r,
                s,
                w,
                plain,
            );
        }
        put(
            buf,
            area.x,
            c.y,
            self.y.title,
            g.label_w,
            plain.add_modifier(Modifier::BOLD),
        );
        put(buf, axis_x, axis_y, "└", 1, plain);
        for col in 0..c.width {
            put(buf, c.x + col, axis_y, "─", 1, plain);
        }
        for (col, _) in &g.x_labels {
            put(buf, c.x + col, axis_y, "┴", 1, plain);
        }
        if let Some(col) = self
            .cursor
            .and_then(|x| cell_of(x, self.x.bounds, c.width, dx, false))
        {
            let style = pal.fg(ACCENT).add_modifier(Modifier::BOLD);
            put(buf, c.x + col, axis_y, "▲", 1, style);
        }
        let label_y = axis_y + 1;
        let tw = width(self.x.title);
        put(
            buf,
            area.x + g.label_w.saturating_sub(tw),
            label_y,
            self.x.title,
            g.label_w,
            plain.add_modifier(Modifier::BOLD),
        );
        for (col, s) in &g.x_labels {
            let w = width(s);
            let start = (c.x + col)
                .saturating_sub(w / 2)
                .max(axis_x)
                .min(area.right().saturating_sub(w));
            put(buf, start, label_y, s, w, plain);
        }
        c
    }
}

/// The finest ticks of `axis` that `layout` accepts (it returns None when labels collide),
/// preferring three or more; `layout` gets the tick values and the step.
fn choose<T>(axis: Axis, layout: impl Fn(&[f64], f64) -> Option<Vec<T>>) -> Option<Vec<T>> {
    let [lo, hi] = axis.bounds;
    let candidates = steps(hi - lo, axis.log);
    for min_count in [3, 2, 1] {
        for &step in &candidates {
            let Some(t) = ticks(lo, hi, step) else {
                continue;
            };
            if t.len() < min_count {
                continue;
            }
            if let Some(out) = layout(&t, step) {
                return Some(out);
            }
        }
    }
    None
}

/// A polyline through borrowed points, each mapped by `map` (None breaks the line), so data can
/// be drawn transformed (e.g. log10) without copying it.
pub(super) struct Polyline<'a, M> {
    pub coords: &'a [(f64, f64)],
    pub map: M,
    pub color: Color,
}

impl<M: Fn((f64, f64)) -> Option<(f64, f64)>> Shape for Polyline<'_, M> {
    fn draw(&self, painter: &mut Painter) {
        let mut prev: Option<(f64, f64)> = None;
        for &p in self.coords {
            let q = (self.map)(p).filter(|(x, y)| x.is_finite() && y.is_finite());
            match (prev, q) {
                (Some(a), Some(b)) => {
                    canvas::Line::new(a.0, a.1, b.0, b.1, self.color).draw(painter);
                }
                (None, Some(b)) => {
                    if let Some((x, y)) = painter.get_point(b.0, b.1) {
                        painter.paint(x, y, self.color);
                    }
                }
                _ => {}
            }
            prev = q;
        }
    }
}

/// The identity map for [`Polyline`].
pub(super) fn same(p: (f64, f64)) -> Option<(f64, f64)> {
    Some(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(format_tick(2.0, 1.0, false), "2");
        assert_eq!(format_tick(3.5, 0.5, false), "3.5");
        assert_eq!(format_tick(0.25, 0.25, false), "0.25");
        assert_eq!(format_tick(-0.0, 0.5, false), "0");
        assert_eq!(format_tick(1.0, 0.25, false), "1");
        assert_eq!(format_tick(-0.1, 0.1, false), "-0.1");
        assert_eq!(format_tick(20.0, 10.0, false), "20");
        assert_eq!(format_tick(-3.0, 1.0, true), "1e-3");
        assert_eq!(format_tick(0.0, 1.0, true), "1");
        assert_eq!(format_tick(200000.0, 100000.0, false), "2e5");
    }

    #[test]
    fn ticks_are_nice_and_few() {
        let t = ticks(2.0, 6.5, 1.0).unwrap_or_default();
        assert_eq!(t, vec![2.0, 3.0, 4.0, 5.0, 6.0]);
        assert!(ticks(0.0, 100.0, 1.0).is_none());
        let axis = Axis::new("ω", 2.0, 6.5);
        let got = choose(axis, |t, _| Some(t.to_vec())).unwrap_or_default();
        assert!((3..=6).contains(&got.len()), "{got:?}");
    }

    #[test]
    fn degenerate_bounds_are_widened() {
        let [lo, hi] = sane_bounds(1.0, 1.0);
        assert!(lo < 1.0 && hi > 1.0);
        let [lo, hi] = sane_bounds(f64::NAN, f64::INFINITY);
        assert!(lo < hi);
    }
}
