//! Rendering tests on synthetic data at fixed sizes.

use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier};

use super::*;
use crate::tui::app::PerJob;
use crate::tui::app::{
    App, Input, InputTarget, JobState, Message, PARAMS, PickerEntry, PlotMarker, ShownBranches,
    Theme,
};
use crate::tui::keys::Binding;
use rubscope::analysis::k_sweep::KPoint;
use rubscope::analysis::poincare::Periodicity;
use rubscope::analysis::sweep::Direction;
use rubscope::preset::Preset;
use rubscope::worker::{JobKind, OrbitData, SpectrumData, ZeroOneData};

/// The Time series view's tests (in their own file, beside the view's).
#[path = "time_series_tests.rs"]
mod time_series_tests;

const SIZES: [(u16, u16); 6] = [(1, 1), (20, 5), (79, 23), (80, 24), (120, 40), (200, 60)];

/// The sweep range [2, 6.5]: data on ω ∈ [2, 4], nothing on (4, 6.5], the cursor at 5.5.
const CURSOR: f64 = 5.5;

fn app_with(color: bool, marker: PlotMarker) -> App {
    let mut app = App::new(Preset::default(), Theme { color, marker });
    app.session.preset.model.omega = CURSOR;
    app.session.results.analysis.omega = CURSOR;
    let level = &mut app.session.results.root;
    level.branches[Direction::Up].points = (0..=200)
        .map(|i| {
            let w = 2.0 + f64::from(i) * 0.01;
            (w, 0.3 + 0.1 * (w - 2.0))
        })
        .collect();
    level.branches[Direction::Down].points = (0..=200)
        .flat_map(|i| {
            let w = 2.0 + f64::from(i) * 0.01;
            if w < 3.0 {
                vec![(w, 0.9)]
            } else {
                vec![(w, 0.8), (w, 1.0)]
            }
        })
        .collect();
    let n = level.k_omega.len();
    for (i, slot) in level.k_omega.iter_mut().enumerate().take(n) {
        let omega = 2.0 + 0.05 * i as f64;
        if omega <= 4.0 + 1e-9 {
            *slot = Some(KPoint {
                index: i,
                omega,
                k: if omega < 3.0 { 0.0 } else { 1.0 },
                summary: [0.0; 5],
                lambda: None,
                warnings: Vec::new(),
                from_cycle: None,
            });
        }
    }
    let tau = std::f64::consts::TAU;
    let loop_ = |k: usize, f: &dyn Fn(f64) -> (f64, f64)| -> Vec<(f64, f64)> {
        (0..k).map(|i| f(tau * i as f64 / k as f64)).collect()
    };
    app.session.results.analysis.orbit = Some(OrbitData {
        omega: CURSOR,
        phase: loop_(400, &|t| (0.5 + 0.1 * t.cos(), 0.2 * t.sin())),
        poincare: vec![(0.6, 0.0)],
        poincare_xy: vec![(0.6, 0.0)],
        xy: loop_(400, &|t| (0.5 * t.cos(), 0.5 * t.sin())),
        trajectory: Vec::new(),
        periodicity: Periodicity::Period(1),
        contact: Default::default(),
        contact_intervals: Vec::new(),
    });
    app.session.results.analysis.spectrum = Some(SpectrumData {
        omega: CURSOR,
        points: (0..=500)
            .map(|i| {
                let f = f64::from(i) * 0.01;
                let a = if (f - 1.0).abs() < 0.015 {
                    0.3
                } else if (f - 2.0).abs() < 0.015 {
                    1e-2
                } else {
                    1e-6
                };
                (f, a)
            })
            .collect(),
        peaks: vec![(1.0, 0.3), (2.0, 1e-2)],
        broadband: 0.01,
        // A forward whirl at 1× (0.25 forward, 0.05 backward) and a backward one at 2×.
        full: (1..500)
            .map(|i| {
                let f = f64::from(i) * 0.01;
                match ((f - 1.0).abs() < 0.005, (f - 2.0).abs() < 0.005) {
                    (true, _) => (f, 0.25, 0.05),
                    (_, true) => (f, 1e-6, 1e-2),
                    _ => (f, 1e-6, 1e-6),
                }
            })
            .collect(),
        directivity_1x: Some(2.0 / 3.0),
    });
    app.session.results.analysis.zero_one = Some(ZeroOneData {
        omega: CURSOR,
        k: 0.998,
        summary: [0.9, 0.95, 0.998, 0.999, 1.0],
        c: 0.7,
        pq: (0..400)
            .map(|i| {
                let t = f64::from(i) * 0.05;
                (t * t.cos() / 10.0, t * t.sin() / 10.0)
            })
            .collect(),
        mc: (1..=100)
            .map(|n| (f64::from(n), 0.5 * f64::from(n)))
            .collect(),
        k_loglog: 1.29,
        warnings: vec!["short series".into()],
        from_cycle: None,
    });
    app.session.results.analysis.lambda = Some(-0.366);
    app.session.results.analysis.from_branch = true;
    app.session.jobs = PerJob([
        JobState::Running {
            label: "sweep".into(),
            done: 300,
            total: 902,
        },
        JobState::Done,
        JobState::Running {
            label: "K–ω".into(),
            done: 41,
            total: 91,
        },
        JobState::Idle,
        JobState::Idle,
        JobState::Idle,
        JobState::Idle,
        JobState::Idle,
    ]);
    app.session.message = Some(Message {
        text: "loaded preset paper".into(),
        error: false,
    });
    app
}

fn app() -> App {
    app_with(true, PlotMarker::Braille)
}

fn panel(p: Panel, app: &App, w: u16, h: u16) -> Buffer {
    let mut buf = Buffer::empty(Rect::new(0, 0, w, h));
    render_panel(p, app, buf.area, &mut buf);
    buf
}

fn screen(app: &App, w: u16, h: u16) -> Buffer {
    let mut term = match Terminal::new(TestBackend::new(w, h)) {
        Ok(t) => t,
        Err(e) => panic!("test backend: {e}"),
    };
    if let Err(e) = term.draw(|f| draw(f, app)) {
        panic!("draw: {e}");
    }
    term.backend().buffer().clone()
}

fn is_braille(sym: &str) -> bool {
    sym.chars()
        .next()
        .is_some_and(|c| ('\u{2800}'..='\u{28FF}').contains(&c) && c != '\u{2800}')
}

fn sym(buf: &Buffer, x: u16, y: u16) -> &str {
    buf.cell((x, y)).map_or("", |c| c.symbol())
}

/// The canvas of the (only) plot in a bordered panel: right of the axis corner └, above it,
/// up to the right border.
fn canvas(buf: &Buffer) -> Rect {
    let a = buf.area;
    for y in a.top()..a.bottom() {
        for x in a.left()..a.right() {
            if sym(buf, x, y) == "└" && x > 0 && sym(buf, x, y.saturating_sub(1)) != " " {
                let mut right = x + 1;
                while right < a.right() && matches!(sym(buf, right, y), "─" | "┴" | "▲") {
                    right += 1;
                }
                let mut top = y;
                while top > 0 && matches!(sym(buf, x, top - 1), "│" | "┤") {
                    top -= 1;
                }
                return Rect::new(x + 1, top, right - x - 1, y - top);
            }
        }
    }
    panic!("no axes in\n{}", buffer_to_text(buf));
}

/// The column of a braille canvas where x is drawn.
fn column(c: Rect, x: f64, [lo, hi]: [f64; 2]) -> u16 {
    let dots = f64::from(c.width) * 2.0;
    c.x + ((x - lo) * (dots - 1.0) / (hi - lo)).round() as u16 / 2
}

fn braille_in(buf: &Buffer, cols: std::ops::Range<u16>, rows: std::ops::Range<u16>) -> usize {
    cols.flat_map(|x| rows.clone().map(move |y| (x, y)))
        .filter(|&(x, y)| is_braille(sym(buf, x, y)))
        .count()
}

fn text(buf: &Buffer) -> String {
    buffer_to_text(buf)
}

#[test]
fn panel_names_parse() {
    for (s, p) in [
        ("params", Panel::Params),
        ("bifurcation", Panel::Bifurcation),
        ("phase", Panel::Phase),
        ("spectrum", Panel::Spectrum),
        ("full-spectrum", Panel::FullSpectrum),
        ("time", Panel::Time),
        ("pq", Panel::ZeroOne),
        ("orbit", Panel::Orbit),
        ("floquet", Panel::Floquet),
        ("k-omega", Panel::KOmega),
        (" K-Omega ", Panel::KOmega),
        ("atlas", Panel::Atlas),
        ("cascade", Panel::Cascade),
        ("basins", Panel::Basins),
    ] {
        assert_eq!(s.parse::<Panel>(), Ok(p));
    }
    let err = "fig2".parse::<Panel>().err().unwrap_or_default();
    assert_eq!(
        err,
        "unknown view `fig2` (one of params, bifurcation, phase, spectrum, full-spectrum, time, pq, orbit, floquet, k-omega, atlas, cascade, basins)"
    );
}

#[test]
fn buffer_to_text_trims_and_joins() {
    let buf = Buffer::with_lines(["ab  ", " c  "]);
    assert_eq!(buffer_to_text(&buf), "ab\n c");
}

#[test]
fn nothing_panics_at_any_size() {
    let mut apps = vec![
        app(),
        App::new(
            Preset::default(),
            Theme {
                color: true,
                marker: PlotMarker::Braille,
            },
        ),
    ];
    let mut help = app();
    help.overlay = Overlay::Help;
    let mut picker = app();
    picker.overlay = Overlay::Picker {
        entries: entries(),
        selected: 1,
    };
    let mut failed = app();
    failed.session.jobs = PerJob([
        JobState::Failed("diverged".into()),
        JobState::Failed("diverged".into()),
        JobState::Failed("diverged".into()),
        JobState::Failed("diverged".into()),
        JobState::Idle,
        JobState::Idle,
        JobState::Idle,
        JobState::Idle,
    ]);
    failed.session.results.analysis.orbit = None;
    apps.extend([
        help,
        picker,
        failed,
        app_with(false, PlotMarker::Dot),
        app_with(true, PlotMarker::Block),
    ]);
    for a in &apps {
        for (w, h) in SIZES {
            let _ = screen(a, w, h);
            for p in [
                Panel::Params,
                Panel::Bifurcation,
                Panel::Phase,
                Panel::Spectrum,
                Panel::ZeroOne,
                Panel::Orbit,
                Panel::KOmega,
            ] {
                let _ = panel(p, a, w, h);
            }
        }
    }
}

#[test]
fn full_screen_shows_every_panel_and_the_footer() {
    let a = app();
    for (w, h) in [(80, 24), (120, 40)] {
        let buf = screen(&a, w, h);
        let t = text(&buf);
        for title in ["Parameters", "Bifurcation", "Phase portrait", "K–ω"] {
            assert!(t.contains(title), "{title} missing at {w}×{h}:\n{t}");
        }
        // Every key hint of the footer is on screen (on one or two lines), none behind "…".
        let full = keys::footer(a.mode());
        let lines: Vec<&str> = t.lines().collect();
        let footer = if lines[lines.len() - 2].contains("Enter edit") {
            format!("{}  {}", lines[lines.len() - 2], lines[lines.len() - 1])
        } else {
            lines[lines.len() - 1].to_string()
        };
        assert_eq!(footer, full, "footer at {w}×{h}");
        assert!(!footer.contains('…'));
        assert!(lines.iter().all(|l| plot::width(l) <= w));
        assert!(!t.contains("too small"));
    }
}

#[test]
fn too_small_says_so_and_draws_no_panel() {
    let a = app();
    for (w, h) in [(79, 23), (79, 40), (120, 23)] {
        let t = text(&screen(&a, w, h));
        assert!(t.contains(&format!("{w}×{h}")), "{t}");
        let flat = t.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(
            flat.contains("at least 80×24") && flat.contains("q quits"),
            "{flat}"
        );
        for title in ["Parameters", "Bifurcation", "Phase portrait", "K–ω"] {
            assert!(!t.contains(title), "{title} drawn at {w}×{h}");
        }
    }
}

#[test]
fn the_analysis_panel_follows_the_view() {
    let mut a = app();
    for (view, title) in [
        (AnalysisView::Phase, "Phase portrait"),
        (AnalysisView::Spectrum, "Spectrum of r"),
        (AnalysisView::FullSpectrum, "Full spectrum of z"),
        (AnalysisView::Time, "Time series"),
        (AnalysisView::ZeroOne, "0-1 test"),
        (AnalysisView::Orbit, "Orbit x–y"),
    ] {
        a.view = view;
        let t = text(&screen(&a, 120, 40));
        assert!(t.contains(title), "{title}:\n{t}");
    }
}

#[test]
fn a_changed_preset_is_marked_in_the_title_and_an_overwrite_asks() {
    let mut a = app();
    assert!(!text(&panel(Panel::Params, &a, 28, 23)).contains("paper*"));
    a.session.preset.model.mu = 0.3;
    let t = text(&panel(Panel::Params, &a, 28, 23));
    assert!(t.contains("Parameters · paper*"), "{t}");
    a.input = Some(Input::prefilled(
        InputTarget::Overwrite("mine".into()),
        String::new(),
    ));
    let t = text(&panel(Panel::Params, &a, 28, 23)).replace(['│', '\n'], "");
    assert!(t.contains("mine exists") && t.contains("Enter"), "{t}");
}

/// The cursor's line names the class, the rub regime and the whirl; the contact line gives the
/// share of time in contact, the impacts a revolution and the depth; a backward whirl is in
/// capitals and in the warning style.
#[test]
fn params_name_the_rub_regime_and_flag_a_backward_whirl() {
    use rubscope::analysis::contact::ContactStats;
    use rubscope::analysis::rub::{RubRegime, Whirl};
    for color in [true, false] {
        let mut a = app_with(color, PlotMarker::Braille);
        let orbit = a.session.results.analysis.orbit.as_mut().unwrap();
        orbit.contact = ContactStats {
            periods: 3.0,
            contact_fraction: 0.078,
            impacts: 3,
            impacts_per_period: 1.0,
            max_penetration: 0.04457,
            peak_force: 23.28,
            regime: RubRegime::PartialRub,
            whirl: Whirl::Forward,
            ..Default::default()
        };
        let t = text(&panel(Panel::Params, &a, 60, 30));
        assert!(
            t.contains("ω = 5.500  period-1 · partial rub · forward"),
            "{t}"
        );
        assert!(
            t.contains("contact 7.8% · 1.00 impacts/period · r−1 ≤ 0.0446"),
            "{t}"
        );
        let orbit = a.session.results.analysis.orbit.as_mut().unwrap();
        orbit.contact.regime = RubRegime::FullAnnularRub;
        orbit.contact.whirl = Whirl::Backward;
        let buf = panel(Panel::Params, &a, 60, 30);
        let t = text(&buf);
        let row = t
            .lines()
            .position(|l| l.contains("full annular rub · BACKWARD whirl"))
            .unwrap_or_else(|| panic!("{t}"));
        let fg = buf.cell((12, row as u16)).map(|c| c.fg).unwrap();
        assert_eq!(fg != ratatui::style::Color::Reset, color, "{fg:?}");
    }
}

#[test]
fn params_lists_every_parameter_and_the_status() {
    let mut a = app();
    a.selected = 2;
    let buf = panel(Panel::Params, &a, 28, 23);
    let t = text(&buf);
    assert!(t.contains("Parameters · paper"), "{t}");
    for spec in PARAMS {
        assert!(t.contains(spec.label), "{}:\n{t}", spec.label);
        assert!(
            t.contains(&spec.format(spec.get(&a.session.preset))),
            "{}:\n{t}",
            spec.label
        );
    }
    for s in [
        "ω = 5.500  period-1",
        "K = 0.998  λ = −0.366",
        "follow up · from branch",
        "✓ done",
        " 33%",
        "loaded preset paper",
    ] {
        assert!(t.contains(s), "{s}:\n{t}");
    }
    // Row 1 + selected is the ζ row, reversed across the panel; the ω row is not.
    let row = 1 + 2;
    assert!(sym(&buf, 1, row) == "ζ");
    for x in 1..27 {
        let m = buf.cell((x, row)).map(|c| c.modifier).unwrap_or_default();
        assert!(m.contains(Modifier::REVERSED), "column {x}");
    }
    let m = buf.cell((1, 1)).map(|c| c.modifier).unwrap_or_default();
    assert!(!m.contains(Modifier::REVERSED));
}

#[test]
fn params_fit_at_the_minimum_size() {
    let t = text(&screen(&app(), 80, 24));
    for s in [
        "tolerance",
        "sweep",
        "analysis",
        "K = 0.998",
        "follow up",
        "loaded preset",
    ] {
        assert!(t.contains(s), "{s}:\n{t}");
    }
}

#[test]
fn a_failed_job_is_red_with_its_message() {
    let mut a = app();
    a.session.jobs[JobKind::KOmega] = JobState::Failed("diverged".into());
    a.session.message = Some(Message {
        text: "the simulation diverged".into(),
        error: true,
    });
    let buf = panel(Panel::Params, &a, 28, 23);
    let t = text(&buf);
    assert!(
        t.contains("✗ diverged") && t.contains("the simulation diverged"),
        "{t}"
    );
    let red = buf.content().iter().filter(|c| c.fg == Color::Red).count();
    assert!(red > 10, "{red}");
}

#[test]
fn editing_shows_the_typed_text_with_a_cursor() {
    let mut a = app();
    a.selected = 1;
    a.input = Some(Input {
        target: InputTarget::Param(1),
        text: "0.04".into(),
        selected: false,
    });
    let buf = panel(Panel::Params, &a, 28, 23);
    let t = text(&buf);
    let row = t.lines().nth(2).unwrap_or_default();
    assert!(row.starts_with("│u") && row.contains("0.04"), "{row}");
    let cursor = (1..27).find(|&x| {
        buf.cell((x, 2))
            .is_some_and(|c| c.modifier.contains(Modifier::REVERSED) && c.symbol() == " ")
    });
    assert!(cursor.is_some(), "no cursor in {row}");

    a.input = Some(Input {
        target: InputTarget::PresetName,
        text: "mine".into(),
        selected: false,
    });
    let t = text(&panel(Panel::Params, &a, 28, 23));
    assert!(t.contains("save as: mine"), "{t}");
}

#[test]
fn without_colour_the_down_branch_has_its_own_marker_where_the_branches_differ() {
    let mut a = app_with(false, PlotMarker::Braille);
    // The test branches differ below ω = 3 only.
    let steps = a.session.results.root.grid.steps;
    a.session.results.root.differ = (0..steps)
        .map(|i| Some(a.session.results.root.grid.omega_at(i) < 3.0))
        .collect();
    let buf = panel(Panel::Bifurcation, &a, 60, 16);
    let t = text(&buf);
    let first = t.lines().next().unwrap_or_default();
    assert!(
        first.contains("up ⣿") && first.contains("down •"),
        "{first}"
    );
    let c = canvas(&buf);
    let dots: Vec<u16> = (c.left()..c.right())
        .filter(|&x| (c.top()..c.bottom()).any(|y| sym(&buf, x, y) == "•"))
        .collect();
    assert!(!dots.is_empty(), "no down marker:\n{t}");
    let at3 = column(c, 3.0, [2.0, 6.5]);
    assert!(
        dots.iter().all(|&x| x <= at3),
        "down drawn where it equals up: {dots:?}\n{t}"
    );

    // B: only up, then only down.
    a.shown = ShownBranches::Up;
    let t = text(&panel(Panel::Bifurcation, &a, 60, 16));
    assert!(
        !t.contains('•') && !t.lines().next().unwrap_or_default().contains("down"),
        "{t}"
    );
    a.shown = ShownBranches::Down;
    let buf = panel(Panel::Bifurcation, &a, 60, 16);
    let first = text(&buf).lines().next().unwrap_or_default().to_string();
    assert!(first.contains("down") && !first.contains("up"), "{first}");
    // The down branch of the test data has r = 0.9 below ω = 3, which up never reaches.
    assert!(
        braille_in(
            &buf,
            c.left()..column(c, 2.9, [2.0, 6.5]),
            c.top()..c.bottom()
        ) > 0
    );
}

#[test]
fn bifurcation_draws_both_branches_axes_and_cursor() {
    let a = app();
    let buf = panel(Panel::Bifurcation, &a, 60, 16);
    let t = text(&buf);
    let first = t.lines().next().unwrap_or_default();
    assert!(
        first.contains("Bifurcation") && first.contains("up ━") && first.contains("down ━"),
        "{first}"
    );
    let c = canvas(&buf);
    let labels = t
        .lines()
        .nth(usize::from(c.bottom() + 1))
        .unwrap_or_default();
    for l in ["ω", "2", "3", "4", "5", "6"] {
        assert!(labels.contains(l), "{l} in {labels}");
    }
    assert!(
        t.lines()
            .nth(usize::from(c.y))
            .is_some_and(|l| l.contains('r')),
        "{t}"
    );
    // Colours of the branches.
    let cyan = buf
        .content()
        .iter()
        .filter(|c| c.fg == Color::Cyan && is_braille(c.symbol()))
        .count();
    let magenta = buf
        .content()
        .iter()
        .filter(|c| c.fg == Color::Magenta && is_braille(c.symbol()))
        .count();
    assert!(cyan > 10 && magenta > 10, "{cyan} {magenta}");
    // The cursor.
    let col = column(c, CURSOR, [2.0, 6.5]);
    let mid = c.y + c.height / 2;
    assert!(is_braille(sym(&buf, col, mid)), "cursor at {col}:\n{t}");
    assert_eq!(buf.cell((col, mid)).map(|c| c.fg), Some(Color::Red));
    assert_eq!(sym(&buf, col, c.bottom()), "▲");
    // Data on ω ∈ [2, 4], none on [4.3, 5.2].
    let (a0, a1) = (column(c, 2.0, [2.0, 6.5]), column(c, 4.0, [2.0, 6.5]));
    let (b0, b1) = (column(c, 4.3, [2.0, 6.5]), column(c, 5.2, [2.0, 6.5]));
    assert!(braille_in(&buf, a0..a1, c.y..c.bottom()) > 20);
    assert_eq!(braille_in(&buf, b0..b1, c.y..c.bottom()), 0, "\n{t}");
}

#[test]
fn the_zero_one_title_says_when_the_series_is_a_repeated_cycle() {
    let mut a = app();
    a.view = AnalysisView::ZeroOne;
    let title = |a: &App| {
        let t = text(&panel(Panel::ZeroOne, a, 140, 20));
        t.lines().next().unwrap_or("").to_string()
    };
    assert!(!title(&a).contains("cycle repeated"), "{}", title(&a));
    if let Some(z) = a.session.results.analysis.zero_one.as_mut() {
        z.from_cycle = Some(2);
    }
    assert!(
        title(&a).contains("period-2 cycle repeated"),
        "{}",
        title(&a)
    );
}

#[test]
fn k_omega_progress_reads_whole_before_the_first_point() {
    let mut a = App::new(
        Preset::default(),
        Theme {
            color: false,
            marker: PlotMarker::Braille,
        },
    );
    a.session.jobs[rubscope::worker::JobKind::KOmega] = JobState::Running {
        label: "points".into(),
        done: 0,
        total: 91,
    };
    let t = text(&panel(Panel::KOmega, &a, 40, 14));
    // The progress text sits on the K = 0.5 row; the label comes with the first point.
    assert!(t.contains("computing… 0%") && !t.contains("K = 0.5"), "{t}");
}

#[test]
fn bifurcation_progress_zoom_and_failure() {
    let mut a = App::new(
        Preset::default(),
        Theme {
            color: true,
            marker: PlotMarker::Braille,
        },
    );
    let t = text(&panel(Panel::Bifurcation, &a, 60, 16));
    assert!(t.contains("computing…") && t.contains("up …"), "{t}");
    assert!(
        t.contains("0.5┤") && t.contains(" 1┤") && t.contains(" 0┤"),
        "range [0, 1.2]:\n{t}"
    );

    a = app();
    a.session.results.root.branches[Direction::Down]
        .points
        .clear();
    let t = text(&panel(Panel::Bifurcation, &a, 60, 16));
    assert!(t.contains("down: computing…"), "{t}");

    a = app();
    let mut zoomed = a.session.results.root.clone();
    zoomed.grid.from = 3.0;
    zoomed.grid.to = 4.0;
    a.session.results.zoomed.push(zoomed);
    a.session.preset.model.omega = 3.5;
    let buf = panel(Panel::Bifurcation, &a, 70, 16);
    let t = text(&buf);
    assert!(t.contains("zoom 1: ω 3.000–4.000"), "{t}");
    let c = canvas(&buf);
    assert_eq!(sym(&buf, column(c, 3.5, [3.0, 4.0]), c.bottom()), "▲");

    a = app();
    a.session.jobs[JobKind::Sweep] = JobState::Failed("the sweep diverged at ω = 3.1".into());
    let buf = panel(Panel::Bifurcation, &a, 60, 16);
    let t = text(&buf);
    assert!(
        t.contains("sweep failed: the sweep diverged at ω = 3.1"),
        "{t}"
    );
    assert_eq!(buf.cell((1, 1)).map(|c| c.fg), Some(Color::Red));
}

#[test]
fn k_omega_plots_the_points_on_the_shared_axis() {
    let a = app();
    let buf = panel(Panel::KOmega, &a, 40, 14);
    let t = text(&buf);
    assert!(t.contains("K–ω") && t.contains("41/91"), "{t}");
    let c = canvas(&buf);
    for l in ["K", "ω", "0.5", "0"] {
        assert!(t.contains(l), "{l}:\n{t}");
    }
    let col = column(c, CURSOR, [2.0, 6.5]);
    assert_eq!(sym(&buf, col, c.bottom()), "▲", "\n{t}");
    assert_eq!(buf.cell((col, c.y + 1)).map(|c| c.fg), Some(Color::Red));
    // K = 0 on [2, 3), 1 on [3, 4]; nothing but the K = 0.5 line beyond 4.3.
    let green = buf
        .content()
        .iter()
        .filter(|c| c.fg == Color::Green && is_braille(c.symbol()))
        .count();
    assert!(green > 5, "{green}\n{t}");
    let gray = buf
        .content()
        .iter()
        .filter(|c| c.fg == Color::DarkGray && is_braille(c.symbol()))
        .count();
    assert!(gray > 5, "the K = 0.5 line\n{t}");
    let (b0, b1) = (column(c, 4.3, [2.0, 6.5]), column(c, 5.2, [2.0, 6.5]));
    for x in b0..b1 {
        for y in c.y..c.bottom() {
            let cell = buf.cell((x, y));
            let stray = cell.is_some_and(|c| is_braille(c.symbol()) && c.fg != Color::DarkGray);
            assert!(!stray, "({x}, {y})\n{t}");
        }
    }
}

#[test]
fn phase_portrait_shows_the_orbit_and_the_section() {
    let a = app();
    let buf = panel(Panel::Phase, &a, 50, 16);
    let t = text(&buf);
    assert!(
        t.lines()
            .next()
            .is_some_and(|l| l.contains("Phase portrait") && l.contains("period-1")),
        "{t}"
    );
    assert!(t.contains('ṙ'), "{t}");
    let c = canvas(&buf);
    assert!(
        t.lines()
            .nth(usize::from(c.bottom() + 1))
            .is_some_and(|l| l.contains('r'))
    );
    assert!(
        braille_in(&buf, c.x..c.right(), c.y..c.bottom()) > 20,
        "{t}"
    );
    let dot = buf
        .content()
        .iter()
        .filter(|c| c.symbol() == "•" && c.fg == Color::Red)
        .count();
    assert_eq!(dot, 1, "the one stroboscopic point\n{t}");
    // The loop is a ring: its centre is empty.
    let (cx, cy) = (c.x + c.width / 2, c.y + c.height / 2);
    assert_eq!(braille_in(&buf, cx - 2..cx + 2, cy - 1..cy + 1), 0, "\n{t}");
}

#[test]
fn the_full_spectrum_draws_forward_right_and_backward_left_of_zero() {
    let a = app();
    let buf = panel(Panel::FullSpectrum, &a, 60, 16);
    let t = text(&buf);
    let first = t.lines().next().unwrap_or_default();
    assert!(
        first.contains("Full spectrum of z") && first.contains("1× directivity +0.67 (forward)"),
        "{first}"
    );
    // The fixture: at 1× 0.25 forward and 0.05 backward, at 2× 1e-2 backward only, 1e-6
    // elsewhere. In the upper half of the canvas (above the floor): ink near +1, −1 and −2 only.
    let c = canvas(&buf);
    let col = |f: f64| c.x + ((f + 4.0) / 8.0 * f64::from(c.width - 1)).round() as u16;
    let top = c.y..c.y + c.height / 2;
    let near = |f: f64| braille_in(&buf, col(f) - 1..col(f) + 2, top.clone());
    assert!(near(1.0) > 0 && near(-1.0) > 0 && near(-2.0) > 0, "\n{t}");
    assert_eq!(near(2.0) + near(3.0) + near(-3.0), 0, "\n{t}");
}

#[test]
fn spectrum_is_logarithmic_with_decade_labels() {
    let a = app();
    let buf = panel(Panel::Spectrum, &a, 60, 16);
    let t = text(&buf);
    let first = t.lines().next().unwrap_or_default();
    assert!(
        first.contains("Spectrum of r")
            && first.contains("discrete")
            && first.contains("off-peak")
            && first.contains("peaks at 1, 2"),
        "{first}"
    );
    assert!(t.contains("1e-2") || t.contains("1e-3"), "{t}");
    assert!(t.contains("f/fω"), "{t}");
    let c = canvas(&buf);
    for l in ["0", "1", "2", "3", "4"] {
        let row = t
            .lines()
            .nth(usize::from(c.bottom() + 1))
            .unwrap_or_default();
        assert!(row.contains(l), "{l} in {row}");
    }
    // Above the noise floor between the peaks (f ∈ [2.5, 3.5]) the top half is empty.
    let (x0, x1) = (column(c, 2.5, [0.0, 4.0]), column(c, 3.5, [0.0, 4.0]));
    assert_eq!(
        braille_in(&buf, x0..x1, c.y..c.y + c.height / 2),
        0,
        "\n{t}"
    );
    assert!(
        braille_in(&buf, x0..x1, c.y..c.bottom()) > 0,
        "the floor\n{t}"
    );
}

#[test]
fn zero_one_shows_walk_msd_and_warning() {
    let a = app();
    let buf = panel(Panel::ZeroOne, &a, 100, 20);
    let t = text(&buf);
    let first = t.lines().next().unwrap_or_default();
    assert!(
        first.contains("0-1 test")
            && first.contains("K = 0.998 (median of 100 c), K′c(c=0.7) = 1.29"),
        "{first}"
    );
    assert!(t.contains("⚠ short series"), "{t}");
    for l in ["p", "q", "n", "M"] {
        assert!(t.contains(l));
    }
    let cyan = buf
        .content()
        .iter()
        .filter(|c| c.fg == Color::Cyan && is_braille(c.symbol()))
        .count();
    let magenta = buf
        .content()
        .iter()
        .filter(|c| c.fg == Color::Magenta && is_braille(c.symbol()))
        .count();
    assert!(cyan > 10 && magenta > 5, "{cyan} {magenta}\n{t}");
    // The walk is in the left half, M_c in the right.
    let left_magenta = buf
        .content()
        .iter()
        .enumerate()
        .filter(|(i, c)| (*i % 100) < 50 && c.fg == Color::Magenta && is_braille(c.symbol()))
        .count();
    assert_eq!(left_magenta, 0);
}

#[test]
fn orbit_has_a_round_clearance_circle() {
    let a = app();
    for (w, h) in [(60, 20), (40, 20), (80, 14)] {
        let buf = panel(Panel::Orbit, &a, w, h);
        let t = text(&buf);
        assert!(t.contains("Orbit x–y"), "{t}");
        let red: Vec<(u16, u16)> = (0..w)
            .flat_map(|x| (0..h).map(move |y| (x, y)))
            .filter(|&(x, y)| {
                buf.cell((x, y))
                    .is_some_and(|c| c.fg == Color::Red && is_braille(c.symbol()))
            })
            .collect();
        assert!(!red.is_empty(), "{t}");
        let (x0, x1) = (
            red.iter().map(|p| p.0).min().unwrap_or(0),
            red.iter().map(|p| p.0).max().unwrap_or(0),
        );
        let (y0, y1) = (
            red.iter().map(|p| p.1).min().unwrap_or(0),
            red.iter().map(|p| p.1).max().unwrap_or(0),
        );
        let ratio = f64::from(x1 - x0 + 1) / f64::from(y1 - y0 + 1);
        assert!((1.6..2.5).contains(&ratio), "{w}×{h}: {ratio}\n{t}");
        // The orbit (radius 0.5) is inside the circle: the corners of the canvas are empty.
        let c = canvas(&buf);
        assert_eq!(braille_in(&buf, c.x..c.x + 3, c.y..c.y + 1), 0, "\n{t}");
        assert!(
            buf.content()
                .iter()
                .any(|c| c.fg == Color::Cyan && is_braille(c.symbol()))
        );
    }
}

#[test]
fn missing_analysis_says_computing_or_why_not() {
    let mut a = app();
    a.session.results.analysis.orbit = None;
    a.session.jobs[JobKind::Analysis] = JobState::Running {
        label: "orbit".into(),
        done: 1,
        total: 4,
    };
    let t = text(&panel(Panel::Phase, &a, 50, 14));
    assert!(t.contains("computing… orbit 25%"), "{t}");
    a.session.jobs[JobKind::Analysis] = JobState::Failed("the simulation diverged".into());
    let buf = panel(Panel::Orbit, &a, 50, 14);
    let t = text(&buf);
    assert!(
        t.contains("analysis failed: the simulation diverged"),
        "{t}"
    );
    assert!(buf.content().iter().any(|c| c.fg == Color::Red));
}

#[test]
fn help_lists_every_binding() {
    let mut a = app();
    a.overlay = Overlay::Help;
    for (w, h) in [(80, 24), (120, 40), (200, 60)] {
        let t = text(&screen(&a, w, h));
        // At 80×24 the typing and preset sections give way to the marks (their keys are in the
        // footer while they are open).
        let others: &[Binding] = if w >= 120 { keys::EDITING } else { &[] };
        for b in keys::NORMAL.iter().chain(others) {
            assert!(t.contains(b.label), "{} at {w}×{h}:\n{t}", b.label);
        }
        if w >= 120 {
            for b in keys::PICKER {
                assert!(t.contains(b.label), "{} at {w}×{h}:\n{t}", b.label);
            }
        }
        // Opened on the atlas: the atlas's keys.
        let mut on_atlas = a.clone();
        on_atlas.session.atlas.shown = true;
        let ta = text(&screen(&on_atlas, w, h));
        for b in keys::ATLAS.iter().chain(others) {
            assert!(ta.contains(b.label), "{} at {w}×{h}:\n{ta}", b.label);
            for word in b.help.split_whitespace() {
                assert!(ta.contains(word), "{word} at {w}×{h}:\n{ta}");
            }
        }
        assert!(ta.contains("Chaos atlas") && !ta.contains("Main screen"));
        let sections: &[&str] = if w >= 120 {
            &["Main screen", "Marks", "Typing a value", "Preset list"]
        } else {
            &["Main screen", "Marks"]
        };
        for s in sections.iter().chain(&["select the previous parameter"]) {
            assert!(t.contains(s), "{s} at {w}×{h}:\n{t}");
        }
        // Every word of every help text is on screen (wrapping may split them over lines).
        for b in keys::NORMAL {
            for word in b.help.split_whitespace() {
                assert!(t.contains(word), "{word} at {w}×{h}:\n{t}");
            }
        }
    }
}

fn entries() -> Vec<PickerEntry> {
    vec![
        PickerEntry {
            name: "paper".into(),
            description: "Litak & Sawicki's parameters".into(),
            origin: "built-in".into(),
            preset: Some(Box::new(Preset::default())),
            error: None,
        },
        PickerEntry {
            name: "soft-stator".into(),
            description: "a softer stator".into(),
            origin: "/home/u/.config/rubscope/presets/soft-stator.toml".into(),
            preset: Some(Box::new(Preset::default())),
            error: None,
        },
        PickerEntry {
            name: "broken".into(),
            description: String::new(),
            origin: "/home/u/.config/rubscope/presets/broken.toml".into(),
            preset: None,
            error: Some("unknown key `omgea`".into()),
        },
    ]
}

#[test]
fn picker_lists_presets_and_highlights_the_selected_one() {
    let mut a = app();
    a.overlay = Overlay::Picker {
        entries: entries(),
        selected: 1,
    };
    let buf = screen(&a, 80, 24);
    let t = text(&buf);
    for s in [
        "Presets",
        "paper",
        "soft-stator",
        "broken",
        "built-in",
        "✗ unknown key `omgea`",
    ] {
        assert!(t.contains(s), "{s}:\n{t}");
    }
    let find = |name: &str| -> (u16, u16) {
        for (y, line) in t.lines().enumerate() {
            if let Some(i) = line.find(name) {
                let x = line[..i].chars().count();
                return (x as u16, y as u16);
            }
        }
        (0, 0)
    };
    let (sx, sy) = find("soft-stator  a softer");
    let (px, py) = find("paper  Litak");
    let reversed = |x, y| {
        buf.cell((x, y))
            .is_some_and(|c| c.modifier.contains(Modifier::REVERSED))
    };
    assert!(reversed(sx, sy), "selected entry\n{t}");
    assert!(!reversed(px, py), "other entry\n{t}");
    let (bx, by) = find("broken");
    assert_eq!(buf.cell((bx, by)).map(|c| c.fg), Some(Color::Red));
}

#[test]
fn no_color_means_no_colour_at_all() {
    let mut a = app_with(false, PlotMarker::Braille);
    a.session.jobs[JobKind::Sweep] = JobState::Failed("diverged".into());
    a.session.message = Some(Message {
        text: "diverged".into(),
        error: true,
    });
    let mut bufs = Vec::new();
    for &view in <AnalysisView as strum::VariantArray>::VARIANTS {
        a.view = view;
        bufs.push(screen(&a, 120, 40));
    }
    a.overlay = Overlay::Help;
    bufs.push(screen(&a, 120, 40));
    a.overlay = Overlay::Picker {
        entries: entries(),
        selected: 2,
    };
    bufs.push(screen(&a, 120, 40));
    for buf in &bufs {
        for c in buf.content() {
            assert_eq!((c.fg, c.bg), (Color::Reset, Color::Reset), "{c:?}");
        }
        assert!(
            buf.content().iter().any(|c| is_braille(c.symbol())),
            "{}",
            buffer_to_text(buf)
        );
    }
}

#[test]
fn dot_and_block_markers_replace_braille() {
    for (marker, sym) in [(PlotMarker::Dot, "•"), (PlotMarker::Block, "█")] {
        let a = app_with(true, marker);
        let buf = screen(&a, 120, 40);
        assert!(
            !buf.content().iter().any(|c| is_braille(c.symbol())),
            "{marker:?}"
        );
        assert!(
            buf.content().iter().any(|c| c.symbol() == sym),
            "{marker:?}"
        );
    }
}

/// `cargo test --release tui::view::tests::print_screens -- --ignored --nocapture`
#[test]
#[ignore = "prints screens for the README"]
fn print_screens() {
    let mut a = app();
    if std::env::var_os("BIG").is_some() {
        a.view = AnalysisView::ZeroOne;
        println!("{}\n", text(&screen(&a, 200, 60)));
        return;
    }
    for (w, h) in [(80, 24), (120, 40)] {
        println!("{}\n", text(&screen(&a, w, h)));
    }
    for view in [
        AnalysisView::Spectrum,
        AnalysisView::ZeroOne,
        AnalysisView::Orbit,
    ] {
        a.view = view;
        println!("{}\n", text(&screen(&a, 80, 24)));
        println!("{}\n", text(&screen(&a, 120, 40)));
    }
    a.overlay = Overlay::Help;
    println!("{}\n", text(&screen(&a, 80, 24)));
    println!("{}\n", text(&screen(&a, 120, 40)));
    a.overlay = Overlay::Picker {
        entries: entries(),
        selected: 1,
    };
    println!("{}\n", text(&screen(&a, 80, 24)));
}

#[test]
fn the_screen_names_units_the_section_radii_and_the_k_half_line() {
    let mut a = app();
    let t = text(&screen(&a, 120, 40));
    for s in [
        "transient periods",
        "recorded periods",
        "r = 0.6000",
        "K = 0.5",
    ] {
        assert!(t.contains(s), "{s}:\n{t}");
    }
    a.view = AnalysisView::Spectrum;
    let t = text(&screen(&a, 120, 40));
    assert!(t.contains("off-peak"), "{t}");
}

#[test]
fn the_zero_one_view_has_the_fit_line_and_k_prime_of_n_when_tall() {
    let a = app();
    let tall = text(&panel(Panel::ZeroOne, &a, 80, 24));
    assert!(tall.contains("K′"), "K′_c(n) plot:\n{tall}");
    let short = text(&panel(Panel::ZeroOne, &a, 80, 12));
    assert!(!short.contains("K′┤") && !short.contains("K′ "), "{short}");
}

#[test]
fn least_squares_recovers_a_line_and_refuses_degenerate_input() {
    // Points on M = 3n + 2 with alternating ±1 noise, whose fit is the line itself (the noise
    // is orthogonal to 1 and to n − n̄ for an even count of equally spaced n).
    let pts: Vec<(f64, f64)> = (0..100)
        .map(|i| {
            let n = f64::from(i);
            let noise = if i % 4 == 0 || i % 4 == 3 { 1.0 } else { -1.0 };
            (n, 3.0 * n + 2.0 + noise)
        })
        .collect();
    let (a, b) = rubscope::figure::paper::linear_fit(&pts).unwrap();
    assert!((a - 3.0).abs() < 1e-12 && (b - 2.0).abs() < 1e-9, "{a} {b}");
    assert!(rubscope::figure::paper::linear_fit(&[(1.0, 2.0)]).is_none());
    assert!(rubscope::figure::paper::linear_fit(&[(1.0, 2.0), (1.0, 3.0)]).is_none());
}

#[test]
fn long_words_such_as_paths_are_broken_not_cut() {
    let lines = plot::wrap(
        "exported 9 files to rubscope-export-20261215-013000-w3.600-up-partial",
        20,
    );
    assert!(lines.iter().all(|l| plot::width(l) <= 20), "{lines:?}");
    assert_eq!(
        lines.concat().replace(' ', ""),
        "exported9filestorubscope-export-20261215-013000-w3.600-up-partial"
    );
}

#[test]
fn a_tall_screen_shows_a_second_analysis_view_under_the_parameters() {
    let a = app();
    let t = text(&screen(&a, 200, 60));
    assert!(
        t.contains("Phase portrait") && t.contains("Spectrum of r"),
        "{t}"
    );
    let t = text(&screen(&a, 120, 40));
    assert!(
        !t.contains("Spectrum of r"),
        "only when there is room:\n{t}"
    );
}

/// The paper's family over ω ∈ [4.5, 4.6] on a level of that range, the cursor at `cursor`.
fn app_with_family(color: bool, cursor: f64) -> App {
    let mut a = app_with(color, PlotMarker::Braille);
    let level = &mut a.session.results.root;
    level.grid.from = 4.5;
    level.grid.to = 4.6;
    // The sweep's points apart from the branches (so what is measured is the overlay).
    level.branches[rubscope::analysis::sweep::Direction::Up].points = (0..=100)
        .map(|i| (4.5 + 0.001 * f64::from(i), 1.05))
        .collect();
    level.branches[rubscope::analysis::sweep::Direction::Down]
        .points
        .clear();
    level.family = Some(orbits::first_doubling_family().clone());
    a.session.preset.model.omega = cursor;
    a.session.results.analysis.omega = cursor;
    a.session.jobs[rubscope::worker::JobKind::Orbits] = JobState::Done;
    a
}

#[test]
fn the_bifurcation_diagram_overlays_the_branches_with_a_legend_and_marks() {
    for color in [true, false] {
        for (w, h) in [(52, 13), (92, 21), (164, 32)] {
            let a = app_with_family(color, 4.55);
            let buf = panel(Panel::Bifurcation, &a, w, h);
            let t = text(&buf);
            let title = t.lines().next().unwrap_or("");
            assert!(title.contains('◆') && title.contains("PD"), "{w}×{h}:\n{t}");
            if w >= 90 {
                assert!(
                    title.contains("orbits ━ stable ┄ unstable"),
                    "{w}×{h}:\n{t}"
                );
            }
            // The doubling is marked once per branch that has it, in the plot.
            assert!(t.lines().skip(1).any(|l| l.contains('◆')), "{w}×{h}:\n{t}");
            // The mark is bold (and yellow with colour).
            let c = canvas(&buf);
            let mark = (c.top()..c.bottom())
                .flat_map(|y| (c.left()..c.right()).map(move |x| (x, y)))
                .find(|&(x, y)| sym(&buf, x, y) == "◆")
                .and_then(|p| buf.cell(p));
            let mark = mark.expect("a mark on the canvas");
            assert!(mark.modifier.contains(Modifier::BOLD));
            assert_eq!(mark.fg == Color::Yellow, color);
        }
    }
}

#[test]
fn the_unstable_branch_is_dotted_where_the_stable_one_was_solid() {
    // With colour: beyond the doubling the period-1 strand (r ≈ 0.888) thins to a dot in four;
    // before it, it is a solid line.
    let a = app_with_family(true, 4.5);
    let buf = panel(Panel::Bifurcation, &a, 120, 30);
    let c = canvas(&buf);
    let x_pd = column(c, 4.5563, [4.5, 4.6]);
    let dots = |cols: std::ops::Range<u16>| -> usize {
        (c.top()..c.bottom())
            .map(|y| {
                cols.clone()
                    .map(|x| {
                        sym(&buf, x, y)
                            .chars()
                            .next()
                            .filter(|ch| ('\u{2801}'..='\u{28FF}').contains(ch))
                            .map_or(0, |ch| (ch as u32 - 0x2800).count_ones() as usize)
                    })
                    .sum::<usize>()
            })
            .max()
            .unwrap_or(0)
    };
    let before = dots(c.left() + 2..x_pd - 2);
    let after = dots(x_pd + 3..c.right() - 1);
    let (nb, na) = (x_pd - 2 - c.left() - 2, c.right() - 1 - x_pd - 3);
    assert!(
        before as f64 >= 1.5 * f64::from(nb),
        "solid: {before} dots in {nb} cells"
    );
    assert!(after > 0, "{}", text(&buf));
    assert!(
        (after as f64) < 0.9 * f64::from(na),
        "the densest row right of the doubling is the period-2 or the dotted one: {after} dots in {na} cells\n{}",
        text(&buf)
    );
}

/// Cells of `rect` in `buf` whose symbol is one of `glyphs`.
fn count_glyphs(buf: &Buffer, rect: Rect, glyphs: &[&str]) -> usize {
    (rect.top()..rect.bottom())
        .flat_map(|y| (rect.left()..rect.right()).map(move |x| (x, y)))
        .filter(|&(x, y)| glyphs.contains(&sym(buf, x, y)))
        .count()
}

#[test]
fn without_colour_every_mark_of_the_diagram_is_its_own_glyph_and_is_named() {
    // The paper's first doubling (ω ≈ 4.556 in [4.5, 4.6]): the sweep at r = 1.05 (braille),
    // the period-1 orbit stable then unstable, the period-2 branch, the cursor at 4.53.
    for (w, h) in [(80, 24), (120, 40), (200, 60)] {
        let a = app_with_family(false, 4.53);
        let full = screen(&a, w, h);
        let s = Screen::of(
            full.area,
            footer_lines(&keys::footer(a.mode()), w).len() as u16,
        );
        let buf = panel(
            Panel::Bifurcation,
            &a,
            s.bifurcation.width,
            s.bifurcation.height,
        );
        let t = text(&buf);
        let c = canvas(&buf);
        // The cursor: ▲ on the ω axis and a column of │ above it (no braille line).
        let tri = (c.left()..c.right())
            .find(|&x| sym(&buf, x, c.bottom()) == "▲")
            .unwrap_or_else(|| panic!("no ▲ at {w}×{h}:\n{t}"));
        let line = (c.top()..c.bottom())
            .filter(|&y| sym(&buf, tri, y) == "│")
            .count();
        assert!(
            line + 2 >= usize::from(c.height),
            "the cursor line is │ ({line} of {} rows) at {w}×{h}:\n{t}",
            c.height
        );
        // Orbits are line glyphs: solid before the doubling, dashed after it.
        let x_pd = column(c, 4.5563, [4.5, 4.6]);
        // (A segment across the change of stability is drawn unstable: two cells of slack.)
        let left = Rect::new(c.x, c.y, x_pd.saturating_sub(c.x + 3), c.height);
        let right = Rect::new(x_pd + 2, c.y, c.right().saturating_sub(x_pd + 2), c.height);
        assert!(
            count_glyphs(&buf, left, &["━", "┃"]) >= usize::from(left.width) / 2,
            "stable ━ left of the doubling at {w}×{h}:\n{t}"
        );
        assert!(
            count_glyphs(&buf, right, &["┄", "┆"]) >= 2,
            "unstable ┄ right of the doubling at {w}×{h}:\n{t}"
        );
        assert_eq!(count_glyphs(&buf, left, &["┄", "┆"]), 0, "{w}×{h}:\n{t}");
        // The only braille left is the sweep's row (r = 1.05): orbits and cursor draw none.
        let rows_with_braille: Vec<u16> = (c.top()..c.bottom())
            .filter(|&y| braille_in(&buf, c.left()..c.right(), y..y + 1) > 0)
            .collect();
        assert_eq!(rows_with_braille.len(), 1, "{w}×{h}:\n{t}");
        // The title names every glyph it shows, in words.
        let title = t.lines().next().unwrap_or("");
        for (glyph, word) in [("━", "stable"), ("┄", "unstable"), ("◆", "PD")] {
            assert!(
                !title.contains(glyph) || title.contains(word),
                "{glyph} without {word} at {w}×{h}: {title}"
            );
        }
        // The help explains every mark, in words, at every size.
        let mut helped = a.clone();
        helped.overlay = Overlay::Help;
        let ht = text(&screen(&helped, w, h));
        for (glyph, words) in overlay::MARKS {
            assert!(ht.contains(glyph), "{glyph} in the help at {w}×{h}:\n{ht}");
            for word in words.split_whitespace() {
                assert!(ht.contains(word), "{word} in the help at {w}×{h}:\n{ht}");
            }
        }
    }
}

#[test]
fn the_floquet_view_shows_the_multipliers_of_the_orbit_at_the_cursor() {
    for color in [true, false] {
        let mut a = app_with_family(color, 4.55);
        a.view = AnalysisView::Floquet;
        for (w, h) in [(31, 9), (53, 17), (100, 27)] {
            let buf = panel(Panel::Floquet, &a, w, h);
            let t = text(&buf);
            let title = t.lines().next().unwrap_or("");
            assert!(title.contains("Floquet"), "{w}×{h}:\n{t}");
            if w >= 53 {
                assert!(title.contains("period-1 · stable"), "{w}×{h}:\n{t}");
            }
            if w >= 90 {
                assert!(
                    title.contains("period-1 · stable · |μ|max 0.9"),
                    "{w}×{h}:\n{t}"
                );
            }
            assert!(t.contains('•'), "the multipliers: {w}×{h}:\n{t}");
            if w >= 60 {
                assert!(t.contains("all |μ| < 1: stable"), "{w}×{h}:\n{t}");
            }
        }
        // Beyond the doubling the orbit the cursor sits near may be the unstable period-1 one
        // or the stable period-2 one; either way the title says which and whether it is stable.
        a.session.preset.model.omega = 4.59;
        let t = text(&panel(Panel::Floquet, &a, 100, 27));
        let title = t.lines().next().unwrap_or("");
        assert!(
            title.contains("period-2 · stable") || title.contains("period-1 · unstable"),
            "{t}"
        );
        // No family: says why.
        a.session.results.root.family = None;
        a.session.jobs[rubscope::worker::JobKind::Orbits] = JobState::Running {
            label: "branches".into(),
            done: 3,
            total: 24,
        };
        let t = text(&panel(Panel::Floquet, &a, 60, 15));
        assert!(t.contains("continuing periodic orbits"), "{t}");
    }
}

#[test]
fn the_parameter_panel_names_the_orbit_and_the_class_at_the_cursor() {
    let a = app_with_family(true, 4.55);
    for (w, h) in [(80, 24), (120, 40), (200, 60)] {
        let t = text(&screen(&a, w, h));
        assert!(t.contains("ω = 4.550  period-1"), "{w}×{h}:\n{t}");
        assert!(
            t.contains("period-1 stable |μ| 0.9") || t.contains("period-1 · stable · |μ|max 0.9"),
            "{w}×{h}:\n{t}"
        );
        assert!(
            t.contains("K = 0.998") && t.contains("loaded preset"),
            "{w}×{h}:\n{t}"
        );
    }
    // Not periodic with λ > 0: chaotic, in the status and in the phase portrait's title.
    let mut a = app_with_family(true, 4.55);
    if let Some(o) = a.session.results.analysis.orbit.as_mut() {
        o.periodicity = Periodicity::NotPeriodic;
    }
    a.session.results.analysis.lambda = Some(0.48);
    let t = text(&screen(&a, 120, 40));
    assert!(t.contains("ω = 4.550  chaotic"), "{t}");
    assert!(t.contains("Phase portrait · ω = 4.550 · chaotic"), "{t}");
    a.session.results.analysis.lambda = Some(0.003);
    if let Some(z) = a.session.results.analysis.zero_one.as_mut() {
        z.k = 0.01;
    }
    // λ ≈ 0 alone is no torus: quasi-periodic also needs the section on a closed curve that the
    // map rotates (here by the golden angle).
    let t = text(&screen(&a, 120, 40));
    assert!(t.contains("ω = 4.550  not periodic"), "{t}");
    if let Some(o) = a.session.results.analysis.orbit.as_mut() {
        o.poincare = (0..200)
            .map(|i| {
                let th = 2.399963 * i as f64;
                (1.0 + 0.05 * th.cos(), 0.05 * th.sin())
            })
            .collect();
    }
    let t = text(&screen(&a, 120, 40));
    assert!(t.contains("ω = 4.550  quasi-periodic"), "{t}");
}

/// The explorer with the atlas open at `w`×`h` and its lower half of rows computed: period 1
/// in the left half of ω, chaotic in the right.
fn app_with_atlas(color: bool, w: u16, h: u16) -> App {
    use crate::tui::keys::Action;
    use rubscope::analysis::atlas::{AtlasRow, Cell, CellClass};
    let mut a = app_with(color, PlotMarker::Braille);
    a.screen = Some((w, h));
    a.update(Action::ToggleAtlas);
    let data = a.session.results.atlas.as_mut().unwrap();
    let grid = data.grid().clone();
    for j in 0..grid.y.count / 2 {
        data.insert(AtlasRow {
            index: j,
            y: grid.y.value_at(j),
            cells: (0..grid.x.count)
                .map(|i| Cell {
                    x: grid.x.value_at(i),
                    class: if 2 * i < grid.x.count {
                        CellClass::Periodic(1)
                    } else {
                        CellClass::Chaotic
                    },
                    r_range: Some((1.0, 1.02)),
                    lambda: None,
                    k: None,
                    failure: None,
                    contact: None,
                })
                .collect(),
        });
    }
    a
}

#[test]
fn the_atlas_view_shows_classes_where_rows_are_done_and_not_computed_elsewhere() {
    for (w, h) in [(80, 24), (120, 40), (200, 60)] {
        // NO_COLOR: letters, as `atlas show` prints them.
        let a = app_with_atlas(false, w, h);
        let ny = a.session.results.atlas.as_ref().unwrap().grid().y.count;
        let t = text(&screen(&a, w, h));
        let lines: Vec<&str> = t.lines().collect();
        assert!(
            lines[0].contains("Chaos atlas ω × μ")
                && lines[0].contains(&format!("rows {}/{ny}", ny / 2)),
            "{w}×{h}:\n{t}"
        );
        let top = lines.iter().find(|l| l.contains("μ 0.4")).unwrap();
        let map_top = top.split("μ 0.4").nth(1).unwrap().trim_start();
        assert!(
            map_top.trim_end_matches('│').chars().all(|c| c == '·'),
            "{top}"
        );
        let bottom = lines.iter().position(|l| l.contains("ω 2")).unwrap() - 1;
        assert!(
            lines[bottom].contains("1111") && lines[bottom].contains("cccc"),
            "{w}×{h}:\n{t}"
        );
        assert!(
            t.contains("period 1-9") && t.contains("· not computed"),
            "{t}"
        );
        assert!(t.contains("Enter apply") && t.contains("a back"), "{t}");
        assert!(
            !t.contains("Bifurcation diagram"),
            "the atlas takes its place"
        );
        // Colour: half blocks of the classes' colours, pending rows as dots, never a half
        // block in the terminal's default colour; the legend has swatches.
        let a = app_with_atlas(true, w, h);
        let buf = screen(&a, w, h);
        let cells = buf.content();
        let half = |fg: Color| {
            cells
                .iter()
                .any(|c| (c.symbol() == "▀" || c.symbol() == "▄") && c.fg == fg)
        };
        assert!(half(Color::Blue) && half(Color::Red), "{w}×{h}");
        assert!(!half(Color::Reset));
        assert!(cells.iter().filter(|c| c.symbol() == "·").count() > 20);
        let t = text(&buf);
        assert!(t.contains("period 1") && t.contains("not computed"), "{t}");
    }
}

#[test]
fn switching_the_atlas_y_and_back_draws_the_rows_computed_before_at_once() {
    use crate::tui::keys::Action;
    let (w, h) = (80, 24);
    let mut a = app_with_atlas(false, w, h);
    let ny = a.session.results.atlas.as_ref().unwrap().grid().y.count;
    a.update(Action::AtlasNextY);
    let t = text(&screen(&a, w, h));
    assert!(
        t.contains("Chaos atlas ω × γ") && t.contains("rows 0/"),
        "{t}"
    );
    for _ in 1..rubscope::session::atlas::Y_CHOICES.len() {
        a.update(Action::AtlasNextY);
    }
    let t = text(&screen(&a, w, h));
    let lines: Vec<&str> = t.lines().collect();
    assert!(
        lines[0].contains("Chaos atlas ω × μ")
            && lines[0].contains(&format!("rows {}/{ny}", ny / 2)),
        "{t}"
    );
    let bottom = lines.iter().position(|l| l.contains("ω 2")).unwrap() - 1;
    assert!(
        lines[bottom].contains("1111") && lines[bottom].contains("cccc"),
        "{t}"
    );
}

#[test]
fn the_atlas_panel_names_the_cell_under_the_cursor() {
    let a = app_with_atlas(false, 120, 40);
    let data = a.session.results.atlas.as_ref().unwrap();
    let (i, j) = a.atlas_cursor.cell;
    let t = text(&screen(&a, 120, 40));
    let (x, y) = (data.grid().x.value_at(i), data.grid().y.value_at(j));
    let at = format!("ω {x:.3}  μ {y:.3}: ");
    assert!(t.contains(&at), "{at}\n{t}");
    let class = if data.cell(i, j).is_some() {
        "period-1"
    } else {
        "not computed yet"
    };
    assert!(t.contains(&format!("{at}{class}")), "{t}");
}

/// The parameter panel's rows below the parameters, between its borders, of a full screen.
fn params_rows(buf: &Buffer, w: u16) -> Vec<String> {
    let s = Screen::of(
        buf.area,
        footer_lines(&keys::footer(keys::Mode::Normal), w).len() as u16,
    );
    // On a tall screen the parameter panel is the top of the left column.
    let mut p = s.params;
    if p.height >= PARAMS_H + 16 {
        p.height = PARAMS_H;
    }
    (p.y + 1 + PARAMS.len() as u16..p.bottom().saturating_sub(1))
        .map(|y| {
            (p.x + 1..p.right().saturating_sub(1))
                .map(|x| sym(buf, x, y).to_string())
                .collect::<String>()
        })
        .collect()
}

#[test]
fn no_line_of_the_parameter_panel_is_cut_and_the_extras_survive_a_note() {
    // A bifurcation note as `n` writes it, long sweeps (four-digit step counts) and a label
    // per job: a line cut at the panel's right border reaches it, so a line below the
    // parameters that reaches it must end in "%" (a gauge) or in a whole word of the text the
    // panel wraps (the note, the description) or a whole step count.
    let mut a = app();
    let level = &mut a.session.results.root;
    for d in [Direction::Up, Direction::Down] {
        level.branches[d].done = 4510;
        level.branches[d].steps.resize(4510, None);
    }
    a.session.message = Some(Message {
        text: "ω = 4.813800: period doubling (PD) of the period-4 orbit, ±1e-7".into(),
        error: false,
    });
    a.session.jobs = PerJob([
        JobState::Running {
            label: "branches".into(),
            done: 3,
            total: 24,
        },
        JobState::Done,
        JobState::Running {
            label: "0-1 test".into(),
            done: 41,
            total: 91,
        },
        JobState::Running {
            label: "branches".into(),
            done: 10,
            total: 24,
        },
        JobState::Idle,
        JobState::Idle,
        JobState::Idle,
        JobState::Idle,
    ]);
    for (w, h) in [(80, 24), (100, 30), (120, 40), (160, 48), (200, 60)] {
        let buf = screen(&a, w, h);
        let t = text(&buf);
        let whole: Vec<&str> = a
            .session
            .message
            .iter()
            .map(|m| m.text.as_str())
            .chain([a.session.preset.description.as_str()])
            .flat_map(str::split_whitespace)
            .chain(["4510/4510"])
            .collect();
        for row in params_rows(&buf, w) {
            let last = row.chars().last().unwrap_or(' ');
            let word = row.split_whitespace().last().unwrap_or("");
            assert!(
                last == ' ' || last == '%' || whole.contains(&word),
                "a line reaches the border (cut) at {w}×{h}: {row:?}\n{t}"
            );
            assert!(!row.contains('…'), "a cut label at {w}×{h}: {row:?}\n{t}");
        }
        assert!(
            t.contains("period-4 orbit, ±1e-7"),
            "the whole note at {w}×{h}:\n{t}"
        );
        if h >= 40 {
            for s in [
                "steps up 4510/4510",
                "down 4510/4510",
                "K_c ∈ [0.900, 1.000]",
            ] {
                assert!(t.contains(s), "{s} beside the note at {w}×{h}:\n{t}");
            }
        }
    }
}

#[test]
fn a_long_message_is_shown_whole_at_80_by_24() {
    // An export's status line names the full path: it takes the rows under the class.
    let mut a = app();
    a.session.message = Some(Message {
        text: "exported 11 files to /tmp/exp-out/rubscope-export-20261222-055128-w4.773-up-partial — partial: K–ω 79/91 points (the end)".into(),
        error: false,
    });
    let t = text(&screen(&a, 80, 24));
    assert!(t.contains("(the end)") && t.contains("ω = 5.500"), "{t}");
}

#[test]
fn on_a_located_bifurcation_the_panel_shows_its_own_multipliers() {
    let f = orbits::first_doubling_family();
    let pd = f
        .bifurcations
        .iter()
        .find(|b| b.kind == rubscope::orbit::BifurcationKind::PeriodDoubling)
        .expect("the paper's first doubling");
    let a = app_with_family(true, pd.param);
    let t = text(&screen(&a, 120, 40));
    // At a period doubling a multiplier crosses the unit circle at −1 (the others inside).
    assert!(t.contains("period-1 PD |μ| 1.00"), "{t}");
    assert!(t.contains("period-1 PD |μ| 1.00"), "{t}");
    // Off it, the continued orbit nearest the cursor.
    let t = text(&screen(&app_with_family(true, 4.52), 120, 40));
    assert!(
        !t.contains("PD |μ|") && t.contains("period-1 stable |μ| 0."),
        "{t}"
    );
}

#[test]
fn the_preset_description_shows_only_while_the_parameters_are_the_preset_s() {
    let mut a = app();
    a.session.message = None;
    a.session.preset.model.omega = a.session.baseline.model.omega;
    let t = text(&screen(&a, 120, 40));
    assert!(t.contains("Litak & Sawicki"), "{t}");
    a.session.preset.model.mu = 0.3;
    let t = text(&screen(&a, 120, 40));
    assert!(
        !t.contains("Litak & Sawicki") && t.contains("modified from paper"),
        "{t}"
    );
}

#[test]
fn no_negative_zero_and_no_degenerate_range_is_printed() {
    assert_eq!(plot::fixed(-0.0001, 3), "0.000");
    assert_eq!(plot::fixed(-0.0, 2), "0.00");
    assert_eq!(plot::fixed(-0.0006, 3), "-0.001");
    let mut a = app();
    if let Some(z) = a.session.results.analysis.zero_one.as_mut() {
        z.k = -0.0002;
        z.summary[0] = -0.0004;
    }
    a.session.results.analysis.lambda = Some(-0.0001);
    for (w, h) in [(80, 24), (120, 40)] {
        let t = text(&screen(&a, w, h));
        assert!(!t.contains("-0.000") && !t.contains("−0.000"), "{t}");
        assert!(t.contains("K = 0.000  λ = 0.000"), "{t}");
    }
}

/// The rub band under the diagram: a row per shown sweep, the regime's letter where it starts,
/// the whirl as the line's style, a backward whirl as ◂ (warning style with colour).
#[test]
fn the_bifurcation_diagram_has_a_rub_band_per_sweep() {
    use rubscope::analysis::contact::ContactStats;
    use rubscope::analysis::rub::{RubRegime, Whirl};
    use rubscope::session::store::StepInfo;
    for color in [false, true] {
        let mut a = app_with(color, PlotMarker::Braille);
        let level = &mut a.session.results.root;
        let (lo, hi) = level.range();
        let n = level.branches[Direction::Up].steps.len();
        for (i, slot) in level.branches[Direction::Up].steps.iter_mut().enumerate() {
            let omega = lo + (hi - lo) * i as f64 / (n - 1) as f64;
            let (regime, whirl) = if omega < 3.0 {
                (RubRegime::RestingContact, Whirl::Mixed)
            } else if omega < 5.0 {
                (RubRegime::PartialRub, Whirl::Forward)
            } else {
                (RubRegime::PartialRub, Whirl::Backward)
            };
            *slot = Some(StepInfo {
                omega,
                periodicity: Periodicity::Period(1),
                start: [0.0; 4],
                end: [0.0; 4],
                points: Vec::new(),
                contact: ContactStats {
                    periods: 1.0,
                    regime,
                    whirl,
                    ..Default::default()
                },
            });
        }
        let buf = panel(Panel::Bifurcation, &a, 80, 24);
        let t = text(&buf);
        let (row, line) = t
            .lines()
            .enumerate()
            .find(|(_, l)| l.starts_with("│up"))
            .unwrap_or_else(|| panic!("no band:\n{t}"));
        // Only the up sweep has steps: one band.
        assert!(!t.lines().any(|l| l.starts_with("│dn")), "{t}");
        let band: String = line.chars().skip(4).collect();
        let r = band.find('R').unwrap_or_else(|| panic!("{line}"));
        let p = band.find('P').unwrap_or_else(|| panic!("{line}"));
        let b = band.find('◂').unwrap_or_else(|| panic!("{line}"));
        assert!(r < p && p < b, "{line}");
        assert!(band.contains('┄'), "mixed whirl before 3: {line}");
        assert_eq!(band.matches('P').count(), 1, "{line}");
        let x = line.chars().position(|c| c == '◂').unwrap() as u16;
        let fg = buf.cell((x, row as u16)).map(|c| c.fg).unwrap();
        assert_eq!(fg != ratatui::style::Color::Reset, color, "{fg:?}");
    }
}
