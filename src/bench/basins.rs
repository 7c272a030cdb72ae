//! The basin benchmark (`rubscope bench --basins`): a 101 × 101 basin map at ω = 3.35 (where the
//! sweeps differ) on one thread, then on all, and the basin fractions over the paper's 91 ω with
//! 200 samples each (sweeps included) on all threads. Cells per second per core, CPU seconds,
//! and the process's peak memory (getrusage's maximum resident set).

use std::sync::Mutex;
use std::time::Instant;

use super::atlas::cpu_seconds;
use crate::analysis::basins::fractions::{FractionProblem, sweep_states};
use crate::analysis::basins::{BasinProblem, BasinRow, BasinSettings, Slice, SliceAxis, assemble};
use crate::analysis::sweep::{Sweep, SweepSettings};
use crate::preset::Preset;
use crate::simulate::CancelToken;

/// The numbers of `rubscope bench --basins`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BasinBench {
    pub omega: f64,
    pub cells: usize,
    /// One thread: wall and CPU seconds, cells per second (the rate per core).
    pub one_thread_s: f64,
    pub one_thread_cpu_s: f64,
    pub cells_per_s_per_core: f64,
    /// Forcing periods integrated per cell (mean, from the rows' counts).
    pub periods_per_cell: f64,
    pub threads: usize,
    pub threads_s: f64,
    pub threads_cpu_s: f64,
    pub speedup: f64,
    /// The attractors the map found.
    pub attractors: usize,
    /// The fractions run: ω count, samples per ω, wall and CPU seconds (sweeps included).
    pub fraction_omegas: usize,
    pub fraction_samples: usize,
    pub fractions_s: f64,
    pub fractions_cpu_s: f64,
    /// Peak resident memory of the process so far, MiB.
    pub peak_rss_mib: f64,
}

/// The process's peak resident set, MiB.
fn peak_rss_mib() -> f64 {
    // SAFETY: getrusage only writes the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return f64::NAN;
    }
    u.ru_maxrss as f64 / 1024.0
}

/// Run the benchmark with `preset`'s model and integrator (`quick`: 41 × 41 and 20 samples).
pub fn bench_basins(preset: &Preset, threads: usize, quick: bool) -> Result<BasinBench, String> {
    let n = if quick { 41 } else { 101 };
    let axis = |a: SliceAxis| SliceAxis { count: n, ..a };
    let d = Slice::default();
    let problem = BasinProblem {
        params: preset.model.with_omega(3.35),
        integrator: preset.integrator,
        settings: BasinSettings::default(),
        slice: Slice {
            x: axis(d.x),
            y: axis(d.y),
            ..d
        },
    };
    let cancel = CancelToken::new();
    let map = |threads: usize| -> Result<(f64, f64, u64, usize), String> {
        let (t, cpu) = (Instant::now(), cpu_seconds());
        let seeds = problem.seeds(&cancel).map_err(|e| e.to_string())?;
        let rows = Mutex::new(Vec::<BasinRow>::new());
        let all: Vec<usize> = (0..n).collect();
        problem
            .run_rows(&all, &seeds, threads, &cancel, &|r| {
                if let Ok(mut v) = rows.lock() {
                    v.push(r);
                }
            })
            .map_err(|e| e.to_string())?;
        let rows = rows.into_inner().unwrap_or_default();
        let periods = rows.iter().map(|r| r.periods).sum();
        let refs: Vec<&BasinRow> = rows.iter().collect();
        let m = assemble(&problem, &refs, &cancel).map_err(|e| e.to_string())?;
        Ok((
            t.elapsed().as_secs_f64(),
            cpu_seconds() - cpu,
            periods,
            m.attractors.len(),
        ))
    };
    let (one, one_cpu, periods, attractors) = map(1)?;
    let (many, many_cpu, _, _) = map(threads)?;
    let cells = n * n;

    let steps = 91;
    let samples = if quick { 20 } else { 200 };
    let (t, cpu) = (Instant::now(), cpu_seconds());
    let settings = SweepSettings {
        from: 2.0,
        to: 6.5,
        steps,
        ..preset.sweep
    };
    let sweep = Sweep {
        params: preset.model,
        integrator: preset.integrator,
        settings,
    };
    let states = sweep_states(&sweep, &cancel, &|| {}).map_err(|e| e.to_string())?;
    let fp = FractionProblem {
        params: preset.model,
        integrator: preset.integrator,
        settings: BasinSettings::default(),
        slice: Slice::default(),
        omegas: (0..steps).map(|i| settings.omega_at(i)).collect(),
        samples,
        seed: 1,
    };
    fp.run(&|w| states[w].clone(), threads, &cancel, &|_| {})
        .map_err(|e| e.to_string())?;
    Ok(BasinBench {
        omega: 3.35,
        cells,
        one_thread_s: one,
        one_thread_cpu_s: one_cpu,
        cells_per_s_per_core: cells as f64 / one,
        periods_per_cell: periods as f64 / cells as f64,
        threads,
        threads_s: many,
        threads_cpu_s: many_cpu,
        speedup: one / many,
        attractors,
        fraction_omegas: steps,
        fraction_samples: samples,
        fractions_s: t.elapsed().as_secs_f64(),
        fractions_cpu_s: cpu_seconds() - cpu,
        peak_rss_mib: peak_rss_mib(),
    })
}
