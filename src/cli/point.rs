//! Where a single-ω run starts (rest, or a continuation branch at ω) and its transient, shared
//! by orbit, spectrum, lyapunov, zero-one and `orbit --floquet`.

use rubscope::analysis::sweep::{Direction, Sweep};
use rubscope::model::{Rotor, State};
use rubscope::preset::Preset;
use rubscope::simulate::{CancelToken, Simulation};

use super::{Branch, CliError, CliResult, Progress};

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
