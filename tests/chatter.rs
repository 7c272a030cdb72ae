//! Runs at contact exponents γ over [0.1, 1): every one ends within its work budget, with a
//! result or a clear error, and the results agree with steps in t.
//!
//! Below γ ≈ 0.5 the rotor chatters (hundreds of micro-impacts a period) on the layer clock,
//! where a rejected landing step was once retried identically forever. Each case runs on its own
//! thread under a generous wall-clock guard, so a regression fails the test instead of hanging
//! the suite; the guard only catches hangs and asserts nothing about speed.

use std::sync::mpsc;
use std::time::Duration;

use rubscope::integrate::{Dopri5, MAX_TRIALS_PER_STEP, Stats};
use rubscope::model::{Params, Rotor, State};
use rubscope::simulate::{
    CancelToken, IntegratorSettings, POLL_STEPS, SimError, Simulation, step_budget,
};

/// Long enough for any case to finish many times over on a loaded machine.
const HANG_GUARD: Duration = Duration::from_secs(240);

/// `job` on its own thread; panics if it has not returned within [`HANG_GUARD`].
fn guarded<T: Send + 'static>(what: String, job: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(job());
    });
    match rx.recv_timeout(HANG_GUARD) {
        Ok(v) => v,
        Err(_) => panic!("{what}: no result within {HANG_GUARD:?} (an endless loop?)"),
    }
}

/// The contact exponents tried: every 0.05 in [0.1, 0.95] (which holds the report's 0.3 and the
/// atlas rows 0.5, 0.55, …), and a few off that grid, up to 0.99.
fn gammas() -> Vec<f64> {
    let mut g: Vec<f64> = (2..=19).map(|i| f64::from(i) * 0.05).collect();
    g.extend([0.12, 0.62, 0.99]);
    g
}

/// `periods` periods from rest at (γ, ω) with the default settings: the outcome and the work.
fn run_from_rest(gamma: f64, omega: f64, periods: usize) -> (Result<(), SimError>, Stats, u64) {
    let p = Params {
        gamma,
        ..Params::PAPER.with_omega(omega)
    };
    let mut sim = Simulation::new(&p, &IntegratorSettings::default(), Rotor::initial_state());
    let mut run = 0;
    let mut outcome = Ok(());
    for _ in 0..periods {
        outcome = sim.run_periods(1, &CancelToken::new());
        if outcome.is_err() {
            break;
        }
        run += 1;
    }
    // The period that failed counts too.
    let attempted = (run + usize::from(outcome.is_err())) as u64;
    (outcome, sim.stats(), attempted)
}

#[test]
fn every_contact_exponent_below_one_ends_within_its_budget() {
    let cases: Vec<(f64, f64)> = gammas()
        .into_iter()
        .flat_map(|g| [2.0, 3.6, 5.5].map(|w| (g, w)))
        .collect();
    const PERIODS: usize = 8;
    for (gamma, omega) in cases {
        let (outcome, stats, attempted) =
            guarded(format!("γ = {gamma}, ω = {omega}"), move || {
                run_from_rest(gamma, omega, PERIODS)
            });
        println!("γ = {gamma:.2}, ω = {omega}: {outcome:?} {stats:?}");
        match &outcome {
            Ok(()) | Err(SimError::WorkBudget { .. }) | Err(SimError::Integration { .. }) => {}
            Err(e) => panic!("γ = {gamma}, ω = {omega}: unexpected error {e:?}"),
        }
        if let Err(e) = &outcome {
            let text = e.to_string();
            assert!(
                text.contains("ω = ") && !text.contains('\n'),
                "a one-line error naming where: {text}"
            );
        }
        // The budget is checked once POLL_STEPS more trials are done, and one step call takes
        // at most MAX_TRIALS_PER_STEP on the layer clock and as many again in t.
        let period = 2.0 * std::f64::consts::PI / omega;
        let per_period = step_budget(period) + POLL_STEPS + 2 * u64::from(MAX_TRIALS_PER_STEP);
        assert!(
            stats.trials() <= attempted * per_period,
            "γ = {gamma}, ω = {omega}: {} trials in {attempted} periods",
            stats.trials()
        );
    }
}

/// The state after one period from `x0` at (γ, ω), on the layer clock or with steps in t only.
fn one_period(gamma: f64, omega: f64, x0: State, tol: f64, clock: bool) -> State {
    let p = Params {
        gamma,
        ..Params::PAPER.with_omega(omega)
    };
    let rotor = Rotor::new(&p);
    let period = p.period();
    let mut s = Dopri5::new(0.0, x0, tol, tol);
    if !clock {
        s = s.without_layer_clock();
    }
    while s.t() < period {
        s.step(&rotor, period).unwrap();
    }
    *s.y()
}

#[test]
fn chattering_runs_agree_with_steps_in_t() {
    // The cases that used to spin, and a few around them. From the state after two periods from
    // rest (chattering at small γ, ~1 200 contacts a period at γ = 0.3, ω = 2), one period on
    // the layer clock against one with steps in t only ([`Dopri5::without_layer_clock`]) at a
    // tight tolerance, the reference. At the same tight tolerance the two must agree closely; at
    // the default tolerance the clock's local errors, accumulated over the contacts, stay below
    // 1e-4 (measured: 1.2e-5 at γ = 0.3, ω = 2, where steps in t at the same tolerance give
    // 3.6e-6, and 6.4e-5 at γ = 0.4: the bound is this program's own figure with a margin, not
    // an outside truth).
    for (gamma, omega) in [(0.3, 2.0), (0.2, 3.6), (0.5, 2.0), (0.4, 2.0), (0.75, 3.6)] {
        let (reference, tight, default) =
            guarded(format!("γ = {gamma}, ω = {omega}"), move || {
                let p = Params {
                    gamma,
                    ..Params::PAPER.with_omega(omega)
                };
                let mut sim =
                    Simulation::new(&p, &IntegratorSettings::default(), Rotor::initial_state());
                sim.run_periods(2, &CancelToken::new()).unwrap();
                let x0 = *sim.state();
                (
                    one_period(gamma, omega, x0, 1e-12, false),
                    one_period(gamma, omega, x0, 1e-12, true),
                    one_period(gamma, omega, x0, IntegratorSettings::default().rtol, true),
                )
            });
        let worst = |a: &State| {
            reference
                .iter()
                .zip(a)
                .map(|(u, v)| (u - v).abs())
                .fold(0.0f64, f64::max)
        };
        println!(
            "γ = {gamma}, ω = {omega}: |clock − t| at 1e-12 {:.2e}, at the default {:.2e}",
            worst(&tight),
            worst(&default)
        );
        assert!(worst(&tight) < 1e-8, "γ = {gamma}, ω = {omega}: {tight:?}");
        assert!(
            worst(&default) < 1e-4,
            "γ = {gamma}, ω = {omega}: {default:?}"
        );
    }
}
