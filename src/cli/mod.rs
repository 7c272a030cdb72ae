//! The command line: clap definitions and the headless subcommands (the data path for papers and
//! scripts). Data goes to stdout or `-o FILE`; progress goes to stderr, only when it is a terminal;
//! errors are one line on stderr with a non-zero exit code.

use std::fmt::Write as _;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use clap::{Args, Parser, Subcommand, ValueEnum};

mod analysis;
mod atlas;
mod bench;
pub mod continuation;
use serde_json::json;

use rubscope::analysis::poincare::PoincareSection;
use rubscope::analysis::sweep::{Direction, Sweep, SweepStep};
use rubscope::model::{Polar, Rotor, State};
use rubscope::preset::{Preset, Source, list_presets};
use rubscope::simulate::{CancelToken, SimError, Simulation};

/// Rub-impact dynamics of a Jeffcott rotor with a fractional-power contact force.
///
/// Without a subcommand, opens the terminal explorer on the chosen preset.
#[derive(Debug, Parser)]
#[command(name = "rubscope", version, about, long_about = None)]
pub struct Cli {
    #[command(flatten)]
    pub preset: PresetArgs,

    /// Plot marker, for fonts without braille: braille, dot or block.
    #[arg(long, global = true, value_enum, default_value_t = MarkerArg::Braille)]
    pub marker: MarkerArg,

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
            marker: match self.marker {
                MarkerArg::Braille => PlotMarker::Braille,
                MarkerArg::Dot => PlotMarker::Dot,
                MarkerArg::Block => PlotMarker::Block,
            },
        }
    }
}

/// Which preset, and overrides of its keys.
#[derive(Debug, Clone, Args)]
pub struct PresetArgs {
    /// A built-in preset (paper, omega-3.6, omega-4.5, omega-5.5), a user preset, or a TOML file.
    #[arg(long, global = true, default_value = "paper", value_name = "NAME|PATH")]
    pub preset: String,

    /// Override a preset key: section.key=value, or the bare key where unique (mu=0.3).
    #[arg(long = "set", global = true, value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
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
    /// Bifurcation diagram by quasistatic continuation: CSV direction,omega,r,rdot.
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
    /// Largest Lyapunov exponent (two-trajectory method): JSON omega, lambda, history.
    Lyapunov(LyapunovArgs),
    /// Measure this machine: RHS rate, periods per second, sweep and 0-1 test times.
    Bench(BenchArgs),
    /// Compute one panel and print it as text, exactly as the explorer draws it.
    Render(RenderArgs),
    /// Chaos atlas over two parameters (class, r range, λ, K per cell); resumable, shardable, Slurm.
    Atlas(atlas::AtlasArgs),
    /// Branches of periodic orbits with Floquet multipliers and located bifurcations.
    Continue(continuation::ContinueArgs),
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// bifurcation, phase, spectrum, pq, orbit, k-omega or params.
    pub view: String,
    /// Width in terminal columns.
    #[arg(long, default_value_t = 100)]
    pub width: u16,
    /// Height in terminal rows.
    #[arg(long, default_value_t = 30)]
    pub height: u16,
    /// Write to FILE instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// Where a single-ω run starts and at which ω.
#[derive(Debug, Clone, Args)]
pub struct PointArgs {
    /// Rotation speed (default: the preset's model.omega).
    #[arg(long)]
    pub omega: Option<f64>,
    /// Where the run starts: at rest, or on the up/down continuation branch at ω.
    #[arg(long, value_enum, default_value_t = Branch::Rest)]
    pub branch: Branch,
}

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct ZeroOneArgs {
    #[command(flatten)]
    pub point: PointArgs,
    /// Series length L (r sampled every T/4; default zero_one.samples).
    #[arg(long)]
    pub samples: Option<usize>,
    /// Largest lag n_cut of M_c(n) (default zero_one.n_cut).
    #[arg(long)]
    pub ncut: Option<usize>,
    /// Number of random c (default zero_one.c_count).
    #[arg(long)]
    pub cs: Option<usize>,
    /// Seed of the random c (default zero_one.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Range of c: paper (0, π) or gm2009 (π/5, 4π/5).
    #[arg(long, value_name = "paper|gm2009")]
    pub c_range: Option<String>,
    /// Test a series from a file instead (one number per line, or CSV).
    #[arg(long, value_name = "FILE")]
    pub input: Option<PathBuf>,
    /// Column of the CSV file to use (1-based).
    #[arg(long, default_value_t = 1, requires = "input")]
    pub column: usize,
    #[command(flatten)]
    pub out: OutputArgs,
}

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct KSweepArgs {
    /// Lowest ω (default 2).
    #[arg(long, default_value_t = 2.0)]
    pub from: f64,
    /// Highest ω (default 6.5).
    #[arg(long, default_value_t = 6.5)]
    pub to: f64,
    /// Number of ω values (default 91: Δω = 0.05).
    #[arg(long, default_value_t = 91)]
    pub steps: usize,
    /// Which continuation branch to follow.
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
    pub point: PointArgs,
    /// Forcing periods discarded first (default sweep.transient_periods).
    #[arg(long)]
    pub transient: Option<usize>,
    /// Renormalisation intervals (one forcing period each) averaged.
    #[arg(long, default_value_t = 2000)]
    pub intervals: usize,
    /// Initial separation δ₀.
    #[arg(long, default_value_t = 1e-7)]
    pub separation: f64,
    #[command(flatten)]
    pub out: OutputArgs,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Smaller sizes (seconds instead of tens of seconds), for a smoke test.
    #[arg(long)]
    pub quick: bool,
    /// Also time the paper's K–ω sweep (91 points; tens of seconds).
    #[arg(long)]
    pub k_sweep: bool,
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
    /// Lowest ω (default: the preset's sweep.from).
    #[arg(long)]
    pub from: Option<f64>,
    /// Highest ω (default: the preset's sweep.to).
    #[arg(long)]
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
    /// Rotation speed (default: the preset's model.omega).
    #[arg(long)]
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
    /// Where the run starts: at rest, or on the up/down continuation branch at ω.
    #[arg(long, value_enum, default_value_t = Branch::Rest)]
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
pub struct PresetsArgs {
    #[command(subcommand)]
    pub action: Option<PresetsAction>,
}

#[derive(Debug, Subcommand)]
pub enum PresetsAction {
    /// Print a preset as TOML (every key, defaults filled in).
    Show {
        /// Preset name or path.
        name: String,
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

pub fn fail<T>(message: impl Into<String>) -> CliResult<T> {
    Err(CliError {
        message: message.into(),
        code: 1,
    })
}

/// Load the preset and apply the overrides.
pub fn load_preset(args: &PresetArgs) -> CliResult<(Preset, Source)> {
    let (mut preset, source) = Preset::load(&args.preset)?;
    preset.apply_overrides(&args.sets)?;
    Ok((preset, source))
}

/// Open the explorer on the chosen preset.
pub fn explore(cli: &Cli) -> CliResult {
    let (preset, _) = load_preset(&cli.preset)?;
    crate::tui::run(preset, cli.theme()).map_err(|message| CliError { message, code: 2 })
}

fn render(args: &RenderArgs, cli: &Cli) -> CliResult {
    let panel: crate::tui::view::Panel = args.view.parse().map_err(|_| CliError {
        message: format!(
            "unknown view `{}` (expected bifurcation, phase, spectrum, pq, orbit, k-omega or params)",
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
    let (preset, _) = load_preset(&cli.preset)?;
    let text = crate::tui::render(panel, preset, cli.theme(), args.width, args.height)
        .map_err(|message| CliError { message, code: 1 })?;
    let mut out = Output::open(&OutputArgs {
        format: Format::Csv,
        output: args.output.clone(),
    })?;
    out.write_str(&text)?;
    out.write_str("\n")?;
    out.finish()
}

/// Run the command line: a headless subcommand, or the explorer.
pub fn run_cli(cli: &Cli) -> CliResult {
    match &cli.command {
        None => explore(cli),
        Some(Command::Render(a)) => render(a, cli),
        Some(command) => run(command, &cli.preset),
    }
}

/// Run a headless subcommand.
pub fn run(command: &Command, preset_args: &PresetArgs) -> CliResult {
    match command {
        Command::Render(_) => fail("render needs the whole command line"),
        Command::Sweep(a) => sweep(a, &load_preset(preset_args)?.0),
        Command::Orbit(a) => orbit(a, &load_preset(preset_args)?.0),
        Command::Presets(a) => presets(a),
        Command::ZeroOne(a) => analysis::zero_one(a, &load_preset(preset_args)?.0),
        Command::KSweep(a) => analysis::k_sweep(a, &load_preset(preset_args)?.0),
        Command::Spectrum(a) => analysis::spectrum(a, &load_preset(preset_args)?.0),
        Command::Lyapunov(a) => analysis::lyapunov(a, &load_preset(preset_args)?.0),
        Command::Bench(a) => bench::run(a, &load_preset(preset_args)?.0),
        Command::Atlas(a) => atlas::run(a, preset_args),
        Command::Continue(a) => continuation::run(a, &load_preset(preset_args)?.0),
    }
}

/// The data sink: stdout or a file, buffered.
pub struct Output {
    sink: std::io::BufWriter<Box<dyn Write>>,
    path: Option<PathBuf>,
}

impl Output {
    pub fn open(args: &OutputArgs) -> CliResult<Output> {
        let sink: Box<dyn Write> = match &args.output {
            Some(path) => Box::new(std::fs::File::create(path).map_err(|e| CliError {
                message: format!("cannot create {}: {e}", path.display()),
                code: 1,
            })?),
            None => Box::new(std::io::stdout().lock()),
        };
        Ok(Output {
            sink: std::io::BufWriter::with_capacity(1 << 16, sink),
            path: args.output.clone(),
        })
    }

    fn error(&self, e: std::io::Error) -> CliError {
        let to = self
            .path
            .as_ref()
            .map_or("stdout".to_string(), |p| p.display().to_string());
        CliError {
            message: format!("cannot write to {to}: {e}"),
            code: if e.kind() == std::io::ErrorKind::BrokenPipe {
                0
            } else {
                1
            },
        }
    }

    pub fn write_str(&mut self, s: &str) -> CliResult {
        self.sink.write_all(s.as_bytes()).map_err(|e| self.error(e))
    }

    pub fn write_json(&mut self, v: &serde_json::Value) -> CliResult {
        let text = serde_json::to_string(v).map_err(|e| CliError {
            message: format!("cannot encode JSON: {e}"),
            code: 1,
        })?;
        self.write_str(&text)?;
        self.write_str("\n")
    }

    pub fn finish(mut self) -> CliResult {
        self.sink.flush().map_err(|e| self.error(e))
    }
}

/// Progress lines on stderr, only when stderr is a terminal.
pub struct Progress {
    enabled: bool,
    started: Instant,
    last: Mutex<Instant>,
}

impl Progress {
    pub fn new() -> Self {
        Progress {
            enabled: std::io::stderr().is_terminal(),
            started: Instant::now(),
            // In the past, so the first update shows at once.
            last: Mutex::new(Instant::now() - std::time::Duration::from_secs(1)),
        }
    }

    /// Show `message` (rate-limited to 10 per second).
    pub fn update(&self, message: impl FnOnce() -> String) {
        if !self.enabled {
            return;
        }
        let Ok(mut last) = self.last.lock() else {
            return;
        };
        if last.elapsed().as_millis() < 100 {
            return;
        }
        *last = Instant::now();
        let mut err = std::io::stderr().lock();
        let _ = write!(
            err,
            "\r\x1b[2K{} ({:.1} s)",
            message(),
            self.started.elapsed().as_secs_f64()
        );
        let _ = err.flush();
    }

    pub fn done(&self) {
        if self.enabled {
            let _ = write!(std::io::stderr(), "\r\x1b[2K");
        }
    }
}

impl Default for Progress {
    fn default() -> Self {
        Self::new()
    }
}

pub fn sim_error(e: SimError) -> CliError {
    CliError {
        message: e.to_string(),
        code: 1,
    }
}

fn sweep(args: &SweepArgs, preset: &Preset) -> CliResult {
    let mut settings = preset.sweep;
    settings.from = args.from.unwrap_or(settings.from);
    settings.to = args.to.unwrap_or(settings.to);
    settings.steps = args.steps.unwrap_or(settings.steps);
    settings.validate().map_err(|m| CliError {
        message: m.replace("sweep.", "--"),
        code: 2,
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
        r.map_err(sim_error)?;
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
        eprintln!(
            "rubscope: up and down branches differ at ω ∈ {}",
            if text.is_empty() {
                "(nowhere)".into()
            } else {
                text.join(", ")
            }
        );
    }
    match args.out.format {
        Format::Csv => {
            let mut buf = String::from("direction,omega,r,rdot\n");
            for s in &steps {
                for (r, rdot) in &s.section.points {
                    let _ = writeln!(buf, "{},{},{},{}", s.direction, s.omega, r, rdot);
                }
                if buf.len() > 1 << 16 {
                    out.write_str(&buf)?;
                    buf.clear();
                }
            }
            out.write_str(&buf)?;
        }
        Format::Json => {
            let rows: Vec<_> = steps
                .iter()
                .map(|s| {
                    json!({
                        "direction": s.direction.to_string(),
                        "omega": s.omega,
                        "periodicity": s.periodicity.to_string(),
                        "ending": endings.lock().ok().and_then(|e| e.get(&(s.direction, s.index)).copied()),
                        "r": s.section.points.iter().map(|p| p.0).collect::<Vec<_>>(),
                        "rdot": s.section.points.iter().map(|p| p.1).collect::<Vec<_>>(),
                    })
                })
                .collect();
            out.write_json(&json!({
                "preset": preset_json(preset, Some(&settings)),
                "steps": rows,
                "hysteresis": if directions.len() == 2 { json!(hysteresis) } else { json!(null) },
            }))?;
        }
    }
    out.finish()
}

/// The preset as JSON (for the record in every JSON output).
pub fn preset_json(
    preset: &Preset,
    sweep: Option<&rubscope::analysis::sweep::SweepSettings>,
) -> serde_json::Value {
    let mut p = preset.clone();
    if let Some(s) = sweep {
        p.sweep = *s;
    }
    serde_json::to_value(&p).unwrap_or(serde_json::Value::Null)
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
    let state = sweep
        .state_at(direction, omega, cancel, |done, total| {
            progress.update(|| {
                format!("following the {direction} branch to ω = {omega}: {done}/{total}")
            })
        })
        .map_err(sim_error)?;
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
        sim.run_periods(1, cancel).map_err(sim_error)?;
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
    params.validate().map_err(|e| CliError {
        message: e.to_string().replace("model.omega", "--omega"),
        code: 2,
    })?;
    if args.samples_per_period == 0 {
        return fail("--samples-per-period must be at least 1");
    }
    let transient = args.transient.unwrap_or(preset.sweep.transient_periods);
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
            let mut buf = String::from("t,x,y,r,rdot,theta\n");
            for k in 0..periods {
                sim.run_period(m, |t, s| {
                    let p = Polar::from_state(s);
                    let _ = writeln!(buf, "{t},{},{},{},{},{}", s[0], s[1], p.r, p.rdot, p.theta);
                })
                .map_err(sim_error)?;
                if buf.len() > 1 << 16 {
                    out.write_str(&buf)?;
                    buf.clear();
                }
                progress.update(|| format!("orbit: {} of {periods} periods", k + 1));
            }
            out.write_str(&buf)?;
        }
        Format::Json => {
            let rows = sim
                .sample(periods, m, &cancel, |t, s| (t, *s, Polar::from_state(s)))
                .map_err(sim_error)?;
            let col =
                |f: &dyn Fn(&(f64, State, Polar)) -> f64| rows.iter().map(f).collect::<Vec<_>>();
            out.write_json(&json!({
                "preset": preset_json(preset, None),
                "omega": params.omega,
                "transient_periods": transient,
                "t": col(&|r| r.0),
                "x": col(&|r| r.1[0]),
                "y": col(&|r| r.1[1]),
                "r": col(&|r| r.2.r),
                "rdot": col(&|r| r.2.rdot),
                "theta": col(&|r| r.2.theta),
                "periodicity": PoincareSection {
                    points: rows.iter().skip(m - 1).step_by(m).map(|r| (r.2.r, r.2.rdot)).collect()
                }.classify(rubscope::analysis::poincare::DEFAULT_TOLERANCE).to_string(),
            }))?;
        }
    }
    progress.done();
    out.finish()
}

fn presets(args: &PresetsArgs) -> CliResult {
    let mut out = Output::open(&OutputArgs {
        format: Format::Csv,
        output: None,
    })?;
    match &args.action {
        Some(PresetsAction::Show { name }) => {
            let (p, _) = Preset::load(name)?;
            out.write_str(&p.to_toml())?;
        }
        None => {
            let list = list_presets();
            let width = list.iter().map(|e| e.name.len()).max().unwrap_or(0);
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
                let _ = writeln!(buf, "{:width$}  {text}  [{kind}]", e.name);
            }
            if let Some(dir) = rubscope::preset::user_preset_dir() {
                let _ = writeln!(buf, "\nuser presets: {}", dir.display());
            }
            out.write_str(&buf)?;
        }
    }
    out.finish()
}
