//! The command line: clap definitions and the headless subcommands (the data path for papers and
//! scripts). Data goes to stdout or `-o FILE`; progress goes to stderr, only when it is a terminal;
//! errors are one line on stderr with a non-zero exit code.

use std::fmt::Write as _;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use clap::{Args, Parser, Subcommand, ValueEnum};

mod analysis;
pub mod atlas;
mod bench;
pub mod continuation;
pub mod figure;

use rubscope::analysis::sweep::{Direction, Sweep, SweepStep};
use rubscope::model::SettingError;
use rubscope::model::{Polar, Rotor, State};
use rubscope::preset::{Preset, Source, list_presets};
use rubscope::simulate::{CancelToken, Simulation};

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

impl Cli {
    /// Colours (off under NO_COLOR, https://no-color.org) and the plot marker.
    pub fn theme(&self) -> crate::tui::app::Theme {
        use crate::tui::app::{PlotMarker, Theme};
        Theme {
            color: std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty()),
            marker: match self.marker.unwrap_or(MarkerArg::Braille) {
                MarkerArg::Braille => PlotMarker::Braille,
                MarkerArg::Dot => PlotMarker::Dot,
                MarkerArg::Block => PlotMarker::Block,
            },
        }
    }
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
    fn directions(self) -> &'static [Direction] {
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
    /// Bifurcation diagram by quasistatic continuation: CSV direction,omega,r,rdot,ending.
    Sweep(SweepArgs),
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
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    /// bifurcation, phase, spectrum, pq, orbit, floquet, k-omega, params or atlas.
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
    #[arg(long, value_parser = clap::value_parser!(u64).range(0..=rubscope::preset::MAX_SEED))]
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

/// A failure of a command: one line for stderr and an exit code.
#[derive(Debug)]
pub struct CliError {
    pub message: String,
    pub code: u8,
}

impl<E: std::error::Error> From<E> for CliError {
    fn from(e: E) -> Self {
        CliError {
            message: e.to_string(),
            code: 1,
        }
    }
}

pub type CliResult<T = ()> = Result<T, CliError>;

/// A usage error (exit 2): the command line asked for something it cannot have.
pub fn usage(message: impl Into<String>) -> CliError {
    CliError {
        message: message.into(),
        code: 2,
    }
}

pub fn fail<T>(message: impl Into<String>) -> CliResult<T> {
    Err(CliError {
        message: message.into(),
        code: 1,
    })
}

/// Load the preset and apply the overrides. A preset file is remembered as an input, which
/// `-o` then refuses to overwrite.
pub fn load_preset(args: &PresetArgs) -> CliResult<(Preset, Source)> {
    let (mut preset, source) = Preset::load(args.spec())?;
    if let Source::File(path) = &source {
        note_input(path);
    }
    preset.apply_overrides(&args.sets)?;
    Ok((preset, source))
}

/// Open the explorer on the chosen preset.
pub fn explore(cli: &Cli) -> CliResult {
    let (preset, _) = load_preset(&cli.preset)?;
    // The preset as named, before --set: what the explorer compares against ("modified from").
    let (loaded, _) = Preset::load(cli.preset.spec())?;
    crate::tui::run(preset, loaded, cli.theme(), cli.export_dir.clone())
        .map_err(|message| CliError { message, code: 2 })
}

fn render(args: &RenderArgs, cli: &Cli) -> CliResult {
    let panel: crate::tui::view::Panel = args.view.parse().map_err(|_| CliError {
        message: format!(
            "unknown view `{}` (expected bifurcation, phase, spectrum, pq, orbit, floquet, k-omega, params or atlas)",
            args.view
        ),
        code: 2,
    })?;
    if args.width < 20 || args.height < 8 || args.width > 1000 || args.height > 500 {
        return Err(CliError {
            message: "--width must be in 20..=1000 and --height in 8..=500".into(),
            code: 2,
        });
    }
    let (mut preset, _) = load_preset(&cli.preset.then(&args.preset))?;
    if let Some(w) = args.omega {
        preset.model.omega = w;
        preset
            .model
            .validate()
            .map_err(|e| setting_error(&e.into(), &[("model.omega", true)]))?;
    }
    let branch = match args.branch {
        Branch::Up => Some(Direction::Up),
        Branch::Down => Some(Direction::Down),
        Branch::Rest => None,
    };
    let out = Output::open(&OutputArgs {
        format: Format::Csv,
        output: args.output.clone(),
    })?;
    let text = crate::tui::render(panel, preset, cli.theme(), branch, args.width, args.height)
        .map_err(|message| CliError { message, code: 1 })?;
    let mut out = out;
    out.write_str(&text)?;
    out.write_str("\n")?;
    out.finish()
}

/// The subcommand's name as it is typed (`atlas show` for the atlas's map).
fn command_name(command: &Command) -> &'static str {
    match command {
        Command::Sweep(_) => "sweep",
        Command::Orbit(_) => "orbit",
        Command::Presets(_) => "presets",
        Command::ZeroOne(_) => "zero-one",
        Command::KSweep(_) => "k-sweep",
        Command::Spectrum(_) => "spectrum",
        Command::Lyapunov(_) => "lyapunov",
        Command::Bench(_) => "bench",
        Command::Render(_) => "render",
        Command::Atlas(a) => match a.action {
            None => "atlas",
            Some(atlas::AtlasAction::Show { .. }) => "atlas show",
            Some(atlas::AtlasAction::Merge { .. }) => "atlas merge",
        },
        Command::Figure(_) => "figure",
        Command::Continue(_) => "continue",
    }
}

/// Refuse the global flags where they would do nothing: `--marker` draws only in the explorer
/// and `render`, `--progress` shows only in the commands that report progress, `--export-dir`
/// is where the explorer's `e` and `E` write (a subcommand writes to its own `-o`).
fn check_global_flags(cli: &Cli) -> CliResult {
    let name = cli.command.as_ref().map_or("the explorer", command_name);
    if cli.export_dir.is_some() && cli.command.is_some() {
        return Err(usage(format!(
            "--export-dir is the folder of the explorer's exports (e) and figures (E): {name} \
             writes to -o FILE or stdout"
        )));
    }
    if cli.marker.is_some() && !matches!(cli.command, None | Some(Command::Render(_))) {
        return Err(usage(format!(
            "--marker sets the plot marker of the explorer and of render: {name} draws no terminal plot"
        )));
    }
    let reports_progress = !matches!(
        name,
        "the explorer" | "presets" | "render" | "figure" | "atlas show" | "atlas merge"
    );
    if cli.progress && !reports_progress {
        return Err(usage(format!(
            "--progress: {name} reports no progress (sweep, orbit, zero-one, k-sweep, spectrum, \
             lyapunov, bench, atlas and continue do)"
        )));
    }
    Ok(())
}

/// Run the command line: a headless subcommand, or the explorer.
pub fn run_cli(cli: &Cli) -> CliResult {
    check_global_flags(cli)?;
    set_progress_lines(cli.progress);
    match &cli.command {
        None => explore(cli),
        Some(Command::Render(a)) => render(a, cli),
        Some(command) => run(command, &cli.preset),
    }
}

/// Run a headless subcommand; `top` holds the preset arguments given before it.
pub fn run(command: &Command, top: &PresetArgs) -> CliResult {
    let load = |sub: &PresetArgs| load_preset(&top.then(sub)).map(|(p, _)| p);
    match command {
        Command::Render(_) => fail("render needs the whole command line"),
        Command::Sweep(a) => sweep(a, &load(&a.preset)?),
        Command::Orbit(a) => orbit(a, &load(&a.preset)?),
        Command::Presets(a) => presets(a, top),
        Command::ZeroOne(a) => analysis::zero_one(a, &load(&a.preset)?),
        Command::KSweep(a) => analysis::k_sweep(a, &load(&a.preset)?),
        Command::Spectrum(a) => analysis::spectrum(a, &load(&a.preset)?),
        Command::Lyapunov(a) => analysis::lyapunov(a, &load(&a.preset)?),
        Command::Bench(a) => bench::run(a, &load(&a.preset)?),
        Command::Continue(a) => continuation::run(a, &load(&a.preset)?),
        Command::Atlas(a) => {
            let (what, preset) = match &a.action {
                None => return atlas::run(a, &top.then(&a.preset)),
                Some(atlas::AtlasAction::Show { preset, .. }) => (
                    "atlas show reads FILE and the preset its sidecar FILE.meta.json records",
                    preset,
                ),
                Some(atlas::AtlasAction::Merge { preset, .. }) => (
                    "atlas merge takes the preset the shards' sidecars record",
                    preset,
                ),
            };
            check_unused_preset_args(top, &a.preset.then(preset), what, "")?;
            atlas::run(a, top)
        }
        Command::Figure(a) => figure::run(a, &top.then(&a.preset)),
    }
}

/// `--preset`/`--set` where no preset is computed with: given after the subcommand's name they
/// are refused (`what` says why, `hint`, empty or led by a space, what to do instead); given
/// before it, as a wrapper or an alias gives them to every command, they are checked (a mistyped
/// key is still an error) and not used.
fn check_unused_preset_args(
    top: &PresetArgs,
    after: &PresetArgs,
    what: &str,
    hint: &str,
) -> CliResult {
    if after.preset.is_some() || !after.sets.is_empty() {
        return Err(usage(format!(
            "{what}: --preset and --set do not apply{hint}"
        )));
    }
    if top.preset.is_some() || !top.sets.is_empty() {
        load_preset(top)?;
    }
    Ok(())
}

/// Files read by this run (preset files, `--input`): `-o` refuses to write over them.
static INPUT_FILES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Remember `path` as an input of this run.
pub fn note_input(path: &Path) {
    if let (Ok(p), Ok(mut v)) = (path.canonicalize(), INPUT_FILES.lock()) {
        v.push(p);
    }
}

/// Remove every temporary output file of this run (the targets stay untouched).
pub fn remove_temporary_files() {
    rubscope::io::remove_temporary_files();
}

/// On SIGTERM, SIGHUP or SIGINT during a subcommand: remove the temporary output files (an
/// existing target stays as it was) and exit with 128 + the signal's number, as the default
/// action would.
pub fn remove_temporary_files_on_signals() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGQUIT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGTERM, SIGHUP, SIGINT, SIGQUIT])
    else {
        return;
    };
    let _ = std::thread::Builder::new()
        .name("rubscope-signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                remove_temporary_files();
                std::process::exit(128 + signal);
            }
        });
}

/// The first paragraph of a clap error on one line, without the `error: ` prefix: "the following
/// required arguments were not provided: --input <FILE>".
pub fn one_line_clap_error(rendered: &str) -> String {
    let text: Vec<&str> = rendered
        .lines()
        .map(str::trim)
        .take_while(|l| !l.is_empty())
        .collect();
    let line = text.join(" ");
    let line = line.trim_start_matches("error: ").to_string();
    if line.is_empty() {
        "invalid arguments".into()
    } else {
        line
    }
}

/// Whether stdout was closed when rubscope started (`rubscope sweep >&-`). The Rust runtime
/// reopens a closed descriptor 0–2 on /dev/null, read-write, before `main`: so fd 1 on
/// /dev/null (the character device 1:3) open for reading and writing is taken for a closed
/// stdout (a shell's `>/dev/null` opens it write-only).
pub fn stdout_was_closed() -> bool {
    // SAFETY: fcntl and fstat on fd 1 only read its flags and status into `st`.
    unsafe {
        let flags = libc::fcntl(1, libc::F_GETFL);
        let mut st: libc::stat = std::mem::zeroed();
        flags >= 0
            && flags & libc::O_ACCMODE == libc::O_RDWR
            && libc::fstat(1, &mut st) == 0
            && st.st_mode & libc::S_IFMT == libc::S_IFCHR
            && st.st_rdev == libc::makedev(1, 3)
    }
}

/// Refuse to write data to a closed stdout ([`stdout_was_closed`]): it would vanish with exit 0.
pub fn check_stdout_open() -> CliResult {
    if stdout_was_closed() {
        return fail(
            "cannot write to stdout: it is closed (give -o FILE, or redirect it to a file)",
        );
    }
    Ok(())
}

/// The data sink: stdout or a file, buffered. A file is written by [`rubscope::io::Sink`]: beside
/// the target under a temporary name created exclusively and renamed into place by
/// [`Output::finish`], so an error or an interruption leaves an existing file as it was; a
/// target that is a character device or a FIFO (/dev/null, a pipe) is written directly, and a
/// folder, a socket or a block device is refused.
pub struct Output {
    sink: Destination,
    path: Option<PathBuf>,
    /// The reader closed the pipe.
    closed: bool,
}

/// Where an [`Output`] writes.
enum Destination {
    Stdout(std::io::BufWriter<std::io::Stdout>),
    File(rubscope::io::Sink),
}

impl Output {
    pub fn open(args: &OutputArgs) -> CliResult<Output> {
        let Some(path) = &args.output else {
            check_stdout_open()?;
            return Ok(Output {
                sink: Destination::Stdout(std::io::BufWriter::with_capacity(
                    1 << 16,
                    std::io::stdout(),
                )),
                path: None,
                closed: false,
            });
        };
        let cannot = |e: std::io::Error| CliError {
            message: format!("cannot create {}: {e}", path.display()),
            code: 1,
        };
        let target = rubscope::io::resolved(path).map_err(cannot)?;
        if INPUT_FILES.lock().is_ok_and(|v| v.contains(&target)) {
            return Err(CliError {
                message: format!(
                    "-o {} is also an input of this run: refusing to overwrite it",
                    path.display()
                ),
                code: 2,
            });
        }
        Ok(Output {
            sink: Destination::File(rubscope::io::Sink::open(path).map_err(cannot)?),
            path: Some(path.clone()),
            closed: false,
        })
    }

    fn error(&self, e: std::io::Error) -> CliError {
        let to = self
            .path
            .as_ref()
            .map_or("stdout".to_string(), |p| p.display().to_string());
        CliError {
            message: format!("cannot write to {to}: {e}"),
            code: 1,
        }
    }

    fn writer(&mut self) -> &mut dyn Write {
        match &mut self.sink {
            Destination::Stdout(w) => w,
            Destination::File(w) => w,
        }
    }

    /// Whether the reader has gone (`rubscope sweep | head`): the rest of the data is not
    /// wanted, which is not an error.
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    pub fn write_str(&mut self, s: &str) -> CliResult {
        if self.closed {
            return Ok(());
        }
        match self.writer().write_all(s.as_bytes()) {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                self.closed = true;
                Ok(())
            }
            r => r.map_err(|e| self.error(e)),
        }
    }

    pub fn write_json(&mut self, v: &serde_json::Value) -> CliResult {
        let text = serde_json::to_string(v).map_err(|e| CliError {
            message: format!("cannot encode JSON: {e}"),
            code: 1,
        })?;
        self.write_str(&text)?;
        self.write_str("\n")
    }

    /// Flush, and move a file into place (dropped unfinished, an error or a panic, the
    /// temporary file goes and the target stays as it was).
    pub fn finish(mut self) -> CliResult {
        match self.writer().flush() {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => return Ok(()),
            r => r.map_err(|e| self.error(e))?,
        }
        let path = self.path.take();
        match self.sink {
            Destination::Stdout(_) => Ok(()),
            Destination::File(f) => f.finish().map_err(|e| CliError {
                message: format!(
                    "cannot write to {}: {e}",
                    path.unwrap_or_default().display()
                ),
                code: 1,
            }),
        }
    }
}

/// Whether `--progress` asked for progress lines also when stderr is not a terminal.
static PROGRESS_LINES: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Set by `--progress`.
pub fn set_progress_lines(on: bool) {
    PROGRESS_LINES.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// How progress is shown on stderr.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ProgressStyle {
    /// Not at all (stderr is not a terminal and `--progress` was not given).
    Off,
    /// One line rewritten in place, up to 10 times a second (stderr is a terminal).
    Live,
    /// A plain line every [`PROGRESS_LINE_INTERVAL`] (`--progress`, stderr a file or a pipe).
    Lines,
}

/// Interval of the `--progress` lines when stderr is not a terminal.
pub const PROGRESS_LINE_INTERVAL: std::time::Duration = std::time::Duration::from_secs(5);

/// Progress on stderr: a live line on a terminal; with `--progress` elsewhere, the first update
/// and then a line every five seconds; otherwise nothing.
pub struct Progress {
    style: ProgressStyle,
    started: Instant,
    last: Mutex<Instant>,
}

impl Progress {
    pub fn new() -> Self {
        let style = if std::io::stderr().is_terminal() {
            ProgressStyle::Live
        } else if PROGRESS_LINES.load(std::sync::atomic::Ordering::Relaxed) {
            ProgressStyle::Lines
        } else {
            ProgressStyle::Off
        };
        let now = Instant::now();
        Progress {
            style,
            started: now,
            // In the past, so the first update shows at once.
            last: Mutex::new(now.checked_sub(PROGRESS_LINE_INTERVAL).unwrap_or(now)),
        }
    }

    /// Show `message` (rate-limited).
    pub fn update(&self, message: impl FnOnce() -> String) {
        let interval = match self.style {
            ProgressStyle::Off => return,
            ProgressStyle::Live => std::time::Duration::from_millis(100),
            ProgressStyle::Lines => PROGRESS_LINE_INTERVAL,
        };
        let Ok(mut last) = self.last.lock() else {
            return;
        };
        if last.elapsed() < interval {
            return;
        }
        *last = Instant::now();
        let text = printable(&message()).into_owned();
        let t = self.started.elapsed().as_secs_f64();
        let mut err = std::io::stderr().lock();
        let _ = match self.style {
            ProgressStyle::Live => write!(err, "\r\x1b[2K{text} ({t:.1} s)"),
            _ => writeln!(err, "rubscope: progress: {text} ({t:.0} s)"),
        };
        let _ = err.flush();
    }

    pub fn done(&self) {
        if self.style == ProgressStyle::Live {
            let _ = write!(std::io::stderr(), "\r\x1b[2K");
        }
    }
}

pub use rubscope::io::printable;

/// Write one line to stderr, made [`printable`]; a failure to write (stderr closed or full) is
/// ignored, never a panic.
pub fn say(line: &str) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "{}", printable(line));
}

impl Default for Progress {
    fn default() -> Self {
        Self::new()
    }
}

/// The flags that set preset keys: an error about a value that a flag gave names the flag.
pub const FLAGS: &[(&str, &str)] = &[
    ("model.omega", "--omega"),
    ("sweep.from", "--from"),
    ("sweep.to", "--to"),
    ("sweep.steps", "--steps"),
    ("zero_one.samples", "--samples"),
    ("zero_one.n_cut", "--ncut"),
    ("zero_one.c_count", "--cs"),
    ("zero_one.seed", "--seed"),
    ("zero_one.c_range", "--c-range"),
];

/// A setting error for the command line; `set_by_flag` says which keys (`section.key`) flags
/// set. If a flag gave the value at fault the message names the flag ([`FLAGS`]), else the key
/// as `--set` takes it. It is a usage error (exit 2) when any of the flags was given (the rule
/// may relate two settings, e.g. samples and n_cut), else the preset's (exit 1).
pub fn setting_error(e: &SettingError, set_by_flag: &[(&str, bool)]) -> CliError {
    let name = e.name();
    let flag = set_by_flag
        .iter()
        .any(|&(key, given)| given && key == name)
        .then(|| FLAGS.iter().find(|(key, _)| *key == name))
        .flatten();
    let any_flag = set_by_flag.iter().any(|&(_, given)| given);
    // A rule or the value shown may name another setting ("be below sweep.to", "exceed 2·n_cut
    // (got samples = 100, n_cut = 4000)"), in full or by its bare key: by its flag too, if one
    // set it.
    let mut e = e.clone();
    for (key, flag) in FLAGS {
        if set_by_flag.iter().any(|&(k, given)| given && k == *key) {
            let bare = key.split_once('.').map_or(*key, |(_, k)| k);
            for text in [&mut e.rule, &mut e.value] {
                *text = replace_word(&replace_word(text, key, flag), bare, flag);
            }
        }
    }
    CliError {
        message: match flag {
            Some((_, flag)) => e.message_for(flag),
            None => e.to_string(),
        },
        code: if any_flag { 2 } else { 1 },
    }
}

/// `text` with every whole-word `word` (not inside a longer name of letters, digits, `_`, `.`
/// or `-`) replaced by `by`.
pub fn replace_word(text: &str, word: &str, by: &str) -> String {
    let part_of_name = |c: char| c.is_alphanumeric() || matches!(c, '_' | '.' | '-');
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find(word) {
        let before = rest[..i].chars().next_back();
        let after = rest[i + word.len()..].chars().next();
        let whole =
            before.is_none_or(|c| !part_of_name(c)) && after.is_none_or(|c| !part_of_name(c));
        out.push_str(&rest[..i]);
        out.push_str(if whole { by } else { word });
        rest = &rest[i + word.len()..];
    }
    out.push_str(rest);
    out
}

/// The largest `--transient` (as `sweep.transient_periods`).
pub const MAX_TRANSIENT: usize = rubscope::analysis::sweep::MAX_TRANSIENT_PERIODS;

/// `--transient N`, or the preset's `sweep.transient_periods`, checked.
pub fn transient_periods(flag: Option<usize>, preset: &Preset) -> CliResult<usize> {
    match flag {
        Some(n) if n > MAX_TRANSIENT => Err(CliError {
            message: format!(
                "--transient must be at most {MAX_TRANSIENT} forcing periods (got {n}; at a typical 50 000 periods a second that is over half an hour)"
            ),
            code: 2,
        }),
        Some(n) => Ok(n),
        None => Ok(preset.sweep.transient_periods),
    }
}

fn sweep(args: &SweepArgs, preset: &Preset) -> CliResult {
    let mut settings = preset.sweep;
    settings.from = args.from.unwrap_or(settings.from);
    settings.to = args.to.unwrap_or(settings.to);
    settings.steps = args.steps.unwrap_or(settings.steps);
    settings.validate().map_err(|e| {
        setting_error(
            &e,
            &[
                ("sweep.from", args.from.is_some()),
                ("sweep.to", args.to.is_some()),
                ("sweep.steps", args.steps.is_some()),
            ],
        )
    })?;
    let sweep = Sweep {
        params: preset.model,
        integrator: preset.integrator,
        settings,
    };
    let directions = args.direction.directions();
    let mut out = Output::open(&args.out)?;
    let steps: Mutex<Vec<SweepStep>> = Mutex::new(Vec::new());
    let progress = Progress::new();
    let done = [
        std::sync::atomic::AtomicUsize::new(0),
        std::sync::atomic::AtomicUsize::new(0),
    ];
    let cancel = CancelToken::new();
    let endings = Mutex::new(std::collections::HashMap::new());
    let outcome = sweep.run_concurrently_detailed(directions, &cancel, &|step, ending| {
        if let Ok(mut e) = endings.lock() {
            e.insert((step.direction, step.index), ending);
        }
        let d = step.direction as usize;
        done[d].fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        if let Ok(mut s) = steps.lock() {
            s.push(step);
        }
        progress.update(|| {
            directions
                .iter()
                .map(|&d| {
                    format!(
                        "sweep {d}: {}/{}",
                        done[d as usize].load(std::sync::atomic::Ordering::Relaxed),
                        settings.steps
                    )
                })
                .collect::<Vec<_>>()
                .join(", ")
        });
    });
    progress.done();
    for r in outcome {
        r?;
    }
    let mut steps = steps.into_inner().unwrap_or_default();
    steps.sort_by_key(|s| (s.direction as u8, s.order));
    // Where the two branches reached different attractors.
    let mut differ = vec![None; settings.steps];
    let mut down_at: Vec<Option<&SweepStep>> = vec![None; settings.steps];
    for s in steps.iter().filter(|s| s.direction == Direction::Down) {
        down_at[s.index] = Some(s);
    }
    for up in steps.iter().filter(|s| s.direction == Direction::Up) {
        if let Some(down) = down_at[up.index] {
            differ[up.index] = rubscope::analysis::sweep::sections_differ(
                &up.section,
                up.periodicity,
                &down.section,
                down.periodicity,
            );
        }
    }
    let hysteresis = rubscope::analysis::sweep::hysteresis_ranges(&settings, &differ);
    if directions.len() == 2 && std::io::stderr().is_terminal() {
        let text: Vec<String> = hysteresis
            .iter()
            .map(|(a, b)| format!("{a:.3}–{b:.3}"))
            .collect();
        say(&format!(
            "rubscope: up and down branches differ at ω ∈ {}",
            if text.is_empty() {
                "(nowhere)".into()
            } else {
                text.join(", ")
            }
        ));
    }
    let endings = endings.into_inner().unwrap_or_default();
    match args.out.format {
        Format::Csv => {
            let mut buf = String::from(rubscope::io::sweep::SWEEP_CSV_HEADER);
            for s in &steps {
                rubscope::io::sweep::sweep_csv_rows(&mut buf, s, &endings);
                if buf.len() > 1 << 16 {
                    out.write_str(&buf)?;
                    buf.clear();
                }
            }
            out.write_str(&buf)?;
        }
        Format::Json => {
            out.write_json(&rubscope::io::sweep::sweep_json(
                preset,
                &settings,
                &steps,
                &endings,
                (directions.len() == 2).then_some(hysteresis.as_slice()),
            ))?;
        }
    }
    out.finish()
}

/// The state a single-ω run starts from: rest, or the continuation branch at ω.
pub fn start_state(
    preset: &Preset,
    omega: f64,
    branch: Branch,
    cancel: &CancelToken,
) -> CliResult<State> {
    let direction = match branch {
        Branch::Rest => return Ok(Rotor::initial_state()),
        Branch::Up => Direction::Up,
        Branch::Down => Direction::Down,
    };
    let sweep = Sweep {
        params: preset.model,
        integrator: preset.integrator,
        settings: preset.sweep,
    };
    let progress = Progress::new();
    let state = sweep.state_at(direction, omega, cancel, |done, total| {
        progress
            .update(|| format!("following the {direction} branch to ω = {omega}: {done}/{total}"))
    })?;
    progress.done();
    Ok(state)
}

/// At most this many samples from one run (CSV rows or JSON array entries).
pub const MAX_SAMPLES: usize = 100_000_000;

/// Run `n` forcing periods with progress on stderr (when it is a terminal).
pub fn run_transient(
    sim: &mut Simulation,
    n: usize,
    cancel: &CancelToken,
    progress: &Progress,
    what: &str,
) -> CliResult {
    for k in 0..n {
        sim.run_periods(1, cancel)?;
        progress.update(|| format!("{what}: {} of {n} periods", k + 1));
    }
    Ok(())
}

fn orbit(args: &OrbitArgs, preset: &Preset) -> CliResult {
    if let Some(format) = args.floquet {
        return continuation::floquet(args, format, preset);
    }
    let mut params = preset.model;
    if let Some(w) = args.omega {
        params.omega = w;
    }
    params
        .validate()
        .map_err(|e| setting_error(&e.into(), &[("model.omega", args.omega.is_some())]))?;
    if args.samples_per_period == 0 {
        return Err(CliError {
            message: "--samples-per-period must be at least 1".into(),
            code: 2,
        });
    }
    let transient = transient_periods(args.transient, preset)?;
    let periods = args.periods.unwrap_or(if args.poincare {
        preset.sweep.record_periods
    } else {
        20
    });
    let m = if args.poincare {
        1
    } else {
        args.samples_per_period
    };
    if periods.checked_mul(m).is_none_or(|n| n > MAX_SAMPLES) {
        return Err(CliError {
            message: format!("--periods × --samples-per-period must be at most {MAX_SAMPLES}"),
            code: 2,
        });
    }
    let mut out = Output::open(&args.out)?;
    let cancel = CancelToken::new();
    let progress = Progress::new();
    let start = start_state(preset, params.omega, args.branch, &cancel)?;
    let mut sim = Simulation::new(&params, &preset.integrator, start);
    run_transient(&mut sim, transient, &cancel, &progress, "transient")?;
    match args.out.format {
        Format::Csv => {
            // Streamed: rows are written as they are computed.
            let mut buf = String::from(rubscope::io::orbit::ORBIT_CSV_HEADER);
            for k in 0..periods {
                sim.run_period_cancellable(m, &cancel, |t, s| {
                    rubscope::io::orbit::orbit_csv_row(&mut buf, t, s);
                })?;
                if buf.len() > 1 << 16 {
                    out.write_str(&buf)?;
                    buf.clear();
                    if out.is_closed() {
                        break;
                    }
                }
                progress.update(|| format!("orbit: {} of {periods} periods", k + 1));
            }
            out.write_str(&buf)?;
        }
        Format::Json => {
            let rows = sim.sample(periods, m, &cancel, |t, s| (t, *s, Polar::from_state(s)))?;
            out.write_json(&rubscope::io::orbit::orbit_json(
                &analysis::computed_preset(preset, &params),
                analysis::branch_name(args.branch),
                params.omega,
                transient,
                &rows,
                m,
            ))?;
        }
    }
    progress.done();
    out.finish()
}

/// `rubscope presets`: the list, or one preset as TOML with the `--set` overrides applied (`top`:
/// the preset arguments before the subcommand).
fn presets(args: &PresetsArgs, top: &PresetArgs) -> CliResult {
    let given = top.then(&args.preset);
    let mut out = Output::open(&OutputArgs {
        format: Format::Csv,
        output: None,
    })?;
    match &args.action {
        Some(PresetsAction::Show { name, preset }) => {
            let given = given.then(preset);
            if name.is_some() && given.preset.is_some() {
                return Err(usage(
                    "presets show NAME names the preset: give NAME or --preset, not both",
                ));
            }
            let Some(spec) = name.clone().or(given.preset) else {
                return Err(usage(
                    "presets show needs NAME (a preset's name or a TOML file) or --preset",
                ));
            };
            let (p, _) = load_preset(&PresetArgs {
                preset: Some(spec),
                sets: given.sets,
            })?;
            out.write_str(&p.to_toml())?;
        }
        None => {
            check_unused_preset_args(
                top,
                &args.preset,
                "presets lists every preset",
                " (to print one with overrides: rubscope presets show NAME --set KEY=VALUE)",
            )?;
            let list = list_presets();
            let width = list
                .iter()
                .map(|e| printable(&e.name).chars().count())
                .max()
                .unwrap_or(0);
            let mut buf = String::new();
            for e in &list {
                let kind = match &e.source {
                    Source::Builtin => "built-in".to_string(),
                    Source::File(p) => p.display().to_string(),
                };
                let text = e
                    .error
                    .as_deref()
                    .map_or(e.description.clone(), |err| format!("INVALID: {err}"));
                let name = printable(&e.name);
                let pad = width.saturating_sub(name.chars().count());
                let _ = writeln!(
                    buf,
                    "{name}{:pad$}  {}  [{}]",
                    "",
                    printable(&text),
                    printable(&kind)
                );
            }
            if let Some(dir) = rubscope::preset::user_preset_dir() {
                let _ = writeln!(
                    buf,
                    "\nuser presets: {}",
                    printable(&dir.display().to_string())
                );
            }
            out.write_str(&buf)?;
        }
    }
    out.finish()
}
