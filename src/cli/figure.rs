//! `rubscope figure NAME -o FILE.svg|.png`: the explorer's data drawn as a publication figure,
//! and `rubscope figure paper -o DIR` for the paper's Figs. 2–5 at once.
//!
//! The data comes from the headless path `rubscope render` uses ([`crate::tui::compute`]): the
//! explorer's own jobs and state, on the explorer's default branch (up) unless `--branch` says
//! otherwise. The drawing is [`rubscope::figure`], which only sees plain slices.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};

use rubscope::analysis::sweep::Direction;
use rubscope::figure::{Figure, FileFormat, paper};
use rubscope::preset::Preset;

use super::{Branch, CliError, CliResult, PresetArgs, load_preset, setting_error};
use crate::tui::app::{App, PlotMarker, Theme};
use crate::tui::{Needs, compute, compute_analysis_at};

/// The ω of the paper's Figs. 3 and 4.
pub const PAPER_OMEGAS: [f64; 3] = [3.6, 4.5, 5.5];

#[derive(Debug, Args)]
pub struct FigureArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    /// bifurcation, phase, spectrum, pq, msd (M_c(n) with its least-squares line, and K′c(n)),
    /// orbit-xy (the orbit in the x–y plane with the clearance circle), floquet (the Floquet
    /// multipliers with the unit circle), k-omega, or paper (Figs. 2–5 into the folder -o names).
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
    /// orbit-xy, floquet) and of the bifurcation diagram's cursor (default: the preset's
    /// model.omega). Refused for k-omega and paper, which draw no single ω.
    #[arg(long, allow_hyphen_values = true)]
    pub omega: Option<f64>,
    /// For paper: the format of the four files.
    #[arg(long, value_enum, default_value_t = FormatArg::Svg)]
    pub format: FormatArg,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FigureName {
    Bifurcation,
    Phase,
    Spectrum,
    Pq,
    Msd,
    #[value(name = "orbit-xy")]
    OrbitXy,
    Floquet,
    #[value(name = "k-omega")]
    KOmega,
    Paper,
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

fn branch_name(branch: Branch) -> &'static str {
    match branch {
        Branch::Up => "up",
        Branch::Down => "down",
        Branch::Rest => "rest",
    }
}

/// Colour and marker do not matter for data; the theme only feeds the state machine.
const THEME: Theme = Theme {
    color: false,
    marker: PlotMarker::Braille,
};

pub fn run(args: &FigureArgs, preset_args: &PresetArgs) -> CliResult {
    let (mut preset, _) = load_preset(preset_args)?;
    if let Some(w) = args.omega {
        match args.name {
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
            _ => {}
        }
        preset.model.omega = w;
        preset
            .validate()
            .map_err(|e| setting_error(&e, &[("model.omega", true)]))?;
    }
    let branch = args.branch;
    if args.name == FigureName::Paper {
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
    let needs = match args.name {
        FigureName::Bifurcation => Needs::of(crate::tui::view::Panel::Bifurcation),
        FigureName::KOmega => Needs {
            sweeps: true,
            k_omega: true,
            ..Needs::default()
        },
        _ => Needs {
            analysis: true,
            ..Needs::default()
        },
    };
    if args.name == FigureName::KOmega && branch == Branch::Rest {
        return Err(usage(
            "--branch rest: K–ω follows a continuation branch (use up or down)",
        ));
    }
    let mut app = compute(preset.clone(), THEME, direction(branch), needs).map_err(failed)?;
    if args.name == FigureName::Floquet && !app.orbit_at_cursor().is_some_and(|o| o.solved) {
        // The motion at ω is not periodic (or Newton failed there): the explorer then shows
        // the nearest continued orbit, from the family over the sweep range (the slowest job).
        if branch == Branch::Rest {
            return Err(failed(format!(
                "no periodic orbit was solved at ω = {} from rest ({}); --branch up or down \
                 also draws the nearest continued orbit",
                app.cursor(),
                floquet_failure(&app)
            )));
        }
        let needs = Needs {
            sweeps: true,
            analysis: true,
            orbits: true,
            ..Needs::default()
        };
        app = compute(preset.clone(), THEME, direction(branch), needs).map_err(failed)?;
    }
    let provenance = provenance(
        &preset,
        &from_command_line(&preset, preset_args),
        branch,
        args.name,
    );
    let fig = match args.name {
        FigureName::Bifurcation => bifurcation(&app, &provenance),
        FigureName::Phase => paper::phase(&orbit(&app)?, &provenance),
        FigureName::Spectrum => paper::spectrum(&spectrum(&app)?, &provenance),
        FigureName::Pq => paper::pq(&[zero_one(&app)?], &provenance),
        FigureName::Msd => paper::msd(&[zero_one(&app)?], &provenance),
        FigureName::OrbitXy => paper::orbit_xy(&orbit_xy(&app)?, &provenance),
        FigureName::Floquet => paper::floquet(&floquet(&app)?, &provenance),
        FigureName::KOmega => k_omega(&app, branch, &provenance),
        FigureName::Paper => unreachable!("handled above"),
    };
    write(&fig, &args.output, format)
}

/// The figures of what the explorer shows now (`E`): the bifurcation diagram, the analysis
/// view at the cursor (phase, spectrum, the 0-1 test's walk and M_c, the x–y orbit, or the
/// Floquet multipliers) and K–ω, each named with its panel, or why it cannot be drawn yet.
pub fn screen_figures(app: &App) -> Vec<(&'static str, Result<Figure, String>)> {
    use crate::tui::app::AnalysisView;
    let branch = match app.follow {
        Direction::Up => Branch::Up,
        Direction::Down => Branch::Down,
    };
    let origin = from_explorer(app);
    let prov = |name| provenance(&app.preset, &origin, branch, name);
    let text = |e: CliError| e.message;
    let mut out: Vec<(&'static str, Result<Figure, String>)> = vec![(
        "bifurcation",
        Ok(bifurcation(app, &prov(FigureName::Bifurcation))),
    )];
    match app.view {
        AnalysisView::Phase => out.push((
            "phase",
            orbit(app)
                .map(|o| paper::phase(&o, &prov(FigureName::Phase)))
                .map_err(text),
        )),
        AnalysisView::Spectrum => out.push((
            "spectrum",
            spectrum(app)
                .map(|s| paper::spectrum(&s, &prov(FigureName::Spectrum)))
                .map_err(text),
        )),
        AnalysisView::ZeroOne => {
            out.push((
                "pq",
                zero_one(app)
                    .map(|z| paper::pq(&[z], &prov(FigureName::Pq)))
                    .map_err(text),
            ));
            out.push((
                "msd",
                zero_one(app)
                    .map(|z| paper::msd(&[z], &prov(FigureName::Msd)))
                    .map_err(text),
            ));
        }
        AnalysisView::Orbit => out.push((
            "orbit-xy",
            orbit_xy(app)
                .map(|o| paper::orbit_xy(&o, &prov(FigureName::OrbitXy)))
                .map_err(text),
        )),
        AnalysisView::Floquet => out.push((
            "floquet",
            floquet(app)
                .map(|f| paper::floquet(&f, &prov(FigureName::Floquet)))
                .map_err(text),
        )),
    }
    out.push((
        "k-omega",
        Ok(k_omega(app, branch, &prov(FigureName::KOmega))),
    ));
    out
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

/// The bifurcation diagram as the explorer draws it: the shown sweeps, the continued orbits and
/// their marks (once the family is computed), the cursor.
fn bifurcation(app: &App, provenance: &[String]) -> Figure {
    use crate::tui::app::JobState;
    use crate::tui::view::orbits::{Mark, marked, strands};
    use rubscope::worker::JobKind;
    let level = app.results.level();
    let range = level.range();
    let sweep = |d: Direction| {
        if app.shown.shows(d) {
            level.branches[d].points.as_slice()
        } else {
            &[]
        }
    };
    let family = level.family.as_ref();
    let strands: Vec<_> = family
        .iter()
        .flat_map(|f| f.branches.iter().flat_map(strands))
        .collect();
    let marks: Vec<Mark> = family
        .iter()
        .flat_map(|f| f.bifurcations.iter().map(Mark::from))
        .collect();
    let marks: Vec<_> = marked(&marks, range)
        .map(|m| (m.kind, m.param, m.r))
        .collect();
    let orbits_missing = match &app.jobs[JobKind::Orbits] {
        JobState::Failed(why) => Some(format!("their continuation failed ({why})")),
        _ => None,
    };
    paper::bifurcation(
        sweep(Direction::Up),
        sweep(Direction::Down),
        range,
        &paper::DiagramOverlay {
            strands: &strands,
            marks: &marks,
            cursor: Some(app.cursor()),
            orbits_missing,
        },
        provenance,
    )
}

fn k_omega(app: &App, branch: Branch, provenance: &[String]) -> Figure {
    let level = app.results.level();
    let points: Vec<(f64, f64)> = level
        .k_omega
        .iter()
        .flatten()
        .map(|p| (p.omega, p.k))
        .collect();
    paper::k_omega(
        &points,
        level.range(),
        branch_name(branch),
        app.preset.zero_one.c_count,
        provenance,
    )
}

fn missing(what: &str, app: &App) -> CliError {
    failed(format!(
        "no {what} was computed at ω = {} (see rubscope render params)",
        app.cursor()
    ))
}

/// The analysis's orbit at the cursor, or the error saying it was not computed.
fn computed_orbit(app: &App) -> CliResult<&rubscope::analysis::point::OrbitData> {
    app.results
        .analysis
        .orbit
        .as_ref()
        .ok_or_else(|| missing("orbit", app))
}

/// The motion of the analysis's orbit as the explorer names it: "period-k", or, when it is not
/// periodic, "chaotic" or "quasi-periodic" where λ or K tell them apart (else "not periodic").
fn orbit_motion(app: &App, o: &rubscope::analysis::point::OrbitData) -> String {
    let a = &app.results.analysis;
    let shape = Some(rubscope::analysis::poincare::section_shape(&o.poincare));
    crate::tui::app::motion(
        o.periodicity,
        shape,
        a.lambda,
        a.zero_one.as_ref().map(|z| z.k),
    )
}

fn orbit(app: &App) -> CliResult<paper::OrbitData<'_>> {
    let o = computed_orbit(app)?;
    Ok(paper::OrbitData {
        omega: o.omega,
        phase: &o.phase,
        section: &o.poincare,
        periods: o.poincare.len().min(rubscope::worker::ORBIT_PERIODS),
        periodicity: orbit_motion(app, o),
    })
}

fn orbit_xy(app: &App) -> CliResult<paper::OrbitXyData<'_>> {
    let o = computed_orbit(app)?;
    Ok(paper::OrbitXyData {
        omega: o.omega,
        xy: &o.xy,
        section: &o.poincare_xy,
        periods: o.poincare_xy.len().min(rubscope::worker::ORBIT_PERIODS),
        periodicity: orbit_motion(app, o),
    })
}

/// Why the analysis solved no orbit at the cursor, in a few words.
fn floquet_failure(app: &App) -> String {
    use rubscope::analysis::point::FloquetAtPoint;
    match &app.results.analysis.floquet {
        Some(FloquetAtPoint::NotPeriodic) => "the motion there is not periodic".into(),
        Some(FloquetAtPoint::Failed(why)) => why.clone(),
        Some(FloquetAtPoint::Orbit { .. }) | None => "the analysis has not solved it".into(),
    }
}

/// The periodic orbit the explorer's Floquet view shows at the cursor: solved there, else the
/// nearest continued one ([`App::orbit_at_cursor`]).
fn floquet(app: &App) -> CliResult<paper::FloquetData<'_>> {
    let o = app.orbit_at_cursor().ok_or_else(|| {
        failed(format!(
            "no periodic orbit at ω = {}: {}, and no continued orbit is there",
            app.cursor(),
            floquet_failure(app)
        ))
    })?;
    let p = o.point;
    let source = if o.solved {
        format!("solved by Newton on P^{} at this ω", o.period)
    } else {
        format!(
            "the continued orbit nearest the cursor's ω = {}",
            paper::short(app.cursor(), 6)
        )
    };
    Ok(paper::FloquetData {
        omega: p.param,
        period: o.period,
        multipliers: &p.multipliers,
        stable: p.stable,
        mu_max: p.mu_max,
        source,
    })
}

fn spectrum(app: &App) -> CliResult<paper::SpectrumData<'_>> {
    let s = app
        .results
        .analysis
        .spectrum
        .as_ref()
        .ok_or_else(|| missing("spectrum", app))?;
    Ok(paper::SpectrumData {
        omega: s.omega,
        points: &s.points,
        broadband: s.broadband,
    })
}

fn zero_one(app: &App) -> CliResult<paper::ZeroOneData<'_>> {
    let z = app
        .results
        .analysis
        .zero_one
        .as_ref()
        .ok_or_else(|| missing("0-1 test", app))?;
    if z.pq.is_empty() {
        return Err(failed(format!(
            "the 0-1 test at ω = {} has no walk to draw: {}",
            z.omega,
            z.warnings.first().map_or("r is constant", String::as_str)
        )));
    }
    Ok(paper::ZeroOneData {
        omega: z.omega,
        c: z.c,
        pq: &z.pq,
        mc: &z.mc,
        k: z.k,
    })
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
        THEME,
        Some(d),
        Needs {
            k_omega: true,
            ..Needs::of(crate::tui::view::Panel::Bifurcation)
        },
    )
    .map_err(failed)?;
    let cases: Vec<App> = PAPER_OMEGAS
        .iter()
        .map(|&w| compute_analysis_at(&whole, w).map_err(failed))
        .collect::<CliResult<_>>()?;
    let name = |n: u8| dir.join(format!("fig{n}.{}", format.extension()));
    let origin = from_command_line(preset, preset_args);
    let prov = |f: FigureName| provenance(preset, &origin, args.branch, f);

    write(
        &bifurcation(&whole, &prov(FigureName::Bifurcation)),
        &name(2),
        format,
    )?;
    // Figs. 3–5 at several ω: the caption says each started from the branch.
    let fig3: Vec<(paper::OrbitData, paper::SpectrumData)> = cases
        .iter()
        .map(|a| Ok((orbit(a)?, spectrum(a)?)))
        .collect::<CliResult<_>>()?;
    write(
        &paper::fig3(&fig3, &prov(FigureName::Paper)),
        &name(3),
        format,
    )?;
    // Fig. 4: the regular and the chaotic case of the 0-1 test.
    let fig4: Vec<paper::ZeroOneData> =
        cases[1..].iter().map(zero_one).collect::<CliResult<_>>()?;
    write(
        &paper::fig4(&fig4, &prov(FigureName::Paper)),
        &name(4),
        format,
    )?;
    write(
        &k_omega(&whole, args.branch, &prov(FigureName::Paper)),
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

/// Where the explorer's parameters come from: "preset paper", or once changed there "preset
/// paper modified in the explorer (μ 0.200 → 0.300)" ([`App::changes`]).
fn from_explorer(app: &App) -> String {
    let changes = app.changes();
    match (changes.is_empty(), app.modified()) {
        (true, false) => format!("preset {}", app.baseline.name),
        (true, true) => format!("preset {} modified in the explorer", app.baseline.name),
        (false, _) => format!(
            "preset {} modified in the explorer ({})",
            app.baseline.name,
            changes.join(", ")
        ),
    }
}

/// The caption lines after the figure's description: where the parameters come from
/// (`origin`, see [`from_command_line`] and [`from_explorer`]), the parameters, the sweep, the
/// branch, and (for the 0-1 figures) the test's settings.
fn provenance(preset: &Preset, origin: &str, branch: Branch, name: FigureName) -> Vec<String> {
    let m = &preset.model;
    let s = &preset.sweep;
    let i = &preset.integrator;
    let z = &preset.zero_one;
    let g = paper::short;
    let start = match (name, branch) {
        (FigureName::Bifurcation, _) => "both sweeps start at rest at their ends".to_string(),
        (_, Branch::Rest) => format!("started at rest at ω = {}", g(m.omega, 4)),
        (FigureName::KOmega | FigureName::Paper, b) => {
            format!("each ω started from the {} sweep's state", branch_name(b))
        }
        (_, b) => format!(
            "started from the {} sweep's state at ω = {}",
            branch_name(b),
            g(m.omega, 4)
        ),
    };
    let mut lines = vec![format!(
        "rubscope {}, {origin}: u = {}, ζ = {}, g′ = {}, μ = {}, ω_s = {}, γ = {}; \
             sweep ω {}–{} in {} steps, {} transient (ended early once periodic to {:e}) and {} \
             recorded periods at each ω ({}); {} rtol = {:e}, atol = {:e}; {start}.",
        env!("CARGO_PKG_VERSION"),
        g(m.u, 6),
        g(m.zeta, 6),
        g(m.g, 6),
        g(m.mu, 6),
        g(m.omega_s, 6),
        g(m.gamma, 6),
        g(s.from, 6),
        g(s.to, 6),
        s.steps,
        s.transient_periods,
        s.settle_tolerance,
        s.record_periods,
        match s.recording {
            rubscope::analysis::sweep::Recording::EveryPeriod => "every one integrated",
            _ => "a settled stable cycle repeated",
        },
        format!("{:?}", i.method).to_lowercase(),
        i.rtol,
        i.atol,
    )];
    if matches!(
        name,
        FigureName::Pq | FigureName::Msd | FigureName::KOmega | FigureName::Paper
    ) {
        lines.push(format!(
            "0-1 test: {} samples of r every T/4 after {} periods, n_cut = {}, {} random c ({} range, seed {}).",
            z.samples, z.transient_periods, z.n_cut, z.c_count, z.c_range, z.seed
        ));
    }
    lines
}

#[cfg(test)]
mod screen_tests {
    use super::*;
    use crate::tui::app::AnalysisView;

    #[test]
    fn e_draws_the_panels_on_screen_and_says_what_it_cannot_draw_yet() {
        let mut app = App::new(Preset::default(), THEME);
        let names = |app: &App| -> Vec<&'static str> {
            screen_figures(app).into_iter().map(|(n, _)| n).collect()
        };
        assert_eq!(names(&app), vec!["bifurcation", "phase", "k-omega"]);
        // Nothing computed yet: the diagrams are drawn (empty), the analysis says why not.
        let figs = screen_figures(&app);
        assert!(figs[0].1.is_ok() && figs[2].1.is_ok());
        let why = figs[1].1.as_ref().err().cloned().unwrap_or_default();
        assert!(why.contains("no orbit"), "{why}");
        app.view = AnalysisView::ZeroOne;
        assert_eq!(names(&app), vec!["bifurcation", "pq", "msd", "k-omega"]);
        app.view = AnalysisView::Spectrum;
        assert_eq!(names(&app), vec!["bifurcation", "spectrum", "k-omega"]);
        // The x–y orbit and the Floquet view: drawn once their data is there.
        app.view = AnalysisView::Orbit;
        assert_eq!(names(&app), vec!["bifurcation", "orbit-xy", "k-omega"]);
        assert!(screen_figures(&app)[1].1.is_err());
        app.view = AnalysisView::Floquet;
        assert_eq!(names(&app), vec!["bifurcation", "floquet", "k-omega"]);
        let why = screen_figures(&app)[1].1.as_ref().err().cloned();
        assert!(why.is_some_and(|w| w.contains("no periodic orbit")));
    }

    #[test]
    fn e_and_figure_bifurcation_draw_the_continued_orbits_their_marks_and_the_cursor() {
        use rubscope::figure::{Mark as Drawn, Marker};
        use rubscope::orbit::BifurcationKind;
        let family = crate::tui::view::orbits::first_doubling_family().clone();
        // The located period doublings, as (ω, r of the first stroboscopic point there),
        // straight from the family.
        let doublings: Vec<(f64, f64)> = family
            .bifurcations
            .iter()
            .filter(|b| b.kind == BifurcationKind::PeriodDoubling)
            .map(|b| (b.param, b.state[0].hypot(b.state[1])))
            .collect();
        assert!(!doublings.is_empty(), "the fixture has its first doubling");
        let mut app = App::new(Preset::default(), THEME);
        app.preset.model.omega = 4.55;
        app.results.root.family = Some(family.clone());
        let fig = bifurcation(&app, &[]);
        let series = &fig.panels[0].series;
        let by_label = |l: &str| series.iter().find(|s| s.label.as_deref() == Some(l));
        let pd = by_label("period doubling (PD)").expect("a PD legend entry");
        assert_eq!(pd.points, doublings);
        assert!(matches!(
            pd.mark,
            Drawn::Points {
                marker: Marker::Diamond,
                ..
            }
        ));
        // Stable parts solid, unstable dashed, each named once in the legend.
        let stable = by_label("stable periodic orbit (continued)").expect("stable");
        let unstable = by_label("unstable periodic orbit (continued)").expect("unstable");
        assert!(matches!(stable.mark, Drawn::Line { dashed: false, .. }));
        assert!(matches!(unstable.mark, Drawn::Line { dashed: true, .. }));
        // Every branch point's r is on some strand (k strands for a period-k branch).
        let on_strands: usize = series
            .iter()
            .filter(|s| s.colour == rubscope::figure::colour::BLACK)
            .map(|s| s.points.len())
            .sum();
        let branch_points: usize = family
            .branches
            .iter()
            .map(|b| b.points.len() * b.period)
            .sum();
        assert!(
            on_strands >= branch_points,
            "{on_strands} < {branch_points}"
        );
        let cursor = by_label("cursor ω = 4.55").expect("the cursor");
        assert!(cursor.points.iter().all(|p| p.0 == 4.55));
        assert!(
            fig.caption[0].contains("dashed where unstable"),
            "{:?}",
            fig.caption
        );
    }

    #[test]
    fn e_says_the_preset_was_modified_and_what_changed() {
        let mut app = App::new(Preset::default(), THEME);
        let caption = |app: &App| screen_figures(app)[0].1.clone().unwrap().caption[1].clone();
        assert!(caption(&app).contains("preset paper:"), "{}", caption(&app));
        app.preset.model.mu = 0.3;
        let text = caption(&app);
        assert!(
            text.contains("preset paper modified in the explorer (μ 0.200 → 0.300)"),
            "{text}"
        );
        assert!(text.contains("μ = 0.3"), "{text}");
    }

    #[test]
    fn e_draws_the_x_y_orbit_and_the_floquet_multipliers_at_the_cursor() {
        use rubscope::analysis::poincare::Periodicity;
        use rubscope::analysis::point::{FloquetAtPoint, OrbitData};
        let mut app = App::new(Preset::default(), THEME);
        let w = app.cursor();
        app.results.analysis.omega = w;
        app.results.analysis.orbit = Some(OrbitData {
            omega: w,
            phase: vec![(1.0, 0.0); 3],
            poincare: vec![(1.0, 0.0)],
            poincare_xy: vec![(0.6, -0.8)],
            xy: vec![(0.6, -0.8), (0.0, 1.0), (-0.6, -0.8)],
            trajectory: Vec::new(),
            periodicity: Periodicity::Period(1),
        });
        app.view = AnalysisView::Orbit;
        let fig = screen_figures(&app).remove(1).1.unwrap();
        assert!(
            fig.panels[0].title.contains("period-1"),
            "{}",
            fig.panels[0].title
        );
        let series = &fig.panels[0].series;
        assert_eq!(series[1].points.len(), 3, "the orbit");
        assert_eq!(series[2].points, vec![(0.6, -0.8)], "the section in (x, y)");
        assert!(fig.panels[0].equal_scale);
        // Not periodic, with λ > 0: named as the explorer names it, not "not periodic".
        let mut chaotic = app.results.analysis.orbit.clone().unwrap();
        chaotic.periodicity = Periodicity::NotPeriodic;
        app.results.analysis.orbit = Some(chaotic);
        app.results.analysis.lambda = Some(0.4);
        let title = screen_figures(&app).remove(1).1.unwrap().panels[0]
            .title
            .clone();
        assert!(title.ends_with("chaotic"), "{title}");
        assert_eq!(app.motion_at_cursor().as_deref(), Some("chaotic"));
        let point = rubscope::orbit::BranchPoint {
            param: w,
            state: [0.6, -0.8, 0.0, 0.0],
            points: vec![[0.6, -0.8, 0.0, 0.0]],
            r: 1.0,
            stable: true,
            multipliers: [[-0.5, 0.0], [0.2, 0.4], [0.2, -0.4], [0.1, 0.0]],
            mu_max: 0.5,
            min_r: 0.9,
            max_r: 1.0,
            contact_intervals: 1,
        };
        app.results.analysis.floquet = Some(FloquetAtPoint::Orbit {
            period: 1,
            point: point.clone(),
        });
        app.view = AnalysisView::Floquet;
        let fig = screen_figures(&app).remove(1).1.unwrap();
        let panel = &fig.panels[0];
        assert!(panel.title.contains("period-1"), "{}", panel.title);
        let marks = &panel.series.last().unwrap().points;
        let want: Vec<(f64, f64)> = point.multipliers.iter().map(|m| (m[0], m[1])).collect();
        assert_eq!(
            *marks, want,
            "the multipliers (all within the plot's reach)"
        );
        assert!(
            fig.caption[0].contains("solved by Newton"),
            "{:?}",
            fig.caption
        );
    }
}
