//! `rubscope continue` (branches of periodic orbits and their bifurcations) and
//! `rubscope orbit --floquet` (one periodic orbit with its Floquet multipliers).

use clap::{Args, ValueEnum};
use rubscope::io::family::{family_csv, family_json, floquet_csv};
use rubscope::model::Params;
use rubscope::orbit::continuation::{run_family_seeded, sweep_attractors};
use rubscope::orbit::{
    ContinuationSettings, FixedPoint, MAX_ORBIT_PERIOD, OrbitError, OrbitSettings, Param,
    find_orbit,
};
use rubscope::preset::Preset;
use rubscope::simulate::CancelToken;

use super::{
    Branch, CliError, CliResult, Format, OrbitArgs, Output, OutputArgs, Progress, start_state,
    usage,
};

/// `rubscope continue`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct ContinueArgs {
    #[command(flatten)]
    pub preset: super::PresetArgs,
    /// Where the range starts and the first orbit is found (default for ω: the preset's sweep.from).
    #[arg(long, allow_hyphen_values = true)]
    pub from: Option<f64>,
    /// Where the range ends (default for ω: the preset's sweep.to).
    #[arg(long, allow_hyphen_values = true)]
    pub to: Option<f64>,
    /// The parameter continued in: omega, mu, gamma, u, zeta, omega_s or g.
    #[arg(long, default_value = "omega")]
    pub param: String,
    /// The period k of the first orbit (default: the period its transient settles on).
    #[arg(long)]
    pub period: Option<usize>,
    /// Where the first orbit's transient starts: at rest, or on the up/down sweep's branch at
    /// --from (the explorer starts on the up branch). `--start` is the old name.
    #[arg(long, alias = "start", value_enum, default_value_t = Branch::Rest)]
    pub branch: Branch,
    // Integration tolerance of the orbit solver.
    #[arg(long, default_value_t = OrbitSettings::default().rtol, help = format!(
        "Integration tolerance of the orbit solver (rtol = atol), in [{MIN_TOLERANCE:e}, \
         {MAX_TOLERANCE:e}]. The default is the explorer's and `orbit --floquet`'s; it is tighter \
         than the preset's integrator.rtol (for sweeps) because Newton on P^k stops at a residual \
         of 50 × this tolerance and the multipliers come from the same flow"
    ))]
    pub tolerance: f64,
    // Longest period followed through period-doubling cascades.
    #[arg(long, default_value_t = 16, help = format!(
        "Longest period followed through period-doubling cascades, in 1..={MAX_ORBIT_PERIOD}: a \
         branch whose doubling would exceed it, and that is unstable past it, ends there (with \
         --no-switch branches are followed whole). The explorer stops at 8, as a period-16 branch \
         is a few pixels wide on a terminal; data for a paper wants the cascade further"
    ))]
    pub max_period: usize,
    /// Do not switch onto period-doubled branches.
    #[arg(long)]
    pub no_switch: bool,
    /// Also continue the periodic attractors of a coarse up-and-down sweep of N points (0, or
    /// in 2..=10000; the explorer uses one per 0.1 in ω, 12 to 46).
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub seeds: usize,
    /// Also continue every periodic attractor of the preset's up and down sweeps (as `rubscope
    /// sweep --direction both` computes them, ω only): a seed at each ω whose section is
    /// periodic, continued both ways unless it lies on a branch already continued. Seeds the
    /// branch cap leaves out are listed (a warning, and `dropped` in the JSON).
    #[arg(long)]
    pub sweep_seeds: bool,
    /// Points per branch, in 1..=1000000.
    #[arg(long, default_value_t = 2000)]
    pub max_points: usize,
    // Branches in the family at most.
    #[arg(long, help = format!(
        "Branches in the family at most, in 1..={MAX_BRANCHES_LIMIT} (each seed takes two, one \
         per direction; default {DEFAULT_MAX_BRANCHES}, or {SWEEP_SEEDS_MAX_BRANCHES} with \
         --sweep-seeds)"
    ))]
    pub max_branches: Option<usize>,
    /// Time the orbit solvers instead (the period-1 branch over ω ∈ [3.5, 4.6] with its
    /// multipliers, and the whole family over [2, 6.5]) and print JSON seconds; the same as
    /// `rubscope bench --orbits`.
    #[arg(long)]
    pub bench: bool,
    #[command(flatten)]
    pub out: OutputArgs,
}

/// Output of `orbit --floquet`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FloquetFormat {
    Text,
    Csv,
    Json,
}

/// The family's branch cap unless `--max-branches` says otherwise (the explorer's too).
const DEFAULT_MAX_BRANCHES: usize = 24;
/// The branch cap with `--sweep-seeds` unless `--max-branches` says otherwise: room for every
/// attractor of the paper's sweeps (their complete family has 40 branches at --max-period 8).
const SWEEP_SEEDS_MAX_BRANCHES: usize = 200;
/// The range of `--tolerance`.
const MIN_TOLERANCE: f64 = 1e-13;
const MAX_TOLERANCE: f64 = 1e-4;
/// The largest `--max-branches` (each branch is bounded by `--max-points`).
const MAX_BRANCHES_LIMIT: usize = 1000;

/// The warning for a family that ended at its branch cap: `branches` continued of at most
/// `cap`. The family stops when a seed's two halves no longer fit, so `cap − 1` counts as
/// reached too; what was still waiting (branches switched at period doublings, seeds in the
/// coarse sweep's order, so mostly the far end of the range) was not continued.
fn branch_cap_warning(branches: usize, cap: usize) -> Option<String> {
    (branches + 1 >= cap).then(|| {
        format!(
            "rubscope: warning: the family stopped at its cap of {cap} branches ({branches} continued): \
             branches switched at doublings or seeded further along the range may be missing; raise --max-branches, or use \
             fewer --seeds or a shorter --from/--to"
        )
    })
}

/// The widest part of [min(from, to), max(from, to)] that none of the branches' parameter spans
/// `(lo, hi)` covers, if it is wider than 10⁻³ of the range (a step of the continuation).
fn uncovered(mut spans: Vec<(f64, f64)>, from: f64, to: f64) -> Option<(f64, f64)> {
    let (lo, hi) = (from.min(to), from.max(to));
    spans.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut widest = (lo, lo);
    let mut reached = lo;
    for (a, b) in spans.into_iter().chain([(hi, hi)]) {
        if a - reached > widest.1 - widest.0 {
            widest = (reached, a.min(hi));
        }
        reached = reached.max(b);
    }
    (widest.1 - widest.0 > 1e-3 * (hi - lo)).then_some(widest)
}

/// What `continue` without `--seeds` did not search: the part `gap` of [from, to] no branch
/// reached, and the flag that searches it (with the explorer's number of seeds for ω).
fn unsearched_note(param: Param, gap: (f64, f64), from: f64, to: f64) -> String {
    let seeds = match param {
        Param::Omega => rubscope::session::orbits::seed_steps(from, to).to_string(),
        _ => "N".into(),
    };
    format!(
        "rubscope: note: only the branches through the first orbit were continued, and none \
         reached {param} ∈ [{:.4}, {:.4}]: --seeds {seeds} also continues the periodic attractors \
         of a coarse up-and-down sweep{}",
        gap.0,
        gap.1,
        if param == Param::Omega {
            " (the explorer's family)"
        } else {
            ""
        }
    )
}

fn orbit_error(e: OrbitError) -> CliError {
    CliError {
        message: e.to_string(),
        code: match e {
            OrbitError::Input(_) => 2,
            _ => 1,
        },
    }
}

fn check_period_flag(period: Option<usize>) -> CliResult {
    match period {
        Some(k) if k == 0 || k > MAX_ORBIT_PERIOD => Err(usage(format!(
            "--period must be in 1..={MAX_ORBIT_PERIOD} (got {k})"
        ))),
        _ => Ok(()),
    }
}

/// Write `text` to the output opened by [`Output::open`] and move it into place. The output is
/// opened before the computation, so `-o` onto an input of the run, into a missing folder or onto
/// a folder fails at once, and a target that is not a regular file (/dev/null, a FIFO) is written
/// directly instead of being replaced by a rename.
fn write_output(mut out: Output, text: &str) -> CliResult {
    out.write_str(text)?;
    out.finish()
}

/// The continuation `continue`'s flags ask for (`--param` over `--from`/`--to`, the caps),
/// checked: every error is a usage error naming the flag.
fn continuation_settings(args: &ContinueArgs, preset: &Preset) -> CliResult<ContinuationSettings> {
    let param: Param = args
        .param
        .parse()
        .map_err(|e: String| usage(format!("--param: {e}")))?;
    check_period_flag(args.period)?;
    let (from, to) = match (args.from, args.to, param) {
        (Some(a), Some(b), _) => (a, b),
        (a, b, Param::Omega) => (a.unwrap_or(preset.sweep.from), b.unwrap_or(preset.sweep.to)),
        _ => {
            return Err(usage(format!(
                "--from and --to are required for --param {param}"
            )));
        }
    };
    if !(args.tolerance.is_finite() && (MIN_TOLERANCE..=MAX_TOLERANCE).contains(&args.tolerance)) {
        return Err(usage(format!(
            "--tolerance must be in [{MIN_TOLERANCE:e}, {MAX_TOLERANCE:e}] (got {:e})",
            args.tolerance
        )));
    }
    if args.max_period == 0 || args.max_period > MAX_ORBIT_PERIOD {
        return Err(usage(format!(
            "--max-period must be in 1..={MAX_ORBIT_PERIOD} (got {})",
            args.max_period
        )));
    }
    let max_branches = args.max_branches.unwrap_or(if args.sweep_seeds {
        SWEEP_SEEDS_MAX_BRANCHES
    } else {
        DEFAULT_MAX_BRANCHES
    });
    if max_branches == 0 || max_branches > MAX_BRANCHES_LIMIT {
        return Err(usage(format!(
            "--max-branches must be in 1..={MAX_BRANCHES_LIMIT} (got {max_branches})"
        )));
    }
    let cs = ContinuationSettings {
        param,
        from,
        to,
        max_points: args.max_points,
        max_period: args.max_period,
        switch_branches: !args.no_switch,
        seed_steps: args.seeds,
        max_branches,
        ..Default::default()
    };
    cs.validate(&preset.model).map_err(|e| {
        usage(
            e.to_string()
                .replace("max_points", "--max-points")
                .replace("seed_steps", "--seeds")
                .replace("the range", "--from/--to: the range"),
        )
    })?;
    Ok(cs)
}

/// Without `--seeds`: say which part of [from, to] no branch reached ([`unsearched_note`]).
fn note_unsearched(family: &rubscope::orbit::Family, param: Param, from: f64, to: f64) {
    let spans = family.branches.iter().filter_map(|b| {
        let params = b.points.iter().map(|p| p.param);
        Some((params.clone().reduce(f64::min)?, params.reduce(f64::max)?))
    });
    if let Some(gap) = uncovered(spans.collect(), from, to) {
        super::say(&unsearched_note(param, gap, from, to));
    }
}

/// `rubscope continue`.
pub fn run(args: &ContinueArgs, preset: &Preset) -> CliResult {
    if args.bench {
        let out = Output::open(&args.out)?;
        let mut text = bench(preset)?.to_string();
        text.push('\n');
        return write_output(out, &text);
    }
    let cs = continuation_settings(args, preset)?;
    let (param, from, to) = (cs.param, cs.from, cs.to);
    let base: Params = preset.model;
    let out = Output::open(&args.out)?;
    let os = OrbitSettings::with_tolerance(args.tolerance);
    let cancel = CancelToken::new();
    let omega = if param == Param::Omega {
        from
    } else {
        base.omega
    };
    let start = start_state(preset, omega, args.branch, &cancel)?;
    if !start.iter().all(|v| v.is_finite()) {
        return Err(usage("the start state is not finite"));
    }
    let attractors = attractor_seeds(args, preset, param, &cancel)?;
    let progress = Progress::new();
    let family = run_family_seeded(
        &base,
        &start,
        args.period,
        &cs,
        &os,
        &attractors,
        &cancel,
        &mut |p| {
            progress.update(|| {
                format!(
                    "continue: {} branches, {} points, {param} = {:.6}",
                    p.branches, p.points, p.param
                )
            })
        },
    )
    .map_err(orbit_error)?;
    progress.done();
    // One line: the cap, and the orbits it left out.
    let cap = branch_cap_warning(family.branches.len(), cs.max_branches);
    match (cap, dropped_warning(&family.dropped, param)) {
        (Some(w), Some(d)) => super::say(&format!("{w}; {d}")),
        (Some(w), None) => super::say(&w),
        (None, Some(d)) => super::say(&format!("rubscope: warning: {d}")),
        (None, None) => {}
    }
    if args.seeds == 0 && !args.sweep_seeds {
        note_unsearched(&family, param, from, to);
    }
    let text = match args.out.format {
        Format::Csv => family_csv(&family),
        Format::Json => {
            let v = family_json(&family, param, from, to, args.tolerance, preset);
            let mut s = serde_json::to_string(&v).map_err(|e| CliError {
                message: format!("cannot encode JSON: {e}"),
                code: 1,
            })?;
            s.push('\n');
            s
        }
    };
    write_output(out, &text)
}

/// With `--sweep-seeds`: the periodic attractors of the preset's up and down sweeps
/// ([`sweep_attractors`]); none without.
fn attractor_seeds(
    args: &ContinueArgs,
    preset: &Preset,
    param: Param,
    cancel: &CancelToken,
) -> CliResult<Vec<(f64, rubscope::model::State, usize)>> {
    if !args.sweep_seeds {
        return Ok(Vec::new());
    }
    if param != Param::Omega {
        return Err(usage(format!(
            "--sweep-seeds needs --param omega (the sweeps are in ω; got --param {param})"
        )));
    }
    let sweep = rubscope::analysis::sweep::Sweep {
        params: preset.model,
        integrator: preset.integrator,
        settings: preset.sweep,
    };
    let progress = Progress::new();
    progress.update(|| "continue: the up and down sweeps for --sweep-seeds".into());
    let seeds = sweep_attractors(&sweep, cancel).map_err(orbit_error)?;
    progress.done();
    Ok(seeds)
}

/// What the branch cap left out ([`rubscope::orbit::Family::dropped`]), for the end of the cap's
/// warning: how many orbits, and each one's period, parameter value, source and stability.
fn dropped_warning(
    dropped: &[rubscope::orbit::continuation::Dropped],
    param: Param,
) -> Option<String> {
    if dropped.is_empty() {
        return None;
    }
    let list: Vec<String> = dropped
        .iter()
        .map(|d| {
            format!(
                "period {} at {param} = {:.4} ({}{})",
                d.period,
                d.param,
                d.source,
                match d.stable {
                    Some(true) => ", stable",
                    Some(false) => ", unstable",
                    None => ", not converged",
                }
            )
        })
        .collect();
    Some(format!(
        "the cap left out {} orbit(s) that lie on no branch: {}",
        dropped.len(),
        list.join(", ")
    ))
}

/// `rubscope orbit --floquet`: the periodic orbit reached from the start (rest or a sweep branch)
/// after the transient, by Newton on P^k, with its multipliers and stability.
pub fn floquet(args: &OrbitArgs, format: FloquetFormat, preset: &Preset) -> CliResult {
    check_period_flag(args.period)?;
    let mut params = preset.model;
    if let Some(w) = args.omega {
        params.omega = w;
    }
    params.validate().map_err(|e| CliError {
        message: e.to_string().replace("model.omega", "--omega"),
        code: 2,
    })?;
    if format == FloquetFormat::Csv && args.out.format == Format::Json {
        return Err(usage(
            "--floquet=csv and --format json ask for two formats: give one (--floquet=json for JSON)",
        ));
    }
    // `--floquet --format json` selects JSON too.
    let format = if format == FloquetFormat::Text && args.out.format == Format::Json {
        FloquetFormat::Json
    } else {
        format
    };
    let transient = args.transient.unwrap_or(preset.sweep.transient_periods);
    let out = Output::open(&args.out)?;
    let cancel = CancelToken::new();
    let start = start_state(preset, params.omega, args.branch, &cancel)?;
    let os = OrbitSettings::default();
    let fp: FixedPoint =
        find_orbit(&params, &start, args.period, transient, &os, &cancel).map_err(orbit_error)?;
    let text = match format {
        FloquetFormat::Text => rubscope::io::family::floquet_text(params.omega, &fp),
        FloquetFormat::Csv => floquet_csv(
            params.omega,
            fp.period,
            fp.stable(),
            &fp.points,
            fp.mu_max(),
            &fp.multipliers,
        ),
        FloquetFormat::Json => {
            let v = rubscope::io::family::floquet_json(
                params.omega,
                &fp,
                super::analysis::branch_name(args.branch),
                &super::analysis::computed_preset(preset, &params),
            );
            let mut s = v.to_string();
            s.push('\n');
            s
        }
    };
    write_output(out, &text)
}

/// The orbit benchmark (`rubscope continue --bench`): seconds for the period-1
/// branch over ω ∈ [3.5, 4.6] and for the whole family over [2, 6.5].
pub fn bench(preset: &Preset) -> CliResult<serde_json::Value> {
    let r = rubscope::bench::orbits::bench_orbit(&preset.model, &CancelToken::new())
        .map_err(orbit_error)?;
    Ok(serde_json::to_value(r).unwrap_or(serde_json::Value::Null))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_uncovered_part_is_the_widest_gap_between_the_branches() {
        // `continue` with defaults: one branch from 2 ending at 2.989 of [2, 6.5].
        assert_eq!(uncovered(vec![(2.0, 2.989)], 2.0, 6.5), Some((2.989, 6.5)));
        // Two branches with a hole between them, and the range given downwards.
        assert_eq!(
            uncovered(vec![(4.0, 5.0), (2.0, 3.0), (5.5, 6.5)], 6.5, 2.0),
            Some((3.0, 4.0))
        );
        // A hole at the start; overlapping spans cover what they overlap.
        assert_eq!(
            uncovered(vec![(2.5, 4.0), (3.0, 6.5)], 2.0, 6.5),
            Some((2.0, 2.5))
        );
        // Covered (within 10⁻³ of the range), and no branch at all.
        assert_eq!(uncovered(vec![(4.5, 4.59995)], 4.5, 4.6), None);
        assert_eq!(uncovered(vec![], 4.5, 4.6), Some((4.5, 4.6)));
    }
}
