//! `rubscope figure NAME -o FILE.svg|.png`: the explorer's data drawn as a publication figure,
//! and `rubscope figure paper -o DIR` for the paper's Figs. 2–5 at once.
//!
//! The data comes from the session's headless driver ([`rubscope::session::drive`]), the
//! engine the explorer runs: its own jobs and state, on the explorer's default branch (up)
//! unless `--branch` says otherwise; the figures are built from it by
//! [`rubscope::session::figures`], the same builders as the explorer's `E`. Here: the
//! arguments, what to compute, and the files.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};

use rubscope::analysis::basins::fractions::FractionsAt;
use rubscope::analysis::basins::{Attractor, Slice};
use rubscope::analysis::sweep::Direction;
use rubscope::figure::{Figure, FileFormat, paper};
use rubscope::preset::Preset;
use rubscope::session::Session;
use rubscope::session::drive::{Needs, compute, compute_analysis_at};
use rubscope::session::figures::{self, FigureName as Drawn, provenance};
use serde_json::Value;

use super::{Branch, CliError, CliResult, PresetArgs, load_preset, setting_error};

/// The ω of the paper's Figs. 3 and 4.
pub const PAPER_OMEGAS: [f64; 3] = [3.6, 4.5, 5.5];

#[derive(Debug, Args)]
pub struct FigureArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    /// bifurcation, phase, spectrum, full-spectrum, time (x, y, r and θ̇ over the last periods,
    /// the contact intervals shaded), pq, msd (M_c(n) with its least-squares line, and K′c(n)),
    /// orbit-xy (the orbit in the x–y plane with the clearance circle), floquet (the Floquet
    /// multipliers with the unit circle), k-omega, cascade (the full-spectrum cascade over the
    /// followed sweep), basins (the basin map at ω), basin-fractions (the basin fractions
    /// stacked against ω), or paper (Figs. 2–5 into the folder -o names).
    #[arg(value_enum)]
    pub name: FigureName,
    /// The file to write, .svg or .png (for paper: a folder, created if missing).
    #[arg(short, long, value_name = "FILE|DIR")]
    pub output: PathBuf,
    /// The branch the analysis and K–ω follow, as in the explorer (b toggles it there); rest
    /// starts the analysis views at rest instead. The diagram always shows both sweeps.
    #[arg(long, value_enum, default_value_t = Branch::Up)]
    pub branch: Branch,
    /// Rotation speed, as for `orbit`: the ω of the analysis figures (phase, spectrum, pq, msd,
    /// orbit-xy, floquet), of the basin map and of the bifurcation diagram's cursor (default:
    /// the preset's model.omega). Refused for k-omega, cascade and paper, which draw no single
    /// ω. For basin-fractions: the grid A:B:N, N speeds from A to B.
    #[arg(long, allow_hyphen_values = true, value_parser = omega_arg)]
    pub omega: Option<OmegaArg>,
    /// For paper: the format of the four files.
    #[arg(long, value_enum, default_value_t = FormatArg::Svg)]
    pub format: FormatArg,
    /// With spectrum: the full spectrum of z = x + iy (forward and backward whirl), as figure
    /// full-spectrum.
    #[arg(long)]
    pub full: bool,
    #[command(flatten)]
    pub basins: BasinFigureArgs,
}

/// The flags of `figure basins` and `figure basin-fractions`, as for `rubscope basins`.
#[derive(Debug, Args)]
pub struct BasinFigureArgs {
    /// For basins (basin-fractions): the slice's first axis (the window's), COORD=FROM:TO:COUNT
    /// (COORD: x, y, xdot, ydot; default x=-1.3:1.3:101).
    #[arg(long, allow_hyphen_values = true)]
    pub x: Option<String>,
    /// For basins (basin-fractions): the slice's second axis (default y=-1.3:1.3:101).
    #[arg(long, allow_hyphen_values = true)]
    pub y: Option<String>,
    /// For basins and basin-fractions: the other coordinates of every start, COORD=VALUE,…
    /// (default xdot=0,ydot=0).
    #[arg(long, allow_hyphen_values = true)]
    pub at: Option<String>,
    /// For basin-fractions: the starts per ω.
    #[arg(long)]
    pub samples: Option<usize>,
    /// For basin-fractions: the seed of the starts (default 1).
    #[arg(long)]
    pub seed: Option<u64>,
    /// For basins and basin-fractions: threads (0: all cores, the default).
    #[arg(long)]
    pub threads: Option<usize>,
    /// For basin-fractions: draw the run of `rubscope basins --omega A:B:N --samples M
    /// --format json -o F` from its file F instead of computing one.
    #[arg(long, value_name = "F")]
    pub from_file: Option<PathBuf>,
}

impl BasinFigureArgs {
    /// Each flag and whether it was given.
    fn given(&self) -> [(&'static str, bool); 7] {
        [
            ("--x", self.x.is_some()),
            ("--y", self.y.is_some()),
            ("--at", self.at.is_some()),
            ("--samples", self.samples.is_some()),
            ("--seed", self.seed.is_some()),
            ("--threads", self.threads.is_some()),
            ("--from-file", self.from_file.is_some()),
        ]
    }
}

/// `--omega`: one speed, or the grid A:B:N of basin-fractions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OmegaArg {
    One(f64),
    Grid(f64, f64, usize),
}

/// A number as clap reads an f64 (the same message), or A:B:N.
fn omega_arg(s: &str) -> Result<OmegaArg, String> {
    let parts: Vec<&str> = s.split(':').collect();
    let number = |p: &str| p.trim().parse::<f64>().map_err(|e| e.to_string());
    match parts[..] {
        [w] => w
            .parse::<f64>()
            .map(OmegaArg::One)
            .map_err(|e| e.to_string()),
        [a, b, n] => {
            let n = n
                .trim()
                .parse::<usize>()
                .map_err(|_| format!("A:B:N: N must be a whole number (got `{}`)", n.trim()))?;
            Ok(OmegaArg::Grid(number(a)?, number(b)?, n))
        }
        _ => Err("expected W or A:B:N, e.g. 3.35 or 2:6.5:91".into()),
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FigureName {
    Bifurcation,
    Phase,
    Spectrum,
    #[value(name = "full-spectrum")]
    FullSpectrum,
    Time,
    Pq,
    Msd,
    #[value(name = "orbit-xy")]
    OrbitXy,
    Floquet,
    #[value(name = "k-omega")]
    KOmega,
    // The full-spectrum cascade over the followed sweep (ω against f/ω, amplitude as shade).
    Cascade,
    Paper,
    /// The basin map at ω (`rubscope basins --omega W` as a figure).
    Basins,
    /// The basin fractions stacked against ω (`rubscope basins --omega A:B:N --samples M`).
    #[value(name = "basin-fractions")]
    BasinFractions,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    Svg,
    Png,
}

fn usage(message: impl Into<String>) -> CliError {
    CliError {
        message: message.into(),
        code: 2,
    }
}

fn failed(message: impl Into<String>) -> CliError {
    CliError {
        message: message.into(),
        code: 1,
    }
}

fn direction(branch: Branch) -> Option<Direction> {
    match branch {
        Branch::Up => Some(Direction::Up),
        Branch::Down => Some(Direction::Down),
        Branch::Rest => None,
    }
}

impl FigureName {
    /// The figure the session's builders draw.
    fn drawn(self) -> Drawn {
        match self {
            FigureName::Bifurcation => Drawn::Bifurcation,
            FigureName::Phase => Drawn::Phase,
            FigureName::Spectrum => Drawn::Spectrum,
            FigureName::FullSpectrum => Drawn::FullSpectrum,
            FigureName::Time => Drawn::Time,
            FigureName::Pq => Drawn::Pq,
            FigureName::Msd => Drawn::Msd,
            FigureName::OrbitXy => Drawn::OrbitXy,
            FigureName::Floquet => Drawn::Floquet,
            FigureName::KOmega => Drawn::KOmega,
            FigureName::Cascade => Drawn::Cascade,
            FigureName::Paper => Drawn::Paper,
            // Their captions say where their starts come from: see basin_figure.
            FigureName::Basins | FigureName::BasinFractions => Drawn::Bifurcation,
        }
    }
}

/// The bifurcation diagram's data: both sweeps and the continued orbits over them.
const DIAGRAM: Needs = Needs {
    sweeps: true,
    analysis: false,
    k_omega: false,
    orbits: true,
    atlas: false,
    cascade: false,
};

/// The figure asked for: `spectrum --full` is the full spectrum; `--full` elsewhere is refused.
fn figure_name(args: &FigureArgs) -> CliResult<FigureName> {
    match (args.full, args.name) {
        (false, name) => Ok(name),
        (true, FigureName::Spectrum | FigureName::FullSpectrum) => Ok(FigureName::FullSpectrum),
        (true, name) => Err(usage(format!(
            "--full: only figure spectrum has a full spectrum (got figure {})",
            name.to_possible_value()
                .map_or_else(String::new, |v| v.get_name().to_string())
        ))),
    }
}

pub fn run(args: &FigureArgs, preset_args: &PresetArgs) -> CliResult {
    let name = figure_name(args)?;
    let (mut preset, _) = load_preset(preset_args)?;
    if let Some(w) = single_omega(args, name)? {
        match name {
            FigureName::KOmega => {
                return Err(usage(
                    "--omega: figure k-omega draws K over the sweep range, at no single ω (set sweep.from and sweep.to)",
                ));
            }
            FigureName::Paper => {
                return Err(usage(
                    "--omega: figure paper draws ω = 3.6, 4.5 and 5.5 (use figure phase, spectrum, pq or msd --omega W for another ω)",
                ));
            }
            FigureName::Cascade => {
                return Err(usage(
                    "--omega: figure cascade draws the full spectrum over the sweep range, at no single ω (set sweep.from and sweep.to)",
                ));
            }
            _ => {}
        }
        preset.model.omega = w;
        preset
            .validate()
            .map_err(|e| setting_error(&e, &[("model.omega", true)]))?;
    }
    let branch = args.branch;
    if name == FigureName::Paper {
        return paper_figures(args, &preset, preset_args);
    }
    let format = FileFormat::of_path(&args.output).ok_or_else(|| {
        usage(format!(
            "-o {}: the file name must end in .svg or .png",
            args.output.display()
        ))
    })?;
    // Say so before computing, not after.
    let folder = match args.output.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !folder.is_dir() {
        return Err(usage(format!(
            "-o {}: the folder {} does not exist",
            args.output.display(),
            folder.display()
        )));
    }
    if args.output.is_dir() {
        return Err(usage(format!(
            "-o {}: is a folder; give a file name ending in .svg or .png",
            args.output.display()
        )));
    }
    if matches!(name, FigureName::Basins | FigureName::BasinFractions) {
        return basin_figure(args, name, &preset, preset_args, format);
    }
    let needs = match name {
        FigureName::Bifurcation => DIAGRAM,
        FigureName::KOmega => Needs {
            sweeps: true,
            k_omega: true,
            ..Needs::default()
        },
        FigureName::Cascade => Needs {
            sweeps: true,
            cascade: true,
            ..Needs::default()
        },
        _ => Needs {
            analysis: true,
            ..Needs::default()
        },
    };
    if name == FigureName::Cascade {
        super::cascade::check_size(&preset.sweep, 2, false)?;
    }
    if name == FigureName::Cascade && branch == Branch::Rest {
        return Err(usage(
            "--branch rest: the cascade follows a continuation branch (use up or down)",
        ));
    }
    if name == FigureName::KOmega && branch == Branch::Rest {
        return Err(usage(
            "--branch rest: K–ω follows a continuation branch (use up or down)",
        ));
    }
    let mut session = compute(preset.clone(), direction(branch), needs).map_err(failed)?;
    if name == FigureName::Floquet && !session.orbit_at_cursor().is_some_and(|o| o.solved) {
        // The motion at ω is not periodic (or Newton failed there): the explorer then shows
        // the nearest continued orbit, from the family over the sweep range (the slowest job).
        if branch == Branch::Rest {
            return Err(failed(format!(
                "no periodic orbit was solved at ω = {} from rest ({}); --branch up or down \
                 also draws the nearest continued orbit",
                session.cursor(),
                figures::floquet_failure(&session)
            )));
        }
        let needs = Needs {
            sweeps: true,
            analysis: true,
            orbits: true,
            ..Needs::default()
        };
        session = compute(preset.clone(), direction(branch), needs).map_err(failed)?;
    }
    let provenance = provenance(
        &preset,
        &from_command_line(&preset, preset_args),
        direction(branch),
        name.drawn(),
    );
    let fig = figures::analysis_figure(&session, name.drawn(), &provenance).map_err(failed)?;
    write(&fig, &args.output, format)
}

/// Write one figure and say what it holds (stderr).
fn write(fig: &Figure, path: &Path, format: FileFormat) -> CliResult {
    let drawn = fig.write(path, format).map_err(|e| failed(e.0))?;
    super::say(&format!(
        "rubscope: wrote {} ({} points and vertices)",
        path.display(),
        drawn.total()
    ));
    Ok(())
}

/// Figs. 2–5 into a folder: one up-branch sweep (both directions for Fig. 2), K–ω on it, and the
/// analysis at ω = 3.6, 4.5, 5.5 from the branch states there.
fn paper_figures(args: &FigureArgs, preset: &Preset, preset_args: &PresetArgs) -> CliResult {
    let Some(d) = direction(args.branch) else {
        return Err(usage(
            "--branch rest: the paper's figures follow a continuation branch (use up or down)",
        ));
    };
    let (lo, hi) = (preset.sweep.from, preset.sweep.to);
    if let Some(w) = PAPER_OMEGAS.iter().find(|&&w| w < lo || w > hi) {
        return Err(usage(format!(
            "figure paper draws ω = 3.6, 4.5 and 5.5: the sweep range {lo}–{hi} must contain them (ω = {w} is outside)"
        )));
    }
    let dir = &args.output;
    if dir.exists() && !dir.is_dir() {
        return Err(usage(format!(
            "-o {}: figure paper writes a folder, and this is a file",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| failed(format!("cannot create {}: {e}", dir.display())))?;
    let format = match args.format {
        FormatArg::Svg => FileFormat::Svg,
        FormatArg::Png => FileFormat::Png,
    };
    // Fig. 2 as `figure bifurcation` draws it (with the continued orbits), Fig. 5 on the branch.
    let whole = compute(
        preset.clone(),
        Some(d),
        Needs {
            k_omega: true,
            ..DIAGRAM
        },
    )
    .map_err(failed)?;
    let cases: Vec<Session> = PAPER_OMEGAS
        .iter()
        .map(|&w| compute_analysis_at(&whole, w).map_err(failed))
        .collect::<CliResult<_>>()?;
    let name = |n: u8| dir.join(format!("fig{n}.{}", format.extension()));
    let origin = from_command_line(preset, preset_args);
    let prov = |f: Drawn| provenance(preset, &origin, Some(d), f);

    write(
        &figures::bifurcation(&whole, Default::default(), &prov(Drawn::Bifurcation)),
        &name(2),
        format,
    )?;
    // Figs. 3–5 at several ω: the caption says each started from the branch.
    let fig3: Vec<(paper::OrbitData, paper::SpectrumData)> = cases
        .iter()
        .map(|a| Ok((figures::orbit(a)?, figures::spectrum(a)?)))
        .collect::<Result<_, String>>()
        .map_err(failed)?;
    write(&paper::fig3(&fig3, &prov(Drawn::Paper)), &name(3), format)?;
    // Fig. 4: the regular and the chaotic case of the 0-1 test.
    let fig4: Vec<paper::ZeroOneData> = cases[1..]
        .iter()
        .map(figures::zero_one)
        .collect::<Result<_, String>>()
        .map_err(failed)?;
    write(&paper::fig4(&fig4, &prov(Drawn::Paper)), &name(4), format)?;
    write(
        &figures::k_omega(&whole, &prov(Drawn::Paper)),
        &name(5),
        format,
    )
}

/// Where the parameters of a `rubscope figure` come from: "preset paper", "preset paper with
/// --set mu=0.3".
fn from_command_line(preset: &Preset, args: &PresetArgs) -> String {
    if args.sets.is_empty() {
        format!("preset {}", preset.name)
    } else {
        format!(
            "preset {} with --set {}",
            preset.name,
            args.sets.join(" --set ")
        )
    }
}

/// The single ω of `--omega` for the figure `name` (None for basin-fractions, whose grid
/// [`basin_figure`] reads), refusing a grid elsewhere and the basin flags on other figures.
fn single_omega(args: &FigureArgs, name: FigureName) -> CliResult<Option<f64>> {
    let basins = matches!(name, FigureName::Basins | FigureName::BasinFractions);
    let b = &args.basins;
    let given = b.given();
    let fractions_only = [
        ("--samples", b.samples.is_some()),
        ("--seed", b.seed.is_some()),
        ("--from-file", b.from_file.is_some()),
    ];
    let refused = if basins {
        (name == FigureName::Basins)
            .then_some(fractions_only.iter().find(|f| f.1))
            .flatten()
    } else {
        given.iter().find(|f| f.1)
    };
    if let Some((flag, _)) = refused {
        let which = if fractions_only.iter().any(|f| f.0 == *flag) {
            "basin-fractions"
        } else {
            "basins and basin-fractions"
        };
        return Err(usage(format!("{flag}: only figure {which} takes it")));
    }
    match (args.omega, name) {
        (None, _) | (Some(OmegaArg::Grid(..)), FigureName::BasinFractions) => Ok(None),
        (Some(OmegaArg::One(_)), FigureName::BasinFractions) => Err(usage(
            "--omega: figure basin-fractions draws an ω grid: give A:B:N, e.g. --omega 2:6.5:91",
        )),
        (Some(OmegaArg::Grid(..)), _) => Err(usage(
            "--omega A:B:N: only figure basin-fractions draws an ω grid (give one ω W)",
        )),
        (Some(OmegaArg::One(w)), _) => Ok(Some(w)),
    }
}

/// `figure basins` and `figure basin-fractions`: computed by `rubscope basins`'s own functions
/// ([`super::basins::compute_map`], [`super::basins::compute_fractions`]), drawn by
/// [`rubscope::figure::basins`].
fn basin_figure(
    args: &FigureArgs,
    name: FigureName,
    preset: &Preset,
    preset_args: &PresetArgs,
    format: FileFormat,
) -> CliResult {
    use rubscope::analysis::basins::{BasinProblem, BasinSettings};
    use rubscope::figure::basins as drawn;

    let b = &args.basins;
    let slice = super::basins::parse_slice(
        b.x.as_deref().unwrap_or("x=-1.3:1.3:101"),
        b.y.as_deref().unwrap_or("y=-1.3:1.3:101"),
        b.at.as_deref().unwrap_or("xdot=0,ydot=0"),
    )?;
    let threads = b.threads.unwrap_or(0);
    if threads > super::atlas::MAX_THREADS {
        return Err(usage(format!(
            "--threads must be at most {}",
            super::atlas::MAX_THREADS
        )));
    }
    let origin = from_command_line(preset, preset_args);
    if name == FigureName::Basins {
        let problem = BasinProblem {
            params: preset.model,
            integrator: preset.integrator,
            settings: BasinSettings::default(),
            slice,
        };
        let map = super::basins::compute_map(&problem, threads)?;
        let fig = drawn::basin_map(&map, &[drawn::map_provenance(&map, &origin)]);
        return write(&fig, &args.output, format);
    }
    if let Some(file) = &b.from_file {
        let omega = ("--omega", args.omega.is_some());
        let mut clash = std::iter::once(omega)
            .chain(b.given())
            .filter(|c| c.0 != "--from-file");
        if let Some((flag, _)) = clash.find(|c| c.1) {
            return Err(usage(format!(
                "{flag}: with --from-file the file says what was computed (drop {flag})"
            )));
        }
        let (all, samples, seed, slice, preset) = fractions_from_file(file)?;
        let origin = format!("preset {} (from {})", preset.name, file.display());
        let fig = fractions_figure(&all, (samples, seed), &slice, &preset, &origin)?;
        return write(&fig, &args.output, format);
    }
    let Some(OmegaArg::Grid(from, to, steps)) = args.omega else {
        return Err(usage(
            "figure basin-fractions needs --omega A:B:N (the ω grid), e.g. --omega 2:6.5:91",
        ));
    };
    let Some(samples) = b.samples else {
        return Err(usage(
            "figure basin-fractions needs --samples M (the starts per ω), e.g. --samples 100",
        ));
    };
    grid_check((from, to, steps), samples, preset)?;
    let problem = super::basins::fraction_problem(
        preset,
        slice,
        (from, to, steps),
        samples,
        b.seed.unwrap_or(1),
    );
    let all = super::basins::compute_fractions(&problem, preset, (from, to, steps), threads)?;
    let fig = fractions_figure(&all, (samples, problem.seed), &slice, preset, &origin)?;
    write(&fig, &args.output, format)
}

/// The fractions figure of `all` (drawn from `samples` starts seeded with `seed` over `slice`'s
/// window) with its caption: the sweep that seeded them runs both ways over their ω grid.
fn fractions_figure(
    all: &[FractionsAt],
    (samples, seed): (usize, u64),
    slice: &Slice,
    preset: &Preset,
    origin: &str,
) -> CliResult<Figure> {
    let (Some(first), Some(last)) = (all.first(), all.last()) else {
        return Err(failed("the fractions hold no ω"));
    };
    let (from, to, steps) = (first.omega, last.omega, all.len());
    let mut swept = preset.clone();
    swept.sweep = super::sweep::grid_settings((Some(from), Some(to), Some(steps)), preset)?;
    let mut caption = provenance(&swept, origin, None, Drawn::Bifurcation);
    let g = |w| paper::short(w, 6).replace('−', "-");
    caption.push(format!(
        "Starts seeded with {seed}; sampled as `rubscope basins --omega {}:{}:{steps} --samples \
         {samples}` does.",
        g(from),
        g(to)
    ));
    let window = rubscope::figure::basins::window_text(slice);
    Ok(rubscope::figure::basins::basin_fractions(
        all, samples, &window, &caption,
    ))
}

/// The largest fractions file read by `--from-file`.
const MAX_FRACTIONS_FILE_BYTES: u64 = 1 << 30;

/// A fractions run read back.
type FractionsRun = (Vec<FractionsAt>, usize, u64, Slice, Preset);

/// A fractions run from the JSON of `rubscope basins --omega A:B:N --format json`: its ω with
/// their attractors (as the figure reads them: no section points or multipliers) and followers
/// (up first, then down), the samples, the seed, the window and the preset.
fn fractions_from_file(path: &Path) -> CliResult<FractionsRun> {
    let bad = |why: &str| usage(format!("--from-file {}: {why}", path.display()));
    let text = rubscope::preset::read_regular_file(path, MAX_FRACTIONS_FILE_BYTES)
        .map_err(|e| bad(&format!("cannot read it: {e}")))?;
    let v: Value = serde_json::from_str(&text).map_err(|e| bad(&format!("not JSON: {e}")))?;
    let not_fractions = || bad("not the JSON of `rubscope basins --omega A:B:N --format json`");
    let mut all = Vec::new();
    for at in v["omegas"].as_array().ok_or_else(not_fractions)? {
        let attractors = at["attractors"]
            .as_array()
            .ok_or_else(not_fractions)?
            .iter()
            .map(attractor_of)
            .collect::<Option<Vec<_>>>()
            .ok_or_else(not_fractions)?;
        let mut followed: Vec<(String, u32)> = at["followed"]
            .as_object()
            .ok_or_else(not_fractions)?
            .iter()
            .filter_map(|(n, id)| Some((n.clone(), u32::try_from(id.as_u64()?).ok()?)))
            .collect();
        followed.sort_by_key(|(n, _)| (n != "up", n != "down", n.clone()));
        all.push(FractionsAt {
            omega: at["omega"].as_f64().ok_or_else(not_fractions)?,
            attractors,
            followed,
        });
    }
    let samples = v["samples"].as_u64().ok_or_else(not_fractions)? as usize;
    let seed = v["seed"].as_u64().ok_or_else(not_fractions)?;
    let w = &v["window"];
    let at: Vec<String> = ["x", "y", "xdot", "ydot"]
        .iter()
        .map(|c| format!("{c}={}", w["at"][c].as_f64().unwrap_or(0.0)))
        .collect();
    let slice = super::basins::parse_slice(
        w["x"].as_str().ok_or_else(not_fractions)?,
        w["y"].as_str().ok_or_else(not_fractions)?,
        &at.join(","),
    )
    .map_err(|e| bad(&format!("its window: {}", e.message)))?;
    let preset: Preset = serde_json::from_value(v["preset"].clone())
        .map_err(|e| bad(&format!("its preset: {e}")))?;
    Ok((all, samples, seed, slice, preset))
}

/// One attractor of a fractions file.
fn attractor_of(v: &Value) -> Option<Attractor> {
    let text = |k: &str| v[k].as_str().map(str::to_string);
    Some(Attractor {
        id: u32::try_from(v["id"].as_u64()?).ok()?,
        kind: serde_json::from_value(v["kind"].clone()).ok()?,
        period: v["period"].as_u64().map(|k| k as usize),
        fraction: v["fraction"].as_f64()?,
        r_min: v["r_min"].as_f64(),
        r_max: v["r_max"].as_f64(),
        points: Vec::new(),
        multipliers: None,
        lambda: v["lambda"].as_f64(),
        slowly_converging: v["slowly_converging"].as_bool().unwrap_or(false),
        regime: text("regime"),
        whirl: text("whirl"),
        label: text("label")?,
        why: text("why"),
    })
}

/// The ω grid and the samples of basin-fractions, as `rubscope basins` checks them.
fn grid_check((from, to, steps): (f64, f64, usize), samples: usize, preset: &Preset) -> CliResult {
    use super::basins::MAX_FRACTION_OMEGAS;
    use rubscope::analysis::basins::fractions::MAX_SAMPLES;
    for w in [from, to] {
        if !w.is_finite() {
            return Err(usage(format!("--omega: `{w}` is not a finite number")));
        }
        preset
            .model
            .with_omega(w)
            .validate()
            .map_err(|e| usage(format!("--omega: {e}")))?;
    }
    if !(2..=MAX_FRACTION_OMEGAS).contains(&steps) {
        return Err(usage(format!(
            "--omega A:B:N: N must be a whole number in 2..={MAX_FRACTION_OMEGAS} (got `{steps}`)"
        )));
    }
    if from >= to {
        return Err(usage(format!(
            "--omega A:B:N: A must be below B (got {from}:{to})"
        )));
    }
    if !(1..=MAX_SAMPLES).contains(&samples) {
        return Err(usage(format!(
            "--samples must be in 1..={MAX_SAMPLES} (got {samples})"
        )));
    }
    Ok(())
}
