//! Everything the explorer shows for one ω, computed in one place ([`analyse_at`]): the orbit
//! (phase portrait, stroboscopic points, the (x, y) path), the spectrum of r(t), the largest
//! Lyapunov exponent and the 0-1 test with the walk and M_c(n) it plots.
//!
//! The run follows the bifurcation diagram: from the given start (the continuation sweep's state at
//! ω, or rest) it repeats the sweep's transient and recorded periods, and the spectrum, Lyapunov
//! exponent and 0-1 test start from the state reached there, on the attractor.

use crate::analysis::contact::{ContactMeter, ContactStats};
use crate::analysis::continuation::shooting::shoot;
use crate::analysis::full_spectrum::FullSpectrum;
use crate::analysis::lyapunov::LyapunovSettings;
use crate::analysis::parallel::default_threads;
use crate::analysis::poincare::{DEFAULT_TOLERANCE, Periodicity, PoincareSection};
use crate::analysis::run_analyses::{
    AnalysisError, SpectrumSettings, full_spectrum_of_z, lyapunov_of_rotor, spectrum_of_r,
    zero_one_of_r_repeating,
};
use crate::analysis::spectrum::Spectrum;
use crate::analysis::sweep::SweepSettings;
use crate::analysis::zero_one::{self, ZeroOneResult, ZeroOneSettings};
use crate::model::{Params, Polar, State};
use crate::orbit::{BranchPoint, OrbitError, OrbitSettings, newton_fixed_point};
use crate::simulate::{CancelToken, IntegratorSettings, SimError, Simulation};

/// Samples per period taken from the integrator's dense output for the drawn orbit (the phase
/// portrait and the (x, y) path); of them, [`sample_orbit`] keeps only those the path's turning
/// needs (through the contact, where it turns fast), so the drawn line stays within
/// [`ORBIT_TOLERANCE`] of every one.
pub const ORBIT_SAMPLES_PER_PERIOD: usize = 960;

/// The drawn orbit departs from the dense samples by at most this fraction of the orbit's extent
/// in each coordinate (0.02 % of a plot's width or height: a fifth of a pixel of a 1000-pixel
/// plot, so neither the offset nor the corners at the kept samples show in print).
pub const ORBIT_TOLERANCE: f64 = 2e-4;

/// Periods of orbit drawn in the phase portrait and the (x, y) view.
pub const ORBIT_PERIODS: usize = 25;

/// Peaks of the spectrum listed.
pub const SPECTRUM_PEAKS: usize = 6;

/// The orbit at one ω: phase portrait, stroboscopic points and the (x, y) path.
#[derive(Clone, Debug, PartialEq)]
pub struct OrbitData {
    pub omega: f64,
    /// (r, ṙ) samples along the orbit.
    pub phase: Vec<(f64, f64)>,
    /// (r, ṙ) at t = t₀ + kT.
    pub poincare: Vec<(f64, f64)>,
    /// (x, y) at t = t₀ + kT (the points of `poincare`).
    pub poincare_xy: Vec<(f64, f64)>,
    /// (x, y) samples along the orbit.
    pub xy: Vec<(f64, f64)>,
    /// (absolute time, state) of the samples of `phase` and `xy`, for export.
    pub trajectory: Vec<(f64, State)>,
    pub periodicity: Periodicity,
    /// The contact statistics, rub regime and whirl over all the recorded periods.
    pub contact: ContactStats,
    /// The contact intervals (absolute start and end times) that reach into the drawn periods.
    pub contact_intervals: Vec<(f64, f64)>,
}

/// The spectrum of r(t) at one ω.
#[derive(Clone, Debug, PartialEq)]
pub struct SpectrumData {
    pub omega: f64,
    /// (frequency in multiples of the forcing frequency ω/2π, amplitude).
    pub points: Vec<(f64, f64)>,
    /// The largest peaks as (f/f_ω, amplitude), largest first.
    pub peaks: Vec<(f64, f64)>,
    /// Fraction of power outside the largest peaks (≈0 discrete, large broadband).
    pub broadband: f64,
    /// The full spectrum of z = x + iy from the same sampling: (f/f_ω, forward, backward) for
    /// 0 < f < Nyquist ([`FullSpectrum`]).
    pub full: Vec<(f64, f64, f64)>,
    /// (F − B)/(F + B) at 1× ([`FullSpectrum::directivity_at`]).
    pub directivity_1x: Option<f64>,
}

impl SpectrumData {
    /// The spectrum of r with frequencies in multiples of the forcing frequency f_ω = ω/2π, its
    /// `peaks` largest peaks, and the full spectrum `full` of z in the same units.
    pub fn new(
        spectrum: &Spectrum,
        full: &FullSpectrum,
        omega: f64,
        peaks: usize,
    ) -> Result<Self, AnalysisError> {
        let f_omega = omega / std::f64::consts::TAU;
        let over = spectrum
            .freq_over(f_omega)
            .map_err(AnalysisError::Spectrum)?;
        Ok(SpectrumData {
            omega,
            points: over.zip(spectrum.amplitude.iter().copied()).collect(),
            peaks: spectrum
                .peaks(peaks)
                .iter()
                .map(|p| (p.freq / f_omega, p.amplitude))
                .collect(),
            broadband: spectrum.broadband_fraction(),
            full: full
                .freq
                .iter()
                .zip(&full.forward)
                .zip(&full.backward)
                .map(|((f, fw), bw)| (f / f_omega, *fw, *bw))
                .collect(),
            directivity_1x: full.directivity_at(f_omega),
        })
    }
}

/// The 0-1 test at one ω.
#[derive(Clone, Debug, PartialEq)]
pub struct ZeroOneData {
    pub omega: f64,
    /// Median K over the random c.
    pub k: f64,
    /// min, q1, median, q3, max of K_c.
    pub summary: [f64; 5],
    /// The c of the plotted walk and M_c.
    pub c: f64,
    /// The p–q walk at c.
    pub pq: Vec<(f64, f64)>,
    /// (n, M_c(n)) at c.
    pub mc: Vec<(f64, f64)>,
    /// K'_c = ln M_c(n_cut)/ln n_cut at c.
    pub k_loglog: f64,
    pub warnings: Vec<String>,
    /// k when the series is a settled period-k cycle sampled once and repeated to its length
    /// (see [`zero_one_of_r_repeating`]); `None` when every sample was integrated.
    pub from_cycle: Option<usize>,
}

impl ZeroOneData {
    /// The result with the p–q walk and M_c(n), n ≤ min(n_cut, L/2), at c = [`zero_one::LOGLOG_C`]
    /// of `series` (both empty for a constant series, which has no walk).
    pub fn new(result: ZeroOneResult, series: &[f64], omega: f64, n_cut: usize) -> Self {
        let c = zero_one::LOGLOG_C;
        let (pq, mc) = match zero_one::standardize(series) {
            Ok(phi) => {
                let (p, q) = zero_one::pq_walk(&phi, c);
                let mc = zero_one::mean_square_displacement(&phi, c, n_cut.min(phi.len() / 2));
                (
                    p.into_iter().zip(q).collect(),
                    mc.into_iter()
                        .enumerate()
                        .map(|(i, m)| ((i + 1) as f64, m))
                        .collect(),
                )
            }
            Err(_) => (Vec::new(), Vec::new()),
        };
        ZeroOneData {
            omega,
            k: result.k,
            summary: result.summary,
            c,
            pq,
            mc,
            k_loglog: result.k_loglog,
            warnings: result.warnings,
            from_cycle: None,
        }
    }
}

/// The stages of [`analyse_at`], in the order they run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    Orbit,
    Floquet,
    Spectrum,
    Lyapunov,
    ZeroOne,
}

impl Stage {
    pub const ALL: [Stage; 5] = [
        Stage::Orbit,
        Stage::Floquet,
        Stage::Spectrum,
        Stage::Lyapunov,
        Stage::ZeroOne,
    ];

    /// What the stage computes, for progress messages.
    pub fn label(self) -> &'static str {
        match self {
            Stage::Orbit => "orbit",
            Stage::Floquet => "Floquet multipliers",
            Stage::Spectrum => "spectrum",
            Stage::Lyapunov => "Lyapunov exponent",
            Stage::ZeroOne => "0-1 test",
        }
    }
}

/// One result of [`analyse_at`], handed out as soon as it is known.
#[derive(Clone, Copy, Debug)]
pub enum Found<'a> {
    Orbit(&'a OrbitData),
    Floquet(&'a FloquetAtPoint),
    Spectrum(&'a SpectrumData),
    /// The largest Lyapunov exponent λ.
    Lyapunov(f64),
    ZeroOne(&'a ZeroOneData),
}

/// The periodic orbit the motion at one ω settled on, solved there: Newton on P^k
/// (P^k(x) = x, k the period of the recorded section) from the state on the attractor, with the
/// Floquet multipliers, the eigenvalues of the monodromy matrix DP^k (see
/// [`crate::orbit::shoot::newton_fixed_point`]).
#[derive(Clone, Debug, PartialEq)]
pub enum FloquetAtPoint {
    /// The orbit of period `period` at the analysed ω (`point.param` is that ω).
    Orbit { period: usize, point: BranchPoint },
    /// The recorded section is not periodic (quasi-periodic, chaotic, or a transient): there is
    /// no settled orbit to solve for.
    NotPeriodic,
    /// Newton did not converge from the settled state (one line saying why).
    Failed(String),
}

/// Everything [`analyse_at`] computes for one ω.
#[derive(Clone, Debug, PartialEq)]
pub struct PointAnalysis {
    pub orbit: OrbitData,
    /// The settled periodic orbit and its multipliers, solved at ω.
    pub floquet: FloquetAtPoint,
    pub spectrum: SpectrumData,
    /// The largest Lyapunov exponent λ.
    pub lambda: f64,
    pub zero_one: ZeroOneData,
}

/// What [`analyse_at`] computes with: the model (its ω is replaced), the integrator, the sweep's
/// transient and record (`transient_periods`, `settle_tolerance`, `record_periods`) and the 0-1
/// test's settings — a preset's sections (`&Preset` converts into it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PointSettings {
    pub model: Params,
    pub integrator: IntegratorSettings,
    pub sweep: SweepSettings,
    pub zero_one: ZeroOneSettings,
}

/// The orbit, spectrum, Lyapunov exponent and 0-1 test at `omega` from `start`, with the
/// settings' other parameters. `starting(stage)` is called before each [`Stage`] and `found`
/// with each result as soon as it is known (so a caller can show the orbit before the 0-1 test
/// is done).
///
/// 1. Orbit: the sweep's transient (`sweep.transient_periods`, ending early once settled), then
///    `sweep.record_periods` periods sampled [`ORBIT_SAMPLES_PER_PERIOD`] times; the portrait and
///    path show the last [`ORBIT_PERIODS`] periods, the section every period.
/// 2. Floquet: when the section is periodic with period k, the orbit solved by Newton on P^k
///    from the state reached ([`OrbitSettings::default`], the tolerances of `rubscope orbit
///    --floquet`) with its multipliers ([`FloquetAtPoint`]).
/// 3. Spectrum of r(t) ([`SpectrumSettings::default`]) continuing from there.
/// 4. Lyapunov exponent from the state on the attractor ([`LyapunovSettings::AT_CURSOR`]).
/// 5. 0-1 test from the same state (`[zero_one]` settings, all cores); a settled stable
///    period-k motion is sampled for one cycle and repeated to the series' length
///    ([`zero_one_of_r_repeating`], [`ZeroOneData::from_cycle`]).
pub fn analyse_at(
    settings: impl Into<PointSettings>,
    omega: f64,
    start: State,
    cancel: &CancelToken,
    mut starting: impl FnMut(Stage),
    mut found: impl FnMut(Found<'_>),
) -> Result<PointAnalysis, AnalysisError> {
    let settings = settings.into();
    let params = settings.model.with_omega(omega);

    starting(Stage::Orbit);
    // The same trajectory as the sweep's step at ω: transient, then the recorded periods.
    let mut sim = Simulation::new(&params, &settings.integrator, start);
    let ran = sim.settle(
        settings.sweep.transient_periods,
        settings.sweep.settle_tolerance,
        cancel,
    )?;
    let unsettled =
        settings.sweep.settle_tolerance > 0.0 && ran >= settings.sweep.transient_periods;
    let mut meter = ContactMeter::new(&params).keeping_intervals();
    let (section, drawn) = sample_orbit(
        &mut sim,
        settings.sweep.record_periods.max(1),
        ORBIT_PERIODS,
        ORBIT_TOLERANCE,
        &mut meter,
        cancel,
    )?;
    let drawn_from = drawn.first().map_or(f64::INFINITY, |(t, _)| *t);
    let contact_intervals = meter
        .intervals()
        .iter()
        .filter(|w| w.1 > drawn_from)
        .copied()
        .collect();
    let phase_of = |s: &State| {
        let p = Polar::from_state(s);
        (p.r, p.rdot)
    };
    // As the sweep's step: a transient that ran in full without settling is decided by shooting
    // (a slowly converging orbit is its period, its points the orbit's, in phase).
    let shot = if unsettled {
        shoot(&params, &settings.integrator, &section, cancel)?
    } else {
        None
    };
    let section: Vec<State> = match &shot {
        Some(shot) => (0..section.len()).map(|i| shot.point(i)).collect(),
        None => section,
    };
    let poincare: Vec<(f64, f64)> = section.iter().map(phase_of).collect();
    let periodicity = match &shot {
        Some(shot) => Periodicity::Period(shot.orbit.period),
        None => PoincareSection {
            points: poincare.clone(),
        }
        .classify(DEFAULT_TOLERANCE),
    };
    let orbit = OrbitData {
        omega,
        phase: drawn.iter().map(|(_, s)| phase_of(s)).collect(),
        poincare,
        poincare_xy: section.iter().map(|s| (s[0], s[1])).collect(),
        xy: drawn.iter().map(|(_, s)| (s[0], s[1])).collect(),
        trajectory: drawn,
        periodicity,
        contact: meter.finish(),
        contact_intervals,
    };
    found(Found::Orbit(&orbit));
    let on_attractor = *sim.state();

    starting(Stage::Floquet);
    let floquet = floquet_at(&params, &on_attractor, periodicity, cancel)?;
    found(Found::Floquet(&floquet));

    starting(Stage::Spectrum);
    let mut spectrum_sim = sim.clone();
    let spectrum = spectrum_of_r(&mut spectrum_sim, 0, &SpectrumSettings::default(), cancel)?;
    // The full spectrum from its own copy, so the spectrum of r is integrated exactly as before.
    let mut full_sim = sim.clone();
    let full = full_spectrum_of_z(&mut full_sim, 0, &SpectrumSettings::default(), cancel)?;
    let spectrum = SpectrumData::new(&spectrum, &full, omega, SPECTRUM_PEAKS)?;
    found(Found::Spectrum(&spectrum));

    starting(Stage::Lyapunov);
    let lambda = lyapunov_of_rotor(
        &params,
        &settings.integrator,
        on_attractor,
        0,
        &LyapunovSettings::AT_CURSOR,
        cancel,
        |_, _| {},
    )?
    .lambda;
    found(Found::Lyapunov(lambda));

    starting(Stage::ZeroOne);
    let mut zero_one_sim = Simulation::new(&params, &settings.integrator, on_attractor);
    let zo = &settings.zero_one;
    let (result, series, from_cycle) = zero_one_of_r_repeating(
        &mut zero_one_sim,
        zo,
        &settings.integrator,
        default_threads(),
        cancel,
    )?;
    let zero_one = ZeroOneData {
        from_cycle,
        ..ZeroOneData::new(result, &series, omega, zo.n_cut)
    };
    found(Found::ZeroOne(&zero_one));

    Ok(PointAnalysis {
        orbit,
        floquet,
        spectrum,
        lambda,
        zero_one,
    })
}

/// An absolute time and the state then.
pub type TimedState = (f64, State);

/// The orbit from `sim`'s state over `periods` forcing periods: the stroboscopic state at the
/// end of each period (the section), and (absolute time, state) of the orbit drawn over the last
/// `drawn` of them; every step is shown to `meter` (the contact statistics of the periods). The drawn orbit is sampled [`ORBIT_SAMPLES_PER_PERIOD`] times a period from
/// the dense output and thinned to where the path turns ([`keep_turns`] with `tolerance`); the
/// periods before are integrated with only their section point taken.
pub fn sample_orbit(
    sim: &mut Simulation,
    periods: usize,
    drawn: usize,
    tolerance: f64,
    meter: &mut ContactMeter,
    cancel: &CancelToken,
) -> Result<(Vec<State>, Vec<TimedState>), SimError> {
    let m = ORBIT_SAMPLES_PER_PERIOD;
    let early = periods.saturating_sub(drawn);
    let mut section = Vec::with_capacity(periods);
    for _ in 0..early {
        cancel.check()?;
        sim.run_period_observed(1, cancel, meter, |_, s| section.push(*s))?;
    }
    let mut dense = Vec::with_capacity((periods - early) * m);
    for _ in early..periods {
        cancel.check()?;
        sim.run_period_observed(m, cancel, meter, |t, s| dense.push((t, *s)))?;
    }
    section.extend(dense.iter().skip(m - 1).step_by(m).map(|(_, s)| *s));
    let planes: Vec<[f64; 4]> = dense
        .iter()
        .map(|(_, s)| {
            let p = Polar::from_state(s);
            [p.r, p.rdot, s[0], s[1]]
        })
        .collect();
    // A chord spans at most a quarter period (bounding the greedy search's work).
    let kept = keep_turns(&planes, tolerance, m / 4);
    Ok((section, kept.into_iter().map(|i| dense[i]).collect()))
}

/// Distance from `p` to the segment a–b in the plane.
fn off_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy)
}

/// The indices of `points` (each two planes, (u₀, u₁) and (u₂, u₃), e.g. (r, ṙ) and (x, y))
/// that a polyline through them needs to pass within `tolerance` × the extent of each coordinate
/// of every point: greedily, from the last kept point a, the chord to the next candidate b is
/// tried; when a point between lies farther from it than the tolerance in either plane (in
/// coordinates scaled by their extents), b − 1 is kept. A chord spans at most `max_span` points
/// (bounding the work); the first and last points are always kept.
pub fn keep_turns(points: &[[f64; 4]], tolerance: f64, max_span: usize) -> Vec<usize> {
    let n = points.len();
    if n <= 2 {
        return (0..n).collect();
    }
    let scale: Vec<f64> = (0..4)
        .map(|j| {
            let (lo, hi) = points
                .iter()
                .map(|p| p[j])
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(v), hi.max(v))
                });
            if hi > lo && (hi - lo).is_finite() {
                1.0 / (hi - lo)
            } else {
                1.0
            }
        })
        .collect();
    let plane = |i: usize, k: usize| {
        (
            points[i][2 * k] * scale[2 * k],
            points[i][2 * k + 1] * scale[2 * k + 1],
        )
    };
    let off = |a: usize, b: usize, i: usize| {
        (0..2)
            .map(|k| off_segment(plane(i, k), plane(a, k), plane(b, k)))
            .fold(0.0, f64::max)
    };
    let mut kept = vec![0];
    let mut a = 0;
    for b in 2..n {
        let strays = |i: usize| {
            let d = off(a, b, i);
            d.is_nan() || d > tolerance
        };
        if b - a > max_span.max(2) || ((a + 1)..b).any(strays) {
            kept.push(b - 1);
            a = b - 1;
        }
    }
    kept.push(n - 1);
    kept
}

/// The periodic orbit of period k through (near) `state` at `params`, when the section's
/// `periodicity` is k: Newton on P^k(x) = x from `state`. Cancellation ends it with the error
/// the other stages give; a Newton failure is a [`FloquetAtPoint::Failed`], not an error, since
/// the rest of the analysis stands without it.
fn floquet_at(
    params: &Params,
    state: &State,
    periodicity: Periodicity,
    cancel: &CancelToken,
) -> Result<FloquetAtPoint, AnalysisError> {
    let Periodicity::Period(k) = periodicity else {
        return Ok(FloquetAtPoint::NotPeriodic);
    };
    match newton_fixed_point(params, state, k, &OrbitSettings::default(), cancel) {
        Ok(fp) => Ok(FloquetAtPoint::Orbit {
            period: k,
            point: BranchPoint::new(params.omega, &fp),
        }),
        Err(OrbitError::Cancelled) => Err(AnalysisError::Simulation(SimError::Cancelled)),
        Err(e) => Ok(FloquetAtPoint::Failed(e.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Rotor;

    /// The orbit solved at ω = 3.6 (the paper's period-1 motion, Fig. 3a) is the attractor the
    /// transient reached, and its largest multiplier gives the Lyapunov exponent there:
    /// ln|μ|max / T = λ (within 2 %). At ω = 5.5 (chaotic) there is no orbit to solve.
    #[test]
    fn the_floquet_stage_solves_the_settled_orbit_and_skips_a_chaotic_one() {
        let preset = PointSettings::default();
        let cancel = CancelToken::new();
        let params = preset.model.with_omega(3.6);
        let mut sim = Simulation::new(&params, &preset.integrator, Rotor::initial_state());
        sim.settle(300, 1e-9, &cancel).unwrap();
        let settled = *sim.state();
        let FloquetAtPoint::Orbit { period, point } =
            floquet_at(&params, &settled, Periodicity::Period(1), &cancel).unwrap()
        else {
            panic!("no orbit at ω = 3.6");
        };
        assert_eq!(period, 1);
        assert!(point.stable && point.param == 3.6);
        let gap = point
            .state
            .iter()
            .zip(&settled)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(gap < 1e-6, "the solved orbit is the settled one: {gap:e}");
        let lambda = lyapunov_of_rotor(
            &params,
            &preset.integrator,
            settled,
            0,
            &LyapunovSettings::AT_CURSOR,
            &cancel,
            |_, _| {},
        )
        .unwrap()
        .lambda;
        let from_mu = point.mu_max.ln() / (2.0 * std::f64::consts::PI / 3.6);
        assert!(
            (from_mu / lambda - 1.0).abs() < 0.02,
            "ln|μ|/T = {from_mu} vs λ = {lambda}"
        );
        let chaotic = floquet_at(
            &preset.model.with_omega(5.5),
            &settled,
            Periodicity::NotPeriodic,
            &cancel,
        );
        assert_eq!(chaotic.unwrap(), FloquetAtPoint::NotPeriodic);
    }

    #[test]
    fn analyse_at_hands_out_each_result_as_it_returns_them_in_stage_order() {
        let mut preset = PointSettings::default();
        preset.sweep.transient_periods = 20;
        preset.sweep.record_periods = 5;
        preset.zero_one.samples = 3000;
        preset.zero_one.n_cut = 300;
        preset.zero_one.c_count = 8;
        preset.zero_one.transient_periods = 10;
        let mut stages = Vec::new();
        let mut seen = Vec::new();
        let all = analyse_at(
            preset,
            3.6,
            Rotor::initial_state(),
            &CancelToken::new(),
            |s| stages.push(s),
            |f| {
                seen.push(match f {
                    Found::Orbit(o) => format!("orbit {}", o.poincare.len()),
                    Found::Floquet(f) => format!("floquet {f:?}"),
                    Found::Spectrum(s) => format!("spectrum {}", s.points.len()),
                    Found::Lyapunov(l) => format!("lambda {l}"),
                    Found::ZeroOne(z) => format!("k {}", z.k),
                })
            },
        )
        .unwrap();
        assert_eq!(stages, Stage::ALL);
        assert_eq!(
            seen,
            [
                format!("orbit {}", all.orbit.poincare.len()),
                format!("floquet {:?}", all.floquet),
                format!("spectrum {}", all.spectrum.points.len()),
                format!("lambda {}", all.lambda),
                format!("k {}", all.zero_one.k),
            ]
        );
        assert_eq!(all.orbit.poincare.len(), 5, "one point per recorded period");
        // The section in (x, y) is the same points: r = √(x² + y²).
        assert_eq!(all.orbit.poincare_xy.len(), 5);
        for (&(r, _), &(x, y)) in all.orbit.poincare.iter().zip(&all.orbit.poincare_xy) {
            assert!((x.hypot(y) - r).abs() < 1e-12, "r {r} against ({x}, {y})");
        }
        // The drawn orbit: fewer vertices than the dense samples, more than the old 48 a period.
        let n = all.orbit.phase.len();
        assert!(
            n < 5 * ORBIT_SAMPLES_PER_PERIOD && n > 5 * 48,
            "{n} vertices"
        );
        assert_eq!(all.orbit.trajectory.len(), n);
        assert!(all.lambda < 0.0, "ω = 3.6 is regular: λ = {}", all.lambda);
        // The spectrum is in multiples of the forcing frequency: the first bins are k/periods.
        let periods = SpectrumSettings::default().periods as f64;
        assert!((all.spectrum.points[1].0 - 1.0 / periods).abs() < 1e-12);
        assert_eq!(all.zero_one.mc.len(), 300);
        assert_eq!(all.zero_one.pq.len(), 3000);
    }

    /// The largest distance, as a fraction of the reference's extent in r and in ṙ, between the
    /// polyline through `drawn` and the dense output `reference` at the times between its
    /// vertices.
    fn deviation(drawn: &[(f64, State)], reference: &[(f64, State)]) -> f64 {
        let rr = |s: &State| {
            let p = Polar::from_state(s);
            (p.r, p.rdot)
        };
        let extent = |f: fn((f64, f64)) -> f64| {
            let v: Vec<f64> = reference.iter().map(|(_, s)| f(rr(s))).collect();
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - v.iter().copied().fold(f64::INFINITY, f64::min)
        };
        let (sr, sv) = (extent(|p| p.0), extent(|p| p.1));
        let scaled = |s: &State| (rr(s).0 / sr, rr(s).1 / sv);
        let mut worst = 0.0f64;
        for w in drawn.windows(2) {
            let (a, b) = (scaled(&w[0].1), scaled(&w[1].1));
            for (t, s) in reference.iter().filter(|(t, _)| *t > w[0].0 && *t < w[1].0) {
                let _ = t;
                worst = worst.max(off_segment(scaled(s), a, b));
            }
        }
        worst
    }

    #[test]
    fn the_drawn_orbit_follows_the_dense_output_through_the_contact() {
        // ω = 3.6, the settled period-1 orbit in contact: the chord between two of 48 uniform
        // samples cuts the corner of the contact; the adaptive samples follow it.
        let cancel = CancelToken::new();
        let preset = PointSettings::default();
        let params = preset.model.with_omega(3.6);
        let mut sim = Simulation::new(&params, &preset.integrator, Rotor::initial_state());
        sim.settle(300, 1e-9, &cancel).unwrap();
        let reference = sim
            .clone()
            .sample(1, 20 * ORBIT_SAMPLES_PER_PERIOD, &cancel, |t, s| (t, *s))
            .unwrap();
        let uniform = sim.clone().sample(1, 48, &cancel, |t, s| (t, *s)).unwrap();
        let mut meter = ContactMeter::new(sim.params());
        let (section, drawn) =
            sample_orbit(&mut sim, 1, 1, ORBIT_TOLERANCE, &mut meter, &cancel).unwrap();
        assert_eq!(section.len(), 1);
        // The tolerance holds at the dense samples; between them (960 a period) the orbit
        // bends a little more.
        let bound = 5.0 * ORBIT_TOLERANCE;
        let (adaptive, coarse) = (
            deviation(&drawn, &reference),
            deviation(&uniform, &reference),
        );
        assert!(adaptive < bound, "adaptive: {adaptive} of the extent");
        assert!(coarse > bound, "48 uniform samples: {coarse} of the extent");
        // Bounded for the terminal: at most the dense samples, and in practice far fewer.
        assert!(drawn.len() <= ORBIT_SAMPLES_PER_PERIOD, "{}", drawn.len());
        // Dense where the path turns: a straight run keeps only its ends.
        let line: Vec<[f64; 4]> = (0..100)
            .map(|i| [f64::from(i), 1.0, 0.0, f64::from(i)])
            .collect();
        assert_eq!(keep_turns(&line, 1e-3, 1000), vec![0, 99]);
    }

    #[test]
    fn a_cancelled_analysis_stops_without_results() {
        let cancel = CancelToken::new();
        cancel.cancel();
        let mut found_any = false;
        let r = analyse_at(
            PointSettings::default(),
            5.5,
            Rotor::initial_state(),
            &cancel,
            |_| {},
            |_| found_any = true,
        );
        assert!(r.is_err_and(|e| e.is_cancelled()));
        assert!(!found_any);
    }
}
