//! Drawing a [`Figure`] as SVG with plotters' SVG backend: the layout (panels on a grid over the
//! caption), boxed axes with inward major and minor ticks on all four sides, tick labels with
//! consistent decimals (decades as 10ⁿ on log axes), the series (clipped to the plot and thinned
//! to what the canvas shows), and a legend inside the plot.

use std::collections::HashSet;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::element::{Circle, DashedPathElement, PathElement, Polygon, Rectangle, Text};
use plotters::prelude::{DrawingArea, IntoDrawingArea, SVGBackend};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{
    Color, FontDesc, FontFamily, FontStyle, FontTransform, RGBColor, ShapeStyle, TextStyle, WHITE,
};

use super::scale;
use super::thin::{thin_path, thin_scatter};
use super::{Axis, Drawn, Figure, FigureError, LegendAt, Mark, Marker, Panel, Rgb, Scale};

/// The font family named in the SVG: the embedded DejaVu Sans where it is rendered (PNG), and
/// the viewer's sans-serif where DejaVu Sans is not installed.
pub(super) const FAMILY: &str = "DejaVu Sans, sans-serif";

// Font sizes in plotters' units (the SVG's font-size is this / 1.24).
// At 0.1 mm a unit: ticks 8 pt, axis labels 9.5 pt, legend 7.5 pt, caption 7 pt.
const TICK_FONT: f64 = 36.0;
const LABEL_FONT: f64 = 42.0;
const TITLE_FONT: f64 = 40.0;
const LEGEND_FONT: f64 = 33.0;
const CAPTION_FONT: f64 = 31.0;

const MAJOR_TICK: i32 = 14;
const MINOR_TICK: i32 = 7;
const FRAME_WIDTH: u32 = 2;
/// Space between tick labels and the frame, axis labels and tick labels.
const GAP: i32 = 10;
/// Outer padding of a panel's cell and of the caption.
const PAD: i32 = 16;

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

fn err(e: impl std::fmt::Display) -> FigureError {
    FigureError(format!("cannot draw the figure: {e}"))
}

/// Make the embedded font known to plotters' text measurement (once per process).
fn register_font() -> Result<(), FigureError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, super::raster::font_data())
            .is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(FigureError("the embedded font cannot be read".into()))
    }
}

fn font(size: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::Name(FAMILY), size, FontStyle::Normal)
}

fn text_style(size: f64, h: HPos, v: VPos) -> TextStyle<'static> {
    TextStyle::from(font(size))
        .color(&RGBColor(0, 0, 0))
        .pos(Pos::new(h, v))
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// Width and height of `text` in canvas units.
fn measure(area: &Area, text: &str, size: f64) -> (i32, i32) {
    area.estimate_text_size(text, &TextStyle::from(font(size)))
        .map(|(w, h)| (w as i32, h as i32))
        .unwrap_or((
            (text.chars().count() as f64 * size * 0.5) as i32,
            size as i32,
        ))
}

/// A rectangle in canvas units.
#[derive(Clone, Copy, Debug)]
struct Rect {
    x0: i32,
    y0: i32,
    x1: i32,
    y1: i32,
}

impl Rect {
    fn w(&self) -> f64 {
        f64::from(self.x1 - self.x0)
    }
    fn h(&self) -> f64 {
        f64::from(self.y1 - self.y0)
    }
}

/// One tick of an axis: where (drawing coordinates) and its label.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Tick {
    pub at: f64,
    pub label: String,
}

/// The major ticks (labelled) and minor ticks of an axis over `(lo, hi)` in drawing
/// coordinates, about `target` major ticks.
pub(super) fn ticks(axis: &Axis, target: usize) -> (Vec<Tick>, Vec<f64>) {
    let (lo, hi) = axis.draw_range();
    let eps = (hi - lo) * 1e-9;
    match axis.scale {
        Scale::Linear => {
            let raw = (hi - lo) / target.max(1) as f64;
            let mag = 10f64.powf(raw.log10().floor());
            let (mantissa, minors) = [(1.0, 5), (2.0, 4), (2.5, 5), (5.0, 5), (10.0, 5)]
                .into_iter()
                .find(|(m, _)| m * mag >= raw * (1.0 - 1e-9))
                .unwrap_or((10.0, 5));
            let step = mantissa * mag;
            let mut decimals = (-step.log10().floor()).max(0.0) as usize;
            if mantissa == 2.5 && step < 10.0 {
                decimals += 1;
            }
            let (first, last) = scale::multiples(lo, hi, step);
            let (first, last) = (first as i64, last as i64);
            let major: Vec<Tick> = (first..=last)
                .map(|k| {
                    let at = k as f64 * step;
                    Tick {
                        at,
                        label: number(at, decimals),
                    }
                })
                .collect();
            let minor_step = step / f64::from(minors);
            let (mfirst, mlast) = scale::multiples(lo, hi, minor_step);
            let (mfirst, mlast) = (mfirst as i64, mlast as i64);
            let minor = (mfirst..=mlast)
                .filter(|k| k.rem_euclid(i64::from(minors)) != 0)
                .map(|k| k as f64 * minor_step)
                .collect();
            (major, minor)
        }
        Scale::Log10 => {
            let first = (lo - eps).ceil() as i64;
            let last = (hi + eps).floor() as i64;
            let decades = (first..=last).count();
            let every = if decades > 8 { 2 } else { 1 };
            let mut major: Vec<Tick> = (first..=last)
                .filter(|k| k.rem_euclid(every) == 0)
                .map(|k| Tick {
                    at: k as f64,
                    label: format!("10{}", superscript(k)),
                })
                .collect();
            let mut minor = Vec::new();
            for k in (first - 1)..=last {
                for m in 2..=9 {
                    let at = k as f64 + f64::from(m).log10();
                    if at >= lo - eps && at <= hi + eps {
                        minor.push(at);
                    }
                }
            }
            if major.len() < 2 {
                // Less than a decade or two: label 2× and 5× as plain numbers too.
                for &at in &minor {
                    let v = 10f64.powf(at);
                    let m = (v / 10f64.powf(at.floor())).round();
                    if m == 2.0 || m == 5.0 {
                        let decimals = (-at.floor()).max(0.0) as usize;
                        major.push(Tick {
                            at,
                            label: number(v, decimals),
                        });
                    }
                }
                major.sort_by(|a, b| a.at.total_cmp(&b.at));
            }
            (major, minor)
        }
    }
}

/// `v` with `decimals` decimals and a typographic minus.
fn number(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    let s = if s
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    };
    s.replace('-', "−")
}

fn superscript(k: i64) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if k < 0 {
        s.push('⁻');
    }
    for c in k.unsigned_abs().to_string().chars() {
        s.push(DIGITS[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

/// Draw the figure; the SVG text and what was drawn.
pub(super) fn svg(figure: &Figure) -> Result<(String, Drawn), FigureError> {
    register_font()?;
    let figure = &drawable(figure);
    let (w, h) = figure.size;
    if w < 100 || h < 100 || w > 20_000 || h > 20_000 {
        return Err(FigureError(format!(
            "a figure is 100 to 20000 units on each side (got {w}×{h})"
        )));
    }
    let mut out = String::new();
    let mut drawn = Drawn::default();
    {
        let root = SVGBackend::with_string(&mut out, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (w, h) = (w as i32, h as i32);
        // Caption lines, wrapped to the width.
        let lines: Vec<String> = figure
            .caption
            .iter()
            .flat_map(|l| wrap(&root, l, CAPTION_FONT, w - 2 * PAD))
            .collect();
        let line_h = (CAPTION_FONT * 1.05) as i32;
        let caption_h = if lines.is_empty() {
            0
        } else {
            lines.len() as i32 * line_h + 2 * PAD
        };
        let body_h = h - caption_h;
        let columns = figure.columns.max(1);
        let rows = figure.panels.len().div_ceil(columns).max(1);
        let (cw, ch) = (w / columns as i32, body_h / rows as i32);
        for (i, panel) in figure.panels.iter().enumerate() {
            let (r, c) = ((i / columns) as i32, (i % columns) as i32);
            let cell = Rect {
                x0: c * cw,
                y0: r * ch,
                x1: (c + 1) * cw,
                y1: (r + 1) * ch,
            };
            drawn.counts.push(draw_panel(&root, panel, cell)?);
        }
        let style = text_style(CAPTION_FONT, HPos::Left, VPos::Top);
        for (k, line) in lines.iter().enumerate() {
            root.draw(&Text::new(
                line.clone(),
                (PAD, body_h + PAD + k as i32 * line_h),
                style.clone(),
            ))
            .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    // The physical size: a unit is 0.1 mm.
    let (mm_w, mm_h) = (f64::from(w) / 10.0, f64::from(h) / 10.0);
    let header = format!("<svg width=\"{w}\" height=\"{h}\"");
    let sized = format!("<svg width=\"{mm_w:.1}mm\" height=\"{mm_h:.1}mm\"");
    Ok((out.replacen(&header, &sized, 1), drawn))
}

/// Whether `c` may not be drawn as it is: a control character (C0, DEL, C1: not allowed in
/// XML 1.0 apart from tab and line ends, and never meant as a glyph) or a bidirectional
/// formatting character (U+061C, U+200E–U+200F, U+202A–U+202E, U+2066–U+2069), which would
/// reorder the text around it.
fn undrawable(c: char) -> bool {
    c.is_control()
        || matches!(c, '\u{061C}' | '\u{200E}' | '\u{200F}' | '\u{202A}'..='\u{202E}' | '\u{2066}'..='\u{2069}')
}

/// `text` with every [`undrawable`] character shown as U+FFFD (so that something visibly was
/// there); `<`, `&` and quotes are escaped by the SVG backend.
pub(super) fn drawable_text(text: &str) -> String {
    text.chars()
        .map(|c| if undrawable(c) { '\u{FFFD}' } else { c })
        .collect()
}

/// `figure` with every text it draws (caption, titles, axis labels, legend entries) made
/// [`drawable_text`].
fn drawable(figure: &Figure) -> Figure {
    let mut f = figure.clone();
    for line in &mut f.caption {
        *line = drawable_text(line);
    }
    for p in &mut f.panels {
        p.title = drawable_text(&p.title);
        p.x.label = drawable_text(&p.x.label);
        p.y.label = drawable_text(&p.y.label);
        for s in &mut p.series {
            if let Some(l) = &mut s.label {
                *l = drawable_text(l);
            }
        }
    }
    f
}

/// `text` in lines no wider than `width`, broken at spaces.
fn wrap(area: &Area, text: &str, size: f64, width: i32) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if !line.is_empty() && measure(area, &candidate, size).0 > width {
            lines.push(std::mem::take(&mut line));
            line = word.to_string();
        } else {
            line = candidate;
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// Map drawing coordinates to the canvas inside `plot`.
struct Map {
    plot: Rect,
    x: (f64, f64),
    y: (f64, f64),
}

impl Map {
    fn x(&self, v: f64) -> f64 {
        f64::from(self.plot.x0) + (v - self.x.0) / (self.x.1 - self.x.0) * self.plot.w()
    }
    fn y(&self, v: f64) -> f64 {
        f64::from(self.plot.y1) - (v - self.y.0) / (self.y.1 - self.y.0) * self.plot.h()
    }
    fn inside(&self, (x, y): (f64, f64)) -> bool {
        let p = self.plot;
        x >= f64::from(p.x0) - 0.5
            && x <= f64::from(p.x1) + 0.5
            && y >= f64::from(p.y0) - 0.5
            && y <= f64::from(p.y1) + 0.5
    }
    fn clamp(&self, (x, y): (f64, f64)) -> (f64, f64) {
        let p = self.plot;
        (
            x.clamp(f64::from(p.x0), f64::from(p.x1)),
            y.clamp(f64::from(p.y0), f64::from(p.y1)),
        )
    }
}

fn px((x, y): (f64, f64)) -> (i32, i32) {
    (x.round() as i32, y.round() as i32)
}

/// Where a panel's plot goes in its cell and its ticks, for axes `x` and `y`.
struct PanelLayout {
    xt: Vec<Tick>,
    xminor: Vec<f64>,
    yt: Vec<Tick>,
    yminor: Vec<f64>,
    plot: Rect,
    tick_h: i32,
}

fn layout(root: &Area, x: &Axis, y: &Axis, cell: Rect) -> Result<PanelLayout, FigureError> {
    let width = f64::from(cell.x1 - cell.x0);
    let height = f64::from(cell.y1 - cell.y0);
    let (xt, xminor) = ticks(x, (width / 170.0).round().clamp(3.0, 10.0) as usize);
    let (yt, yminor) = ticks(y, (height / 120.0).round().clamp(3.0, 8.0) as usize);
    let label_w = yt
        .iter()
        .map(|t| measure(root, &t.label, TICK_FONT).0)
        .max()
        .unwrap_or(0);
    let (_, tick_h) = measure(root, "0123456789", TICK_FONT);
    let (_, label_h) = measure(root, "Mg(ω)", LABEL_FONT);
    let (_, title_h) = measure(root, "Mg(ω)", TITLE_FONT);
    // The last x tick label is centred on the right edge: room for its half.
    let right = xt
        .last()
        .map_or(0, |t| measure(root, &t.label, TICK_FONT).0 / 2)
        .max(14);
    let plot = Rect {
        x0: cell.x0 + PAD + label_h + GAP + label_w + GAP,
        y0: cell.y0 + PAD + title_h + GAP,
        x1: cell.x1 - PAD - right,
        y1: cell.y1 - PAD - label_h - GAP - tick_h - GAP,
    };
    if plot.x1 - plot.x0 < 40 || plot.y1 - plot.y0 < 40 {
        return Err(FigureError("the figure is too small for its panels".into()));
    }
    Ok(PanelLayout {
        xt,
        xminor,
        yt,
        yminor,
        plot,
        tick_h,
    })
}

/// `x` and `y` widened about their centres so that a data unit is as long across as up on
/// `plot`: with s = max(Δx / w, Δy / h), the ranges become s·w and s·h (linear axes only; a log
/// axis is returned as it is).
fn equal_scale(x: &Axis, y: &Axis, plot: Rect) -> (Axis, Axis) {
    if x.scale != Scale::Linear || y.scale != Scale::Linear {
        return (x.clone(), y.clone());
    }
    let ((x0, x1), (y0, y1)) = (x.draw_range(), y.draw_range());
    let s = ((x1 - x0) / plot.w()).max((y1 - y0) / plot.h());
    let widen = |a: &Axis, (lo, hi): (f64, f64), len: f64| {
        let (mid, half) = (0.5 * (lo + hi), 0.5 * s * len);
        Axis::linear(a.label.clone(), mid - half, mid + half)
    };
    (widen(x, (x0, x1), plot.w()), widen(y, (y0, y1), plot.h()))
}

/// A panel's axes as drawn and its layout.
type Fitted = (Axis, Axis, PanelLayout);

/// The axes (widened to one scale for an equal-scale panel) and the layout of `panel` in `cell`.
fn fit(root: &Area, panel: &Panel, cell: Rect) -> Result<Fitted, FigureError> {
    let (mut xa, mut ya) = (panel.x.clone(), panel.y.clone());
    let mut lay = layout(root, &xa, &ya, cell)?;
    if panel.equal_scale {
        // The ranges depend on the plot's shape, the plot's margins on the tick labels of the
        // ranges: until the plot stops moving (the labels settle at once in practice).
        for _ in 0..4 {
            let before = lay.plot;
            (xa, ya) = equal_scale(&panel.x, &panel.y, before);
            lay = layout(root, &xa, &ya, cell)?;
            if (lay.plot.x0, lay.plot.y0, lay.plot.x1, lay.plot.y1)
                == (before.x0, before.y0, before.x1, before.y1)
            {
                break;
            }
        }
    }
    Ok((xa, ya, lay))
}

/// The side of a square of the canvas in which [`occupancy`] records what is drawn.
const OCCUPANCY_CELL: f64 = 6.0;

/// The squares of the canvas ([`OCCUPANCY_CELL`] units a side) that the series of `panel`
/// draw into on `map`: every square a line passes through (its segments sampled at a third of
/// a square), every square under a marker.
fn occupancy(panel: &Panel, xa: &Axis, ya: &Axis, map: &Map) -> HashSet<(i32, i32)> {
    let mut cells = HashSet::new();
    let key = |(x, y): (f64, f64)| {
        (
            (x / OCCUPANCY_CELL).floor() as i32,
            (y / OCCUPANCY_CELL).floor() as i32,
        )
    };
    for s in &panel.series {
        let canvas: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter_map(|&(x, y)| Some((map.x(xa.to_draw(x)?), map.y(ya.to_draw(y)?))))
            .collect();
        let (line, marker) = parts(s.mark);
        if line.is_some() {
            let clamped: Vec<(f64, f64)> = canvas.iter().map(|&p| map.clamp(p)).collect();
            for w in clamped.windows(2) {
                let (a, b) = (w[0], w[1]);
                let steps = ((b.0 - a.0).hypot(b.1 - a.1) * 3.0 / OCCUPANCY_CELL).ceil() as usize;
                for k in 0..=steps.min(100_000) {
                    let t = if steps == 0 {
                        0.0
                    } else {
                        k as f64 / steps as f64
                    };
                    cells.insert(key((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))));
                }
            }
            if let [only] = clamped[..] {
                cells.insert(key(only));
            }
        }
        if let Some((_, radius)) = marker {
            let r = f64::from(radius.max(1));
            for &(x, y) in canvas.iter().filter(|&&p| map.inside(p)) {
                let ((i0, j0), (i1, j1)) = (key((x - r, y - r)), key((x + r, y + r)));
                for i in i0..=i1 {
                    for j in j0..=j1 {
                        cells.insert((i, j));
                    }
                }
            }
        }
    }
    cells
}

/// A line's (width, dashed).
type LinePart = (u32, bool);
/// A marker and its radius.
type MarkerPart = (Marker, u32);

/// The line and the marker a [`Mark`] draws.
fn parts(mark: Mark) -> (Option<LinePart>, Option<MarkerPart>) {
    match mark {
        Mark::Points { marker, radius } => (None, Some((marker, radius))),
        Mark::Line { width, dashed } => (Some((width, dashed)), None),
        Mark::LinePoints {
            width,
            marker,
            radius,
        } => (Some((width, false)), Some((marker, radius))),
    }
}

/// A legend inside the plot may cover at most this fraction of its box's squares of drawn
/// data; where every corner covers more, the legend goes outside the plot.
const LEGEND_MAX_COVER: f64 = 0.005;

/// Where the legend of a panel goes: the top-left corner of its box.
fn place_legend(
    root: &Area,
    panel: &Panel,
    cell: Rect,
    size: (i32, i32),
) -> Result<(Fitted, (i32, i32)), FigureError> {
    let (xa, ya, lay) = fit(root, panel, cell)?;
    let (bw, bh) = size;
    let map = Map {
        plot: lay.plot,
        x: xa.draw_range(),
        y: ya.draw_range(),
    };
    let cells = occupancy(panel, &xa, &ya, &map);
    let plot = lay.plot;
    let inset = 18;
    let corner = |at: LegendAt| {
        let x0 = match at {
            LegendAt::UpperLeft | LegendAt::LowerLeft => plot.x0 + inset,
            LegendAt::UpperRight | LegendAt::LowerRight => plot.x1 - inset - bw,
        };
        let y0 = match at {
            LegendAt::UpperLeft | LegendAt::UpperRight => plot.y0 + inset,
            LegendAt::LowerLeft | LegendAt::LowerRight => plot.y1 - inset - bh,
        };
        (x0, y0)
    };
    // The squares of drawn data under the box (with a margin of 8 units).
    let covered = |(x0, y0): (i32, i32)| {
        let lo = (
            (f64::from(x0 - 8) / OCCUPANCY_CELL).floor() as i32,
            (f64::from(y0 - 8) / OCCUPANCY_CELL).floor() as i32,
        );
        let hi = (
            (f64::from(x0 + bw + 8) / OCCUPANCY_CELL).floor() as i32,
            (f64::from(y0 + bh + 8) / OCCUPANCY_CELL).floor() as i32,
        );
        cells
            .iter()
            .filter(|c| c.0 >= lo.0 && c.0 <= hi.0 && c.1 >= lo.1 && c.1 <= hi.1)
            .count()
    };
    let box_cells = f64::from(bw + 16) * f64::from(bh + 16) / (OCCUPANCY_CELL * OCCUPANCY_CELL);
    let fits_inside = bw + 2 * inset <= plot.x1 - plot.x0 && bh + 2 * inset <= plot.y1 - plot.y0;
    let best = [
        panel.legend,
        LegendAt::UpperRight,
        LegendAt::UpperLeft,
        LegendAt::LowerRight,
        LegendAt::LowerLeft,
    ]
    .into_iter()
    .map(|at| (covered(corner(at)), corner(at)))
    .min_by_key(|c| c.0);
    if let Some((n, at)) = best
        && fits_inside
        && n as f64 <= LEGEND_MAX_COVER * box_cells
    {
        return Ok(((xa, ya, lay), at));
    }
    // Outside: to the right of the plot while the plot keeps most of its width, else below
    // the x axis's label.
    let right = Rect {
        x1: cell.x1 - bw - GAP,
        ..cell
    };
    if let Ok(fitted) = fit(root, panel, right)
        && f64::from(fitted.2.plot.x1 - fitted.2.plot.x0) >= 0.6 * plot.w()
    {
        let at = (right.x1, fitted.2.plot.y0);
        return Ok((fitted, at));
    }
    let below = Rect {
        y1: cell.y1 - bh - GAP,
        ..cell
    };
    let fitted = fit(root, panel, below)?;
    let at = (fitted.2.plot.x0, below.y1);
    Ok((fitted, at))
}

fn draw_panel(root: &Area, panel: &Panel, cell: Rect) -> Result<Vec<usize>, FigureError> {
    let legend_size = legend_size(root, panel);
    let ((xa, ya, lay), legend_at) = match legend_size {
        Some(size) => {
            let (fitted, at) = place_legend(root, panel, cell, size)?;
            (fitted, Some(at))
        }
        None => (fit(root, panel, cell)?, None),
    };
    let (xa, ya) = (&xa, &ya);
    let map = Map {
        plot: lay.plot,
        x: xa.draw_range(),
        y: ya.draw_range(),
    };

    // The data first, under the frame and ticks.
    let mut counts = Vec::with_capacity(panel.series.len());
    for s in &panel.series {
        counts.push(draw_series(root, s, xa, ya, &map)?);
    }

    // Frame, ticks on all four sides, tick labels left and below.
    draw_frame(root, lay.plot)?;
    draw_x_ticks(root, &lay, &map)?;
    draw_y_ticks(root, &lay, &map)?;

    // Axis labels and the title.
    draw_axis_labels(root, panel, cell, &lay)?;

    if let (Some(at), Some(size)) = (legend_at, legend_size) {
        legend(root, panel, at, size)?;
    }
    Ok(counts)
}

/// Draw one series on `map` (its line clamped to the plot and thinned, its markers inside the
/// plot thinned); how many vertices or markers were drawn.
fn draw_series(
    root: &Area,
    s: &super::Series,
    xa: &Axis,
    ya: &Axis,
    map: &Map,
) -> Result<usize, FigureError> {
    let colour = rgb(s.colour);
    let canvas: Vec<(f64, f64)> = s
        .points
        .iter()
        .filter_map(|&(x, y)| {
            let (x, y) = (xa.to_draw(x)?, ya.to_draw(y)?);
            Some((map.x(x), map.y(y)))
        })
        .collect();
    let mut count = 0;
    let (line, marker) = parts(s.mark);
    if let Some((width, dashed)) = line {
        let clamped: Vec<(f64, f64)> = canvas.iter().map(|&p| map.clamp(p)).collect();
        let kept: Vec<(i32, i32)> = thin_path(&clamped, 0.5)
            .into_iter()
            .map(|i| px(clamped[i]))
            .collect();
        let style = colour.stroke_width(width);
        if kept.len() >= 2 {
            count = kept.len();
            if dashed {
                root.draw(&DashedPathElement::new(kept, 14, 9, style))
                    .map_err(err)?;
            } else {
                root.draw(&PathElement::new(kept, style)).map_err(err)?;
            }
        }
    }
    if let Some((marker, radius)) = marker {
        let inside: Vec<(f64, f64)> = canvas.iter().copied().filter(|&p| map.inside(p)).collect();
        let kept = thin_scatter(&inside, 1.0);
        count = kept.len();
        for i in kept {
            draw_marker(root, px(inside[i]), marker, radius, colour)?;
        }
    }
    Ok(count)
}

const BLACK: RGBColor = RGBColor(0, 0, 0);

/// The box around the plot.
fn draw_frame(root: &Area, plot: Rect) -> Result<(), FigureError> {
    let frame = BLACK.stroke_width(FRAME_WIDTH);
    root.draw(&PathElement::new(
        vec![
            (plot.x0, plot.y0),
            (plot.x1, plot.y0),
            (plot.x1, plot.y1),
            (plot.x0, plot.y1),
            (plot.x0, plot.y0),
        ],
        frame,
    ))
    .map_err(err)
}

/// The x ticks, inward from the bottom and the top (majors then minors), then their labels below.
fn draw_x_ticks(root: &Area, lay: &PanelLayout, map: &Map) -> Result<(), FigureError> {
    let plot = lay.plot;
    let tick_style = BLACK.stroke_width(FRAME_WIDTH);
    let xlabel = text_style(TICK_FONT, HPos::Center, VPos::Top);
    for (at, len) in lay
        .xt
        .iter()
        .map(|t| (t.at, MAJOR_TICK))
        .chain(lay.xminor.iter().map(|&m| (m, MINOR_TICK)))
    {
        let x = map.x(at).round() as i32;
        root.draw(&PathElement::new(
            vec![(x, plot.y1), (x, plot.y1 - len)],
            tick_style,
        ))
        .map_err(err)?;
        root.draw(&PathElement::new(
            vec![(x, plot.y0), (x, plot.y0 + len)],
            tick_style,
        ))
        .map_err(err)?;
    }
    for t in &lay.xt {
        let x = map.x(t.at).round() as i32;
        root.draw(&Text::new(
            t.label.clone(),
            (x, plot.y1 + GAP),
            xlabel.clone(),
        ))
        .map_err(err)?;
    }
    Ok(())
}

/// The y ticks, inward from the left and the right (majors then minors), then their labels left.
fn draw_y_ticks(root: &Area, lay: &PanelLayout, map: &Map) -> Result<(), FigureError> {
    let plot = lay.plot;
    let tick_style = BLACK.stroke_width(FRAME_WIDTH);
    let ylabel = text_style(TICK_FONT, HPos::Right, VPos::Center);
    for (at, len) in lay
        .yt
        .iter()
        .map(|t| (t.at, MAJOR_TICK))
        .chain(lay.yminor.iter().map(|&m| (m, MINOR_TICK)))
    {
        let y = map.y(at).round() as i32;
        root.draw(&PathElement::new(
            vec![(plot.x0, y), (plot.x0 + len, y)],
            tick_style,
        ))
        .map_err(err)?;
        root.draw(&PathElement::new(
            vec![(plot.x1, y), (plot.x1 - len, y)],
            tick_style,
        ))
        .map_err(err)?;
    }
    for t in &lay.yt {
        let y = map.y(t.at).round() as i32;
        root.draw(&Text::new(
            t.label.clone(),
            (plot.x0 - GAP, y),
            ylabel.clone(),
        ))
        .map_err(err)?;
    }
    Ok(())
}

/// The x label below the tick labels, the y label rotated at the cell's left, the title above.
fn draw_axis_labels(
    root: &Area,
    panel: &Panel,
    cell: Rect,
    lay: &PanelLayout,
) -> Result<(), FigureError> {
    let (plot, tick_h) = (lay.plot, lay.tick_h);
    root.draw(&Text::new(
        panel.x.label.clone(),
        ((plot.x0 + plot.x1) / 2, plot.y1 + GAP + tick_h + GAP),
        text_style(LABEL_FONT, HPos::Center, VPos::Top),
    ))
    .map_err(err)?;
    let rotated = TextStyle::from(font(LABEL_FONT).transform(FontTransform::Rotate270))
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    root.draw(&Text::new(
        panel.y.label.clone(),
        (cell.x0 + PAD, (plot.y0 + plot.y1) / 2),
        rotated,
    ))
    .map_err(err)?;
    root.draw(&Text::new(
        panel.title.clone(),
        (plot.x0, cell.y0 + PAD),
        text_style(TITLE_FONT, HPos::Left, VPos::Top),
    ))
    .map_err(err)
}

fn draw_marker(
    root: &Area,
    at: (i32, i32),
    marker: Marker,
    radius: u32,
    colour: RGBColor,
) -> Result<(), FigureError> {
    let r = radius.max(1) as i32;
    match marker {
        Marker::Dot => root.draw(&Circle::new(at, radius.max(1), colour.filled())),
        Marker::Ring => root.draw(&Circle::new(
            at,
            radius.max(1),
            colour.stroke_width((radius / 3).max(1)),
        )),
        Marker::Square => root.draw(&Rectangle::new(
            [(at.0 - r, at.1 - r), (at.0 + r, at.1 + r)],
            colour.filled(),
        )),
        Marker::Diamond => root.draw(&Polygon::new(
            vec![
                (at.0, at.1 - r),
                (at.0 + r, at.1),
                (at.0, at.1 + r),
                (at.0 - r, at.1),
            ],
            colour.filled(),
        )),
        Marker::Triangle => root.draw(&Polygon::new(
            vec![(at.0, at.1 - r), (at.0 + r, at.1 + r), (at.0 - r, at.1 + r)],
            colour.filled(),
        )),
        Marker::Cross => {
            let style = colour.stroke_width((radius / 3).max(2));
            root.draw(&PathElement::new(
                vec![(at.0 - r, at.1 - r), (at.0 + r, at.1 + r)],
                style,
            ))
            .and_then(|()| {
                root.draw(&PathElement::new(
                    vec![(at.0 - r, at.1 + r), (at.0 + r, at.1 - r)],
                    style,
                ))
            })
        }
    }
    .map_err(err)
}

/// The legend's entries: the labelled series.
fn legend_entries(panel: &Panel) -> Vec<(&str, &super::Series)> {
    panel
        .series
        .iter()
        .filter_map(|s| s.label.as_deref().map(|l| (l, s)))
        .collect()
}

const LEGEND_SYMBOL_W: i32 = 56;

/// The legend box's row height for its font.
fn legend_row_h(root: &Area) -> i32 {
    measure(root, "Mg(ω)", LEGEND_FONT).1 + 10
}

/// Width and height of the legend box; None without labelled series.
fn legend_size(root: &Area, panel: &Panel) -> Option<(i32, i32)> {
    let entries = legend_entries(panel);
    let text_w = entries
        .iter()
        .map(|(l, _)| measure(root, l, LEGEND_FONT).0)
        .max()?;
    Some((
        12 + LEGEND_SYMBOL_W + 12 + text_w + 14,
        12 + legend_row_h(root) * entries.len() as i32,
    ))
}

/// The legend box of `size` with its top-left corner at `(x0, y0)` (see [`place_legend`]).
fn legend(
    root: &Area,
    panel: &Panel,
    (x0, y0): (i32, i32),
    (bw, bh): (i32, i32),
) -> Result<(), FigureError> {
    let entries = legend_entries(panel);
    let symbol_w = LEGEND_SYMBOL_W;
    let row_h = legend_row_h(root);
    root.draw(&Rectangle::new(
        [(x0, y0), (x0 + bw, y0 + bh)],
        ShapeStyle::from(&WHITE.mix(0.9)).filled(),
    ))
    .map_err(err)?;
    root.draw(&Rectangle::new(
        [(x0, y0), (x0 + bw, y0 + bh)],
        RGBColor(120, 120, 120).stroke_width(1),
    ))
    .map_err(err)?;
    let style = text_style(LEGEND_FONT, HPos::Left, VPos::Center);
    for (k, (label, s)) in entries.iter().enumerate() {
        let cy = y0 + 6 + row_h * k as i32 + row_h / 2;
        let sx = x0 + 12;
        let colour = rgb(s.colour);
        let (line, marker) = parts(s.mark);
        if let Some((width, dashed)) = line {
            let pts = vec![(sx, cy), (sx + symbol_w, cy)];
            let style = colour.stroke_width(width.max(2));
            if dashed {
                root.draw(&DashedPathElement::new(pts, 14, 9, style))
                    .map_err(err)?;
            } else {
                root.draw(&PathElement::new(pts, style)).map_err(err)?;
            }
        }
        if let Some((marker, radius)) = marker {
            // Large enough to see the shape.
            draw_marker(root, (sx + symbol_w / 2, cy), marker, radius.max(7), colour)?;
        }
        root.draw(&Text::new(
            (*label).to_string(),
            (sx + symbol_w + 12, cy),
            style.clone(),
        ))
        .map_err(err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_ticks_are_round_and_evenly_decimalled() {
        let (major, minor) = ticks(&Axis::linear("ω", 2.0, 6.5), 5);
        let labels: Vec<&str> = major.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(labels, ["2", "3", "4", "5", "6"]);
        assert_eq!(
            minor.len(),
            4 * 4 + 2,
            "0.2 apart, 6.2 and 6.4 after the last"
        );
        let (major, _) = ticks(&Axis::linear("r", -0.05, 0.05), 4);
        let labels: Vec<&str> = major.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(labels, ["−0.050", "−0.025", "0.000", "0.025", "0.050"]);
        let (major, _) = ticks(&Axis::linear("p", -800.0, 200.0), 4);
        let labels: Vec<&str> = major.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(labels, ["−750", "−500", "−250", "0"]);
    }

    /// A panel of `points` as dots, with a two-entry legend.
    fn panel_of(points: Vec<(f64, f64)>) -> Panel {
        let series = |label: &str, points| super::super::Series {
            label: Some(label.into()),
            points,
            mark: Mark::Points {
                marker: Marker::Dot,
                radius: 3,
            },
            colour: Rgb(0, 0, 0),
        };
        Panel {
            title: "t".into(),
            x: Axis::linear("x", 0.0, 1.0),
            y: Axis::linear("y", 0.0, 1.0),
            series: vec![series("data", points), series("more data", Vec::new())],
            legend: LegendAt::UpperLeft,
            equal_scale: false,
        }
    }

    #[test]
    fn the_legend_goes_where_the_data_is_not_or_outside_the_plot() {
        register_font().unwrap();
        let mut out = String::new();
        let root = SVGBackend::with_string(&mut out, (1400, 1000)).into_drawing_area();
        let cell = Rect {
            x0: 0,
            y0: 0,
            x1: 1400,
            y1: 1000,
        };
        let inside = |(x, y): (i32, i32), size: (i32, i32), p: Rect| {
            x >= p.x0 && y >= p.y0 && x + size.0 <= p.x1 && y + size.1 <= p.y1
        };
        // Data in the left half only: the legend goes in a right-hand corner, inside.
        let left: Vec<(f64, f64)> = (0..2500)
            .map(|i| (f64::from(i % 50) / 100.0, f64::from(i / 50) / 50.0))
            .collect();
        let panel = panel_of(left);
        let size = legend_size(&root, &panel).unwrap();
        let ((_, _, lay), at) = place_legend(&root, &panel, cell, size).unwrap();
        assert!(inside(at, size, lay.plot), "{at:?} in {:?}", lay.plot);
        assert!(f64::from(at.0) > f64::from(lay.plot.x0) + 0.5 * lay.plot.w());
        // Data everywhere: no corner is free, so the legend sits beside the plot.
        let all: Vec<(f64, f64)> = (0..10_000)
            .map(|i| (f64::from(i % 100) / 99.0, f64::from(i / 100) / 99.0))
            .collect();
        let panel = panel_of(all);
        let ((_, _, lay), at) = place_legend(&root, &panel, cell, size).unwrap();
        assert!(at.0 >= lay.plot.x1, "{at:?} right of {:?}", lay.plot);
        assert!(at.0 + size.0 <= cell.x1, "and within the figure");
    }

    #[test]
    fn control_and_bidi_characters_are_never_drawn() {
        let text = drawable_text("a\u{1}b\u{7f}c\u{9b}d\u{202e}e\u{2066}<&\n");
        assert_eq!(
            text,
            "a\u{FFFD}b\u{FFFD}c\u{FFFD}d\u{FFFD}e\u{FFFD}<&\u{FFFD}"
        );
    }

    #[test]
    fn log_ticks_are_decades_with_minor_ticks_between() {
        let (major, minor) = ticks(&Axis::log10("A", 1e-6, 1.0), 5);
        let labels: Vec<&str> = major.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(
            labels,
            ["10⁻⁶", "10⁻⁵", "10⁻⁴", "10⁻³", "10⁻²", "10⁻¹", "10⁰"]
        );
        assert_eq!(minor.len(), 6 * 8);
        assert!((minor[0] - (2f64.log10() - 6.0)).abs() < 1e-12);
    }
}
