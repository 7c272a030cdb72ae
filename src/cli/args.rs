//! The command line's clap definitions: the global flags, the preset arguments, the output
//! arguments, and every subcommand's flags (the atlas's, the figures' and `continue`'s live
//! beside their commands).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use rubscope::analysis::sweep::Direction;

use super::{analysis, atlas, continuation, figure};

/// Rub-impact dynamics of a Jeffcott rotor with a fractional-power contact force.
///
/// Without a subcommand, opens the terminal explorer on the chosen preset.
#[derive(Debug, Parser)]
#[command(name = "rubscope", version, about, long_about = None)]
pub struct Cli {
    #[command(flatten)]
    pub preset: PresetArgs,

    /// Progress lines on stderr every five seconds also when it is not a terminal (a log file,
    /// a pipe); on a terminal progress is always shown. For the commands that compute: sweep,
    /// orbit, zero-one, k-sweep, spectrum, lyapunov, bench, atlas and continue.
    #[arg(long, global = true)]
    pub progress: bool,

    /// Plot marker of the explorer and of render, for fonts without braille: braille, dot or
    /// block [default: braille].
    #[arg(long, global = true, value_enum)]
    pub marker: Option<MarkerArg>,

    /// The folder the explorer writes its exports (`e`) and figures (`E`) into; default the
    /// current folder.
    #[arg(long, value_name = "FOLDER")]
    pub export_dir: Option<std::path::PathBuf>,

    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MarkerArg {
    Braille,
    Dot,
    Block,
}
/// Which preset, and overrides of its keys. Accepted before and after the subcommand:
/// `rubscope --set mu=0.3 orbit --set u=0.2` applies both, in that order (see
/// [`PresetArgs::then`]).
#[derive(Debug, Clone, Default, Args)]
pub struct PresetArgs {
    /// A built-in preset (paper, omega-3.6, omega-4.5, omega-5.5), a user preset, or a TOML file
    /// [default: paper].
    #[arg(long, value_name = "NAME|PATH")]
    pub preset: Option<String>,

    /// Override a preset key: section.key=value, or the bare key where unique (mu=0.3).
    /// Repeatable; applied in order, those before the subcommand first.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

impl PresetArgs {
    /// These arguments (given before the subcommand) followed by `later` (given after it): the
    /// later `--preset` wins, and the `--set`s accumulate in order.
    pub fn then(&self, later: &PresetArgs) -> PresetArgs {
        PresetArgs {
            preset: later.preset.clone().or_else(|| self.preset.clone()),
            sets: self.sets.iter().chain(&later.sets).cloned().collect(),
        }
    }

    /// The preset's name or path.
    pub fn spec(&self) -> &str {
        self.preset.as_deref().unwrap_or("paper")
    }
}

/// Where and how data is written.
#[derive(Debug, Clone, Args)]
pub struct OutputArgs {
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    pub format: Format,

    /// Write to FILE instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Csv,
    Json,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DirectionArg {
    Up,
    Down,
    Both,
}

/// `up` or `down` for the flags that take one direction (`atlas --direction`: each row is one
/// continuation).
pub fn one_direction(text: &str) -> Result<DirectionArg, String> {
    match text {
        "up" => Ok(DirectionArg::Up),
        "down" => Ok(DirectionArg::Down),
        _ => {
            Err("--direction must be up or down for an atlas (each row is one continuation)".into())
        }
    }
}

impl DirectionArg {
    pub fn directions(self) -> &'static [Direction] {
        match self {
            DirectionArg::Up => &[Direction::Up],
            DirectionArg::Down => &[Direction::Down],
            DirectionArg::Both => &Direction::BOTH,
        }
    }
}

/// Where a single-ω run starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Branch {
    /// From the rotor at rest in the stator's centre.
    Rest,
    /// From the state the upward continuation sweep reaches at ω (the diagram's up branch).
    Up,
    /// From the state the downward continuation sweep reaches at ω.
    Down,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Bifurcation diagram by quasistatic continuation: CSV direction,omega,r,rdot,ending and the
    /// step's contact_fraction,impacts_per_period,max_penetration,regime,whirl.
    Sweep(SweepArgs),
    /// Full-spectrum cascade over speed (waterfall): CSV omega,freq_over_omega,amplitude.
    Cascade(CascadeArgs),
    /// One orbit after a transient: CSV t,x,y,r,rdot,theta (or only the stroboscopic points).
    Orbit(OrbitArgs),
    /// List the built-in and user presets, or print one as TOML.
    Presets(PresetsArgs),
    /// The Gottwald–Melbourne 0-1 test for chaos on r(t) (or on a series from a file).
    #[command(name = "zero-one")]
    ZeroOne(ZeroOneArgs),
    /// K of the 0-1 test against ω along a continuation branch (the paper's Fig. 5).
    #[command(name = "k-sweep")]
    KSweep(KSweepArgs),
    /// Amplitude spectrum of r(t): CSV freq,freq_over_omega,amplitude.
    Spectrum(SpectrumArgs),
    /// Largest Lyapunov exponent (two-trajectory method): CSV t,lambda (the running estimate after
    /// each interval; JSON adds omega, lambda and the settings).
    Lyapunov(LyapunovArgs),
    /// Measure this machine: RHS rate, periods per second, sweep and 0-1 test times.
    Bench(BenchArgs),
    /// Compute one panel and print it as text, exactly as the explorer draws it.
    Render(RenderArgs),
    /// Chaos atlas over two parameters (class, r range, λ, K per cell); resumable, shardable, Slurm.
    Atlas(atlas::AtlasArgs),
    /// Draw the explorer's data as a publication figure (SVG or PNG), or the paper's Figs. 2–5.
    Figure(figure::FigureArgs),
    /// Branches of periodic orbits with Floquet multipliers and located bifurcations.
    Continue(continuation::ContinueArgs),
    /// Every attractor at ω and its basin on a slice of the section (CSV x,y,attractor), or the
    /// basin fractions across ω (--omega A:B:N --samples M).
    Basins(super::basins::BasinsArgs),
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    /// bifurcation, phase, spectrum, full-spectrum, time (x, y, r, θ̇ over the last periods with
    /// the contact intervals), pq, orbit, floquet, k-omega, params, atlas, cascade or basins
    /// (the basins of attraction at the preset's ω or --omega).
    pub view: String,
    /// Width in terminal columns, in 20..=1000.
    #[arg(long, default_value_t = 100)]
    pub width: u16,
    /// Height in terminal rows, in 8..=500.
    #[arg(long, default_value_t = 30)]
    pub height: u16,
    /// Write to FILE instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// The branch the analysis and K–ω follow, as in the explorer (rest: the analysis from rest).
    #[arg(long, value_enum, default_value_t = Branch::Up)]
    pub branch: Branch,
    /// Rotation speed of the analysis views and the diagram's cursor (default: the preset's
    /// model.omega).
    #[arg(long, allow_hyphen_values = true)]
    pub omega: Option<f64>,
    /// What the atlas view's map shows of every cell (render atlas only; default class).
    #[arg(long, value_enum)]
    pub field: Option<atlas::FieldArg>,
}

/// Where a single-ω run starts and at which ω.
#[derive(Debug, Clone, Args)]
pub struct PointArgs {
    /// Rotation speed (default: the preset's model.omega).
    #[arg(long, allow_hyphen_values = true)]
    pub omega: Option<f64>,
    /// Where the run starts: on the up (the explorer's default) or down continuation branch at
    /// ω, or at rest. JSON output records it as "branch".
    #[arg(long, value_enum, default_value_t = Branch::Up)]
    pub branch: Branch,
}

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct ZeroOneArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    #[command(flatten)]
    pub point: PointArgs,
    /// Series length L (r sampled every T/4; default zero_one.samples; with --input, the file's).
    #[arg(long)]
    pub samples: Option<usize>,
    /// Largest lag n_cut of M_c(n) (default zero_one.n_cut; with --input, the file's length / 10,
    /// as Gottwald and Melbourne recommend).
    #[arg(long)]
    pub ncut: Option<usize>,
    /// Number of random c, in 1..=100000 (default zero_one.c_count).
    #[arg(long)]
    pub cs: Option<usize>,
    /// Seed of the random c, in 0..=9223372036854775807 (2^63 − 1; default zero_one.seed).
    #[arg(long, value_parser = clap::value_parser!(u64).range(0..=rubscope::analysis::zero_one::settings::MAX_SEED))]
    pub seed: Option<u64>,
    /// Range of c: paper (0, π) or gm2009 (π/5, 4π/5).
    #[arg(long, value_name = "paper|gm2009")]
    pub c_range: Option<String>,
    /// Test a series from a file instead (one number per line, or CSV).
    #[arg(long, value_name = "FILE")]
    pub input: Option<PathBuf>,
    /// Column of the --input file to use (1-based; default 1).
    #[arg(long)]
    pub column: Option<usize>,
    #[command(flatten)]
    pub out: OutputArgs,
}

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct KSweepArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    /// Lowest ω (default: the preset's sweep.from).
    #[arg(long, allow_hyphen_values = true)]
    pub from: Option<f64>,
    /// Highest ω (default: the preset's sweep.to).
    #[arg(long, allow_hyphen_values = true)]
    pub to: Option<f64>,
    /// Number of ω values (default: the explorer's K grid, 91 for the paper: Δω = 0.05).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Which continuation branch to follow (both: two curves, CSV with a direction column).
    #[arg(long, value_enum, default_value_t = DirectionArg::Up)]
    pub direction: DirectionArg,
    /// Also estimate the largest Lyapunov exponent at each ω (column lambda).
    #[arg(long)]
    pub lyapunov: bool,
    #[command(flatten)]
    pub out: OutputArgs,
}

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct SpectrumArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    #[command(flatten)]
    pub point: PointArgs,
    /// Forcing periods discarded first (default sweep.transient_periods).
    #[arg(long)]
    pub transient: Option<usize>,
    /// Forcing periods sampled (resolution ω/periods).
    #[arg(long, default_value_t = 256)]
    pub periods: usize,
    /// Samples per forcing period (Nyquist at half of it, in multiples of ω).
    #[arg(long, default_value_t = 32)]
    pub samples_per_period: usize,
    /// Window: hann or rect.
    #[arg(long, default_value = "hann")]
    pub window: String,
    /// The full spectrum of z = x + iy instead of the half spectrum of r: the forward and
    /// backward whirl amplitudes at each frequency (CSV freq,freq_over_omega,forward,backward).
    #[arg(long)]
    pub full: bool,
    #[command(flatten)]
    pub out: OutputArgs,
}

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct LyapunovArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    #[command(flatten)]
    pub point: PointArgs,
    /// Forcing periods discarded first (default sweep.transient_periods).
    #[arg(long)]
    pub transient: Option<usize>,
    // Renormalisation intervals averaged.
    #[arg(long, default_value_t = 2000, help = format!(
        "Renormalisation intervals (one forcing period each) averaged, in 1..={}",
        analysis::MAX_LYAPUNOV_INTERVALS
    ))]
    pub intervals: usize,
    // Initial separation δ₀.
    #[arg(long, default_value_t = 1e-7, allow_hyphen_values = true, help = analysis::separation_help())]
    pub separation: f64,
    #[command(flatten)]
    pub out: OutputArgs,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    /// Smaller sizes (seconds instead of tens of seconds), for a smoke test.
    #[arg(long)]
    pub quick: bool,
    /// Also time the paper's K–ω sweep (91 points; tens of seconds).
    #[arg(long)]
    pub k_sweep: bool,
    /// Also time the periodic orbits: the period-1 branch over ω ∈ [3.5, 4.6] (one core) and
    /// the whole family over [2, 6.5] (all cores; tens of seconds).
    #[arg(long)]
    pub orbits: bool,
    /// Also time the chaos atlas: the paper's ω 2:6.5:91 × μ 0:0.4:21 on one thread, then on
    /// all cores (cells per second per core and the speed-up; tens of seconds).
    #[arg(long)]
    pub atlas: bool,
    /// Also time the basins: a 101 × 101 map at ω = 3.35 on one thread, then on all cores, and
    /// the fractions over the paper's 91 ω with 200 samples each (tens of seconds).
    #[arg(long)]
    pub basins: bool,
    /// Output format: human-readable text or JSON.
    #[arg(long, value_enum, default_value_t = BenchFormat::Text)]
    pub format: BenchFormat,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BenchFormat {
    Text,
    Json,
}

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct SweepArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    /// Lowest ω (default: the preset's sweep.from).
    #[arg(long, allow_hyphen_values = true)]
    pub from: Option<f64>,
    /// Highest ω (default: the preset's sweep.to).
    #[arg(long, allow_hyphen_values = true)]
    pub to: Option<f64>,
    /// Number of ω values (default: the preset's sweep.steps).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Sweep up, down, or both at once (two threads; where they differ there is hysteresis).
    #[arg(long, value_enum, default_value_t = DirectionArg::Both)]
    pub direction: DirectionArg,
    #[command(flatten)]
    pub out: OutputArgs,
}

/// `rubscope cascade`: the sweep's grid flags (checked as `sweep` checks them) and the output.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct CascadeArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    /// Lowest ω (default: the preset's sweep.from).
    #[arg(long, allow_hyphen_values = true)]
    pub from: Option<f64>,
    /// Highest ω (default: the preset's sweep.to).
    #[arg(long, allow_hyphen_values = true)]
    pub to: Option<f64>,
    /// Number of ω values (default: the preset's sweep.steps).
    #[arg(long)]
    pub steps: Option<usize>,
    /// The continuation branch whose end states are analysed: up, down, or both (two sweeps at
    /// once; the CSV then leads with a direction column).
    #[arg(long, value_enum, default_value_t = DirectionArg::Up)]
    pub direction: DirectionArg,
    #[command(flatten)]
    pub out: OutputArgs,
}

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct OrbitArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    /// Rotation speed (default: the preset's model.omega).
    #[arg(long, allow_hyphen_values = true)]
    pub omega: Option<f64>,
    /// Forcing periods discarded first (default: the preset's sweep.transient_periods).
    #[arg(long)]
    pub transient: Option<usize>,
    /// Forcing periods written (default: 20, or sweep.record_periods with --poincare).
    #[arg(long)]
    pub periods: Option<usize>,
    /// Samples per forcing period (from dense output).
    #[arg(long, default_value_t = 100)]
    pub samples_per_period: usize,
    /// Only the stroboscopic points t = t₀ + kT.
    #[arg(long)]
    pub poincare: bool,
    /// Where the run starts: on the up (the explorer's default) or down continuation branch at
    /// ω, or at rest. JSON output records it as "branch".
    #[arg(long, value_enum, default_value_t = Branch::Up)]
    pub branch: Branch,
    /// Newton on P^k after the transient: period, state, Floquet multipliers, stability
    /// (text; --floquet=csv, --floquet=json or --format json for data).
    #[arg(long, value_name = "text|csv|json", num_args = 0..=1, require_equals = true, default_missing_value = "text")]
    pub floquet: Option<continuation::FloquetFormat>,
    /// With --floquet: the period k (default: the period the transient settles on).
    #[arg(long, requires = "floquet")]
    pub period: Option<usize>,
    #[command(flatten)]
    pub out: OutputArgs,
}

#[derive(Debug, Args)]
#[command(mut_arg("preset", |a| a.hide(true)), mut_arg("sets", |a| a.hide(true)))]
pub struct PresetsArgs {
    // Refused (hidden) for the list, which shows every preset; see `presets show`.
    #[command(flatten)]
    pub preset: PresetArgs,
    #[command(subcommand)]
    pub action: Option<PresetsAction>,
}

#[derive(Debug, Subcommand)]
pub enum PresetsAction {
    /// Print a preset as TOML (every key, defaults filled in, the --set overrides applied).
    Show {
        /// Preset name or path (default: --preset).
        name: Option<String>,
        #[command(flatten)]
        preset: PresetArgs,
    },
}
