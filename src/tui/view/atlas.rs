//! The atlas map: the class of every cell of a two-parameter atlas, x to the right, y upward.
//!
//! ```text
//!  mu 0.4 ┤▀▀▀▀▀▀▀▀▀▀▀▀      colour: half blocks, two grid rows per character row
//!         ┤cccc11112222      NO_COLOR: one letter per cell (digits = period)
//!     0   ┤1111+111qqaa      + is the cursor
//!          omega 2 … 6.5
//!  1-9 period (p ≥ 10) q quasi-periodic c chaotic a aperiodic x diverged ! failed · pending
//! ```
//!
//! When the grid has more cells than the area, each character shows the cell nearest to its
//! centre (nothing is averaged: a class is a category). Pure drawing; the caller owns the data.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};

use rubscope::analysis::atlas::{AtlasGrid, CellClass};

/// An atlas to draw.
pub struct AtlasMap<'a> {
    pub grid: &'a AtlasGrid,
    /// Row-major, `cells[j * x.count + i]`; `None` while not computed.
    pub cells: &'a [Option<CellClass>],
    /// (x index, y index) of the cursor.
    pub cursor: Option<(usize, usize)>,
    /// False under NO_COLOR: letters instead of coloured half blocks.
    pub color: bool,
}

/// The letter of a class (NO_COLOR and text output).
pub fn letter(class: Option<CellClass>) -> char {
    match class {
        None => '·',
        Some(CellClass::Periodic(k)) if k < 10 => char::from(b'0' + k as u8),
        Some(CellClass::Periodic(_)) => 'p',
        Some(CellClass::QuasiPeriodic) => 'q',
        Some(CellClass::Chaotic) => 'c',
        Some(CellClass::Aperiodic) => 'a',
        Some(CellClass::Diverged) => 'x',
        Some(CellClass::Failed) => '!',
    }
}

/// The colour of a class (16 ANSI colours).
pub fn colour(class: Option<CellClass>) -> Color {
    match class {
        None => Color::Reset,
        Some(CellClass::Periodic(1)) => Color::Blue,
        Some(CellClass::Periodic(2)) => Color::Cyan,
        Some(CellClass::Periodic(3 | 4)) => Color::Green,
        Some(CellClass::Periodic(_)) => Color::Yellow,
        Some(CellClass::QuasiPeriodic) => Color::Magenta,
        Some(CellClass::Chaotic) => Color::Red,
        Some(CellClass::Aperiodic) => Color::Gray,
        Some(CellClass::Diverged) => Color::White,
        Some(CellClass::Failed) => Color::DarkGray,
    }
}

/// The legend line.
pub const LEGEND: &str = "1-9 period (p ≥ 10)  q quasi-periodic  c chaotic  a aperiodic  x diverged  ! failed  · pending";

fn label(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" {
        "0".into()
    } else {
        s.to_string()
    }
}

impl AtlasMap<'_> {
    fn class(&self, i: usize, j: usize) -> Option<CellClass> {
        self.cells.get(j * self.grid.x.count + i).copied().flatten()
    }

    /// The grid index nearest to the centre of screen slot `k` of `slots` over `n` values.
    fn index(k: usize, slots: usize, n: usize) -> usize {
        (((2 * k + 1) * n) / (2 * slots.max(1))).min(n.saturating_sub(1))
    }

    /// Draw the map with its axis labels and the legend into `area`.
    pub fn render(&self, area: Rect, buf: &mut Buffer) {
        let (gx, gy) = (&self.grid.x, &self.grid.y);
        let y_labels = [label(gy.to), label(gy.from)];
        let left = (y_labels
            .iter()
            .map(|s| s.chars().count())
            .max()
            .unwrap_or(1)
            + gy.name.chars().count()
            + 2) as u16;
        if area.width <= left + 2 || area.height < 4 {
            buf.set_string(area.x, area.y, "atlas: too small", Style::default());
            return;
        }
        let map = Rect {
            x: area.x + left,
            y: area.y,
            width: area.width - left,
            height: area.height - 2,
        };
        // Screen columns and grid rows per character row.
        let cols = usize::from(map.width).min(gx.count);
        let per_char = if self.color { 2 } else { 1 };
        let rows = (usize::from(map.height) * per_char).min(gy.count);
        let text_rows = rows.div_ceil(per_char);
        let cursor_at = self.cursor.map(|(ci, cj)| {
            // The screen slot that shows the cursor's cell (the nearest one).
            let col = (0..cols)
                .min_by_key(|&k| Self::index(k, cols, gx.count).abs_diff(ci))
                .unwrap_or(0);
            let slot = (0..rows)
                .min_by_key(|&k| Self::index(k, rows, gy.count).abs_diff(cj))
                .unwrap_or(0);
            (col, slot)
        });
        for t in 0..text_rows {
            let sy = map.y + t as u16;
            for c in 0..cols {
                let i = Self::index(c, cols, gx.count);
                // Slots count from the bottom (y.from) up; text rows from the top down.
                let upper = rows - 1 - t * per_char;
                let class_at = |slot: usize| self.class(i, Self::index(slot, rows, gy.count));
                let Some(cell) = buf.cell_mut((map.x + c as u16, sy)) else {
                    continue;
                };
                let on_cursor = cursor_at.is_some_and(|(cc, cs)| {
                    cc == c && (cs == upper || (per_char == 2 && upper > 0 && cs == upper - 1))
                });
                if self.color {
                    let top = class_at(upper);
                    let bottom = if upper > 0 { class_at(upper - 1) } else { None };
                    if on_cursor {
                        cell.set_symbol("+").set_style(
                            Style::default()
                                .fg(Color::White)
                                .bg(colour(top))
                                .add_modifier(Modifier::BOLD),
                        );
                    } else {
                        cell.set_symbol("▀")
                            .set_style(Style::default().fg(colour(top)).bg(colour(bottom)));
                    }
                } else {
                    let ch = if on_cursor {
                        '+'
                    } else {
                        letter(class_at(upper))
                    };
                    cell.set_char(ch).set_style(if on_cursor {
                        Style::default().add_modifier(Modifier::REVERSED)
                    } else {
                        Style::default()
                    });
                }
            }
        }
        let plain = Style::default();
        let label_x = area.x + gy.name.chars().count() as u16 + 1;
        buf.set_string(area.x, map.y, &gy.name, plain);
        buf.set_string(label_x, map.y, &y_labels[0], plain);
        let bottom_row = map.y + text_rows.saturating_sub(1) as u16;
        buf.set_string(label_x, bottom_row, &y_labels[1], plain);
        let axis_y = map.y + text_rows as u16;
        let from = format!("{} {}", gx.name, label(gx.from));
        let to = label(gx.to);
        let to_x = (map.x + cols as u16).saturating_sub(to.chars().count() as u16);
        if to_x > map.x + from.chars().count() as u16 {
            buf.set_string(map.x, axis_y, &from, plain);
            buf.set_string(to_x, axis_y, &to, plain);
        } else {
            // Narrower than its labels: both ends in one string.
            let both = format!("{from} … {to}");
            buf.set_stringn(map.x, axis_y, &both, usize::from(map.width), plain);
        }
        buf.set_stringn(area.x, axis_y + 1, LEGEND, usize::from(area.width), plain);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rubscope::analysis::atlas::Axis;

    fn grid(nx: usize, ny: usize) -> AtlasGrid {
        AtlasGrid {
            x: Axis {
                name: "omega".into(),
                from: 2.0,
                to: 6.5,
                count: nx,
            },
            y: Axis {
                name: "mu".into(),
                from: 0.0,
                to: 0.4,
                count: ny,
            },
        }
    }

    #[test]
    fn no_color_shows_one_letter_per_cell_y_upward() {
        let g = grid(4, 3);
        // Row j = 0 (μ = 0): period 1; j = 1: chaotic; j = 2: pending except one quasi-periodic.
        let mut cells = vec![Some(CellClass::Periodic(1)); 4];
        cells.extend(vec![Some(CellClass::Chaotic); 4]);
        cells.extend([None, Some(CellClass::QuasiPeriodic), None, None]);
        let map = AtlasMap {
            grid: &g,
            cells: &cells,
            cursor: Some((2, 0)),
            color: false,
        };
        let mut buf = Buffer::empty(Rect::new(0, 0, 100, 6));
        map.render(*buf.area(), &mut buf);
        let text = crate::tui::view::buffer_to_text(&buf);
        let lines: Vec<&str> = text.lines().collect();
        println!("{text}");
        assert!(
            lines[0].starts_with("mu 0.4") && lines[0].ends_with("·q··"),
            "{text}"
        );
        assert!(lines[1].ends_with("cccc"), "{text}");
        assert!(
            lines[2].starts_with("   0") && lines[2].ends_with("11+1"),
            "{text}"
        );
        assert!(
            lines[3].contains("omega 2") && lines[3].ends_with("6.5"),
            "{text}"
        );
        assert_eq!(lines[4], LEGEND);
    }

    #[test]
    fn colour_packs_two_rows_into_one_half_block() {
        let g = grid(2, 2);
        let cells = [
            Some(CellClass::Periodic(1)),
            Some(CellClass::Periodic(2)),
            Some(CellClass::Chaotic),
            None,
        ];
        let map = AtlasMap {
            grid: &g,
            cells: &cells,
            cursor: None,
            color: true,
        };
        let mut buf = Buffer::empty(Rect::new(0, 0, 40, 5));
        map.render(*buf.area(), &mut buf);
        let x0 = 7; // "mu" + "0.4" + 2
        let a = buf.cell((x0, 0)).unwrap();
        assert_eq!(a.symbol(), "▀");
        assert_eq!((a.fg, a.bg), (Color::Red, Color::Blue));
        let b = buf.cell((x0 + 1, 0)).unwrap();
        assert_eq!((b.fg, b.bg), (Color::Reset, Color::Cyan));
    }

    #[test]
    fn a_large_grid_is_sampled_and_tiny_areas_say_so() {
        let g = grid(500, 300);
        let cells: Vec<Option<CellClass>> = (0..500 * 300)
            .map(|n| {
                Some(if n % 500 < 250 {
                    CellClass::Periodic(1)
                } else {
                    CellClass::Chaotic
                })
            })
            .collect();
        let map = AtlasMap {
            grid: &g,
            cells: &cells,
            cursor: None,
            color: false,
        };
        let mut buf = Buffer::empty(Rect::new(0, 0, 60, 12));
        map.render(*buf.area(), &mut buf);
        let text = crate::tui::view::buffer_to_text(&buf);
        let first = text.lines().next().unwrap();
        let map_part: String = first.chars().skip(8).collect();
        assert_eq!(map_part.len(), 52);
        assert!(
            map_part.starts_with("1111") && map_part.ends_with("cccc"),
            "{map_part}"
        );
        let mut small = Buffer::empty(Rect::new(0, 0, 8, 3));
        map.render(*small.area(), &mut small);
        assert!(crate::tui::view::buffer_to_text(&small).starts_with("atlas: t"));
    }
}
