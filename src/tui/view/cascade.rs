//! The full-spectrum cascade over speed (waterfall), in the bifurcation diagram's place (`w`):
//! ω up the panel against f/ω across it (backward whirl left of zero, forward right), a dot
//! wherever the amplitude of z = x + iy lies within [`DECADES`] decades of the largest (by
//! decade: [`shade_of`], the figure's rule), the brightest decade drawn on top; faint ±1× and
//! ±½× lines under it and the cursor's ω as a line across. The data is the shown level's
//! cascade of the followed sweep.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{self, Painter, Shape};
use ratatui::widgets::{Block, Widget};

use super::plot::{self, ACCENT, Axis, FAINT, Palette, Plot};
use crate::tui::app::{JobState, Theme};
use rubscope::analysis::cascade::{Cascade, CascadeRow};
use rubscope::analysis::sweep::Direction;
use rubscope::figure::cascade::{shade_of, top_decade};
use rubscope::figure::paper::SPECTRUM_F_MAX;

/// Decades drawn below the top one's upper end.
pub const DECADES: usize = 3;

/// The colours of the decades, the top one first.
const SHADES: [Color; DECADES] = [Color::Yellow, Color::Cyan, Color::Blue];

/// What the cascade panel draws.
pub struct CascadePanel<'a> {
    /// The shown level's cascade, once computed.
    pub cascade: Option<&'a Cascade>,
    /// The branch whose rows are drawn.
    pub follow: Direction,
    /// The cascade job.
    pub job: &'a JobState,
    pub cursor: f64,
    /// The shown level's ω range (the y axis).
    pub range: (f64, f64),
    pub theme: Theme,
}

pub(super) fn render(panel: &CascadePanel, area: Rect, buf: &mut Buffer) {
    let pal = Palette::new(panel.theme);
    let rows: Vec<&CascadeRow> = panel
        .cascade
        .map(|c| c.rows_of(panel.follow).collect())
        .unwrap_or_default();
    let top = top_decade(rows.iter().map(|r| r.amplitude.as_slice()));
    let titles = titles(panel, pal, top);
    let block = Block::bordered().title(plot::fit(&titles, area.width.saturating_sub(2)));
    let mut inner = block.inner(area);
    block.render(area, buf);
    if inner.is_empty() {
        return;
    }
    if let JobState::Failed(msg) = panel.job {
        let text = format!("cascade failed: {msg}");
        plot::put(buf, inner.x, inner.y, &text, inner.width, pal.error());
        inner.y += 1;
        inner.height -= 1;
    }
    let (lo, hi) = panel.range;
    let plot = Plot {
        x: Axis::new("f/ω", -SPECTRUM_F_MAX, SPECTRUM_F_MAX),
        y: Axis::new("ω", lo, hi),
        palette: pal,
        cursor: None,
    };
    let per_row = plot::dots(pal.marker).1;
    let dot_rows = usize::from(plot.canvas_area(inner).height * per_row);
    let sub = dot_rows.div_ceil(rows.len().max(1)).max(1);
    let step = if rows.len() > 1 {
        (hi - lo) / (rows.len() - 1) as f64
    } else {
        hi - lo
    };
    let faint = pal.ink(FAINT);
    let canvas = plot.render(inner, buf, |ctx| {
        if panel.theme.color {
            for x in [-1.0, -0.5, 0.5, 1.0] {
                ctx.draw(&canvas::Line::new(x, lo, x, hi, faint));
            }
        }
        if let (Some(c), Some(top)) = (panel.cascade, top) {
            // The faintest decade first: a brighter one drawn later wins a shared cell.
            for shade in (0..DECADES).rev() {
                ctx.layer();
                ctx.draw(&Density {
                    freq: &c.freq_over_omega,
                    rows: &rows,
                    top,
                    shade,
                    band: (step, sub),
                    color: pal.ink(SHADES[shade]),
                });
            }
        }
        if panel.theme.color {
            ctx.layer();
            let w = panel.cursor;
            let (l, r) = (-SPECTRUM_F_MAX, SPECTRUM_F_MAX);
            ctx.draw(&canvas::Line::new(l, w, r, w, pal.ink(ACCENT)));
        }
    });
    // Without colour a braille cursor line would read as data: a row of `─` instead.
    if !panel.theme.color
        && let Some(row) = plot::cell_of(panel.cursor, [lo, hi], canvas.height, per_row, true)
    {
        for col in 0..canvas.width {
            plot::put(
                buf,
                canvas.x + col,
                canvas.y + row,
                "─",
                1,
                Style::default(),
            );
        }
    }
    if rows.is_empty() {
        let text = match panel.job {
            JobState::Running { done, total, .. } if *total > 0 => {
                format!(
                    "computing the cascade… {}%",
                    done.saturating_mul(100) / total
                )
            }
            JobState::Running { .. } => "computing the cascade…".to_string(),
            JobState::Failed(_) => String::new(),
            JobState::Idle | JobState::Done => "after the sweeps".to_string(),
        };
        plot::centred(buf, canvas, &text, pal.dim());
    }
}

/// The title candidates, widest first: what is drawn, the decades' legend, the reference lines.
fn titles(panel: &CascadePanel, pal: Palette, top: Option<i32>) -> [Line<'static>; 3] {
    let legend: Vec<Span<'static>> = match top {
        Some(top) => (0..DECADES)
            .flat_map(|l| {
                let from = top - l as i32 - 1;
                [
                    Span::raw(" "),
                    Span::styled("⣿", pal.fg(SHADES[l])),
                    Span::raw(format!("≥1e{from}")),
                ]
            })
            .collect(),
        None => vec![Span::raw(" …")],
    };
    let name = format!("Full-spectrum cascade ({})", panel.follow);
    let mut wide = vec![Span::raw(format!("{name}  |A| of z:"))];
    wide.extend(legend.iter().cloned());
    wide.push(Span::raw("  lines ±1× ±½×"));
    let mut mid = vec![Span::raw(format!("{name} "))];
    mid.extend(legend);
    [
        Line::from(wide),
        Line::from(mid),
        Line::from(format!("Cascade ({})", panel.follow)),
    ]
}

/// The cells of one decade: each row fills its ω band (`band`: the grid step, in `sub`
/// dot rows), each bin within the plotted f/ω range its column.
struct Density<'a> {
    freq: &'a [f64],
    rows: &'a [&'a CascadeRow],
    top: i32,
    shade: usize,
    band: (f64, usize),
    color: Color,
}

impl Shape for Density<'_> {
    fn draw(&self, painter: &mut Painter) {
        let (step, sub) = self.band;
        for row in self.rows {
            for (&f, &a) in self.freq.iter().zip(&row.amplitude) {
                if f.abs() > SPECTRUM_F_MAX || shade_of(a, self.top) != Some(self.shade) {
                    continue;
                }
                for k in 0..sub {
                    let y = row.omega + step * ((k as f64 + 0.5) / sub as f64 - 0.5);
                    if let Some((x, y)) = painter.get_point(f, y) {
                        painter.paint(x, y, self.color);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tui::app::PlotMarker;
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;
    use rubscope::analysis::cascade::CASCADE_SPECTRUM;

    /// A synthetic cascade over ω 2…4 (21 rows): a forward line at 1× of amplitude 0.3 and a
    /// backward line at −½× of amplitude 0.003 (two decades down) only above ω = 3.
    fn synthetic() -> Cascade {
        let freq = rubscope::analysis::cascade::freq_over_omega_grid(&CASCADE_SPECTRUM);
        let rows = (0..21)
            .map(|i| {
                let omega = 2.0 + 0.1 * f64::from(i);
                let amplitude = freq
                    .iter()
                    .map(|&f| {
                        if f == 1.0 {
                            0.3
                        } else if f == -0.5 && omega > 3.0 {
                            0.003
                        } else {
                            1e-9
                        }
                    })
                    .collect();
                CascadeRow {
                    direction: Direction::Up,
                    index: i as usize,
                    omega,
                    centre: (0.0, 0.0),
                    amplitude,
                }
            })
            .collect();
        Cascade {
            settings: CASCADE_SPECTRUM,
            freq_over_omega: freq,
            rows,
        }
    }

    fn draw(panel: &CascadePanel, w: u16, h: u16) -> Buffer {
        let mut term = Terminal::new(TestBackend::new(w, h)).unwrap();
        term.draw(|f| render(panel, f.area(), f.buffer_mut()))
            .unwrap();
        term.backend().buffer().clone()
    }

    /// The columns of the buffer's rows `rows` that hold a braille dot.
    fn dotted(buf: &Buffer, rows: std::ops::Range<u16>) -> Vec<u16> {
        let mut cols: Vec<u16> = (0..buf.area.width)
            .filter(|&x| {
                rows.clone().any(|y| {
                    buf.cell((x, y))
                        .is_some_and(|c| c.symbol().chars().any(|ch| ('⠁'..='⣿').contains(&ch)))
                })
            })
            .collect();
        cols.dedup();
        cols
    }

    #[test]
    fn the_lines_stand_where_their_frequencies_are_and_the_backward_one_only_above_3() {
        let c = synthetic();
        let job = JobState::Done;
        let panel = CascadePanel {
            cascade: Some(&c),
            follow: Direction::Up,
            job: &job,
            // Off the range: no cursor line among the dots.
            cursor: 10.0,
            range: (2.0, 4.0),
            theme: Theme {
                color: false,
                marker: PlotMarker::Braille,
            },
        };
        let (w, h) = (90, 24);
        let buf = draw(&panel, w, h);
        let text = super::super::buffer_to_text(&buf);
        assert!(text.contains("Full-spectrum cascade (up)"), "{text}");
        // The canvas: the plot's own geometry inside the border.
        let plot = Plot {
            x: Axis::new("f/ω", -SPECTRUM_F_MAX, SPECTRUM_F_MAX),
            y: Axis::new("ω", 2.0, 4.0),
            palette: Palette::new(panel.theme),
            cursor: None,
        };
        let canvas = plot.canvas_area(Rect::new(1, 1, w - 2, h - 2));
        let col_of = |f: f64| {
            let x = (f + SPECTRUM_F_MAX) / (2.0 * SPECTRUM_F_MAX) * f64::from(canvas.width * 2 - 1);
            canvas.x + (x.round() as u16) / 2
        };
        let (top, bottom) = (canvas.y, canvas.bottom());
        let middle = top + canvas.height / 2;
        // Below ω = 3 (the lower half): the 1× line only.
        assert_eq!(
            dotted(&buf, middle + 1..bottom),
            vec![col_of(1.0)],
            "{text}"
        );
        // Above: the backward ½× line too, left of zero.
        assert_eq!(
            dotted(&buf, top..middle - 1),
            vec![col_of(-0.5), col_of(1.0)],
            "{text}"
        );
    }

    #[test]
    fn before_the_cascade_the_panel_says_what_it_waits_for() {
        let job = JobState::Running {
            label: "cascade".into(),
            done: 45,
            total: 90,
        };
        let panel = CascadePanel {
            cascade: None,
            follow: Direction::Down,
            job: &job,
            cursor: 3.0,
            range: (2.0, 6.5),
            theme: Theme {
                color: true,
                marker: PlotMarker::Braille,
            },
        };
        let text = super::super::buffer_to_text(&draw(&panel, 80, 20));
        assert!(text.contains("computing the cascade… 50%"), "{text}");
        assert!(text.contains("(down)"), "{text}");
    }
}
