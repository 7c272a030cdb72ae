//! The time series at the cursor — x(t), y(t), r(t) and θ̇(t) over the last few forcing periods
//! of the cursor's drawn orbit, with the contact intervals — as one window of data
//! ([`TimeSeries`], what the explorer's Time series view, `render time`, `figure time` and the
//! explorer's export all show) and as a figure of four stacked axes sharing t
//! ([`time_figure`], `rubscope figure time`).
//!
//! With the drawn trajectory (tᵢ, xᵢ, yᵢ, ẋᵢ, ẏᵢ) ending at t_end (a forcing-period boundary),
//! T = 2π/ω and P periods shown, the window starts at t₀ = t_end − P·T and
//!
//! ```text
//!     τ = (t − t₀)/T          (time in forcing periods, 0 … P)
//!     r = √(x² + y²),         θ̇ = (x ẏ − y ẋ)/r²   (0 where r = 0)
//! ```
//!
//! and each contact interval [a, b] (absolute times, from the integrator's own contact events)
//! that overlaps the window is clipped to it and given in τ. Nothing here integrates: the samples
//! are the analysis's own, thinned where the path is straight.

use super::colour::{BLACK, BLUE, GREEN, GREY, VERMILION};
use super::paper::short;
use super::scale::padded_range;
use super::{Axis, Figure, LegendAt, Mark, Panel, Rgb, Series};
use crate::analysis::contact::ContactStats;
use crate::analysis::point_analysis::OrbitData;
use crate::analysis::rub::Whirl;

/// How many forcing periods the time series shows (the last ones of the drawn orbit).
pub const TIME_PERIODS: usize = 4;

/// One of the four traces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Trace {
    X,
    Y,
    R,
    ThetaDot,
}

impl Trace {
    /// In the order they are stacked, top to bottom.
    pub const ALL: [Trace; 4] = [Trace::X, Trace::Y, Trace::R, Trace::ThetaDot];

    /// The short name on an axis.
    pub const fn name(self) -> &'static str {
        match self {
            Trace::X => "x",
            Trace::Y => "y",
            Trace::R => "r",
            Trace::ThetaDot => "θ̇",
        }
    }

    /// The column of a [`TimeSeries`] sample.
    const fn index(self) -> usize {
        match self {
            Trace::X => 1,
            Trace::Y => 2,
            Trace::R => 3,
            Trace::ThetaDot => 4,
        }
    }

    /// A reference value always inside the trace's range: the clearance r = 1 (contact is
    /// r > 1) and θ̇ = 0 (forward whirl above, backward below).
    pub const fn reference(self) -> Option<f64> {
        match self {
            Trace::R => Some(1.0),
            Trace::ThetaDot => Some(0.0),
            Trace::X | Trace::Y => None,
        }
    }
}

/// The last periods of the cursor's orbit as time series (see the module's formulas).
#[derive(Clone, Debug, PartialEq)]
pub struct TimeSeries {
    pub omega: f64,
    /// Forcing periods shown (fewer when the orbit is shorter).
    pub periods: f64,
    /// Forcing periods the orbit's drawn trajectory covers.
    pub drawn_periods: f64,
    /// (τ, x, y, r, θ̇) per sample, τ ascending in [0, periods].
    pub samples: Vec<[f64; 5]>,
    /// Contact intervals overlapping the window, clipped to it, as (τ start, τ end).
    pub contact: Vec<(f64, f64)>,
    /// The cursor's contact statistics (over all its recorded periods).
    pub stats: ContactStats,
}

/// The last `periods` forcing periods of the orbit `o` (its whole trajectory if shorter).
pub fn time_series(o: &OrbitData, periods: usize) -> TimeSeries {
    let period = std::f64::consts::TAU / o.omega;
    let (first, last) = match (o.trajectory.first(), o.trajectory.last()) {
        (Some(a), Some(b)) => (a.0, b.0),
        _ => (0.0, 0.0),
    };
    // The trajectory ends on a period boundary; a hair of slack keeps the sample at t₀.
    let t0 = (last - periods as f64 * period).max(first);
    let slack = 1e-9 * period;
    let tau = |t: f64| (t - t0) / period;
    let samples = o
        .trajectory
        .iter()
        .filter(|(t, _)| *t >= t0 - slack)
        .map(|(t, s)| {
            let (x, y, xd, yd) = (s[0], s[1], s[2], s[3]);
            let r2 = x * x + y * y;
            let thetadot = if r2 > 0.0 {
                (x * yd - y * xd) / r2
            } else {
                0.0
            };
            [tau(*t).max(0.0), x, y, r2.sqrt(), thetadot]
        })
        .collect();
    let contact = o
        .contact_intervals
        .iter()
        .filter(|(a, b)| *b > t0 && *a < last)
        .map(|&(a, b)| (tau(a.max(t0)), tau(b.min(last))))
        .collect();
    TimeSeries {
        omega: o.omega,
        periods: tau(last),
        drawn_periods: (last - first) / period,
        samples,
        contact,
        stats: o.contact,
    }
}

impl TimeSeries {
    /// (τ, value) of one trace.
    pub fn points(&self, trace: Trace) -> Vec<(f64, f64)> {
        let i = trace.index();
        self.samples.iter().map(|s| (s[0], s[i])).collect()
    }

    /// The range a trace is drawn over: its values and its reference, padded by 5 %.
    pub fn range(&self, trace: Trace) -> (f64, f64) {
        let i = trace.index();
        let values = self.samples.iter().map(|s| s[i]).chain(trace.reference());
        padded_range(values, 0.05, |v| (v.abs() * 0.1).max(0.05)).unwrap_or((-1.0, 1.0))
    }

    /// The share of the shown window in contact: the clipped intervals' length over the
    /// window's (the motion's own share over all its recorded periods is `stats`').
    pub fn window_contact_share(&self) -> f64 {
        if self.periods <= 0.0 {
            return 0.0;
        }
        let inside: f64 = self.contact.iter().map(|(a, b)| (b - a).max(0.0)).sum();
        (inside / self.periods).clamp(0.0, 1.0)
    }

    /// "contact 7.8% · partial rub · forward": the share of the shown periods in contact, and
    /// the motion's regime and whirl (a backward whirl in capitals: it is flagged wherever it
    /// appears).
    pub fn contact_words(&self) -> String {
        let c = &self.stats;
        let whirl = match c.whirl {
            Whirl::Backward => "BACKWARD whirl".to_string(),
            w => w.name().to_string(),
        };
        format!(
            "contact {:.1}% · {} · {whirl}",
            100.0 * self.window_contact_share(),
            c.regime.words()
        )
    }
}

/// The pale band the contact intervals are drawn as, under the traces.
pub const CONTACT_BAND: Rgb = Rgb(253, 219, 178);

/// Horizontal strokes a contact band is filled with (each [`BAND_STROKE`] units wide: more than
/// the spacing on any plot under ~510 units tall, so they overlap into a solid band).
const BAND_ROWS: usize = 64;
const BAND_STROKE: u32 = 8;

/// A contact interval [a, b] over the y range as a band: [`BAND_ROWS`] horizontal strokes.
fn band(a: f64, b: f64, (lo, hi): (f64, f64)) -> Vec<Series> {
    (0..BAND_ROWS)
        .map(|k| {
            let y = lo + (k as f64 + 0.5) / BAND_ROWS as f64 * (hi - lo);
            Series {
                label: None,
                points: vec![(a, y), (b, y)],
                mark: Mark::Line {
                    width: BAND_STROKE,
                    dashed: false,
                },
                colour: CONTACT_BAND,
            }
        })
        .collect()
}

/// The colour of a trace.
fn colour(trace: Trace) -> Rgb {
    match trace {
        Trace::X => BLUE,
        Trace::Y => VERMILION,
        Trace::R => BLACK,
        Trace::ThetaDot => GREEN,
    }
}

/// One trace's panel: the contact bands, the reference line, the trace. No legend (the stacked
/// plots keep one width, so their t axes line up); the titles name the reference lines.
pub fn trace_panel(ts: &TimeSeries, trace: Trace, title: String, t_label: &str) -> Panel {
    let range = ts.range(trace);
    let mut series: Vec<Series> = ts
        .contact
        .iter()
        .flat_map(|&(a, b)| band(a, b, range))
        .collect();
    if let Some(v) = trace.reference() {
        series.push(Series {
            label: None,
            points: vec![(0.0, v), (ts.periods, v)],
            mark: Mark::Line {
                width: 2,
                dashed: true,
            },
            colour: GREY,
        });
    }
    series.push(Series {
        label: None,
        points: ts.points(trace),
        mark: Mark::Line {
            width: 3,
            dashed: false,
        },
        colour: colour(trace),
    });
    Panel {
        title,
        x: Axis::linear(t_label, 0.0, ts.periods.max(1e-9)),
        y: Axis::linear(trace.name(), range.0, range.1),
        series,
        legend: LegendAt::UpperRight,
        equal_scale: false,
    }
}

/// `rubscope figure time`: x, y, r and θ̇ stacked over the shared t, the contact as bands.
pub fn time_figure(ts: &TimeSeries, provenance: &[String]) -> Figure {
    let head = format!(
        "ω = {} · last {} of {} periods · shaded: {}",
        short(ts.omega, 3),
        short(ts.periods, 2),
        short(ts.drawn_periods, 2),
        ts.contact_words()
    );
    let panels = Trace::ALL
        .iter()
        .enumerate()
        .map(|(i, &t)| {
            let title = match t {
                _ if i == 0 => head.clone(),
                Trace::R => "r = √(x² + y²) · dashed: the clearance r = 1".into(),
                Trace::ThetaDot => "θ̇ = (x ẏ − y ẋ)/r² · dashed: 0 (forward whirl above)".into(),
                _ => String::new(),
            };
            let last = i + 1 == Trace::ALL.len();
            let t_label = if last { "t / T (forcing periods)" } else { "" };
            trace_panel(ts, t, title, t_label)
        })
        .collect();
    let what = format!(
        "Time series at ω = {}: the displacements x, y, the radius r and the whirl rate \
         θ̇ = (x ẏ − y ẋ)/r² over the last {} forcing periods T = 2π/ω of the analysis's orbit; \
         the shaded bands are the contact intervals (r > 1) from the integrator's contact events. \
         The contact share in the title is the shown periods'; the regime and whirl are the \
         motion's over all its recorded periods.",
        short(ts.omega, 4),
        short(ts.periods, 2)
    );
    Figure {
        panels,
        columns: 1,
        size: (1500, 2300),
        caption: std::iter::once(what)
            .chain(provenance.iter().cloned())
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::poincare::Periodicity;

    /// A forward circle of radius ρ at unit angular rate over `n` periods of ω = 1 (T = 2π),
    /// contact on [k T + 1, k T + 2] of each period.
    fn circle(rho: f64, n: usize) -> OrbitData {
        let tau = std::f64::consts::TAU;
        let m = 64 * n;
        let trajectory = (0..=m)
            .map(|i| {
                let t = 100.0 + tau * n as f64 * i as f64 / m as f64;
                (
                    t,
                    [rho * t.cos(), rho * t.sin(), -rho * t.sin(), rho * t.cos()],
                )
            })
            .collect();
        OrbitData {
            omega: 1.0,
            phase: Vec::new(),
            poincare: Vec::new(),
            poincare_xy: Vec::new(),
            xy: Vec::new(),
            trajectory,
            periodicity: Periodicity::Period(1),
            contact: ContactStats::default(),
            contact_intervals: (0..n)
                .map(|k| (100.0 + tau * k as f64 + 1.0, 100.0 + tau * k as f64 + 2.0))
                .collect(),
        }
    }

    #[test]
    fn a_forward_circle_has_constant_radius_and_unit_whirl_rate() {
        let ts = time_series(&circle(0.7, 10), 4);
        assert!((ts.periods - 4.0).abs() < 1e-12 && (ts.drawn_periods - 10.0).abs() < 1e-12);
        // 4 of 10 periods at 64 samples a period, both ends included.
        assert_eq!(ts.samples.len(), 4 * 64 + 1);
        assert!(ts.samples[0][0].abs() < 1e-12);
        for s in &ts.samples {
            assert!(
                (s[3] - 0.7).abs() < 1e-12 && (s[4] - 1.0).abs() < 1e-12,
                "{s:?}"
            );
        }
        // The reference r = 1 is inside r's range, 0 inside θ̇'s.
        let (lo, hi) = ts.range(Trace::R);
        assert!(lo < 0.7 && hi > 1.0);
        let (lo, hi) = ts.range(Trace::ThetaDot);
        assert!(lo < 0.0 && hi > 1.0);
    }

    #[test]
    fn the_contact_intervals_are_those_of_the_window_in_periods() {
        let tau = std::f64::consts::TAU;
        let ts = time_series(&circle(0.7, 10), 4);
        // Periods 6…9 of the ten: [1, 2] after each period's start, in units of T.
        assert_eq!(ts.contact.len(), 4);
        for (k, &(a, b)) in ts.contact.iter().enumerate() {
            assert!((a - (k as f64 + 1.0 / tau)).abs() < 1e-9, "{a}");
            assert!((b - (k as f64 + 2.0 / tau)).abs() < 1e-9, "{b}");
        }
        // An interval across the window's start is clipped to it.
        let mut o = circle(0.7, 10);
        o.contact_intervals = vec![(100.0 + 5.5 * tau, 100.0 + 6.25 * tau)];
        let ts = time_series(&o, 4);
        assert_eq!(ts.contact.len(), 1);
        assert!(ts.contact[0].0.abs() < 1e-12 && (ts.contact[0].1 - 0.25).abs() < 1e-9);
    }

    #[test]
    fn the_figure_stacks_four_axes_with_the_bands_under_the_traces() {
        let ts = time_series(&circle(0.7, 10), 4);
        let fig = time_figure(&ts, &[]);
        assert_eq!(fig.panels.len(), 4);
        for p in &fig.panels {
            assert_eq!(p.x.range, (0.0, 4.0));
            let bands: Vec<_> = p
                .series
                .iter()
                .filter(|s| s.colour == CONTACT_BAND)
                .collect();
            assert_eq!(bands.len(), 4 * BAND_ROWS);
            // Drawn first: the last series is the trace.
            assert_ne!(p.series.last().map(|s| s.colour), Some(CONTACT_BAND));
        }
        assert!(fig.to_svg().is_ok());
    }

    #[test]
    fn an_empty_orbit_gives_an_empty_window() {
        let mut o = circle(0.7, 1);
        o.trajectory.clear();
        let ts = time_series(&o, 4);
        assert!(ts.samples.is_empty() && ts.contact.is_empty());
        assert!(time_figure(&ts, &[]).to_svg().is_ok());
    }
}
