//! What covers the panels: the help (from the key table), the preset picker, and the message
//! shown instead of the panels when the terminal is too small.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Modifier, Style};
use ratatui::text::{Line, Span, Text};
use ratatui::widgets::{
    Block, Clear, List, ListItem, ListState, Paragraph, StatefulWidget, Widget, Wrap,
};

use super::plot::{self, Palette, put, width, wrap};
use super::{MIN_HEIGHT, MIN_WIDTH};
use crate::tui::app::{PickerEntry, Theme};
use crate::tui::keys::{self, Binding};

/// "Terminal too small: …", centred, wrapped to the width.
pub(super) fn too_small(area: Rect, buf: &mut Buffer) {
    if area.is_empty() {
        return;
    }
    let text = format!(
        "Terminal too small: {}×{} — rubscope needs at least {MIN_WIDTH}×{MIN_HEIGHT}. \
         Enlarge the window (q quits).",
        area.width, area.height
    );
    let lines = wrap(&text, area.width);
    let n = u16::try_from(lines.len())
        .unwrap_or(u16::MAX)
        .min(area.height);
    let top = area.y + (area.height - n) / 2;
    for (i, line) in lines.iter().take(usize::from(n)).enumerate() {
        let w = width(line).min(area.width);
        let x = area.x + (area.width - w) / 2;
        put(buf, x, top + i as u16, line, w, Style::default());
    }
}

/// A centred box of at most `w` × `h` inside `area`, cleared.
fn boxed(area: Rect, w: u16, h: u16, buf: &mut Buffer) -> Rect {
    let w = w.min(area.width);
    let h = h.min(area.height);
    let r = Rect {
        x: area.x + (area.width - w) / 2,
        y: area.y + (area.height - h) / 2,
        width: w,
        height: h,
    };
    Clear.render(r, buf);
    r
}

/// One item of the help flow.
enum Item {
    Header(&'static str),
    /// A label (keys or a mark) and what it does or means.
    Entry(&'static str, &'static str),
    Blank,
}

/// What the marks in the plots mean (the help's "Marks" section): every mark is a glyph, a line
/// style or a dot density, so they are told apart without colour too.
pub(super) const MARKS: [(&str, &str); 7] = [
    ("▲ │", "the ω cursor on the ω axes, its line"),
    ("━ ┄", "continued orbits: stable, unstable"),
    ("◆■○×", "period doubling, fold, Neimark–Sacker, grazing"),
    ("•", "section points; down sweep where ≠ up (no colour)"),
    ("⣿", "sweep points (braille)"),
    ("+", "the atlas cursor"),
    (
        "NPFR ◂",
        "rub band: none, partial, full, resting; ◂ backward",
    ),
];

/// The help: every binding of the main screen (or of the atlas, when `atlas` is shown), what the
/// marks mean, then typing a value and the preset list, in newspaper columns (as many as it
/// takes to fit, up to three). Where even three do not fit (80×24), the preset list's and then
/// the typing section go first: their keys are in the footer while they are open.
pub(super) fn help(theme: Theme, screen: keys::Mode, area: Rect, buf: &mut Buffer) {
    let pal = Palette::new(theme);
    let all = help_sections(screen);
    let label_w = all
        .iter()
        .flat_map(|(_, t)| t.iter())
        .map(|(label, _)| width(label))
        .max()
        .unwrap_or(0)
        + 1;
    let height_of = |item: &Item, col_w: u16| -> u16 { item_height(item, col_w, label_w) };
    let (its, cols, n, col_w) = columns(&all, area, &height_of);
    let used_h = cols
        .iter()
        .map(|c| c.iter().map(|&i| height_of(&its[i], col_w)).sum::<u16>())
        .max()
        .unwrap_or(0);
    let (box_w, col_w) = box_width(&its, label_w, area, n, col_w);
    let r = boxed(area, box_w, used_h + 2, buf);
    let block = Block::bordered()
        .title(Line::from(" Keys ").style(Style::default().add_modifier(Modifier::BOLD)))
        .title_bottom(Line::from(format!(" {} ", keys::footer(keys::Mode::Help))).right_aligned());
    let inner = block.inner(r);
    block.render(r, buf);
    let col_w = if n == 1 { inner.width } else { col_w };
    for (c, col) in cols.iter().enumerate() {
        let x = inner
            .x
            .saturating_add(col_w.saturating_add(2).saturating_mul(c as u16));
        if x >= inner.right() {
            break;
        }
        let w = col_w.min(inner.right() - x);
        let mut y = inner.y;
        for &i in col {
            if y >= inner.bottom() {
                break;
            }
            y = put_item(buf, &its[i], (x, y), w, label_w, inner.bottom(), pal);
        }
    }
}

/// A section of the help: its name and its (label, help) rows.
type Section = (&'static str, Vec<(&'static str, &'static str)>);

/// The help's sections, in order: the keys of the screen the help was opened on (the main
/// screen's or the atlas's), the marks, typing a value, the preset list.
fn help_sections(screen: keys::Mode) -> [Section; 4] {
    let screen = match screen {
        keys::Mode::Atlas => ("Chaos atlas", keys::ATLAS),
        keys::Mode::Basins => ("Basins of attraction", keys::BASINS),
        _ => ("Main screen", keys::NORMAL),
    };
    [
        (screen.0, entries(screen.1)),
        ("Marks", MARKS.to_vec()),
        ("Typing a value", entries(keys::EDITING)),
        ("Preset list", entries(keys::PICKER)),
    ]
}

/// The help flow of the first `sections` sections, with a blank line between them if `blanks`.
fn items(all: &[Section], sections: usize, blanks: bool) -> Vec<Item> {
    let mut v = Vec::new();
    for (i, (name, table)) in all.iter().take(sections).enumerate() {
        if i > 0 && blanks {
            v.push(Item::Blank);
        }
        v.push(Item::Header(name));
        v.extend(table.iter().map(|&(l, h)| Item::Entry(l, h)));
    }
    v
}

/// How many rows `item` takes in a column `col_w` wide whose labels take `label_w`.
fn item_height(item: &Item, col_w: u16, label_w: u16) -> u16 {
    match item {
        Item::Entry(_, help) => {
            let n = wrap(help, col_w.saturating_sub(label_w).max(8)).len();
            u16::try_from(n.max(1)).unwrap_or(u16::MAX)
        }
        _ => 1,
    }
}

/// The help flows tried in turn, (sections, blank lines between them): all with blanks, all
/// without, then dropping the preset list's and the typing section (their keys are in the
/// footer while they are open).
const FLOWS: [(usize, bool); 4] = [(4, true), (4, false), (3, false), (2, false)];

/// The items shown, their columns (indices into the items), the number of columns and their
/// width: the first flow of [`FLOWS`] that fits in the fewest columns (each at least 34 wide,
/// up to three), else the first two sections in as many columns as the width allows, cut at
/// the bottom.
fn columns(
    all: &[Section],
    area: Rect,
    height_of: &impl Fn(&Item, u16) -> u16,
) -> (Vec<Item>, Vec<Vec<usize>>, u16, u16) {
    let inner_w = area.width.saturating_sub(2);
    let inner_h = area.height.saturating_sub(2);
    for (sections, blanks) in FLOWS {
        for n in 1..=3u16 {
            let col_w = (inner_w.saturating_sub(2 * (n - 1))) / n;
            if col_w < 34 && n > 1 {
                break;
            }
            let its = items(all, sections, blanks);
            let cols = flow(&its, col_w, inner_h, n, height_of);
            if let Some(cols) = cols {
                return (its, cols, n, col_w);
            }
        }
    }
    // Does not fit: as many columns as the width allows, cut at the bottom.
    let n = (inner_w / 36).clamp(1, 3);
    let col_w = (inner_w.saturating_sub(2 * (n - 1))) / n;
    let its = items(all, 2, false);
    let cols = flow(&its, col_w, u16::MAX, n, height_of).unwrap_or_default();
    (its, cols, n, col_w)
}

/// The box's width and the columns' width: as wide as the longest line needs (per column; a
/// line that wraps takes the column), so the box covers no more of the screen than its text.
fn box_width(its: &[Item], label_w: u16, area: Rect, n: u16, col_w: u16) -> (u16, u16) {
    let inner_w = area.width.saturating_sub(2);
    let longest = its
        .iter()
        .map(|it| match it {
            Item::Entry(_, help) => label_w + width(help),
            Item::Header(h) => width(h),
            Item::Blank => 0,
        })
        .max()
        .unwrap_or(0);
    if n == 1 {
        (longest.min(inner_w) + 2, col_w)
    } else {
        let line_w = longest.min(col_w);
        ((line_w * n + 2 * (n - 1) + 2).min(area.width), line_w)
    }
}

/// Write one item at (x, y) in a column `w` wide, not below `bottom`; the row after it.
fn put_item(
    buf: &mut Buffer,
    item: &Item,
    (x, mut y): (u16, u16),
    w: u16,
    label_w: u16,
    bottom: u16,
    pal: Palette,
) -> u16 {
    match item {
        Item::Blank => y += 1,
        Item::Header(h) => {
            put(
                buf,
                x,
                y,
                h,
                w,
                Style::default().add_modifier(Modifier::BOLD | Modifier::UNDERLINED),
            );
            y += 1;
        }
        Item::Entry(label, help) => {
            put(
                buf,
                x,
                y,
                label,
                w,
                pal.fg(plot::UP).add_modifier(Modifier::BOLD),
            );
            let help_x = x + label_w.min(w);
            for line in wrap(help, w.saturating_sub(label_w).max(8)) {
                if y >= bottom {
                    break;
                }
                put(
                    buf,
                    help_x,
                    y,
                    &line,
                    (x + w).saturating_sub(help_x),
                    Style::default(),
                );
                y += 1;
            }
        }
    }
    y
}

/// The (label, help) of each binding of a key table.
fn entries(table: &'static [Binding]) -> Vec<(&'static str, &'static str)> {
    table.iter().map(|b| (b.label, b.help)).collect()
}

/// Distribute the items over columns of height `h` (a header never ends a column, a blank
/// never starts one); None if they need more than `max_cols` columns.
fn flow(
    items: &[Item],
    col_w: u16,
    h: u16,
    max_cols: u16,
    height_of: &impl Fn(&Item, u16) -> u16,
) -> Option<Vec<Vec<usize>>> {
    let mut cols: Vec<Vec<usize>> = vec![Vec::new()];
    let mut used = 0u16;
    for (i, it) in items.iter().enumerate() {
        let ih = height_of(it, col_w);
        let start_of_col = used == 0;
        if start_of_col && matches!(it, Item::Blank) {
            continue;
        }
        // A header needs its first entry below it.
        let need = match it {
            Item::Header(_) => ih + items.get(i + 1).map_or(0, |n| height_of(n, col_w)),
            _ => ih,
        };
        if used + need > h && !start_of_col {
            if matches!(it, Item::Blank) {
                continue;
            }
            cols.push(Vec::new());
            used = 0;
            if cols.len() > usize::from(max_cols) {
                return None;
            }
        }
        if used + ih > h {
            return None;
        }
        if let Some(c) = cols.last_mut() {
            c.push(i);
        }
        used += ih;
    }
    Some(cols)
}

/// The preset list: name and description, where it comes from, errors in red.
pub(super) fn picker(
    theme: Theme,
    entries: &[PickerEntry],
    selected: usize,
    area: Rect,
    buf: &mut Buffer,
) {
    let pal = Palette::new(theme);
    let items: Vec<ListItem> = entries
        .iter()
        .map(|e| {
            let name_style = if e.error.is_some() {
                pal.error().add_modifier(Modifier::BOLD)
            } else {
                Style::default().add_modifier(Modifier::BOLD)
            };
            let first = Line::from(vec![
                Span::styled(e.name.as_str(), name_style),
                Span::raw("  "),
                Span::raw(e.description.as_str()),
            ]);
            let second = match &e.error {
                Some(err) => Line::from(vec![
                    Span::raw("  "),
                    Span::styled(format!("✗ {err}"), pal.error()),
                ]),
                None => Line::from(vec![
                    Span::raw("  "),
                    Span::styled(e.origin.as_str(), pal.dim()),
                ]),
            };
            ListItem::new(Text::from(vec![first, second]))
        })
        .collect();
    let longest = entries
        .iter()
        .map(|e| {
            let first = width(&e.name) + 2 + width(&e.description);
            let second = 2 + e
                .error
                .as_deref()
                .map_or(width(&e.origin), |x| width(x) + 2);
            first.max(second)
        })
        .max()
        .unwrap_or(20);
    let want_w = (longest + 2 + 2).clamp(40, area.width.saturating_sub(4).max(40));
    let n = u16::try_from(entries.len()).unwrap_or(u16::MAX);
    let r = boxed(
        area,
        want_w,
        n.saturating_mul(2).saturating_add(2).max(4),
        buf,
    );
    let block = Block::bordered()
        .title(Line::from(" Presets ").style(Style::default().add_modifier(Modifier::BOLD)))
        .title_bottom(
            Line::from(format!(" {} ", keys::footer(keys::Mode::Picker))).right_aligned(),
        );
    if entries.is_empty() {
        let inner = block.inner(r);
        block.render(r, buf);
        Paragraph::new("no presets found")
            .wrap(Wrap { trim: true })
            .render(inner, buf);
        return;
    }
    let list = List::new(items)
        .block(block)
        .highlight_style(Style::default().add_modifier(Modifier::REVERSED))
        .highlight_symbol("▶ ");
    let mut state = ListState::default().with_selected(Some(selected.min(entries.len() - 1)));
    StatefulWidget::render(list, r, buf, &mut state);
}
