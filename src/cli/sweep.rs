//! `rubscope sweep`: the bifurcation diagram by quasistatic continuation, up, down or both at
//! once, written by [`rubscope::io::sweep`].

use std::io::IsTerminal;
use std::sync::Mutex;

use rubscope::analysis::sweep::{Direction, Sweep, SweepSettings, SweepStep};
use rubscope::io::sweep::Endings;
use rubscope::preset::Preset;
use rubscope::simulate::CancelToken;

use super::{CliResult, Format, Output, Progress, SweepArgs, say, setting_error};

pub(super) fn sweep(args: &SweepArgs, preset: &Preset) -> CliResult {
    let settings = sweep_settings(args, preset)?;
    let sweep = Sweep {
        params: preset.model,
        integrator: preset.integrator,
        settings,
    };
    let directions = args.direction.directions();
    let mut out = Output::open(&args.out)?;
    let (steps, endings) = run_sweep(&sweep, directions)?;
    let hysteresis = hysteresis(&settings, &steps);
    if directions.len() == 2 && std::io::stderr().is_terminal() {
        say_hysteresis(&hysteresis);
    }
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

/// The preset's sweep grid with `--from`, `--to`, `--steps` applied, checked.
fn sweep_settings(args: &SweepArgs, preset: &Preset) -> CliResult<SweepSettings> {
    grid_settings((args.from, args.to, args.steps), preset)
}

/// The preset's sweep grid with the flags `--from`, `--to`, `--steps` (`grid`) applied, checked
/// — for every command that takes the sweep's grid (`sweep`, `cascade`), with the same errors.
pub(super) fn grid_settings(
    (from, to, steps): (Option<f64>, Option<f64>, Option<usize>),
    preset: &Preset,
) -> CliResult<SweepSettings> {
    let mut settings = preset.sweep;
    settings.from = from.unwrap_or(settings.from);
    settings.to = to.unwrap_or(settings.to);
    settings.steps = steps.unwrap_or(settings.steps);
    settings.validate().map_err(|e| {
        setting_error(
            &e,
            &[
                ("sweep.from", from.is_some()),
                ("sweep.to", to.is_some()),
                ("sweep.steps", steps.is_some()),
            ],
        )
    })?;
    Ok(settings)
}

/// Run the sweep in `directions` (concurrently) with progress: its steps in (direction, order)
/// order and how each ended.
fn run_sweep(sweep: &Sweep, directions: &[Direction]) -> CliResult<(Vec<SweepStep>, Endings)> {
    let settings = sweep.settings;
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
    Ok((steps, endings.into_inner().unwrap_or_default()))
}

/// The ω ranges where the two branches reached different attractors.
fn hysteresis(settings: &SweepSettings, steps: &[SweepStep]) -> Vec<(f64, f64)> {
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
    rubscope::analysis::sweep::hysteresis_ranges(settings, &differ)
}

/// Say on stderr where the branches differ.
fn say_hysteresis(hysteresis: &[(f64, f64)]) {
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
