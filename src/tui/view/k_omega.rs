//! K of the 0-1 test against ω (the paper's Fig. 5) on the followed branch, over the same ω range
//! as the bifurcation diagram; points appear coarse to fine as they are computed.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::text::Line;
use ratatui::widgets::canvas::{self, Painter, Shape};
use ratatui::widgets::{Block, Widget};

use super::plot::{self, Axis, FAINT, Palette, Plot, SERIES};
use crate::tui::app::{JobState, Theme};
use rubscope::analysis::k_sweep::KPoint;
use rubscope::analysis::sweep::Direction;
use rubscope::session::store::Level;

/// What the K–ω panel draws.
pub struct KOmegaPanel<'a> {
    /// The shown level, whose K–ω points are drawn over its range.
    pub level: &'a Level,
    /// The branch the K–ω points were computed on.
    pub follow: Direction,
    /// The K–ω job.
    pub job: &'a JobState,
    pub cursor: f64,
    pub theme: Theme,
}

pub(super) fn render(panel: &KOmegaPanel, area: Rect, buf: &mut Buffer) {
    let pal = Palette::new(panel.theme);
    let level = panel.level;
    let (lo, hi) = level.range();
    let points = &level.k_omega;
    let done = points.iter().filter(|p| p.is_some()).count();
    let total = points.len();
    let titles = [
        Line::from(format!(
            "K–ω on the {} branch  {done}/{total}",
            panel.follow
        )),
        Line::from(format!("K–ω ({})  {done}/{total}", panel.follow)),
        Line::from(format!("K–ω  {done}/{total}")),
        Line::from("K–ω"),
    ];
    let block = Block::bordered().title(plot::fit(&titles, area.width.saturating_sub(2)));
    let mut inner = block.inner(area);
    block.render(area, buf);
    if inner.is_empty() {
        return;
    }
    if let JobState::Failed(msg) = panel.job {
        plot::put(buf, inner.x, inner.y, msg, inner.width, pal.error());
        inner.y += 1;
        inner.height -= 1;
    }
    let plot = Plot {
        x: Axis::new("ω", lo, hi),
        y: Axis::new("K", -0.1, 1.1),
        palette: pal,
        cursor: Some(panel.cursor),
    };
    let (faint, ink) = (pal.ink(FAINT), pal.ink(SERIES));
    let canvas = plot.render(inner, buf, |ctx| {
        ctx.draw(&canvas::Line::new(lo, 0.5, hi, 0.5, faint));
        ctx.layer();
        ctx.draw(&KCurve { points, color: ink });
    });
    // Label the K = 0.5 line that separates regular (K ≈ 0) from chaotic (K ≈ 1) motion, at the
    // right end of its row (the row the canvas draws y = 0.5 on: dots spread over the height),
    // once there is a curve to read against it (before that the row carries the progress text).
    if done > 0 && canvas.width >= 16 && canvas.height >= 4 {
        let dots = f64::from(canvas.height) * 4.0;
        let dot = ((1.1 - 0.5) / 1.2 * (dots - 1.0)).round();
        let row = canvas.y + (dot / 4.0) as u16;
        let label = "K = 0.5";
        let w = plot::width(label);
        plot::put(buf, canvas.right() - w, row, label, w, pal.dim());
    }
    if done == 0 {
        let text = match panel.job {
            JobState::Running { done, total, .. } if *total > 0 => {
                format!("computing… {}%", done.saturating_mul(100) / total)
            }
            JobState::Running { .. } => "computing…".to_string(),
            JobState::Failed(_) => String::new(),
            JobState::Idle | JobState::Done => "after the sweep".to_string(),
        };
        plot::centred(buf, canvas, &text, pal.dim());
    }
}

/// The computed points of the K–ω curve and a line through them in ω order.
struct KCurve<'a> {
    points: &'a [Option<KPoint>],
    color: Color,
}

impl Shape for KCurve<'_> {
    fn draw(&self, painter: &mut Painter) {
        let mut prev: Option<(f64, f64)> = None;
        for p in self.points.iter().flatten() {
            let q = (p.omega, p.k.clamp(-0.1, 1.1));
            if !(q.0.is_finite() && q.1.is_finite()) {
                continue;
            }
            if let Some(a) = prev {
                canvas::Line::new(a.0, a.1, q.0, q.1, self.color).draw(painter);
            } else if let Some((x, y)) = painter.get_point(q.0, q.1) {
                painter.paint(x, y, self.color);
            }
            prev = Some(q);
        }
    }
}
