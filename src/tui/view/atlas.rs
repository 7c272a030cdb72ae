//! The atlas map: one field of every cell of a two-parameter atlas ([`AtlasField`]: the class,
//! the rub regime, the whirl, the contact fraction or the penetration), x to the right, y upward.
//!
//! ```text
//!  mu 0.4 ▀▀▀▀▀▀▀▀▀▀▀▀      colour: half blocks, two grid rows per character row
//!         cccc11112222      NO_COLOR: one letter per cell (digits = period)
//!     0   1111+111qqaa      + is the cursor
//!         omega 2 3 4 6.5
//!  period 1-9, p ≥ 10  q quasi-periodic  c chaotic  a aperiodic  …  · not computed
//! ```
//!
//! The contact fields: the regime and the whirl are categories, one colour each and without
//! colour their letters ([`RubRegime::letter`], [`Whirl::letter`]; a backward whirl is flagged
//! in the legend, in capitals and the warning style); the contact fraction is a shade per tenth
//! of the time in contact (letters `0`–`9`, `-` no contact, `#` all the time) and the
//! penetration r − 1 a shade per decade (log scale, letters: the decade's exponent `1` ≥ 0.1 …
//! `6` below 1e-5). A cell whose continuation failed shows its class (`x`, `!`) in every field.
//!
//! When the grid has more cells than the area, each character shows the cell nearest to its
//! centre (nothing is averaged: a class is a category). Rows not computed yet are drawn as `·`
//! (in colour too: a half block is never left in the terminal's default colour, which would
//! read as a class). [`AtlasMap`] is the map alone (`rubscope atlas show`); [`AtlasPanel`] is the
//! explorer's panel around it (title with the progress, the cell under the cursor). Pure
//! drawing; the caller owns the data.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Widget};

use rubscope::analysis::atlas::{
    AtlasField, AtlasGrid, Axis, Cell, CellClass, CellSummary, FieldValue,
};
use rubscope::analysis::rub::{RubRegime, Whirl};
use rubscope::model::Param;

/// An atlas to draw.
pub struct AtlasMap<'a> {
    pub grid: &'a AtlasGrid,
    /// Row-major, `cells[j * x.count + i]`; `None` while not computed.
    pub cells: &'a [Option<CellSummary>],
    /// What the map shows of each cell.
    pub field: AtlasField,
    /// (x index, y index) of the cursor.
    pub cursor: Option<(usize, usize)>,
    /// False under NO_COLOR: letters instead of coloured half blocks.
    pub color: bool,
    /// Name the axes by their symbols (ω, μ, …) instead of the command line's names.
    pub symbols: bool,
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

/// The colour of a computed class (16 ANSI colours).
pub fn colour(class: CellClass) -> Color {
    match class {
        CellClass::Periodic(1) => Color::Blue,
        CellClass::Periodic(2) => Color::Cyan,
        CellClass::Periodic(3 | 4) => Color::Green,
        CellClass::Periodic(_) => Color::Yellow,
        CellClass::QuasiPeriodic => Color::Magenta,
        CellClass::Chaotic => Color::Red,
        CellClass::Aperiodic => Color::Gray,
        CellClass::Diverged => Color::White,
        CellClass::Failed => Color::DarkGray,
    }
}

/// The shades of the continuous fields, low to high (256-colour palette, dark violet to
/// yellow-green): one per tenth of the contact fraction.
pub const RAMP: [Color; 10] = [
    Color::Indexed(54),
    Color::Indexed(55),
    Color::Indexed(61),
    Color::Indexed(67),
    Color::Indexed(31),
    Color::Indexed(37),
    Color::Indexed(36),
    Color::Indexed(72),
    Color::Indexed(113),
    Color::Indexed(149),
];

/// The top shade: contact all the time, the deepest decade of penetration.
pub const RAMP_TOP: Color = Color::Indexed(226);

/// The shade of a cell without contact (contact fraction and penetration 0).
pub const NO_CONTACT: Color = Color::Indexed(236);

/// The decades of penetration r − 1 the map tells apart: 10^−k for k = 1 … this (the last
/// shade is everything below 10^−(k−1)).
pub const DECADES: u8 = 6;

/// The level of a contact fraction: `None` no contact (0), `Some(0..=9)` its tenth
/// (⌊10 f⌋ for 0 < f < 1), `Some(10)` all the time (f = 1).
pub fn fraction_level(f: f64) -> Option<u8> {
    if f.is_nan() || f <= 0.0 {
        None
    } else if f >= 1.0 {
        Some(10)
    } else {
        Some(((10.0 * f).floor() as u8).min(9))
    }
}

/// The decade of a penetration p = r − 1: `None` no contact (p ≤ 0), else k in 1..=[`DECADES`]
/// with 10^−k ≤ p < 10^−(k−1) (1 for p ≥ 0.1, [`DECADES`] for anything below 10^−(DECADES−1)).
pub fn decade(p: f64) -> Option<u8> {
    if p.is_nan() || p <= 0.0 {
        return None;
    }
    // By comparison with the decades' ends (exact literals), not a logarithm's rounding.
    const ENDS: [f64; DECADES as usize - 1] = [1e-1, 1e-2, 1e-3, 1e-4, 1e-5];
    Some(
        ENDS.iter()
            .position(|&end| p >= end)
            .map_or(DECADES, |i| i as u8 + 1),
    )
}

/// The colour of a regime.
pub fn regime_colour(r: RubRegime) -> Color {
    match r {
        RubRegime::NoContact => Color::Green,
        RubRegime::PartialRub => Color::Yellow,
        RubRegime::FullAnnularRub => Color::Red,
        RubRegime::RestingContact => Color::Cyan,
    }
}

/// The colour of a whirl: a backward one in the warning colour.
pub fn whirl_colour(w: Whirl) -> Color {
    match w {
        Whirl::Forward => Color::Blue,
        Whirl::Backward => Color::LightRed,
        Whirl::Mixed => Color::Gray,
    }
}

/// The shade of a penetration decade (the deepest decade, k = 1, brightest).
fn decade_colour(k: u8) -> Color {
    match k {
        1 => RAMP_TOP,
        k => RAMP[usize::from(DECADES - k) * (RAMP.len() - 1) / usize::from(DECADES - 1)],
    }
}

/// The colour of a field's value.
pub fn value_colour(v: FieldValue) -> Color {
    match v {
        FieldValue::Class(c) => colour(c),
        FieldValue::Regime(r) => regime_colour(r),
        FieldValue::Whirl(w) => whirl_colour(w),
        FieldValue::ContactFraction(f) => match fraction_level(f) {
            None => NO_CONTACT,
            Some(10) => RAMP_TOP,
            Some(d) => RAMP[usize::from(d)],
        },
        FieldValue::Penetration(p) => decade(p).map_or(NO_CONTACT, decade_colour),
    }
}

/// The letter of a field's value (NO_COLOR and text output).
pub fn value_letter(v: Option<FieldValue>) -> char {
    match v {
        None => '·',
        Some(FieldValue::Class(c)) => letter(Some(c)),
        Some(FieldValue::Regime(r)) => r.letter(),
        Some(FieldValue::Whirl(w)) => w.letter(),
        Some(FieldValue::ContactFraction(f)) => match fraction_level(f) {
            None => '-',
            Some(10) => '#',
            Some(d) => char::from(b'0' + d),
        },
        Some(FieldValue::Penetration(p)) => decade(p).map_or('-', |k| char::from(b'0' + k)),
    }
}

/// The words of a backward whirl wherever it appears (the explorer's status line's).
pub const BACKWARD_WORDS: &str = "BACKWARD whirl (dry whip)";

/// The legend without colour, in the order it is shown (wrapped at the two-space gaps).
pub const LEGEND: &str = "period 1-9, p ≥ 10  q quasi-periodic  c chaotic  a aperiodic  x diverged  ! failed  · not computed";

/// The legend with colour: a swatch per colour, then what it means.
const COLOUR_LEGEND: [(Option<CellClass>, &str); 10] = [
    (Some(CellClass::Periodic(1)), "period 1"),
    (Some(CellClass::Periodic(2)), "2"),
    (Some(CellClass::Periodic(3)), "3-4"),
    (Some(CellClass::Periodic(5)), "5-16"),
    (Some(CellClass::QuasiPeriodic), "quasi-periodic"),
    (Some(CellClass::Chaotic), "chaotic"),
    (Some(CellClass::Aperiodic), "aperiodic"),
    (Some(CellClass::Diverged), "diverged"),
    (Some(CellClass::Failed), "failed"),
    (None, "not computed"),
];

/// The colour legend in fewer columns (swatch against its label), for narrow panels.
const COMPACT_LEGEND: [(Option<CellClass>, &str); 10] = [
    (Some(CellClass::Periodic(1)), "period 1"),
    (Some(CellClass::Periodic(2)), "2"),
    (Some(CellClass::Periodic(3)), "3-4"),
    (Some(CellClass::Periodic(5)), "5-16"),
    (Some(CellClass::QuasiPeriodic), "quasi-p."),
    (Some(CellClass::Chaotic), "chaotic"),
    (Some(CellClass::Aperiodic), "aperiodic"),
    (Some(CellClass::Diverged), "diverged"),
    (Some(CellClass::Failed), "failed"),
    (None, "not computed"),
];

/// The style of a row that is not computed yet.
fn pending_style(color: bool) -> Style {
    if color {
        Style::default().fg(Color::DarkGray)
    } else {
        Style::default()
    }
}

/// The legend's end in every contact field: the classes of failed cells and pending rows, as
/// (letter, swatch colour or pending, label).
const FAILED_ITEMS: [(char, Option<CellClass>, &str); 3] = [
    ('x', Some(CellClass::Diverged), "diverged"),
    ('!', Some(CellClass::Failed), "failed"),
    ('·', None, "not computed"),
];

/// A swatch of `colour`.
fn swatch(colour: Color) -> Span<'static> {
    Span::styled("█", Style::default().fg(colour))
}

/// The legend's items of a contact field (each a few spans): its values, then the failed cells
/// and the pending rows; `compact` puts each colour swatch against its label. The labels are
/// short: a legend no longer than the class's keeps the map as tall as the class map's.
fn field_items(field: AtlasField, color: bool, compact: bool) -> Vec<Vec<Span<'static>>> {
    let warning = if color {
        Style::default()
            .fg(Color::LightRed)
            .add_modifier(Modifier::BOLD)
    } else {
        Style::default().add_modifier(Modifier::BOLD)
    };
    let plain = Style::default();
    // (letters, swatches, label, label style)
    let mut items: Vec<(String, Vec<Span<'static>>, String, Style)> = Vec::new();
    let mut push = |letters: &str, swatches: Vec<Span<'static>>, label: &str, style: Style| {
        items.push((letters.into(), swatches, label.into(), style));
    };
    match field {
        AtlasField::Class => return legend_items(color, compact),
        AtlasField::Regime => {
            for r in RubRegime::ALL {
                // Short words: the cursor's line and the status line give the full ones.
                let label = match r {
                    RubRegime::FullAnnularRub => "full annular",
                    RubRegime::RestingContact => "resting",
                    r => r.words(),
                };
                push(
                    &r.letter().to_string(),
                    vec![swatch(regime_colour(r))],
                    label,
                    plain,
                );
            }
        }
        AtlasField::Whirl => {
            for w in Whirl::ALL {
                let (label, style) = match w {
                    Whirl::Backward => (BACKWARD_WORDS, warning),
                    w => (w.name(), plain),
                };
                push(
                    &w.letter().to_string(),
                    vec![swatch(whirl_colour(w))],
                    label,
                    style,
                );
            }
        }
        AtlasField::ContactFraction => {
            push("-", vec![swatch(NO_CONTACT)], "no contact", plain);
            let mut ramp = vec![Span::raw("0 ")];
            ramp.extend(RAMP.iter().map(|&c| swatch(c)));
            let label = if color {
                "1 time in contact"
            } else {
                "tenths in contact"
            };
            push("0-9", ramp, label, plain);
            push("#", vec![swatch(RAMP_TOP)], "always", plain);
        }
        AtlasField::Penetration => {
            push("-", vec![swatch(NO_CONTACT)], "none", plain);
            if color {
                let mut ramp = vec![Span::raw(format!("<1e-{} ", DECADES - 1))];
                ramp.extend((1..=DECADES).rev().map(|k| swatch(decade_colour(k))));
                push("", ramp, "≥0.1 r − 1 by decade", plain);
            } else {
                let last = DECADES - 1;
                push("1-6", Vec::new(), "decade of r − 1: 1 ≥ 0.1", plain);
                push(
                    &last.to_string(),
                    Vec::new(),
                    &format!("≥ 1e-{last}"),
                    plain,
                );
                push(&DECADES.to_string(), Vec::new(), "less", plain);
            }
        }
    }
    for (letter, class, label) in FAILED_ITEMS {
        let sw = match class {
            Some(c) => swatch(colour(c)),
            None => Span::styled("·", pending_style(true)),
        };
        items.push((letter.into(), vec![sw], label.into(), plain));
    }
    items
        .into_iter()
        .map(|(letters, swatches, label, style)| {
            if color {
                let mut spans = swatches;
                let gap = if compact { "" } else { " " };
                spans.push(Span::styled(format!("{gap}{label}"), style));
                spans
            } else {
                vec![Span::styled(format!("{letters} {label}"), style)]
            }
        })
        .collect()
}

/// The legend's items, each a few spans; `compact` puts each colour swatch against its label.
fn legend_items(color: bool, compact: bool) -> Vec<Vec<Span<'static>>> {
    if !color {
        return LEGEND
            .split("  ")
            .map(|s| vec![Span::raw(s.to_string())])
            .collect();
    }
    let (table, gap) = if compact {
        (&COMPACT_LEGEND, "")
    } else {
        (&COLOUR_LEGEND, " ")
    };
    table
        .iter()
        .map(|&(class, text)| {
            let swatch = match class {
                Some(c) => Span::styled("█", Style::default().fg(colour(c))),
                None => Span::styled("·", pending_style(true)),
            };
            vec![swatch, Span::raw(format!("{gap}{text}"))]
        })
        .collect()
}

/// `items` wrapped to lines of at most `width` cells, `sep` between items.
fn wrap_items(items: Vec<Vec<Span<'static>>>, sep: &'static str, width: u16) -> Vec<Line<'static>> {
    let mut lines: Vec<Line> = Vec::new();
    let mut current: Vec<Span> = Vec::new();
    let mut used = 0usize;
    let sep_w = Span::raw(sep).width();
    for item in items {
        let w: usize = item.iter().map(Span::width).sum();
        if used > 0 && used + sep_w + w > usize::from(width) {
            lines.push(Line::from(std::mem::take(&mut current)));
            used = 0;
        }
        if used > 0 {
            current.push(Span::raw(sep));
            used += sep_w;
        }
        current.extend(item);
        used += w;
    }
    if !current.is_empty() {
        lines.push(Line::from(current));
    }
    lines
}

/// The legend of `field` wrapped to lines of at most `width` cells, items two spaces apart;
/// the class's with colour in its compact form (one space apart) when that saves a line.
pub fn field_legend_lines(field: AtlasField, color: bool, width: u16) -> Vec<Line<'static>> {
    if field == AtlasField::Class {
        return legend_lines(color, width);
    }
    let full = wrap_items(field_items(field, color, false), "  ", width);
    if !color {
        return full;
    }
    let compact = wrap_items(field_items(field, color, true), " ", width);
    if compact.len() < full.len() {
        compact
    } else {
        full
    }
}

/// The class legend wrapped to lines of at most `width` cells, items two spaces apart; with
/// colour, in its compact form (one space apart) when that saves a line.
pub fn legend_lines(color: bool, width: u16) -> Vec<Line<'static>> {
    let full = wrap_items(legend_items(color, false), "  ", width);
    if !color {
        return full;
    }
    let compact = wrap_items(legend_items(color, true), " ", width);
    if compact.len() < full.len() {
        compact
    } else {
        full
    }
}

/// How the explorer writes the atlas parameter `name` (ω, μ, γ, …: [`Param::symbol`]); a name
/// that is no model parameter as it is.
pub fn symbol(name: &str) -> &str {
    match name.parse::<Param>() {
        Ok(p) => p.symbol(),
        Err(_) => name,
    }
}

/// A short axis label: at most three decimals, trailing zeros dropped.
fn label(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" || s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

fn text_width(s: &str) -> u16 {
    u16::try_from(Span::raw(s).width()).unwrap_or(u16::MAX)
}

/// Where the parts of a map go in an area.
struct Geometry {
    /// The map's cells (one character per column and per `per_char` grid rows).
    map: Rect,
    /// Width of the y label column.
    left: u16,
    /// Grid rows per character row: 2 with colour (half blocks), 1 without.
    per_char: usize,
    /// (text row, label) of the y value in the middle of a tall map.
    middle: Option<(u16, String)>,
    legend: Vec<Line<'static>>,
}

impl AtlasMap<'_> {
    /// The value of the map's field in cell (i, j), once computed.
    fn value(&self, i: usize, j: usize) -> Option<FieldValue> {
        let cell = self
            .cells
            .get(j * self.grid.x.count + i)
            .copied()
            .flatten()?;
        Some(self.field.value(&cell))
    }

    /// The grid index nearest to the centre of screen slot `k` of `slots` over `n` values.
    fn index(k: usize, slots: usize, n: usize) -> usize {
        (((2 * k + 1) * n) / (2 * slots.max(1))).min(n.saturating_sub(1))
    }

    fn name<'b>(&self, axis: &'b Axis) -> &'b str {
        if self.symbols {
            symbol(&axis.name)
        } else {
            &axis.name
        }
    }

    fn geometry(&self, area: Rect) -> Option<Geometry> {
        let gy = &self.grid.y;
        if area.height < 4 {
            return None;
        }
        let mut legend = field_legend_lines(self.field, self.color, area.width);
        // The map keeps at least two rows; the legend gives up lines before it does.
        let most = usize::from(area.height - 3);
        legend.truncate(most);
        // Every field's map is as tall as the class map's (the grid is fitted to that one, so a
        // field shows every cell once): a shorter legend leaves its lines blank.
        let reserved = if self.field == AtlasField::Class {
            legend.len()
        } else {
            legend
                .len()
                .max(legend_lines(self.color, area.width).len().min(most))
        };
        let height = area.height - 1 - reserved as u16;
        let per_char = if self.color { 2 } else { 1 };
        let middle = Self::middle_label(gy, usize::from(height) * per_char, per_char);
        let label_w = [label(gy.from), label(gy.to)]
            .iter()
            .chain(middle.as_ref().map(|(_, l)| l))
            .map(|l| text_width(l))
            .max()
            .unwrap_or(1);
        let left = label_w + text_width(self.name(gy)) + 2;
        if area.width <= left + 2 {
            return None;
        }
        let map = Rect {
            x: area.x + left,
            y: area.y,
            width: area.width - left,
            height,
        };
        Some(Geometry {
            map,
            left,
            per_char,
            middle,
            legend,
        })
    }

    /// On a map of at least seven text rows (`slots` grid rows fit, `per_char` a character):
    /// the middle text row and the y value it shows, so a tall map can be read without the
    /// cursor.
    fn middle_label(gy: &Axis, slots: usize, per_char: usize) -> Option<(u16, String)> {
        let rows = slots.min(gy.count);
        let text_rows = rows.div_ceil(per_char);
        if text_rows < 7 {
            return None;
        }
        let t = text_rows / 2;
        let slot = rows - 1 - t * per_char;
        Some((
            t as u16,
            label(gy.value_at(Self::index(slot, rows, gy.count))),
        ))
    }

    /// The grid size that fills `area` exactly, one cell per character column and per half
    /// block (colour) or character (NO_COLOR): (x count, y count). `self.grid` gives the axis
    /// names and ranges (for the label widths); its counts do not matter.
    pub fn fit(&self, area: Rect) -> (usize, usize) {
        // The label column's width depends on the middle row's value, so on the count: the
        // second pass measures with the count the first one found (the height does not depend
        // on it, so the count is then final).
        let mut grid = self.grid.clone();
        let mut size = (2, 2);
        for _ in 0..2 {
            let probe = AtlasMap {
                grid: &grid,
                cells: &[],
                field: self.field,
                cursor: None,
                color: self.color,
                symbols: self.symbols,
            };
            let Some(g) = probe.geometry(area) else {
                return (2, 2);
            };
            size = (
                usize::from(g.map.width),
                usize::from(g.map.height) * g.per_char,
            );
            grid.x.count = size.0;
            grid.y.count = size.1;
        }
        size
    }

    /// Draw the map with its axis labels and the legend into `area`.
    pub fn render(&self, area: Rect, buf: &mut Buffer) {
        let (gx, gy) = (&self.grid.x, &self.grid.y);
        let Some(Geometry {
            map,
            left,
            per_char,
            middle,
            legend,
        }) = self.geometry(area)
        else {
            buf.set_stringn(
                area.x,
                area.y,
                "atlas: too small",
                usize::from(area.width),
                Style::default(),
            );
            return;
        };
        // Screen columns and grid rows per character row.
        let cols = usize::from(map.width).min(gx.count);
        let rows = (usize::from(map.height) * per_char).min(gy.count);
        let text_rows = rows.div_ceil(per_char);
        self.put_cells(map, (cols, rows, per_char), buf);
        let plain = Style::default();
        let y_name = self.name(gy);
        let label_x = area.x + text_width(y_name) + 1;
        let label_w = usize::from(left.saturating_sub(text_width(y_name) + 1));
        buf.set_string(area.x, map.y, y_name, plain);
        buf.set_stringn(label_x, map.y, label(gy.to), label_w, plain);
        let bottom_row = map.y + text_rows.saturating_sub(1) as u16;
        buf.set_stringn(label_x, bottom_row, label(gy.from), label_w, plain);
        if let Some((t, text)) = middle {
            buf.set_stringn(label_x, map.y + t, text, label_w, plain);
        }
        let axis_y = map.y + text_rows as u16;
        self.x_labels(map.x, axis_y, cols, map.width, buf);
        for (k, line) in legend.iter().enumerate() {
            buf.set_line(area.x, axis_y + 1 + k as u16, line, area.width);
        }
    }

    /// The map's cells: `cols` screen columns and `rows` grid rows (`per_char` a character row)
    /// from the top-left of `map`, each a class's colour (two, with half blocks), `·` pending,
    /// or its letter without colour; the cursor a reversed `+`.
    fn put_cells(
        &self,
        map: Rect,
        (cols, rows, per_char): (usize, usize, usize),
        buf: &mut Buffer,
    ) {
        let (gx, gy) = (&self.grid.x, &self.grid.y);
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
        let pending = pending_style(self.color);
        for t in 0..text_rows {
            let sy = map.y + t as u16;
            for c in 0..cols {
                let i = Self::index(c, cols, gx.count);
                // Slots count from the bottom (y.from) up; text rows from the top down. With
                // half blocks the upper slot is the top half and `upper - 1` the bottom half (a
                // bottom row of an odd count has no lower slot).
                let upper = rows - 1 - t * per_char;
                let lower = (per_char == 2 && upper > 0).then(|| upper - 1);
                let class_at = |slot: usize| self.value(i, Self::index(slot, rows, gy.count));
                let Some(cell) = buf.cell_mut((map.x + c as u16, sy)) else {
                    continue;
                };
                let cursor_slot = cursor_at
                    .filter(|&(cc, cs)| cc == c && (cs == upper || Some(cs) == lower))
                    .map(|(_, cs)| cs);
                if let Some(slot) = cursor_slot {
                    // The cursor: a `+` on its cell's colour (reversed: it stands out on any).
                    let style = match (self.color, class_at(slot)) {
                        (true, Some(v)) => Style::default().fg(value_colour(v)),
                        _ => Style::default(),
                    };
                    cell.set_char('+')
                        .set_style(style.add_modifier(Modifier::REVERSED | Modifier::BOLD));
                } else if self.color {
                    let top = class_at(upper);
                    let bottom = lower.and_then(class_at);
                    match (top, bottom) {
                        (Some(t), Some(b)) => {
                            cell.set_symbol("▀").set_style(
                                Style::default().fg(value_colour(t)).bg(value_colour(b)),
                            );
                        }
                        (Some(t), None) => {
                            cell.set_symbol("▀")
                                .set_style(Style::default().fg(value_colour(t)));
                        }
                        (None, Some(b)) => {
                            cell.set_symbol("▄")
                                .set_style(Style::default().fg(value_colour(b)));
                        }
                        (None, None) => {
                            cell.set_char('·').set_style(pending);
                        }
                    }
                } else {
                    let v = class_at(upper);
                    // Without colour a backward whirl is bold (the legend flags it too).
                    let style = if v == Some(FieldValue::Whirl(Whirl::Backward)) {
                        Style::default().add_modifier(Modifier::BOLD)
                    } else {
                        Style::default()
                    };
                    cell.set_char(value_letter(v)).set_style(style);
                }
            }
        }
    }

    /// The x axis under `cols` map columns from `x0` (`room` columns free): its name and both
    /// ends, and round values between them where they fit.
    fn x_labels(&self, x0: u16, y: u16, cols: usize, room: u16, buf: &mut Buffer) {
        let gx = &self.grid.x;
        let plain = Style::default();
        let from = format!("{} {}", self.name(gx), label(gx.from));
        let to = label(gx.to);
        let to_x = (x0 + cols as u16).saturating_sub(text_width(&to));
        let from_end = x0 + text_width(&from);
        if to_x <= from_end {
            // Narrower than its labels: both ends in one string.
            let both = format!("{from} … {to}");
            buf.set_stringn(x0, y, &both, usize::from(room), plain);
            return;
        }
        buf.set_string(x0, y, &from, plain);
        buf.set_string(to_x, y, &to, plain);
        // The column that shows value v: the slot whose grid index is nearest v's.
        let column = |v: f64| -> Option<u16> {
            let n = gx.count;
            if n < 2 {
                return None;
            }
            let i = (v - gx.from) / (gx.to - gx.from) * (n - 1) as f64;
            (0..cols)
                .min_by(|&a, &b| {
                    let d = |k: usize| (Self::index(k, cols, n) as f64 - i).abs();
                    d(a).total_cmp(&d(b))
                })
                .map(|k| x0 + k as u16)
        };
        let span = gx.to - gx.from;
        let step = [
            0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 2.5, 5.0, 10.0, 20.0, 25.0, 50.0, 100.0,
        ]
        .into_iter()
        .map(|m| m * 10f64.powi((span.log10().floor() as i32) - 1))
        .find(|&step| {
            // A label every ten columns at most: ticks, not a row of numbers.
            let n = (span / step).floor();
            n >= 1.0 && f64::from(cols as u16) / n >= 10.0
        });
        let Some(step) = step else { return };
        let mut last_end = from_end + 1;
        let mut v = (gx.from / step).floor() * step + step;
        while v < gx.to - 1e-9 * span {
            let text = label(v);
            if let Some(x) = column(v)
                && x > last_end
                && x + text_width(&text) + 1 < to_x
            {
                buf.set_string(x, y, &text, plain);
                last_end = x + text_width(&text);
            }
            v += step;
        }
    }
}

/// The grid size that fills an [`AtlasPanel`] in `area` ([`AtlasMap::fit`]) for an atlas of
/// `grid`'s axes (its counts do not matter), with colour's half blocks or not.
pub fn fit_panel(grid: &AtlasGrid, area: Rect, color: bool) -> (usize, usize) {
    let probe = AtlasMap {
        grid,
        cells: &[],
        field: AtlasField::Class,
        cursor: None,
        color,
        symbols: true,
    };
    probe.fit(AtlasPanel::map_area(area))
}

/// What the atlas job is doing, for the panel's title.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Progress<'a> {
    /// Not started (the atlas starts when its view is shown).
    Idle,
    Running,
    Done,
    Failed(&'a str),
}

/// "period-3", "chaotic", …
fn class_words(class: CellClass) -> String {
    match class {
        CellClass::Periodic(k) => format!("period-{k}"),
        other => other.name().to_string(),
    }
}

/// The cell under the cursor of a contact field: "period-1 · partial rub · forward  contact
/// 0.250  r − 1 1.2e-3" (a backward whirl in capitals, as the status line writes it). Where
/// that is wider than `room`, the figures go first, whole: a number is never cut.
fn contact_words(c: &Cell, room: usize) -> String {
    let class = class_words(c.class);
    let Some(k) = c.contact else {
        return class;
    };
    let whirl = match k.whirl {
        Whirl::Backward => "BACKWARD whirl".to_string(),
        w => w.name().to_string(),
    };
    let words = format!("{class} · {} · {whirl}", k.regime.words());
    let contact = format!("  contact {:.3}", k.contact_fraction);
    let depth = format!("  r − 1 {:.1e}", k.max_penetration);
    [
        format!("{words}{contact}{depth}"),
        format!("{words}{contact}"),
        words.clone(),
    ]
    .into_iter()
    .find(|w| w.chars().count() <= room)
    .unwrap_or(words)
}

/// The explorer's atlas panel: a bordered map whose title says what it is and how far it is,
/// and a line naming the cell under the cursor.
pub struct AtlasPanel<'a> {
    pub map: AtlasMap<'a>,
    /// Rows of the grid computed so far.
    pub rows_done: usize,
    /// The continuation direction of the rows ("up" or "down").
    pub direction: &'a str,
    /// Whether λ is computed per cell (chaotic / quasi-periodic told apart).
    pub lyapunov: bool,
    pub progress: Progress<'a>,
    /// The cell under the cursor, once its row is computed.
    pub cursor_cell: Option<&'a Cell>,
}

impl AtlasPanel<'_> {
    /// The area the map gets inside `area` (the panel's border and the cursor line removed).
    pub fn map_area(area: Rect) -> Rect {
        let inner = Block::bordered().inner(area);
        Rect {
            y: inner.y + 1,
            height: inner.height.saturating_sub(1),
            ..inner
        }
    }

    /// The line about the cursor's cell (`+` in the map): its parameters and class, fitted to
    /// `width` columns.
    fn cursor_line(&self, width: u16) -> String {
        let g = self.map.grid;
        let Some((i, j)) = self.map.cursor else {
            return String::new();
        };
        let (x, y) = (g.x.value_at(i), g.y.value_at(j));
        let at = format!("{} {x:.3}  {} {y:.3}", symbol(&g.x.name), symbol(&g.y.name));
        let what = match self.cursor_cell {
            None => "not computed yet".to_string(),
            Some(c) if self.map.field.is_contact() => {
                // "+ " and ": " around the parameters.
                let room = usize::from(width).saturating_sub(at.chars().count() + 4);
                contact_words(c, room)
            }
            Some(c) => {
                let class = class_words(c.class);
                let lambda = c.lambda.map_or(String::new(), |l| format!("  λ {l:.3}"));
                match c.r_range {
                    Some((lo, hi)) => format!("{class}  r {lo:.4}–{hi:.4}{lambda}"),
                    None => class,
                }
            }
        };
        // The `+` names the cursor's mark in the map.
        format!("+ {at}: {what}")
    }

    /// Draw the panel into `area`.
    pub fn render(&self, area: Rect, buf: &mut Buffer) {
        let g = self.map.grid;
        let (x, y) = (symbol(&g.x.name), symbol(&g.y.name));
        let rows = format!("rows {}/{}", self.rows_done, g.y.count);
        let state = match self.progress {
            Progress::Running => format!(" · {rows}"),
            Progress::Idle if self.rows_done < g.y.count => format!(" · {rows} paused"),
            Progress::Done | Progress::Idle => format!(" · {} rows", g.y.count),
            Progress::Failed(_) => format!(" · {rows} failed"),
        };
        let lambda = if self.lyapunov { " · λ" } else { "" };
        let field = self.map.field;
        let titles = if field.is_contact() {
            let words = field.words();
            let mut head = words.chars();
            let capital: String = head
                .next()
                .map(|c| c.to_uppercase().chain(head).collect())
                .unwrap_or_default();
            [
                format!(
                    "{capital} atlas {x} × {y} · {} branch{lambda}{state}",
                    self.direction
                ),
                format!(
                    "Atlas {x} × {y} · {words} · {}{lambda}{state}",
                    self.direction
                ),
                format!("Atlas {x}×{y} · {}{state}", field.name()),
                format!("Atlas · {}", field.name()),
            ]
        } else {
            self.class_titles(x, y, lambda, &state)
        };
        let w = usize::from(area.width.saturating_sub(2));
        let title = titles
            .iter()
            .find(|t| Span::raw(t.as_str()).width() <= w)
            .unwrap_or(&titles[3]);
        self.render_in(title, area, buf);
    }

    /// The titles of the class map, longest first.
    fn class_titles(&self, x: &str, y: &str, lambda: &str, state: &str) -> [String; 4] {
        [
            format!(
                "Chaos atlas {x} × {y} · {} branch{lambda}{state}",
                self.direction
            ),
            format!("Atlas {x} × {y} · {}{lambda}{state}", self.direction),
            format!("Atlas {x}×{y}{state}"),
            "Atlas".to_string(),
        ]
    }

    /// Draw the panel titled `title` into `area`.
    fn render_in(&self, title: &str, area: Rect, buf: &mut Buffer) {
        let block = Block::bordered().title(title);
        let inner = block.inner(area);
        block.render(area, buf);
        if inner.is_empty() {
            return;
        }
        let line = match self.progress {
            Progress::Failed(msg) => Line::styled(
                msg.to_string(),
                if self.map.color {
                    Style::default().fg(Color::Red)
                } else {
                    Style::default().add_modifier(Modifier::BOLD)
                },
            ),
            _ => Line::raw(self.cursor_line(inner.width)),
        };
        buf.set_line(inner.x, inner.y, &line, inner.width);
        self.map.render(Self::map_area(area), buf);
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

    /// Cells of these classes without contact figures.
    fn summaries(cells: &[Option<CellClass>]) -> Vec<Option<CellSummary>> {
        cells
            .iter()
            .map(|c| {
                c.map(|class| CellSummary {
                    class,
                    contact: None,
                })
            })
            .collect()
    }

    fn text(buf: &Buffer) -> String {
        crate::tui::view::buffer_to_text(buf)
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
            cells: &summaries(&cells),
            field: AtlasField::Class,
            cursor: Some((2, 0)),
            color: false,
            symbols: false,
        };
        let mut buf = Buffer::empty(Rect::new(0, 0, 100, 6));
        map.render(*buf.area(), &mut buf);
        let text = text(&buf);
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
        // The cursor is reversed, so it stands out without colour.
        let plus = buf.cell((9, 2)).unwrap();
        assert_eq!(plus.symbol(), "+");
        assert!(plus.modifier.contains(Modifier::REVERSED));
    }

    #[test]
    fn colour_packs_two_rows_into_one_half_block_and_never_paints_a_pending_half() {
        let g = grid(3, 2);
        // Bottom row (j = 0): period 1, period 2, pending; top row (j = 1): chaotic, pending,
        // pending.
        let cells = [
            Some(CellClass::Periodic(1)),
            Some(CellClass::Periodic(2)),
            None,
            Some(CellClass::Chaotic),
            None,
            None,
        ];
        let map = AtlasMap {
            grid: &g,
            cells: &summaries(&cells),
            field: AtlasField::Class,
            cursor: None,
            color: true,
            symbols: false,
        };
        let mut buf = Buffer::empty(Rect::new(0, 0, 60, 5));
        map.render(*buf.area(), &mut buf);
        let x0 = 7; // "mu" + "0.4" + 2
        let a = buf.cell((x0, 0)).unwrap();
        assert_eq!(a.symbol(), "▀");
        assert_eq!((a.fg, a.bg), (Color::Red, Color::Blue));
        // Top pending, bottom period 2: the lower half block alone is painted.
        let b = buf.cell((x0 + 1, 0)).unwrap();
        assert_eq!(b.symbol(), "▄");
        assert_eq!((b.fg, b.bg), (Color::Cyan, Color::Reset));
        // Both pending: a dot, not a colour.
        let c = buf.cell((x0 + 2, 0)).unwrap();
        assert_eq!(c.symbol(), "·");
        assert_eq!(c.bg, Color::Reset);
        // The legend explains the colours with swatches of the same colours.
        let legend = text(&buf);
        assert!(legend.contains("█ period 1"), "{legend}");
        assert!(legend.contains("· not computed"), "{legend}");
        let swatch = (0..60)
            .flat_map(|x| (0..5).map(move |y| (x, y)))
            .find(|&p| buf.cell(p).unwrap().symbol() == "█")
            .unwrap();
        assert_eq!(buf.cell(swatch).unwrap().fg, Color::Blue);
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
            cells: &summaries(&cells),
            field: AtlasField::Class,
            cursor: None,
            color: false,
            symbols: false,
        };
        let mut buf = Buffer::empty(Rect::new(0, 0, 60, 12));
        map.render(*buf.area(), &mut buf);
        let text = text(&buf);
        let first = text.lines().next().unwrap();
        let map_part = first.split_whitespace().last().unwrap();
        assert!(map_part.len() >= 50, "{text}");
        assert!(
            map_part.starts_with("1111") && map_part.ends_with("cccc"),
            "{map_part}"
        );
        let mut small = Buffer::empty(Rect::new(0, 0, 8, 3));
        map.render(*small.area(), &mut small);
        assert!(crate::tui::view::buffer_to_text(&small).starts_with("atlas: t"));
    }

    #[test]
    fn the_legend_wraps_at_item_boundaries_and_fit_fills_the_area() {
        for color in [false, true] {
            let lines = legend_lines(color, 40);
            assert!(lines.len() >= 3, "{lines:?}");
            assert!(lines.iter().all(|l| l.width() <= 40));
            let all: String = lines
                .iter()
                .map(|l| l.to_string())
                .collect::<Vec<_>>()
                .join("  ");
            assert!(all.contains("chaotic") && all.ends_with("not computed"));
        }
        // A grid of the fitted size shows every cell exactly once: each column its own x.
        let g = grid(2, 2);
        let area = Rect::new(0, 0, 50, 14);
        for color in [false, true] {
            let probe = AtlasMap {
                grid: &g,
                cells: &[],
                field: AtlasField::Class,
                cursor: None,
                color,
                symbols: true,
            };
            let (nx, ny) = probe.fit(area);
            let fitted = grid(nx, ny);
            // Column i: period 1 + i % 9 in every row.
            let cells: Vec<Option<CellClass>> = (0..nx * ny)
                .map(|n| Some(CellClass::Periodic(1 + (n % nx) % 9)))
                .collect();
            let map = AtlasMap {
                grid: &fitted,
                cells: &summaries(&cells),
                field: AtlasField::Class,
                cursor: None,
                color: false,
                symbols: true,
            };
            let mut buf = Buffer::empty(area);
            map.render(area, &mut buf);
            let t = text(&buf);
            let first: String = t.lines().next().unwrap().chars().rev().take(nx).collect();
            let want: String = (0..nx)
                .rev()
                .map(|i| char::from(b'1' + (i % 9) as u8))
                .collect();
            assert_eq!(first, want, "{t}");
            assert!(t.starts_with("μ 0.4"), "{t}");
            assert_eq!(ny % if color { 2 } else { 1 }, 0);
        }
    }

    #[test]
    fn the_x_axis_gets_round_labels_between_its_ends_when_wide() {
        let g = grid(120, 4);
        let cells = vec![None; 480];
        let map = AtlasMap {
            grid: &g,
            cells: &summaries(&cells),
            field: AtlasField::Class,
            cursor: None,
            color: false,
            symbols: true,
        };
        let mut buf = Buffer::empty(Rect::new(0, 0, 128, 7));
        map.render(*buf.area(), &mut buf);
        let t = text(&buf);
        let axis = t.lines().nth(4).unwrap();
        assert!(axis.contains("ω 2"), "{t}");
        for v in ["3", "4", "5", "6"] {
            assert!(axis.split_whitespace().any(|w| w == v), "{v}: {axis}");
        }
        assert!(axis.ends_with("6.5"), "{axis}");
        // Rows not computed are dots, not a class.
        assert!(t.lines().next().unwrap().ends_with("····"), "{t}");
    }

    #[test]
    fn the_panel_titles_the_progress_and_names_the_cell_under_the_cursor() {
        let g = grid(6, 40);
        let mut cells = vec![None; 6 * 40];
        cells[6 * 3 + 2] = Some(CellClass::Chaotic);
        let cell = Cell {
            x: g.x.value_at(2),
            class: CellClass::Chaotic,
            r_range: Some((0.98, 1.07)),
            lambda: Some(0.41),
            k: None,
            failure: None,
            contact: None,
        };
        for color in [false, true] {
            let panel = AtlasPanel {
                map: AtlasMap {
                    grid: &g,
                    cells: &summaries(&cells),
                    field: AtlasField::Class,
                    cursor: Some((2, 3)),
                    color,
                    symbols: true,
                },
                rows_done: 12,
                direction: "up",
                lyapunov: true,
                progress: Progress::Running,
                cursor_cell: Some(&cell),
            };
            let mut buf = Buffer::empty(Rect::new(0, 0, 70, 16));
            panel.render(*buf.area(), &mut buf);
            let t = text(&buf);
            println!("{t}");
            let lines: Vec<&str> = t.lines().collect();
            assert!(lines[0].contains("Chaos atlas ω × μ"), "{t}");
            assert!(lines[0].contains("rows 12/40"), "{t}");
            assert!(
                lines[1].contains("ω 3.800  μ 0.031: chaotic  r 0.9800–1.0700  λ 0.410"),
                "{t}"
            );
        }
    }

    #[test]
    fn contact_fractions_go_by_tenths_and_penetrations_by_decades() {
        for (f, level) in [
            (0.0, None),
            (1e-9, Some(0)),
            (0.0999, Some(0)),
            (0.1, Some(1)),
            (0.25, Some(2)),
            (0.9999, Some(9)),
            (1.0, Some(10)),
        ] {
            assert_eq!(fraction_level(f), level, "f = {f}");
        }
        for (p, k) in [
            (0.0, None),
            (2.0, Some(1)),
            (0.1, Some(1)),
            (0.0999, Some(2)),
            (0.01, Some(2)),
            (3e-4, Some(4)),
            (1e-5, Some(5)),
            (9.99e-6, Some(6)),
            (1e-300, Some(6)),
        ] {
            assert_eq!(decade(p), k, "p = {p}");
        }
        let letters: String = [0.0, 0.05, 0.5, 1.0]
            .map(|f| value_letter(Some(FieldValue::ContactFraction(f))))
            .iter()
            .collect();
        assert_eq!(letters, "-05#");
        // Ten shades in order and distinct, none of them the no-contact or top shade.
        let mut all = RAMP.to_vec();
        all.extend([RAMP_TOP, NO_CONTACT]);
        all.sort_by_key(|c| format!("{c:?}"));
        all.dedup();
        assert_eq!(all.len(), RAMP.len() + 2);
    }

    /// Cells of one period-1 class with the given contact figures (f, r − 1, regime, whirl).
    fn contact_cell(f: f64, p: f64, regime: RubRegime, whirl: Whirl) -> Option<CellSummary> {
        Some(CellSummary {
            class: CellClass::Periodic(1),
            contact: Some(rubscope::analysis::atlas::CellContact {
                contact_fraction: f,
                max_penetration: p,
                regime,
                whirl,
            }),
        })
    }

    /// Bottom row (μ = 0): no contact forward; partial rub a quarter of the time 3e-3 deep,
    /// forward; full annular rub all the time 0.2 deep, backward; a diverged cell (no contact
    /// figures). Top row: resting contact 0.04 deep, mixed; then pending.
    fn contact_cells() -> Vec<Option<CellSummary>> {
        use RubRegime::*;
        use Whirl::*;
        vec![
            contact_cell(0.0, 0.0, NoContact, Forward),
            contact_cell(0.25, 3e-3, PartialRub, Forward),
            contact_cell(1.0, 0.2, FullAnnularRub, Backward),
            Some(CellSummary {
                class: CellClass::Diverged,
                contact: None,
            }),
            contact_cell(1.0, 0.04, RestingContact, Mixed),
            None,
            None,
            None,
        ]
    }

    /// Draw `map` on a test terminal of `w` × `h`.
    fn drawn(map: &AtlasMap, w: u16, h: u16) -> Buffer {
        let mut term = ratatui::Terminal::new(ratatui::backend::TestBackend::new(w, h)).unwrap();
        term.draw(|f| map.render(f.area(), f.buffer_mut())).unwrap();
        term.backend().buffer().clone()
    }

    #[test]
    fn contact_fields_draw_their_letters_without_colour_and_flag_a_backward_whirl() {
        let g = grid(4, 2);
        let cells = contact_cells();
        for (field, bottom, top, legend) in [
            (AtlasField::Class, "111x", "1···", LEGEND),
            (
                AtlasField::Regime,
                "NPFx",
                "R···",
                "N no contact  P partial rub",
            ),
            (
                AtlasField::Whirl,
                "ffbx",
                "m···",
                "b BACKWARD whirl (dry whip)",
            ),
            (AtlasField::ContactFraction, "-2#x", "#···", "- no contact"),
            (
                AtlasField::Penetration,
                "-31x",
                "2···",
                "1-6 decade of r − 1: 1 ≥ 0.1  5 ≥ 1e-5  6 less",
            ),
        ] {
            let map = AtlasMap {
                grid: &g,
                cells: &cells,
                field,
                cursor: None,
                color: false,
                symbols: false,
            };
            let buf = drawn(&map, 140, 7);
            let t = text(&buf);
            println!("{t}");
            let lines: Vec<&str> = t.lines().collect();
            assert!(lines[0].ends_with(top), "{field:?}: {t}");
            assert!(lines[1].ends_with(bottom), "{field:?}: {t}");
            assert!(t.contains(legend), "{field:?}: {t}");
            assert!(
                t.contains("x diverged  ! failed  · not computed"),
                "{field:?}: {t}"
            );
            // The backward cell is bold (and the legend's words in capitals).
            let b = buf.cell((7 + 2, 1)).unwrap();
            assert_eq!(
                b.modifier.contains(Modifier::BOLD),
                field == AtlasField::Whirl,
                "{field:?}"
            );
        }
    }

    #[test]
    fn contact_fields_draw_their_colours_with_swatches_in_the_legend() {
        let g = grid(4, 2);
        let cells = contact_cells();
        // (field, colours of the columns as (top, bottom) in one half-block row)
        let cases = [
            (
                AtlasField::Regime,
                [
                    (Color::Cyan, Color::Green),
                    (Color::Reset, Color::Yellow),
                    (Color::Reset, Color::Red),
                ],
            ),
            (
                AtlasField::Whirl,
                [
                    (Color::Gray, Color::Blue),
                    (Color::Reset, Color::Blue),
                    (Color::Reset, Color::LightRed),
                ],
            ),
            (
                AtlasField::ContactFraction,
                [
                    (RAMP_TOP, NO_CONTACT),
                    (Color::Reset, RAMP[2]),
                    (Color::Reset, RAMP_TOP),
                ],
            ),
            (
                AtlasField::Penetration,
                [
                    (decade_colour(2), NO_CONTACT),
                    (Color::Reset, decade_colour(3)),
                    (Color::Reset, RAMP_TOP),
                ],
            ),
        ];
        for (field, columns) in cases {
            let map = AtlasMap {
                grid: &g,
                cells: &cells,
                field,
                cursor: None,
                color: true,
                symbols: false,
            };
            let buf = drawn(&map, 120, 6);
            for (c, &(top, bottom)) in columns.iter().enumerate() {
                let cell = buf.cell((7 + c as u16, 0)).unwrap();
                // A pending top half: the lower half block alone, in the bottom's colour.
                let got = if cell.symbol() == "▄" {
                    (Color::Reset, cell.fg)
                } else {
                    (cell.fg, cell.bg)
                };
                assert_eq!(got, (top, bottom), "{field:?} column {c}");
            }
            // The diverged cell keeps its class's colour in every field.
            let x = buf.cell((7 + 3, 0)).unwrap();
            assert_eq!(x.fg, colour(CellClass::Diverged), "{field:?}");
            let t = text(&buf);
            println!("{t}");
            // Each colour of the map has its swatch in the legend.
            for &(top, bottom) in &columns {
                for want in [top, bottom].into_iter().filter(|&c| c != Color::Reset) {
                    let found = (0..120u16)
                        .flat_map(|x| (2..6u16).map(move |y| (x, y)))
                        .any(|p| {
                            buf.cell(p)
                                .is_some_and(|c| c.symbol() == "█" && c.fg == want)
                        });
                    assert!(found, "{field:?}: no swatch of {want:?}\n{t}");
                }
            }
        }
        // The backward whirl's words in the legend: capitals, bold, the warning colour.
        let map = AtlasMap {
            grid: &g,
            cells: &cells,
            field: AtlasField::Whirl,
            cursor: None,
            color: true,
            symbols: false,
        };
        let buf = drawn(&map, 120, 6);
        let t = text(&buf);
        let (row, line) = t
            .lines()
            .enumerate()
            .find(|(_, l)| l.contains("BACKWARD whirl"))
            .unwrap();
        let col = line.chars().take_while(|&c| c != 'B').count() as u16;
        let b = buf.cell((col, row as u16)).unwrap();
        assert!(b.modifier.contains(Modifier::BOLD) && b.fg == Color::LightRed);
    }

    #[test]
    fn the_panel_titles_a_contact_field_and_names_the_cursors_contact() {
        let g = grid(4, 2);
        let cells = contact_cells();
        let cell = Cell {
            x: g.x.value_at(2),
            class: CellClass::Periodic(1),
            r_range: Some((1.1, 1.2)),
            lambda: None,
            k: None,
            failure: None,
            contact: cells[2].unwrap().contact,
        };
        let panel = AtlasPanel {
            map: AtlasMap {
                grid: &g,
                cells: &cells,
                field: AtlasField::Regime,
                cursor: Some((2, 0)),
                color: false,
                symbols: true,
            },
            rows_done: 1,
            direction: "up",
            lyapunov: false,
            progress: Progress::Running,
            cursor_cell: Some(&cell),
        };
        let mut buf = Buffer::empty(Rect::new(0, 0, 110, 8));
        panel.render(*buf.area(), &mut buf);
        let t = text(&buf);
        println!("{t}");
        let lines: Vec<&str> = t.lines().collect();
        assert!(
            lines[0].contains("Rub regime atlas ω × μ · up branch · rows 1/2"),
            "{t}"
        );
        assert!(
            lines[1].contains(
                "period-1 · full annular rub · BACKWARD whirl  contact 1.000  r − 1 2.0e-1"
            ),
            "{t}"
        );
        // Narrower, the figures go whole, the depth first: no number is cut.
        for (width, ends) in [
            (84, "BACKWARD whirl  contact 1.000"),
            (70, "BACKWARD whirl"),
        ] {
            let mut buf = Buffer::empty(Rect::new(0, 0, width, 8));
            panel.render(*buf.area(), &mut buf);
            let t = text(&buf);
            let line = t.lines().nth(1).unwrap().trim_end_matches(['│', ' ']);
            assert!(line.ends_with(ends), "{width}: {line}");
        }
    }

    /// Every field's legend takes no more lines than the class's at the widths of a panel, so
    /// the map of any field shows every row of the grid fitted to the class map.
    #[test]
    fn no_field_legend_is_taller_than_the_class_legend() {
        for color in [false, true] {
            for width in (40..=200).step_by(4) {
                let class = legend_lines(color, width).len();
                for field in AtlasField::ALL {
                    let lines = field_legend_lines(field, color, width);
                    assert!(
                        lines.len() <= class,
                        "{field:?} colour {color} width {width}: {} lines, class {class}: {lines:?}",
                        lines.len()
                    );
                    assert!(lines.iter().all(|l| l.width() <= usize::from(width)));
                }
            }
        }
    }
}
