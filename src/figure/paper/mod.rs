//! rubscope's figures — the paper's Figs. 2–5 and each of their panels alone — built from
//! borrowed slices of computed data (what the explorer shows), with the paper's Fig. 4 extras
//! as the explorer's 0-1 view draws them: the least-squares line M_c ≈ a·n + b over M_c(n)
//! (4c) and K′_c(n) = ln M_c(n)/ln n (4d).
//!
//! Every builder takes `provenance`: caption lines naming the preset, the parameters and the
//! branch the data was computed on; the builder adds a first line saying what is drawn.

use super::colour::{BLACK, BLUE, GREY, ORANGE, VERMILION};
use super::scale::decade_range;
use super::{Axis, Figure, LegendAt, Mark, Marker, Panel, Rgb, Series};

mod diagram;
pub use diagram::{DiagramOverlay, bifurcation, bifurcation_panel};

/// The orbit at one ω (Fig. 3a–c).
#[derive(Clone, Debug)]
pub struct OrbitData<'a> {
    pub omega: f64,
    /// (r, ṙ) along the orbit.
    pub phase: &'a [(f64, f64)],
    /// (r, ṙ) at t = t₀ + kT.
    pub section: &'a [(f64, f64)],
    /// How many forcing periods `phase` covers.
    pub periods: usize,
    /// "period-1", "not periodic", …
    pub periodicity: String,
}

/// The amplitude spectrum of r at one ω (Fig. 3d–f).
#[derive(Clone, Copy, Debug)]
pub struct SpectrumData<'a> {
    pub omega: f64,
    /// (f in multiples of the forcing frequency ω/2π, amplitude).
    pub points: &'a [(f64, f64)],
    /// Fraction of the power outside the largest peaks.
    pub broadband: f64,
}

/// The full spectrum of z = x + iy at one ω.
#[derive(Clone, Copy, Debug)]
pub struct FullSpectrumData<'a> {
    pub omega: f64,
    /// (f in multiples of ω/2π, forward amplitude, backward amplitude), 0 < f < Nyquist.
    pub points: &'a [(f64, f64, f64)],
    /// (F − B)/(F + B) at 1×.
    pub directivity_1x: Option<f64>,
}

/// The 0-1 test at one ω at the plotted c (Fig. 4).
#[derive(Clone, Copy, Debug)]
pub struct ZeroOneData<'a> {
    pub omega: f64,
    pub c: f64,
    /// The p–q walk.
    pub pq: &'a [(f64, f64)],
    /// (n, M_c(n)), n = 1 … n_cut.
    pub mc: &'a [(f64, f64)],
    /// Median K over the random c.
    pub k: f64,
}

/// The orbit in the (x, y) plane at one ω, with its stroboscopic points (the explorer's x–y view).
#[derive(Clone, Debug)]
pub struct OrbitXyData<'a> {
    pub omega: f64,
    /// (x, y) along the orbit.
    pub xy: &'a [(f64, f64)],
    /// (x, y) at t = t₀ + kT.
    pub section: &'a [(f64, f64)],
    /// How many forcing periods `xy` covers.
    pub periods: usize,
    /// "period-1", "not periodic", …
    pub periodicity: String,
}

/// The Floquet multipliers of a period-k orbit (the explorer's Floquet view).
#[derive(Clone, Debug)]
pub struct FloquetData<'a> {
    /// The ω the orbit is at.
    pub omega: f64,
    /// The period k (in forcing periods).
    pub period: usize,
    /// The eigenvalues of the monodromy DP^k as (re, im), largest modulus first.
    pub multipliers: &'a [[f64; 2]; 4],
    /// Every |μ| < 1.
    pub stable: bool,
    /// The largest |μ|.
    pub mu_max: f64,
    /// Where the orbit comes from ("solved by Newton at ω = 4.5", "the nearest continued
    /// orbit, at ω = 4.51").
    pub source: String,
}

/// The Floquet plot reaches at least this far from 0 (the unit circle with a margin) …
pub const FLOQUET_MIN_REACH: f64 = 1.25;
/// … and at most this far: a multiplier beyond is scaled back to it in its direction (the
/// caption gives its value), so one strongly unstable direction does not shrink the circle.
pub const FLOQUET_MAX_REACH: f64 = 3.0;

/// `n` + 1 points on the circle of radius `r` about 0, the last equal to the first.
pub fn circle(r: f64, n: usize) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            (r * t.cos(), r * t.sin())
        })
        .collect()
}

/// Colours of the cases (ω values) in one panel: dark and light, apart in greyscale too.
const CASES: [Rgb; 3] = [BLUE, ORANGE, VERMILION];

/// The spectrum's frequency axis ends here (multiples of ω/2π), as in the explorer.
pub const SPECTRUM_F_MAX: f64 = 4.0;

/// (lo, hi) of `values` widened by `pad` of the span on each side (a flat range by `pad` of
/// |lo|, at least 10⁻⁹); None if there are none.
pub fn extent(values: impl Iterator<Item = f64>, pad: f64) -> Option<(f64, f64)> {
    super::scale::padded_range(values, pad, |lo| pad * lo.abs().max(1e-9))
}

/// The least-squares line M ≈ a·n + b through (n, M_c(n)), as (a, b) — the paper's Fig. 4c
/// line, the one the explorer's 0-1 view draws; None with fewer than two points or no spread.
pub fn linear_fit(mc: &[(f64, f64)]) -> Option<(f64, f64)> {
    let pts: Vec<(f64, f64)> = mc
        .iter()
        .copied()
        .filter(|(n, m)| n.is_finite() && m.is_finite())
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let k = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / k, b + p.1 / k));
    let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |(a, b), p| {
        (a + (p.0 - mx) * (p.1 - my), b + (p.0 - mx).powi(2))
    });
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    Some((slope, my - slope * mx)).filter(|(a, b)| a.is_finite() && b.is_finite())
}

/// The paper's Eq. 5: K′_c(n) = ln M_c(n) / ln n, for n ≥ 2 and M_c(n) > 0.
pub fn k_prime(mc: &[(f64, f64)]) -> Vec<(f64, f64)> {
    mc.iter()
        .filter(|(n, m)| *n >= 2.0 && *m > 0.0)
        .map(|&(n, m)| (n, m.ln() / n.ln()))
        .filter(|p| p.1.is_finite())
        .collect()
}

/// A number with at most `d` decimals and no trailing zeros: 3.6, 4.5, 0.7.
pub fn short(v: f64, d: usize) -> String {
    let s = format!("{v:.d$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s.replace('-', "−")
    }
}

/// `v` with exactly `d` decimals, a typographic minus, and no "−0.00".
pub fn fixed(v: f64, d: usize) -> String {
    let s = format!("{v:.d$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s.replace('-', "−")
    }
}

fn caption(what: String, provenance: &[String]) -> Vec<String> {
    std::iter::once(what)
        .chain(provenance.iter().cloned())
        .collect()
}

/// The phase portrait (Fig. 3a–c): (r, ṙ) along the orbit, the stroboscopic points on top.
pub fn phase_panel(tag: &str, o: &OrbitData) -> Panel {
    let both = || o.phase.iter().chain(o.section);
    let (x0, x1) = extent(both().map(|p| p.0), 0.05).unwrap_or((0.0, 1.0));
    let (y0, y1) = extent(both().map(|p| p.1), 0.05).unwrap_or((-1.0, 1.0));
    Panel {
        title: format!("{tag}ω = {} · {}", short(o.omega, 3), o.periodicity),
        x: Axis::linear("r", x0, x1),
        y: Axis::linear("ṙ", y0, y1),
        series: orbit_series(o.periods, o.phase, o.section).to_vec(),
        legend: LegendAt::UpperRight,
        equal_scale: false,
    }
}

/// A phase portrait alone.
pub fn phase(o: &OrbitData, provenance: &[String]) -> Figure {
    Figure {
        panels: vec![phase_panel("", o)],
        columns: 1,
        size: (1400, 1050),
        caption: caption(
            format!(
                "Phase portrait at ω = {}: the orbit over its last {} forcing periods (line) and \
                 the stroboscopic points at t₀ + kT over every recorded period (dots).",
                short(o.omega, 4),
                o.periods
            ),
            provenance,
        ),
    }
}

/// The orbit in the (x, y) plane, x and y to the same scale, with the clearance circle r = 1
/// (contact with the stator outside it) and the stroboscopic points on top.
pub fn orbit_xy_panel(tag: &str, o: &OrbitXyData) -> Panel {
    let reach =
        o.xy.iter()
            .chain(o.section)
            .map(|p| p.0.abs().max(p.1.abs()))
            .filter(|v| v.is_finite())
            .fold(1.0, f64::max)
            * 1.08;
    Panel {
        title: format!("{tag}ω = {} · {}", short(o.omega, 3), o.periodicity),
        x: Axis::linear("x", -reach, reach),
        y: Axis::linear("y", -reach, reach),
        series: vec![Series {
            label: Some("clearance r = 1".into()),
            points: circle(1.0, 240),
            mark: Mark::Line {
                width: 2,
                dashed: false,
            },
            colour: GREY,
        }]
        .into_iter()
        .chain(orbit_series(o.periods, o.xy, o.section))
        .collect(),
        legend: LegendAt::UpperRight,
        equal_scale: true,
    }
}

/// An orbit over its last `periods` forcing periods as a line and its stroboscopic points as
/// dots: the two series of the phase portrait and of the x–y orbit.
fn orbit_series(periods: usize, line: &[(f64, f64)], section: &[(f64, f64)]) -> [Series; 2] {
    [
        Series {
            label: Some(format!("orbit, last {periods} periods")),
            points: line.to_vec(),
            mark: Mark::Line {
                width: 2,
                dashed: false,
            },
            colour: VERMILION,
        },
        Series {
            label: Some("at t₀ + kT".into()),
            points: section.to_vec(),
            mark: Mark::Points {
                marker: Marker::Dot,
                radius: 5,
            },
            colour: BLACK,
        },
    ]
}

/// The x–y orbit alone.
pub fn orbit_xy(o: &OrbitXyData, provenance: &[String]) -> Figure {
    Figure {
        panels: vec![orbit_xy_panel("", o)],
        columns: 1,
        size: (1400, 1200),
        caption: caption(
            format!(
                "The rotor centre (x, y) at ω = {} over its last {} forcing periods (line), the \
                 stroboscopic points at t₀ + kT over every recorded period (dots), and the \
                 clearance circle r = 1 (grey): outside it the rotor touches the stator.",
                short(o.omega, 4),
                o.periods
            ),
            provenance,
        ),
    }
}

/// A multiplier as text: "−0.5320", "0.2100 + 0.3050i".
fn complex(m: [f64; 2]) -> String {
    if m[1] == 0.0 {
        fixed(m[0], 4)
    } else {
        let sign = if m[1] < 0.0 { "−" } else { "+" };
        format!("{} {sign} {}i", fixed(m[0], 4), fixed(m[1].abs(), 4))
    }
}

/// The Floquet multipliers in the complex plane, Re and Im to the same scale, with the unit
/// circle |μ| = 1 (the orbit is stable when every μ lies inside) and the axes Re = 0, Im = 0.
/// The plot reaches max(1.25, 1.1·|μ|max) up to 3; a multiplier with a part beyond is scaled
/// back to it, in its direction.
pub fn floquet_panel(tag: &str, f: &FloquetData) -> Panel {
    let biggest = f
        .multipliers
        .iter()
        .map(|m| m[0].hypot(m[1]))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let reach = (1.1 * biggest).clamp(FLOQUET_MIN_REACH, FLOQUET_MAX_REACH);
    let marks: Vec<(f64, f64)> = f
        .multipliers
        .iter()
        .filter(|m| m[0].is_finite() && m[1].is_finite())
        .map(|m| {
            let s = [m[0], m[1]]
                .iter()
                .filter(|v| v.abs() > reach)
                .fold(1.0, |s: f64, v| s.min(reach / v.abs()));
            (m[0] * s, m[1] * s)
        })
        .collect();
    let axis_line = |points| Series {
        label: None,
        points,
        mark: Mark::Line {
            width: 1,
            dashed: false,
        },
        colour: GREY,
    };
    Panel {
        title: format!(
            "{tag}ω = {} · period-{} · {} · |μ|max {}",
            short(f.omega, 4),
            f.period,
            if f.stable { "stable" } else { "unstable" },
            fixed(f.mu_max, 3)
        ),
        x: Axis::linear("Re μ", -reach, reach),
        y: Axis::linear("Im μ", -reach, reach),
        series: vec![
            axis_line(vec![(-2.0 * reach, 0.0), (2.0 * reach, 0.0)]),
            axis_line(vec![(0.0, -2.0 * reach), (0.0, 2.0 * reach)]),
            Series {
                label: Some("|μ| = 1".into()),
                points: circle(1.0, 240),
                mark: Mark::Line {
                    width: 2,
                    dashed: false,
                },
                colour: BLACK,
            },
            Series {
                label: Some("Floquet multipliers".into()),
                points: marks,
                mark: Mark::Points {
                    marker: Marker::Dot,
                    radius: 9,
                },
                colour: VERMILION,
            },
        ],
        legend: LegendAt::UpperRight,
        equal_scale: true,
    }
}

/// The Floquet multipliers alone, their values in the caption.
pub fn floquet(f: &FloquetData, provenance: &[String]) -> Figure {
    let values: Vec<String> = f.multipliers.iter().map(|&m| complex(m)).collect();
    let beyond = f
        .multipliers
        .iter()
        .any(|m| m[0].abs().max(m[1].abs()) > FLOQUET_MAX_REACH);
    Figure {
        panels: vec![floquet_panel("", f)],
        columns: 1,
        size: (1400, 1200),
        caption: caption(
            format!(
                "Floquet multipliers of the period-{} orbit at ω = {} ({}): the eigenvalues of \
                 the monodromy matrix DP^{} in the complex plane with the unit circle; the orbit \
                 is stable when all lie inside. μ = {}{}.",
                f.period,
                short(f.omega, 6),
                f.source,
                f.period,
                values.join(", "),
                if beyond {
                    format!(
                        "; a multiplier with a part beyond ±{} is drawn scaled back to it, in \
                         its direction",
                        short(FLOQUET_MAX_REACH, 1)
                    )
                } else {
                    String::new()
                }
            ),
            provenance,
        ),
    }
}

/// The amplitude spectrum of r (Fig. 3d–f), log amplitude over f ∈ [0, 4] ω/2π.
pub fn spectrum_panel(tag: &str, s: &SpectrumData) -> Panel {
    // Whole decades, at most nine of them below the highest peak.
    let (lo, hi) = decade_range(
        s.points
            .iter()
            .filter(|p| (0.0..=SPECTRUM_F_MAX).contains(&p.0))
            .map(|p| p.1),
    );
    let points: Vec<(f64, f64)> = s
        .points
        .iter()
        .filter(|p| (0.0..=SPECTRUM_F_MAX).contains(&p.0))
        .copied()
        .collect();
    Panel {
        title: format!(
            "{tag}ω = {} · {:.0}% of the power off the peaks",
            short(s.omega, 3),
            100.0 * s.broadband
        ),
        x: Axis::linear("f / (ω/2π)", 0.0, SPECTRUM_F_MAX),
        y: Axis::log10("amplitude of r", 10f64.powf(lo), 10f64.powf(hi)),
        series: vec![Series {
            label: None,
            points,
            mark: Mark::Line {
                width: 2,
                dashed: false,
            },
            colour: BLUE,
        }],
        legend: LegendAt::UpperRight,
        equal_scale: false,
    }
}

/// A spectrum alone.
pub fn spectrum(s: &SpectrumData, provenance: &[String]) -> Figure {
    Figure {
        panels: vec![spectrum_panel("", s)],
        columns: 1,
        size: (1400, 1000),
        caption: caption(
            format!(
                "Amplitude spectrum of r(t) at ω = {} (Hann window) against frequency in multiples \
                 of the forcing frequency ω/2π; the title gives the fraction of the power outside \
                 the largest peaks (0 for a discrete spectrum).",
                short(s.omega, 4)
            ),
            provenance,
        ),
    }
}

/// The full spectrum as one panel: the forward amplitudes at +f, the backward ones at −f, on a
/// log axis of whole decades (at most nine below the highest), over |f| ≤ 4 f_ω.
pub fn full_spectrum_panel(s: &FullSpectrumData) -> Panel {
    let inside = |f: f64| f > 0.0 && f <= SPECTRUM_F_MAX;
    let forward: Vec<(f64, f64)> = s
        .points
        .iter()
        .filter(|p| inside(p.0))
        .map(|p| (p.0, p.1))
        .collect();
    let backward: Vec<(f64, f64)> = s
        .points
        .iter()
        .filter(|p| inside(p.0))
        .map(|p| (-p.0, p.2))
        .rev()
        .collect();
    let (lo, hi) = decade_range(forward.iter().chain(&backward).map(|p| p.1));
    let line = Mark::Line {
        width: 2,
        dashed: false,
    };
    let directivity = s
        .directivity_1x
        .map_or_else(|| "–".to_string(), |d| format!("{d:+.2}"));
    Panel {
        title: format!(
            "ω = {} · directivity at 1× {directivity} (+1 forward circular, −1 backward)",
            short(s.omega, 3)
        ),
        x: Axis::linear(
            "f / (ω/2π): backward < 0 < forward",
            -SPECTRUM_F_MAX,
            SPECTRUM_F_MAX,
        ),
        y: Axis::log10("amplitude of z = x + iy", 10f64.powf(lo), 10f64.powf(hi)),
        series: vec![
            Series {
                label: Some("backward whirl".into()),
                points: backward,
                mark: line,
                colour: VERMILION,
            },
            Series {
                label: Some("forward whirl".into()),
                points: forward,
                mark: line,
                colour: BLUE,
            },
        ],
        legend: LegendAt::UpperRight,
        equal_scale: false,
    }
}

/// The full spectrum of z = x + iy (forward and backward whirl) at one ω.
pub fn full_spectrum(s: &FullSpectrumData, provenance: &[String]) -> Figure {
    Figure {
        panels: vec![full_spectrum_panel(s)],
        columns: 1,
        size: (1400, 1000),
        caption: caption(
            format!(
                "Full spectrum of z = x + iy at ω = {} (Hann window, the orbit's centre removed): \
                 the amplitude of the forward whirl (with the rotation) at positive and of the \
                 backward whirl at negative frequencies, in multiples of ω/2π.",
                short(s.omega, 4)
            ),
            provenance,
        ),
    }
}

/// The p–q walk of the 0-1 test (Fig. 4a,b).
pub fn pq_panel(tag: &str, z: &ZeroOneData, colour: Rgb) -> Panel {
    let (x0, x1) = extent(z.pq.iter().map(|p| p.0), 0.05).unwrap_or((-1.0, 1.0));
    let (y0, y1) = extent(z.pq.iter().map(|p| p.1), 0.05).unwrap_or((-1.0, 1.0));
    Panel {
        title: format!(
            "{tag}ω = {} · c = {} · K = {}",
            short(z.omega, 3),
            short(z.c, 3),
            fixed(z.k, 2)
        ),
        x: Axis::linear("p", x0, x1),
        y: Axis::linear("q", y0, y1),
        series: vec![Series {
            label: None,
            points: z.pq.to_vec(),
            mark: Mark::Line {
                width: 1,
                dashed: false,
            },
            colour,
        }],
        legend: LegendAt::UpperRight,
        equal_scale: false,
    }
}

/// The p–q walks alone, one panel per ω.
pub fn pq(cases: &[ZeroOneData], provenance: &[String]) -> Figure {
    let n = cases.len().max(1);
    let panels: Vec<Panel> = cases
        .iter()
        .enumerate()
        .map(|(i, z)| pq_panel(&tag(i, n), z, CASES[i % CASES.len()]))
        .collect();
    let c = cases.first().map_or(0.7, |z| z.c);
    Figure {
        panels,
        columns: n.min(3),
        size: if n == 1 {
            (1300, 1150)
        } else {
            (900 * n.min(3) as u32, 1000)
        },
        caption: caption(
            format!(
                "The 0-1 test's translation variables p(n) = Σ φ(j) cos(jc), q(n) = Σ φ(j) sin(jc) \
                 of the standardised r sampled every T/4, at c = {}: bounded for regular motion, a \
                 diffusing walk for chaos; K is the median over the random c.",
                short(c, 3)
            ),
            provenance,
        ),
    }
}

fn tag(i: usize, n: usize) -> String {
    if n > 1 {
        format!("({}) ", char::from(b'a' + i as u8))
    } else {
        String::new()
    }
}

/// `c` darkened to `f` of its brightness: a fit line over its own curve, same hue, apart.
fn darker(c: Rgb, f: f64) -> Rgb {
    let d = |v: u8| (f64::from(v) * f).round() as u8;
    Rgb(d(c.0), d(c.1), d(c.2))
}

/// Vertices of the least-squares line M = a·n + b drawn over n ∈ [n0, n1] on a log axis:
/// this many, evenly spaced in log n (a straight line in n is curved there).
const FIT_VERTICES: usize = 200;

/// M_c(n) of each case with its least-squares line M ≈ a·n + b (Fig. 4c), on log–log axes: a
/// bounded (regular) M_c of order one and a diffusive (chaotic) one growing like n, up to 10⁴,
/// are both visible, the chaotic one as a line of slope 1. Each fit line is dashed in a darker
/// shade of its curve's colour and named with its ω.
pub fn msd_panel(tag: &str, cases: &[ZeroOneData]) -> Panel {
    let positive = || {
        cases
            .iter()
            .flat_map(|z| z.mc.iter())
            .filter(|p| p.0 > 0.0 && p.1 > 0.0)
    };
    let (n0, n1) = extent(positive().map(|p| p.0), 0.0).unwrap_or((1.0, 10.0));
    let (n0, n1) = (n0.max(1.0), n1.max(n0.max(1.0) * 10.0));
    // Whole decades of M around the data, at most eight below its top.
    let (m0, m1) = extent(positive().map(|p| p.1.log10()), 0.0).unwrap_or((-1.0, 1.0));
    let top = m1.ceil().max(m0.floor() + 1.0);
    let bottom = m0.floor().max(top - 8.0);
    let mut series = Vec::new();
    for (i, z) in cases.iter().enumerate() {
        let colour = CASES[i % CASES.len()];
        let omega = short(z.omega, 3);
        series.push(Series {
            label: Some(format!("ω = {omega}")),
            points: z.mc.to_vec(),
            mark: Mark::Line {
                width: 2,
                dashed: false,
            },
            colour,
        });
        if let Some((a, b)) = linear_fit(z.mc) {
            let (l0, l1) = (n0.ln(), n1.ln());
            let points = (0..FIT_VERTICES)
                .map(|k| {
                    let n = (l0 + (l1 - l0) * k as f64 / (FIT_VERTICES - 1) as f64).exp();
                    (n, a * n + b)
                })
                .collect();
            series.push(Series {
                label: Some(format!(
                    "ω = {omega}: least squares a·n + b, slope a = {}",
                    short(a, 3)
                )),
                points,
                mark: Mark::Line {
                    width: 3,
                    dashed: true,
                },
                colour: darker(colour, 0.55),
            });
        }
    }
    Panel {
        title: format!("{tag}mean square displacement"),
        x: Axis::log10("n", n0, n1),
        y: Axis::log10("Mc(n)", 10f64.powf(bottom), 10f64.powf(top)),
        series,
        legend: LegendAt::UpperLeft,
        equal_scale: false,
    }
}

/// The share of K′_c values (n ≥ 10) left below the K′_c(n) panel's y axis: the deep, narrow
/// dips where M_c(n) nearly vanishes (ln M_c → −∞). With them in range the axis spans ~2 while the
/// curves live in a few tenths, and the curve reads as a block with spikes.
const K_PRIME_DIPS_CLIPPED: f64 = 0.02;

/// K′_c(n) = ln M_c(n)/ln n of each case (Fig. 4d), a thin line so an oscillating K′_c reads as
/// a band of its own width. y spans from the K_PRIME_DIPS_CLIPPED quantile of the values with
/// n ≥ 10 (far from n = 2, where ln n is small) to their maximum, and always [0, 1] (the
/// regular and chaotic limits); the rarer deeper dips run below the axis.
pub fn k_prime_panel(tag: &str, cases: &[ZeroOneData]) -> Panel {
    let curves: Vec<Vec<(f64, f64)>> = cases.iter().map(|z| k_prime(z.mc)).collect();
    let n_max = cases
        .iter()
        .flat_map(|z| z.mc.iter().map(|p| p.0))
        .fold(2.0, f64::max);
    let mut shown: Vec<f64> = curves
        .iter()
        .flat_map(|c| c.iter().filter(|p| p.0 >= 10.0).map(|p| p.1))
        .filter(|v| v.is_finite())
        .collect();
    let range = if shown.is_empty() {
        None
    } else {
        let k = (K_PRIME_DIPS_CLIPPED * (shown.len() - 1) as f64) as usize;
        let low = *shown.select_nth_unstable_by(k, f64::total_cmp).1;
        extent(
            [low, shown.iter().copied().fold(low, f64::max)].into_iter(),
            0.08,
        )
    };
    let (y0, y1) = range.unwrap_or((0.0, 1.5));
    let (y0, y1) = (y0.min(0.0), y1.max(1.0));
    let series = curves
        .into_iter()
        .zip(cases)
        .enumerate()
        .map(|(i, (points, z))| Series {
            label: Some(format!(
                "ω = {}: K′c({}) = {}",
                short(z.omega, 3),
                points.last().map_or(0.0, |p| p.0),
                fixed(points.last().map_or(f64::NAN, |p| p.1), 2)
            )),
            points,
            mark: Mark::Line {
                width: 1,
                dashed: false,
            },
            colour: CASES[i % CASES.len()],
        })
        .collect();
    Panel {
        title: format!("{tag}growth rate K′c(n) = ln Mc(n) / ln n"),
        x: Axis::linear("n", 0.0, n_max),
        y: Axis::linear("K′c(n)", y0, y1),
        series,
        legend: LegendAt::LowerRight,
        equal_scale: false,
    }
}

/// M_c(n) with its fit, and K′_c(n), side by side.
pub fn msd(cases: &[ZeroOneData], provenance: &[String]) -> Figure {
    let c = cases.first().map_or(0.7, |z| z.c);
    Figure {
        panels: vec![msd_panel("(a) ", cases), k_prime_panel("(b) ", cases)],
        columns: 2,
        size: (1900, 950),
        caption: caption(
            format!(
                "The 0-1 test at c = {}: (a) the total mean square displacement Mc(n) with its \
                 least-squares line Mc ≈ a·n + b (dashed, darker), on log–log axes (linear growth, \
                 slope 1 there, for chaotic diffusion; bounded for regular motion); (b) the paper's K′c(n) = ln Mc(n) / ln n \
                 (its rare deepest dips, where Mc(n) nearly vanishes, run below the axis).",
                short(c, 3)
            ),
            provenance,
        ),
    }
}

/// K against ω along one branch (Fig. 5), with the K = 0.5 line.
pub fn k_omega_panel(points: &[(f64, f64)], omega_range: (f64, f64), branch: &str) -> Panel {
    let points: Vec<(f64, f64)> = points
        .iter()
        .map(|&(w, k)| (w, k.clamp(-0.1, 1.1)))
        .collect();
    Panel {
        title: format!("K of the 0-1 test on the {branch} branch"),
        x: Axis::linear("ω", omega_range.0, omega_range.1),
        y: Axis::linear("K", -0.1, 1.1),
        series: vec![
            Series {
                label: None,
                points: vec![(omega_range.0, 0.5), (omega_range.1, 0.5)],
                mark: Mark::Line {
                    width: 2,
                    dashed: true,
                },
                colour: GREY,
            },
            Series {
                label: None,
                points,
                mark: Mark::LinePoints {
                    width: 2,
                    marker: Marker::Dot,
                    radius: 5,
                },
                colour: BLUE,
            },
        ],
        legend: LegendAt::UpperLeft,
        equal_scale: false,
    }
}

/// Fig. 5 alone.
pub fn k_omega(
    points: &[(f64, f64)],
    omega_range: (f64, f64),
    branch: &str,
    c_count: usize,
    provenance: &[String],
) -> Figure {
    Figure {
        panels: vec![k_omega_panel(points, omega_range, branch)],
        columns: 1,
        size: (1700, 1000),
        caption: caption(
            format!(
                "K of the 0-1 test against ω (dots), the median of Kc over {c_count} random c, each \
                 ω started from the {branch} branch's state: K ≈ 0 regular, K ≈ 1 chaotic; dashed: \
                 K = 0.5."
            ),
            provenance,
        ),
    }
}

/// Fig. 3: phase portraits (a–c) over the spectra (d–f) of the three cases.
pub fn fig3(cases: &[(OrbitData, SpectrumData)], provenance: &[String]) -> Figure {
    let n = cases.len().max(1);
    let mut panels: Vec<Panel> = cases
        .iter()
        .enumerate()
        .map(|(i, (o, _))| phase_panel(&tag(i, 2 * n), o))
        .collect();
    for (i, (_, s)) in cases.iter().enumerate() {
        let mut p = spectrum_panel(&tag(n + i, 2 * n), s);
        // Three titles side by side: the short form.
        p.title = format!("{}ω = {}", tag(n + i, 2 * n), short(s.omega, 3));
        panels.push(p);
    }
    for p in panels.iter_mut().take(n) {
        if let Some(s) = p.series.first_mut() {
            s.label = Some("orbit".into());
        }
    }
    let omegas: Vec<String> = cases.iter().map(|(o, _)| short(o.omega, 3)).collect();
    Figure {
        panels,
        columns: n,
        size: (650 * n as u32, 1350),
        caption: caption(
            format!(
                "Fig. 3. Top: phase portraits (r, ṙ), the orbit over its last periods (line) and \
                 the stroboscopic points t₀ + kT (dots); bottom: amplitude spectra of r against \
                 f/(ω/2π); ω = {}.",
                omegas.join(", ")
            ),
            provenance,
        ),
    }
}

/// Fig. 4: the p–q walks (a, b), M_c(n) with the least-squares lines (c) and K′_c(n) (d).
pub fn fig4(cases: &[ZeroOneData], provenance: &[String]) -> Figure {
    let n = cases.len();
    let mut panels: Vec<Panel> = cases
        .iter()
        .enumerate()
        .map(|(i, z)| pq_panel(&tag(i, n + 2), z, CASES[i % CASES.len()]))
        .collect();
    panels.push(msd_panel(&tag(n, n + 2), cases));
    panels.push(k_prime_panel(&tag(n + 1, n + 2), cases));
    let c = cases.first().map_or(0.7, |z| z.c);
    Figure {
        panels,
        columns: 2,
        size: (1800, 1750),
        caption: caption(
            format!(
                "Fig. 4. The 0-1 test at c = {}: p–q walks (a, b); the mean square displacement \
                 Mc(n) with least-squares lines Mc ≈ a·n + b (dashed, darker than their curves; log–log axes) (c); K′c(n) = ln Mc(n)/ln n (d; its rare deepest dips, where Mc(n) nearly vanishes, run below the axis).",
                short(c, 3)
            ),
            provenance,
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::diagram::MARKED_KINDS;
    use super::*;
    use crate::orbit::BifurcationKind;

    #[test]
    fn the_least_squares_line_recovers_a_line() {
        let mc: Vec<(f64, f64)> = (1..=400)
            .map(|n| (f64::from(n), 3.0 * f64::from(n) + 2.0))
            .collect();
        let (a, b) = linear_fit(&mc).unwrap();
        assert!((a - 3.0).abs() < 1e-12 && (b - 2.0).abs() < 1e-9);
        assert!(linear_fit(&[(1.0, 1.0)]).is_none());
        assert!(
            linear_fit(&[(1.0, 1.0), (1.0, 2.0)]).is_none(),
            "no spread in n"
        );
    }

    #[test]
    fn k_prime_of_a_power_law_is_its_exponent() {
        let mc: Vec<(f64, f64)> = (1..=100)
            .map(|n| (f64::from(n), f64::from(n).powf(0.3)))
            .collect();
        let k = k_prime(&mc);
        assert_eq!(k.len(), 99, "n = 1 has ln n = 0");
        assert!(k.iter().all(|p| (p.1 - 0.3).abs() < 1e-12));
    }

    #[test]
    fn every_scatter_series_of_the_diagram_has_its_own_shape() {
        // Both sweeps and one located bifurcation of each marked kind: a reader without colour
        // tells the series apart by shape alone, so no two may share one (an NS ring among the
        // down sweep's rings was the reported case).
        let sweep = [(3.0, 0.5), (4.0, 0.6)];
        let marks: Vec<(BifurcationKind, f64, f64)> =
            MARKED_KINDS.iter().map(|&kind| (kind, 3.5, 0.55)).collect();
        let overlay = DiagramOverlay {
            marks: &marks,
            ..DiagramOverlay::default()
        };
        let panel = bifurcation_panel(&sweep, &sweep, (2.0, 5.0), &overlay);
        let shapes: Vec<Marker> = panel
            .series
            .iter()
            .filter_map(|s| match s.mark {
                Mark::Points { marker, .. } | Mark::LinePoints { marker, .. } => Some(marker),
                Mark::Line { .. } => None,
            })
            .collect();
        assert_eq!(shapes.len(), 2 + MARKED_KINDS.len(), "{shapes:?}");
        for (i, a) in shapes.iter().enumerate() {
            assert!(
                !shapes[i + 1..].contains(a),
                "{a:?} used twice in {shapes:?}"
            );
        }
    }

    #[test]
    fn k_prime_axis_leaves_the_rare_deep_dips_below_it() {
        // M_c(n) = 2 n^0.15 (K′ → 0.15) except every 100th n, where M_c = 1e-6: there
        // K′ = ln(1e-6)/ln n < −1.6 up to n = 4000. 1 % dips: below the axis; [0, 1] (which
        // holds the rest of the curve, 0.23–0.45 for n ≥ 10) is in range, and the axis spans less than 1.5 (the dips would make it > 2.5).
        let mc: Vec<(f64, f64)> = (1..=4000)
            .map(|n| {
                let n = f64::from(n);
                (
                    n,
                    if n % 100.0 == 0.0 {
                        1e-6
                    } else {
                        2.0 * n.powf(0.15)
                    },
                )
            })
            .collect();
        let case = ZeroOneData {
            omega: 3.6,
            c: 0.7,
            pq: &[],
            mc: &mc,
            k: 0.0,
        };
        let panel = k_prime_panel("", &[case]);
        let (y0, y1) = panel.y.range;
        assert!(y0 <= 0.0 && y1 >= 1.0, "{y0} {y1}");
        assert!(y0 > -0.5, "the dips are not in range: {y0}");
        assert!(y1 - y0 < 1.5, "{y0} {y1}");
        assert!(matches!(panel.series[0].mark, Mark::Line { width: 1, .. }));
    }

    #[test]
    fn short_numbers_drop_trailing_zeros() {
        assert_eq!(fixed(-0.001, 2), "0.00");
        assert_eq!(fixed(-0.25, 3), "−0.250");
        assert_eq!(short(3.6, 3), "3.6");
        assert_eq!(short(5.0, 3), "5");
        assert_eq!(short(-0.5, 3), "−0.5");
    }
}
