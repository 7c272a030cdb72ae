//! `rubscope atlas`: the chaos atlas over two parameters, resumable, shardable, on Slurm.
//!
//! The file formats (the atlas file, its sidecar, resuming, rewriting in row order, merging)
//! are [`rubscope::io::atlas`]'s; here are the command's flags and its steps: [`run`] (compute
//! into a file), [`slurm`] (the submission script), [`merge`], [`show`] (the map as text) and
//! [`bench`] (cells per second). The run loop ([`rows`]), the shard parser, the merge's list file
//! and the Slurm script are shared with `rubscope basins -o` (a grid file too).

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};

use rubscope::analysis::atlas::{Atlas, AtlasField, AtlasGrid, Axis};
use rubscope::analysis::lyapunov::LyapunovSettings;
use rubscope::analysis::sweep::Direction;
use rubscope::io::atlas::{AtlasFormat, check_grid};
use rubscope::preset::Preset;

use super::{
    CliError, CliResult, DirectionArg, Format, Output, OutputArgs, PresetArgs, load_preset,
};

mod bench;
pub(crate) mod merge;
pub(crate) mod rows;
pub(crate) mod run;
mod show;
pub(crate) mod slurm;
#[cfg(test)]
mod tests;

/// `--field`: what an atlas map shows of every cell ([`AtlasField`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FieldArg {
    /// The class of the motion (periodic with its period, quasi-periodic, chaotic, …).
    Class,
    /// The rub regime: no contact, partial rub, full annular rub, resting contact.
    Regime,
    /// The whirl: forward, backward (flagged), mixed.
    Whirl,
    /// The fraction of the time in contact, in tenths.
    ContactFraction,
    /// The deepest penetration r − 1, by decade.
    Penetration,
}

impl FieldArg {
    /// The field it names.
    pub fn field(self) -> AtlasField {
        match self {
            FieldArg::Class => AtlasField::Class,
            FieldArg::Regime => AtlasField::Regime,
            FieldArg::Whirl => AtlasField::Whirl,
            FieldArg::ContactFraction => AtlasField::ContactFraction,
            FieldArg::Penetration => AtlasField::Penetration,
        }
    }
}

/// At most this many Slurm array tasks.
pub const MAX_SLURM_TASKS: usize = 10_000;

/// Forcing periods one core integrates per second, for the cost estimate: `rubscope bench`
/// measured 20 053 periods/s per core at rtol 1e-8 over the paper's sweep on the two-core
/// development machine (while it was loaded by other builds, so on the low side). Cells whose
/// transient settles early cost less than [`Atlas::periods_per_cell`] says (the paper's ω × μ
/// atlas ran at 95 cells per CPU second, 2.4 times the estimate's 40), cells with λ about the
/// same per period (at λ's tighter tolerance, 16 000 periods/s were measured): the estimate is
/// an upper bound, within a factor of about 2.5.
pub const PERIODS_PER_CORE_SECOND: f64 = 20_000.0;

/// Above this estimated wall time (seconds) the atlas says what it is about to cost.
pub const ANNOUNCE_ABOVE_S: f64 = 60.0;

/// What an atlas run is estimated to cost, at most.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostEstimate {
    pub cells: usize,
    /// Threads that work at once: the threads asked for, at most one per row.
    pub threads: usize,
    pub periods_per_cell: usize,
    /// cells · periods_per_cell / [`PERIODS_PER_CORE_SECOND`].
    pub cpu_s: f64,
    /// cpu_s / threads (rows are independent and shared out one at a time).
    pub wall_s: f64,
}

impl CostEstimate {
    /// `rows` rows of `columns` cells, `periods_per_cell` periods each, on `threads` threads.
    pub fn new(rows: usize, columns: usize, periods_per_cell: usize, threads: usize) -> Self {
        let cells = rows * columns;
        let threads = threads.min(rows).max(1);
        let cpu_s = cells as f64 * periods_per_cell as f64 / PERIODS_PER_CORE_SECOND;
        CostEstimate {
            cells,
            threads,
            periods_per_cell,
            cpu_s,
            wall_s: cpu_s / threads as f64,
        }
    }

    /// One line: "1000000 cells on 2 threads, up to 500 periods a cell: at most about 6.9 h CPU,
    /// 3.5 h wall (at 20000 periods/s per core)".
    pub fn line(&self) -> String {
        format!(
            "{} cells on {} thread{}, up to {} periods a cell: at most about {} CPU, {} wall \
             (at {} periods/s per core)",
            self.cells,
            self.threads,
            if self.threads == 1 { "" } else { "s" },
            self.periods_per_cell,
            duration(self.cpu_s),
            duration(self.wall_s),
            PERIODS_PER_CORE_SECOND
        )
    }
}

/// A duration in the unit that reads best: "45 s", "12 min", "3.5 h", "41 days".
pub fn duration(seconds: f64) -> String {
    if seconds < 90.0 {
        format!("{seconds:.0} s")
    } else if seconds < 90.0 * 60.0 {
        format!("{:.0} min", seconds / 60.0)
    } else if seconds < 48.0 * 3600.0 {
        format!("{:.1} h", seconds / 3600.0)
    } else {
        format!("{:.0} days", seconds / 86_400.0)
    }
}

/// The threads `--threads N` means (0: all cores).
pub(crate) fn thread_count(threads: usize) -> usize {
    if threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        threads
    }
}

#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, allow_negative_numbers = true)]
pub struct AtlasArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    #[command(subcommand)]
    pub action: Option<AtlasAction>,
    /// The x axis: a model parameter and its grid, continued along each row (usually omega).
    #[arg(long, value_name = "NAME=FROM:TO:COUNT")]
    pub x: Option<String>,
    /// The y axis: one row per value.
    #[arg(long, value_name = "NAME=FROM:TO:COUNT")]
    pub y: Option<String>,
    /// The direction of each row's continuation in x: up or down.
    #[arg(long, value_name = "up|down", default_value = "up", value_parser = crate::cli::one_direction)]
    pub direction: DirectionArg,
    /// Also estimate the largest Lyapunov exponent in every cell (column lambda; costly).
    #[arg(long)]
    pub lyapunov: bool,
    /// Forcing periods averaged for λ (with --lyapunov; fewer are faster and noisier).
    #[arg(long, default_value_t = 1000, value_name = "N")]
    pub lyapunov_intervals: usize,
    /// Also compute K of the 0-1 test in every cell (column k; costly).
    #[arg(long)]
    pub zero_one: bool,
    /// csv (columns x,y,class,period,r_min,r_max,lambda,k,contact_fraction,max_penetration,
    /// regime,whirl) or json (one JSON object per row).
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    pub format: Format,
    /// The atlas file (also the progress log: a rerun resumes it). Sidecar: FILE.meta.json.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Compute only shard I of N (rows I, I+N, I+2N, …; 0 ≤ I < N); merge with `atlas merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Print a Slurm submission script for this exact atlas: an array of N shard tasks and a
    /// merge job that runs when all have succeeded. -o names the merged result.
    #[arg(long, value_name = "N")]
    pub slurm: Option<usize>,
    /// Measure cells per second on one thread and the speed-up on all cores (default grid: the
    /// paper's ω 2:6.5:91 × μ 0:0.4:21); writes no file.
    #[arg(long)]
    pub bench: bool,
}

#[derive(Debug, Subcommand)]
pub enum AtlasAction {
    /// Merge the shard files of one atlas into one file (every row exactly once).
    #[command(mut_arg("preset", |a| a.hide(true)), mut_arg("sets", |a| a.hide(true)))]
    Merge {
        /// The shard files (each with its FILE.meta.json).
        #[arg(required_unless_present = "list")]
        files: Vec<PathBuf>,
        /// Also merge the shard files listed in FILE, one path a line (relative paths from
        /// FILE's folder): what the Slurm script's merge job reads, as thousands of long paths
        /// would not fit on one command line.
        #[arg(long, value_name = "FILE")]
        list: Option<PathBuf>,
        /// The merged atlas (written beside and renamed; sidecar FILE.meta.json).
        #[arg(short, long, value_name = "FILE")]
        output: PathBuf,
        // Refused (hidden): the shards' sidecars record the preset.
        #[command(flatten)]
        preset: PresetArgs,
    },
    /// Print an atlas file (finished or still running) as a map of letters, one per cell, of
    /// its classes or of one of its contact fields.
    #[command(mut_arg("preset", |a| a.hide(true)), mut_arg("sets", |a| a.hide(true)))]
    Show {
        /// The atlas file (with its FILE.meta.json).
        file: PathBuf,
        /// Width in terminal columns.
        #[arg(long, default_value_t = 100)]
        width: u16,
        /// Height in terminal rows.
        #[arg(long, default_value_t = 30)]
        height: u16,
        /// What the map shows of every cell.
        #[arg(long, value_enum, default_value_t = FieldArg::Class)]
        field: FieldArg,
        // Refused (hidden): the sidecar records the preset.
        #[command(flatten)]
        preset: PresetArgs,
    },
}

fn usage(message: impl Into<String>) -> CliError {
    CliError {
        message: message.into(),
        code: 2,
    }
}

fn io_error(what: &str, path: &Path, e: std::io::Error) -> CliError {
    CliError {
        message: format!("cannot {what} {}: {e}", path.display()),
        code: 1,
    }
}

/// An atlas file's error (exit code 1).
pub(crate) fn file_error(message: String) -> CliError {
    CliError { message, code: 1 }
}

/// Write `bytes` to the regular file `path` atomically ([`rubscope::io::write_regular`]).
fn write_atomically(path: &Path, bytes: &[u8]) -> CliResult {
    rubscope::io::atlas::write_atomically(path, bytes).map_err(file_error)
}

/// The atlas file's format as `--format` names it.
pub fn atlas_format(format: Format) -> AtlasFormat {
    match format {
        Format::Csv => AtlasFormat::Csv,
        Format::Json => AtlasFormat::Json,
    }
}

/// `I/N` with 0 ≤ I < N.
pub(crate) fn parse_shard(spec: &str) -> CliResult<(usize, usize)> {
    let bad = || usage(format!("--shard must be I/N with 0 ≤ I < N (got `{spec}`)"));
    let (i, n) = spec.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(usage(format!(
            "--shard {spec}: the index must be in 0..{n} (0 ≤ I < N)"
        )));
    }
    Ok((i, n))
}

/// The atlas the arguments describe.
fn build_atlas(args: &AtlasArgs, preset: &Preset, default_grid: bool) -> CliResult<Atlas> {
    let axis = |flag: &str, spec: &Option<String>, default: &str| match (spec, default_grid) {
        (Some(s), _) => Axis::parse(flag, s).map_err(usage),
        (None, true) => Axis::parse(flag, default).map_err(usage),
        (None, false) => Err(usage(format!(
            "atlas needs {flag} NAME=FROM:TO:COUNT (e.g. --x omega=2:6.5:181 --y mu=0:0.4:41)"
        ))),
    };
    let grid = AtlasGrid {
        x: axis("--x", &args.x, "omega=2:6.5:91")?,
        y: axis("--y", &args.y, "mu=0:0.4:21")?,
    };
    check_grid(&grid).map_err(usage)?;
    let direction = match args.direction {
        DirectionArg::Up => Direction::Up,
        DirectionArg::Down => Direction::Down,
        DirectionArg::Both => {
            return Err(usage(
                "--direction must be up or down for an atlas (each row is one continuation)",
            ));
        }
    };
    if !(1..=10_000_000).contains(&args.lyapunov_intervals) {
        return Err(usage(format!(
            "--lyapunov-intervals must be in 1..=10000000 (got {})",
            args.lyapunov_intervals
        )));
    }
    let lyapunov = args.lyapunov.then_some(LyapunovSettings {
        intervals: args.lyapunov_intervals,
        ..LyapunovSettings::default()
    });
    let atlas = Atlas::of_preset(preset, grid, direction, lyapunov, args.zero_one);
    atlas.validate().map_err(usage)?;
    Ok(atlas)
}

/// Most threads `--threads` may ask for: more than any node's cores, and few enough that a typo
/// (100000) cannot exhaust the machine's threads before the first row.
pub const MAX_THREADS: usize = 1024;

/// Run the `atlas` command.
pub fn run(args: &AtlasArgs, preset_args: &PresetArgs) -> CliResult {
    match &args.action {
        Some(AtlasAction::Merge {
            files,
            list,
            output,
            ..
        }) => {
            let mut files = files.clone();
            if let Some(list) = list {
                files.extend(merge::read_list(list)?);
            }
            return merge::merge(&files, output);
        }
        Some(AtlasAction::Show {
            file,
            width,
            height,
            field,
            ..
        }) => return show::show(file, *width, *height, field.field()),
        None => {}
    }
    if args.threads > MAX_THREADS {
        return Err(usage(format!(
            "--threads must be in 0..={MAX_THREADS} (0: all cores; got {})",
            args.threads
        )));
    }
    let (preset, _) = load_preset(preset_args)?;
    if args.bench {
        return bench::bench(args, &preset);
    }
    let atlas = build_atlas(args, &preset, false)?;
    if let Some(n) = args.slurm {
        return slurm::slurm_script(args, &atlas, &preset, n);
    }
    run::compute(args, &atlas, &preset)
}

/// Write `text` to stdout through the data commands' [`Output`]: a failing stdout
/// (`>/dev/full`) is a one-line error, a reader that has gone (`| head`) is not an error.
fn print(text: &str) -> CliResult {
    let mut out = Output::open(&OutputArgs {
        format: Format::Csv,
        output: None,
    })?;
    out.write_str(text)?;
    out.finish()
}
