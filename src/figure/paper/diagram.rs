//! The bifurcation diagram (the paper's Fig. 2): stroboscopic r against ω of both continuation
//! sweeps, with what the explorer draws over them — the continued periodic orbits (stable
//! solid, unstable dashed), their located bifurcations (one shape per kind) and the cursor.

use super::super::colour::{BLACK, BLUE, GREEN, GREY, ORANGE, VERMILION};
use super::super::{Axis, Figure, LegendAt, Mark, Marker, Panel, Rgb, Series};
use super::{caption, extent, short};
use crate::analysis::rub::{RegimeRun, RubRegime, Whirl};
use crate::orbit::BifurcationKind;

/// What the explorer draws over the sweeps in its bifurcation diagram, as plain data.
#[derive(Clone, Debug, Default)]
pub struct DiagramOverlay<'a> {
    /// The continued periodic orbits: each of a period-k orbit's k stroboscopic points traces a
    /// strand (ω, r) along its branch, split into runs of one stability, as (stable, points).
    pub strands: &'a [(bool, Vec<(f64, f64)>)],
    /// The located bifurcations that get a mark: (kind, ω, r of the orbit's first point there).
    pub marks: &'a [(BifurcationKind, f64, f64)],
    /// The cursor's ω (where the analysis views are).
    pub cursor: Option<f64>,
    /// Why no continued orbits are drawn (their job failed), for the caption.
    pub orbits_missing: Option<String>,
    /// The rub regime along ω of each sweep drawn ("up", "down"), as strips under the diagram
    /// (the explorer's band rows).
    pub bands: &'a [(&'static str, Vec<RegimeRun>)],
}

/// How much of the r range each rub strip takes under the diagram.
const BAND_FRACTION: f64 = 0.035;

/// The colour of a rub regime's strip: none of the sweeps' (blue up, orange down), so a strip
/// is not read as data.
fn regime_colour(regime: RubRegime) -> Rgb {
    match regime {
        // Okabe–Ito's reddish purple.
        RubRegime::NoContact => Rgb(204, 121, 167),
        RubRegime::PartialRub => GREEN,
        RubRegime::FullAnnularRub => VERMILION,
        RubRegime::RestingContact => GREY,
    }
}

/// The rub strips under the data, which spans r ∈ [r0, r1]: strip i (0 = the first band) at
/// r0 − (i + 1)·BAND_FRACTION·(r1 − r0), a thick line per run in its regime's colour (one legend
/// entry per regime), a dashed black line over a backward whirl; and the r the axis must reach.
fn band_series(
    bands: &[(&'static str, Vec<RegimeRun>)],
    (r0, r1): (f64, f64),
) -> (Vec<Series>, f64) {
    let step = BAND_FRACTION * (r1 - r0).max(1e-9);
    let mut series = Vec::new();
    let mut named: Vec<RubRegime> = Vec::new();
    let mut backward_named = false;
    for (i, (_, runs)) in bands.iter().enumerate() {
        let y = r0 - (i as f64 + 1.0) * step;
        for run in runs {
            let label = (!named.contains(&run.regime)).then(|| {
                named.push(run.regime);
                format!("rub: {}", run.regime.words())
            });
            series.push(Series {
                label,
                points: vec![(run.from, y), (run.to, y)],
                mark: Mark::Line {
                    width: 9,
                    dashed: false,
                },
                colour: regime_colour(run.regime),
            });
            if run.whirl == Whirl::Backward {
                series.push(Series {
                    label: (!backward_named).then(|| "BACKWARD whirl".to_string()),
                    points: vec![(run.from, y), (run.to, y)],
                    mark: Mark::Line {
                        width: 3,
                        dashed: true,
                    },
                    colour: BLACK,
                });
                backward_named = true;
            }
        }
    }
    (series, r0 - (bands.len() as f64 + 0.8) * step)
}

/// How a located bifurcation is marked (the explorer's ◆ ■ ○ × as shapes), and its legend. NS
/// is a filled triangle, not the explorer's ○: the down sweep is drawn as rings, and a black
/// ring among them cannot be told from them in greyscale.
fn bifurcation_mark(kind: BifurcationKind) -> Option<(Marker, Rgb, &'static str)> {
    match kind {
        BifurcationKind::PeriodDoubling => Some((Marker::Diamond, GREEN, "period doubling (PD)")),
        BifurcationKind::Fold => Some((Marker::Square, ORANGE, "fold (SN)")),
        BifurcationKind::NeimarkSacker => Some((Marker::Triangle, BLACK, "Neimark–Sacker (NS)")),
        BifurcationKind::Grazing => Some((Marker::Cross, BLACK, "grazing (G)")),
        BifurcationKind::ContactChange => None,
    }
}

/// The bifurcation diagram (Fig. 2): stroboscopic r against ω of both continuation sweeps, with
/// what the explorer draws over them: the continued periodic orbits (stable solid, unstable
/// dashed), their located bifurcations (one shape per kind) and the cursor.
pub fn bifurcation_panel(
    up: &[(f64, f64)],
    down: &[(f64, f64)],
    omega_range: (f64, f64),
    overlay: &DiagramOverlay,
) -> Panel {
    let inside = |p: &&(f64, f64)| p.0 >= omega_range.0 && p.0 <= omega_range.1;
    let (r0, r1) = extent(
        up.iter()
            .filter(inside)
            .chain(down.iter().filter(inside))
            .chain(
                overlay
                    .strands
                    .iter()
                    .flat_map(|s| s.1.iter())
                    .filter(inside),
            )
            .map(|p| p.1),
        0.04,
    )
    .unwrap_or((0.0, 1.2));
    let (bands, r_bottom) = band_series(overlay.bands, (r0, r1));
    let mut series = sweep_series(up, down);
    series.extend(strand_series(overlay.strands));
    if let Some(w) = overlay.cursor {
        series.push(cursor_series(w, (r0, r1)));
    }
    series.extend(mark_series(overlay.marks, omega_range));
    series.extend(bands);
    Panel {
        title: "Bifurcation diagram".into(),
        x: Axis::linear("ω", omega_range.0, omega_range.1),
        y: Axis::linear("r at t₀ + kT", r_bottom, r1),
        series,
        legend: LegendAt::LowerLeft,
        equal_scale: false,
    }
}

/// The two sweeps: down (rings) under up (dots), so that where both agree a dot sits in a ring.
fn sweep_series(up: &[(f64, f64)], down: &[(f64, f64)]) -> Vec<Series> {
    vec![
        Series {
            label: Some("down sweep (ω decreasing)".into()),
            points: down.to_vec(),
            mark: Mark::Points {
                marker: Marker::Ring,
                radius: 5,
            },
            colour: VERMILION,
        },
        Series {
            label: Some("up sweep (ω increasing)".into()),
            points: up.to_vec(),
            mark: Mark::Points {
                marker: Marker::Dot,
                radius: 2,
            },
            colour: BLUE,
        },
    ]
}

/// The continued orbits' strands, stable solid and unstable dashed, with one legend entry per
/// stability, on its first run.
fn strand_series(strands: &[(bool, Vec<(f64, f64)>)]) -> Vec<Series> {
    let mut labelled = [false; 2];
    let mut series = Vec::with_capacity(strands.len());
    for (stable, points) in strands {
        let first = !std::mem::replace(&mut labelled[usize::from(*stable)], true);
        series.push(Series {
            label: first.then(|| {
                if *stable {
                    "stable periodic orbit (continued)".into()
                } else {
                    "unstable periodic orbit (continued)".into()
                }
            }),
            points: points.clone(),
            mark: Mark::Line {
                width: if *stable { 3 } else { 2 },
                dashed: !*stable,
            },
            colour: BLACK,
        });
    }
    series
}

/// The cursor at ω = `w`: a grey dashed vertical line reaching past `(r0, r1)` on both sides.
fn cursor_series(w: f64, (r0, r1): (f64, f64)) -> Series {
    Series {
        label: Some(format!("cursor ω = {}", short(w, 4))),
        points: vec![(w, r0 - (r1 - r0)), (w, r1 + (r1 - r0))],
        mark: Mark::Line {
            width: 2,
            dashed: true,
        },
        colour: GREY,
    }
}

/// The located bifurcations inside `omega_range`: one series per marked kind that has any, in
/// [`MARKED_KINDS`] order.
fn mark_series(marks: &[(BifurcationKind, f64, f64)], omega_range: (f64, f64)) -> Vec<Series> {
    let mut series = Vec::new();
    for kind in MARKED_KINDS {
        let Some((marker, colour, label)) = bifurcation_mark(kind) else {
            continue;
        };
        let points: Vec<(f64, f64)> = marks
            .iter()
            .filter(|m| m.0 == kind && m.1 >= omega_range.0 && m.1 <= omega_range.1)
            .map(|m| (m.1, m.2))
            .collect();
        if !points.is_empty() {
            series.push(Series {
                label: Some(label.into()),
                points,
                mark: Mark::Points { marker, radius: 11 },
                colour,
            });
        }
    }
    series
}

/// The bifurcation kinds that get a mark, in legend order.
pub(super) const MARKED_KINDS: [BifurcationKind; 4] = [
    BifurcationKind::PeriodDoubling,
    BifurcationKind::Fold,
    BifurcationKind::NeimarkSacker,
    BifurcationKind::Grazing,
];

/// Fig. 2 alone.
pub fn bifurcation(
    up: &[(f64, f64)],
    down: &[(f64, f64)],
    omega_range: (f64, f64),
    overlay: &DiagramOverlay,
    provenance: &[String],
) -> Figure {
    let mut what = "Bifurcation diagram: r at the stroboscopic times t₀ + kT (one point per \
                    recorded period) of the quasistatic continuation sweeps, up (dots) and down \
                    (rings) in ω; where they differ the rotor is multistable."
        .to_string();
    if !overlay.strands.is_empty() {
        what.push_str(
            " Black: the periodic orbits continued from the sweeps (one line per stroboscopic \
             point of a period-k orbit), solid where stable, dashed where unstable",
        );
        what.push_str(if overlay.marks.is_empty() {
            "."
        } else {
            "; the marks are their located bifurcations."
        });
    } else if let Some(why) = &overlay.orbits_missing {
        what.push_str(&format!(" No continued periodic orbits: {why}."));
    }
    if let Some(w) = overlay.cursor {
        what.push_str(&format!(" Grey dashed: the cursor, ω = {}.", short(w, 6)));
    }
    if !overlay.bands.is_empty() {
        let names: Vec<&str> = overlay.bands.iter().map(|b| b.0).collect();
        what.push_str(&format!(
            " The strips under the diagram: the rub regime along ω of the {} sweep{} (top to \
             bottom), over the last recorded periods; a dashed black line marks a backward whirl.",
            names.join(" and "),
            if names.len() > 1 { "s" } else { "" }
        ));
    }
    Figure {
        panels: vec![bifurcation_panel(up, down, omega_range, overlay)],
        columns: 1,
        size: (1800, 1150),
        caption: caption(what, provenance),
    }
}
