//! The parameter panel: one row per [`PARAMS`] entry, then the jobs, what is known at the cursor
//! and the last message.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Widget};

use super::plot::{self, Palette, put, width};
use crate::tui::app::{Input, InputTarget, JobState, Message, PARAMS, PerJob, Theme};
use rubscope::analysis::contact::ContactStats;
use rubscope::analysis::rub::Whirl;
use rubscope::analysis::sweep::Direction;
use rubscope::orbit::Bifurcation;
use rubscope::preset::Preset;
use rubscope::session::store::{Analysis, Level, StepInfo};

/// The job kinds in `jobs` order, as the status area names them.
const JOB_NAMES: [&str; 6] = ["sweep", "analysis", "K–ω", "orbits", "atlas", "cascade"];
/// Width of the job name column.
const NAME_W: u16 = 9;

/// What the parameter panel draws: the parameters, the jobs, what is known at the cursor and the
/// last message.
pub struct ParamsPanel<'a> {
    pub preset: &'a Preset,
    /// Whether the parameters differ from the loaded preset's (a `*` in the title).
    pub modified: bool,
    /// The highlighted row of [`PARAMS`].
    pub selected: usize,
    pub input: Option<&'a Input>,
    pub message: Option<&'a Message>,
    pub jobs: &'a PerJob<JobState>,
    /// The branch the analysis follows.
    pub follow: Direction,
    /// The shown level (sweep progress, hysteresis).
    pub level: &'a Level,
    pub analysis: &'a Analysis,
    pub cursor: f64,
    /// What the motion at the cursor is, once known.
    pub motion: Option<String>,
    /// The continued periodic orbit at the cursor.
    pub orbit: Option<rubscope::session::marks::CursorOrbit<'a>>,
    /// The located bifurcation the cursor sits on (after `n` / `N`), if any.
    pub bifurcation: Option<&'a Bifurcation>,
    /// The sweep step at the cursor on the followed branch.
    pub step: Option<&'a StepInfo>,
    /// The contact statistics, rub regime and whirl at the cursor, once known.
    pub contact: Option<ContactStats>,
    /// The name of the preset the parameters were loaded from (or saved as), and whether they
    /// are still exactly its parameters (ω included): only then is its description true.
    pub loaded: (&'a str, bool),
    pub theme: Theme,
}

pub(super) fn render(panel: &ParamsPanel, area: Rect, buf: &mut Buffer) {
    let pal = Palette::new(panel.theme);
    let titles = [
        // A `*` marks parameters changed since the preset was loaded or saved.
        Line::from(format!(
            "Parameters · {}{}",
            panel.preset.name,
            if panel.modified { "*" } else { "" }
        )),
        Line::from(panel.preset.name.as_str()),
    ];
    let block = Block::bordered().title(plot::fit(&titles, area.width.saturating_sub(2)));
    let inner = block.inner(area);
    block.render(area, buf);
    if inner.is_empty() {
        return;
    }
    let w = inner.width;
    let Some(mut y) = put_param_rows(panel, inner, buf) else {
        return;
    };
    let room = usize::from(inner.bottom().saturating_sub(y));
    let lines = status_block(panel, w, pal, room);
    for line in &lines {
        if y >= inner.bottom() {
            return;
        }
        plot::put_line(buf, inner.x, y, line, w);
        y += 1;
    }
}

/// One row per parameter from the top of `inner` (the selected one reversed, the one being
/// edited as its editor); the row under them, or None when they filled `inner`.
fn put_param_rows(panel: &ParamsPanel, inner: Rect, buf: &mut Buffer) -> Option<u16> {
    let w = inner.width;
    let mut y = inner.y;
    for (i, spec) in PARAMS.iter().enumerate() {
        if y >= inner.bottom() {
            return None;
        }
        let editing = match panel.input {
            Some(Input {
                target: InputTarget::Param(j),
                text,
                selected,
            }) if *j == i => Some((text.as_str(), *selected)),
            _ => None,
        };
        match editing {
            Some((text, selected)) => edit_row(buf, inner.x, y, w, spec.label, text, selected),
            None => {
                let value = spec.format(spec.get(panel.preset));
                let style = if i == panel.selected {
                    Style::default().add_modifier(Modifier::REVERSED)
                } else {
                    Style::default()
                };
                row(buf, inner.x, y, w, spec.label, &value, style);
            }
        }
        y += 1;
    }
    Some(y)
}

/// The lines under the parameters in `room` rows `w` wide: a blank row, the status and the
/// message (a bifurcation note, an error) in a fixed place under it, then, after a blank row,
/// as many whole extras as fit in the rows left, in their order (a group that does not fit is
/// left out whole).
fn status_block(panel: &ParamsPanel, w: u16, pal: Palette, room: usize) -> Vec<Line<'static>> {
    let mut status = status_lines(panel, w, pal);
    let extras = extra_lines(panel, w, pal);
    let message = message_lines(panel, w, pal);
    drop_for_room(&mut status, message.len(), room);
    // The r of the section at the cursor, after the "ω = … period-k" line, when it fits beside
    // the status and the message.
    if let Some(r) = section_radii(panel) {
        let r = plot::wrap(&r, w);
        if room >= status.len() + message.len() + r.len() {
            let at = status
                .iter()
                .rposition(|(_, k)| *k == Keep::Cursor)
                .map_or(status.len(), |i| i + 1);
            status.splice(
                at..at,
                r.into_iter().map(|l| (Line::from(l), Keep::AtCursor)),
            );
        }
    }
    let status: Vec<Line> = status.into_iter().map(|(l, _)| l).collect();
    let blank = room > status.len() + message.len();
    let mut lines: Vec<Line> = Vec::with_capacity(room);
    if blank {
        lines.push(Line::default());
    }
    lines.extend(status);
    lines.extend(message);
    let mut left = room.saturating_sub(lines.len() + 1);
    let mut shown_extras = Vec::new();
    for group in extras {
        if group.len() <= left {
            left -= group.len();
            shown_extras.extend(group);
        }
    }
    if !shown_extras.is_empty() {
        lines.push(Line::default());
        lines.extend(shown_extras);
    }
    lines
}

/// Short of room (80×24): the gauges of idle jobs go first, then those of finished ones (the
/// last first), then the branch line, then the gauges of running jobs, so the cursor's class,
/// orbit, K and λ and the whole message (`message` lines) stay; only a message longer than all
/// that (a long export path) takes the lines under the cursor's class too, last first, while
/// it is shown (the next key clears it).
fn drop_for_room(status: &mut Vec<(Line<'static>, Keep)>, message: usize, room: usize) {
    for drop in [
        Keep::Idle,
        Keep::Done,
        Keep::Follow,
        Keep::Running,
        Keep::AtCursor,
    ] {
        while status.len() + message > room {
            let Some(i) = status.iter().rposition(|(_, k)| *k == drop) else {
                break;
            };
            status.remove(i);
        }
    }
}

/// The message (red when it is an error) or the preset name being typed, wrapped.
fn message_lines(panel: &ParamsPanel, w: u16, pal: Palette) -> Vec<Line<'static>> {
    if let Some(Input {
        target: InputTarget::Overwrite(name),
        ..
    }) = panel.input
    {
        return plot::wrap(
            &format!("preset {name} exists: Enter replaces it, Esc keeps it"),
            w,
        )
        .into_iter()
        .map(|l| Line::styled(l, pal.error()))
        .collect();
    }
    if let Some(Input {
        target: InputTarget::PresetName,
        text,
        selected,
    }) = panel.input
    {
        let text_style = if *selected {
            Style::default().add_modifier(Modifier::REVERSED)
        } else {
            Style::default()
        };
        return vec![Line::from(vec![
            Span::styled("save as: ", Style::default().add_modifier(Modifier::BOLD)),
            Span::styled(text.clone(), text_style),
            Span::styled(" ", Style::default().add_modifier(Modifier::REVERSED)),
        ])];
    }
    let Some(m) = panel.message else {
        return Vec::new();
    };
    let style = if m.error {
        pal.error()
    } else {
        Style::default()
    };
    plot::wrap(&m.text, w)
        .into_iter()
        .map(|l| Line::styled(l, style))
        .collect()
}

/// Shown when there is room, in groups of lines kept or dropped whole, most useful first: the
/// sweep's progress per branch, the spread of K over c, where the branches differ, the preset's
/// description (while the parameters are still the preset's, else "modified from <name>").
fn extra_lines(panel: &ParamsPanel, w: u16, pal: Palette) -> Vec<Vec<Line<'static>>> {
    let l = panel.level;
    let count = |d: Direction| format!("{}/{}", l.branches[d].done, l.branches[d].steps.len());
    let (up, down) = (count(Direction::Up), count(Direction::Down));
    let mut groups = vec![
        plot::pack(
            &[&format!("steps up {up}"), &format!("down {down}")],
            "  ",
            w,
        )
        .into_iter()
        .map(Line::from)
        .collect(),
    ];
    if let Some(z) = &panel.analysis.zero_one {
        groups.push(words(
            &format!(
                "K_c ∈ [{}, {}]",
                plot::fixed(z.summary[0], 3),
                plot::fixed(z.summary[4], 3)
            ),
            w,
            Style::default(),
        ));
    }
    let ranges = hysteresis_text(&panel.level.hysteresis());
    if !ranges.is_empty() {
        groups.push(words(
            &format!("up ≠ down at ω {ranges}"),
            w,
            Style::default(),
        ));
    }
    let (name, as_loaded) = panel.loaded;
    if !as_loaded {
        groups.push(words(&format!("modified from {name}"), w, pal.dim()));
    } else if !panel.preset.description.is_empty() {
        groups.push(words(&panel.preset.description, w, pal.dim()));
    }
    groups
}

/// `text` wrapped to `w` at spaces, as lines of `style`.
fn words(text: &str, w: u16, style: Style) -> Vec<Line<'static>> {
    plot::wrap(text, w)
        .into_iter()
        .map(|l| Line::styled(l, style))
        .collect()
}

/// The ω ranges where the branches differ at the precision shown (two decimals): a range whose
/// ends print alike is one ω ("4.98", not "4.98–4.98"), and ranges that touch or overlap once
/// printed are merged ("5.37–5.38, 5.38–5.40" is "5.37–5.40").
fn hysteresis_text(ranges: &[(f64, f64)]) -> String {
    let mut shown: Vec<(String, String)> = Vec::new();
    for (a, b) in ranges {
        let (a, b) = (plot::fixed(*a, 2), plot::fixed(*b, 2));
        match shown.last_mut() {
            Some(last) if last.1 == a => last.1 = b,
            _ => shown.push((a, b)),
        }
    }
    shown
        .into_iter()
        .map(|(a, b)| if a == b { a } else { format!("{a}–{b}") })
        .collect::<Vec<_>>()
        .join(", ")
}

/// "label        value", the value right-aligned (the label is cut first when narrow).
fn row(buf: &mut Buffer, x: u16, y: u16, w: u16, label: &str, value: &str, style: Style) {
    // Fill the row so a highlight spans it.
    for cx in x..x.saturating_add(w) {
        if let Some(c) = buf.cell_mut((cx, y)) {
            c.set_symbol(" ").set_style(style);
        }
    }
    let vw = width(value).min(w);
    put(buf, x, y, label, w.saturating_sub(vw + 1), style);
    put(buf, x + w - vw, y, value, vw, style);
}

/// A parameter row being edited: the text right-aligned and underlined with a block cursor after
/// it; a selected pre-fill is drawn reversed (the first key typed replaces it).
fn edit_row(buf: &mut Buffer, x: u16, y: u16, w: u16, label: &str, text: &str, selected: bool) {
    let bold = Style::default().add_modifier(Modifier::BOLD);
    let lw = width(label);
    put(buf, x, y, label, w, bold);
    // Show the end of the text when it is longer than the room.
    let room = w.saturating_sub(lw + 2);
    let shown: &str = {
        let mut start = 0;
        while width(&text[start..]) > room && start < text.len() {
            start += text[start..].chars().next().map_or(1, char::len_utf8);
        }
        &text[start..]
    };
    let tw = width(shown);
    let tx = x + w.saturating_sub(tw + 1);
    put(
        buf,
        tx,
        y,
        shown,
        tw,
        if selected {
            bold.add_modifier(Modifier::REVERSED)
        } else {
            bold.add_modifier(Modifier::UNDERLINED)
        },
    );
    put(
        buf,
        tx + tw,
        y,
        " ",
        1,
        Style::default().add_modifier(Modifier::REVERSED),
    );
}

/// What a status line is, for dropping lines when the panel is short.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Keep {
    /// The gauge of a job that has not started.
    Idle,
    /// The gauge of a finished job.
    Done,
    /// The gauge of a running job.
    Running,
    /// The branch the analysis follows.
    Follow,
    /// The "ω = … class" line (never dropped).
    Cursor,
    /// What is known at the cursor (orbit, K and λ, r): dropped only for a message that needs
    /// the rows.
    AtCursor,
}

/// The job gauges, the cursor's class (periodic, quasi-periodic, chaotic), the continued orbit
/// there ("period-1 · stable · |μ|max 0.53"), K and λ, the branch, where the analysis started.
fn status_lines(panel: &ParamsPanel, w: u16, pal: Palette) -> Vec<(Line<'static>, Keep)> {
    let mut lines: Vec<(Line<'static>, Keep)> = JOB_NAMES
        .iter()
        .zip(panel.jobs)
        .map(|(name, job)| {
            let keep = match job {
                JobState::Idle => Keep::Idle,
                JobState::Done => Keep::Done,
                _ => Keep::Running,
            };
            (gauge(name, job, w, pal), keep)
        })
        .collect();
    let motion = panel.motion.clone().unwrap_or_else(|| "…".to_string());
    let at = format!("ω = {}", plot::fixed(panel.cursor, 3));
    // "period-1 · partial rub · forward": the class, the rub regime and the whirl together.
    let motion = match panel.contact {
        Some(c) => format!("{motion} · {}", rub_words(&c)),
        None => motion,
    };
    let fields = [at.as_str(), motion.as_str()];
    let backward = panel.contact.is_some_and(|c| c.whirl == Whirl::Backward);
    for (i, l) in plot::pack(&fields, "  ", w).into_iter().enumerate() {
        // The class, regime and whirl are the cursor's line even where they wrap.
        let keep = if i == 0 || l.starts_with(motion.as_str()) {
            Keep::Cursor
        } else {
            Keep::AtCursor
        };
        // A backward whirl (dry whip is the destructive one) is flagged in the warning style.
        let line = if backward && l.contains("BACKWARD") {
            Line::styled(l, pal.warning())
        } else {
            Line::from(l)
        };
        lines.push((line, keep));
    }
    if let Some(c) = panel.contact.filter(|c| c.contact_fraction > 0.0) {
        let fields = contact_fields(&c);
        let fields: Vec<&str> = fields.iter().map(String::as_str).collect();
        for l in plot::pack(&fields, " · ", w) {
            lines.push((Line::from(l), Keep::AtCursor));
        }
    }
    // On a located bifurcation: that orbit's own multipliers there (|μ|max 1 at a doubling),
    // not those of the nearest discretised branch point. As (period, what, what in short, |μ|).
    let orbit: Option<(String, String, String, f64)> = match (panel.bifurcation, panel.orbit) {
        (Some(b), _) => {
            let mu_max = b
                .multipliers
                .iter()
                .map(|m| m[0].hypot(m[1]))
                .fold(0.0, f64::max);
            let what = format!("{} ({})", b.kind.name(), b.kind.mark());
            Some((b.period.to_string(), what, b.kind.mark().into(), mu_max))
        }
        (None, Some(o)) => {
            let state = if o.point.stable { "stable" } else { "unstable" };
            Some((
                o.period.to_string(),
                state.into(),
                state.into(),
                o.point.mu_max,
            ))
        }
        (None, None) => None,
    };
    if let Some((period, what, brief, mu)) = orbit {
        let full = format!("period-{period} · {what} · |μ|max {mu:.2}");
        let short = format!("period-{period} {brief} |μ| {mu:.2}");
        let text: Vec<String> = if width(&full) <= w {
            vec![full]
        } else if width(&short) <= w {
            vec![short]
        } else {
            let mu = format!("|μ| {mu:.2}");
            plot::pack(&[&format!("period-{period}"), &brief, &mu], " ", w)
        };
        for l in text {
            lines.push((Line::from(l), Keep::AtCursor));
        }
    }

    let k = panel
        .analysis
        .zero_one
        .as_ref()
        .map_or_else(|| "…".to_string(), |z| plot::fixed(z.k, 3));
    let lambda = panel
        .analysis
        .lambda
        .map_or_else(|| "…".to_string(), |l| plot::fixed(l, 3).replace('-', "−"));
    lines.push((Line::from(format!("K = {k}  λ = {lambda}")), Keep::AtCursor));
    let start = if panel.analysis.from_branch {
        "from branch"
    } else {
        "from rest"
    };
    let follow = if w >= 26 { "follow" } else { "on" };
    lines.push((
        Line::from(format!("{follow} {} · {start}", panel.follow)),
        Keep::Follow,
    ));
    lines
}

/// "partial rub · forward" (a backward whirl in capitals: it is flagged wherever it appears).
fn rub_words(c: &ContactStats) -> String {
    let whirl = match c.whirl {
        Whirl::Backward => "BACKWARD whirl".to_string(),
        w => w.name().to_string(),
    };
    format!("{} · {whirl}", c.regime.words())
}

/// The contact at the cursor in short: the share of time in contact, impacts a forcing period
/// (a revolution of the shaft; where the rotor leaves the stator), the deepest penetration and
/// the peak force.
fn contact_fields(c: &ContactStats) -> Vec<String> {
    let mut fields = vec![format!("contact {:.1}%", 100.0 * c.contact_fraction)];
    if c.impacts > 0 {
        fields.push(format!("{:.2} impacts/period", c.impacts_per_period));
    }
    fields.push(format!("r−1 ≤ {}", three_digits(c.max_penetration)));
    fields.push(format!("f_r ≤ {}", three_digits(c.peak_force)));
    fields
}

/// `v` to three significant digits (0.0446, 23.3, 1.55e-5).
fn three_digits(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if v.abs() < 1e-4 || v.abs() >= 1e6 {
        return format!("{v:.2e}");
    }
    let decimals = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.decimals$}")
}

/// The r of the stroboscopic points at the cursor: each distinct value of a short cycle
/// ("r = 0.812, 1.034"), else their range ("r ∈ [0.412, 1.021]"). From the analysis orbit, else
/// from the sweep step.
fn section_radii(panel: &ParamsPanel) -> Option<String> {
    let pts: Vec<f64> = match &panel.analysis.orbit {
        Some(o) if !o.poincare.is_empty() => o.poincare.iter().map(|p| p.0).collect(),
        _ => panel.step?.points.iter().map(|p| p.0).collect(),
    };
    let mut distinct: Vec<f64> = Vec::new();
    for r in pts.iter().copied().filter(|r| r.is_finite()) {
        if !distinct
            .iter()
            .any(|d| (d - r).abs() <= 1e-6 * d.abs().max(1.0))
        {
            distinct.push(r);
            if distinct.len() > 4 {
                break;
            }
        }
    }
    if distinct.is_empty() {
        return None;
    }
    if distinct.len() <= 4 {
        distinct.sort_by(f64::total_cmp);
        let shown: Vec<String> = distinct.iter().map(|r| format!("{r:.4}")).collect();
        return Some(format!("r = {}", shown.join(", ")));
    }
    let (lo, hi) = pts
        .iter()
        .filter(|r| r.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &r| {
            (lo.min(r), hi.max(r))
        });
    Some(format!("r ∈ [{lo:.3}, {hi:.3}]"))
}

/// One job as a one-line gauge: "sweep    label ━━━━──── 45%", "✓ done", "✗ message".
fn gauge(name: &str, job: &JobState, w: u16, pal: Palette) -> Line<'static> {
    let name_span = |style: Style| {
        let pad = usize::from(NAME_W.saturating_sub(width(name)));
        Span::styled(format!("{name}{:pad$}", ""), style)
    };
    let rest = w.saturating_sub(NAME_W);
    match job {
        JobState::Idle => Line::from(vec![name_span(pal.dim()), Span::styled("–", pal.dim())]),
        JobState::Done => Line::from(vec![
            name_span(Style::default()),
            Span::styled("✓ done", pal.fg(Color::Green)),
        ]),
        JobState::Failed(msg) => Line::from(vec![
            name_span(pal.error()),
            Span::styled(format!("✗ {msg}"), pal.error()),
        ]),
        JobState::Running { label, done, total } => {
            let pct = if *total > 0 {
                (done.saturating_mul(100) / total).min(100)
            } else {
                0
            };
            let pct_s = format!(" {pct:>3}%");
            let mut spans = vec![name_span(Style::default().add_modifier(Modifier::BOLD))];
            let mut room = rest.saturating_sub(width(&pct_s));
            // The label only whole, with a bar of at least 6 beside it ("0-1 t…" reads as
            // nothing).
            if !label.is_empty() && label != name && width(label) + 1 + 6 <= room {
                room -= width(label) + 1;
                spans.push(Span::raw(format!("{label} ")));
            }
            let filled = if *total > 0 {
                (usize::from(room) * (*done).min(*total)) / total
            } else {
                0
            };
            let empty = usize::from(room).saturating_sub(filled);
            spans.push(Span::styled("━".repeat(filled), pal.fg(Color::Green)));
            spans.push(Span::styled("─".repeat(empty), pal.dim()));
            spans.push(Span::raw(pct_s));
            Line::from(spans)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_print_as_one_omega_when_their_ends_print_alike_and_merge_when_they_touch() {
        // By hand at two decimals: 4.981–4.984 is "4.98"; 5.371–5.38 and 5.38–5.40 touch.
        let got = hysteresis_text(&[(3.05, 3.21), (4.981, 4.984), (5.371, 5.38), (5.38, 5.40)]);
        assert_eq!(got, "3.05–3.21, 4.98, 5.37–5.40");
        assert_eq!(hysteresis_text(&[]), "");
    }

    #[test]
    fn packing_never_splits_a_field() {
        let lines = plot::pack(&["period-4", "unstable", "|μ|max 12.81"], " ", 22);
        assert_eq!(lines, vec!["period-4 unstable", "|μ|max 12.81"]);
        assert_eq!(
            plot::pack(&["steps up 451/451", "down 451/451"], "  ", 30).len(),
            1
        );
    }
}
