//! `rubscope basins`: every attractor at ω and its basin on a slice of the stroboscopic section
//! (`--omega W`), or the basin fractions across ω by sampling (`--omega A:B:N --samples M`)
//! ([`rubscope::analysis::basins`], written by [`rubscope::io::basins`]).
//!
//! A map written to `-o FILE` is resumable, shardable (`--shard I/N`, `basins merge`) and runs
//! on Slurm (`--slurm N`): its rows are a grid file ([`file`]).

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use clap::{Args, Subcommand};
use rubscope::analysis::basins::fractions::{
    FractionProblem, FractionsAt, MAX_SAMPLES, sweep_states,
};
use rubscope::analysis::basins::{
    BasinMap, BasinProblem, BasinRow, BasinSettings, Slice, SliceAxis, assemble,
};
use rubscope::analysis::sweep::Sweep;
use rubscope::preset::Preset;
use rubscope::simulate::CancelToken;

use super::{CliResult, Format, Output, OutputArgs, PresetArgs, Progress, usage};

mod file;

/// The largest ω grid of a fractions run.
pub const MAX_FRACTION_OMEGAS: usize = 10_000;

#[derive(Debug, Args)]
#[command(
    allow_negative_numbers = true,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
pub struct BasinsArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    #[command(subcommand)]
    pub action: Option<BasinsAction>,
    /// The rotation speed: W for a basin map, or A:B:N for the basin fractions at N speeds from
    /// A to B (with --samples).
    #[arg(
        long,
        required = true,
        allow_hyphen_values = true,
        value_name = "W|A:B:N"
    )]
    pub omega: Option<String>,
    /// The slice's first axis, COORD=FROM:TO:COUNT (COORD: x, y, xdot, ydot).
    #[arg(long, allow_hyphen_values = true, default_value = "x=-1.3:1.3:101")]
    pub x: String,
    /// The slice's second axis.
    #[arg(long, allow_hyphen_values = true, default_value = "y=-1.3:1.3:101")]
    pub y: String,
    /// The other coordinates of every start, COORD=VALUE,… (default 0).
    #[arg(long, allow_hyphen_values = true, default_value = "xdot=0,ydot=0")]
    pub at: String,
    /// Starts per ω of a fractions run, drawn uniformly over the window of --x and --y.
    #[arg(long)]
    pub samples: Option<usize>,
    /// The seed of the samples.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Map only shard I of N (rows I, I+N, I+2N, …; 0 ≤ I < N) into -o FILE, the shard's rows
    /// file; make the map with `basins merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Print a Slurm submission script for this exact map: an array of N shard tasks and a
    /// merge job that runs when all have succeeded. -o names the map.
    #[arg(long, value_name = "N")]
    pub slurm: Option<usize>,
    /// With -o FILE, a map's rows are logged in FILE.rows (sidecar FILE.rows.meta.json) as they
    /// finish, so a rerun resumes; FILE is written when all are in.
    #[command(flatten)]
    pub out: OutputArgs,
}

#[derive(Debug, Subcommand)]
pub enum BasinsAction {
    /// Make the map from the rows files of its shards (`basins --shard I/N -o FILE`; every row
    /// exactly once).
    #[command(mut_arg("preset", |a| a.hide(true)), mut_arg("sets", |a| a.hide(true)))]
    Merge {
        /// The shards' rows files (each with its FILE.meta.json).
        #[arg(required_unless_present = "list")]
        files: Vec<std::path::PathBuf>,
        /// Also merge the rows files listed in FILE, one path a line (relative paths from
        /// FILE's folder).
        #[arg(long, value_name = "FILE")]
        list: Option<std::path::PathBuf>,
        /// csv (x,y,attractor) or json (with the attractors, entropy and integrity).
        #[arg(long, value_enum, default_value_t = Format::Csv)]
        format: Format,
        /// The map (written beside and renamed); its merged rows go to FILE.rows.
        #[arg(short, long, value_name = "FILE")]
        output: std::path::PathBuf,
        // Refused (hidden): the shards' sidecars record the preset.
        #[command(flatten)]
        preset: PresetArgs,
    },
}

/// What `--omega` asks for.
enum OmegaSpec {
    One(f64),
    Grid(f64, f64, usize),
}

fn parse_omega(spec: &str, preset: &Preset) -> CliResult<OmegaSpec> {
    let number = |s: &str| -> CliResult<f64> {
        let v = s
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| usage(format!("--omega: `{}` is not a finite number", s.trim())))?;
        preset
            .model
            .with_omega(v)
            .validate()
            .map_err(|e| usage(format!("--omega: {e}")))?;
        Ok(v)
    };
    let parts: Vec<&str> = spec.split(':').collect();
    match parts[..] {
        [w] => Ok(OmegaSpec::One(number(w)?)),
        [a, b, n] => {
            let (a, b) = (number(a)?, number(b)?);
            let n = n
                .trim()
                .parse::<usize>()
                .ok()
                .filter(|n| (2..=MAX_FRACTION_OMEGAS).contains(n))
                .ok_or_else(|| usage(format!("--omega A:B:N: N must be a whole number in 2..={MAX_FRACTION_OMEGAS} (got `{}`)", n.trim())))?;
            if a >= b {
                return Err(usage(format!(
                    "--omega A:B:N: A must be below B (got {a}:{b})"
                )));
            }
            Ok(OmegaSpec::Grid(a, b, n))
        }
        _ => Err(usage(format!(
            "--omega must be W or A:B:N, e.g. 3.35 or 2:6.5:91 (got `{spec}`)"
        ))),
    }
}

/// The slice of `--x --y --at`.
pub fn parse_slice(x: &str, y: &str, at: &str) -> CliResult<Slice> {
    let slice = Slice {
        x: SliceAxis::parse("--x", x).map_err(usage)?,
        y: SliceAxis::parse("--y", y).map_err(usage)?,
        at: Slice::parse_at(at).map_err(usage)?,
    };
    slice.validate().map_err(usage)?;
    Ok(slice)
}

pub(super) fn basins(args: &BasinsArgs, preset: &Preset) -> CliResult {
    if let Some(BasinsAction::Merge {
        files,
        list,
        format,
        output,
        ..
    }) = &args.action
    {
        return file::merge(files, list.as_deref(), *format, output);
    }
    let omega = args.omega.as_deref().unwrap_or_default();
    let slice = parse_slice(&args.x, &args.y, &args.at)?;
    if args.threads > super::atlas::MAX_THREADS {
        return Err(usage(format!(
            "--threads must be at most {}",
            super::atlas::MAX_THREADS
        )));
    }
    let omega = parse_omega(omega, preset)?;
    if matches!(omega, OmegaSpec::Grid(..)) && (args.shard.is_some() || args.slurm.is_some()) {
        return Err(usage(
            "--shard and --slurm are for a basin map (--omega W): the fractions across ω are one run",
        ));
    }
    match (omega, args.samples) {
        (OmegaSpec::One(w), None) => {
            let problem = BasinProblem {
                params: preset.model.with_omega(w),
                integrator: preset.integrator,
                settings: BasinSettings::default(),
                slice,
            };
            if let Some(n) = args.slurm {
                return file::slurm(args, &problem, preset, n);
            }
            if args.out.output.is_some() || args.shard.is_some() {
                return file::compute(args, &problem, preset);
            }
            let mut out = Output::open(&args.out)?;
            let map = compute_map(&problem, args.threads)?;
            match args.out.format {
                Format::Csv => out.write_str(&rubscope::io::basins::basins_csv(&map))?,
                Format::Json => out.write_json(&rubscope::io::basins::basins_json(
                    &map,
                    &rubscope::io::computed_preset(preset, &problem.params),
                ))?,
            }
            out.finish()
        }
        (OmegaSpec::One(_), Some(_)) => Err(usage(
            "--samples needs --omega A:B:N (the fractions across ω); at one ω the basin map counts every cell",
        )),
        (OmegaSpec::Grid(..), None) => Err(usage(
            "--omega A:B:N needs --samples M (the starts per ω), e.g. --samples 200",
        )),
        (OmegaSpec::Grid(a, b, n), Some(m)) => {
            if !(1..=MAX_SAMPLES).contains(&m) {
                return Err(usage(format!(
                    "--samples must be in 1..={MAX_SAMPLES} (got {m})"
                )));
            }
            let problem = fraction_problem(preset, slice, (a, b, n), m, args.seed);
            let mut out = Output::open(&args.out)?;
            let all = compute_fractions(&problem, preset, (a, b, n), args.threads)?;
            match args.out.format {
                Format::Csv => out.write_str(&rubscope::io::basins::fractions_csv(&all))?,
                Format::Json => out.write_json(&rubscope::io::basins::fractions_json(
                    &problem, &all, preset,
                ))?,
            }
            out.finish()
        }
    }
}

/// The whole map on `threads` threads, with progress.
pub(super) fn compute_map(problem: &BasinProblem, threads: usize) -> CliResult<BasinMap> {
    let cancel = CancelToken::new();
    let progress = Progress::new();
    progress.update(|| "basins: probing the slice".to_string());
    let seeds = problem.seeds(&cancel)?;
    let total = problem.slice.y.count;
    let rows: Mutex<Vec<BasinRow>> = Mutex::new(Vec::with_capacity(total));
    let done = AtomicUsize::new(0);
    let all: Vec<usize> = (0..total).collect();
    problem.run_rows(&all, &seeds, threads, &cancel, &|row| {
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Ok(mut r) = rows.lock() {
            r.push(row);
        }
        progress.update(|| format!("basins: row {n}/{total}"));
    })?;
    progress.update(|| "basins: describing the attractors".to_string());
    let rows = rows.into_inner().unwrap_or_default();
    let refs: Vec<&BasinRow> = rows.iter().collect();
    let map = assemble(problem, &refs, &cancel)?;
    progress.done();
    Ok(map)
}

/// The fractions of `preset` over the ω grid A:B:N (the sweep's grid formula), `samples` starts
/// per ω over `slice`'s window: for `basins` and `figure basin-fractions` alike.
pub(super) fn fraction_problem(
    preset: &Preset,
    slice: Slice,
    (a, b, n): (f64, f64, usize),
    samples: usize,
    seed: u64,
) -> FractionProblem {
    FractionProblem {
        params: preset.model,
        integrator: preset.integrator,
        settings: BasinSettings::default(),
        slice,
        omegas: (0..n)
            .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
            .collect(),
        samples,
        seed,
    }
}

/// The sweeps' states at each ω of the grid (up and down), then the fractions, with progress.
pub(super) fn compute_fractions(
    problem: &FractionProblem,
    preset: &Preset,
    (from, to, steps): (f64, f64, usize),
    threads: usize,
) -> CliResult<Vec<FractionsAt>> {
    let sweep = Sweep {
        params: preset.model,
        integrator: preset.integrator,
        settings: super::sweep::grid_settings((Some(from), Some(to), Some(steps)), preset)?,
    };
    let progress = Progress::new();
    let cancel = CancelToken::new();
    let swept = AtomicUsize::new(0);
    let states = sweep_states(&sweep, &cancel, &|| {
        let n = swept.fetch_add(1, Ordering::Relaxed) + 1;
        progress.update(|| format!("basins: the up and down sweeps, {n}/{}", 2 * steps));
    })?;
    let done = AtomicUsize::new(0);
    let total = problem.omegas.len();
    let all = problem.run(&|w| states[w].clone(), threads, &cancel, &|_| {
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        progress.update(|| format!("basins: ω {n}/{total}"));
    })?;
    progress.done();
    Ok(all)
}
