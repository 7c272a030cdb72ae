//! The analysis subcommands: zero-one, k-sweep, spectrum, lyapunov.

use std::fmt::Write as _;
use std::io::Read as _;
use std::path::Path;

use serde_json::json;

use rubscope::analysis::k_sweep::{KOmega, KPoint};
use rubscope::analysis::lyapunov::LyapunovSettings;
use rubscope::analysis::rotor::{
    AnalysisError, SpectrumSettings, lyapunov_of_rotor, spectrum_of_r, zero_one_of_r,
};
use rubscope::analysis::spectrum::Window;
use rubscope::analysis::sweep::{Direction, MAX_STEPS, Sweep};
use rubscope::analysis::zero_one::{self, CRange, ZeroOneError, ZeroOneResult};
use rubscope::model::Params;
use rubscope::preset::{MAX_SAMPLES, Preset, ZeroOneSettings};
use rubscope::simulate::{CancelToken, Simulation};

use super::{
    CliError, CliResult, DirectionArg, Format, KSweepArgs, LyapunovArgs, Output, PointArgs,
    Progress, SpectrumArgs, ZeroOneArgs, fail, note_input, preset_json, run_transient, say,
    setting_error, start_state, transient_periods,
};

fn usage(message: impl Into<String>) -> CliError {
    CliError {
        message: message.into(),
        code: 2,
    }
}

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
            ZeroOneSettings {
                samples: series.len(),
                ..zo
            }
            .validate()
            .map_err(|e| match e.key {
                // The series' length plays the part of zero_one.samples.
                "samples" => usage(e.message_for("the series length")),
                _ => setting_error(&e, &flags),
            })?;
            let cfg = zo.config(zero_one::default_threads());
            let r = zero_one::zero_one_test(&series, &cfg, &|| false);
            (None, r.map_err(AnalysisError::ZeroOne))
        }
        None => {
            zo.validate().map_err(|e| setting_error(&e, &flags))?;
            let mut sim = point_simulation(preset, &args.point, &cancel)?;
            progress.update(|| {
                format!(
                    "integrating {} periods",
                    zo.samples / 4 + zo.transient_periods
                )
            });
            let r =
                zero_one_of_r(&mut sim, &zo, zero_one::default_threads(), &cancel).map(|(r, _)| r);
            (Some(sim.params().omega), r)
        }
    };
    progress.done();
    let result = match result {
        Ok(r) => r,
        // A constant series has no dynamics: regular by definition.
        Err(AnalysisError::ZeroOne(ZeroOneError::ConstantSeries { .. })) => ZeroOneResult {
            k: 0.0,
            c: Vec::new(),
            kc: Vec::new(),
            summary: [0.0; 5],
            k_loglog: f64::NAN,
            warnings: vec!["the series is constant: regular motion, K = 0".into()],
        },
        Err(e) => return Err(e.into()),
    };
    match args.out.format {
        Format::Csv => {
            let mut buf = String::from("c,kc\n");
            for (c, k) in result.c.iter().zip(&result.kc) {
                let _ = writeln!(buf, "{c},{k}");
            }
            out.write_str(&buf)?;
            for w in &result.warnings {
                say(&format!("rubscope: warning: {w}"));
            }
        }
        Format::Json => {
            let finite = |v: f64| if v.is_finite() { json!(v) } else { json!(null) };
            out.write_json(&json!({
                "omega": omega,
                "k": result.k,
                "kc": result.kc,
                "c": result.c,
                "summary": {
                    "min": result.summary[0], "q1": result.summary[1], "median": result.summary[2],
                    "q3": result.summary[3], "max": result.summary[4],
                },
                "k_loglog": finite(result.k_loglog),
                "warnings": result.warnings,
                "samples": zo.samples,
                "n_cut": zo.n_cut,
                "seed": zo.seed,
                "c_range": zo.c_range.to_string(),
                "preset": if args.input.is_none() { preset_json(preset, None) } else { json!(null) },
            }))?;
        }
    }
    out.finish()
}

pub fn k_sweep(args: &KSweepArgs, preset: &Preset) -> CliResult {
    let direction = match args.direction {
        DirectionArg::Up => Direction::Up,
        DirectionArg::Down => Direction::Down,
        DirectionArg::Both => return Err(usage("--direction must be up or down for k-sweep")),
    };
    let mut k_grid = preset.sweep;
    k_grid.from = args.from;
    k_grid.to = args.to;
    k_grid.steps = args.steps;
    k_grid.validate().map_err(|e| {
        setting_error(
            &e,
            &[
                ("sweep.from", true),
                ("sweep.to", true),
                ("sweep.steps", true),
            ],
        )
    })?;
    // The continuation sweep keeps the preset's ω spacing over the K range.
    let s = &preset.sweep;
    let d_omega = (s.to - s.from) / (s.steps - 1) as f64;
    let needed = ((args.to - args.from) / d_omega).round() + 1.0;
    if !needed.is_finite() || needed > MAX_STEPS as f64 {
        return Err(usage(format!(
            "k-sweep follows the continuation branch at the preset's spacing Δω = {d_omega:.3e} (sweep.from, sweep.to, sweep.steps): --from {} --to {} would need {needed:.0} continuation steps, at most {MAX_STEPS}; narrow the range or lower sweep.steps",
            args.from, args.to
        )));
    }
    let mut grid = preset.sweep;
    grid.from = args.from;
    grid.to = args.to;
    grid.steps = (needed as usize).max(2);
    let mut out = Output::open(&args.out)?;
    let sweep = Sweep {
        params: preset.model,
        integrator: preset.integrator,
        settings: grid,
    };
    let cancel = CancelToken::new();
    let progress = Progress::new();
    let mut states = Vec::with_capacity(grid.steps);
    sweep.run(direction, &cancel, |step| {
        progress.update(|| {
            format!(
                "continuation sweep {direction}: {}/{}",
                step.order + 1,
                grid.steps
            )
        });
        states.push((step.omega, step.start));
    })?;
    let points: Vec<(f64, rubscope::model::State)> = (0..k_grid.steps)
        .map(|i| {
            let w = k_grid.omega_at(i);
            let nearest = states
                .iter()
                .min_by(|a, b| (a.0 - w).abs().total_cmp(&(b.0 - w).abs()))
                .map_or(rubscope::model::Rotor::initial_state(), |s| s.1);
            (w, nearest)
        })
        .collect();
    let job = KOmega {
        params: preset.model,
        integrator: preset.integrator,
        zero_one: preset.zero_one,
        lyapunov: args.lyapunov.then(LyapunovSettings::default),
    };
    let results = std::sync::Mutex::new(Vec::<KPoint>::new());
    let done = std::sync::atomic::AtomicUsize::new(0);
    job.run(&points, zero_one::default_threads(), &cancel, &|p| {
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        progress.update(|| format!("K at {n}/{} values of ω", points.len()));
        if let Ok(mut r) = results.lock() {
            r.push(p);
        }
    })?;
    progress.done();
    let mut results = results.into_inner().unwrap_or_default();
    results.sort_by_key(|p| p.index);
    match args.out.format {
        Format::Csv => {
            let mut buf = String::from(if args.lyapunov {
                "omega,k,lambda\n"
            } else {
                "omega,k\n"
            });
            for p in &results {
                match p.lambda {
                    Some(l) => writeln!(buf, "{},{},{l}", p.omega, p.k),
                    None => writeln!(buf, "{},{}", p.omega, p.k),
                }
                .ok();
            }
            out.write_str(&buf)?;
        }
        Format::Json => out.write_json(&json!({
            "preset": preset_json(preset, Some(&grid)),
            "direction": direction.to_string(),
            "points": results,
        }))?,
    }
    out.finish()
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
    let s = spectrum_of_r(&mut sim, 0, &settings, &cancel)?;
    progress.done();
    let f_omega = sim.params().omega / std::f64::consts::TAU;
    match args.out.format {
        Format::Csv => {
            let mut buf = String::from("freq,freq_over_omega,amplitude\n");
            for (f, a) in s.freq.iter().zip(&s.amplitude) {
                let _ = writeln!(buf, "{f},{},{a}", f / f_omega);
            }
            out.write_str(&buf)?;
        }
        Format::Json => {
            let peaks: Vec<_> = s
                .peaks(10)
                .iter()
                .map(|p| json!({"freq": p.freq, "freq_over_omega": p.freq / f_omega, "amplitude": p.amplitude}))
                .collect();
            out.write_json(&json!({
                "omega": sim.params().omega,
                "window": window.to_string(),
                "freq": s.freq,
                "freq_over_omega": s.freq.iter().map(|f| f / f_omega).collect::<Vec<_>>(),
                "amplitude": s.amplitude,
                "peaks": peaks,
                "broadband_fraction": s.broadband_fraction(),
                "preset": preset_json(preset, None),
            }))?;
        }
    }
    out.finish()
}

pub fn lyapunov(args: &LyapunovArgs, preset: &Preset) -> CliResult {
    // The two trajectories are integrated at a tolerance of at most 1e-10: the separation must
    // stay far above it. At ω = 3.6 (λ = −0.36): δ₀ = 1e-9 is 1% off, 1e-10 gives +0.005 and
    // 1e-12 gives +2.3. Above 1e-4 δ₀ is as large as the contact penetration r − 1.
    let tolerance = preset
        .integrator
        .rtol
        .min(preset.integrator.atol)
        .min(1e-10);
    let smallest = 100.0 * tolerance;
    if !(args.separation.is_finite() && (smallest..=1e-4).contains(&args.separation)) {
        return Err(usage(format!(
            "--separation must be in [{smallest:e}, 1e-4] (got {}): below, the integration error (tolerance {tolerance:e}) swamps the separation and λ comes out too large; above, it is as large as the contact penetration r − 1",
            rubscope::model::short_number(args.separation)
        )));
    }
    if args.intervals == 0 || args.intervals > 10_000_000 {
        return Err(usage("--intervals must be in 1..=10000000"));
    }
    let mut out = Output::open(&args.out)?;
    let cancel = CancelToken::new();
    let params = point_params(preset, &args.point)?;
    let start = start_state(preset, params.omega, args.point.branch, &cancel)?;
    let progress = Progress::new();
    let settings = LyapunovSettings {
        transient_intervals: 20,
        intervals: args.intervals,
        separation: args.separation,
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
        Format::Csv => {
            let mut buf = String::from("t,lambda\n");
            for (t, l) in &r.history {
                let _ = writeln!(buf, "{t},{l}");
            }
            out.write_str(&buf)?;
        }
        Format::Json => out.write_json(&json!({
            "omega": params.omega,
            "lambda": r.lambda,
            "history": r.history,
            "separation": args.separation,
            "intervals": args.intervals,
            "preset": preset_json(preset, None),
        }))?,
    }
    out.finish()
}
