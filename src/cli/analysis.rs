//! The analysis subcommands: zero-one, k-sweep, spectrum, lyapunov.

use std::io::Read as _;
use std::path::Path;

use rubscope::analysis::k_sweep::{KOmega, KPoint};
use rubscope::analysis::lyapunov::LyapunovSettings;
use rubscope::analysis::run_analyses::{
    AnalysisError, SpectrumSettings, ZERO_ONE_SAMPLES_PER_PERIOD, full_spectrum_of_z,
    lyapunov_of_rotor, spectrum_of_r, zero_one_of_r,
};
use rubscope::analysis::spectrum::Window;
use rubscope::analysis::sweep::{Direction, MAX_STEPS, Sweep};
use rubscope::analysis::zero_one::settings::MAX_SAMPLES;
use rubscope::analysis::zero_one::{self, CRange, RECOMMENDED_LEN_PER_NCUT};
use rubscope::model::Params;
use rubscope::preset::Preset;
use rubscope::simulate::{CancelToken, Simulation};

use super::{
    Branch, CliError, CliResult, DirectionArg, Format, KSweepArgs, LyapunovArgs, Output, PointArgs,
    Progress, SpectrumArgs, ZeroOneArgs, fail, note_input, run_transient, say, setting_error,
    start_state, transient_periods, usage,
};

/// The model parameters at the requested ω, validated.
fn point_params(preset: &Preset, point: &PointArgs) -> CliResult<Params> {
    let mut params = preset.model;
    if let Some(w) = point.omega {
        params.omega = w;
    }
    params
        .validate()
        .map_err(|e| setting_error(&e.into(), &[("model.omega", point.omega.is_some())]))?;
    Ok(params)
}

/// The branch as the command line spells it, for the JSON record.
pub fn branch_name(branch: Branch) -> &'static str {
    match branch {
        Branch::Rest => "rest",
        Branch::Up => "up",
        Branch::Down => "down",
    }
}

pub use rubscope::io::computed_preset;

/// A simulation at the requested ω, started at rest or on a branch.
fn point_simulation(
    preset: &Preset,
    point: &PointArgs,
    cancel: &CancelToken,
) -> CliResult<Simulation> {
    let params = point_params(preset, point)?;
    let start = start_state(preset, params.omega, point.branch, cancel)?;
    Ok(Simulation::new(&params, &preset.integrator, start))
}

/// The largest series file `--input` reads (a series of 10⁸ numbers in CSV fits).
pub const MAX_SERIES_FILE_BYTES: u64 = 4 << 30;

/// The longest line of a series file.
const MAX_SERIES_LINE_BYTES: u64 = 1 << 16;

/// Numbers from a file: one per line, or column `column` (1-based) of a CSV/whitespace table.
/// Leading lines that do not parse (headers) and `#` comments are skipped. Only a regular file
/// of at most [`MAX_SERIES_FILE_BYTES`] is read (not a FIFO or a device such as /dev/zero), line
/// by line, and at most `max_values` numbers are kept.
pub fn read_series(path: &Path, column: usize, max_values: usize) -> CliResult<Vec<f64>> {
    use std::io::BufRead;
    if column == 0 {
        return Err(usage("--column counts from 1"));
    }
    let shown = path.display();
    let file =
        rubscope::preset::open_regular_file(path, MAX_SERIES_FILE_BYTES).map_err(|e| CliError {
            message: format!("cannot read {shown}: {e}"),
            code: 1,
        })?;
    let mut reader = std::io::BufReader::new(file);
    let mut out = Vec::new();
    let mut widest = 0usize;
    let mut raw = Vec::new();
    let mut i = 0usize;
    loop {
        raw.clear();
        let n = (&mut reader)
            .take(MAX_SERIES_LINE_BYTES + 1)
            .read_until(b'\n', &mut raw)
            .map_err(|e| CliError {
                message: format!("cannot read {shown}: {e}"),
                code: 1,
            })?;
        if n == 0 {
            break;
        }
        i += 1;
        if n as u64 > MAX_SERIES_LINE_BYTES {
            return fail(format!(
                "{shown}:{i}: a line longer than {MAX_SERIES_LINE_BYTES} bytes: not a series of numbers"
            ));
        }
        let Ok(line) = std::str::from_utf8(&raw) else {
            return fail(format!("{shown}:{i}: not text (invalid UTF-8)"));
        };
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line
            .split([',', ';', '\t', ' '])
            .filter(|f| !f.is_empty())
            .collect();
        widest = widest.max(fields.len());
        let field = fields.get(column - 1).copied();
        let value = field.and_then(|f| f.trim().trim_matches('"').parse::<f64>().ok());
        match value {
            Some(v) if v.is_finite() => {
                if out.len() >= max_values {
                    return fail(format!(
                        "{shown}: more than {max_values} numbers (the longest series the 0-1 test takes)"
                    ));
                }
                out.push(v)
            }
            Some(_) => {
                return fail(format!("{shown}:{i}: non-finite value"));
            }
            None if out.is_empty() => continue, // a header
            None if field.is_none() => {
                return fail(format!(
                    "{shown}:{i}: --column {column} is out of range: the line has {} columns",
                    fields.len()
                ));
            }
            None => {
                return fail(format!(
                    "{shown}:{i}: expected a number in column {column}, found `{}`",
                    field.unwrap_or("")
                ));
            }
        }
    }
    if out.is_empty() {
        if column > widest && widest > 0 {
            return Err(usage(format!(
                "--column {column} is out of range: {shown} has at most {widest} columns"
            )));
        }
        return fail(format!("{shown}: no numbers found"));
    }
    Ok(out)
}

use rubscope::io::zero_one::zero_one_csv;

pub fn zero_one(args: &ZeroOneArgs, preset: &Preset) -> CliResult {
    let mut zo = preset.zero_one;
    zo.samples = args.samples.unwrap_or(zo.samples);
    zo.n_cut = args.ncut.unwrap_or(zo.n_cut);
    zo.c_count = args.cs.unwrap_or(zo.c_count);
    zo.seed = args.seed.unwrap_or(zo.seed);
    if let Some(r) = &args.c_range {
        zo.c_range = r
            .parse::<CRange>()
            .map_err(|e| usage(format!("--c-range: {e}")))?;
    }
    let flags = [
        ("zero_one.samples", args.samples.is_some()),
        ("zero_one.n_cut", args.ncut.is_some()),
        ("zero_one.c_count", args.cs.is_some()),
        ("zero_one.seed", args.seed.is_some()),
    ];
    if args.input.is_some() && args.samples.is_some() {
        return Err(usage(
            "--samples sets the length of the simulated series: with --input the file's length is used",
        ));
    }
    if args.input.is_none() && args.column.is_some() {
        return Err(usage(
            "--column picks the column of the --input FILE: give --input too",
        ));
    }
    if let Some(path) = &args.input {
        note_input(path);
    }
    let mut out = Output::open(&args.out)?;
    let cancel = CancelToken::new();
    let progress = Progress::new();
    let (omega, result) = match &args.input {
        Some(path) => {
            let series = read_series(path, args.column.unwrap_or(1), MAX_SAMPLES)?;
            // The series' length plays the part of zero_one.samples, and n_cut follows it.
            zo.samples = series.len();
            if args.ncut.is_none() {
                zo.n_cut = series.len() / RECOMMENDED_LEN_PER_NCUT;
            }
            zo.validate().map_err(|e| match e.key {
                "n_cut" if args.ncut.is_none() => usage(format!(
                    "--input: the series has {} numbers, too few for the 0-1 test: it needs at \
                     least {} (n_cut = length/{RECOMMENDED_LEN_PER_NCUT} must be at least 2)",
                    series.len(),
                    2 * RECOMMENDED_LEN_PER_NCUT
                )),
                "samples" => {
                    let mut e = setting_error(&e, &flags);
                    e.message =
                        super::replace_word(&e.message, "zero_one.samples", "the series length");
                    e.message = super::replace_word(&e.message, "samples", "length");
                    e
                }
                _ => setting_error(&e, &flags),
            })?;
            let cfg = zo.config(zero_one::default_threads());
            let r =
                zero_one::regular_if_constant(zero_one::zero_one_test(&series, &cfg, &|| false));
            (None, r.map_err(AnalysisError::ZeroOne))
        }
        None => {
            zo.validate().map_err(|e| setting_error(&e, &flags))?;
            let mut sim = point_simulation(preset, &args.point, &cancel)?;
            progress.update(|| {
                format!(
                    "integrating {} periods",
                    zo.samples / ZERO_ONE_SAMPLES_PER_PERIOD + zo.transient_periods
                )
            });
            let r =
                zero_one_of_r(&mut sim, &zo, zero_one::default_threads(), &cancel).map(|(r, _)| r);
            (Some(sim.params().omega), r)
        }
    };
    progress.done();
    let result = result?;
    match args.out.format {
        Format::Csv => {
            out.write_str(&zero_one_csv(&result))?;
            for w in &result.warnings {
                say(&format!("rubscope: warning: {w}"));
            }
        }
        Format::Json => {
            let computed = omega.map(|w| computed_preset(preset, &preset.model.with_omega(w)));
            out.write_json(&rubscope::io::zero_one::zero_one_json(
                &result,
                &zo,
                omega,
                computed.as_ref(),
                args.input.is_none().then(|| branch_name(args.point.branch)),
            ))?;
        }
    }
    out.finish()
}

pub fn k_sweep(args: &KSweepArgs, preset: &Preset) -> CliResult {
    let directions: &[Direction] = match args.direction {
        DirectionArg::Up => &[Direction::Up],
        DirectionArg::Down => &[Direction::Down],
        DirectionArg::Both => &Direction::BOTH,
    };
    let (omegas, grid) = k_grids(args, preset)?;
    let mut out = Output::open(&args.out)?;
    let sweep = Sweep {
        params: preset.model,
        integrator: preset.integrator,
        settings: grid,
    };
    let cancel = CancelToken::new();
    let progress = Progress::new();
    let states = branch_states(&sweep, directions, &cancel, &progress)?;
    let job = KOmega {
        params: preset.model,
        integrator: preset.integrator,
        zero_one: preset.zero_one,
        lyapunov: args.lyapunov.then(LyapunovSettings::default),
    };
    let mut curves: Vec<(Direction, Vec<KPoint>)> = Vec::new();
    for &direction in directions {
        let results = k_curve(
            &job,
            direction,
            &states[direction as usize],
            &omegas,
            &cancel,
            &progress,
        )?;
        curves.push((direction, results));
    }
    progress.done();
    let both = directions.len() == 2;
    match args.out.format {
        Format::Csv => out.write_str(&rubscope::io::zero_one::k_omega_csv(
            &curves,
            both,
            args.lyapunov,
        ))?,
        Format::Json => out.write_json(&rubscope::io::zero_one::k_omega_json(
            &curves,
            preset,
            &grid,
            &if both {
                "both".to_string()
            } else {
                directions[0].to_string()
            },
        ))?,
    }
    out.finish()
}

/// The ω of the K–ω curve (`--from`, `--to`, `--steps`, or the explorer's K grid) and the
/// continuation grid that gives each its start: the preset's ω spacing over the K range (with
/// the defaults: the preset's grid, the explorer's branches), its size checked before anything
/// is allocated.
fn k_grids(
    args: &KSweepArgs,
    preset: &Preset,
) -> CliResult<(Vec<f64>, rubscope::analysis::sweep::SweepSettings)> {
    let s = &preset.sweep;
    let mut k_grid = preset.sweep;
    k_grid.from = args.from.unwrap_or(s.from);
    k_grid.to = args.to.unwrap_or(s.to);
    k_grid.steps = args.steps.unwrap_or(rubscope::analysis::k_sweep::K_POINTS);
    k_grid.validate().map_err(|e| {
        setting_error(
            &e,
            &[
                ("sweep.from", args.from.is_some()),
                ("sweep.to", args.to.is_some()),
                ("sweep.steps", args.steps.is_some()),
            ],
        )
    })?;
    let omegas: Vec<f64> = if args.from.is_none() && args.to.is_none() && args.steps.is_none() {
        rubscope::analysis::k_sweep::k_grid(s)
    } else {
        (0..k_grid.steps).map(|i| k_grid.omega_at(i)).collect()
    };
    let d_omega = (s.to - s.from) / (s.steps - 1) as f64;
    let needed = ((k_grid.to - k_grid.from) / d_omega).round() + 1.0;
    if !needed.is_finite() || needed > MAX_STEPS as f64 {
        return Err(usage(format!(
            "k-sweep follows the continuation branch at the preset's spacing Δω = {d_omega:.3e} (sweep.from, sweep.to, sweep.steps): --from {} --to {} would need {needed:.0} continuation steps, at most {MAX_STEPS}; narrow the range or lower sweep.steps",
            k_grid.from, k_grid.to
        )));
    }
    let mut grid = preset.sweep;
    grid.from = k_grid.from;
    grid.to = k_grid.to;
    grid.steps = (needed as usize).max(2);
    Ok((omegas, grid))
}

/// Branch states by direction: (ω, the state the sweep's step at ω started from).
type BranchStates = [Vec<(f64, rubscope::model::State)>; 2];

/// Run the continuation sweep in `directions` and keep each step's start.
fn branch_states(
    sweep: &Sweep,
    directions: &[Direction],
    cancel: &CancelToken,
    progress: &Progress,
) -> CliResult<BranchStates> {
    let grid = sweep.settings;
    let states: std::sync::Mutex<BranchStates> = std::sync::Mutex::new([Vec::new(), Vec::new()]);
    let outcome = sweep.run_concurrently(directions, cancel, &|step| {
        progress.update(|| {
            format!(
                "continuation sweep {}: {}/{}",
                step.direction,
                step.order + 1,
                grid.steps
            )
        });
        if let Ok(mut st) = states.lock() {
            st[step.direction as usize].push((step.omega, step.start));
        }
    });
    for r in outcome {
        r?;
    }
    Ok(states.into_inner().unwrap_or_default())
}

/// K at every ω of `omegas`, each started from the nearest state of `branch`, in ω order.
fn k_curve(
    job: &KOmega,
    direction: Direction,
    branch: &[(f64, rubscope::model::State)],
    omegas: &[f64],
    cancel: &CancelToken,
    progress: &Progress,
) -> CliResult<Vec<KPoint>> {
    let points: Vec<(f64, rubscope::model::State)> = omegas
        .iter()
        .map(|&w| {
            let nearest = branch
                .iter()
                .min_by(|a, b| (a.0 - w).abs().total_cmp(&(b.0 - w).abs()))
                .map_or(rubscope::model::Rotor::initial_state(), |s| s.1);
            (w, nearest)
        })
        .collect();
    let results = std::sync::Mutex::new(Vec::<KPoint>::new());
    let done = std::sync::atomic::AtomicUsize::new(0);
    job.run(&points, zero_one::default_threads(), cancel, &|p| {
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        progress.update(|| {
            format!(
                "K on the {direction} branch at {n}/{} values of ω",
                points.len()
            )
        });
        if let Ok(mut r) = results.lock() {
            r.push(p);
        }
    })?;
    let mut results = results.into_inner().unwrap_or_default();
    results.sort_by_key(|p| p.index);
    Ok(results)
}

pub fn spectrum(args: &SpectrumArgs, preset: &Preset) -> CliResult {
    let window: Window = args
        .window
        .parse()
        .map_err(|e| usage(format!("--window: {e}")))?;
    if args.samples_per_period < 2 || args.periods < 2 {
        return Err(usage(
            "--periods and --samples-per-period must be at least 2",
        ));
    }
    if args
        .periods
        .checked_mul(args.samples_per_period)
        .is_none_or(|n| n > 1 << 26)
    {
        return Err(usage(
            "--periods × --samples-per-period must be at most 2^26 (67 million)",
        ));
    }
    let mut out = Output::open(&args.out)?;
    let cancel = CancelToken::new();
    let mut sim = point_simulation(preset, &args.point, &cancel)?;
    let settings = SpectrumSettings {
        samples_per_period: args.samples_per_period,
        periods: args.periods,
        window,
    };
    let transient = transient_periods(args.transient, preset)?;
    let progress = Progress::new();
    run_transient(&mut sim, transient, &cancel, &progress, "transient")?;
    progress.update(|| format!("sampling {} periods", settings.periods));
    if args.full {
        let s = full_spectrum_of_z(&mut sim, 0, &settings, &cancel)?;
        progress.done();
        let omega = sim.params().omega;
        return match args.out.format {
            Format::Csv => {
                out.write_str(&rubscope::io::spectrum::full_spectrum_csv(&s, omega))?;
                out.finish()
            }
            Format::Json => {
                out.write_json(&rubscope::io::spectrum::full_spectrum_json(
                    &s,
                    omega,
                    window,
                    &computed_preset(preset, sim.params()),
                    branch_name(args.point.branch),
                ))?;
                out.finish()
            }
        };
    }
    let s = spectrum_of_r(&mut sim, 0, &settings, &cancel)?;
    progress.done();
    let f_omega = sim.params().omega / std::f64::consts::TAU;
    let freq_over_omega: Vec<f64> = s
        .freq_over(f_omega)
        .map_err(AnalysisError::Spectrum)?
        .collect();
    match args.out.format {
        Format::Csv => {
            out.write_str(&rubscope::io::spectrum::spectrum_csv(&s, &freq_over_omega))?
        }
        Format::Json => out.write_json(&rubscope::io::spectrum::spectrum_json(
            &s,
            &freq_over_omega,
            sim.params().omega,
            window,
            &computed_preset(preset, sim.params()),
            branch_name(args.point.branch),
        ))?,
    }
    out.finish()
}

/// The two trajectories of `lyapunov` are integrated at min(integrator.rtol, integrator.atol,
/// this), as `lyapunov_of_rotor` tightens them ...
pub const LYAPUNOV_TOLERANCE: f64 = 1e-10;
/// ... and `--separation` δ₀ must be at least this many times that tolerance ...
pub const SEPARATION_OVER_TOLERANCE: f64 = 100.0;
/// ... and at most this (about the contact penetration r − 1).
pub const MAX_SEPARATION: f64 = 1e-4;
/// The most `--intervals`.
pub const MAX_LYAPUNOV_INTERVALS: usize = 10_000_000;

/// The help of `lyapunov --separation`, from the constants its check uses.
pub fn separation_help() -> String {
    format!(
        "Initial separation δ₀, in [{:e}, {MAX_SEPARATION:e}] ({SEPARATION_OVER_TOLERANCE} × the \
         tolerance min(integrator.rtol, integrator.atol, {LYAPUNOV_TOLERANCE:e}) at the bottom; see \
         README: Numerics)",
        SEPARATION_OVER_TOLERANCE * LYAPUNOV_TOLERANCE
    )
}

pub fn lyapunov(args: &LyapunovArgs, preset: &Preset) -> CliResult {
    // The two trajectories are integrated at a tolerance of at most 1e-10: the separation must
    // stay far above it. At ω = 3.6 (λ = −0.36): δ₀ = 1e-9 is 1% off, 1e-10 gives +0.005 and
    // 1e-12 gives +2.3. Above 1e-4 δ₀ is as large as the contact penetration r − 1.
    let tolerance = preset
        .integrator
        .rtol
        .min(preset.integrator.atol)
        .min(LYAPUNOV_TOLERANCE);
    let smallest = SEPARATION_OVER_TOLERANCE * tolerance;
    if !(args.separation.is_finite() && (smallest..=MAX_SEPARATION).contains(&args.separation)) {
        return Err(usage(format!(
            "--separation must be in [{smallest:e}, {MAX_SEPARATION:e}] (got {}): below, the integration error (tolerance {tolerance:e}) swamps the separation and λ comes out too large; above, it is as large as the contact penetration r − 1",
            rubscope::model::short_number(args.separation)
        )));
    }
    if args.intervals == 0 || args.intervals > MAX_LYAPUNOV_INTERVALS {
        return Err(usage(format!(
            "--intervals must be in 1..={MAX_LYAPUNOV_INTERVALS}"
        )));
    }
    let mut out = Output::open(&args.out)?;
    let cancel = CancelToken::new();
    let params = point_params(preset, &args.point)?;
    let start = start_state(preset, params.omega, args.point.branch, &cancel)?;
    let progress = Progress::new();
    let settings = LyapunovSettings {
        intervals: args.intervals,
        separation: args.separation,
        ..LyapunovSettings::DEFAULT
    };
    let transient = transient_periods(args.transient, preset)?;
    let r = lyapunov_of_rotor(
        &params,
        &preset.integrator,
        start,
        transient,
        &settings,
        &cancel,
        |d, t| progress.update(|| format!("Lyapunov exponent: {d}/{t} periods")),
    )?;
    progress.done();
    match args.out.format {
        Format::Csv => out.write_str(&rubscope::io::spectrum::lyapunov_csv(&r))?,
        Format::Json => out.write_json(&rubscope::io::spectrum::lyapunov_json(
            &r,
            params.omega,
            args.separation,
            args.intervals,
            &computed_preset(preset, &params),
            branch_name(args.point.branch),
        ))?,
    }
    out.finish()
}
