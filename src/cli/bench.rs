//! `rubscope bench`: throughput and speed ratios measured on this machine (never a timed test).

use std::hint::black_box;
use std::time::Instant;

use serde_json::json;

use rubscope::analysis::k_sweep::KOmega;
use rubscope::analysis::rotor::{ZERO_ONE_SAMPLES_PER_PERIOD, sample_r};
use rubscope::analysis::sweep::{Direction, Recording, Sweep, SweepSettings, SweepSummary};
use rubscope::analysis::zero_one::{self, MsdWorkspace};
use rubscope::integrate::Method;
use rubscope::model::{Params, Rotor, System};
use rubscope::preset::Preset;
use rubscope::simulate::{CancelToken, IntegratorSettings, Simulation};

use super::{BenchArgs, BenchFormat, CliResult, Output, OutputArgs, Progress, fail};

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

pub fn run(args: &BenchArgs, preset: &Preset) -> CliResult {
    let progress = Progress::new();
    let threads = zero_one::default_threads();
    let cancel = CancelToken::new();
    let say = |m: &str| progress.update(|| format!("bench: {m}"));

    say("RHS evaluations");
    let rhs_per_s = rhs_rate(if args.quick { 2_000_000 } else { 20_000_000 });

    // The paper's bifurcation sweep, up and down at once.
    let settings = if args.quick {
        SweepSettings {
            steps: 46,
            transient_periods: 100,
            record_periods: 50,
            ..preset.sweep
        }
    } else {
        preset.sweep
    };
    let sweep = Sweep {
        params: preset.model,
        integrator: preset.integrator,
        settings,
    };
    // The sweep that integrates every recorded period against the speculative one (the default:
    // one-cycle records checked by the next ω), both up and down at once.
    let time_both = |recording: Recording| -> CliResult<(f64, SweepSummary)> {
        say(&format!("bifurcation sweep up + down ({recording:?})"));
        let t0 = Instant::now();
        let outcome =
            sweep.run_concurrently_recording(&Direction::BOTH, recording, &cancel, &|_, _| {});
        let seconds = t0.elapsed().as_secs_f64();
        let mut total = SweepSummary::default();
        for r in outcome {
            let s = r?;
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
    let periods = fast.periods;
    let busy_s = reference_s * 2usize.min(threads) as f64;
    let periods_per_s = reference.periods as f64 / busy_s;
    let evals_per_period = reference.rhs_evals as f64 / reference.periods as f64;

    // Fixed-step RK4 at 1600 steps per period on a subset of the same grid, for the ratio.
    say("RK4 (1600 steps per period) on a subset of the sweep");
    let rk4_grid = SweepSettings {
        steps: if args.quick { 10 } else { 46 },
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
    let time_sweep = |s: &Sweep| -> CliResult<(f64, u64)> {
        let t = Instant::now();
        let r = s.run(Direction::Up, &cancel, |_| {})?;
        Ok((t.elapsed().as_secs_f64(), r.periods))
    };
    let (rk4_s, rk4_periods) = time_sweep(&rk4)?;
    let (ours_s, ours_periods) = time_sweep(&ours)?;
    let rk4_rate = rk4_periods as f64 / rk4_s;
    let ours_rate = ours_periods as f64 / ours_s;

    // One 0-1 test at the paper's sizes on a chaotic series (ω = 5.5; simulation not timed).
    say("0-1 test");
    let zo = preset.zero_one;
    let mut sim = Simulation::new(
        &Params::PAPER.with_omega(5.5),
        &preset.integrator,
        Rotor::initial_state(),
    );
    sim.run_periods(300, &cancel)?;
    let series = sample_r(&mut sim, zo.samples, ZERO_ONE_SAMPLES_PER_PERIOD, &cancel)?;
    let cfg = zo.config(threads);
    let mut k = f64::NAN;
    let zero_one_s = best_of(3, || {
        if let Ok(r) = zero_one::zero_one_test(&series, &cfg, &|| false) {
            k = r.k;
        }
    });
    if !k.is_finite() {
        return fail("bench: the 0-1 test failed on the ω = 5.5 series");
    }
    let phi = zero_one::standardize(&series).map_err(|e| super::CliError {
        message: e.to_string(),
        code: 1,
    })?;
    let mut ws = MsdWorkspace::new(phi.len(), zo.n_cut).map_err(|e| super::CliError {
        message: e.to_string(),
        code: 1,
    })?;
    let mut mc = Vec::new();
    let fft_s = best_of(5, || {
        let _ = ws.compute(&phi, 0.7, &mut mc);
    });
    let direct_s = best_of(1, || {
        black_box(zero_one::mean_square_displacement_direct(
            &phi, 0.7, zo.n_cut,
        ));
    });

    // Optionally the paper's K–ω sweep: 91 points on the up branch.
    let k_sweep_s = if args.k_sweep {
        say("K–ω sweep (91 points)");
        let grid = preset.sweep;
        let mut states = Vec::new();
        let t = Instant::now();
        sweep.run(Direction::Up, &cancel, |s| states.push((s.omega, s.start)))?;
        let continuation_s = t.elapsed().as_secs_f64();
        let stride = (grid.steps - 1).div_ceil(90).max(1);
        let points: Vec<_> = states.iter().step_by(stride).copied().collect();
        let job = KOmega {
            params: preset.model,
            integrator: preset.integrator,
            zero_one: zo,
            lyapunov: None,
        };
        let t = Instant::now();
        let repeated = std::sync::atomic::AtomicUsize::new(0);
        job.run(&points, threads, &cancel, &|p| {
            if p.from_cycle.is_some() {
                repeated.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
        })
        .map_err(|e| super::CliError {
            message: e.to_string(),
            code: 1,
        })?;
        let k_s = t.elapsed().as_secs_f64();
        Some((points.len(), continuation_s, k_s, repeated.into_inner()))
    } else {
        None
    };
    let orbits = if args.orbits {
        say("periodic orbits (the period-1 branch, the family)");
        Some(orbit_timings(preset)?)
    } else {
        None
    };
    let atlas = if args.atlas {
        say("atlas (91 × 21 cells, one thread then all)");
        let atlas = super::atlas::bench_atlas(preset)?;
        Some(super::atlas::timings(&atlas, threads)?)
    } else {
        None
    };
    progress.done();

    let mut out = Output::open(&OutputArgs {
        format: super::Format::Csv,
        output: None,
    })?;
    match args.format {
        BenchFormat::Json => out.write_json(&json!({
            "rhs_evals_per_s": rhs_per_s,
            "periods_per_s": periods_per_s,
            "rhs_evals_per_period": evals_per_period,
            "sweep_up_down_s": reference_s,
            "sweep_periods": reference.periods,
            "speculative_sweep_s": sweep_s,
            "speculative_sweep_periods": periods,
            "speculative_sweep_from_cycle_steps": fast.from_cycle,
            "speculative_sweep_undone": fast.undone,
            "speculative_sweep_speedup": reference_s / sweep_s,
            "sweep_steps": settings.steps,
            "sweep_periods_per_step": settings.transient_periods + settings.record_periods,
            "rk4_1600_periods_per_s": rk4_rate,
            "speedup_vs_rk4": ours_rate / rk4_rate,
            "zero_one_s": zero_one_s,
            "zero_one_k": k,
            "mc_fft_s": fft_s,
            "mc_direct_s": direct_s,
            "mc_fft_speedup": direct_s / fft_s,
            "k_sweep_points": k_sweep_s.map(|k| k.0),
            "k_sweep_continuation_s": k_sweep_s.map(|k| k.1),
            "k_sweep_s": k_sweep_s.map(|k| k.2),
            "k_sweep_from_cycle_points": k_sweep_s.map(|k| k.3),
            "threads": threads,
            "quick": args.quick,
            "orbits": orbits,
            "atlas": atlas,
        }))?,
        BenchFormat::Text => {
            let mut t = String::new();
            let mut line = |s: String| {
                t.push_str(&s);
                t.push('\n');
            };
            line(format!(
                "rubscope bench ({threads} threads{})",
                if args.quick { ", quick sizes" } else { "" }
            ));
            line(format!(
                "  right-hand side            {:>10.1} M evaluations/s ({:.1} ns each)",
                rhs_per_s / 1e6,
                1e9 / rhs_per_s
            ));
            line(format!(
                "  integration (rtol {:.0e})   {:>10.0} forcing periods/s per core over the sweep below, {:.0} RHS evaluations per period",
                preset.integrator.rtol, periods_per_s, evals_per_period
            ));
            line(format!(
                "  bifurcation sweep          {:>10.2} s for up + down ({} ω × up to {} + {} periods each way, {} integrated; every recorded period)",
                reference_s,
                settings.steps,
                settings.transient_periods,
                settings.record_periods,
                reference.periods
            ));
            line(format!(
                "  speculative sweep          {:>10.2} s ({:.2}× faster; {} periods integrated, {:.2}× fewer; {} ω recorded from the settled cycle, {} speculations undone; the default)",
                sweep_s,
                reference_s / sweep_s,
                periods,
                reference.periods as f64 / periods as f64,
                fast.from_cycle,
                fast.undone
            ));
            line(format!(
                "  vs fixed-step RK4 (1600/T) {:>10.1}× faster per period ({:.0} Dormand–Prince vs {:.0} RK4 periods/s, one core, {} ω of the sweep with shorter transients)",
                ours_rate / rk4_rate,
                ours_rate,
                rk4_rate,
                rk4_grid.steps
            ));
            line(format!(
                "  0-1 test                   {:>10.3} s (L = {}, n_cut = {}, {} c), K = {k:.3} at ω = 5.5",
                zero_one_s, zo.samples, zo.n_cut, zo.c_count
            ));
            line(format!(
                "  M_c(n), one c              {:>10.1}× faster by FFT ({:.2} ms vs {:.0} ms direct)",
                direct_s / fft_s,
                fft_s * 1e3,
                direct_s * 1e3
            ));
            if let Some((n, cont, ks, repeated)) = k_sweep_s {
                line(format!(
                    "  K–ω sweep                  {:>10.1} s for {n} points, {repeated} from a repeated settled cycle (+ {cont:.1} s continuation sweep)",
                    ks
                ));
            }
            if let Some(o) = &orbits {
                orbit_lines(o).into_iter().for_each(&mut line);
            }
            if let Some(a) = &atlas {
                a.lines().into_iter().for_each(|l| line(format!("  {l}")));
            }
            out.write_str(&t)?;
        }
    }
    out.finish()
}

/// The orbit timings (`--orbits`): the period-1 branch over ω ∈ [3.5, 4.6] on one thread and
/// the whole family over [2, 6.5] on all (the same run as `rubscope continue --bench`).
fn orbit_timings(preset: &Preset) -> CliResult<rubscope::orbit::continuation::OrbitBench> {
    let fail = |m: String| super::CliError {
        message: format!("bench --orbits: {m}"),
        code: 1,
    };
    // The single branch runs on one thread; the family on the global pool (all cores).
    rubscope::orbit::continuation::bench_orbit(&preset.model, &CancelToken::new())
        .map_err(|e| fail(e.to_string()))
}

/// The text lines of the orbit timings.
fn orbit_lines(o: &rubscope::orbit::continuation::OrbitBench) -> Vec<String> {
    let events = o
        .family_bifurcations
        .iter()
        .map(|(k, n)| format!("{n} {k}"))
        .collect::<Vec<_>>()
        .join(", ");
    vec![
        format!(
            "  period-1 branch            {:>10.3} s for ω ∈ [3.5, 4.6] with its multipliers ({} points, one core)",
            o.branch_seconds, o.branch_points
        ),
        format!(
            "  orbit family               {:>10.2} s for ω ∈ [2, 6.5] ({} branches, {} points, {:.0} points/s, {} threads; {events})",
            o.family_seconds,
            o.family_branches,
            o.family_points,
            o.family_points_per_s,
            o.family_threads
        ),
    ]
}
