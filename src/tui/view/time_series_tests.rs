//! Rendering tests of the Time series view (a child of the view's tests: their fixtures and
//! helpers): the contact marks are the figure's intervals, the band is a background with
//! colour, the strips fit the explorer's smallest panel, the whole screen with and without
//! colour.

use super::*;
/// The cursor's orbit as a forward circle of radius 1.05 at the cursor's ω over the drawn 25
/// periods (64 samples a period), in contact on [k + 1/4, k + 3/8] of each period k (in units of
/// T = 2π/ω), with the contact statistics of a forward partial rub.
fn time_app(color: bool) -> App {
    use rubscope::analysis::contact::ContactStats;
    use rubscope::analysis::rub::{RubRegime, Whirl};
    let mut a = app_with(color, PlotMarker::Braille);
    let w = CURSOR;
    let period = std::f64::consts::TAU / w;
    let t0 = 40.0;
    let o = a.session.results.analysis.orbit.as_mut().unwrap();
    o.trajectory = (0..=25 * 64)
        .map(|i| {
            let t = t0 + period * f64::from(i) / 64.0;
            let (c, s) = ((w * t).cos(), (w * t).sin());
            (t, [1.05 * c, 1.05 * s, -1.05 * w * s, 1.05 * w * c])
        })
        .collect();
    o.contact_intervals = (0..25)
        .map(|k| {
            let at = |f: f64| t0 + period * (f64::from(k) + f);
            (at(0.25), at(0.375))
        })
        .collect();
    o.contact = ContactStats {
        contact_fraction: 0.125,
        regime: RubRegime::PartialRub,
        whirl: Whirl::Forward,
        ..ContactStats::default()
    };
    a.view = AnalysisView::Time;
    a
}

/// The row of the time series' contact marks and the canvas's first column.
fn contact_row(buf: &Buffer) -> (u16, u16) {
    let a = buf.area;
    let y = (a.top()..a.bottom())
        .find(|&y| {
            let row: String = (a.left()..a.right()).map(|x| sym(buf, x, y)).collect();
            row.contains("contact") && row.contains('│')
        })
        .expect("a contact row");
    let axis = (a.left()..a.right())
        .find(|&x| sym(buf, x, y) == "│" && x > 1)
        .expect("the axis line");
    (y, axis + 1)
}

#[test]
fn the_time_series_marks_the_figures_contact_intervals_without_colour() {
    use rubscope::figure::time_series::CONTACT_BAND;
    use rubscope::session::figures::{FigureName, analysis_figure};
    let a = time_app(false);
    let buf = panel(Panel::Time, &a, 100, 30);
    let t = text(&buf);
    let first = t.lines().next().unwrap_or_default();
    assert!(
        first.contains("Time series")
            && first.contains("ω = 5.500 · 4 periods")
            && first.contains("contact 12.5% · partial rub · forward"),
        "{first}"
    );
    // The four strips, top to bottom, and the shared t axis in periods 0…4.
    let labels: Vec<&str> = t.lines().map(|l| l.get(3..).unwrap_or("")).collect();
    for name in ["x", "y", "r", "θ̇"] {
        assert!(labels.iter().any(|l| l.starts_with(name)), "{name}:\n{t}");
    }
    assert!(t.contains("t/T"), "{t}");
    // Ticks at the whole periods 0…4, the last on the right edge.
    let axis_labels = t.lines().find(|l| l.contains("t/T")).unwrap_or_default();
    let nums: Vec<&str> = axis_labels.split_whitespace().skip(1).collect();
    assert_eq!(nums, ["0", "1", "2", "3", "4│"], "{axis_labels}");
    // One data path: the figure's bands are the view's marks. The figure's intervals (one per
    // period, each [k + 1/4, k + 3/8]: the fixture's) mapped to the view's columns.
    let fig = analysis_figure(&a.session, FigureName::Time, &[]).unwrap();
    let mut bands: Vec<(f64, f64)> = fig.panels[0]
        .series
        .iter()
        .filter(|s| s.colour == CONTACT_BAND)
        .map(|s| (s.points[0].0, s.points[1].0))
        .collect();
    bands.dedup();
    assert_eq!(bands.len(), 4, "{bands:?}");
    for (k, (a0, b0)) in bands.iter().enumerate() {
        assert!((a0 - (k as f64 + 0.25)).abs() < 1e-9 && (b0 - (k as f64 + 0.375)).abs() < 1e-9);
    }
    let (row, x0) = contact_row(&buf);
    let width = buf.area.right() - 1 - x0;
    let col = |v: f64| crate::tui::view::plot::cell_of(v, [0.0, 4.0], width, 2, false).unwrap();
    let mut want: Vec<u16> = bands.iter().flat_map(|&(p, q)| col(p)..=col(q)).collect();
    want.dedup();
    let got: Vec<u16> = (x0..buf.area.right())
        .filter(|&x| sym(&buf, x, row) == crate::tui::view::time_series::CONTACT_MARK)
        .map(|x| x - x0)
        .collect();
    assert_eq!(got, want, "\n{t}");
    // Contact an eighth of each period: about an eighth of the columns.
    let share = got.len() as f64 / f64::from(width);
    assert!((0.1..0.2).contains(&share), "{share}");
}

#[test]
fn the_time_series_shades_the_contact_columns_with_colour() {
    let a = time_app(true);
    let buf = panel(Panel::Time, &a, 100, 30);
    let (row, x0) = contact_row(&buf);
    let marks: Vec<u16> = (x0..buf.area.right() - 1)
        .filter(|&x| sym(&buf, x, row) == crate::tui::view::time_series::CONTACT_MARK)
        .collect();
    assert!(!marks.is_empty());
    // Every strip row above the contact row is shaded exactly in the marked columns.
    for y in 1..row {
        for x in x0..buf.area.right() - 1 {
            let shaded = buf[(x, y)].bg == crate::tui::view::time_series::BAND;
            assert_eq!(shaded, marks.contains(&x), "({x}, {y})\n{}", text(&buf));
        }
    }
    // The traces keep their colours: r in the series colour, inside the band too.
    let inked = (x0..buf.area.right() - 1)
        .flat_map(|x| (1..row).map(move |y| (x, y)))
        .filter(|&(x, y)| is_braille(sym(&buf, x, y)) && buf[(x, y)].fg == Color::Green)
        .count();
    assert!(inked > 0);
}

#[test]
fn the_time_series_fits_the_explorers_smallest_panel() {
    let a = time_app(false);
    for (w, h) in [(50, 10), (40, 7), (30, 5), (20, 3)] {
        let t = text(&panel(Panel::Time, &a, w, h));
        assert!(t.contains("Time series"), "{w}×{h}\n{t}");
    }
    // r is kept when the rows run short.
    let t = text(&panel(Panel::Time, &a, 50, 7));
    assert!(
        t.lines()
            .any(|l| l.get(3..).is_some_and(|l| l.starts_with('r'))),
        "\n{t}"
    );
}

#[test]
fn the_time_series_view_on_the_whole_screen_with_and_without_colour() {
    for color in [false, true] {
        let a = time_app(color);
        let buf = screen(&a, 120, 40);
        let t = text(&buf);
        assert!(
            t.contains("Time series ·") && t.contains("partial rub · forward"),
            "\n{t}"
        );
        let marks = t
            .matches(crate::tui::view::time_series::CONTACT_MARK)
            .count();
        assert!(marks > 0, "\n{t}");
        let area = buf.area;
        let banded = (area.left()..area.right())
            .flat_map(|x| (area.top()..area.bottom()).map(move |y| (x, y)))
            .filter(|&p| buf[p].bg == crate::tui::view::time_series::BAND)
            .count();
        // With colour the band is a background under the strips; under NO_COLOR no colour at all.
        assert_eq!(banded > 0, color, "\n{t}");
    }
}
