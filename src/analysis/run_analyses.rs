//! The analyses of one rotor run at one ω: orbit samples, the spectrum of r(t), the 0-1 test on
//! r sampled every T/4, and the largest Lyapunov exponent. Each starts from a given state (rest, or
//! the continuation sweep's state at ω, so it follows the branch the bifurcation diagram shows).

use crate::analysis::lyapunov::{LyapunovResult, LyapunovSettings, largest_lyapunov};
use crate::analysis::spectrum::{Spectrum, SpectrumError, Window, amplitude_spectrum};
use crate::analysis::zero_one::ZeroOneSettings;
use crate::analysis::zero_one::{ZeroOneError, ZeroOneResult, regular_if_constant, zero_one_test};
use crate::model::{Params, State};
use crate::simulate::{CancelToken, IntegratorSettings, SimError, Simulation};

/// Why an analysis failed.
#[derive(Clone, Debug, PartialEq)]
pub enum AnalysisError {
    Simulation(SimError),
    ZeroOne(ZeroOneError),
    Spectrum(SpectrumError),
}

impl std::fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AnalysisError::Simulation(e) => e.fmt(f),
            // Both error types already say which analysis failed.
            AnalysisError::ZeroOne(e) => e.fmt(f),
            AnalysisError::Spectrum(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for AnalysisError {}

impl From<SimError> for AnalysisError {
    fn from(e: SimError) -> Self {
        AnalysisError::Simulation(e)
    }
}

impl AnalysisError {
    /// Whether the job was cancelled (not a failure to report).
    pub fn is_cancelled(&self) -> bool {
        matches!(
            self,
            AnalysisError::Simulation(SimError::Cancelled)
                | AnalysisError::ZeroOne(ZeroOneError::Cancelled)
        )
    }
}

/// Samples per forcing period for the 0-1 test: δt = T/4 (the paper's delay, roughly where the
/// mutual information of r first vanishes).
pub const ZERO_ONE_SAMPLES_PER_PERIOD: usize = 4;

/// r at t = kT/m for `n` samples.
pub fn sample_r(
    sim: &mut Simulation,
    n: usize,
    samples_per_period: usize,
    cancel: &CancelToken,
) -> Result<Vec<f64>, SimError> {
    let periods = n.div_ceil(samples_per_period);
    let mut r = sim.sample(periods, samples_per_period, cancel, |_, s| s[0].hypot(s[1]))?;
    r.truncate(n);
    Ok(r)
}

/// The 0-1 test of r(t) at the simulation's ω: `zo.transient_periods` periods, then
/// L = `zo.samples` values of r every T/4, then K by the median over `zo.c_count` random c
/// (a constant r gives [`ZeroOneResult::of_constant_series`]).
pub fn zero_one_of_r(
    sim: &mut Simulation,
    zo: &ZeroOneSettings,
    threads: usize,
    cancel: &CancelToken,
) -> Result<(ZeroOneResult, Vec<f64>), AnalysisError> {
    sim.run_periods(zo.transient_periods, cancel)?;
    let series = sample_r(sim, zo.samples, ZERO_ONE_SAMPLES_PER_PERIOD, cancel)?;
    let cfg = zo.config(threads);
    let result = regular_if_constant(zero_one_test(&series, &cfg, &|| cancel.is_cancelled()))
        .map_err(AnalysisError::ZeroOne)?;
    Ok((result, series))
}

/// The closure tolerance of a settled cycle that [`zero_one_of_r_repeating`] repeats: y_k returns
/// to y_0 within 10× this, relative to 1 + |y_0|. The numerical stroboscopic map scatters by
/// about 1e-8 from one period to the next at the default rtol (its step pattern changes), so a
/// tighter closure would miss settled period-1 orbits or find them only as 16-cycles; r itself
/// is then repeated to within ~1e-7, far below what moves K.
pub const CYCLE_TOLERANCE: f64 = 1e-8;

/// [`zero_one_of_r`], shortened where the motion has settled: after the transient, when the
/// state stands on a stable period-k orbit (k ≤ 16, closing within 10·[`CYCLE_TOLERANCE`], the
/// largest Floquet multiplier below 0.999: the sweep's test for recording from one cycle), one
/// cycle of k periods is sampled every T/4 and repeated to the length L, r_{i} = r_{i mod 4k},
/// instead of integrating L/4 periods that would trace the same cycle again to within the
/// tolerance. The series then differs from the integrated one by at most about the closure
/// tolerance (times the orbit's stability), far below what moves K. Returns the result, the
/// series and k when the cycle was repeated (`None`: every sample integrated).
pub fn zero_one_of_r_repeating(
    sim: &mut Simulation,
    zo: &ZeroOneSettings,
    integrator: &IntegratorSettings,
    threads: usize,
    cancel: &CancelToken,
) -> Result<(ZeroOneResult, Vec<f64>, Option<usize>), AnalysisError> {
    sim.run_periods(zo.transient_periods, cancel)?;
    let cycle = crate::analysis::sweep::stable_cycle_within(
        sim,
        CYCLE_TOLERANCE,
        crate::simulate::SETTLE_MAX_PERIOD,
        integrator,
        cancel,
    )?;
    let (series, repeated) = match cycle {
        Some((cycle, _, _)) => {
            let k = cycle.len();
            let one = sample_r(
                sim,
                k * ZERO_ONE_SAMPLES_PER_PERIOD,
                ZERO_ONE_SAMPLES_PER_PERIOD,
                cancel,
            )?;
            let series = (0..zo.samples).map(|i| one[i % one.len()]).collect();
            (series, Some(k))
        }
        None => (
            sample_r(sim, zo.samples, ZERO_ONE_SAMPLES_PER_PERIOD, cancel)?,
            None,
        ),
    };
    let cfg = zo.config(threads);
    let result = regular_if_constant(zero_one_test(&series, &cfg, &|| cancel.is_cancelled()))
        .map_err(AnalysisError::ZeroOne)?;
    Ok((result, series, repeated))
}

/// Settings of the spectrum of r(t).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpectrumSettings {
    /// Samples per forcing period (the Nyquist frequency is half of it, in multiples of ω).
    pub samples_per_period: usize,
    /// Forcing periods sampled (the resolution is ω/periods).
    pub periods: usize,
    /// Window applied before the FFT.
    pub window: Window,
}

impl Default for SpectrumSettings {
    fn default() -> Self {
        SpectrumSettings {
            samples_per_period: 32,
            periods: 256,
            window: Window::Hann,
        }
    }
}

/// The amplitude spectrum of r(t) sampled through dense output at T/m, after `transient` periods.
pub fn spectrum_of_r(
    sim: &mut Simulation,
    transient: usize,
    settings: &SpectrumSettings,
    cancel: &CancelToken,
) -> Result<Spectrum, AnalysisError> {
    sim.run_periods(transient, cancel)?;
    let m = settings.samples_per_period.max(2);
    let r = sample_r(sim, settings.periods * m, m, cancel)?;
    amplitude_spectrum(&r, sim.period() / m as f64, settings.window)
        .map_err(AnalysisError::Spectrum)
}

/// The full spectrum of z = x + iy at the simulation's ω after `transient` periods: the
/// orbit sampled `settings.samples_per_period` times a period over `settings.periods` periods
/// ([`full_spectrum`](crate::analysis::full_spectrum::full_spectrum): forward whirl at positive
/// frequencies, backward at negative).
pub fn full_spectrum_of_z(
    sim: &mut Simulation,
    transient: usize,
    settings: &SpectrumSettings,
    cancel: &CancelToken,
) -> Result<crate::analysis::full_spectrum::FullSpectrum, AnalysisError> {
    sim.run_periods(transient, cancel)?;
    let m = settings.samples_per_period.max(2);
    let xy = sim.sample(settings.periods, m, cancel, |_, s| (s[0], s[1]))?;
    crate::analysis::full_spectrum::full_spectrum(&xy, sim.period() / m as f64, settings.window)
        .map_err(AnalysisError::Spectrum)
}

/// The largest Lyapunov exponent at `params` from `start`, renormalising every forcing period.
/// The integration tolerance is tightened to at most 1e-10 so that the integration error stays far
/// below the separation δ₀.
pub fn lyapunov_of_rotor(
    params: &Params,
    integrator: &IntegratorSettings,
    start: State,
    transient: usize,
    settings: &LyapunovSettings,
    cancel: &CancelToken,
    progress: impl FnMut(usize, usize),
) -> Result<LyapunovResult, SimError> {
    let tight = IntegratorSettings {
        rtol: integrator.rtol.min(1e-10),
        atol: integrator.atol.min(1e-10),
        ..*integrator
    };
    let mut a = Simulation::new(params, &tight, start);
    a.run_periods(transient, cancel)?;
    let mut b = a.clone();
    largest_lyapunov(&mut a, &mut b, settings, cancel, progress)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Rotor;

    #[test]
    fn spectrum_of_a_contact_free_orbit_peaks_at_the_forcing_frequency() {
        // Small gravity, no contact: the orbit is a circle of radius uω²/√((1−ω²)² + (2ζω)²)
        // around the static deflection (0, −g′), so r(t) is periodic with the forcing period.
        let p = Params {
            g: 0.2,
            omega: 3.0,
            ..Params::PAPER
        };
        let mut sim = Simulation::new(&p, &IntegratorSettings::default(), Rotor::initial_state());
        let settings = SpectrumSettings::default();
        let s = spectrum_of_r(&mut sim, 100, &settings, &CancelToken::new()).unwrap();
        let f_omega = p.omega / std::f64::consts::TAU;
        let peaks = s.peaks(3);
        println!("peaks {peaks:?}, broadband {:.2e}", s.broadband_fraction());
        assert!((peaks[0].freq / f_omega - 1.0).abs() < 0.5 / settings.periods as f64);
        // Harmonics only: every peak sits at a multiple of the forcing frequency.
        for pk in &peaks {
            let m = pk.freq / f_omega;
            assert!((m - m.round()).abs() < 0.01, "peak at {m} ω");
        }
        assert!(s.broadband_fraction() < 1e-3);
    }
}
