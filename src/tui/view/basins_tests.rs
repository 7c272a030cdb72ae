//! The basins view drawn from a synthetic map whose attractors, cells and figures are known.

use super::*;
use rubscope::preset::Preset;
use rubscope::session::basins::{BasinsData, fine_problem, fixture};
use rubscope::worker::Report;

/// An 8 × 6 map at ω = 3.35: period-1 (A) on the left half, chaotic (B) on the right, cell
/// (7, 0) diverged.
fn data() -> BasinsData {
    let mut p = Preset::default();
    p.model.omega = 3.35;
    let mut fine = fine_problem(&p);
    fine.slice.x.count = 8;
    fine.slice.y.count = 6;
    let mut d = BasinsData::new(fine.clone());
    d.insert(
        1,
        Report::BasinMap {
            stage: 1,
            map: Box::new(fixture::two_halves(&fine)),
        },
    );
    d
}

fn drawn(d: Option<&BasinsData>, cursor: (usize, usize), color: bool, w: u16, h: u16) -> Buffer {
    let panel = BasinsPanel {
        data: d,
        cursor,
        job: &JobState::Done,
        fractions: &JobState::Idle,
        omega: 3.35,
        color,
    };
    let mut buf = Buffer::empty(Rect::new(0, 0, w, h));
    panel.render(buf.area, &mut buf);
    buf
}

fn row(buf: &Buffer, y: u16) -> String {
    (0..buf.area.width)
        .map(|x| buf.cell((x, y)).map_or(" ", |c| c.symbol()))
        .collect()
}

/// The map's first column: after the border and the y labels' gutter.
const MAP_X: u16 = 1 + GUTTER;

#[test]
fn no_color_draws_one_letter_per_cell_y_upward_with_the_cursor_and_the_points() {
    let d = data();
    // The cursor on cell (6, 5): the top row, in the chaotic half.
    let buf = drawn(Some(&d), (6, 5), false, 100, 14);
    let cells = |t: u16| -> String {
        (0..8)
            .map(|c| buf.cell((MAP_X + c, 1 + t)).unwrap().symbol().to_string())
            .collect()
    };
    // Text row 0 is the top grid row (j = 5), row 5 the bottom (j = 0).
    assert_eq!(cells(0), "AAAABB+B");
    // The cursor's attractor is B: its points (0, 0.9) and (0.9, 0) are marked, at the cells
    // nearest them, (4, 4) and (6, 3) (x_i = −1.3 + 2.6 i/7, y_j = −1.3 + 2.6 j/5).
    assert_eq!(cells(1), "AAAA•BBB");
    assert_eq!(cells(2), "AAAABB•B");
    assert_eq!(cells(4), "AAAABBBB");
    assert_eq!(
        cells(5),
        "AAAABBBx",
        "the diverged corner in the atlas's letter"
    );
    assert!(
        row(&buf, 7).starts_with("│      x -1.3 "),
        "the x axis under the map"
    );
    let mut text = String::new();
    for y in 0..buf.area.height {
        text.push_str(&row(&buf, y));
        text.push('\n');
    }
    assert!(
        text.contains("A period-1 · partial rub · forward whirl  50.0 %  integrity 0.25"),
        "{text}"
    );
    assert!(
        text.contains("B chaotic · full annular rub · mixed whirl  47.9 %  integrity 0.10"),
        "{text}"
    );
    assert!(text.contains("x diverged  2.1 %"), "{text}");
    assert!(
        text.contains("S_bb 0.800 > ln 2: fractal boundary"),
        "{text}"
    );
    assert!(text.contains("goes to"), "{text}");
    assert!(text.contains("  B chaotic · full annular rub"), "{text}");
    assert!(
        text.contains("2 attractors coexist"),
        "diverged is none: {text}"
    );
}

#[test]
fn the_cursor_on_the_period_1_basin_marks_its_orbit_point() {
    let d = data();
    let buf = drawn(Some(&d), (0, 0), false, 100, 14);
    // (−0.9, −0.9) is cell (1, 1): text row 4 (j = 1), column 1.
    assert_eq!(buf.cell((MAP_X + 1, 1 + 4)).unwrap().symbol(), "•");
    assert_eq!(buf.cell((MAP_X, 1 + 5)).unwrap().symbol(), "+");
    let text: String = (0..buf.area.height).map(|y| row(&buf, y) + "\n").collect();
    assert!(
        text.contains("+ start x -1.300  y -1.300 goes to"),
        "{text}"
    );
    assert!(
        text.contains("  A period-1 · partial rub · forward whirl"),
        "{text}"
    );
}

#[test]
fn colour_packs_two_rows_into_half_blocks_one_colour_per_attractor() {
    let d = data();
    let buf = drawn(Some(&d), (0, 5), true, 100, 14);
    let g = glyphs(d.slots());
    assert_eq!(
        g.iter().map(|g| g.colour).collect::<Vec<_>>(),
        vec![Color::Blue, Color::Red, atlas::colour(CellClass::Diverged)]
    );
    // Text row 0 holds j = 5 (top half) and j = 4 (bottom half); row 2 holds j = 1 and 0.
    let cell = |c: u16, t: u16| buf.cell((MAP_X + c, 1 + t)).unwrap().clone();
    let a = cell(2, 0);
    assert_eq!((a.symbol(), a.fg, a.bg), ("▀", Color::Blue, Color::Blue));
    let b = cell(5, 1);
    assert_eq!((b.symbol(), b.fg, b.bg), ("▀", Color::Red, Color::Red));
    let corner = cell(7, 2);
    assert_eq!(
        (corner.symbol(), corner.fg, corner.bg),
        ("▀", Color::Red, atlas::colour(CellClass::Diverged)),
        "j = 1 chaotic on top, the diverged j = 0 below"
    );
    assert_eq!(cell(0, 0).symbol(), "+");
    // Only three text rows for six grid rows.
    assert_eq!(cell(0, 3).symbol(), "x", "the x axis's name under the map");
    // The legend's swatches are in the attractors' colours.
    let swatch = (0..buf.area.height)
        .flat_map(|y| (0..buf.area.width).map(move |x| (x, y)))
        .filter(|&p| buf.cell(p).unwrap().symbol() == "█")
        .map(|p| buf.cell(p).unwrap().fg)
        .collect::<Vec<_>>();
    for c in [Color::Blue, Color::Red] {
        assert!(swatch.contains(&c), "{swatch:?}");
    }
}

#[test]
fn an_attractor_takes_its_class_colour_in_the_atlas_unless_an_earlier_one_has_it() {
    use rubscope::analysis::basins::Found;
    let f = |kind, period| Found {
        kind,
        period,
        points: vec![[0.0; 4]],
        shooting_mu: None,
        why: None,
    };
    let slots = [
        f(AttractorKind::QuasiPeriodic, None),
        f(AttractorKind::Periodic, Some(1)),
        f(AttractorKind::Periodic, Some(1)),
        Found::label(AttractorKind::Unresolved, "budget".into()),
        f(AttractorKind::Chaotic, None),
        f(AttractorKind::Periodic, Some(1)),
    ];
    let g = glyphs(&slots);
    let colours: Vec<Color> = g.iter().map(|g| g.colour).collect();
    assert_eq!(
        colours,
        vec![
            Color::Magenta,
            Color::Blue,
            Color::LightRed,
            atlas::colour(CellClass::Failed),
            Color::Red,
            Color::LightGreen,
        ]
    );
    let letters: String = g.iter().map(|g| g.letter).collect();
    assert_eq!(letters, "ABC!DE", "letters count the attractors only");
    // A slot's glyph depends only on those before it.
    assert_eq!(glyphs(&slots[..3]), g[..3].to_vec());
}

#[test]
fn before_any_map_the_view_says_what_it_waits_for_and_tiny_areas_say_so() {
    let buf = drawn(None, (50, 50), false, 90, 14);
    let text: String = (0..buf.area.height).map(|y| row(&buf, y) + "\n").collect();
    assert!(text.contains("computed while this view is shown"), "{text}");
    let mut p = Preset::default();
    p.model.omega = 3.35;
    let pending = BasinsData::new(fine_problem(&p));
    let buf = drawn(Some(&pending), (50, 50), false, 90, 14);
    let text: String = (0..buf.area.height).map(|y| row(&buf, y) + "\n").collect();
    assert!(text.contains("computing the coarse map"), "{text}");
    assert!(text.contains("not computed yet"), "{text}");
    assert_eq!(buf.cell((MAP_X + 1, 2)).unwrap().symbol(), "·");
    let buf = drawn(Some(&pending), (50, 50), false, 12, 5);
    assert!(row(&buf, 1).contains("basins"), "{}", row(&buf, 1));
}

#[test]
fn m_opens_the_basins_where_the_arrows_move_the_start_and_the_brackets_move_omega() {
    use crate::tui::app::{App, Command, PlotMarker, Theme};
    use crate::tui::keys::{Action, Mode};
    use rubscope::worker::{Job, JobKind};
    let theme = Theme {
        color: true,
        marker: PlotMarker::Braille,
    };
    let mut a = App::new(Preset::default(), theme);
    a.start();
    let jobs = |cmds: &[Command]| -> Vec<(u64, f64)> {
        cmds.iter()
            .filter_map(|c| match c {
                Command::Worker(r) => match &r.job {
                    Job::Basins { problems, .. } => {
                        Some((r.generation, problems.last()?.params.omega))
                    }
                    _ => None,
                },
                _ => None,
            })
            .collect()
    };
    let opened = a.update(Action::ToggleBasins);
    assert_eq!(a.mode(), Mode::Basins);
    assert_eq!(jobs(&opened), vec![(1, a.session.cursor())]);
    a.update(Action::BasinsMove(2, -10));
    assert_eq!(a.session.basins.cursor, (52, 40));
    let moved = a.update(Action::CursorRight);
    let w = a.session.cursor();
    assert_eq!(jobs(&moved), vec![(2, w)], "the map at the new ω");
    let closed = a.update(Action::ToggleBasins);
    assert_eq!(a.mode(), Mode::Normal);
    assert!(closed.iter().any(|c| matches!(
        c,
        Command::Worker(r) if matches!(r.job, Job::Cancel(JobKind::Basins))
    )));
    // The atlas and the basins take the same place: opening one closes the other.
    a.update(Action::ToggleAtlas);
    a.update(Action::ToggleBasins);
    assert!(a.session.basins.shown && !a.session.atlas.shown);
}
