//! The continued periodic-orbit branches drawn over the bifurcation diagram: each of a period-k
//! orbit's k stroboscopic points traces one strand (ω, r_i) along its branch, stable parts solid,
//! unstable parts dotted (one dot in [`DOT_EVERY`] along the strand, so the two are told apart
//! without colour), and the located bifurcations marked with one glyph each ([`glyph`]).
//!
//! ```text
//!  r  ┤⠤⠤⠤⠤⠤⠤⠤◆⠄ ⠂ ⠄ ⠂ ⠄      stable ━, unstable ┄, ◆ period doubling
//!     ┤        ⠈⠉⠒⠒⠤⠤⠤◆⠤⠤   the period-2 strands from the doubling
//! ```
//!
//! Everything here takes plain data (branches, bifurcations, bounds), not the [`App`], so the
//! bifurcation panel decides what to pass.
//!
//! [`App`]: crate::tui::app::App

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::Span;
use ratatui::widgets::canvas::{self, Context, Painter, Shape};

use super::plot::{self, Palette, Plot};
use rubscope::orbit::{BifurcationKind, Branch};
use rubscope::session::marks::{Mark, glyph, inside, marked, radius, strands};

/// The orbit branches: the terminal's own foreground, so they stand apart from the coloured sweep
/// points on dark and light backgrounds alike.
pub(super) const ORBIT: Color = Color::Reset;
/// The bifurcation marks.
pub(super) const MARK: Color = Color::Yellow;
/// An unstable strand paints one canvas dot in this many.
pub(super) const DOT_EVERY: usize = 4;

/// The kinds that get a mark, in legend order.
pub(super) const MARKED: [BifurcationKind; 4] = [
    BifurcationKind::PeriodDoubling,
    BifurcationKind::Fold,
    BifurcationKind::NeimarkSacker,
    BifurcationKind::Grazing,
];

/// The r of every stroboscopic point of the branches with the parameter in `range` (for the y
/// range of the diagram).
pub(super) fn r_values<'a>(
    branches: &'a [Branch],
    range: (f64, f64),
) -> impl Iterator<Item = f64> + 'a {
    branches
        .iter()
        .flat_map(|b| &b.points)
        .filter(move |p| inside(p.param, range))
        .flat_map(|p| p.points.iter().map(radius))
}

/// A polyline drawn with one canvas dot in `every` (clipped to the canvas bounds): along a
/// segment that runs mostly across, the dots in the columns that are multiples of `every`, along
/// one that runs mostly up, in such rows. The pattern is tied to the grid, not to the line, so two
/// branches that coincide (a branch found twice) draw the same dots and stay dotted.
pub(super) struct Dotted<'a> {
    pub coords: &'a [(f64, f64)],
    pub every: usize,
    pub color: Color,
}

/// The part of the segment a–b inside the box (Liang–Barsky), if any.
fn clip(
    a: (f64, f64),
    b: (f64, f64),
    [x0, x1]: [f64; 2],
    [y0, y1]: [f64; 2],
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some({
        (
            (a.0 + t0 * dx, a.1 + t0 * dy),
            (a.0 + t1 * dx, a.1 + t1 * dy),
        )
    })
}

impl Shape for Dotted<'_> {
    fn draw(&self, painter: &mut Painter) {
        let (xb, yb) = {
            let (x, y) = painter.bounds();
            (*x, *y)
        };
        let every = self.every.max(1);
        for w in self.coords.windows(2) {
            let (a, b) = (w[0], w[1]);
            if ![a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()) {
                continue;
            }
            let Some((a, b)) = clip(a, b, xb, yb) else {
                continue;
            };
            let (Some(pa), Some(pb)) = (painter.get_point(a.0, a.1), painter.get_point(b.0, b.1))
            else {
                continue;
            };
            let across = pa.0.abs_diff(pb.0) >= pa.1.abs_diff(pb.1);
            let n = pa.0.abs_diff(pb.0).max(pa.1.abs_diff(pb.1));
            for j in 0..=n {
                let t = if n == 0 { 0.0 } else { j as f64 / n as f64 };
                let p = (
                    (pa.0 as f64 + t * (pb.0 as f64 - pa.0 as f64)).round() as usize,
                    (pa.1 as f64 + t * (pb.1 as f64 - pa.1 as f64)).round() as usize,
                );
                let along = if across { p.0 } else { p.1 };
                if along.is_multiple_of(every) {
                    painter.paint(p.0, p.1, self.color);
                }
            }
        }
    }
}

/// Draw the branches on a layer of their own above what is already drawn: stable solid,
/// unstable dotted.
pub(super) fn paint(ctx: &mut Context, branches: &[Branch], pal: Palette) {
    if branches.is_empty() {
        return;
    }
    ctx.layer();
    let ink = pal.ink(ORBIT);
    for b in branches {
        for (stable, run) in strands(b) {
            if stable {
                for w in run.windows(2) {
                    ctx.draw(&canvas::Line::new(w[0].0, w[0].1, w[1].0, w[1].1, ink));
                }
            } else {
                ctx.draw(&Dotted {
                    coords: &run,
                    every: DOT_EVERY,
                    color: ink,
                });
            }
        }
    }
    ctx.layer();
}

/// Without colour, braille lines of the orbits would look like the braille sweep points, so the
/// strands are written as text over the drawn `canvas` instead, one glyph a cell along a cell-grid
/// line between consecutive points: stable parts `━` (`┃` where the strand climbs a row), on top
/// of the data, and unstable parts `┄` (`┆`) only in cells the data left empty, so in a chaotic
/// band the sweep points win and no unstable trail reads as data.
pub(super) fn put_strands(buf: &mut Buffer, canvas: Rect, plot: &Plot, branches: &[Branch]) {
    let (dx, dy) = plot::dots(plot.palette.marker);
    let (xb, yb) = (plot.x.bounds, plot.y.bounds);
    let cell = |p: (f64, f64)| {
        Some((
            plot::cell_of(p.0, xb, canvas.width, dx, false)?,
            plot::cell_of(p.1, yb, canvas.height, dy, true)?,
        ))
    };
    let empty = |buf: &Buffer, x: u16, y: u16| {
        buf.cell((x, y))
            .is_some_and(|c| matches!(c.symbol(), " " | "\u{2800}"))
    };
    // Unstable first: the stable strands then overwrite them where the two cross.
    for want_stable in [false, true] {
        let (across, up) = if want_stable {
            ("━", "┃")
        } else {
            ("┄", "┆")
        };
        for b in branches {
            for (stable, run) in strands(b) {
                if stable != want_stable {
                    continue;
                }
                for w in run.windows(2) {
                    let Some((a, b)) = clip(w[0], w[1], xb, yb) else {
                        continue;
                    };
                    let (Some(a), Some(b)) = (cell(a), cell(b)) else {
                        continue;
                    };
                    for (col, row, climbs) in cell_line(a, b) {
                        let (x, y) = (canvas.x + col, canvas.y + row);
                        if want_stable || empty(buf, x, y) {
                            let g = if climbs { up } else { across };
                            plot::put(buf, x, y, g, 1, Style::default());
                        }
                    }
                }
            }
        }
    }
}

/// The cells of a line from cell `a` to cell `b` (Bresenham on the cell grid), each with whether
/// the line reached it by a step in the row only (it climbs there).
fn cell_line(a: (u16, u16), b: (u16, u16)) -> Vec<(u16, u16, bool)> {
    let (mut x, mut y) = (i32::from(a.0), i32::from(a.1));
    let (x1, y1) = (i32::from(b.0), i32::from(b.1));
    let (dx, dy) = ((x1 - x).abs(), -(y1 - y).abs());
    let (sx, sy) = ((x1 - x).signum(), (y1 - y).signum());
    let mut err = dx + dy;
    let mut out = Vec::with_capacity((dx - dy + 1) as usize);
    let mut climbs = false;
    loop {
        out.push((x as u16, y as u16, climbs));
        if x == x1 && y == y1 {
            return out;
        }
        let e2 = 2 * err;
        climbs = true;
        if e2 >= dy {
            err += dy;
            x += sx;
            climbs = false;
        }
        if e2 <= dx {
            err += dx;
            y += sy;
        }
    }
}

/// The marks of the bifurcations in the plot's x range, written over the drawn `canvas` (the
/// rectangle [`Plot::render`] returned) in exactly the cell where the canvas draws a point of
/// that (param, r); a mark outside the bounds is left out.
///
/// [`Plot::render`]: super::plot::Plot::render
pub(super) fn put_marks(buf: &mut Buffer, canvas: Rect, plot: &Plot, marks: &[Mark]) {
    let (dx, dy) = plot::dots(plot.palette.marker);
    let style = mark_style(plot.palette);
    let range = (plot.x.bounds[0], plot.x.bounds[1]);
    for m in marked(marks, range) {
        let (Some(col), Some(row), Some(g)) = (
            plot::cell_of(m.param, plot.x.bounds, canvas.width, dx, false),
            plot::cell_of(m.r, plot.y.bounds, canvas.height, dy, true),
            glyph(m.kind),
        ) else {
            continue;
        };
        plot::put(buf, canvas.x + col, canvas.y + row, g, 1, style);
    }
}

/// How the marks are drawn: yellow and bold, or bold only under NO_COLOR.
pub(super) fn mark_style(pal: Palette) -> Style {
    pal.fg(MARK).add_modifier(Modifier::BOLD)
}

/// The title's legend for what the overlay shows in `range`: "orbits ━ stable ┄ unstable
/// ◆PD ■SN" (`short`: without "orbits"; `lines` false: without the line styles; `kinds` false:
/// without the bifurcation marks); only what is drawn in the range, and never a glyph without
/// its word.
pub(super) fn legend(
    branches: &[Branch],
    bifurcations: &[Mark],
    range: (f64, f64),
    pal: Palette,
    short: bool,
    [lines, kinds]: [bool; 2],
) -> Vec<Span<'static>> {
    if branches.is_empty() {
        return Vec::new();
    }
    let any = |stable: bool| {
        branches
            .iter()
            .flat_map(|b| &b.points)
            .any(|p| p.stable == stable && inside(p.param, range))
    };
    let mut spans = vec![Span::raw(if short { " " } else { "  orbits" })];
    let mut drawn_lines = !short;
    for (stable, mark, word) in [(true, " ━", " stable"), (false, " ┄", " unstable")] {
        if lines && any(stable) {
            spans.push(Span::raw(mark));
            spans.push(Span::raw(word));
            drawn_lines = true;
        }
    }
    let style = mark_style(pal);
    let present: Vec<BifurcationKind> = MARKED
        .into_iter()
        .filter(|k| kinds && marked(bifurcations, range).any(|b| b.kind == *k))
        .collect();
    // Two spaces between title items: after the line styles, or after the short prefix.
    if !present.is_empty() && drawn_lines {
        spans.push(Span::raw(" "));
    }
    for k in present {
        spans.push(Span::raw(" "));
        spans.push(Span::styled(glyph(k).unwrap_or(""), style));
        spans.push(Span::raw(k.mark()));
    }
    spans
}

#[cfg(test)]
pub(crate) use rubscope::session::fixtures::first_doubling_family;

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::tui::app::{PlotMarker, Theme};
    use crate::tui::view::plot::Axis;
    use rubscope::orbit::BranchPoint;
    use rubscope::orbit::{BranchEnd, Param};

    fn point(param: f64, r: &[f64], stable: bool) -> BranchPoint {
        let points: Vec<[f64; 4]> = r.iter().map(|&r| [r, 0.0, 0.0, 0.0]).collect();
        let mu = if stable { 0.5 } else { 1.5 };
        BranchPoint {
            param,
            state: points[0],
            r: r[0],
            points,
            stable,
            multipliers: [[-mu, 0.0], [0.2, 0.1], [0.2, -0.1], [0.1, 0.0]],
            mu_max: mu,
            min_r: 0.5,
            max_r: 1.1,
            contact_intervals: 1,
        }
    }

    /// A period-1 branch at r = 0.5, stable up to ω = 4 and unstable beyond, and the period-2
    /// branch from the doubling at ω = 4 with its points at r = 0.5 ± (ω − 4)/5.
    pub(crate) fn family() -> (Vec<Branch>, Vec<Mark>) {
        let p1 = Branch {
            param: Param::Omega,
            period: 1,
            points: (0..=40)
                .map(|i| {
                    let w = 2.0 + 0.1 * f64::from(i);
                    point(w, &[0.5], w <= 4.0 + 1e-9)
                })
                .collect(),
            end: BranchEnd::RangeEnd { param: 6.0 },
            parent: None,
        };
        let p2 = Branch {
            param: Param::Omega,
            period: 2,
            points: (0..=20)
                .map(|i| {
                    let w = 4.0 + 0.1 * f64::from(i);
                    let d = (w - 4.0) / 5.0;
                    point(w, &[0.5 + d, 0.5 - d], true)
                })
                .collect(),
            end: BranchEnd::RangeEnd { param: 6.0 },
            parent: Some(0),
        };
        (vec![p1, p2], vec![bifurcation(4.0, 0.5)])
    }

    fn bifurcation(param: f64, r: f64) -> Mark {
        Mark {
            kind: BifurcationKind::PeriodDoubling,
            param,
            r,
        }
    }

    fn render(color: bool, w: u16, h: u16) -> Buffer {
        let (branches, bifs) = family();
        let pal = Palette::new(Theme {
            color,
            marker: PlotMarker::Braille,
        });
        let mut buf = Buffer::empty(Rect::new(0, 0, w, h));
        let plot = Plot {
            x: Axis::new("ω", 2.0, 6.0),
            y: Axis::new("r", 0.0, 1.0),
            palette: pal,
            cursor: None,
        };
        let canvas = plot.render(buf.area, &mut buf, |ctx| paint(ctx, &branches, pal));
        put_marks(&mut buf, canvas, &plot, &bifs);
        buf
    }

    #[test]
    fn clipping_keeps_the_part_inside() {
        let b = clip((-1.0, 0.5), (2.0, 0.5), [0.0, 1.0], [0.0, 1.0]);
        assert_eq!(b, Some(((0.0, 0.5), (1.0, 0.5))));
        assert_eq!(clip((2.0, 2.0), (3.0, 3.0), [0.0, 1.0], [0.0, 1.0]), None);
    }

    #[test]
    fn strands_split_by_stability_and_follow_each_point_of_the_cycle() {
        let (branches, _) = family();
        let s1 = strands(&branches[0]);
        assert_eq!(s1.len(), 2);
        assert!(s1[0].0 && !s1[1].0, "stable, then unstable");
        // The runs meet: the unstable one starts where the stable one ends.
        assert_eq!(s1[0].1.last(), s1[1].1.first());
        let s2 = strands(&branches[1]);
        assert_eq!(s2.len(), 2, "one strand per stroboscopic point");
        assert!((s2[0].1[20].1 - 0.9).abs() < 1e-12 && (s2[1].1[20].1 - 0.1).abs() < 1e-12);
    }

    /// The rows of the canvas where the r = 0.5 line is drawn, left and right of ω = 4.
    fn dots_per_cell(buf: &Buffer, y: u16, cols: std::ops::Range<u16>) -> usize {
        cols.map(|x| {
            buf.cell((x, y))
                .and_then(|c| c.symbol().chars().next())
                .filter(|c| ('\u{2801}'..='\u{28FF}').contains(c))
                .map_or(0, |c| (c as u32 - 0x2800).count_ones() as usize)
        })
        .sum()
    }

    #[test]
    fn unstable_parts_are_dotted_and_stable_parts_solid_also_without_colour() {
        for color in [true, false] {
            let buf = render(color, 60, 20);
            // The row holding r = 0.5 (the period-1 branch), found by its density left of ω = 4.
            let rows: Vec<u16> = (0..20).collect();
            let row = rows
                .iter()
                .copied()
                .max_by_key(|&y| dots_per_cell(&buf, y, 8..25))
                .unwrap_or(0);
            let left = dots_per_cell(&buf, row, 8..25);
            let right = dots_per_cell(&buf, row, 40..57);
            assert!(left >= 2 * 17, "solid: two dots a cell at least ({left})");
            assert!(
                right > 0 && right * 2 < left,
                "dotted: fewer than half the dots ({right} vs {left})"
            );
        }
    }

    #[test]
    fn bifurcations_are_marked_and_the_legend_names_only_what_is_shown() {
        let buf = render(true, 60, 20);
        let text = crate::tui::view::buffer_to_text(&buf);
        assert_eq!(text.matches('◆').count(), 1, "{text}");
        let pal = Palette::new(Theme {
            color: false,
            marker: PlotMarker::Braille,
        });
        let (branches, bifs) = family();
        let long: String = legend(&branches, &bifs, (2.0, 6.0), pal, false, [true, true])
            .iter()
            .map(|s| s.content.as_ref())
            .collect();
        assert_eq!(long, "  orbits ━ stable ┄ unstable  ◆PD");
        let none: String = legend(&branches, &bifs, (2.0, 3.0), pal, true, [true, true])
            .iter()
            .map(|s| s.content.as_ref())
            .collect();
        assert_eq!(
            none, "  ━ stable",
            "only stable orbits and no marks below ω = 3, still in words"
        );
        let marks_only: String = legend(&branches, &bifs, (2.0, 6.0), pal, true, [false, true])
            .iter()
            .map(|s| s.content.as_ref())
            .collect();
        assert_eq!(marks_only, "  ◆PD");
    }

    #[test]
    fn the_paper_s_first_doubling_is_found_and_marked() {
        let f = first_doubling_family();
        let pd: Vec<f64> = f
            .bifurcations
            .iter()
            .filter(|b| b.kind == BifurcationKind::PeriodDoubling)
            .map(|b| b.param)
            .collect();
        assert!(
            pd.iter().any(|p| (p - 4.5563).abs() < 1e-3),
            "the doubling near ω ≈ 4.556: {pd:?}"
        );
        assert!(f.branches.iter().any(|b| b.period == 2));
    }
}
