//! `rubscope orbit`: one orbit after a transient (samples or the stroboscopic section), written
//! by [`rubscope::io::orbit`]; `--floquet` hands over to [`super::continuation::floquet`].

use rubscope::analysis::contact::ContactMeter;
use rubscope::model::Polar;
use rubscope::preset::Preset;
use rubscope::simulate::{CancelToken, Simulation};

use super::{
    CliError, CliResult, Format, MAX_SAMPLES, OrbitArgs, Output, Progress, analysis, continuation,
    run_transient, setting_error, start_state, transient_periods,
};

pub(super) fn orbit(args: &OrbitArgs, preset: &Preset) -> CliResult {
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
            let mut meter = ContactMeter::new(&params).keeping_intervals();
            let mut rows = Vec::with_capacity(periods * m);
            for _ in 0..periods {
                sim.run_period_observed(m, &cancel, &mut meter, |t, s| {
                    rows.push((t, *s, Polar::from_state(s)));
                })?;
            }
            out.write_json(&rubscope::io::orbit::orbit_json(
                &analysis::computed_preset(preset, &params),
                analysis::branch_name(args.branch),
                params.omega,
                transient,
                &rows,
                m,
                (
                    &meter.finish(),
                    meter.intervals(),
                    meter.intervals_dropped(),
                ),
            ))?;
        }
    }
    progress.done();
    out.finish()
}
