//! Benchmarks of this machine: throughput and speed ratios, measured and returned as plain
//! numbers ([`MachineBench`], [`atlas::AtlasBench`], the orbit solvers'
//! [`orbits::OrbitBench`]); the command line formats and prints them
//! (`rubscope bench`, `atlas --bench`, `continue --bench`). Never a timed test.

pub mod atlas;
pub mod basins;
pub mod orbits;

use std::hint::black_box;
use std::time::Instant;

use crate::analysis::k_sweep::KOmega;
use crate::analysis::run_analyses::{ZERO_ONE_SAMPLES_PER_PERIOD, sample_r};
use crate::analysis::sweep::{Direction, Recording, Sweep, SweepSettings, SweepSummary};
use crate::analysis::zero_one::{self, MsdWorkspace};
use crate::integrate::Method;
use crate::model::{Params, Rotor, System};
use crate::preset::Preset;
use crate::simulate::{CancelToken, IntegratorSettings, Simulation};
use orbits::OrbitBench;

pub use atlas::AtlasBench;

/// What `rubscope bench` measures besides the always-run parts.
#[derive(Clone, Copy, Debug, Default)]
pub struct BenchOptions {
    /// Smaller sizes (seconds instead of tens of seconds), for a smoke test.
    pub quick: bool,
    /// Also the paper's K–ω sweep (91 points).
    pub k_sweep: bool,
    /// Also the periodic orbits ([`crate::bench::orbits::bench_orbit`]).
    pub orbits: bool,
    /// Also the atlas ([`atlas::bench_atlas`] on one thread, then on all).
    pub atlas: bool,
    /// Also the basins ([`basins::bench_basins`]).
    pub basins: bool,
}

/// Why a benchmark did not finish.
#[derive(Clone, Debug, PartialEq)]
pub enum BenchError {
    /// A computation failed.
    Run(String),
    /// The orbit benchmark failed.
    Orbits(String),
    /// The benchmark's atlas is not a valid atlas with this preset.
    Atlas(String),
}

/// The optional K–ω timing: the paper's 91 points on the up branch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KSweepBench {
    /// Points of the K–ω curve.
    pub points: usize,
    /// Seconds of the continuation sweep that gives each point its start.
    pub continuation_s: f64,
    /// Seconds of the K computations.
    pub k_s: f64,
    /// Points whose series repeated a settled cycle.
    pub from_cycle_points: usize,
}

/// The numbers of `rubscope bench`.
#[derive(Clone, Debug)]
pub struct MachineBench {
    /// Threads of the 0-1 test and K–ω.
    pub threads: usize,
    pub quick: bool,
    /// Right-hand-side evaluations per second on a dependent chain.
    pub rhs_per_s: f64,
    /// Forcing periods per second per core over the every-period sweep.
    pub periods_per_s: f64,
    /// RHS evaluations per forcing period over that sweep.
    pub evals_per_period: f64,
    /// The bifurcation sweep's grid.
    pub sweep_settings: SweepSettings,
    /// Seconds of the up + down sweep recording every period, and its work.
    pub reference_s: f64,
    pub reference: SweepSummary,
    /// Seconds of the up + down speculative sweep (the default), and its work.
    pub sweep_s: f64,
    pub fast: SweepSummary,
    /// Forcing periods per second (one core) of fixed-step RK4 at 1600 steps a period, and of
    /// the default stepper, on the ω of `rk4_steps`.
    pub rk4_rate: f64,
    pub ours_rate: f64,
    pub rk4_steps: usize,
    /// Best seconds of one 0-1 test at ω = 5.5, and its K.
    pub zero_one_s: f64,
    pub zero_one_k: f64,
    /// Best seconds of M_c(n) for one c by FFT and directly.
    pub fft_s: f64,
    pub direct_s: f64,
    pub k_sweep: Option<KSweepBench>,
    pub orbits: Option<OrbitBench>,
    pub atlas: Option<AtlasBench>,
    pub basins: Option<basins::BasinBench>,
}

/// Best of `n` timings of `f`, in seconds.
fn best_of(n: usize, mut f: impl FnMut()) -> f64 {
    (0..n)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Right-hand-side evaluations per second on a dependent chain (as inside a stepper).
fn rhs_rate(evals: usize) -> f64 {
    let rotor = Rotor::new(&Params::PAPER);
    let mut y = [0.3, -0.98, 0.1, 0.2];
    let mut dy = [0.0; 4];
    let t0 = Instant::now();
    for i in 0..evals {
        rotor.rhs(i as f64 * 1e-7, &y, &mut dy);
        y[2] += 1e-12 * dy[2];
        y[0] += 1e-12 * dy[0];
    }
    black_box(&y);
    evals as f64 / t0.elapsed().as_secs_f64()
}

fn run_error(e: impl std::fmt::Display) -> BenchError {
    BenchError::Run(e.to_string())
}

/// The sweep timings: up and down at once recording every period, then speculatively.
struct SweepTimings {
    reference_s: f64,
    reference: SweepSummary,
    sweep_s: f64,
    fast: SweepSummary,
}

/// The bifurcation sweep that integrates every recorded period against the speculative one (the
/// default: one-cycle records checked by the next ω), both up and down at once.
fn sweep_timings(
    sweep: &Sweep,
    cancel: &CancelToken,
    step: &dyn Fn(&str),
) -> Result<SweepTimings, BenchError> {
    let time_both = |recording: Recording| -> Result<(f64, SweepSummary), BenchError> {
        step(&format!("bifurcation sweep up + down ({recording:?})"));
        let t0 = Instant::now();
        let outcome =
            sweep.run_concurrently_recording(&Direction::BOTH, recording, cancel, &|_, _| {});
        let seconds = t0.elapsed().as_secs_f64();
        let mut total = SweepSummary::default();
        for r in outcome {
            let s = r.map_err(run_error)?;
            total.steps += s.steps;
            total.periods += s.periods;
            total.rhs_evals += s.rhs_evals;
            total.from_cycle += s.from_cycle;
            total.undone += s.undone;
        }
        Ok((seconds, total))
    };
    let (reference_s, reference) = time_both(Recording::EveryPeriod)?;
    let (sweep_s, fast) = time_both(Recording::Speculative)?;
    Ok(SweepTimings {
        reference_s,
        reference,
        sweep_s,
        fast,
    })
}

/// Fixed-step RK4 at 1600 steps per period against the default stepper on a subset of the
/// sweep's grid: (RK4 periods/s, default periods/s, ω of the subset).
fn rk4_ratio(
    preset: &Preset,
    sweep: &Sweep,
    quick: bool,
    cancel: &CancelToken,
) -> Result<(f64, f64, usize), BenchError> {
    let settings = sweep.settings;
    let rk4_grid = SweepSettings {
        steps: if quick { 10 } else { 46 },
        transient_periods: settings.transient_periods.min(100),
        record_periods: settings.record_periods.min(50),
        ..settings
    };
    let rk4 = Sweep {
        params: preset.model,
        integrator: IntegratorSettings {
            method: Method::Rk4,
            steps_per_period: 1600,
            ..preset.integrator
        },
        settings: rk4_grid,
    };
    let ours = Sweep {
        settings: rk4_grid,
        ..sweep.clone()
    };
    let time_sweep = |s: &Sweep| -> Result<(f64, u64), BenchError> {
        let t = Instant::now();
        let r = s.run(Direction::Up, cancel, |_| {}).map_err(run_error)?;
        Ok((t.elapsed().as_secs_f64(), r.periods))
    };
    let (rk4_s, rk4_periods) = time_sweep(&rk4)?;
    let (ours_s, ours_periods) = time_sweep(&ours)?;
    let rk4_rate = rk4_periods as f64 / rk4_s;
    let ours_rate = ours_periods as f64 / ours_s;
    Ok((rk4_rate, ours_rate, rk4_grid.steps))
}

/// One 0-1 test at the paper's sizes on a chaotic series (ω = 5.5; simulation not timed), and
/// M_c(n) for one c by FFT and directly: (test s, K, FFT s, direct s).
fn zero_one_timings(
    preset: &Preset,
    threads: usize,
    cancel: &CancelToken,
) -> Result<(f64, f64, f64, f64), BenchError> {
    let zo = preset.zero_one;
    let mut sim = Simulation::new(
        &Params::PAPER.with_omega(5.5),
        &preset.integrator,
        Rotor::initial_state(),
    );
    sim.run_periods(300, cancel).map_err(run_error)?;
    let series =
        sample_r(&mut sim, zo.samples, ZERO_ONE_SAMPLES_PER_PERIOD, cancel).map_err(run_error)?;
    let cfg = zo.config(threads);
    let mut k = f64::NAN;
    let zero_one_s = best_of(3, || {
        if let Ok(r) = zero_one::zero_one_test(&series, &cfg, &|| false) {
            k = r.k;
        }
    });
    if !k.is_finite() {
        return Err(BenchError::Run(
            "bench: the 0-1 test failed on the ω = 5.5 series".into(),
        ));
    }
    let phi = zero_one::standardize(&series).map_err(run_error)?;
    let mut ws = MsdWorkspace::new(phi.len(), zo.n_cut).map_err(run_error)?;
    let mut mc = Vec::new();
    let fft_s = best_of(5, || {
        let _ = ws.compute(&phi, 0.7, &mut mc);
    });
    let direct_s = best_of(1, || {
        black_box(zero_one::mean_square_displacement_direct(
            &phi, 0.7, zo.n_cut,
        ));
    });
    Ok((zero_one_s, k, fft_s, direct_s))
}

/// The paper's K–ω sweep: 91 points on the up branch.
fn k_sweep_timing(
    preset: &Preset,
    sweep: &Sweep,
    threads: usize,
    cancel: &CancelToken,
) -> Result<KSweepBench, BenchError> {
    let grid = preset.sweep;
    let mut states = Vec::new();
    let t = Instant::now();
    sweep
        .run(Direction::Up, cancel, |s| states.push((s.omega, s.start)))
        .map_err(run_error)?;
    let continuation_s = t.elapsed().as_secs_f64();
    let stride = (grid.steps - 1).div_ceil(90).max(1);
    let points: Vec<_> = states.iter().step_by(stride).copied().collect();
    let job = KOmega {
        params: preset.model,
        integrator: preset.integrator,
        zero_one: preset.zero_one,
        lyapunov: None,
    };
    let t = Instant::now();
    let repeated = std::sync::atomic::AtomicUsize::new(0);
    job.run(&points, threads, cancel, &|p| {
        if p.from_cycle.is_some() {
            repeated.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
    })
    .map_err(run_error)?;
    let k_s = t.elapsed().as_secs_f64();
    Ok(KSweepBench {
        points: points.len(),
        continuation_s,
        k_s,
        from_cycle_points: repeated.into_inner(),
    })
}

/// The sweep `rubscope bench` times: the preset's, or with `quick` 46 ω and shorter
/// transients.
fn bench_sweep(preset: &Preset, quick: bool) -> Sweep {
    let settings = if quick {
        SweepSettings {
            steps: 46,
            transient_periods: 100,
            record_periods: 50,
            ..preset.sweep
        }
    } else {
        preset.sweep
    };
    Sweep {
        params: preset.model,
        integrator: preset.integrator,
        settings,
    }
}

/// `rubscope bench`: measure this machine with `preset`'s model and settings. `step` is told
/// what is being measured, before each part.
pub fn run(
    preset: &Preset,
    options: &BenchOptions,
    step: &dyn Fn(&str),
) -> Result<MachineBench, BenchError> {
    let threads = zero_one::default_threads();
    let cancel = CancelToken::new();

    step("RHS evaluations");
    let rhs_per_s = rhs_rate(if options.quick { 2_000_000 } else { 20_000_000 });

    // The paper's bifurcation sweep, up and down at once.
    let sweep = bench_sweep(preset, options.quick);
    let s = sweep_timings(&sweep, &cancel, step)?;
    let busy_s = s.reference_s * 2usize.min(threads) as f64;
    let periods_per_s = s.reference.periods as f64 / busy_s;
    let evals_per_period = s.reference.rhs_evals as f64 / s.reference.periods as f64;

    step("RK4 (1600 steps per period) on a subset of the sweep");
    let (rk4_rate, ours_rate, rk4_steps) = rk4_ratio(preset, &sweep, options.quick, &cancel)?;

    step("0-1 test");
    let (zero_one_s, zero_one_k, fft_s, direct_s) = zero_one_timings(preset, threads, &cancel)?;

    let k_sweep = if options.k_sweep {
        step("K–ω sweep (91 points)");
        Some(k_sweep_timing(preset, &sweep, threads, &cancel)?)
    } else {
        None
    };
    let orbits = if options.orbits {
        step("periodic orbits (the period-1 branch, the family)");
        // The single branch runs on one thread; the family on the global pool (all cores).
        Some(
            crate::bench::orbits::bench_orbit(&preset.model, &CancelToken::new())
                .map_err(|e| BenchError::Orbits(e.to_string()))?,
        )
    } else {
        None
    };
    let atlas = if options.atlas {
        step("atlas (91 × 21 cells, one thread then all)");
        let atlas = atlas::bench_atlas(preset).map_err(BenchError::Atlas)?;
        Some(atlas::timings(&atlas, threads).map_err(BenchError::Run)?)
    } else {
        None
    };
    let basins = if options.basins {
        step("basins (101 × 101 at ω = 3.35, one thread then all; fractions over 91 ω)");
        Some(basins::bench_basins(preset, threads, options.quick).map_err(BenchError::Run)?)
    } else {
        None
    };
    Ok(MachineBench {
        threads,
        quick: options.quick,
        rhs_per_s,
        periods_per_s,
        evals_per_period,
        sweep_settings: sweep.settings,
        reference_s: s.reference_s,
        reference: s.reference,
        sweep_s: s.sweep_s,
        fast: s.fast,
        rk4_rate,
        ours_rate,
        rk4_steps,
        zero_one_s,
        zero_one_k,
        fft_s,
        direct_s,
        k_sweep,
        orbits,
        atlas,
        basins,
    })
}
