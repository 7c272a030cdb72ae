//! The analysis panel at the cursor's ω, one of four faces (Tab cycles):
//! the (r, ṙ) phase portrait with the stroboscopic points (Fig. 3a–c), the spectrum of r
//! (Fig. 3d–f), the 0-1 test's p–q walk and M_c(n) (Fig. 4), and the (x, y) orbit with the
//! clearance circle.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::Line;
use ratatui::widgets::canvas::{self, Points};
use ratatui::widgets::{Block, Paragraph, Widget, Wrap};

use super::plot::{self, ACCENT, Axis, DOWN, Palette, Plot, Polyline, SERIES, UP, same};
use crate::tui::app::{AnalysisView, JobState, Theme};
use rubscope::figure::scale::decade_range;
use rubscope::figure::time_series::{TIME_PERIODS, TimeSeries, time_series};
use rubscope::session::store::Analysis;
use rubscope::worker::{OrbitData, SpectrumData, ZeroOneData};

/// The spectrum's frequency axis, in multiples of the forcing frequency.
const F_MAX: f64 = 4.0;
/// Broadband fraction below which a spectrum counts as discrete.
const DISCRETE: f64 = 0.05;

/// What the analysis panel draws, whichever face it shows.
pub struct AnalysisPanel<'a> {
    /// The results at the cursor.
    pub analysis: &'a Analysis,
    /// What the motion at the cursor is ("period-2", "chaotic"), once known.
    pub motion: Option<String>,
    /// The continued periodic orbit at the cursor (the Floquet face).
    pub orbit: Option<rubscope::session::marks::CursorOrbit<'a>>,
    /// Whether the shown level's orbit family is computed (else it is pending or failed).
    pub family_computed: bool,
    /// The analysis job.
    pub job: &'a JobState,
    /// The orbit family job.
    pub orbits_job: &'a JobState,
    /// Random c values the 0-1 test takes the median over.
    pub c_count: usize,
    pub cursor: f64,
    pub theme: Theme,
}

pub(super) fn render(panel: &AnalysisPanel, view: AnalysisView, area: Rect, buf: &mut Buffer) {
    let pal = Palette::new(panel.theme);
    let a = panel.analysis;
    let omega = format!("ω = {:.3}", a.omega);
    let summaries = summaries(panel, view);
    let mut titles: Vec<Line> = summaries
        .iter()
        .flat_map(|s| {
            [
                Line::from(format!("{} · {omega} · {s}", view.title())),
                Line::from(format!("{} · {s}", view.title())),
            ]
        })
        .collect();
    titles.push(Line::from(format!("{} · {omega}", view.title())));
    titles.push(Line::from(view.title()));
    let block = Block::bordered().title(plot::fit(&titles, area.width.saturating_sub(2)));
    let inner = block.inner(area);
    block.render(area, buf);
    if inner.is_empty() {
        return;
    }
    match view {
        AnalysisView::Phase => match &a.orbit {
            Some(o) => phase(o, pal, inner, buf),
            None => missing(panel, inner, buf),
        },
        AnalysisView::Spectrum => match &a.spectrum {
            Some(s) => spectrum(s, pal, inner, buf),
            None => missing(panel, inner, buf),
        },
        AnalysisView::FullSpectrum => match &a.spectrum {
            Some(s) => full_spectrum(s, pal, inner, buf),
            None => missing(panel, inner, buf),
        },
        AnalysisView::Time => match &a.orbit {
            Some(o) => super::time_series::render(&window(o), pal, inner, buf),
            None => missing(panel, inner, buf),
        },
        AnalysisView::ZeroOne => match &a.zero_one {
            Some(z) => zero_one(z, pal, inner, buf),
            None => missing(panel, inner, buf),
        },
        AnalysisView::Orbit => match &a.orbit {
            Some(o) => orbit(o, pal, inner, buf),
            None => missing(panel, inner, buf),
        },
        AnalysisView::Floquet => match panel.orbit {
            Some(o) => super::floquet::render(o.point, o.solved, panel.cursor, pal, inner, buf),
            None => no_orbit(panel, inner, buf),
        },
    }
}

/// What the title says after the view's name when the data is there, longest first.
fn summaries(panel: &AnalysisPanel, view: AnalysisView) -> Vec<String> {
    let a = panel.analysis;
    match view {
        AnalysisView::Phase | AnalysisView::Orbit => panel.motion.iter().cloned().collect(),
        AnalysisView::FullSpectrum => a
            .spectrum
            .iter()
            .flat_map(|s| {
                s.directivity_1x.map(|d| {
                    let whirl = match d {
                        d if d > 0.2 => "forward",
                        d if d < -0.2 => "backward",
                        _ => "nearly a line",
                    };
                    format!("1× directivity {d:+.2} ({whirl})")
                })
            })
            .collect(),
        AnalysisView::Time => a.orbit.iter().flat_map(time_summaries).collect(),
        AnalysisView::Floquet => panel
            .orbit
            .into_iter()
            .flat_map(|o| {
                let (b, p) = (o, o.point);
                let state = if p.stable { "stable" } else { "unstable" };
                [
                    super::floquet::summary(b.period, p),
                    format!("period-{} · {state}", b.period),
                ]
            })
            .collect(),
        AnalysisView::Spectrum => a
            .spectrum
            .iter()
            .flat_map(|s| {
                let kind = if s.broadband < DISCRETE {
                    "discrete"
                } else {
                    "broadband"
                };
                let peaks: Vec<String> = s.peaks.iter().take(3).map(|p| short(p.0)).collect();
                // The share of the power outside the largest peaks: ≈ 0 discrete, large broadband.
                let share = format!("{:.0}% off-peak", 100.0 * s.broadband);
                let mut v = Vec::new();
                if !peaks.is_empty() {
                    v.push(format!(
                        "{kind}, {share} · peaks at {} f_ω",
                        peaks.join(", ")
                    ));
                }
                v.push(format!("{kind}, {share}"));
                v.push(kind.to_string());
                v
            })
            .collect(),
        AnalysisView::ZeroOne => a
            .zero_one
            .iter()
            .flat_map(|z| {
                let kc = if z.k_loglog.is_finite() {
                    format!("{:.2}", z.k_loglog)
                } else {
                    "–".into()
                };
                let cycle = z
                    .from_cycle
                    .map_or_else(String::new, |k| format!(" · period-{k} cycle repeated"));
                [
                    format!(
                        "K = {:.3} (median of {} c), K′c(c={}) = {kc}{cycle}",
                        z.k,
                        panel.c_count,
                        short(z.c)
                    ),
                    format!("K = {:.3}, K′c(c={}) = {kc}", z.k, short(z.c)),
                    format!("K = {:.3}, K′c = {kc}", z.k),
                    format!("K = {:.3}", z.k),
                ]
            })
            .collect(),
    }
}

/// The time series' window of the cursor's orbit: the one `figure time` draws.
fn window(o: &OrbitData) -> TimeSeries {
    time_series(o, TIME_PERIODS)
}

/// "4 periods · contact 7.8% · partial rub · forward", then shorter (short enough that the
/// title keeps its ω on an 80-column panel).
fn time_summaries(o: &OrbitData) -> Vec<String> {
    let ts = window(o);
    let periods = format!("{} periods", short(ts.periods));
    let contact = ts.contact_words();
    vec![format!("{periods} · {contact}"), contact, periods]
}

/// A number with at most two decimals and no trailing zeros: 1, 0.5, 1.33.
fn short(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

/// No continued orbit at the cursor: the family is still computing, failed, or has no branch
/// through the cursor's ω.
fn no_orbit(panel: &AnalysisPanel, area: Rect, buf: &mut Buffer) {
    let pal = Palette::new(panel.theme);
    let (text, style) = match (panel.orbits_job, panel.family_computed) {
        (JobState::Failed(m), _) => (format!("periodic orbits failed: {m}"), pal.error()),
        (_, true) => (
            format!("no continued periodic orbit at ω = {:.3}", panel.cursor),
            pal.dim(),
        ),
        (JobState::Running { done, total, .. }, false) if *total > 0 => (
            format!("continuing periodic orbits… {done} branches"),
            pal.dim(),
        ),
        _ => ("periodic orbits follow the sweeps…".to_string(), pal.dim()),
    };
    let mid = Rect {
        y: area.y + area.height / 3,
        height: area.height - area.height / 3,
        ..area
    };
    Paragraph::new(Line::styled(text, style))
        .wrap(Wrap { trim: true })
        .centered()
        .render(mid, buf);
}

/// No data yet: "computing…" with the job's progress, or why the job failed.
fn missing(panel: &AnalysisPanel, area: Rect, buf: &mut Buffer) {
    let pal = Palette::new(panel.theme);
    match panel.job {
        JobState::Failed(msg) => {
            let mid = Rect {
                y: area.y + area.height / 3,
                height: area.height - area.height / 3,
                ..area
            };
            Paragraph::new(Line::styled(format!("analysis failed: {msg}"), pal.error()))
                .wrap(Wrap { trim: true })
                .centered()
                .render(mid, buf);
        }
        JobState::Running { label, done, total } => {
            let mut text = "computing…".to_string();
            if !label.is_empty() {
                text.push(' ');
                text.push_str(label);
            }
            if *total > 0 {
                text.push_str(&format!(" {}%", done.saturating_mul(100) / total));
            }
            plot::centred(buf, area, &text, pal.dim());
        }
        JobState::Idle | JobState::Done => plot::centred(buf, area, "computing…", pal.dim()),
    }
}

/// (r, ṙ) along the orbit, the stroboscopic points on top.
fn phase(o: &OrbitData, pal: Palette, area: Rect, buf: &mut Buffer) {
    let both = || o.phase.iter().chain(&o.poincare);
    let (x0, x1) = plot::extent(both().map(|p| p.0), 0.05).unwrap_or((0.0, 1.0));
    let (y0, y1) = plot::extent(both().map(|p| p.1), 0.05).unwrap_or((-1.0, 1.0));
    let plot = Plot {
        x: Axis::new("r", x0, x1),
        y: Axis::new("ṙ", y0, y1),
        palette: pal,
        cursor: None,
    };
    let (line, dots) = (pal.ink(UP), pal.ink(ACCENT));
    plot.render(area, buf, |ctx| {
        ctx.draw(&Polyline {
            coords: &o.phase,
            map: same,
            color: line,
        });
        ctx.marker(pal.bold_marker());
        ctx.draw(&Points::new(&o.poincare, dots));
    });
}

/// log10 of the amplitude over f/f_ω ∈ [0, 4].
fn spectrum(s: &SpectrumData, pal: Palette, area: Rect, buf: &mut Buffer) {
    let (lo, hi) = decade_range(
        s.points
            .iter()
            .filter(|p| (0.0..=F_MAX).contains(&p.0))
            .map(|p| p.1),
    );
    let plot = Plot {
        x: Axis::new("f/fω", 0.0, F_MAX),
        y: Axis::log("A", lo, hi),
        palette: pal,
        cursor: None,
    };
    let ink = pal.ink(SERIES);
    plot.render(area, buf, |ctx| {
        ctx.draw(&Polyline {
            coords: &s.points,
            map: |(f, a): (f64, f64)| (a > 0.0).then(|| (f, a.log10().max(lo))),
            color: ink,
        });
    });
}

/// The full spectrum of z = x + iy: forward amplitudes at +f (the series colour), backward at −f
/// (the down sweep's colour), on a log axis of whole decades over |f| ≤ F_MAX.
fn full_spectrum(s: &SpectrumData, pal: Palette, area: Rect, buf: &mut Buffer) {
    let inside = |f: f64| f > 0.0 && f <= F_MAX;
    let forward: Vec<(f64, f64)> = s
        .full
        .iter()
        .filter(|p| inside(p.0))
        .map(|p| (p.0, p.1))
        .collect();
    let backward: Vec<(f64, f64)> = s
        .full
        .iter()
        .filter(|p| inside(p.0))
        .map(|p| (-p.0, p.2))
        .collect();
    let (lo, hi) = decade_range(forward.iter().chain(&backward).map(|p| p.1));
    let plot = Plot {
        x: Axis::new("f/fω", -F_MAX, F_MAX),
        y: Axis::log("A", lo, hi),
        palette: pal,
        cursor: None,
    };
    let (fw_ink, bw_ink) = (pal.ink(SERIES), pal.ink(DOWN));
    plot.render(area, buf, |ctx| {
        for (points, color) in [(&forward, fw_ink), (&backward, bw_ink)] {
            ctx.draw(&Polyline {
                coords: points,
                map: |(f, a): (f64, f64)| (a > 0.0).then(|| (f, a.log10().max(lo))),
                color,
            });
        }
    });
}

/// The p–q walk beside M_c(n), the first warning underneath.
fn zero_one(z: &ZeroOneData, pal: Palette, area: Rect, buf: &mut Buffer) {
    let Some(area) = put_warning(z, pal, area, buf) else {
        return;
    };
    let [left, right] =
        Layout::horizontal([Constraint::Percentage(50), Constraint::Percentage(50)]).areas(area);
    walk(z, pal, left, buf);
    msd(z, pal, right, buf);
}

/// The first warning: centred in `area` when there is nothing to plot (None: nothing more to
/// draw), else on the bottom row when there is room; the area left for the plots.
fn put_warning(z: &ZeroOneData, pal: Palette, area: Rect, buf: &mut Buffer) -> Option<Rect> {
    let mut area = area;
    if let Some(w) = z.warnings.first() {
        if z.pq.is_empty() && z.mc.is_empty() {
            Paragraph::new(Line::styled(w.as_str(), pal.warning()))
                .wrap(Wrap { trim: true })
                .centered()
                .render(
                    Rect {
                        y: area.y + area.height / 3,
                        height: area.height - area.height / 3,
                        ..area
                    },
                    buf,
                );
            return None;
        }
        if area.height > 6 {
            area.height -= 1;
            plot::put(
                buf,
                area.x,
                area.bottom(),
                &format!("⚠ {w}"),
                area.width,
                pal.warning(),
            );
        }
    }
    Some(area)
}

/// The p–q walk.
fn walk(z: &ZeroOneData, pal: Palette, left: Rect, buf: &mut Buffer) {
    let (px0, px1) = plot::extent(z.pq.iter().map(|p| p.0), 0.05).unwrap_or((-1.0, 1.0));
    let (py0, py1) = plot::extent(z.pq.iter().map(|p| p.1), 0.05).unwrap_or((-1.0, 1.0));
    let walk = Plot {
        x: Axis::new("p", px0, px1),
        y: Axis::new("q", py0, py1),
        palette: pal,
        cursor: None,
    };
    let ink = pal.ink(UP);
    walk.render(left, buf, |ctx| {
        ctx.draw(&Polyline {
            coords: &z.pq,
            map: same,
            color: ink,
        });
    });
}

/// M_c(n) with its least-squares line (the paper's Fig. 4c) and, when there is room,
/// K′_c(n) = ln M_c(n) / ln n below it (Fig. 4d).
fn msd(z: &ZeroOneData, pal: Palette, right: Rect, buf: &mut Buffer) {
    let (msd_area, kc_area) = if right.height >= 14 {
        let [a, b] =
            Layout::vertical([Constraint::Percentage(60), Constraint::Percentage(40)]).areas(right);
        (a, Some(b))
    } else {
        (right, None)
    };
    let (mx0, mx1) = plot::extent(z.mc.iter().map(|p| p.0), 0.0).unwrap_or((0.0, 1.0));
    let (my0, my1) = plot::extent(z.mc.iter().map(|p| p.1), 0.05).unwrap_or((0.0, 1.0));
    let msd = Plot {
        x: Axis::new("n", mx0, mx1),
        y: Axis::new("M", my0.min(0.0), my1),
        palette: pal,
        cursor: None,
    };
    let ink = pal.ink(DOWN);
    let fit = rubscope::figure::paper::linear_fit(&z.mc);
    let fit_ink = pal.ink(ACCENT);
    msd.render(msd_area, buf, |ctx| {
        ctx.draw(&Polyline {
            coords: &z.mc,
            map: same,
            color: ink,
        });
        if let Some((a, b)) = fit {
            ctx.layer();
            ctx.draw(&canvas::Line::new(
                mx0,
                a * mx0 + b,
                mx1,
                a * mx1 + b,
                fit_ink,
            ));
        }
    });
    if let Some(kc_area) = kc_area {
        let kc = rubscope::figure::paper::k_prime(&z.mc);
        let (ky0, ky1) = plot::extent(kc.iter().map(|p| p.1), 0.05).unwrap_or((0.0, 1.0));
        let plot = Plot {
            x: Axis::new("n", mx0, mx1),
            y: Axis::new("K′", ky0.min(0.0), ky1.max(1.0)),
            palette: pal,
            cursor: None,
        };
        plot.render(kc_area, buf, |ctx| {
            ctx.draw(&Polyline {
                coords: &kc,
                map: same,
                color: ink,
            });
        });
    }
}

/// (x, y) with the clearance circle r = 1, x and y to the same scale.
fn orbit(o: &OrbitData, pal: Palette, area: Rect, buf: &mut Buffer) {
    let reach =
        o.xy.iter()
            .map(|p| p.0.abs().max(p.1.abs()))
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max)
            .max(1.1);
    let mut plot = Plot {
        x: Axis::new("x", -reach, reach),
        y: Axis::new("y", -reach, reach),
        palette: pal,
        cursor: None,
    };
    // Twice: the label widths depend on the bounds, the bounds on the canvas size.
    for _ in 0..2 {
        let (xb, yb) = super::floquet::square(plot.canvas_area(area), pal.marker, reach);
        plot.x = Axis::new("x", xb[0], xb[1]);
        plot.y = Axis::new("y", yb[0], yb[1]);
    }
    let (circle, ink) = (pal.ink(ACCENT), pal.ink(UP));
    plot.render(area, buf, |ctx| {
        // The clearance circle as 120 chords (a dotted circle has gaps on large canvases).
        let at = |i: u32| {
            let t = f64::from(i) * std::f64::consts::TAU / 120.0;
            (t.cos(), t.sin())
        };
        for i in 0..120 {
            let (a, b) = (at(i), at(i + 1));
            ctx.draw(&canvas::Line::new(a.0, a.1, b.0, b.1, circle));
        }
        ctx.layer();
        ctx.draw(&Polyline {
            coords: &o.xy,
            map: same,
            color: ink,
        });
    });
}
