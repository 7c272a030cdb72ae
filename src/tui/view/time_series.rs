//! The Time series face of the analysis panel: x(t), y(t), r(t) and θ̇(t) = (x ẏ − y ẋ)/r² as
//! stacked braille strips over one shared t axis in forcing periods, the contact intervals
//! shaded — a background band across the strips with colour, and always a row of marks under
//! them — from [`rubscope::figure::time_series::time_series`], the window `figure time` draws.
//!
//! ```text
//!  x  0.62 │⠀⠀⡠⠊⠉⠢⡀⠀⠀⠀⡠⠊⠉⠢     each strip: name and top value, bottom value below
//!    −0.62 │⠔⠁⠀⠀⠀⠈⠢⣀⠔⠁⠀⠀⠀
//!  r   1.1 │⠉⠒⠒⠤⠤⠔⠒⠉⠉⠒⠒⠤     r = 1 and θ̇ = 0 as faint reference lines
//!  contact │  ━━━     ━━━    the contact intervals, one mark a column they touch
//!          └────┴────┴────
//!  t/T     0    1    2
//! ```
//!
//! A column is marked in contact when any interval overlaps it, so an impact shorter than a
//! column still shows. With fewer rows than traces, r and θ̇ are kept first.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::widgets::Widget;
use ratatui::widgets::canvas::{self, Canvas};

use super::plot::{self, ACCENT, DOWN, FAINT, Palette, Polyline, SERIES, UP, same};
use rubscope::figure::time_series::{TimeSeries, Trace};

/// The background of the contact band (with colour).
pub(super) const BAND: Color = Color::DarkGray;
/// The glyph of the contact row.
pub(super) const CONTACT_MARK: &str = "━";
/// The contact row's label.
const CONTACT: &str = "contact";

/// The colour of a trace.
fn ink(trace: Trace) -> Color {
    match trace {
        Trace::X => UP,
        Trace::Y => DOWN,
        Trace::R => SERIES,
        Trace::ThetaDot => ACCENT,
    }
}

/// A value in at most five cells: 0.62, −1.3, 12, 2e3.
fn value(v: f64) -> String {
    let s = match v.abs() {
        a if a >= 1000.0 => format!("{v:.0e}"),
        a if a >= 10.0 => format!("{v:.0}"),
        a if a >= 1.0 => format!("{v:.1}"),
        _ => format!("{v:.2}"),
    };
    if s == "-0.00" || s == "-0.0" {
        "0".into()
    } else {
        s
    }
}

/// Which traces fit in `rows` strip rows (one row each at least), in stacking order.
fn shown(rows: u16) -> Vec<Trace> {
    let keep: &[Trace] = match rows {
        0 => &[],
        1 => &[Trace::R],
        2 => &[Trace::R, Trace::ThetaDot],
        3 => &[Trace::X, Trace::R, Trace::ThetaDot],
        _ => &Trace::ALL,
    };
    keep.to_vec()
}

/// The canvas columns (from the canvas's left) that a contact interval overlaps.
pub(super) fn contact_columns(
    ts: &TimeSeries,
    width: u16,
    marker: ratatui::symbols::Marker,
) -> Vec<u16> {
    let bounds = [0.0, ts.periods.max(1e-9)];
    let (dx, _) = plot::dots(marker);
    let col = |t: f64| plot::cell_of(t.clamp(bounds[0], bounds[1]), bounds, width, dx, false);
    let mut cols: Vec<u16> = ts
        .contact
        .iter()
        .filter_map(|&(a, b)| Some(col(a)?..=col(b)?))
        .flatten()
        .collect();
    cols.sort_unstable();
    cols.dedup();
    cols
}

/// Draw the time series in `area` (the analysis panel's inside).
pub(super) fn render(ts: &TimeSeries, pal: Palette, area: Rect, buf: &mut Buffer) {
    if ts.samples.is_empty() {
        plot::centred(buf, area, "no samples of the orbit", pal.dim());
        return;
    }
    // Rows: the strips, the contact row, the axis line and its labels.
    let strip_rows = area.height.saturating_sub(3);
    let traces = shown(strip_rows);
    let label_w = traces
        .iter()
        .map(|&t| {
            let (lo, hi) = ts.range(t);
            plot::width(t.name()) + 1 + plot::width(&value(lo)).max(plot::width(&value(hi)))
        })
        .chain([plot::width(CONTACT)])
        .max()
        .unwrap_or(0);
    if traces.is_empty() || area.width < label_w + 8 {
        plot::centred(buf, area, "too small for the time series", pal.dim());
        return;
    }
    let canvas_x = area.x + label_w + 1;
    let canvas_w = area.right() - canvas_x;
    let band = contact_columns(ts, canvas_w, pal.marker);
    let n = traces.len() as u16;
    let mut y = area.y;
    for (i, &trace) in traces.iter().enumerate() {
        let rows = strip_rows / n + u16::from((i as u16) < strip_rows % n);
        let strip = Rect::new(canvas_x, y, canvas_w, rows);
        draw_strip(ts, trace, pal, strip, buf);
        labels(ts, trace, area.x, label_w, strip, buf);
        if pal_has_colour(pal) {
            for &c in &band {
                for r in 0..rows {
                    if let Some(cell) = buf.cell_mut((canvas_x + c, y + r)) {
                        cell.set_bg(BAND);
                    }
                }
            }
        }
        y += rows;
    }
    let plain = Style::default();
    plot::put(buf, area.x, y, CONTACT, label_w, pal.dim());
    for &c in &band {
        let style = pal.fg(ACCENT).add_modifier(Modifier::BOLD);
        plot::put(buf, canvas_x + c, y, CONTACT_MARK, 1, style);
    }
    for r in area.y..=y {
        plot::put(buf, canvas_x - 1, r, "│", 1, plain);
    }
    time_axis(ts, pal, area, canvas_x, canvas_w, y + 1, buf);
}

/// Whether the palette draws colour (its inks are not the terminal's default).
fn pal_has_colour(pal: Palette) -> bool {
    pal.ink(UP) != Color::Reset
}

/// One trace as a braille strip, its reference value (r = 1, θ̇ = 0) as a faint line under it.
fn draw_strip(ts: &TimeSeries, trace: Trace, pal: Palette, strip: Rect, buf: &mut Buffer) {
    let (lo, hi) = ts.range(trace);
    let points = ts.points(trace);
    let t1 = ts.periods.max(1e-9);
    Canvas::default()
        .x_bounds([0.0, t1])
        .y_bounds([lo, hi])
        .marker(pal.marker)
        .paint(|ctx| {
            if let Some(v) = trace.reference() {
                ctx.draw(&canvas::Line::new(0.0, v, t1, v, pal.ink(FAINT)));
                ctx.layer();
            }
            ctx.draw(&Polyline {
                coords: &points,
                map: same,
                color: pal.ink(ink(trace)),
            });
        })
        .render(strip, buf);
}

/// The strip's name and top value on its first row, its bottom value on its last.
fn labels(ts: &TimeSeries, trace: Trace, x: u16, w: u16, strip: Rect, buf: &mut Buffer) {
    let (lo, hi) = ts.range(trace);
    let bold = Style::default().add_modifier(Modifier::BOLD);
    plot::put(buf, x, strip.y, trace.name(), w, bold);
    let right = |s: &str, row: u16, buf: &mut Buffer| {
        let sw = plot::width(s);
        plot::put(buf, x + w.saturating_sub(sw), row, s, sw, Style::default());
    };
    let top = value(hi);
    if plot::width(&top) + 2 <= w {
        right(&top, strip.y, buf);
    }
    if strip.height >= 2 {
        right(&value(lo), strip.bottom() - 1, buf);
    }
}

/// The shared t axis: ticks at whole periods, "t/T" under the label column.
fn time_axis(
    ts: &TimeSeries,
    pal: Palette,
    area: Rect,
    canvas_x: u16,
    canvas_w: u16,
    y: u16,
    buf: &mut Buffer,
) {
    if y >= area.bottom() {
        return;
    }
    let plain = Style::default();
    plot::put(buf, canvas_x - 1, y, "└", 1, plain);
    for c in 0..canvas_w {
        plot::put(buf, canvas_x + c, y, "─", 1, plain);
    }
    let bounds = [0.0, ts.periods.max(1e-9)];
    let (dx, _) = plot::dots(pal.marker);
    let label_y = y + 1;
    let bold = plain.add_modifier(Modifier::BOLD);
    plot::put(buf, area.x, label_y, "t/T", canvas_x - area.x, bold);
    let mut end = canvas_x.saturating_sub(1);
    // Whole periods (the window's length is a whole number up to rounding).
    for k in 0..=(ts.periods + 1e-6).floor() as u32 {
        let Some(col) = plot::cell_of(f64::from(k).min(bounds[1]), bounds, canvas_w, dx, false)
        else {
            continue;
        };
        plot::put(buf, canvas_x + col, y, "┴", 1, plain);
        let s = k.to_string();
        let sw = plot::width(&s);
        let start = (canvas_x + col)
            .saturating_sub(sw / 2)
            .min(area.right().saturating_sub(sw));
        if start >= end && label_y < area.bottom() {
            plot::put(buf, start, label_y, &s, sw, plain);
            end = start + sw + 1;
        }
    }
}
