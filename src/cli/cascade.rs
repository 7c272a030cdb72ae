//! `rubscope cascade`: the full-spectrum cascade over speed (waterfall). The continuation sweep
//! runs on the grid `--from --to --steps` (the preset's `[sweep]` otherwise, checked exactly as
//! `rubscope sweep` checks it), then the full spectrum of z = x + iy is taken at every ω from the
//! sweep's settled end state ([`rubscope::analysis::cascade`]), written by
//! [`rubscope::io::cascade`]. `--direction both` writes both branches, with a `direction` column
//! leading the CSV.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use rubscope::analysis::cascade::{
    CASCADE_SPECTRUM, Cascade, MAX_CASCADE_CELLS, bins_per_side, cascade_of_sweep,
};
use rubscope::analysis::parallel::default_threads;
use rubscope::analysis::sweep::{Direction, Sweep, SweepSettings, SweepStep};
use rubscope::preset::Preset;
use rubscope::simulate::CancelToken;

use super::{CascadeArgs, CliResult, Format, Output, Progress, usage};

pub(super) fn cascade(args: &CascadeArgs, preset: &Preset) -> CliResult {
    let settings = super::sweep::grid_settings((args.from, args.to, args.steps), preset)?;
    let directions = args.direction.directions();
    check_size(&settings, directions.len(), args.steps.is_some())?;
    let sweep = Sweep {
        params: preset.model,
        integrator: preset.integrator,
        settings,
    };
    let mut out = Output::open(&args.out)?;
    let steps = run_sweep(&sweep, directions)?;
    let c = run_cascade(&sweep, &steps)?;
    let both = directions.len() == 2;
    match args.out.format {
        Format::Csv => {
            let mut buf = String::from(rubscope::io::cascade::cascade_csv_header(both));
            for row in &c.rows {
                rubscope::io::cascade::cascade_csv_rows(&mut buf, row, &c.freq_over_omega, both);
                if buf.len() > 1 << 16 {
                    out.write_str(&buf)?;
                    buf.clear();
                }
            }
            out.write_str(&buf)?;
        }
        Format::Json => {
            out.write_json(&rubscope::io::cascade::cascade_json(&c, preset, &settings))?;
        }
    }
    out.finish()
}

/// Refuse a cascade of more than [`MAX_CASCADE_CELLS`] amplitudes (its memory bound): for
/// `rubscope cascade`, and before `render cascade` and `figure cascade` compute anything (they
/// hold both sweeps' cascades, as the explorer does).
pub(super) fn check_size(settings: &SweepSettings, directions: usize, by_flag: bool) -> CliResult {
    let bins = 2 * bins_per_side(&CASCADE_SPECTRUM);
    let most = MAX_CASCADE_CELLS / (bins * directions);
    if settings.steps > most {
        let name = if by_flag { "--steps" } else { "sweep.steps" };
        let per = if directions == 2 {
            " per direction"
        } else {
            ""
        };
        return Err(usage(format!(
            "{name} must be at most {most} for a cascade{per} (got {}): each ω holds {bins} \
             amplitudes",
            settings.steps
        )));
    }
    Ok(())
}

/// Run the sweep in `directions` (concurrently) with progress: its steps in (direction, order)
/// order.
fn run_sweep(sweep: &Sweep, directions: &[Direction]) -> CliResult<Vec<SweepStep>> {
    let total = sweep.settings.steps * directions.len();
    let steps: Mutex<Vec<SweepStep>> = Mutex::new(Vec::new());
    let done = AtomicUsize::new(0);
    let progress = Progress::new();
    let outcome = sweep.run_concurrently(directions, &CancelToken::new(), &|step| {
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Ok(mut s) = steps.lock() {
            s.push(step);
        }
        progress.update(|| format!("cascade: sweep {n}/{total}"));
    });
    progress.done();
    for r in outcome {
        r?;
    }
    let mut steps = steps.into_inner().unwrap_or_default();
    steps.sort_by_key(|s| (s.direction as u8, s.order));
    Ok(steps)
}

/// The cascade of the sweep's steps on every core, with progress.
fn run_cascade(sweep: &Sweep, steps: &[SweepStep]) -> CliResult<Cascade> {
    let progress = Progress::new();
    let c = cascade_of_sweep(
        &sweep.params,
        &sweep.integrator,
        steps,
        default_threads(),
        &CancelToken::new(),
        &|done, total| progress.update(|| format!("cascade: spectra {done}/{total}")),
    );
    progress.done();
    Ok(c?)
}
