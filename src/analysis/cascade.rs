//! The full-spectrum cascade over speed (machinery diagnostics' waterfall): the full spectrum of
//! z = x + iy ([`full_spectrum`](crate::analysis::full_spectrum::full_spectrum)) at every ω of a
//! continuation sweep, each integrated from that ω's settled end state ([`SweepStep::end`]) for
//! [`CASCADE_SPECTRUM`]'s periods, the ω spread over a thread pool, cancellable.
//!
//! With P periods sampled m times each (N = P m, dt = T/m), bin k lies at f_k = k/(N dt) = k/(P T),
//! so f_k/f_ω = k/P on every row whatever ω: one signed grid serves the whole cascade,
//!
//! freq_over_omega = −K/P, …, −1/P, 1/P, …, K/P,  K = ⌈N/2⌉ − 1,
//!
//! the backward (counter-rotating, e^{−iΩt}) amplitudes at negative frequencies and the forward
//! ones at positive. The 0 bin (the orbit's centre, removed before the transform) is not a bin of
//! the grid; each row keeps the centre instead.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::analysis::full_spectrum::FullSpectrum;
use crate::analysis::parallel;
use crate::analysis::run_analyses::{AnalysisError, SpectrumSettings, full_spectrum_of_z};
use crate::analysis::spectrum::Window;
use crate::analysis::sweep::{Direction, SweepStep};
use crate::model::{Params, State};
use crate::simulate::{CancelToken, IntegratorSettings, Simulation};

/// The spectrum computed at each ω: 32 periods (resolution ω/32: ½× is bin 16, ⅓× falls within
/// a bin of bin 11) sampled 32 times a period (Nyquist at 16×), Hann window. A settled motion
/// needs no transient, so the cost is 32 periods an ω (about 5 ms on one core at the paper's
/// parameters).
pub const CASCADE_SPECTRUM: SpectrumSettings = SpectrumSettings {
    samples_per_period: 32,
    periods: 32,
    window: Window::Hann,
};

/// Most amplitudes a cascade holds (rows × bins), about 80 MB: 9 784 ω at
/// [`CASCADE_SPECTRUM`].
pub const MAX_CASCADE_CELLS: usize = 10_000_000;

/// Where one row of a cascade starts: the sweep's ω and its settled state there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CascadePoint {
    /// The sweep the state comes from.
    pub direction: Direction,
    /// Index of ω in the sweep's grid.
    pub index: usize,
    /// The rotation speed.
    pub omega: f64,
    /// The state the spectrum's integration starts from (at a forcing-period boundary).
    pub start: State,
}

impl From<&SweepStep> for CascadePoint {
    /// The step's ω from the state it ended in (after its transient and recorded periods).
    fn from(step: &SweepStep) -> Self {
        CascadePoint {
            direction: step.direction,
            index: step.index,
            omega: step.omega,
            start: step.end,
        }
    }
}

/// The full spectrum at one ω on the cascade's signed grid.
#[derive(Clone, Debug, PartialEq)]
pub struct CascadeRow {
    /// The sweep this row belongs to.
    pub direction: Direction,
    /// Index of ω in the sweep's grid.
    pub index: usize,
    /// The rotation speed.
    pub omega: f64,
    /// The orbit's centre (x̄, ȳ) (the 0 bin, not on the grid).
    pub centre: (f64, f64),
    /// Amplitude at each [`Cascade::freq_over_omega`]: backward first, then forward.
    pub amplitude: Vec<f64>,
}

/// A cascade: the shared frequency grid and one row per ω, in the order the points were given.
#[derive(Clone, Debug, PartialEq)]
pub struct Cascade {
    /// How each row's spectrum was taken.
    pub settings: SpectrumSettings,
    /// The signed frequency grid in multiples of ω, ascending (see the module's formula).
    pub freq_over_omega: Vec<f64>,
    /// One row per point.
    pub rows: Vec<CascadeRow>,
}

impl Cascade {
    /// The largest amplitude of any row (0 for an empty cascade).
    pub fn max_amplitude(&self) -> f64 {
        self.rows
            .iter()
            .flat_map(|r| r.amplitude.iter().copied())
            .fold(0.0, f64::max)
    }

    /// The rows of one sweep direction.
    pub fn rows_of(&self, direction: Direction) -> impl Iterator<Item = &CascadeRow> {
        self.rows.iter().filter(move |r| r.direction == direction)
    }
}

/// Number of bins on each side of the grid for `settings`: K = ⌈N/2⌉ − 1.
pub fn bins_per_side(settings: &SpectrumSettings) -> usize {
    let n = settings.periods * settings.samples_per_period.max(2);
    n.div_ceil(2).saturating_sub(1)
}

/// The signed grid −K/P … −1/P, 1/P … K/P for `settings`.
pub fn freq_over_omega_grid(settings: &SpectrumSettings) -> Vec<f64> {
    let k = bins_per_side(settings) as isize;
    let p = settings.periods as f64;
    (-k..=k).filter(|&i| i != 0).map(|i| i as f64 / p).collect()
}

/// One row from a full spectrum: the backward amplitudes reversed (−K/P first), then the forward.
fn row_of(point: &CascadePoint, s: &FullSpectrum) -> CascadeRow {
    let amplitude = s.backward.iter().rev().chain(&s.forward).copied().collect();
    CascadeRow {
        direction: point.direction,
        index: point.index,
        omega: point.omega,
        centre: s.centre,
        amplitude,
    }
}

/// The full spectrum of z at one point: `settings.periods` periods from its state, no transient.
pub fn cascade_row(
    params: &Params,
    integrator: &IntegratorSettings,
    point: &CascadePoint,
    settings: &SpectrumSettings,
    cancel: &CancelToken,
) -> Result<CascadeRow, AnalysisError> {
    let mut sim = Simulation::new(&params.with_omega(point.omega), integrator, point.start);
    let s = full_spectrum_of_z(&mut sim, 0, settings, cancel)?;
    Ok(row_of(point, &s))
}

/// The cascade of `points` on `threads` threads: each row by [`cascade_row`], in the order of
/// `points`; `progress(done, total)` is called (from the pool's threads) as each row finishes.
/// The first failure or a cancellation ends the whole cascade.
pub fn cascade(
    params: &Params,
    integrator: &IntegratorSettings,
    points: &[CascadePoint],
    settings: &SpectrumSettings,
    threads: usize,
    cancel: &CancelToken,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Cascade, AnalysisError> {
    let total = points.len();
    let done = AtomicUsize::new(0);
    let one = |p: &CascadePoint| {
        let row = cascade_row(params, integrator, p, settings, cancel);
        if row.is_ok() {
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
        }
        row
    };
    let rows: Result<Vec<CascadeRow>, AnalysisError> = match parallel::pool(threads) {
        Ok(pool) => pool.install(|| points.par_iter().map(one).collect()),
        // No threads to be had: the rows one after the other on this thread.
        Err(_) => points.iter().map(one).collect(),
    };
    Ok(Cascade {
        settings: *settings,
        freq_over_omega: freq_over_omega_grid(settings),
        rows: rows?,
    })
}

/// The cascade of a sweep's steps (each from its end state), in the steps' order.
pub fn cascade_of_sweep(
    params: &Params,
    integrator: &IntegratorSettings,
    steps: &[SweepStep],
    threads: usize,
    cancel: &CancelToken,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Cascade, AnalysisError> {
    let points: Vec<CascadePoint> = steps.iter().map(CascadePoint::from).collect();
    cascade(
        params,
        integrator,
        &points,
        &CASCADE_SPECTRUM,
        threads,
        cancel,
        progress,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::sweep::{Sweep, SweepSettings};
    use crate::simulate::SimError;

    /// The paper's rotor without a stator (ω_s = 0): linear, its unbalance orbit a forward circle.
    fn linear() -> Params {
        Params {
            omega_s: 0.0,
            ..Params::PAPER
        }
    }

    fn linear_sweep(steps: usize) -> Sweep {
        Sweep {
            params: linear(),
            integrator: IntegratorSettings::default(),
            settings: SweepSettings {
                from: 2.0,
                to: 5.0,
                steps,
                transient_periods: 60,
                record_periods: 4,
                ..SweepSettings::default()
            },
        }
    }

    fn swept(sweep: &Sweep, direction: Direction) -> Vec<SweepStep> {
        let mut steps = Vec::new();
        sweep
            .run(direction, &CancelToken::new(), |s| steps.push(s))
            .unwrap();
        steps
    }

    /// The cascade of `steps` on two threads, uncancelled.
    fn cascade_on_two_threads(sweep: &Sweep, steps: &[SweepStep]) -> Cascade {
        let (p, i) = (&sweep.params, &sweep.integrator);
        cascade_of_sweep(p, i, steps, 2, &CancelToken::new(), &|_, _| {}).unwrap()
    }

    #[test]
    fn the_grid_is_signed_multiples_of_one_over_the_periods_without_zero() {
        let s = CASCADE_SPECTRUM;
        let g = freq_over_omega_grid(&s);
        let k = bins_per_side(&s);
        assert_eq!(k, 32 * 32 / 2 - 1);
        assert_eq!(g.len(), 2 * k);
        assert_eq!(g[k - 1], -1.0 / 32.0);
        assert_eq!(g[k], 1.0 / 32.0);
        assert_eq!(g[0], -(k as f64) / 32.0);
        assert!(g.windows(2).all(|w| w[0] < w[1]));
        assert!(g.contains(&0.5) && g.contains(&1.0) && g.contains(&-1.0));
    }

    #[test]
    fn a_linear_rotor_shows_one_forward_line_at_1x_of_the_analytic_amplitude() {
        let sweep = linear_sweep(7);
        let steps = swept(&sweep, Direction::Up);
        let c = cascade_on_two_threads(&sweep, &steps);
        assert_eq!(c.rows.len(), 7);
        let g = &c.freq_over_omega;
        let at = |f: f64| g.iter().position(|&x| (x - f).abs() < 1e-12).unwrap();
        let (one, half) = (at(1.0), at(0.5));
        let p = linear();
        for row in &c.rows {
            let w = row.omega;
            // u ω² / |1 − ω² + 2iζω|, the steady unbalance response.
            let analytic = p.u * w * w / (1.0 - w * w).hypot(2.0 * p.zeta * w);
            let a = &row.amplitude;
            assert!(
                (a[one] - analytic).abs() < 1e-6 * analytic,
                "ω = {w}: {} vs {analytic}",
                a[one]
            );
            // Hann's exact leakage of a bin-centred tone: half the amplitude one bin either side,
            // nothing further out.
            for (j, &amp) in a.iter().enumerate() {
                let expected = match j as isize - one as isize {
                    0 => analytic,
                    -1 | 1 => analytic / 2.0,
                    _ => 0.0,
                };
                assert!(
                    (amp - expected).abs() < 1e-6 * analytic,
                    "ω = {w}, f/ω = {}: {amp} vs {expected}",
                    g[j]
                );
            }
            // No backward line, no ½×.
            assert!(a[..g.len() / 2].iter().all(|&b| b < 1e-6 * analytic));
            assert!(a[half] < 1e-6 * analytic);
            // Gravity only moves the centre: (0, −g′) for the linear rotor.
            assert!(row.centre.0.abs() < 1e-6 && (row.centre.1 + p.g).abs() < 1e-6);
        }
    }

    #[test]
    fn rows_keep_the_sweeps_order_and_grid_in_both_directions() {
        let sweep = linear_sweep(5);
        let mut steps = swept(&sweep, Direction::Up);
        steps.extend(swept(&sweep, Direction::Down));
        let c = cascade_on_two_threads(&sweep, &steps);
        let up: Vec<_> = c.rows_of(Direction::Up).collect();
        let down: Vec<_> = c.rows_of(Direction::Down).collect();
        let grid: Vec<f64> = (0..5).map(|i| 2.0 + 0.75 * i as f64).collect();
        for (i, r) in up.iter().enumerate() {
            assert_eq!((r.index, r.omega), (i, grid[i]));
        }
        for (k, r) in down.iter().enumerate() {
            assert_eq!((r.index, r.omega), (4 - k, grid[4 - k]));
        }
        // One attractor: both branches give the same spectrum at each ω.
        for u in &up {
            let d = down.iter().find(|d| d.index == u.index).unwrap();
            let diff = u
                .amplitude
                .iter()
                .zip(&d.amplitude)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(diff < 1e-6, "ω = {}: {diff}", u.omega);
        }
    }

    #[test]
    fn a_period_k_motion_has_lines_only_at_multiples_of_one_kth_and_shows_half_x() {
        // The paper's rotor over ω ∈ [4.4, 4.8] (the up branch doubles into period 2 near 4.56):
        // where the sweep's stroboscopic section is period k (an independent classification,
        // from the section alone) with k dividing 32, the orbit repeats every kT, so its spectrum
        // holds lines at multiples of 1/k × only; with Hann's leakage one bin either side.
        let sweep = Sweep {
            params: Params::PAPER,
            integrator: IntegratorSettings::default(),
            settings: SweepSettings {
                from: 4.4,
                to: 4.8,
                steps: 5,
                ..SweepSettings::default()
            },
        };
        let steps = swept(&sweep, Direction::Up);
        let c = cascade_on_two_threads(&sweep, &steps);
        let periods = c.settings.periods as isize;
        let mut seen = Vec::new();
        for (step, row) in steps.iter().zip(&c.rows) {
            let crate::analysis::poincare::Periodicity::Period(k) = step.periodicity else {
                continue;
            };
            if 32 % k != 0 {
                continue;
            }
            seen.push(k);
            let spacing = periods / k as isize;
            let max = row.amplitude.iter().copied().fold(0.0, f64::max);
            for (&f, &a) in c.freq_over_omega.iter().zip(&row.amplitude) {
                let bin = (f * periods as f64).round() as isize;
                let off = bin
                    .rem_euclid(spacing)
                    .min(spacing - bin.rem_euclid(spacing));
                if off > 1 {
                    assert!(a < 1e-5 * max, "ω = {}, period {k}: {a} at {f}×", row.omega);
                }
            }
            // Period 2: the ½× line stands out (forward or backward).
            if k == 2 {
                let at = |x: f64| c.freq_over_omega.iter().position(|&g| g == x).unwrap();
                let half = row.amplitude[at(0.5)].max(row.amplitude[at(-0.5)]);
                assert!(half > 1e-3 * max, "ω = {}: ½× {half} of {max}", row.omega);
            }
        }
        assert!(seen.contains(&1) && seen.contains(&2), "{seen:?}");
    }

    #[test]
    fn progress_counts_every_row_and_a_cancelled_cascade_says_so() {
        let sweep = linear_sweep(4);
        let steps = swept(&sweep, Direction::Up);
        let seen = AtomicUsize::new(0);
        let progress = |done: usize, total: usize| {
            assert_eq!(total, 4);
            seen.fetch_max(done, Ordering::Relaxed);
        };
        let run = |cancel: &CancelToken| {
            cascade_of_sweep(
                &sweep.params,
                &sweep.integrator,
                &steps,
                2,
                cancel,
                &progress,
            )
        };
        run(&CancelToken::new()).unwrap();
        assert_eq!(seen.load(Ordering::Relaxed), 4);
        let cancel = CancelToken::new();
        cancel.cancel();
        let e = run(&cancel).unwrap_err();
        assert!(e.is_cancelled());
        assert_eq!(e, AnalysisError::Simulation(SimError::Cancelled));
    }
}
