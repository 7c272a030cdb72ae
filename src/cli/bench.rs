//! `rubscope bench`: the numbers [`rubscope::bench::run`] measures on this machine, printed as
//! text or JSON (never a timed test).

use serde_json::json;

use rubscope::bench::{AtlasBench, BenchError, BenchOptions, MachineBench};
use rubscope::preset::Preset;

use super::{BenchArgs, BenchFormat, CliError, CliResult, Output, OutputArgs, Progress};

/// The command line's error for a benchmark that did not finish (the atlas's grid refused is a
/// usage error, as `atlas` refuses it).
pub fn bench_error(e: BenchError) -> CliError {
    match e {
        BenchError::Run(message) => CliError { message, code: 1 },
        BenchError::Orbits(m) => CliError {
            message: format!("bench --orbits: {m}"),
            code: 1,
        },
        BenchError::Atlas(message) => CliError { message, code: 2 },
    }
}

pub fn run(args: &BenchArgs, preset: &Preset) -> CliResult {
    let progress = Progress::new();
    let options = BenchOptions {
        quick: args.quick,
        k_sweep: args.k_sweep,
        orbits: args.orbits,
        atlas: args.atlas,
        basins: args.basins,
    };
    let b = rubscope::bench::run(preset, &options, &|m| {
        progress.update(|| format!("bench: {m}"))
    })
    .map_err(bench_error)?;
    progress.done();
    let mut out = Output::open(&OutputArgs {
        format: super::Format::Csv,
        output: None,
    })?;
    match args.format {
        BenchFormat::Json => out.write_json(&bench_json(&b))?,
        BenchFormat::Text => out.write_str(&bench_text(&b, preset))?,
    }
    out.finish()
}

/// `rubscope bench --format json`: every number under its key.
fn bench_json(b: &MachineBench) -> serde_json::Value {
    let settings = &b.sweep_settings;
    let k_sweep_s = b.k_sweep;
    json!({
        "rhs_evals_per_s": b.rhs_per_s,
        "periods_per_s": b.periods_per_s,
        "rhs_evals_per_period": b.evals_per_period,
        "sweep_up_down_s": b.reference_s,
        "sweep_periods": b.reference.periods,
        "speculative_sweep_s": b.sweep_s,
        "speculative_sweep_periods": b.fast.periods,
        "speculative_sweep_from_cycle_steps": b.fast.from_cycle,
        "speculative_sweep_undone": b.fast.undone,
        "speculative_sweep_speedup": b.reference_s / b.sweep_s,
        "sweep_steps": settings.steps,
        "sweep_periods_per_step": settings.transient_periods + settings.record_periods,
        "rk4_1600_periods_per_s": b.rk4_rate,
        "speedup_vs_rk4": b.ours_rate / b.rk4_rate,
        "zero_one_s": b.zero_one_s,
        "zero_one_k": b.zero_one_k,
        "mc_fft_s": b.fft_s,
        "mc_direct_s": b.direct_s,
        "mc_fft_speedup": b.direct_s / b.fft_s,
        "k_sweep_points": k_sweep_s.map(|k| k.points),
        "k_sweep_continuation_s": k_sweep_s.map(|k| k.continuation_s),
        "k_sweep_s": k_sweep_s.map(|k| k.k_s),
        "k_sweep_from_cycle_points": k_sweep_s.map(|k| k.from_cycle_points),
        "threads": b.threads,
        "quick": b.quick,
        "orbits": b.orbits,
        "atlas": b.atlas,
        "basins": b.basins,
    })
}

/// `rubscope bench` as text: one line a measurement.
fn bench_text(b: &MachineBench, preset: &Preset) -> String {
    let (threads, settings, zo) = (b.threads, &b.sweep_settings, &preset.zero_one);
    let (rhs_per_s, periods_per_s, evals_per_period) =
        (b.rhs_per_s, b.periods_per_s, b.evals_per_period);
    let (reference_s, reference, sweep_s, fast) = (b.reference_s, &b.reference, b.sweep_s, &b.fast);
    let periods = fast.periods;
    let (ours_rate, rk4_rate) = (b.ours_rate, b.rk4_rate);
    let (zero_one_s, k, fft_s, direct_s) = (b.zero_one_s, b.zero_one_k, b.fft_s, b.direct_s);
    let mut t = String::new();
    let mut line = |s: String| {
        t.push_str(&s);
        t.push('\n');
    };
    line(format!(
        "rubscope bench ({threads} threads{})",
        if b.quick { ", quick sizes" } else { "" }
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
        b.rk4_steps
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
    if let Some(kb) = b.k_sweep {
        let (n, cont, ks, repeated) = (kb.points, kb.continuation_s, kb.k_s, kb.from_cycle_points);
        line(format!(
            "  K–ω sweep                  {:>10.1} s for {n} points, {repeated} from a repeated settled cycle (+ {cont:.1} s continuation sweep)",
            ks
        ));
    }
    if let Some(o) = &b.orbits {
        orbit_lines(o).into_iter().for_each(&mut line);
    }
    if let Some(a) = &b.atlas {
        atlas_lines(a)
            .into_iter()
            .for_each(|l| line(format!("  {l}")));
    }
    if let Some(bb) = &b.basins {
        basin_lines(bb).into_iter().for_each(&mut line);
    }
    t
}

/// The text lines of the basin timings.
fn basin_lines(b: &rubscope::bench::basins::BasinBench) -> Vec<String> {
    let side = (b.cells as f64).sqrt().round();
    vec![
        format!(
            "  basins {side}×{side} at ω = {}    {:>7.2} s on 1 thread ({:.2} s CPU): {:.0} cells/s/core ({:.0} per CPU second), {:.0} periods/cell, {} attractors",
            b.omega,
            b.one_thread_s,
            b.one_thread_cpu_s,
            b.cells_per_s_per_core,
            b.cells as f64 / b.one_thread_cpu_s,
            b.periods_per_cell,
            b.attractors
        ),
        format!(
            "  basins on {} threads          {:>7.2} s ({:.2} s CPU), speed-up {:.2}×",
            b.threads, b.threads_s, b.threads_cpu_s, b.speedup
        ),
        format!(
            "  basin fractions               {:>7.2} s for {} ω × {} samples with both sweeps ({:.2} s CPU); peak memory {:.0} MiB",
            b.fractions_s, b.fraction_omegas, b.fraction_samples, b.fractions_cpu_s, b.peak_rss_mib
        ),
    ]
}

/// The text lines of the orbit timings.
fn orbit_lines(o: &rubscope::bench::orbits::OrbitBench) -> Vec<String> {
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

/// The text lines `rubscope atlas --bench` and `rubscope bench --atlas` print.
pub fn atlas_lines(b: &AtlasBench) -> Vec<String> {
    let cells = b.cells as f64;
    vec![
        format!("atlas {} ({} cells)", b.grid, b.cells),
        format!(
            "  1 thread:  {:.2} s wall, {:.2} s CPU: {:.1} cells/s/core ({:.1} per CPU second)",
            b.one_thread_s,
            b.one_thread_cpu_s,
            b.cells_per_s_per_core,
            cells / b.one_thread_cpu_s
        ),
        format!(
            "  {} threads: {:.2} s wall, {:.2} s CPU: {:.1} cells/s, speed-up {:.2}× ({} cores seen)",
            b.threads,
            b.threads_s,
            b.threads_cpu_s,
            cells / b.threads_s,
            b.speedup,
            b.cores
        ),
    ]
}
