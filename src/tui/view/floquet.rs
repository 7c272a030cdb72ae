//! The Floquet multipliers of the periodic orbit at the cursor in the complex plane, with the unit
//! circle (the orbit is stable when every μ lies inside it), Re and Im to the same scale so the
//! circle is round; beside the plot, when there is room, the multipliers as numbers.
//!
//! ```text
//!  Im ┤      ⢀⡠⠤⠒⠒⠤⢄⡀          Re      Im     |μ|
//!     ┤    ⡔⠁       • ⠈⢢        −0.532  +0.000  0.532
//!   0 ┤   ⢸  •   •      ⡇       +0.210  +0.305  0.370
//!     ┤    ⠣⡀        ⢀⠜        +0.210  −0.305  0.370
//!     └──────────────────      ω 3.612: period-1 · stable
//! ```

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Modifier;
use ratatui::symbols::Marker;
use ratatui::widgets::canvas::{self, Points};

use super::plot::{self, ACCENT, Axis, Palette, Plot};
use rubscope::orbit::BranchPoint;

/// The plot reaches at least this far from 0 (the unit circle with a margin).
const MIN_REACH: f64 = 1.25;
/// … and at most this far: a multiplier beyond is drawn on the edge in its direction (the list
/// gives its value), so one strongly unstable direction does not shrink the circle to a dot.
const MAX_REACH: f64 = 3.0;
/// Width of the list of multipliers.
const LIST_W: u16 = 23;

/// "period-1 · stable · |μ|max 0.53", what the panel title and the parameter panel say.
pub fn summary(period: usize, p: &BranchPoint) -> String {
    format!(
        "period-{period} · {} · |μ|max {:.2}",
        if p.stable { "stable" } else { "unstable" },
        p.mu_max
    )
}

/// x and y bounds around ±`reach` such that one unit is as long across as up on `canvas` (a
/// cell is about twice as tall as wide; the grid has (w·dx) × (h·dy) dots over which the painter
/// spreads the range as (res − 1) steps), as the x–y orbit view does.
pub(super) fn square(canvas: Rect, marker: Marker, reach: f64) -> ([f64; 2], [f64; 2]) {
    let (dx, dy) = match marker {
        Marker::Braille => (2.0, 4.0),
        _ => (1.0, 1.0),
    };
    let w_units = (f64::from(canvas.width) * dx - 1.0).max(1.0) / dx;
    let h_units = 2.0 * (f64::from(canvas.height) * dy - 1.0).max(1.0) / dy;
    if w_units >= h_units {
        let e = reach * w_units / h_units;
        ([-e, e], [-reach, reach])
    } else {
        let e = reach * h_units / w_units;
        ([-reach, reach], [-e, e])
    }
}

/// A number with a true minus sign and a sign always shown: "+0.532", "−1.204".
fn signed(v: f64) -> String {
    format!("{v:+.3}").replace('-', "−")
}

/// The multipliers of `point` (the orbit at the cursor, solved there when `solved`, else
/// continued at parameter `point.param`) in `area`; `cursor` is the cursor's ω (the list says
/// where the orbit comes from, and its ω when that differs from the cursor's).
pub(super) fn render(
    point: &BranchPoint,
    solved: bool,
    cursor: f64,
    pal: Palette,
    area: Rect,
    buf: &mut Buffer,
) {
    let with_list = area.width >= LIST_W + 30 && area.height >= 6;
    let (plot_area, list_area) = if with_list {
        let [a, b] = Layout::horizontal([Constraint::Min(0), Constraint::Length(LIST_W)])
            .spacing(1)
            .areas(area);
        (a, Some(b))
    } else {
        (area, None)
    };
    let mu = &point.multipliers;
    let plot = square_plot(mu, pal, plot_area);
    let (xb, yb) = (plot.x.bounds, plot.y.bounds);
    let shown = on_edge(mu, (xb, yb));
    let (circle, faint, dots) = (
        pal.ink(super::orbits::ORBIT),
        pal.ink(plot::FAINT),
        pal.ink(ACCENT),
    );
    plot.render(plot_area, buf, |ctx| {
        // The axes Re = 0 and Im = 0, faint.
        ctx.draw(&canvas::Line::new(xb[0], 0.0, xb[1], 0.0, faint));
        ctx.draw(&canvas::Line::new(0.0, yb[0], 0.0, yb[1], faint));
        ctx.layer();
        // The unit circle as 120 chords (a dotted circle has gaps on large canvases).
        let at = |i: u32| {
            let t = f64::from(i) * std::f64::consts::TAU / 120.0;
            (t.cos(), t.sin())
        };
        for i in 0..120 {
            let (a, b) = (at(i), at(i + 1));
            ctx.draw(&canvas::Line::new(a.0, a.1, b.0, b.1, circle));
        }
        ctx.layer();
        ctx.marker(pal.bold_marker());
        ctx.draw(&Points::new(&shown, dots));
    });
    if let Some(list) = list_area {
        put_list(point, solved, cursor, pal, list, buf);
    }
}

/// The plot of the complex plane around the multipliers `mu`, Re and Im to one scale on the
/// canvas in `plot_area`, reaching [`MIN_REACH`] to [`MAX_REACH`] from 0.
fn square_plot(mu: &[[f64; 2]], pal: Palette, plot_area: Rect) -> Plot<'static> {
    let biggest = mu
        .iter()
        .map(|m| m[0].hypot(m[1]))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let reach = (1.1 * biggest).clamp(MIN_REACH, MAX_REACH);
    let mut plot = Plot {
        x: Axis::new("Re", -reach, reach),
        y: Axis::new("Im", -reach, reach),
        palette: pal,
        cursor: None,
    };
    // Twice: the label widths depend on the bounds, the bounds on the canvas size.
    for _ in 0..2 {
        let (xb, yb) = square(plot.canvas_area(plot_area), pal.marker, reach);
        plot.x = Axis::new("Re", xb[0], xb[1]);
        plot.y = Axis::new("Im", yb[0], yb[1]);
    }
    plot
}

/// The finite multipliers inside the drawn box `(xb, yb)` (symmetric about 0): a multiplier
/// beyond it is pulled onto the edge, in its direction.
fn on_edge(mu: &[[f64; 2]], (xb, yb): ([f64; 2], [f64; 2])) -> Vec<(f64, f64)> {
    mu.iter()
        .filter(|m| m[0].is_finite() && m[1].is_finite())
        .map(|m| {
            let (x, y) = (m[0], m[1]);
            let s = [
                1.0,
                if x != 0.0 {
                    xb[1] / x.abs()
                } else {
                    f64::INFINITY
                },
                if y != 0.0 {
                    yb[1] / y.abs()
                } else {
                    f64::INFINITY
                },
            ]
            .into_iter()
            .fold(f64::INFINITY, f64::min);
            (x * s, y * s)
        })
        .collect()
}

/// The multipliers as numbers, the verdict, and where the orbit comes from, in `list`.
fn put_list(
    point: &BranchPoint,
    solved: bool,
    cursor: f64,
    pal: Palette,
    list: Rect,
    buf: &mut Buffer,
) {
    let mu = &point.multipliers;
    let bold = ratatui::style::Style::default().add_modifier(Modifier::BOLD);
    let mut y = list.y;
    let mut line = |text: &str, style| {
        if y < list.bottom() {
            plot::put(buf, list.x, y, text, list.width, style);
            y += 1;
        }
    };
    line("Re      Im      |μ|", bold);
    for m in mu {
        line(
            &format!("{} {} {:.3}", signed(m[0]), signed(m[1]), m[0].hypot(m[1])),
            Default::default(),
        );
    }
    line("", Default::default());
    let verdict = if point.stable {
        "all |μ| < 1: stable"
    } else {
        "a |μ| > 1: unstable"
    };
    line(verdict, Default::default());
    if solved {
        line("solved at this ω", pal.dim());
    } else if (point.param - cursor).abs() > 5e-4 {
        line(&format!("orbit at ω {:.3}", point.param), pal.dim());
        line("(nearest continued)", pal.dim());
    } else {
        line("(continued branch)", pal.dim());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tui::app::{PlotMarker, Theme};
    use crate::tui::view::buffer_to_text;

    fn point(mu: [[f64; 2]; 4], param: f64) -> BranchPoint {
        let mu_max = mu.iter().map(|m| m[0].hypot(m[1])).fold(0.0, f64::max);
        BranchPoint {
            param,
            state: [0.5, 0.0, 0.0, 0.0],
            points: vec![[0.5, 0.0, 0.0, 0.0]],
            r: 0.5,
            stable: mu_max < 1.0,
            multipliers: mu,
            mu_max,
            min_r: 0.5,
            max_r: 0.5,
            contact_intervals: 0,
        }
    }

    const STABLE: [[f64; 2]; 4] = [[-0.53, 0.0], [0.2, 0.3], [0.2, -0.3], [0.1, 0.0]];

    fn draw(p: &BranchPoint, color: bool, w: u16, h: u16) -> Buffer {
        draw_from(p, true, color, w, h)
    }

    fn draw_from(p: &BranchPoint, solved: bool, color: bool, w: u16, h: u16) -> Buffer {
        let pal = Palette::new(Theme {
            color,
            marker: PlotMarker::Braille,
        });
        let mut buf = Buffer::empty(Rect::new(0, 0, w, h));
        render(p, solved, 3.6, pal, buf.area, &mut buf);
        buf
    }

    #[test]
    fn the_summary_says_period_stability_and_the_largest_modulus() {
        assert_eq!(
            summary(1, &point(STABLE, 3.6)),
            "period-1 · stable · |μ|max 0.53"
        );
        let unstable = [[-1.8, 0.0], [0.2, 0.3], [0.2, -0.3], [0.1, 0.0]];
        assert_eq!(
            summary(2, &point(unstable, 3.6)),
            "period-2 · unstable · |μ|max 1.80"
        );
    }

    #[test]
    fn the_square_keeps_one_unit_as_long_across_as_up() {
        for (w, h) in [(40, 10), (20, 30), (100, 20)] {
            let c = Rect::new(0, 0, w, h);
            let (xb, yb) = square(c, Marker::Braille, 1.0);
            // Dots per unit across and up: a braille dot is half a cell wide and a quarter of a
            // cell (two widths) tall, so both are half a cell width and the counts must agree.
            let across = (f64::from(w) * 2.0 - 1.0) / (xb[1] - xb[0]);
            let up = (f64::from(h) * 4.0 - 1.0) / (yb[1] - yb[0]);
            assert!(
                (across / up - 1.0).abs() < 1e-9,
                "{w}×{h}: {across} vs {up}"
            );
            assert!(xb[1] >= 1.0 && yb[1] >= 1.0, "the reach fits both ways");
        }
    }

    #[test]
    fn the_circle_is_round_and_the_multipliers_are_inside_it_when_stable() {
        for color in [true, false] {
            let buf = draw(&point(STABLE, 3.6), color, 70, 20);
            let text = buffer_to_text(&buf);
            // The list beside the plot.
            assert!(text.contains("−0.530 +0.000 0.530"), "{text}");
            assert!(text.contains("all |μ| < 1: stable"), "{text}");
            assert!(
                !text.contains("nearest continued") && text.contains("solved at this ω"),
                "the orbit is solved at the cursor\n{text}"
            );
            // The circle's extent in cells: its width in cells ≈ twice its height.
            let rows: Vec<&str> = text.lines().collect();
            let braille = |c: char| ('\u{2801}'..='\u{28FF}').contains(&c);
            let ys: Vec<usize> = (0..rows.len())
                .filter(|&y| rows[y].chars().take(46).any(braille))
                .collect();
            let xs: Vec<usize> = rows
                .iter()
                .flat_map(|r| {
                    r.chars()
                        .take(46)
                        .enumerate()
                        .filter(|(_, c)| braille(*c))
                        .map(|(x, _)| x)
                })
                .collect();
            let height = ys.last().unwrap() - ys.first().unwrap() + 1;
            let width = xs.iter().max().unwrap() - xs.iter().min().unwrap() + 1;
            // The circle (diameter 2 of the 2.5 shown) spans about 80% of the canvas height;
            // the Re axis line spans the whole canvas width, so compare the circle's own rows.
            assert!(height >= 12, "{text}");
            let circle_w: usize = rows[ys[0]..=*ys.last().unwrap()]
                .iter()
                .filter_map(|r| {
                    let cs: Vec<usize> = r
                        .chars()
                        .take(46)
                        .enumerate()
                        .filter(|(_, c)| braille(*c))
                        .map(|(x, _)| x)
                        .collect();
                    Some(cs.last()? - cs.first()? + 1)
                })
                .filter(|&w| w < width)
                .max()
                .unwrap_or(0);
            let ratio = circle_w as f64 / (2.0 * (height as f64 - 2.0));
            assert!(
                (0.7..1.3).contains(&ratio),
                "round: {circle_w} × {height}\n{text}"
            );
            // The multipliers: bullets inside the circle's rows.
            assert!(text.matches('•').count() >= 3, "{text}");
        }
    }

    #[test]
    fn a_far_multiplier_sits_on_the_edge_and_an_orbit_off_the_cursor_says_so() {
        let far = [[-40.0, 0.0], [0.2, 0.3], [0.2, -0.3], [0.1, 0.0]];
        let buf = draw_from(&point(far, 3.7), false, false, 70, 20);
        let text = buffer_to_text(&buf);
        assert!(text.contains("−40.000 +0.000 40.000"), "{text}");
        assert!(!text.contains("solved at this ω"), "{text}");
        assert!(text.contains("a |μ| > 1: unstable"), "{text}");
        assert!(text.contains("orbit at ω 3.700"), "{text}");
        // The far multiplier at the left edge of the canvas, on the Re axis row.
        let row = text
            .lines()
            .find(|l| l.contains('•') && l.trim_start().starts_with("0"))
            .unwrap_or("");
        assert!(row.contains('•'), "{text}");
        // Narrow: no list, the plot alone.
        let small = buffer_to_text(&draw(&point(STABLE, 3.6), true, 30, 9));
        assert!(!small.contains("|μ|") && small.contains("Re"), "{small}");
    }
}
